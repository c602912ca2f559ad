"""Sparse SIFT correspondences between two images, with ratio, mutual and median outlier tests."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from panodic.errors import InputError


@dataclass(frozen=True)
class Matches:
    """Sparse matches: ``xy_reference`` (M, 2) px ↔ ``xy_target`` (M, 2) px; Lowe ``ratio`` (M,)."""

    xy_reference: np.ndarray
    xy_target: np.ndarray
    ratio: np.ndarray

    def __len__(self) -> int:
        return len(self.xy_reference)

    @property
    def disparity(self) -> np.ndarray:
        return self.xy_target - self.xy_reference

    def subset(self, keep) -> "Matches":
        return Matches(self.xy_reference[keep], self.xy_target[keep], self.ratio[keep])


def to_uint8(image: np.ndarray, mask=None) -> np.ndarray:
    """Contrast-stretch a grey image to uint8 (0.5–99.5 percentiles inside the mask) for SIFT."""
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"SIFT needs a 2-D grey image; got shape {img.shape}")
    sample = img[mask > 0] if mask is not None and np.any(mask) else img.ravel()
    lo, hi = np.percentile(sample, [0.5, 99.5]) if sample.size else (0.0, 1.0)
    scale = 255.0 / (hi - lo) if hi > lo else 1.0
    return np.clip((img - lo) * scale, 0, 255).astype(np.uint8)


def sift_matches(
    reference: np.ndarray,
    target: np.ndarray,
    *,
    mask_reference=None,
    mask_target=None,
    ratio: float = 0.8,
    mutual: bool = True,
    max_features: int = 0,
) -> Matches:
    """SIFT keypoints in both images (inside the masks), Lowe's ratio test and a mutual check.

    Returns possibly empty :class:`Matches`; the caller decides whether too few is an error.
    """
    sift = cv2.SIFT_create(nfeatures=max_features)
    m_ref = None if mask_reference is None else (np.asarray(mask_reference) > 0).astype(np.uint8)
    m_tar = None if mask_target is None else (np.asarray(mask_target) > 0).astype(np.uint8)
    kp_r, des_r = sift.detectAndCompute(to_uint8(reference, m_ref), m_ref)
    kp_t, des_t = sift.detectAndCompute(to_uint8(target, m_tar), m_tar)
    empty = Matches(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    if des_r is None or des_t is None or len(kp_r) < 2 or len(kp_t) < 2:
        return empty
    matcher = cv2.BFMatcher(cv2.NORM_L2)
    forward = matcher.knnMatch(des_r, des_t, k=2)
    pairs = []
    for m in forward:
        if len(m) == 2 and m[0].distance < ratio * m[1].distance:
            pairs.append((m[0].queryIdx, m[0].trainIdx, m[0].distance / max(m[1].distance, 1e-12)))
    if not pairs:
        return empty
    pairs = np.array(pairs)
    q, t = pairs[:, 0].astype(int), pairs[:, 1].astype(int)
    if mutual:
        backward = matcher.match(des_t, des_r)
        best_back = np.full(len(kp_t), -1)
        for m in backward:
            best_back[m.queryIdx] = m.trainIdx
        keep = best_back[t] == q
        q, t, pairs = q[keep], t[keep], pairs[keep]
    xy_r = np.array([kp_r[i].pt for i in q], dtype=np.float64).reshape(-1, 2)
    xy_t = np.array([kp_t[i].pt for i in t], dtype=np.float64).reshape(-1, 2)
    return Matches(xy_r, xy_t, pairs[:, 2].astype(np.float64))


def normalized_median_test(
    xy: np.ndarray,
    disparity: np.ndarray,
    *,
    neighbours: int = 12,
    epsilon_px: float = 0.1,
    threshold: float = 3.0,
) -> np.ndarray:
    """PIV-style normalised median test; returns the mask (M,) of matches that pass.

    Each disparity is compared with the median of its ``neighbours`` nearest matches, normalised by
    their median absolute deviation plus ``epsilon_px``; a ratio above ``threshold`` is an outlier.
    """
    xy = np.asarray(xy, float)
    d = np.asarray(disparity, float)
    n = len(xy)
    if n <= 3:
        return np.ones(n, bool)
    k = min(neighbours + 1, n)
    _, idx = cKDTree(xy).query(xy, k=k)
    nb = d[idx[:, 1:]]  # (M, k-1, 2) without the point itself
    med = np.median(nb, axis=1)
    mad = np.median(np.abs(nb - med[:, None, :]), axis=1)
    ratio = np.abs(d - med) / (mad + epsilon_px)
    return np.all(ratio <= threshold, axis=1)
