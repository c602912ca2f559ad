"""Model-free refraction correction that holds across the working volume: one ray per pixel.

The paper's warp (:mod:`panodic.calib.warp`) moves each pixel by a 2-D field fitted on one
calibration surface; a camera looking through a flat wall is not central, so the correction a pixel
needs depends on the depth of the point it sees, and the warp is exact only at the surface it was
fitted on. Behind a flat wall every pixel still sees along one straight line in the liquid, so a
half-view is exactly a smooth field of lines (a generalised, "raxel" camera). With the speckled
prism imaged at two or more positions (moved by the stage by known amounts), each pixel sees
control points at several depths and its line is determined; no bath model is used.

Two formulations of the same line field, both linear least-squares fits of tensor cubic B-splines
``F(p) = F0(p) + t F1(p)`` in a depth coordinate ``t`` (:func:`fit_depth_linear_field`):

``"rays"`` (:class:`RayFieldView`)
    Object space: in a frame ``(u, v, w)`` of the view (``w`` from the DLT centre towards the
    control points, origin at their centroid), the line of pixel ``p`` crosses the plane at depth
    ``s`` at lateral position ``a(p) + s b(p)``; ``a`` and ``b`` are the DLT's line plus spline
    corrections, fitted to the control points' lateral offsets in mm (a two-plane ray model).
``"depth_warp"`` (:class:`DepthWarpView`)
    Image space, the paper's warp made depth-dependent: the DLT pixel of a point ``X`` seen at
    ``p`` is ``p + d0(p) + κ(X) d1(p)`` with ``κ = w_ref / w(X) - 1`` and ``w`` the DLT depth.
    A DLT maps a line to a line with a pixel that is affine in inverse depth, so this correction
    is exact for straight liquid rays; for a pixel it is solved together with the triangulation
    in closed form: the two equations are two planes, whose intersection is the pixel's ray.

Both views implement ``rays`` / ``project`` (the rest of panodic triangulates with them as with any
view). :func:`fit_ray_views` fits every half-view of a rig; the biprism rig's ``calibration.method
= "rays"`` / ``"depth_warp"`` uses them (:mod:`panodic.pipelines.biprism_rays`);
``benchmarks/biprism_ray_correction.py`` compares both with the paper's warp and Snell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from panodic._util import as_points, normalize
from panodic.camera.dlt import DLTCamera, estimate_dlt
from panodic.errors import CalibrationError, DegenerateInputError, PanodicError
from panodic.morph.field import Axis, SplineField, active_from_mask
from panodic.optics.rays import RayBundle

__all__ = ["RAY_MODELS", "RayFieldView", "DepthWarpView", "RayFit", "fit_depth_linear_field",
           "fit_ray_view", "ray_view_from_dict", "fit_ray_views"]

#: The model-free formulations of :func:`fit_ray_view`.
RAY_MODELS = ("rays", "depth_warp")


# ----------------------------------------------------------------------------- the fit
def _design(axis_x: Axis, axis_y: Axis, xy: np.ndarray):
    ix, bx = axis_x.basis(xy[:, 0])
    iy, by = axis_y.basis(xy[:, 1])
    cols = (iy[:, :, None] * axis_x.n + ix[:, None, :]).reshape(len(xy), 16)
    vals = (by[:, :, None] * bx[:, None, :]).reshape(len(xy), 16)
    return cols, vals


def _second_differences(nx: int, ny: int, active: np.ndarray) -> sparse.csr_matrix:
    """Rows of second differences along x and y between active control points (flat index)."""
    grid = np.arange(nx * ny).reshape(ny, nx)
    trip = [np.stack([grid[:, :-2], grid[:, 1:-1], grid[:, 2:]], -1).reshape(-1, 3),
            np.stack([grid[:-2], grid[1:-1], grid[2:]], -1).reshape(-1, 3)]
    trip = np.concatenate(trip)
    trip = trip[active.ravel()[trip].all(axis=1)]
    rows = np.repeat(np.arange(len(trip)), 3)
    vals = np.tile([1.0, -2.0, 1.0], len(trip))
    return sparse.csr_matrix((vals, (rows, trip.ravel())), shape=(len(trip), nx * ny))


def fit_depth_linear_field(xy_px, depth, values, axis_x: Axis, axis_y: Axis, *, active=None,
                           weights=None, smoothing: float = 1e-4, depth_smoothing: float = 1e-2,
                           reject_mad: float = 4.0, floor: float = 0.0,
                           max_rounds: int = 8) -> tuple[SplineField, np.ndarray]:
    """Robust least-squares fit of ``values ≈ F0(p) + depth · F1(p)`` (tensor cubic B-splines).

    Parameters
    ----------
    xy_px : (N, 2) float array, px
        Where each value was measured.
    depth : (N,) float array
        The depth coordinate of each value (dimensionless, of order 1 over the data).
    values : (N, C) float array
        The measured values (mm or px).
    axis_x, axis_y : Axis
        The spline axes over the pixel domain.
    active : (ny, nx) bool array, optional
        Control points that are unknowns (others NaN in the result).
    smoothing, depth_smoothing : float
        Second-difference penalties of ``F0`` and ``F1`` relative to the mean data weight per
        control point. ``F1`` (how the correction changes with depth) is the smoother one: it is
        determined only where a pixel sees points at several depths.
    reject_mad, floor : float
        Residual norms above ``median + reject_mad · MAD`` (never below ``floor``, in the values'
        unit) are outliers; refit until the inlier set is stable.

    Returns
    -------
    field : SplineField with ``2 C`` components ``(F0, F1)``
    inliers : (N,) bool
    """
    xy = as_points(xy_px, 2, "xy_px")
    t = np.asarray(depth, float).reshape(-1)
    vals = np.asarray(values, float).reshape(len(xy), -1)
    nx, ny = axis_x.n, axis_y.n
    n = nx * ny
    act = np.ones((ny, nx), bool) if active is None else np.asarray(active, bool)
    w0 = np.ones(len(xy)) if weights is None else np.asarray(weights, float).reshape(-1)
    cols, bv = _design(axis_x, axis_y, xy)
    rows = np.repeat(np.arange(len(xy)), 32)
    data = np.concatenate([bv, bv * t[:, None]], axis=1).ravel()
    design = sparse.csr_matrix((data, (rows, np.concatenate([cols, cols + n], 1).ravel())),
                               shape=(len(xy), 2 * n))
    flat = np.concatenate([act.ravel(), act.ravel()])
    idx = np.flatnonzero(flat)
    diff = _second_differences(nx, ny, act)
    penalty = sparse.block_diag([smoothing * (diff.T @ diff),
                                 depth_smoothing * (diff.T @ diff)]).tocsc()
    inlier = (w0 > 0) & np.all(np.isfinite(vals), axis=1) & np.isfinite(t)
    for _ in range(max_rounds):
        if inlier.sum() < 10:
            raise DegenerateInputError(f"only {int(inlier.sum())} consistent control points "
                                       "remain for the ray-field fit")
        w = np.where(inlier, w0, 0.0)
        dw = (sparse.diags(w) @ design).tocsr()
        normal = (design.T @ dw).tocsc()
        rhs = dw.T @ np.where(inlier[:, None], vals, 0.0)
        scale = max(normal.diagonal()[:n][act.ravel()].mean(), 1e-12)
        a = (normal + scale * penalty)[idx][:, idx]
        diag = a.diagonal()
        empty = diag < 1e-9 * scale
        if empty.any():  # control points no datum or penalty reaches stay at 0
            a = a + sparse.diags(np.where(empty, scale * 1e-6, 0.0))
        try:
            sol = splinalg.splu(a.tocsc()).solve(np.ascontiguousarray(rhs[idx]))
        except RuntimeError:
            raise DegenerateInputError("the ray-field fit is singular: too few control points "
                                       "for its knots") from None
        coef = np.zeros((2 * n, vals.shape[1]))
        coef[idx] = sol
        resid = np.linalg.norm(design @ coef - vals, axis=1)
        ok = inlier & np.isfinite(resid)
        med = np.median(resid[ok])
        mad = 1.4826 * np.median(np.abs(resid[ok] - med))
        new = (w0 > 0) & np.isfinite(resid) & (resid <= max(med + reject_mad * mad, floor))
        if np.array_equal(new, inlier):
            break
        inlier = new
    out = np.full((n, 2 * vals.shape[1]), np.nan)
    c = vals.shape[1]
    out[act.ravel(), :c] = coef[:n][act.ravel()]
    out[act.ravel(), c:] = coef[n:][act.ravel()]
    return SplineField(axis_x, axis_y, out.reshape(ny, nx, 2 * c)), inlier


# ----------------------------------------------------------------------------- JSON forms
def _field_to_dict(f: SplineField) -> dict:
    coef = np.asarray(f.coef)
    return {"axis_x": [f.axis_x.lo, f.axis_x.hi, f.axis_x.n],
            "axis_y": [f.axis_y.lo, f.axis_y.hi, f.axis_y.n],
            "coef_shape": list(coef.shape),
            "coef": [None if not np.isfinite(v) else float(v) for v in coef.ravel()]}


def _field_from_dict(d: dict) -> SplineField:
    coef = np.array([np.nan if v is None else v for v in d["coef"]], float)
    return SplineField(Axis(*d["axis_x"]), Axis(*d["axis_y"]),
                       coef.reshape(tuple(d["coef_shape"])))


def ray_view_from_dict(d: dict, name: str = ""):
    """A :class:`RayFieldView` or :class:`DepthWarpView` from its ``to_dict()`` form.

    Raises CalibrationError naming the view when a key is missing or a value is wrong.
    """
    try:
        cam = DLTCamera(np.asarray(d["P"], float), tuple(d["image_size"]), name)
        field = _field_from_dict(d["field"])
        if d["model"] == "rays":
            return RayFieldView(cam, np.asarray(d["origin_mm"], float),
                                np.asarray(d["frame"], float), float(d["depth_scale_mm"]),
                                field, name)
        if d["model"] == "depth_warp":
            return DepthWarpView(cam, float(d["w_ref_mm"]), float(d["depth_scale"]), field, name)
        raise ValueError(f"unknown model {d['model']!r}")
    except (KeyError, TypeError, ValueError, PanodicError) as exc:
        raise CalibrationError(f"the calibration's ray view {name!r} is incomplete or wrong "
                               f"({exc}); recalibrate with `panodic calibrate rig`") from None


# ----------------------------------------------------------------------------- formulation "rays"
@dataclass(frozen=True, eq=False)
class RayFieldView:
    """A half-view as a field of liquid rays (two-plane model about the view's frame).

    ``origin`` (3,) mm and ``frame`` (3, 3) rows ``u, v, w``: the line of pixel ``p`` crosses
    the plane ``(X - origin)·w = s`` at lateral coordinates ``a(p) + s b(p)`` (mm), where
    ``a, b`` are those of ``camera``'s (DLT) line plus ``field = (δa, δb · depth_scale_mm)``.
    """

    camera: DLTCamera
    origin: np.ndarray
    frame: np.ndarray
    depth_scale_mm: float
    field: SplineField
    name: str = ""

    @property
    def image_size(self) -> tuple[int, int]:
        return self.camera.image_size

    @property
    def center(self) -> np.ndarray:
        return self.camera.center

    def to_dict(self) -> dict:
        return {"model": "rays", "P": np.asarray(self.camera.P).tolist(),
                "image_size": list(self.image_size), "origin_mm": self.origin.tolist(),
                "frame": np.asarray(self.frame).tolist(), "depth_scale_mm": self.depth_scale_mm,
                "field": _field_to_dict(self.field)}

    def _line(self, xy: np.ndarray):
        """(a, b) (N, 2) each: the lines of pixels ``xy`` in the view frame (NaN off support)."""
        c = self.camera.center - self.origin
        r = self.camera.ray_directions(xy)
        cs, cl = c @ self.frame[2], c @ self.frame[:2].T
        rs = r @ self.frame[2]
        b = (r @ self.frame[:2].T) / rs[:, None]
        a = cl[None, :] - cs * b
        f = self.field(xy)
        return a + f[:, :2], b + f[:, 2:] / self.depth_scale_mm

    def rays(self, xy_px) -> RayBundle:
        xy = as_points(xy_px, 2, "xy_px")
        a, b = self._line(xy)
        u, v, w = self.frame
        o = self.origin + a[:, :1] * u + a[:, 1:] * v
        d = w + b[:, :1] * u + b[:, 1:] * v
        ok = np.all(np.isfinite(o), axis=1) & np.all(np.isfinite(d), axis=1)
        return RayBundle(np.where(ok[:, None], o, 0.0),
                         normalize(np.where(ok[:, None], d, w)), ok)

    def project(self, points_in_world, iterations: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """The pixels whose lines pass through the points (Newton from the DLT pixel)."""
        X = as_points(points_in_world, 3, "points_in_world") - self.origin
        s, lat = X @ self.frame[2], X @ self.frame[:2].T
        p, ok = self.camera.project(X + self.origin)
        h = 0.25
        for _ in range(iterations):
            a, b = self._line(p)
            r = lat - a - s[:, None] * b
            jac = np.empty((len(p), 2, 2))
            for k in range(2):
                e = np.zeros(2)
                e[k] = h
                ap, bp = self._line(p + e)
                am, bm = self._line(p - e)
                jac[:, :, k] = ((ap + s[:, None] * bp) - (am + s[:, None] * bm)) / (2 * h)
            good = np.all(np.isfinite(r), axis=1) & np.all(np.isfinite(jac), axis=(1, 2))
            good &= np.abs(np.linalg.det(np.where(good[:, None, None], jac, np.eye(2)))) > 1e-12
            step = np.zeros_like(p)
            if good.any():
                step[good] = np.linalg.solve(jac[good], r[good][:, :, None])[:, :, 0]
            p = np.where(good[:, None], p + step, np.nan)
            if np.all(~good | (np.abs(step) < 1e-9).all(axis=1)):
                break
        ok = ok & np.all(np.isfinite(p), axis=1)
        return np.where(ok[:, None], p, np.nan), ok


# ----------------------------------------------------------------------------- "depth_warp"
@dataclass(frozen=True, eq=False)
class DepthWarpView:
    """The paper's DLT-plus-warp half-view with a warp linear in inverse depth.

    A point ``X`` (DLT depth ``w(X)``) seen at pixel ``p`` has the DLT pixel
    ``p + d0(p) + (w_ref / w(X) - 1) / depth_scale · d1(p)``; ``field = (d0, d1)`` in px.
    """

    camera: DLTCamera
    w_ref_mm: float
    depth_scale: float
    field: SplineField
    name: str = ""

    @property
    def image_size(self) -> tuple[int, int]:
        return self.camera.image_size

    @property
    def center(self) -> np.ndarray:
        return self.camera.center

    def to_dict(self) -> dict:
        return {"model": "depth_warp", "P": np.asarray(self.camera.P).tolist(),
                "image_size": list(self.image_size), "w_ref_mm": self.w_ref_mm,
                "depth_scale": self.depth_scale, "field": _field_to_dict(self.field)}

    @property
    def _P(self) -> np.ndarray:
        """P scaled so that its third row gives the metric depth along the principal axis."""
        P = self.camera.P
        sign = np.sign(np.linalg.det(P[:, :3])) or 1.0
        return sign * P / np.linalg.norm(P[2, :3])

    def depth_coordinate(self, points) -> np.ndarray:
        P = self._P
        w = np.asarray(points, float) @ P[2, :3] + P[2, 3]
        return (self.w_ref_mm / w - 1.0) / self.depth_scale

    def rays(self, xy_px) -> RayBundle:
        xy = as_points(xy_px, 2, "xy_px")
        f = self.field(xy)
        g = f[:, 2:] / self.depth_scale
        c = xy + f[:, :2] - g
        P = self._P
        n1 = P[0, :3][None] - c[:, :1] * P[2, :3][None]
        n2 = P[1, :3][None] - c[:, 1:] * P[2, :3][None]
        e1 = P[0, 3] - c[:, 0] * P[2, 3] - g[:, 0] * self.w_ref_mm
        e2 = P[1, 3] - c[:, 1] * P[2, 3] - g[:, 1] * self.w_ref_mm
        d = np.cross(n1, n2)
        d *= np.sign(d @ P[2, :3])[:, None]
        ok = np.all(np.isfinite(d), axis=1) & (np.linalg.norm(d, axis=1) > 0)
        A = np.stack([n1, n2, np.broadcast_to(P[2, :3], n1.shape)], axis=1)
        rhs = np.column_stack([-e1, -e2, np.full(len(xy), self.w_ref_mm - P[2, 3])])
        o = np.zeros((len(xy), 3))
        if ok.any():
            o[ok] = np.linalg.solve(A[ok], rhs[ok][:, :, None])[:, :, 0]
        return RayBundle(o, np.where(ok[:, None], d, P[2, :3]), ok)

    def project(self, points_in_world, iterations: int = 50) -> tuple[np.ndarray, np.ndarray]:
        X = as_points(points_in_world, 3, "points_in_world")
        q, ok = self.camera.project(X)
        kappa = self.depth_coordinate(X)[:, None]
        p = q.copy()
        for _ in range(iterations):
            f = self.field(p)
            new = q - f[:, :2] - kappa * f[:, 2:]
            done = np.all(np.abs(new - p) < 1e-10, axis=1)
            p = new
            if np.all(done | ~np.all(np.isfinite(p), axis=1)):
                break
        ok = ok & np.all(np.isfinite(p), axis=1)
        return np.where(ok[:, None], p, np.nan), ok


# ----------------------------------------------------------------------------- calibration
@dataclass(frozen=True)
class RayFit:
    """One half-view's model-free ray calibration.

    view : RayFieldView | DepthWarpView
    dlt_rms_px : float, the plain DLT's RMS on all control points (how far from central)
    residual_rms : float, RMS fit residual of the inliers (mm for "rays", px for "depth_warp")
    depth_range_mm : float, spread (5-95 %) of the control points' depths along the view
    inliers : (N,) bool
    """

    view: object
    dlt_rms_px: float
    residual_rms: float
    depth_range_mm: float
    inliers: np.ndarray


def _frame(center: np.ndarray, points: np.ndarray):
    origin = points.mean(axis=0)
    w = normalize((origin - center)[None])[0]
    u = np.cross(w, [0.0, 0.0, 1.0])
    if np.linalg.norm(u) < 1e-6:
        u = np.cross(w, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    return origin, np.vstack([u, np.cross(w, u), w])


def fit_ray_view(xy_px, points_mm, image_size, *, model: str = "rays", region_px=None,
                 control_points: tuple[int, int] | None = None, smoothing: float = 1e-4,
                 depth_smoothing: float = 1e-2, name: str = "") -> RayFit:
    """Calibrate one half-view from control points at several depths (no bath model).

    Parameters
    ----------
    xy_px : (N, 2) float array, px
        Pixels of the control points in this view's in-liquid images (every prism position).
    points_mm : (N, 3) float array, mm
        Their world positions: the in-air reconstruction moved by each position's stage offset.
    image_size : (width_px, height_px)
    model : "rays" | "depth_warp"
    region_px : (M, 2) float array, optional
        Pixels of the view's half-image; only control points touching it are fitted.
    control_points : (nx, ny), optional
        Spline stiffness; default 8 per axis over the half-image (the line field of a flat wall
        is smooth; the number does not depend on the pixels: 4 per axis biases the post radius
        by 3 µm at 0.3 of the paper's pixels, 6 to 12 agree within 0.5 µm).
    """
    if model not in RAY_MODELS:
        raise CalibrationError(f"unknown ray model {model!r}; use one of {', '.join(RAY_MODELS)}")
    xy = as_points(xy_px, 2, "xy_px")
    X = as_points(points_mm, 3, "points_mm")
    if len(xy) != len(X):
        raise CalibrationError(f"{len(xy)} pixels but {len(X)} points; they must be pairs")
    if len(xy) < 50:
        raise CalibrationError(f"only {len(xy)} control points in view {name!r}; the ray field "
                               "needs at least 50 over the half-image, at two or more depths")
    try:
        dlt = estimate_dlt(X, xy, refine=True)
    except DegenerateInputError as exc:
        raise CalibrationError(f"view {name!r}: DLT on the control points failed ({exc})") from None
    cam = dlt.camera(image_size, name=name)
    region = xy if region_px is None else as_points(region_px, 2, "region_px")
    lo = np.minimum(region.min(axis=0), xy.min(axis=0)) - 1.0
    hi = np.maximum(region.max(axis=0), xy.max(axis=0)) + 1.0
    if control_points is None:
        control_points = (8, 8)
    ax, ay = Axis(lo[0], hi[0], control_points[0]), Axis(lo[1], hi[1], control_points[1])
    active = active_from_mask(ax, ay, region)
    origin, frame = _frame(cam.center, X)
    s = (X - origin) @ frame[2]
    depth_range = float(np.subtract(*np.percentile(s, [95, 5])))
    kw = {"active": active, "smoothing": smoothing, "depth_smoothing": depth_smoothing}
    if model == "rays":
        scale = max(0.5 * depth_range, 1.0)
        base = RayFieldView(cam, origin, frame, scale,
                            SplineField(ax, ay, np.zeros((ay.n, ax.n, 4))), name)
        a, b = base._line(xy)
        lateral = (X - origin) @ frame[:2].T
        resid = lateral - a - s[:, None] * b
        field, inl = fit_depth_linear_field(xy, s / scale, resid, ax, ay, floor=0.01, **kw)
        view = RayFieldView(cam, origin, frame, scale, field, name)
        r = np.linalg.norm(field(xy)[:, :2] + (s / scale)[:, None] * field(xy)[:, 2:] - resid,
                           axis=1)
    else:
        base = DepthWarpView(cam, 1.0, 1.0, SplineField(ax, ay, np.zeros((ay.n, ax.n, 4))), name)
        P = base._P
        w = X @ P[2, :3] + P[2, 3]
        w_ref = float(np.median(w))
        kappa = w_ref / w - 1.0
        scale = max(float(np.subtract(*np.percentile(kappa, [95, 5]))) * 0.5, 1e-4)
        q, _ = cam.project(X)
        disparity = q - xy
        field, inl = fit_depth_linear_field(xy, kappa / scale, disparity, ax, ay, floor=0.2,
                                            **kw)
        view = DepthWarpView(cam, w_ref, scale, field, name)
        f = field(xy)
        r = np.linalg.norm(f[:, :2] + (kappa / scale)[:, None] * f[:, 2:] - disparity, axis=1)
    rms = float(np.sqrt(np.nanmean(r[inl] ** 2)))
    return RayFit(view, float(dlt.rms_px), rms, depth_range, inl)


# ----------------------------------------------------------------------------- several views
def fit_ray_views(xy_per_view, points_per_view, positions_per_view, image_size, *,
                  model: str = "rays", regions=None, control_points=None,
                  min_points_per_position: int = 30) -> list[RayFit]:
    """:func:`fit_ray_view` of every half-view from the prism's control points at all positions.

    Parameters
    ----------
    xy_per_view : list of (N_j, 2) px; points_per_view : list of (N_j, 3) mm (each position's
        points where the stage put them); positions_per_view : list of (N_j,) int, the position
        index of each point
    regions : list of (M_j, 2) px per view (its half-image), optional

    Raises CalibrationError naming the view when fewer than two positions give it
    ``min_points_per_position`` points (a pixel must see points at two depths or more).
    """
    fits = []
    for j, (xy, X, pos) in enumerate(zip(xy_per_view, points_per_view, positions_per_view,
                                         strict=True)):
        counts = np.bincount(np.asarray(pos, int))
        n_pos = int((counts >= min_points_per_position).sum())
        if n_pos < 2:
            raise CalibrationError(
                f"view {j} (camera {j // 2 + 1}, {'left' if j % 2 == 0 else 'right'} half): the "
                f"prism was matched at {n_pos} position(s); the {model} model needs two or more "
                "(the prism moved by the stage across the view)")
        fits.append(fit_ray_view(xy, X, image_size, model=model,
                                 region_px=None if regions is None else regions[j],
                                 control_points=control_points, name=f"view{j}"))
    return fits
