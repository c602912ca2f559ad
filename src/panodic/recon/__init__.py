"""panodic.recon: triangulation from rays (any optics), reprojection refinement, point-cloud
merging and cylinder fitting."""

from panodic.recon.cylinder import CylinderFit, fit_cylinder
from panodic.recon.merge import MergedCloud, merge_point_clouds
from panodic.recon.triangulate import (
    ReprojectionRefinement,
    Triangulation,
    refine_reprojection,
    triangulate_rays,
    triangulate_views,
)

__all__ = [
    "CylinderFit",
    "MergedCloud",
    "ReprojectionRefinement",
    "Triangulation",
    "fit_cylinder",
    "merge_point_clouds",
    "refine_reprojection",
    "triangulate_rays",
    "triangulate_views",
]
