"""`panodic run` on a surround configuration: a small twin data set end to end.

Six cameras in air, 60° apart (WD 260 mm, f 7.6 mm), at 0.2 of the paper's pixels per side
(653 x 490 px, 0.24 mm/px), one ray per pixel, intrinsics from the rig description; the inflated
15 mm tube. Poses come from the dot-prism images (cameras facing one face squarely see coplanar
dots: the PnP pose without the DLT cross-check).
"""

import numpy as np
import pytest

from panodic.errors import ConfigError
from panodic.pipelines.run import run_config


@pytest.fixture(scope="module")
def surround_run(tmp_path_factory):
    from panodic.twin.configured_run import configured_twin_run

    out = tmp_path_factory.mktemp("surround_run")
    return configured_twin_run("surround", out, scale=0.2, z_range_mm=(-4.0, 4.0), n_cameras=6,
                               board_poses=0, supersample=1, log=None)


def test_configured_surround_run_against_ground_truth(surround_run):
    acc = surround_run["accuracy"]
    ref, inf = acc["states"]["ref"], acc["states"]["inflate"]
    assert acc["n_points"] > 800  # the 360° band of 8 mm from six views
    # exact pinhole cameras, 0.24 mm/px, poses of the cameras facing a face squarely from its
    # coplanar dots, neighbour views 60° apart (foreshortened 11 px subsets): 0.045 mm = 0.19 px
    # (measured 0.033 mm)
    assert ref["shape_error_mm"]["mean"] < 0.045
    assert inf["shape_error_mm"]["mean"] < 0.05
    # tracked in the foreshortened neighbour views too (measured 92 %)
    assert inf["valid_fraction"] > 0.85
    # E1 (~0.125) over the 2 mm gauge: bias below 0.003, RMS below 0.012 (measured +0.0006,
    # 0.005)
    assert abs(inf["E1_error"]["mean"]) < 0.003
    assert inf["E1_rms_error"] < 0.012
    report = surround_run["report"]
    assert report and report.endswith("report.html")


def test_surround_rig_description_of_another_rig_is_refused(surround_run, tmp_path):
    import pathlib
    import re

    src = pathlib.Path(surround_run["config"])
    text = re.sub(r'^type = "surround"', 'type = "biprism"', src.read_text(), count=1,
                  flags=re.M)
    text = re.sub(r'^directory = "[^"]*"', f'directory = "{tmp_path / "out"}"', text,
                  flags=re.M)
    cfg = src.parent / "as_biprism.toml"
    cfg.write_text(text)
    # the surround cameras read as a biprism rig's: refused before any work, naming the key
    with pytest.raises(ConfigError, match=r"rig.cameras.cam1.position_mm \[.*\] does not face "
                                          "a corner of the bath"):
        run_config(cfg, progress=False)
    assert not (tmp_path / "out").exists()


def test_unknown_demo_is_named(capsys):
    from panodic.cli.main import main

    assert main(["demo", "tripod"]) == 2
    assert "unknown demo 'tripod'; available: biprism, conical, surround, design" in (
        capsys.readouterr().err)


@pytest.mark.slow
def test_demo_surround_command_prints_the_accuracy(tmp_path, capsys):
    """`panodic demo surround --scale 0.2 --json`: twin data set (5 checkerboard poses per camera:
    Zhang intrinsics) -> panodic run -> accuracy (bounds as above, 2 x 2 rays per pixel)."""
    import json

    from panodic.cli.main import main

    assert main(["demo", "surround", "--scale", "0.2", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    inf = out["accuracy"]["states"]["inflate"]
    assert out["run"]["calibration_source"] == "new"
    assert out["accuracy"]["states"]["ref"]["shape_error_mm"]["mean"] < 0.045
    assert inf["E1_rms_error"] < 0.012 and abs(inf["E1_error"]["mean"]) < 0.003
    assert out["report"].endswith("report.html")


def test_points_not_tracked_are_missing_in_every_file(surround_run):
    # the ring runner used to keep an untracked point at its reference position with zero
    # displacement: in results.h5, VTK and CSV it looked like data, and the radius map showed
    # false dents there
    import pathlib

    import h5py

    from panodic.io.results import PointStatus

    files = surround_run["run"]["files"]
    with h5py.File(files["hdf5"]) as f:
        g = next(f["states"][k] for k in f["states"] if f["states"][k].attrs["name"] == "inflate")
        ok, status = g["valid"][()], g["status"][()]
        pts, disp = g["points"][()], g["point_fields/displacement_mm"][()]
        radius = g["point_fields/radius_mm"][()]
    assert 0 < (~ok).sum() < 0.15 * len(ok)  # some points were not tracked (measured 8 %)
    assert (status[~ok] == PointStatus.NOT_TRACKED).all() and (status[ok] == 0).all()
    assert np.isnan(pts[~ok]).all() and np.isnan(disp[~ok]).all() and np.isnan(radius[~ok]).all()
    assert np.isfinite(pts[ok]).all()
    csv = pathlib.Path(files["csv:inflate"])
    header = csv.read_text().splitlines()[0].split(",")
    data = np.genfromtxt(csv, delimiter=",", skip_header=1)
    assert data[:, header.index("valid")].sum() == ok.sum()
    assert np.isnan(data[~ok, header.index("displacement_x_mm")]).all()


def test_every_point_carries_the_views_that_matched_it(surround_run):
    # reference: each merged point is its source view's own grid point (seen, ZNCC exactly 1)
    # and was triangulated from the views of its patch that matched it (n_rays of them); later
    # states: a tracked point was tracked in at least two views, an untracked one may not be
    import h5py

    files = surround_run["run"]["files"]
    with h5py.File(files["hdf5"]) as f:
        import json

        views = json.loads(f.attrs["metadata"])["views"]
        ref, cur = (next(f["states"][k] for k in f["states"]
                         if f["states"][k].attrs["name"] == n) for n in ("ref", "inflate"))
        seen, zncc = ref["quality/seen_per_view"][()], ref["quality/zncc_per_view"][()]
        src, n_rays = ref["quality/source_view"][()], ref["quality/n_rays"][()]
        seen_c = cur["quality/seen_per_view"][()]
        zncc_c = cur["quality/zncc_per_view"][()]
        ok_c = cur["valid"][()]
    assert len(views) == len(set(views)) == 6 == seen.shape[1]  # one per camera
    rows = np.arange(len(src))
    assert seen[rows, src].all() and np.all(zncc[rows, src] == 1.0)
    assert np.array_equal(seen.sum(axis=1), n_rays)
    assert np.array_equal(np.isnan(zncc), ~seen) and np.array_equal(np.isnan(zncc_c), ~seen_c)
    assert (seen_c[ok_c].sum(axis=1) >= 2).all()
    assert np.all(zncc_c[seen_c] > 0.5) and np.all(zncc_c[seen_c] <= 1.0 + 1e-12)
