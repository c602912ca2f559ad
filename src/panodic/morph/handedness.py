"""Image handedness: views seen through an odd number of mirrors are flipped before SIFT and DIC."""

from __future__ import annotations

import numpy as np


def flip_x(image: np.ndarray) -> np.ndarray:
    """Mirror an image left-right (column x ↦ width − 1 − x)."""
    return np.ascontiguousarray(np.asarray(image)[:, ::-1])


def flip_points_x(xy_px, width_px: int) -> np.ndarray:
    """Map (N, 2) pixel positions between an image and its left-right mirror (an involution)."""
    xy = np.array(xy_px, dtype=np.float64, copy=True).reshape(-1, 2)
    xy[:, 0] = (width_px - 1) - xy[:, 0]
    return xy


def normalize_handedness(image: np.ndarray, mirrored: bool) -> np.ndarray:
    """Return the image in the common handedness (flipped when the view is mirrored)."""
    return flip_x(image) if mirrored else np.asarray(image)
