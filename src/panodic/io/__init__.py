"""panodic.io: image files; calibration files, results and exports are added by their owners."""

from panodic.io.images import read_image, read_mask, write_image

__all__ = ["read_image", "read_mask", "write_image"]
