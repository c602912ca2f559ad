"""panodic.camera: pinhole + Brown distortion cameras, the 11-parameter DLT and camera files.

Never imports panodic.optics (layer order).
"""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "dlt": [
            "DLTCamera",
            "DLTResult",
            "decompose_projection",
            "estimate_dlt",
            "projection_from_L",
            "triangulate_dlt",
        ],
        "io": ["camera_from_dict", "load_camera_json", "save_camera_json"],
        "pinhole": ["Camera", "distort_normalized", "intrinsic_matrix", "undistort_normalized"],
    },
)
