"""panodic.design: set-up analysis before anything is built (METHODS §2, the paper's Fig. 2b).

How many cameras, how far from the sample and which focal length: the common ROI angle of
neighbouring cameras and its width in pixels versus working distance, the body-size limit
D_min(n), the distances the lens range allows at a fixed magnification, the depth of field
required versus available, and the recommended set-up. The planning-time lab helpers live here
too: speckle-pattern quality (:mod:`panodic.design.speckle`) and camera alignment
(:mod:`panodic.design.align`).
"""

from panodic.design.analysis import (
    CameraCountSummary,
    DesignAnalysis,
    DesignSpec,
    SetupEvaluation,
    analyse_design,
    evaluate_setup,
)
from panodic.design.demo import PAPER_POST, run_demo
from panodic.design.dof import DepthOfField, depth_of_field
from panodic.design.figure import plot_design
from panodic.design.report import analysis_to_dict, format_setup, format_table, setup_to_dict

__all__ = [
    "CameraCountSummary",
    "DepthOfField",
    "DesignAnalysis",
    "DesignSpec",
    "PAPER_POST",
    "SetupEvaluation",
    "analyse_design",
    "analysis_to_dict",
    "depth_of_field",
    "evaluate_setup",
    "format_setup",
    "format_table",
    "plot_design",
    "run_demo",
    "setup_to_dict",
]
