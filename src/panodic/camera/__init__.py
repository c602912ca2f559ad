"""panodic.camera: pinhole + Brown distortion cameras, the 11-parameter DLT and camera files.

Never imports panodic.optics (layer order).
"""

from panodic.camera.pinhole import Camera, distort_normalized, intrinsic_matrix, undistort_normalized

__all__ = ["Camera", "intrinsic_matrix", "distort_normalized", "undistort_normalized"]
