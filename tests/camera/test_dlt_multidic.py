"""DLT on real data: MultiDIC's cylindrical dot target seen by two cameras of its 360-degree ring.

Ground truth: the 3-D dot coordinates of the target (radius 57 mm). Reference results: MultiDIC's
11 DLT parameters per camera and its reconstruction of the 100 dots both cameras see (RMS 3-D error
0.0598 mm). See ../shared/data/MANIFEST.md, section multidic/.
"""

import numpy as np
import pytest

from panodic.camera import DLTCamera, estimate_dlt, triangulate_dlt

SIZE = (2464, 3280)
COLUMNS = {201: range(3, 10), 202: range(5, 13)}  # 1-based grid columns each camera sees
SHARED = range(5, 10)


def _load(path, name):
    return np.loadtxt(path / name, delimiter=",", comments="#")


@pytest.fixture(scope="module")
def multidic(shared_data):
    d = shared_data("multidic", "exported_text")
    grid = _load(d, "calibrationObject_P3d_20x14x3.csv").reshape(20, 14, 3)
    out = {"grid": grid, "dir": d}
    for cam, cols in COLUMNS.items():
        xy = _load(d, f"DLT_cam{cam}_imageCentroids.csv")  # column-major over the listed columns
        out[cam] = {
            "pts": np.concatenate([grid[:, c - 1] for c in cols]),
            "xy": xy.reshape(len(cols), 20, 2),
            "L": np.loadtxt(d / f"DLT_cam{cam}_params.txt", comments="#"),
        }
    return out


def _shared_xy(data, cam):
    first = COLUMNS[cam].start
    return np.concatenate([data[cam]["xy"][c - first] for c in SHARED])


def _rms(a, b):
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


@pytest.mark.parametrize("cam", [201, 202])
def test_reprojection_no_worse_than_multidic(multidic, cam):
    d = multidic[cam]
    xy = d["xy"].reshape(-1, 2)
    ours = estimate_dlt(d["pts"], xy)
    theirs = DLTCamera.from_L(d["L"], SIZE)
    theirs_rms = _rms(theirs.project(d["pts"])[0], xy)
    # measured: 0.36737 vs 0.36739 px (201), 0.32244 vs 0.32247 px (202); LM minimises exactly
    # this figure while MultiDIC minimises the algebraic error, so ours can only be lower
    assert ours.rms_px <= theirs_rms + 1e-9
    assert ours.rms_px < 0.4  # px; dot-centroid noise of this real target
    # both are fits to the same data: the camera centres agree to 0.1 mm (measured 0.06 mm)
    assert np.linalg.norm(ours.camera(SIZE).center - theirs.center) < 0.1


def test_two_view_reconstruction_beats_multidic(multidic):
    gt = np.concatenate([multidic["grid"][:, c - 1] for c in SHARED])
    cams = [
        estimate_dlt(multidic[c]["pts"], multidic[c]["xy"].reshape(-1, 2)).camera(SIZE)
        for c in (201, 202)
    ]
    xys = [_shared_xy(multidic, c) for c in (201, 202)]
    pts = triangulate_dlt(cams, xys)
    ref_err = _load(multidic["dir"], "DLT_pair_reconstructErrors.csv")
    multidic_rms = float(np.sqrt(np.mean(np.sum(ref_err**2, axis=1))))  # 0.0598 mm
    # measured 0.0597 mm; the 1e-4 mm margin only absorbs platform round-off
    assert _rms(pts, gt) <= multidic_rms + 1e-4


def test_triangulation_with_multidic_parameters_reproduces_its_points(multidic):
    cams = [DLTCamera.from_L(multidic[c]["L"], SIZE) for c in (201, 202)]
    pts = triangulate_dlt(cams, [_shared_xy(multidic, c) for c in (201, 202)])
    ref = _load(multidic["dir"], "DLT_pair_reconstructPoints.csv")
    # 1e-3 mm: same linear method; MultiDIC solves the unnormalised rows (we scale P), measured
    # max difference 3.8e-4 mm
    assert np.abs(pts - ref).max() < 1e-3
