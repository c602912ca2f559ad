"""Automatic ROI on each rig's digital-twin images, against the renderer's ground truth.

Must show (issue #11): the automatic ROI contains no background pixel and covers at least 95 % of
the true sample region minus half a subset (the true region eroded by half a subset). The true
region of a view is the set of pixels whose centre ray hits the sample through that view
(``object_id == 0`` and, for the cone and biprism rigs, ``view_id`` == the view).
Run with ``-s`` to see the coverage per rig.
"""

import numpy as np
import pytest

from panodic.dic.roi import erode_for_subsets
from panodic.errors import InputError
from panodic.io.roi_files import read_roi_masks, roi_file_name, write_roi_masks, write_roi_overlay
from panodic.rigs import BiprismRig, ConicalRig, SurroundRig
from panodic.rigs.roi import auto_roi, auto_roi_for_rig, geometric_region
from panodic.synth.fastcam import fast
from panodic.synth.render import Scene, render
from panodic.synth.scenes import make_sample, rig_fixtures

SCALE = 0.12  # 392 x 294 px images, the rigs' own fields of view
SUBSET = 11  # px: about 3 speckles of 3 px
MIN_COVERAGE = 0.95  # issue #11

RIGS = {"conical": ConicalRig, "biprism": BiprismRig, "surround": SurroundRig}


@pytest.fixture(scope="module")
def twin():
    """Per rig: (rig, camera index, sample, RenderResult) of one reference image."""
    out = {}

    def get(kind):
        if kind not in out:
            rig = RIGS[kind]().scaled(SCALE)
            cam = 0 if kind == "conical" else 1  # cone camera 1: the x-flipped fold-mirror path
            obj = make_sample(rig, speckle_px=3.0)
            res = render(rig.views(fast)[cam], Scene((obj, *rig_fixtures(rig))), supersample=2,
                         noise_sigma=0.005, bit_depth=8, exclusive_views=rig.views_exclusive)
            out[kind] = (rig, cam, obj, res)
        return out[kind]

    return get


def _sample_extent(obj):
    b = obj.bounding_points()
    return float(np.hypot(b[:, 0], b[:, 1]).max()), (float(b[:, 2].min()), float(b[:, 2].max()))


def _score(mask, truth):
    target = erode_for_subsets(truth, SUBSET)
    background = int((mask & ~truth).sum())
    coverage = float((mask & target).sum() / target.sum())
    return background, coverage, int(target.sum())


@pytest.mark.parametrize("kind", ["conical", "biprism", "surround"])
def test_auto_roi_has_no_background_and_covers_the_sample(twin, kind):
    rig, cam, obj, res = twin(kind)
    views = [0, 1] if kind == "biprism" else [None]
    kw = {}
    if kind == "conical":  # the nominal sample extent, as a pDIC configuration gives it
        radius, z_range = _sample_extent(obj)
        kw = {"sample_radius_mm": radius, "sample_z_range_mm": z_range}
    for half in views:
        roi = auto_roi(res.image, subset_size_px=SUBSET, rig=rig, camera_index=cam, half=half,
                       **kw)
        truth = res.object_id == 0
        if kind != "surround":
            truth &= res.view_id == (half or 0)
        background, coverage, n_target = _score(roi.mask, truth)
        label = kind if half is None else f"{kind} half {half}"
        print(f"\nauto ROI {label}: {res.image.shape[1]}x{res.image.shape[0]} px, subset "
              f"{SUBSET} px: background pixels {background}, coverage {100 * coverage:.2f} % "
              f"of {n_target} px (true region minus half a subset)")
        assert roi.source == f"image+{kind}"
        assert background == 0
        assert coverage >= MIN_COVERAGE
        # the mask is the region eroded by half a subset, the region lies in the geometry
        assert np.array_equal(roi.mask, erode_for_subsets(roi.region, SUBSET))
        assert not (roi.region & ~roi.allowed).any()


def test_cone_annulus_geometry_excludes_direct_view_and_dots(twin):
    rig, cam, obj, res = twin("conical")
    allowed = geometric_region(rig, cam)
    # every pixel that sees anything through the cone mirror is in the annulus, nothing else
    via_mirror = res.view_id == 0
    assert np.array_equal(allowed, via_mirror)
    roi = auto_roi(res.image, subset_size_px=SUBSET, rig=rig, camera_index=cam)
    # without the sample extent: still nothing of the direct view (the dots, the sample's end)
    assert not (roi.mask & (res.view_id != 0)).any()
    assert roi.mask[(res.object_id == 0) & (res.view_id == 0)].mean() > 0.8
    # image-only: the textured dot band comes in, which the geometry removes
    plain = auto_roi(res.image, subset_size_px=SUBSET)
    assert plain.source == "image" and (plain.mask & (res.object_id == 1)).any()


def test_biprism_halves_are_split_and_written_as_editable_pngs(twin, tmp_path):
    rig, cam, obj, res = twin("biprism")
    masks = auto_roi_for_rig(rig, {f"cam{cam + 1}": res.image}, SUBSET)
    assert set(masks) == {("cam2", 0), ("cam2", 1)}
    left, right = masks[("cam2", 0)], masks[("cam2", 1)]
    assert not (left & right).any()
    assert np.nonzero(left)[1].max() < np.nonzero(right)[1].min()
    for half, m in ((0, left), (1, right)):
        assert not (m & ~((res.object_id == 0) & (res.view_id == half))).any()
    paths = write_roi_masks(tmp_path, masks)
    assert paths[("cam2", 0)].name == "roi_cam2_half0.png" == roi_file_name(("cam2", 0))
    back = read_roi_masks(tmp_path, masks, shape=res.image.shape)
    for key in masks:
        assert np.array_equal(back[key], masks[key])
    overlay = write_roi_overlay(tmp_path / "overlay.png", res.image, left)
    assert overlay.stat().st_size > 0
    with pytest.raises(InputError, match="unknown camera"):
        auto_roi_for_rig(rig, {"cam9": res.image}, SUBSET)
    with pytest.raises(InputError, match="does not match"):
        auto_roi(res.image[:-2], subset_size_px=SUBSET, rig=rig, camera_index=cam, half=0)


def test_surround_roi_for_every_camera_by_index(twin):
    rig, cam, obj, res = twin("surround")
    masks = auto_roi_for_rig(rig, {cam: res.image}, SUBSET)
    assert list(masks) == [cam] and roi_file_name(cam) == f"roi_cam{cam + 1}.png"
    assert not (masks[cam] & (res.object_id != 0)).any()


def test_run_reads_edited_masks_instead_of_recomputing(twin, tmp_path):
    from panodic.io.roi_files import load_or_make_rois, write_roi_mask

    rig, cam, obj, res = twin("biprism")
    images = {cam: res.image}
    masks, source = load_or_make_rois(rig, images, SUBSET, tmp_path / "roi")
    assert source == "auto" and set(masks) == {(cam, 0), (cam, 1)}
    assert (tmp_path / "roi" / f"overlay_roi_cam{cam + 1}_half0.png").is_file()
    edited = masks[(cam, 0)].copy()
    edited[: edited.shape[0] // 2] = False  # the user trims the left half's mask
    assert 0 < edited.sum() < masks[(cam, 0)].sum()
    write_roi_mask(tmp_path / "roi" / roi_file_name((cam, 0)), edited)
    again, source = load_or_make_rois(rig, images, SUBSET, tmp_path / "roi")
    assert source == "files"
    assert np.array_equal(again[(cam, 0)], edited)
    assert np.array_equal(again[(cam, 1)], masks[(cam, 1)])


def test_a_view_gives_the_same_roi_as_the_rig(twin):
    rig, cam, obj, res = twin("biprism")
    view = rig.views()[cam][1]
    by_view = auto_roi(res.image, subset_size_px=SUBSET, view=view)
    by_rig = auto_roi(res.image, subset_size_px=SUBSET, rig=rig, camera_index=cam, half=1)
    assert by_view.source == "image+view"
    assert np.array_equal(by_view.mask, by_rig.mask)
    with pytest.raises(InputError, match="either view= or rig="):
        auto_roi(res.image, subset_size_px=SUBSET, view=view, rig=rig)
    with pytest.raises(InputError, match="half must be 0"):
        auto_roi(res.image, subset_size_px=SUBSET, rig=rig, camera_index=cam, half=2)
