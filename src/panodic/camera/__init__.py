"""panodic.camera: pinhole + Brown distortion cameras, the 11-parameter DLT and camera files.

Never imports panodic.optics (layer order).
"""

from panodic.camera.dlt import (
    DLTCamera,
    DLTResult,
    decompose_projection,
    estimate_dlt,
    projection_from_L,
    triangulate_dlt,
)
from panodic.camera.io import camera_from_dict, load_camera_json, save_camera_json
from panodic.camera.pinhole import (
    Camera,
    distort_normalized,
    intrinsic_matrix,
    undistort_normalized,
)

__all__ = [
    "Camera",
    "DLTCamera",
    "DLTResult",
    "camera_from_dict",
    "decompose_projection",
    "distort_normalized",
    "estimate_dlt",
    "intrinsic_matrix",
    "load_camera_json",
    "projection_from_L",
    "save_camera_json",
    "triangulate_dlt",
    "undistort_normalized",
]
