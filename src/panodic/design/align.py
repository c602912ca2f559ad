"""Camera alignment check: the residual similarity between two images, from SIFT matches.

The paper aligns the four cone cameras by subtracting their images until they agree. This module
measures what is left: SIFT keypoints (``cv2.SIFT_create``) matched with Lowe's ratio test and a
mutual check, a RANSAC similarity on minimal two-point samples, then a least-squares refinement
on the inliers (re-selected with a tighter threshold), and by default a grey-level Gauss–Newton
refinement over all textured pixels (:mod:`panodic.design.align_refine`). The similarity is
expressed about the image centre ``c`` (or a given pivot):

    x_b - c = scale * R(rotation) @ (x_a - c) + shift

so ``shift`` is the displacement of the centre pixel and does not change when the rotation does.
Pixels (x, y) = (column, row); shift px, rotation rad (degrees only in reports), scale unitless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panodic._util import as_points
from panodic.dic.images import as_grey_float, as_mask
from panodic.errors import DegenerateInputError, InputError

#: Fewest inlier matches accepted for a fit.
MIN_MATCHES = 8


@dataclass(frozen=True)
class SimilarityFit:
    """Similarity ``x_b = A @ x_a + b`` fitted to matched points (b_from_a).

    Attributes
    ----------
    matrix : (2, 3) float array
        ``[A | b]`` in pixel coordinates of the two images.
    pivot_xy : (2,) float array
        The centre ``c`` the shift and rotation are quoted about.
    shift_px : (2,) float array
        Displacement of the pivot, ``A @ c + b - c``.
    rotation_rad : float
        Counter-clockwise in (x right, y down) pixel axes, i.e. clockwise as seen on screen.
    scale : float
    inliers : (N,) bool array
        Matches used in the final least-squares fit.
    rms_px : float
        RMS residual of the inliers.
    """

    matrix: np.ndarray
    pivot_xy: np.ndarray
    shift_px: np.ndarray
    rotation_rad: float
    scale: float
    inliers: np.ndarray
    rms_px: float

    @property
    def rotation_deg(self) -> float:
        return math.degrees(self.rotation_rad)

    def apply(self, xy_a) -> np.ndarray:
        """Map (N, 2) points of image A to image B."""
        p = as_points(xy_a, 2, "xy_a")
        return p @ self.matrix[:, :2].T + self.matrix[:, 2]


def _ls_similarity(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares similarity dst ~ [[a, -b], [b, a]] src + t (linear in a, b, tx, ty)."""
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    s, d = src - ms, dst - md
    den = np.sum(s * s)
    if den <= 0:
        raise DegenerateInputError("all matched points coincide; cannot fit a similarity")
    a = np.sum(s[:, 0] * d[:, 0] + s[:, 1] * d[:, 1]) / den
    b = np.sum(s[:, 0] * d[:, 1] - s[:, 1] * d[:, 0]) / den
    m = np.array([[a, -b], [b, a]])
    return np.column_stack([m, md - m @ ms])


def _residuals(m: np.ndarray, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    return np.linalg.norm(src @ m[:, :2].T + m[:, 2] - dst, axis=1)


def fit_similarity(
    src_xy,
    dst_xy,
    *,
    pivot_xy=(0.0, 0.0),
    ransac_threshold_px: float = 2.0,
    refine_threshold_px: float = 0.75,
    iterations: int = 2000,
    seed: int = 0,
) -> SimilarityFit:
    """Robust similarity ``dst = s R src + t``: RANSAC on two-point samples, then least squares.

    Parameters
    ----------
    src_xy, dst_xy : (N, 2) float arrays, px
        Matched points in image A and image B.
    pivot_xy : (2,) float, px
        Centre the shift and rotation are quoted about.
    ransac_threshold_px : float
        Inlier distance for the consensus step.
    refine_threshold_px : float
        After the first least-squares fit, inliers are re-selected within
        ``max(refine_threshold_px, 3 * robust SD of the residuals)`` and the fit is repeated.
    iterations : int
        RANSAC samples.
    seed : int
        Random seed (the result is reproducible).

    Raises
    ------
    DegenerateInputError
        Fewer than :data:`MIN_MATCHES` inliers.
    """
    src = as_points(src_xy, 2, "src_xy")
    dst = as_points(dst_xy, 2, "dst_xy")
    if src.shape != dst.shape:
        raise InputError(
            f"src_xy and dst_xy must have the same shape; got {src.shape} and {dst.shape}"
        )
    n = len(src)
    if n < MIN_MATCHES:
        raise DegenerateInputError(
            f"only {n} matches between the images (need {MIN_MATCHES}); check that both show the "
            "same speckled scene and overlap, or enlarge the ROI"
        )
    rng = np.random.default_rng(seed)
    best, best_count = None, -1
    needed, k = iterations, 0
    while k < min(iterations, needed):
        k += 1
        i, j = rng.choice(n, 2, replace=False)
        if np.linalg.norm(src[i] - src[j]) < 5.0:
            continue
        m = _ls_similarity(src[[i, j]], dst[[i, j]])
        count = int(np.sum(_residuals(m, src, dst) < ransac_threshold_px))
        if count > best_count:
            best, best_count = m, count
            # adaptive stop: 99.9 % chance that one sample was all-inlier (inlier share w)
            w = min(count / n, 1.0 - 1e-12)
            needed = int(np.ceil(np.log(1e-3) / np.log(1.0 - w * w))) + 10
    if best is None:
        raise DegenerateInputError("matched points are too close together to fit a similarity")
    inl = _residuals(best, src, dst) < ransac_threshold_px
    for _ in range(5):
        if inl.sum() < MIN_MATCHES:
            raise DegenerateInputError(
                f"only {int(inl.sum())} consistent matches (need {MIN_MATCHES}); the images may "
                "not show the same scene or differ by more than a similarity"
            )
        m = _ls_similarity(src[inl], dst[inl])
        res = _residuals(m, src, dst)
        robust = 1.4826 * np.median(res[inl])
        new = res < max(refine_threshold_px, 3.0 * robust)
        if np.array_equal(new, inl):
            break
        inl = new
    res = _residuals(m, src, dst)
    c = np.asarray(pivot_xy, dtype=np.float64).reshape(2)
    return SimilarityFit(
        matrix=m,
        pivot_xy=c,
        shift_px=m[:, :2] @ c + m[:, 2] - c,
        rotation_rad=float(math.atan2(m[1, 0], m[0, 0])),
        scale=float(math.hypot(m[0, 0], m[1, 0])),
        inliers=inl,
        rms_px=float(np.sqrt(np.mean(res[inl] ** 2))),
    )


def _to_uint8(img: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """Stretch to 0..255 using the 0.1 / 99.9 percentiles inside the mask (SIFT needs 8 bit)."""
    vals = img[mask] if mask is not None else img
    lo, hi = np.percentile(vals, [0.1, 99.9])
    if hi <= lo:
        raise DegenerateInputError("the image is uniform: there is nothing to match")
    return np.clip(np.rint((img - lo) * (255.0 / (hi - lo))), 0, 255).astype(np.uint8)


def sift_matches(
    image_a, image_b, *, roi_a=None, roi_b=None, ratio: float = 0.75, max_features: int = 10000
) -> tuple[np.ndarray, np.ndarray]:
    """SIFT keypoints matched with the ratio test and a mutual (cross) check.

    Returns
    -------
    xy_a, xy_b : (M, 2) float arrays, px
        Keypoint positions of the matches in image A and image B.
    """
    import cv2

    a, b = as_grey_float(image_a, "image A"), as_grey_float(image_b, "image B")
    ma = None if roi_a is None else as_mask(roi_a, a.shape, "ROI A").astype(np.uint8)
    mb = None if roi_b is None else as_mask(roi_b, b.shape, "ROI B").astype(np.uint8)
    sift = cv2.SIFT_create(nfeatures=max_features)
    ka, da = sift.detectAndCompute(_to_uint8(a, None if ma is None else ma > 0), ma)
    kb, db = sift.detectAndCompute(_to_uint8(b, None if mb is None else mb > 0), mb)
    if da is None or db is None or len(ka) < 2 or len(kb) < 2:
        raise DegenerateInputError(
            "SIFT found (almost) no keypoints; is the image textured and in focus?"
        )
    matcher = cv2.FlannBasedMatcher({"algorithm": 1, "trees": 4}, {"checks": 64})  # KD-trees
    ab = matcher.knnMatch(da, db, k=2)
    ba = {
        m[0].queryIdx: m[0].trainIdx
        for m in matcher.knnMatch(db, da, k=2)
        if len(m) == 2 and m[0].distance < ratio * m[1].distance
    }
    pairs = [
        (m[0].queryIdx, m[0].trainIdx)
        for m in ab
        if len(m) == 2
        and m[0].distance < ratio * m[1].distance
        and ba.get(m[0].trainIdx) == m[0].queryIdx
    ]
    if not pairs:
        return np.zeros((0, 2)), np.zeros((0, 2))
    ia, ib = np.array(pairs).T
    xy_a = np.array([ka[i].pt for i in ia], dtype=np.float64)
    xy_b = np.array([kb[i].pt for i in ib], dtype=np.float64)
    return xy_a, xy_b


@dataclass(frozen=True)
class Alignment:
    """Result of :func:`align_images`: the similarity B-from-A and the difference images.

    ``difference_before`` = B - A; ``difference_after`` = B warped back onto A - A (NaN outside
    the overlap); ``rms_before`` / ``rms_after`` are their RMS over the overlap, grey levels.
    ``matches_a`` / ``matches_b``: the (M, 2) SIFT match positions in A and B.
    """

    fit: SimilarityFit
    n_matches: int
    difference_before: np.ndarray
    difference_after: np.ndarray
    rms_before: float
    rms_after: float
    matches_a: np.ndarray
    matches_b: np.ndarray
    refined: bool = False


def _refined(a, b, fit: SimilarityFit, xy_a, xy_b, roi) -> SimilarityFit:
    from panodic.design.align_refine import refine_similarity

    m, _, _ = refine_similarity(a, b, fit.matrix, fit.pivot_xy, mask=roi)
    c = fit.pivot_xy
    res = _residuals(m, xy_a, xy_b)
    return SimilarityFit(
        matrix=m,
        pivot_xy=c,
        shift_px=m[:, :2] @ c + m[:, 2] - c,
        rotation_rad=float(math.atan2(m[1, 0], m[0, 0])),
        scale=float(math.hypot(m[0, 0], m[1, 0])),
        inliers=fit.inliers,
        rms_px=float(np.sqrt(np.mean(res[fit.inliers] ** 2))),
    )


def warp_to_reference(image_b, fit: SimilarityFit, shape) -> np.ndarray:
    """Image B resampled on image A's pixel grid through the fit (bicubic; NaN outside B)."""
    import cv2

    b = as_grey_float(image_b, "image B").astype(np.float32)
    h, w = shape
    flags = cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP  # dst(x) = src(M x): M maps A pixels into B
    out = cv2.warpAffine(
        b,
        fit.matrix.astype(np.float64),
        (w, h),
        flags=flags,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=float("nan"),
    )
    return out.astype(np.float64)


def align_images(
    image_a, image_b, *, roi=None, pivot_xy=None, ratio: float = 0.75, refine: bool = True
) -> Alignment:
    """Residual misalignment of image B relative to image A as a similarity (SIFT + RANSAC + LS).

    With ``refine`` (default) the SIFT estimate is then refined on the grey levels of all textured
    pixels (:func:`panodic.design.align_refine.refine_similarity`).

    Parameters
    ----------
    image_a, image_b : (H, W) or (H, W, 3) arrays
        Two views that should agree (e.g. two cone cameras after flipping to a common handedness).
    roi : (H, W) bool array, optional
        Where to look for keypoints in both images (nonzero = inside).
    pivot_xy : (2,) float, optional
        Pivot of the shift and rotation, px; default the centre of image A, ((W-1)/2, (H-1)/2).
    ratio : float
        Lowe's ratio-test threshold.
    """
    a = as_grey_float(image_a, "image A")
    b = as_grey_float(image_b, "image B")
    if pivot_xy is None:
        pivot_xy = ((a.shape[1] - 1) / 2.0, (a.shape[0] - 1) / 2.0)
    roi_b = None
    if roi is not None:
        roi = as_mask(roi, a.shape, "ROI")
        roi_b = roi if b.shape == a.shape else None
    xy_a, xy_b = sift_matches(a, b, roi_a=roi, roi_b=roi_b, ratio=ratio)
    fit = fit_similarity(xy_a, xy_b, pivot_xy=pivot_xy)
    if refine:
        fit = _refined(a, b, fit, xy_a, xy_b, roi)
    before = b - a if b.shape == a.shape else np.full(a.shape, np.nan)
    after = warp_to_reference(b, fit, a.shape) - a
    overlap = np.isfinite(after) & np.isfinite(before)
    if roi is not None:
        overlap &= roi
    return Alignment(
        fit=fit,
        n_matches=len(xy_a),
        difference_before=before,
        difference_after=after,
        rms_before=float(np.sqrt(np.mean(before[overlap] ** 2))) if overlap.any() else float("nan"),
        rms_after=float(np.sqrt(np.mean(after[overlap] ** 2))) if overlap.any() else float("nan"),
        matches_a=xy_a,
        matches_b=xy_b,
        refined=bool(refine),
    )
