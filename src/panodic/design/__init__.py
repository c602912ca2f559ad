"""panodic.design: set-up analysis before anything is built (METHODS §2, the paper's Fig. 2b).

How many cameras, how far from the sample and which focal length: the common ROI angle of
neighbouring cameras and its width in pixels versus working distance, the body-size limit
D_min(n), the distances the lens range allows at a fixed magnification, the depth of field
required versus available, and the recommended set-up. The planning-time lab helpers live here
too: speckle-pattern quality (:mod:`panodic.design.speckle`) and camera alignment
(:mod:`panodic.design.align`).
"""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "analysis": [
            "CameraCountSummary",
            "DesignAnalysis",
            "DesignSpec",
            "SetupEvaluation",
            "analyse_design",
            "evaluate_setup",
        ],
        "demo": ["PAPER_POST", "run_demo"],
        "dof": ["DepthOfField", "depth_of_field"],
        "figure": ["plot_design"],
        "report": ["analysis_to_dict", "format_setup", "format_table", "setup_to_dict"],
    },
)
