"""panodic.recon: triangulation from rays (any optics), reprojection refinement, point-cloud
merging and cylinder fitting."""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "cylinder": ["CylinderFit", "fit_cylinder"],
        "merge": ["MergedCloud", "merge_point_clouds"],
        "triangulate": [
            "ReprojectionRefinement",
            "Triangulation",
            "refine_reprojection",
            "triangulate_rays",
            "triangulate_views",
        ],
    },
)
