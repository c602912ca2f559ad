"""The design analysis and its CLI: the issue's must-show numbers and bad-input handling."""

import json
import math
import subprocess
import sys

import pytest

from panodic.cli.main import main
from panodic.design import DesignSpec, analyse_design, evaluate_setup, run_demo
from panodic.errors import InputError


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_paper_design_recommends_five_cameras_at_74mm(capsys):
    out = _json(
        capsys,
        [
            "design",
            "--diameter-mm",
            "12.7",
            "--magnification",
            "0.18",
            "--body-width-mm",
            "107.5",
            "--json",
        ],
    )
    rec = out["recommended"]
    assert rec["cameras"] == 5
    assert rec["distance_mm"] == pytest.approx(74.0, abs=1.0)  # paper point "M": D ~ 74 mm
    assert rec["common_roi_deg"] == pytest.approx(98.2, abs=0.5)  # METHODS §2 validation value
    assert out["cameras_4_max_common_roi_deg"] < 90.0  # four cameras are inadequate (paper Fig. 2b)
    curves = out["curves"]
    phi4 = [
        p
        for p, ok in zip(
            curves["cameras"]["4"]["common_roi_deg"],
            curves["cameras"]["4"]["feasible"],
            strict=True,
        )
        if ok
    ]
    assert max(phi4) == pytest.approx(out["cameras_4_max_common_roi_deg"], abs=1e-3)
    assert rec["focal_mm"] == pytest.approx(
        0.18 * rec["distance_mm"], rel=1e-6
    )  # JSON rounds to 6 decimals


def test_fixed_fig3_setup(capsys):
    out = _json(
        capsys,
        [
            "design",
            "--diameter-mm",
            "12.7",
            "--cameras",
            "4",
            "--distance-mm",
            "260",
            "--focal-mm",
            "7.6",
            "--json",
        ],
    )
    assert out["common_roi_deg"] == pytest.approx(87.2, abs=0.1)  # paper Fig. 3: ~87 deg
    assert out["common_roi_px"] == pytest.approx(129.3, abs=1.0)  # paper Fig. 3: 129 px
    assert out["meets_required_roi"] is False


def test_distance_range_and_dof_requirement():
    spec = DesignSpec(diameter_mm=12.7)
    lo, hi = spec.distance_range_mm
    assert (lo, hi) == pytest.approx((27.78, 277.78), abs=0.01)  # METHODS §1: [27.8, 277.8] mm
    # requiring enough DOF at f/8 (1 mm available) is impossible at M = 0.18 -> no recommendation
    assert analyse_design(DesignSpec(diameter_mm=12.7, require_dof=True)).recommended is None
    # at f/64 the DOF covers the visible half-cylinder and the recommendation stays five at 74 mm
    rec = analyse_design(DesignSpec(diameter_mm=12.7, f_number=64, require_dof=True)).recommended
    assert (
        rec.n_cameras == 5 and rec.dof.sufficient and rec.distance_mm == pytest.approx(74.0, abs=1)
    )


def test_evaluate_setup_flags_bodies_that_do_not_fit():
    ev = evaluate_setup(DesignSpec(diameter_mm=12.7), 5, 60.0)
    assert not ev.bodies_fit and not ev.feasible and any("do not fit" in w for w in ev.warnings)


def test_table_and_plot(tmp_path, capsys):
    png = tmp_path / "fig.png"
    assert main(["design", "--diameter-mm", "12.7", "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "Recommended: 5 cameras" in text and "D = 74.0 mm" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_run_demo_writes_table_json_and_figure(tmp_path):
    res = run_demo(tmp_path / "demo")
    for path in res["files"].values():
        assert path.exists() and path.stat().st_size > 100
    data = json.loads(res["files"]["json"].read_text())
    assert data["recommended"]["cameras"] == 5
    assert data["fig3_setup"]["common_roi_px"] == pytest.approx(129.3, abs=1.0)


def test_demo_command(tmp_path, capsys):
    assert main(["demo", "design", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Recommended: 5 cameras" in out and str(tmp_path / "design" / "design_fig2b.png") in out


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "--diameter-mm", "0"],
        ["design", "--diameter-mm", "-12.7"],
        ["design", "--diameter-mm", "12.7", "--magnification", "0"],
        ["design", "--diameter-mm", "12.7", "--body-width-mm", "-1"],
        ["design", "--diameter-mm", "12.7", "--pixel-um", "0"],
        ["design", "--diameter-mm", "12.7", "--cameras", "4", "--distance-mm", "5"],
        ["design", "--diameter-mm", "12.7", "--cameras", "4", "--distance-mm", "-260"],
        ["design", "--diameter-mm", "12.7", "--cameras", "4", "--focal-mm", "0"],
        ["design", "--diameter-mm", "12.7", "--distance-mm", "260"],
        ["design", "--diameter-mm", "12.7", "--cameras", "1"],
        ["design", "--diameter-mm", "12.7", "--required-roi-deg", "200"],
        ["design", "--diameter-mm", "12.7", "--plot", "fig.jpg"],
        ["demo", "nosuchrig"],
    ],
)
def test_bad_input_one_line_status_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "--diameter-mm", "12.7", "--bogus"],
        ["design", "--diameter-mm", "abc"],
        ["design"],
    ],
)
def test_usage_errors_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_subprocess_bad_distance_no_traceback():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "panodic",
            "design",
            "--diameter-mm",
            "12.7",
            "--cameras",
            "4",
            "--distance-mm",
            "3",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "inside the cylinder" in proc.stderr


def test_spec_refuses_bad_values():
    with pytest.raises(InputError, match="focal range"):
        DesignSpec(diameter_mm=12.7, focal_range_mm=(50.0, 5.0))
    with pytest.raises(InputError, match="required common ROI"):
        DesignSpec(diameter_mm=12.7, required_roi_rad=math.pi)
