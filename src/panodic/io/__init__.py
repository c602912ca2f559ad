"""panodic.io: image files (more formats: calibration files, results, exports, added by their owners)."""

from panodic.io.images import read_image, read_mask, write_image

__all__ = ["read_image", "read_mask", "write_image"]
