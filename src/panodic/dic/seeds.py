"""Start values for subset DIC without user seeds.

Two methods, both returning one start per seed point:

* :func:`integer_search` — zero-normalised cross-correlation (ZNCC) of the reference subset over a
  square search window of the current image, evaluated for every integer shift at once with FFTs
  (Lewis 1995, "Fast normalized cross-correlation": the numerator is an FFT correlation, the
  local means and energies of the window come from summed-area tables). A parabolic fit through
  the peak and its neighbours gives a sub-pixel estimate. Handles any translation: with no search
  radius the window is centred on the global shift found by phase correlation of the whole images.
* :func:`feature_start` — SIFT (or ORB) keypoints matched with Lowe's ratio test and a mutual
  (cross-check) test, then a RANSAC affine fit to the matches nearest each seed, giving the
  first-order parameters (u ux uy v vx vy) at the seed. Handles large rotation and scale, which
  defeats any translation search.
"""

from __future__ import annotations

import numpy as np
from scipy import fft as sfft
from scipy.spatial import cKDTree

from panodic._util import as_points
from panodic.dic.images import as_grey_float, as_mask, same_shape
from panodic.errors import InputError

#: Lowe's ratio: best / second-best descriptor distance must be below this to keep a match.
RATIO = 0.8
#: Matches used for each seed's local affine fit (the nearest ones in the reference image).
LOCAL_MATCHES = 40
#: Fewest RANSAC inliers for a trusted start.
MIN_INLIERS = 6
#: RANSAC inlier threshold (px): SIFT keypoints on speckle are good to well under a pixel.
RANSAC_PX = 2.0
#: OpenCV's SIFT builds its first octave on a 2x upsampled image with pixel-centre alignment and
#: scales keypoints back by 0.5 without the matching half-pixel correction, so every SIFT keypoint
#: lies +0.25 px from the blob centre in x and y (measured on rendered
#: Gaussian blobs, OpenCV 5.1).
#: The offset cancels for translation but biases (I - A)·0.25 px under rotation: remove it.
SIFT_PT_OFFSET_PX = 0.25
#: Largest side of the images used for the global phase correlation (larger ones are binned).
_PHASE_MAX_SIDE = 1024


def _box_sum(a: np.ndarray, n: int) -> np.ndarray:
    """Sums of ``a`` over every ``n × n`` window (valid part), via a summed-area table."""
    s = np.zeros((a.shape[0] + 1, a.shape[1] + 1))
    np.cumsum(np.cumsum(a, axis=0), axis=1, out=s[1:, 1:])
    return s[n:, n:] - s[:-n, n:] - s[n:, :-n] + s[:-n, :-n]


def _parabola_offset(m1: float, m0: float, p1: float) -> float:
    """Sub-sample offset of a peak from three samples at -1, 0, +1 (0 when degenerate)."""
    den = m1 - 2.0 * m0 + p1
    if not np.isfinite(den) or den >= 0:
        return 0.0
    return float(np.clip(0.5 * (m1 - p1) / den, -0.5, 0.5))


def _zncc_map(template: np.ndarray, window: np.ndarray) -> np.ndarray:
    """ZNCC of ``template`` at every integer position fully inside ``window`` (valid mode)."""
    n = template.shape[0]
    t0 = template - template.mean()
    tn = np.sqrt(np.sum(t0 * t0))
    shape = (window.shape[0] + n - 1, window.shape[1] + n - 1)
    fshape = tuple(sfft.next_fast_len(s, real=True) for s in shape)
    num = sfft.irfft2(sfft.rfft2(window, fshape) * sfft.rfft2(t0[::-1, ::-1], fshape), fshape)[
        n - 1 : window.shape[0], n - 1 : window.shape[1]
    ]
    s1 = _box_sum(window, n)
    s2 = _box_sum(window * window, n)
    var = np.maximum(s2 - s1 * s1 / (n * n), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = num / (tn * np.sqrt(var))
    # flat windows (var ~ 0 up to round-off) have no defined ZNCC
    out[var <= 1e-9 * max(float(np.max(var)), 1e-300)] = -np.inf
    return out


def global_shift(reference, current) -> np.ndarray:
    """Dominant translation ``(u, v)`` px of ``current`` relative to ``reference``.

    Phase correlation (normalised cross-power spectrum) of Hann-windowed images, binned to at most
    1024 px per side; the result is an integer multiple of the binning factor. Used to centre the
    integer search window; returns ``(0, 0)`` when no clear peak exists.
    """
    f = as_grey_float(reference, "reference")
    g = as_grey_float(current, "current")
    same_shape(f, g)
    b = max(1, int(np.ceil(max(f.shape) / _PHASE_MAX_SIDE)))
    if b > 1:
        h, w = (f.shape[0] // b) * b, (f.shape[1] // b) * b
        f = f[:h, :w].reshape(h // b, b, w // b, b).mean(axis=(1, 3))
        g = g[:h, :w].reshape(h // b, b, w // b, b).mean(axis=(1, 3))
    win = np.outer(np.hanning(f.shape[0]), np.hanning(f.shape[1]))
    F = sfft.rfft2((f - f.mean()) * win)
    G = sfft.rfft2((g - g.mean()) * win)
    cross = G * np.conj(F)
    cross /= np.maximum(np.abs(cross), 1e-12 * np.abs(cross).max() + 1e-300)
    r = sfft.irfft2(cross, f.shape)
    iy, ix = np.unravel_index(int(np.argmax(r)), r.shape)
    # a real peak stands far above the noise floor of a random-phase correlation surface
    if r[iy, ix] < 6.0 * np.std(r):
        return np.zeros(2)
    dy = iy - f.shape[0] if iy > f.shape[0] // 2 else iy
    dx = ix - f.shape[1] if ix > f.shape[1] // 2 else ix
    return np.array([dx * b, dy * b], dtype=np.float64)


def integer_search(
    reference,
    current,
    seed_xy,
    subset_size_px: int,
    search_radius_px: int | None = None,
    *,
    center_uv=None,
    subpixel: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement at seed points by ZNCC over all integer shifts (FFT cross-correlation).

    Parameters
    ----------
    reference, current : (H, W) array (any dtype :func:`as_grey_float` accepts)
    seed_xy : (S, 2) float array, px
        Seed points (x, y) in the reference image; the subset is centred at the nearest pixel.
    subset_size_px : int
        Odd subset side (even sizes are rounded up).
    search_radius_px : int, optional
        Largest shift searched in x and in y around the window centre. Default: the subset size,
        with the window centred on :func:`global_shift` (so any rigid translation is found, plus
        local deviations up to one subset size).
    center_uv : (2,) or (S, 2) float array, optional
        Where to centre the search (a prior displacement); overrides the global shift.
    subpixel : bool
        Refine the integer peak by a parabola through its neighbours (in x and y separately).

    Returns
    -------
    uv : (S, 2) float64 array, px
        Displacement (u, v) of each seed; NaN where the reference subset leaves the image, has no
        texture, or the search window is empty.
    score : (S,) float64 array
        Peak ZNCC in [-1, 1]; NaN where ``uv`` is NaN.
    """
    f = as_grey_float(reference, "reference")
    g = as_grey_float(current, "current")
    same_shape(f, g)
    return search_grey(f, g, seed_xy, subset_size_px, search_radius_px, center_uv=center_uv,
                       subpixel=subpixel)


def search_grey(f, g, seed_xy, subset_size_px, search_radius_px=None, *, center_uv=None,
                subpixel=True):
    """:func:`integer_search` on images already checked by :func:`as_grey_float` (same shape,
    float64, finite), without copying them again."""
    seeds = as_points(seed_xy, 2, "seed_xy")
    n = int(subset_size_px)
    if n < 3:
        raise InputError(f"subset_size_px must be at least 3; got {subset_size_px}")
    n += 1 - n % 2
    h = n // 2
    rows, cols = f.shape
    if n > min(rows, cols):
        raise InputError(f"subset of {n} px is larger than the {cols}x{rows} px image")
    if center_uv is None:
        center = np.broadcast_to(
            global_shift(f, g) if search_radius_px is None else np.zeros(2), seeds.shape
        )
    else:
        center = np.broadcast_to(np.asarray(center_uv, dtype=np.float64), seeds.shape)
    radius = n if search_radius_px is None else int(search_radius_px)
    if radius < 0:
        raise InputError(f"search_radius_px must be >= 0; got {search_radius_px}")

    uv = np.full(seeds.shape, np.nan)
    score = np.full(len(seeds), np.nan)
    for k, (x, y) in enumerate(seeds):
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        xc, yc = int(round(x)), int(round(y))
        if xc - h < 0 or yc - h < 0 or xc + h >= cols or yc + h >= rows:
            continue
        template = f[yc - h : yc + h + 1, xc - h : xc + h + 1]
        if np.ptp(template) <= 0:
            continue
        cu, cv = (int(round(c)) for c in center[k])
        x0, x1 = max(xc - h + cu - radius, 0), min(xc + h + cu + radius, cols - 1)
        y0, y1 = max(yc - h + cv - radius, 0), min(yc + h + cv + radius, rows - 1)
        if x1 - x0 + 1 < n or y1 - y0 + 1 < n:
            continue
        z = _zncc_map(template, g[y0 : y1 + 1, x0 : x1 + 1])
        i, j = np.unravel_index(int(np.argmax(z)), z.shape)
        if not np.isfinite(z[i, j]):
            continue
        di = dj = 0.0
        if subpixel:
            if 0 < i < z.shape[0] - 1:
                di = _parabola_offset(z[i - 1, j], z[i, j], z[i + 1, j])
            if 0 < j < z.shape[1] - 1:
                dj = _parabola_offset(z[i, j - 1], z[i, j], z[i, j + 1])
        uv[k] = (x0 + j + dj - (xc - h), y0 + i + di - (yc - h))
        score[k] = z[i, j]
    return uv, score


def _to_uint8(image: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Stretch a float image to uint8 between its 0.5 and 99.5 percentiles (inside ``mask``)."""
    vals = image[mask] if mask is not None and mask.any() else image
    lo, hi = np.percentile(vals, [0.5, 99.5])
    if hi <= lo:
        hi = lo + 1.0
    return np.clip((image - lo) * (255.0 / (hi - lo)), 0, 255).astype(np.uint8)


def _max_features(shape) -> int:
    """Keypoints kept per image: one per 8 × 8 px, between 3,000 and 30,000.

    Noisy images give a keypoint on almost every noise blob; the strongest ones are the speckles,
    and one per 64 px² still puts dozens within two subsets of every seed.
    """
    return int(np.clip(shape[0] * shape[1] / 64, 3000, 30000))


def _detector(method: str, n_features: int):
    import cv2

    if method == "sift":
        if hasattr(cv2, "SIFT_create"):
            return cv2.SIFT_create(nfeatures=n_features), cv2.NORM_L2
        method = "orb"  # very old OpenCV builds without SIFT
    if method == "orb":
        return cv2.ORB_create(nfeatures=n_features), cv2.NORM_HAMMING
    raise InputError(f"feature method must be 'sift' or 'orb'; got {method!r}")


def _matcher(norm):
    """FLANN k-d trees for SIFT (float descriptors), brute force Hamming for ORB."""
    import cv2

    if norm == cv2.NORM_L2:
        return cv2.FlannBasedMatcher({"algorithm": 1, "trees": 4}, {"checks": 64})
    return cv2.BFMatcher(norm)


#: Images above this many pixels are binned 2 × 2 before feature detection (4× less SIFT time;
#: DIC speckles of 3-6 px stay detectable, and the local affine fit averages the coarser points).
BIN_ABOVE_PX = 700_000


def _bin2(image: np.ndarray) -> np.ndarray:
    """2 × 2 block mean (odd last row / column dropped): pixel (i, j) covers full (2i..2i+1)."""
    h, w = (image.shape[0] // 2) * 2, (image.shape[1] // 2) * 2
    return image[:h, :w].reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3))


def match_features(reference, current, roi=None, method: str = "sift", bin_px: int | None = None):
    """Keypoint matches between two images that pass the ratio and the mutual test.

    Parameters
    ----------
    reference, current : (H, W) arrays
    roi : (H, W) bool array, optional
        Keypoints are detected in the reference only inside the ROI.
    method : {"sift", "orb"}
    bin_px : {1, 2}, optional
        Detect on 2 × 2 binned images (positions are mapped back to full-resolution pixels).
        Default: 2 above :data:`BIN_ABOVE_PX` pixels, else 1.

    Returns
    -------
    ref_xy, cur_xy : (M, 2) float64 arrays, px
        Matched keypoint positions (x, y) in each image.
    """
    import cv2

    f = as_grey_float(reference, "reference")
    g = as_grey_float(current, "current")
    mask = None if roi is None else as_mask(roi, f.shape)
    b = (2 if f.size > BIN_ABOVE_PX else 1) if bin_px is None else int(bin_px)
    if b not in (1, 2):
        raise InputError(f"bin_px must be 1 or 2; got {bin_px}")
    if b == 2:
        f, g = _bin2(f), _bin2(g)
        mask = None if mask is None else _bin2(mask.astype(np.float64)) > 0.5
    det, norm = _detector(method, _max_features(f.shape))
    kf, df = det.detectAndCompute(
        _to_uint8(f, mask), None if mask is None else mask.astype(np.uint8) * 255
    )
    kg, dg = det.detectAndCompute(_to_uint8(g), None)
    empty = np.zeros((0, 2))
    if df is None or dg is None or len(kf) < 2 or len(kg) < 2:
        return empty, empty
    matcher = _matcher(norm)
    fwd = matcher.knnMatch(df, dg, k=2)
    bwd = matcher.knnMatch(dg, df, k=1)
    best_back = {m[0].queryIdx: m[0].trainIdx for m in bwd if m}
    pairs = [
        (m[0].queryIdx, m[0].trainIdx)
        for m in fwd
        if len(m) == 2
        and m[0].distance < RATIO * m[1].distance
        and best_back.get(m[0].trainIdx) == m[0].queryIdx
    ]
    if not pairs:
        return empty, empty
    qi, ti = np.array(pairs).T
    ref_xy = np.array([kf[i].pt for i in qi], dtype=np.float64)
    cur_xy = np.array([kg[i].pt for i in ti], dtype=np.float64)
    if norm == cv2.NORM_L2:  # SIFT
        ref_xy -= SIFT_PT_OFFSET_PX
        cur_xy -= SIFT_PT_OFFSET_PX
    if b == 2:  # binned pixel i is centred at full-resolution 2 i + 0.5
        ref_xy = 2.0 * ref_xy + 0.5
        cur_xy = 2.0 * cur_xy + 0.5
    return ref_xy, cur_xy


#: With at most this many seeds, reference keypoints are detected only near the seeds.
_FEW_SEEDS = 64


def _near_seeds(reference, seeds: np.ndarray, n: int, roi):
    """Detection mask for the reference: squares of ±max(4 subsets, 100 px) around few seeds.

    Detecting only there (and inside ``roi``) saves most of the reference's SIFT time on large
    images when the start is needed at a handful of seeds; many seeds use the whole image.
    """
    shape = np.shape(reference)[:2]
    if len(seeds) > _FEW_SEEDS or len(seeds) == 0:
        return roi
    r = max(4 * n, 100)
    mask = np.zeros(shape, dtype=bool)
    for x, y in seeds[np.all(np.isfinite(seeds), axis=1)]:
        xi, yi = int(round(x)), int(round(y))
        mask[max(yi - r, 0) : max(yi + r + 1, 0), max(xi - r, 0) : max(xi + r + 1, 0)] = True
    if roi is not None:
        mask &= as_mask(roi, shape)
    return mask if mask.any() else roi


def _local_affine(src: np.ndarray, dst: np.ndarray, seed: np.ndarray):
    """RANSAC affine ``dst ≈ A @ [src, 1]`` → first-order params at ``seed`` (or None)."""
    import cv2

    if len(src) < MIN_INLIERS:
        return None
    # centre on the seed so the translation column is the displacement there (better conditioned)
    A, inl = cv2.estimateAffine2D(
        (src - seed).astype(np.float32),
        (dst - seed).astype(np.float32),
        method=cv2.RANSAC,
        ransacReprojThreshold=RANSAC_PX,
        maxIters=2000,
        confidence=0.999,
    )
    if A is None or inl is None or int(inl.sum()) < MIN_INLIERS:
        return None
    lin = A[:, :2]
    det = np.linalg.det(lin)
    if not np.isfinite(det) or det < 0.05 or np.linalg.cond(lin) > 20:
        return None  # reflection, collapse or extreme shear: not a credible material mapping
    u, v = A[0, 2], A[1, 2]
    return np.array([u, lin[0, 0] - 1.0, lin[0, 1], v, lin[1, 0], lin[1, 1] - 1.0])


def feature_start(
    reference,
    current,
    seed_xy,
    subset_size_px: int,
    roi=None,
    *,
    method: str = "sift",
    matches=None,
) -> tuple[np.ndarray, np.ndarray]:
    """First-order start parameters at seed points from feature matches (large motion, rotation).

    Parameters
    ----------
    reference, current : (H, W) arrays (any dtype :func:`as_grey_float` accepts)
    seed_xy : (S, 2) float array, px
        Seed points (x, y) in the reference image.
    subset_size_px : int
        Subset size; matches within 2 subsets of a seed are preferred, and the
        :data:`LOCAL_MATCHES` nearest are always used (the neighbourhood grows where features are
        sparse).
    roi : (H, W) bool array, optional
        Reference keypoints are detected only inside it.
    method : {"sift", "orb"}
    matches : (ref_xy (M, 2), cur_xy (M, 2)), optional
        Precomputed :func:`match_features` output (reuse it for several seed sets).

    Returns
    -------
    params : (S, 6) float64 array
        ``[u ux uy v vx vy]`` at each seed (u, v in px, gradients dimensionless) from a RANSAC
        affine fit to the nearby matches; NaN where ``ok`` is False.
    ok : (S,) bool array
        False where too few consistent matches exist near the seed.
    """
    seeds = as_points(seed_xy, 2, "seed_xy")
    n = int(subset_size_px)
    if n < 3:
        raise InputError(f"subset_size_px must be at least 3; got {subset_size_px}")
    if matches is None:
        ref_xy, cur_xy = match_features(
            reference, current, roi=_near_seeds(reference, seeds, n, roi), method=method
        )
    else:
        ref_xy, cur_xy = (np.asarray(m, dtype=np.float64) for m in matches)
    params = np.full((len(seeds), 6), np.nan)
    ok = np.zeros(len(seeds), dtype=bool)
    if len(ref_xy) < MIN_INLIERS or len(seeds) == 0:
        return params, ok
    tree = cKDTree(ref_xy)
    k = min(LOCAL_MATCHES, len(ref_xy))
    dist, idx = tree.query(seeds, k=k)
    idx = np.atleast_2d(idx).reshape(len(seeds), k)
    dist = np.atleast_2d(dist).reshape(len(seeds), k)
    for s in range(len(seeds)):
        if not np.all(np.isfinite(seeds[s])):
            continue
        # all matches within 2 subsets, at least the k nearest
        near = tree.query_ball_point(seeds[s], r=2.0 * n)
        sel = np.union1d(idx[s][np.isfinite(dist[s])], near).astype(int)
        p = _local_affine(ref_xy[sel], cur_xy[sel], seeds[s])
        if p is not None:
            params[s] = p
            ok[s] = True
    return params, ok
