"""Model-free ray fields (calib.ray_field) against the exact Snell half-views of an as-built bath.

Model level: the pixels of known points come from the exact half-views of the biprism rig's
camera 1 through a bath built off its drawing (``BathError``: moved, turned, tilted, thinner
wall, other liquid index); the ray fields never see the bath. Control points: the faces of the
25 mm prism at three stage positions (centre, +6 mm x, +6 mm y), 1 mm apart.
"""

import numpy as np
import pytest

from panodic.calib.ray_field import RAY_MODELS, fit_ray_view, fit_ray_views, ray_view_from_dict
from panodic.calib.warp import fit_warp_view
from panodic.errors import CalibrationError
from panodic.recon.triangulate import triangulate_views
from panodic.rigs import BiprismRig
from panodic.rigs.biprism import BathError

_NORMALS = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
STAGE_MM = [(0.0, 0.0, 0.0), (6.0, 0.0, 0.0), (0.0, 6.0, 0.0)]


def _seen(view, pts, nrm, min_cos=0.25):
    xy, ok = view.project(pts)
    w, h = view.image_size
    ok &= np.all(np.isfinite(xy), axis=1)
    ok &= (xy[:, 0] >= 0) & (xy[:, 0] <= w - 1) & (xy[:, 1] >= 0) & (xy[:, 1] <= h - 1)
    r = view.rays(np.where(ok[:, None], xy, 0.0))
    ok &= r.valid & (np.sum(-r.directions * nrm, axis=1) > min_cos)
    return np.where(ok[:, None], xy, np.nan), ok


def _prism(half_mm=12.5, height_mm=12.0, step_mm=1.0):
    s = np.arange(-half_mm + step_mm / 2, half_mm, step_mm)
    z = np.arange(-height_mm / 2 + step_mm / 2, height_mm / 2, step_mm)
    S, Z = (a.ravel() for a in np.meshgrid(s, z))
    pts, nrm = [], []
    for n in _NORMALS:
        t = np.array([-n[1], n[0], 0.0])
        pts.append(half_mm * n + S[:, None] * t + Z[:, None] * [0, 0, 1.0])
        nrm.append(np.repeat(n[None], len(S), 0))
    return np.vstack(pts), np.vstack(nrm)


def _post(radius_mm=6.35, height_mm=10.0):
    phi, z = np.meshgrid(np.linspace(0, 2 * np.pi, 360, endpoint=False),
                         np.linspace(-height_mm / 2, height_mm / 2, 5))
    nrm = np.column_stack([np.cos(phi.ravel()), np.sin(phi.ravel()), np.zeros(phi.size)])
    return radius_mm * nrm + np.column_stack([np.zeros((phi.size, 2)), z.ravel()]), nrm


@pytest.fixture(scope="module")
def exact_views():
    rig = BiprismRig(bath_error=BathError()).scaled(0.3)
    return list(rig.views(as_built=True)[0])  # camera 1: its two halves


def _control(view, stages, noise_px=0.0, noise_mm=0.0, seed=0):
    rng = np.random.default_rng(seed)
    pts, nrm = _prism()
    xy, X = [], []
    for st in stages:
        q, ok = _seen(view, pts + np.asarray(st), nrm)
        xy.append(q[ok] + rng.normal(0, noise_px, (ok.sum(), 2)))
        X.append(pts[ok] + np.asarray(st) + rng.normal(0, noise_mm, (ok.sum(), 3)))
    return np.vstack(xy), np.vstack(X)


def _post_error(exact, models):
    pts, nrm = _post()
    xys, oks = zip(*(_seen(v, pts, nrm) for v in exact), strict=True)
    tri = triangulate_views(models, list(xys), list(oks))
    assert tri.valid.sum() > 100
    e = np.linalg.norm(tri.points - pts, axis=1)[tri.valid]
    radial = np.linalg.norm(tri.points[tri.valid, :2], axis=1) - 6.35
    return e, radial


@pytest.mark.parametrize("model", RAY_MODELS)
def test_three_stage_positions_give_the_liquid_rays(exact_views, model):
    fits = [fit_ray_view(*_control(v, STAGE_MM), v.image_size, model=model) for v in exact_views]
    e, radial = _post_error(exact_views, [f.view for f in fits])
    # noise-free: the spline line field (8 x 8 control points) reproduces the refracted rays of
    # a flat wall; measured max 0.47 um (rays) / 1.3 um (depth_warp), radial mean -0.2 um
    assert e.max() < 2e-3
    assert abs(radial.mean()) < 5e-4
    # the paper's warp from the centred prism alone misses the post (another depth) by tenths
    # (measured 0.58 mm mean with this camera's two halves)
    warps = [fit_warp_view(*_control(v, STAGE_MM[:1]), v.image_size).view for v in exact_views]
    e_w, _ = _post_error(exact_views, warps)
    assert e_w.mean() > 0.1


def test_ray_field_with_noisy_control_points(exact_views):
    # 0.02 px pixel noise and 0.0035 mm in-air reconstruction noise (the twin's X_air vs truth
    # at 0.3 scale), one camera's two halves only: post points 4.1 um mean, radius +1.4 um
    fits = [fit_ray_view(*_control(v, STAGE_MM, 0.02, 0.0035, seed=j), v.image_size)
            for j, v in enumerate(exact_views)]
    e, radial = _post_error(exact_views, [f.view for f in fits])
    assert e.mean() < 0.008 and abs(radial.mean()) < 0.003
    # the fit's residual is the control points' noise, lateral to the view (2 of 3 axes), mm:
    # 0.0035 mm per axis plus 0.02 px at 0.152 mm / px
    noise = np.sqrt(2 * 0.0035**2 + 2 * (0.02 * 0.1517) ** 2)
    assert fits[0].residual_rms == pytest.approx(noise, rel=0.15)


@pytest.mark.parametrize("model", RAY_MODELS)
def test_rays_and_project_are_inverse_and_survive_json(exact_views, model):
    v = exact_views[0]
    fit = fit_ray_view(*_control(v, STAGE_MM), v.image_size, model=model, name="view0")
    pts, nrm = _post()
    xy, ok = _seen(v, pts, nrm)
    again = ray_view_from_dict(fit.view.to_dict(), "view0")
    q, okq = again.project(pts[ok])
    assert okq.all()
    # px: the fit's own accuracy (noise-free), measured 0.6e-3 (rays) / 1.5e-3 (depth_warp)
    assert np.abs(q - xy[ok]).max() < 5e-3
    rays = again.rays(q)
    d = pts[ok] - rays.origins
    miss = np.linalg.norm(d - np.sum(d * rays.directions, 1)[:, None] * rays.directions, axis=1)
    assert miss.max() < 1e-6  # mm: project() finds the pixel whose ray passes the point


def test_bad_inputs_are_clear_errors(exact_views):
    v = exact_views[0]
    xy, X = _control(v, STAGE_MM)
    with pytest.raises(CalibrationError, match="unknown ray model 'plane'"):
        fit_ray_view(xy, X, v.image_size, model="plane")
    with pytest.raises(CalibrationError, match="must be pairs"):
        fit_ray_view(xy, X[:-1], v.image_size)
    with pytest.raises(CalibrationError, match="only 20 control points"):
        fit_ray_view(xy[:20], X[:20], v.image_size)
    with pytest.raises(CalibrationError, match="ray view 'v'.*incomplete"):
        ray_view_from_dict({"model": "rays"}, "v")
    # every point at one position (a pixel sees one depth): the line is not determined
    with pytest.raises(CalibrationError, match=r"view 0 \(camera 1, left half\): the prism was "
                       r"matched at 1 position\(s\); the rays model needs two or more"):
        fit_ray_views([xy], [X], [np.zeros(len(xy), int)], v.image_size)
    pos = np.repeat(np.arange(3), -(-len(xy) // 3))[:len(xy)]
    fits = fit_ray_views([xy], [X], [pos], v.image_size, model="depth_warp")
    assert len(fits) == 1 and fits[0].view.name == "view0"
