"""Rigs through the renderer: biprism split views, the pDIC annulus, ground truth, bad setups."""

import math

import numpy as np
import pytest

from panodic.errors import InputError
from panodic.rigs import BiprismRig, ConicalRig, SurroundRig
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, render
from panodic.synth.samples import cylinder
from panodic.synth.scenes import make_sample
from panodic.synth.targets import cone_dot_band
from panodic.synth.texture import SpeckleTexture

REPROJ_PX = 1e-6  # issue #4: GT point of a pixel projected back through its view


def test_biprism_post_shows_two_split_views_with_exact_ground_truth():
    rig = BiprismRig().scaled(0.08)  # 261 x 196 px, same field of view
    post = make_sample(rig, "post", speckle_px=3.0)
    views = rig.views(fast)[0]
    res = render(views, Scene((post,)), supersample=2, exclusive_views=True)
    plain = render(views, Scene((post,)), supersample=2)  # same image, more work
    assert np.array_equal(res.image, plain.image) and np.array_equal(res.view_id, plain.view_id)
    on_post = res.mask
    rows, cols = np.nonzero(on_post)
    vid = res.view_id[rows, cols]
    assert set(np.unique(vid)) == {0, 1}
    # the two images of the post are separated: view 0 left of the corner-edge line, view 1 right
    assert cols[vid == 0].max() < cols[vid == 1].min()
    assert min((vid == 0).sum(), (vid == 1).sum()) > 0.4 * len(vid)
    for k in (0, 1):
        sel = vid == k
        xy, ok = views[k].project(res.points[rows[sel], cols[sel]])
        assert ok.all()
        err = np.abs(xy - np.column_stack([cols[sel], rows[sel]])).max()
        assert err <= REPROJ_PX, f"view {k}: {err} px"
    np.testing.assert_allclose(post.point_at(res.material[rows, cols]), res.points[rows, cols],
                               atol=1e-9)


def test_cone_rig_shows_the_panoramic_annulus_with_known_material_points():
    rig = ConicalRig().scaled(0.1)
    art = make_sample(rig, "artery", speckle_px=3.0)
    band = cone_dot_band(rig.half_angle_rad, rig.dot_band_h_range_mm, rig.dot_rings,
                         rig.dots_per_ring, rig.dot_diameter_mm)
    views = rig.views(fast)[1]  # camera 2 (unflipped)
    res = render(views, Scene((art, band)), supersample=1)
    ann = (res.object_id == 0) & (res.view_id == 0)
    rows, cols = np.nonzero(ann)
    w, h = rig.lens.image_size
    dx, dy = cols - 0.5 * (w - 1), rows - 0.5 * (h - 1)
    radius = np.hypot(dx, dy)
    # an annulus: every azimuth is covered, with a hole in the middle
    hist, _ = np.histogram(np.arctan2(dy, dx), bins=36, range=(-math.pi, math.pi))
    assert hist.min() > 0
    assert radius.min() > 0.1 * min(w, h) * 0.5
    # the dots lie outside the annulus
    dots = (res.object_id == 1)
    assert np.hypot(*np.nonzero(dots)[::-1] - np.array([[0.5 * (w - 1)], [0.5 * (h - 1)]])).min() \
        > np.percentile(radius, 95)
    # true material point of every annulus pixel: finite and on the sample
    m = res.material[rows, cols]
    assert np.isfinite(m).all()
    np.testing.assert_allclose(art.point_at(m), res.points[rows, cols], atol=1e-9)
    pick = np.random.default_rng(0).choice(len(rows), 200, replace=False)
    xy, ok = views[0].project(res.points[rows[pick], cols[pick]])
    assert ok.mean() > 0.98
    err = np.abs(xy[ok] - np.column_stack([cols[pick], rows[pick]])[ok]).max()
    assert err <= REPROJ_PX


def test_fold_mirror_flips_camera_1():
    rig = ConicalRig().scaled(0.05)
    virtual = rig.virtual_cameras()[0]
    w = rig.lens.image_size[0]
    xy = np.array([[10.0, 7.0], [30.0, 20.0]])
    d_virtual = virtual.ray_directions(np.column_stack([w - 1 - xy[:, 0], xy[:, 1]]))
    d_real = rig._camera_like(0, lambda c: c).ray_directions(xy)
    np.testing.assert_allclose(d_real, d_virtual, atol=1e-12)


def test_sample_that_does_not_fit_in_the_bath_is_refused():
    rig = BiprismRig().scaled(0.05)
    big = cylinder(55.0, 80.0, SpeckleTexture(1.0))
    with pytest.raises(InputError, match="does not fit in the bath"):
        rig.check_sample(big.bounding_points(), "big")
    with pytest.raises(InputError, match="does not fit inside the cone"):
        ConicalRig().scaled(0.05).check_sample(cylinder(5.0, 8.0, SpeckleTexture(1.0))
                                               .bounding_points())


def test_camera_that_cannot_see_the_sample_is_named():
    rig = SurroundRig(camera_height_mm=400.0).scaled(0.05)
    post = cylinder(6.35, 80.0, SpeckleTexture(1.0))
    with pytest.raises(InputError, match="camera 1 cannot see the sample 'post'.*camera_height_mm"):
        rig.check_sample(post.bounding_points(), "post")
    with pytest.raises(InputError, match="distance_mm"):
        BiprismRig(distance_mm=50.0)


def test_speckle_below_one_pixel_names_the_parameter():
    rig = SurroundRig().scaled(0.05)
    post = make_sample(rig, "post", speckle_px=0.5)
    with pytest.raises(InputError, match="dot_size_mm.*0\\.[0-9]+ px"):
        render(rig.views(fast)[0], Scene((post,)), supersample=1)


@pytest.mark.parametrize("rig", [ConicalRig(tilt_deg=0.8), BiprismRig(wall_thickness_mm=6.0),
                                 SurroundRig(n_cameras=5)])
def test_rig_description_round_trips_through_json(rig):
    import json

    from panodic.camera import Camera
    from panodic.rigs import rig_from_dict

    d = json.loads(json.dumps(rig.scaled(0.5).to_dict()))
    back = rig_from_dict(d)
    assert back == rig.scaled(0.5)
    for cam_d, cam in zip(d["cameras"], back.cameras(), strict=True):
        np.testing.assert_allclose(Camera.from_dict(cam_d).projection_matrix,
                                   cam.projection_matrix, atol=1e-9)


def test_biprism_bath_error_round_trip_and_as_built_views():
    """BiprismRig.bath_error: bath() stays nominal, as_built_bath() moves it; to_dict/from_dict
    keep the error; views(as_built=True) image a point elsewhere than the nominal views."""
    from panodic.rigs.biprism import BathError

    rig = BiprismRig(bath_error=BathError()).scaled(0.1)
    assert rig.bath().wall_thickness_mm == 5.0
    built = rig.as_built_bath()
    assert abs(built.wall_thickness_mm - 4.93) < 1e-12 and built.yaw_rad > 0
    again = BiprismRig.from_dict(rig.to_dict())
    assert again.bath_error == rig.bath_error and rig.nominal().bath_error is None
    assert "bath_error" not in rig.nominal().to_dict()
    p = np.array([[5.0, 3.0, 2.0]])  # seen through camera 1's left half
    a, ok_a = rig.views()[0][0].project(p)
    b, ok_b = rig.views(as_built=True)[0][0].project(p)
    e, ok_e = rig.empty_bath_views(as_built=True)[0][0].project(p)
    assert ok_a.all() and ok_b.all() and ok_e.all()
    # px at 2.3 mm/px: the 0.35 / -0.25 mm offset and 0.35 deg yaw move the image ~0.1 px
    assert np.abs(a - b).max() > 0.05
    assert np.abs(e - b).max() > 1.0  # px: air instead of water inside (~30 px)
