"""``panodic dic``: CSV output on rendered images, and one-line errors (exit 2) for bad input."""

import csv

import numpy as np
import pytest
from _speckle_rot import render, speckle_centres

from panodic.cli.main import main
from panodic.io import write_image

SHIFT = (1.3, -0.4)  # px, current = reference pattern moved by SHIFT
# rendered 8-bit speckle, 21 px subsets: quantisation + interpolation bias is ~0.01 px
ATOL_PX = 0.02


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    shape = (120, 140)
    centres, amps = speckle_centres(shape, seed=11, margin=0.1)
    ref = np.clip(render(shape, centres, amps), 0, 255).astype(np.uint8)
    cur = np.clip(render(shape, centres + np.asarray(SHIFT), amps), 0, 255).astype(np.uint8)
    paths = {"ref": write_image(d / "ref.png", ref), "cur": write_image(d / "cur.tif", cur)}
    roi = np.zeros(shape, np.uint8)
    roi[20:100, 20:120] = 255
    paths["roi"] = write_image(d / "roi.png", roi)
    paths["empty"] = write_image(d / "empty.png", np.zeros(shape, np.uint8))
    paths["small"] = write_image(d / "small.png", ref[:100])
    (d / "notes.png").write_text("not an image")
    paths["text"] = d / "notes.png"
    paths["dir"] = d
    return paths


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_cli_writes_csv(pair, capsys):
    out = pair["dir"] / "res.csv"
    rc = main(
        [
            "dic",
            str(pair["ref"]),
            str(pair["cur"]),
            "--subset-px",
            "21",
            "--step-px",
            "10",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "points:" in text and "valid:" in text and "points/s" in text
    header, rows = _read_csv(out)
    assert header == [
        "x",
        "y",
        "u",
        "v",
        "ux",
        "uy",
        "vx",
        "vy",
        "zncc",
        "valid",
        "status",
        "iterations",
        "sd_u",
        "sd_v",
    ]
    data = {name: [r[i] for r in rows] for i, name in enumerate(header)}
    valid = np.array(data["valid"]) == "1"
    assert valid.mean() > 0.9
    assert set(np.array(data["status"])[valid]) == {"CONVERGED"}
    u = np.array(data["u"], float)[valid]
    v = np.array(data["v"], float)[valid]
    np.testing.assert_allclose(u, SHIFT[0], atol=ATOL_PX)
    np.testing.assert_allclose(v, SHIFT[1], atol=ATOL_PX)
    # predicted noise: these 8-bit renders carry quantisation noise only (~0.3 grey), so small
    # but positive, and the summary prints it
    sd = np.array([data["sd_u"], data["sd_v"]], float)[:, valid]
    assert np.all(sd > 0) and np.median(sd) < ATOL_PX
    assert "predicted noise px" in text and "image noise:" in text
    x = np.array(data["x"], float)
    assert x.min() >= 10 and x.max() <= 129  # subsets inside the 140 px wide image


def test_cli_second_order_roi_reverse_check(pair):
    out = pair["dir"] / "res2.csv"
    rc = main(
        [
            "dic",
            str(pair["ref"]),
            str(pair["cur"]),
            "--roi",
            str(pair["roi"]),
            "--subset-px",
            "21",
            "--step-px",
            "10",
            "--order",
            "2",
            "--reverse-check-px",
            "0.05",
            "--seed",
            "fft",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    header, rows = _read_csv(out)
    assert header[2:14] == [
        "u",
        "v",
        "ux",
        "uy",
        "vx",
        "vy",
        "uxx",
        "uxy",
        "uyy",
        "vxx",
        "vxy",
        "vyy",
    ]
    xy = np.array([[float(r[0]), float(r[1])] for r in rows])
    # every subset lies >= 95 % inside the ROI rows 20..99, cols 20..119
    assert xy[:, 0].min() >= 20 + 10 - 1 and xy[:, 0].max() <= 119 - 10 + 1
    assert xy[:, 1].min() >= 20 + 10 - 1 and xy[:, 1].max() <= 99 - 10 + 1
    valid = np.array([r[header.index("valid")] for r in rows]) == "1"
    assert valid.mean() > 0.8
    u = np.array([float(r[2]) for r in rows])[valid]
    np.testing.assert_allclose(u, SHIFT[0], atol=ATOL_PX)
    # the second-order noise model gives every valid point a finite, positive SD
    sd2 = np.array([float(r[header.index("sd_u")]) for r in rows])[valid]
    assert np.all(sd2 > 0) and np.all(np.isfinite(sd2))


@pytest.mark.parametrize(
    "args,match",
    [
        (["{ref}", "{small}"], "differ in size"),
        (["{ref}", "{cur}", "--roi", "{empty}"], "empty"),
        (["{ref}", "{cur}", "--subset-px", "201"], "larger than"),
        (["{ref}", "{text}"], "notes.png"),
        (["{ref}", "{dir}/missing.tif"], "not found"),
        (["{ref}", "{cur}", "--subset-px", "20"], "odd"),
        (["{ref}", "{cur}", "--roi", "{small}"], "shape"),
        (["{ref}", "{cur}", "--roi", "{roi}", "--subset-px", "101"], "no 101 px subset fits"),
        (["{ref}", "{cur}", "--noise-sigma", "-1"], "noise-sigma"),
    ],
)
def test_cli_bad_input_one_line_exit_2(pair, capsys, args, match):
    argv = ["dic"] + [a.format(**{k: str(v) for k, v in pair.items()}) for a in args]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert match in err and "Traceback" not in err
