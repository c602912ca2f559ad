"""Sparse SIFT correspondences between two images, with ratio, mutual and median outlier tests.

Feature detection (:func:`sift_features`) and matching (:func:`match_features`) are separate, so
the features of a reference image matched into several targets are computed once. The matcher
is exact brute force: SIFT descriptors are integers (0-255), so every squared descriptor distance
is an integer below 2**24 and the float32 matrix product ``|a|² + |b|² - 2 a·b`` gives it
exactly; the forward 2-nearest neighbours (Lowe's ratio test) and the backward nearest neighbours
(mutual check) come from that one distance matrix, with OpenCV's ``BFMatcher(NORM_L2)`` results
(the same indices, distances and ties to the lower index). Other descriptors use the BFMatcher.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from panodic.errors import InputError

_EXACT_NORM2 = float(2**22)  # |a|², |b|², a·b and every partial sum stay exact in float32
_CHUNK = 256  # reference descriptors per block of the distance matrix (256 x N float32)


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


def _empty_matches() -> Matches:
    return Matches(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))


@dataclass(frozen=True, eq=False)
class Features:
    """SIFT features of one image: keypoint ``xy`` (K, 2) px and ``descriptors`` (K, 128) float32.

    Pickles with the descriptors as uint8 when they are integers in 0-255 (SIFT's are), i.e.
    losslessly at a quarter of the size (the features travel with runners to workers).
    """

    xy: np.ndarray
    descriptors: np.ndarray

    def __len__(self) -> int:
        return len(self.xy)

    def __reduce__(self):
        d = self.descriptors
        if d.size and d.min() >= 0 and d.max() <= 255 and np.array_equal(d, np.rint(d)):
            d = d.astype(np.uint8)
        return (_features_from_state, (self.xy, d))


def _features_from_state(xy, descriptors) -> Features:
    return Features(xy, np.asarray(descriptors, np.float32))


def to_uint8(image: np.ndarray, mask=None) -> np.ndarray:
    """Contrast-stretch a grey image to uint8 (0.5–99.5 percentiles inside the mask) for SIFT."""
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"SIFT needs a 2-D grey image; got shape {img.shape}")
    sample = img[mask > 0] if mask is not None and np.any(mask) else img.ravel()
    lo, hi = np.percentile(sample, [0.5, 99.5]) if sample.size else (0.0, 1.0)
    scale = 255.0 / (hi - lo) if hi > lo else 1.0
    return np.clip((img - lo) * scale, 0, 255).astype(np.uint8)


def sift_features(image: np.ndarray, mask=None, *, max_features: int = 0) -> Features:
    """SIFT keypoints and descriptors of a grey image inside ``mask`` (at most ``max_features``,
    0 = all), on the image contrast-stretched by :func:`to_uint8`."""
    m = None if mask is None else (np.asarray(mask) > 0).astype(np.uint8)
    kp, des = cv2.SIFT_create(nfeatures=max_features).detectAndCompute(to_uint8(image, m), m)
    xy = np.array([k.pt for k in kp], dtype=np.float64).reshape(-1, 2)
    if des is None:
        des = np.zeros((0, 128), np.float32)
    return Features(xy, np.asarray(des, np.float32))


def _exact_in_float32(des: np.ndarray) -> bool:
    if des.dtype != np.float32 or not des.size:
        return False
    norm2 = np.einsum("ij,ij->i", des, des, dtype=np.float64)
    return bool(norm2.max() <= _EXACT_NORM2 and np.array_equal(des, np.rint(des)))


def _nearest_exact(des_r: np.ndarray, des_t: np.ndarray):
    """Forward 2-NN per reference row (indices ``i0``, ``i1``, distances ``d0``, ``d1`` float32)
    and the backward nearest reference row per target row (``back``), from one exact float32
    squared-distance matrix built in blocks of rows; ties go to the lower index."""
    nr, nt = len(des_r), len(des_t)
    rn = np.einsum("ij,ij->i", des_r, des_r)
    tn = np.einsum("ij,ij->i", des_t, des_t)
    m2t = np.ascontiguousarray(-2.0 * des_t.T, np.float32)
    i0, i1 = np.empty(nr, np.intp), np.empty(nr, np.intp)
    d0, d1 = np.empty(nr, np.float32), np.empty(nr, np.float32)
    back = np.zeros(nt, np.intp)
    back_d = np.full(nt, np.inf, np.float32)
    cols = np.arange(nt)
    for a in range(0, nr, _CHUNK):
        dist = des_r[a:a + _CHUNK] @ m2t
        dist += tn
        dist += rn[a:a + _CHUNK, None]
        rows = np.arange(len(dist))
        first = dist.argmin(axis=1)  # first minimum: the lower index on ties, as OpenCV
        best = dist[rows, first]
        dist[rows, first] = np.inf
        second = dist.argmin(axis=1)
        i0[a:a + _CHUNK], d0[a:a + _CHUNK] = first, best
        i1[a:a + _CHUNK], d1[a:a + _CHUNK] = second, dist[rows, second]
        dist[rows, first] = best
        col = dist.argmin(axis=0)
        col_d = dist[col, cols]
        better = col_d < back_d  # strict: an earlier block keeps its tie
        back[better], back_d[better] = col[better] + a, col_d[better]
    return i0, i1, np.sqrt(d0), np.sqrt(d1), back


def _nearest_opencv(des_r: np.ndarray, des_t: np.ndarray):
    """The same as :func:`_nearest_exact` by ``cv2.BFMatcher(NORM_L2)`` (any descriptors)."""
    matcher = cv2.BFMatcher(cv2.NORM_L2)
    forward = matcher.knnMatch(des_r, des_t, k=2)
    i0 = np.array([m[0].trainIdx for m in forward], np.intp)
    i1 = np.array([m[1].trainIdx for m in forward], np.intp)
    d0 = np.array([m[0].distance for m in forward], np.float32)
    d1 = np.array([m[1].distance for m in forward], np.float32)
    back = np.full(len(des_t), -1, np.intp)
    for m in matcher.match(des_t, des_r):
        back[m.queryIdx] = m.trainIdx
    return i0, i1, d0, d1, back


def match_features(
    reference: Features, target: Features, *, ratio: float = 0.8, mutual: bool = True
) -> Matches:
    """Lowe's ratio test (nearest < ``ratio`` x second nearest) and, with ``mutual``, the check
    that the target keypoint's own nearest reference keypoint is the one matched.

    Returns possibly empty :class:`Matches` (``ratio`` = nearest / second-nearest distance).
    """
    if len(reference) < 2 or len(target) < 2:
        return _empty_matches()
    des_r, des_t = reference.descriptors, target.descriptors
    exact = _exact_in_float32(des_r) and _exact_in_float32(des_t)
    i0, _, d0, d1, back = (_nearest_exact if exact else _nearest_opencv)(des_r, des_t)
    d0, d1 = d0.astype(np.float64), d1.astype(np.float64)
    q = np.flatnonzero(d0 < ratio * d1)
    t = i0[q]
    if mutual:
        keep = back[t] == q
        q, t = q[keep], t[keep]
    r = d0[q] / np.maximum(d1[q], 1e-12)
    return Matches(reference.xy[q].reshape(-1, 2), target.xy[t].reshape(-1, 2), r)


def sift_matches(
    reference: np.ndarray,
    target: np.ndarray,
    *,
    mask_reference=None,
    mask_target=None,
    ratio: float = 0.8,
    mutual: bool = True,
    max_features: int = 0,
    reference_features: Features | None = None,
) -> Matches:
    """SIFT keypoints in both images (inside the masks), Lowe's ratio test and a mutual check.

    ``reference_features``: :func:`sift_features` of ``reference`` (with ``mask_reference`` and
    ``max_features``) computed before, e.g. once for several targets; ``reference`` and
    ``mask_reference`` are then not used. Returns possibly empty :class:`Matches`; the caller
    decides whether too few is an error.
    """
    feat_r = reference_features
    if feat_r is None:
        feat_r = sift_features(reference, mask_reference, max_features=max_features)
    feat_t = sift_features(target, mask_target, max_features=max_features)
    return match_features(feat_r, feat_t, ratio=ratio, mutual=mutual)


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
