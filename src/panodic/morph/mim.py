"""Modified image morphing (MIM): dense correspondences across views and far-apart states.

Genovese et al. (2021) and METHODS §7. A stiff smooth disparity field fitted to SIFT matches warps
the target image backward into the reference frame (``I_morph(x) = I_target(x + w(x))``); subset DIC
between the reference and the morphed image measures the small remainder ``δ``; the reverse
correlation rejects unreliable points; the matched points are mapped back to the target
(``x_target = x_morph + w(x_morph)``), the field is refitted to them and the loop repeats until the
residual is below a tolerance. The target is always re-morphed from the original image.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
from scipy import ndimage

from panodic._util import as_points
from panodic.dic import DICSettings, Status, correlate
from panodic.dic.images import as_grey_float
from panodic.errors import DegenerateInputError, InputError
from panodic.morph.field import Axis, SplineField, active_from_mask, robust_fit_field
from panodic.morph.matching import (
    Features,
    Matches,
    match_features,
    normalized_median_test,
    sift_features,
)


def _default_dic() -> DICSettings:
    return DICSettings(subset_size_px=31, order=2, reverse_check_px=0.1, zncc_min=0.9, seed="none")


@dataclass(frozen=True)
class MorphSettings:
    """Options of one MIM match (defaults are METHODS §13's proposals).

    ``periodic_x_px`` = (start, period): the images repeat along x with this period (a
    panoramic unwrap whose columns ``[start, start + period)`` make one turn, padded on either
    side with the neighbouring turns; see :mod:`panodic.morph.panorama`). The field is then
    periodic in x, SIFT looks at one turn only (a repeated feature would fail the ratio test)
    and the start disparities are taken modulo the period.
    """

    dic: DICSettings = field(default_factory=_default_dic)
    control_points: tuple[int, int] = (7, 7)
    polar_center_px: tuple[float, float] | None = None
    sift_ratio: float = 0.8
    sift_max_width_px: int = 1700
    sift_max_features: int = 20000
    median_threshold: float = 3.0
    min_matches: int = 12
    smoothing: float = 1e-4
    max_iterations: int = 10
    tolerance_px: float = 0.01
    field_change_px: float = 0.005
    interpolation_order: int = 3
    max_residual_px: float = 2.0
    periodic_x_px: tuple[float, float] | None = None

    def __post_init__(self):
        if self.periodic_x_px is not None:
            if self.polar_center_px is not None:
                raise InputError("MorphSettings: periodic_x_px and polar_center_px exclude each "
                                 "other (the polar field is periodic in its angle already)")
            if not float(self.periodic_x_px[1]) > 0:
                raise InputError(f"MorphSettings.periodic_x_px = (start, period): the period "
                                 f"must be positive; got {self.periodic_x_px}")


@dataclass(frozen=True)
class IterationDiagnostics:
    """What one MIM iteration did (px, fractions, counts)."""

    iteration: int
    rms_residual_px: float
    valid_fraction: float
    field_change_px: float
    rejected: dict


@dataclass(frozen=True)
class Correspondence:
    """Reference grid points and their matches in one target image.

    ``xy_target`` is NaN where ``valid`` is False; ``status`` holds a :class:`panodic.dic.Status`
    reason per point; ``residual_px`` is the last DIC remainder |δ| in the morphed frame.
    """

    xy_reference: np.ndarray
    xy_target: np.ndarray
    valid: np.ndarray
    zncc: np.ndarray
    status: np.ndarray
    residual_px: np.ndarray
    field: SplineField
    diagnostics: tuple[IterationDiagnostics, ...]
    sift_matches: int
    sift_outliers: int

    @property
    def iterations(self) -> int:
        return len(self.diagnostics)


class _Frame:
    """Maps reference pixels to the field's coordinates (Cartesian or polar about a centre)."""

    def __init__(self, roi: np.ndarray, n_ctrl: tuple[int, int], center, periodic_x=None):
        rows, cols = np.nonzero(roi)
        self.center = None if center is None else np.asarray(center, float)
        pts = self.coords(np.column_stack([cols, rows]).astype(float))
        if periodic_x is not None:
            x0, period = (float(v) for v in periodic_x)
            self.ax = Axis(x0, x0 + period, n_ctrl[0], periodic=True)
            self.ay = Axis(pts[:, 1].min() - 0.5, pts[:, 1].max() + 0.5, n_ctrl[1])
        elif self.center is None:
            self.ax = Axis(pts[:, 0].min() - 0.5, pts[:, 0].max() + 0.5, n_ctrl[0])
            self.ay = Axis(pts[:, 1].min() - 0.5, pts[:, 1].max() + 0.5, n_ctrl[1])
        else:
            self.ax = Axis(pts[:, 0].min() - 0.5, pts[:, 0].max() + 0.5, n_ctrl[0])
            self.ay = Axis(-np.pi, np.pi, n_ctrl[1], periodic=True)
        stride = max(1, int(np.sqrt(len(pts) / 20000)))
        self.active = active_from_mask(self.ax, self.ay, pts[::stride])

    def coords(self, xy: np.ndarray) -> np.ndarray:
        if self.center is None:
            return xy
        d = xy - self.center
        return np.column_stack([np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])])

    def fit(self, xy_ref, disparity, settings: MorphSettings):
        return robust_fit_field(
            self.coords(xy_ref),
            disparity,
            self.ax,
            self.ay,
            smoothing=settings.smoothing,
            active=self.active,
        )

    def evaluate(self, fld: SplineField, xy) -> np.ndarray:
        return fld(self.coords(np.asarray(xy, float)))


def _morph(
    coeffs: np.ndarray, frame: _Frame, fld: SplineField, roi: np.ndarray, order: int, pad: int
):
    """Backward morph of the (prefiltered) target into the reference frame.

    Computed over the ROI's bounding box grown by ``pad`` px (half a subset), so subsets centred
    near the ROI border see morphed pixels, not zeros. Returns the image and the mask of pixels
    whose source lies inside the target.
    """
    rows, cols = np.nonzero(roi)
    h, w = roi.shape
    r0, r1 = max(rows.min() - pad, 0), min(rows.max() + 1 + pad, h)
    c0, c1 = max(cols.min() - pad, 0), min(cols.max() + 1 + pad, w)
    yy, xx = np.mgrid[r0:r1, c0:c1]
    xy = np.column_stack([xx.ravel(), yy.ravel()]).astype(float)
    src = xy + frame.evaluate(fld, xy)
    ok = np.all(np.isfinite(src), axis=1)
    src[~ok] = 0.0
    vals = ndimage.map_coordinates(
        coeffs, [src[:, 1], src[:, 0]], order=order, mode="mirror", prefilter=False
    )
    inside = ok & (src[:, 0] >= 0) & (src[:, 1] >= 0) & (src[:, 0] <= w - 1) & (src[:, 1] <= h - 1)
    morphed = np.zeros(roi.shape)
    covered = np.zeros(roi.shape, bool)
    morphed[r0:r1, c0:c1] = np.where(inside, vals, 0.0).reshape(yy.shape)
    covered[r0:r1, c0:c1] = inside.reshape(yy.shape)
    return morphed, covered


@dataclass(frozen=True, eq=False)
class ReferenceFeatures:
    """SIFT features of one reference image and ROI, computed once for every target it meets.

    Made by :func:`reference_features`; pass it to :func:`match_image` (``reference_features=``)
    for each target of that reference, in this process or another (it pickles, the descriptors
    as uint8). The matches are the same as without it. ``features`` are in the pixels of the
    image SIFT saw (reduced by the integer ``factor``, see ``MorphSettings.sift_max_width_px``);
    ``fingerprint`` identifies the reference image, ROI and SIFT settings, so features of another
    reference are refused.
    """

    features: Features
    factor: int
    image_shape: tuple[int, int]
    max_features: int
    fingerprint: str

    def __len__(self) -> int:
        return len(self.features)


def _sift_factor(shape, s: MorphSettings) -> int:
    return max(1, int(np.ceil(shape[1] / max(1, s.sift_max_width_px))))


def _fingerprint(ref: np.ndarray, roi: np.ndarray, factor: int, max_features: int) -> str:
    """Cheap identity of (image, ROI, SIFT settings): every 3rd pixel of every 3rd row."""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.array([*ref.shape, factor, max_features], np.int64).tobytes())
    h.update(np.ascontiguousarray(ref[::3, ::3]).tobytes())
    h.update(np.packbits(roi).tobytes())
    return h.hexdigest()


def _reduced(a, factor: int, interp=cv2.INTER_AREA):
    h, w = np.shape(a)[:2]
    return cv2.resize(np.asarray(a, np.float32), (w // factor, h // factor), interpolation=interp)


def _reduced_mask(m, factor: int):
    if m is None or factor <= 1:
        return m
    return _reduced(np.asarray(m, np.float32), factor, cv2.INTER_NEAREST) > 0.5


def _sift_input(img, mask, factor: int):
    return (img if factor <= 1 else _reduced(img, factor)), _reduced_mask(mask, factor)


def _reference_roi(ref: np.ndarray, roi) -> np.ndarray:
    roi = np.ones(ref.shape, bool) if roi is None else np.asarray(roi, bool)
    if roi.shape != ref.shape:
        raise InputError(f"the reference ROI {roi.shape} and image {ref.shape} differ in size")
    if not roi.any():
        raise InputError("the reference ROI is empty; give a mask with the sample region set")
    return roi


def _one_turn(mask, s: MorphSettings):
    """The SIFT mask: with ``periodic_x_px``, only the columns of one period (the others repeat
    them, and a repeated feature fails Lowe's ratio test)."""
    if s.periodic_x_px is None:
        return mask
    x0, period = (float(v) for v in s.periodic_x_px)
    cols = np.arange(np.shape(mask)[1])
    return np.asarray(mask, bool) & ((cols >= x0 - 0.5) & (cols < x0 + period - 0.5))[None, :]


def _features_of(ref: np.ndarray, roi: np.ndarray, s: MorphSettings) -> ReferenceFeatures:
    f = _sift_factor(ref.shape, s)
    img, mask = _sift_input(ref, _one_turn(roi, s), f)
    feats = sift_features(img, mask, max_features=s.sift_max_features)
    key = _fingerprint(ref, _one_turn(roi, s), f, s.sift_max_features)
    return ReferenceFeatures(feats, f, tuple(ref.shape), s.sift_max_features, key)


def reference_features(
    reference, *, roi=None, settings: MorphSettings | None = None
) -> ReferenceFeatures:
    """SIFT features of a MIM reference image inside ``roi``, for :func:`match_image`.

    Compute them once per reference image (and ROI and settings) and pass them to every
    :func:`match_image` of that reference: detection then runs on the targets only. Same
    arguments as :func:`match_image` (``reference`` 2-D grey or colour, ``roi`` (H, W) bool).
    """
    ref = as_grey_float(reference)
    return _features_of(ref, _reference_roi(ref, roi), settings or MorphSettings())


def _check_features(rf: ReferenceFeatures, ref, roi, s: MorphSettings) -> None:
    f = _sift_factor(ref.shape, s)
    if not isinstance(rf, ReferenceFeatures):
        raise InputError(f"reference_features must come from morph.mim.reference_features; "
                         f"got {type(rf).__name__}")
    if rf.fingerprint != _fingerprint(ref, _one_turn(roi, s), f, s.sift_max_features):
        raise InputError(
            "reference_features were computed from another reference image, ROI or SIFT "
            f"settings (image {rf.image_shape}, factor {rf.factor}, {rf.max_features} features; "
            f"now {tuple(ref.shape)}, factor {f}, {s.sift_max_features}); recompute them with "
            "reference_features(reference, roi=roi, settings=settings)"
        )


def _start_matches(ref, tar, roi, roi_target, s: MorphSettings,
                   features: ReferenceFeatures | None = None) -> Matches:
    """SIFT start matches; images wider than ``sift_max_width_px`` are reduced by an integer
    factor first (the stiff field needs the start to ~1 px only, DIC refines), which keeps SIFT
    fast and the descriptor count bounded on 8-megapixel frames. The default 1700 px gives a
    factor 2 on the paper's 3264 px sensor: a factor 4 left a 4 px speckle too little texture and
    lost 10-25 % of the points across the cone cameras. ``features``: the reference's, checked."""
    if features is None:
        features = _features_of(ref, roi, s)
    f = features.factor
    if s.periodic_x_px is not None:
        roi_target = _one_turn(np.ones(tar.shape, bool) if roi_target is None else roi_target, s)
    img, mask = _sift_input(tar, roi_target, f)
    feat_t = sift_features(img, mask, max_features=s.sift_max_features)
    m = match_features(features.features, feat_t, ratio=s.sift_ratio)
    if f > 1:
        up = lambda xy: (xy + 0.5) * f - 0.5  # noqa: E731  centres of the reduced pixels
        m = Matches(up(m.xy_reference), up(m.xy_target), m.ratio)
    if s.periodic_x_px is not None and len(m):  # the disparity modulo the period
        period = float(s.periodic_x_px[1])
        d = m.disparity
        d[:, 0] = np.mod(d[:, 0] + 0.5 * period, period) - 0.5 * period
        m = Matches(m.xy_reference, m.xy_reference + d, m.ratio)
    return m


def _reject_counts(status: np.ndarray) -> dict:
    return {
        Status(s).name: int(n)
        for s, n in zip(*np.unique(status, return_counts=True), strict=False)
        if s != Status.CONVERGED
    }


def match_image(
    reference,
    target,
    points_xy,
    *,
    roi=None,
    roi_target=None,
    settings: MorphSettings | None = None,
    matches: Matches | None = None,
    reference_features: ReferenceFeatures | None = None,
) -> Correspondence:
    """Match reference grid points into one target image by MIM.

    Parameters
    ----------
    reference, target : 2-D arrays (grey, any dtype; colour is converted)
        Images in the same handedness (flip mirrored views first, see ``morph.handedness``).
    points_xy : (N, 2) float array, px
        Reference points (usually a DIC grid inside ``roi``).
    roi, roi_target : 2-D bool arrays, optional
        Region of interest in the reference and the target (SIFT masks; ``roi`` bounds the fit).
    matches : Matches, optional
        Sparse start matches to use instead of SIFT (e.g. from calibration dots); they go through
        the same outlier tests.
    reference_features : ReferenceFeatures, optional
        The reference's SIFT features from :func:`reference_features` (same image, ``roi`` and
        settings; checked), so that a reference matched into several targets is detected once.
        Not used with ``matches``. The result is the same as without them.
    """
    s = settings or MorphSettings()
    ref = as_grey_float(reference)
    tar = as_grey_float(target)
    if ref.shape != tar.shape:
        raise InputError(
            f"reference {ref.shape} and target {tar.shape} images differ in size; MIM "
            "needs images from one camera model (crop or pad them to one size)"
        )
    pts = as_points(points_xy, 2, "points_xy")
    roi = _reference_roi(ref, roi)
    if matches is None:
        if reference_features is not None:
            _check_features(reference_features, ref, roi, s)
        matches = _start_matches(ref, tar, roi, roi_target, s, reference_features)
    if len(matches) < s.min_matches:
        raise DegenerateInputError(
            f"only {len(matches)} SIFT matches between the reference and the target (need "
            f"{s.min_matches}); check that the images overlap, show texture and share handedness"
        )
    keep = normalized_median_test(
        matches.xy_reference, matches.disparity, threshold=s.median_threshold
    )
    frame = _Frame(roi, s.control_points, s.polar_center_px, s.periodic_x_px)
    fld, inl = frame.fit(matches.xy_reference[keep], matches.disparity[keep], s)
    sift_outliers = int(len(matches) - inl.sum())
    coeffs = ndimage.spline_filter(tar, order=s.interpolation_order, mode="mirror")
    dic = replace(s.dic, seed="none")
    diags = []
    w_prev = frame.evaluate(fld, pts)
    result = None
    for it in range(1, s.max_iterations + 1):
        morphed, covered = _morph(
            coeffs, frame, fld, roi, s.interpolation_order, dic.subset_size_px // 2 + 3
        )
        res = correlate(ref, morphed, pts, settings=dic, roi=roi, guess=np.zeros((len(pts), 2)))
        x_m = res.displaced_xy
        x_t = x_m + frame.evaluate(fld, x_m)
        delta = np.linalg.norm(x_m - pts, axis=1)
        status = np.asarray(res.status).copy()
        status[(status == Status.CONVERGED) & ~np.all(np.isfinite(x_t), axis=1)] = Status.NO_START
        status[(status == Status.CONVERGED) & (delta > s.max_residual_px)] = Status.DIVERGED
        ok = status == Status.CONVERGED
        rms = float(np.sqrt(np.mean(delta[ok] ** 2))) if ok.any() else np.inf
        result = (x_t, ok, res.zncc, status, delta, fld)
        if ok.sum() < s.min_matches:
            diags.append(
                IterationDiagnostics(it, rms, float(ok.mean()), np.inf, _reject_counts(status))
            )
            break
        new_fld, _ = frame.fit(pts[ok], (x_t - pts)[ok], s)
        w_new = frame.evaluate(new_fld, pts)
        both = ok & np.all(np.isfinite(w_new), axis=1) & np.all(np.isfinite(w_prev), axis=1)
        change = float(np.sqrt(np.mean(np.sum((w_new - w_prev)[both] ** 2, axis=1))))
        diags.append(
            IterationDiagnostics(it, rms, float(ok.mean()), change, _reject_counts(status))
        )
        if rms < s.tolerance_px or change < s.field_change_px:
            break
        fld, w_prev = new_fld, w_new
    x_t, ok, zncc, status, delta, fld = result
    x_t = np.where(ok[:, None], x_t, np.nan)
    return Correspondence(
        pts,
        x_t,
        ok,
        np.asarray(zncc),
        status,
        delta,
        fld,
        tuple(diags),
        len(matches),
        sift_outliers,
    )


def match_views(
    reference,
    targets,
    points_xy,
    *,
    roi=None,
    roi_targets=None,
    settings: MorphSettings | None = None,
    reference_features: ReferenceFeatures | None = None,
) -> list[Correspondence]:
    """Match one reference image and grid into several targets, each directly from the reference.

    The reference's SIFT features are computed once (or ``reference_features`` are used, see
    :func:`reference_features`) and shared by all targets.
    """
    rois = roi_targets if roi_targets is not None else [None] * len(targets)
    s = settings or MorphSettings()
    ref = as_grey_float(reference)
    feats = reference_features
    if feats is None and len(targets):
        feats = _features_of(ref, _reference_roi(ref, roi), s)
    return [
        match_image(ref, t, points_xy, roi=roi, roi_target=r, settings=s,
                    reference_features=feats)
        for t, r in zip(targets, rois, strict=False)
    ]
