"""``panodic dic``: exit status when nothing is measured, and the CSV survives a closed stdout."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest
from _affine import render_stretch
from _speckle import Speckle

from panodic.cli.main import main
from panodic.io import write_image

SHAPE = (120, 160)


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    d = tmp_path_factory.mktemp("outcomes")
    pat = Speckle(SHAPE, seed=5)
    ref = render_stretch(pat, SHAPE)
    small = render_stretch(pat, SHAPE, 1.02, 0.99)
    # a 100 % stretch of an incompressible sheet (λ = 2, 1/√2): no subset of the reference
    # correlates with the current image any more
    big = render_stretch(pat, SHAPE, 2.0, 1.0 / np.sqrt(2.0))
    paths = {}
    for name, img in (("ref", ref), ("small", small), ("big", big)):
        paths[name] = write_image(d / f"{name}.png", np.clip(img, 0, 255).astype(np.uint8))
    paths["dir"] = d
    return paths


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def test_nothing_measured_exits_3_with_one_line_and_keeps_the_csv(images, capsys):
    out = images["dir"] / "big.csv"
    rc = main(["dic", str(images["ref"]), str(images["big"]), "--subset-px", "21",
               "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 3
    lines = [ln for ln in err.splitlines() if "error" in ln]
    assert len(lines) == 1 and "no point could be measured" in lines[0]
    assert "--incremental" in lines[0] and "UserWarning" not in err
    rows = _rows(out)
    assert len(rows) > 50 and all(r[rows[0].index("valid")] == "0" for r in rows[1:])


def test_csv_complete_when_stdout_is_closed(images):
    out = images["dir"] / "piped.csv"
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader has left before anything is printed (`| head -0`)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "panodic", "dic", str(images["ref"]), str(images["small"]),
             "--subset-px", "21", "--out", str(out)],
            stdout=write_end, stderr=subprocess.PIPE, env=env, timeout=300,
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 0, proc.stderr.decode()
    assert b"Traceback" not in proc.stderr
    rows = _rows(out)
    header = rows[0]
    assert header[:4] == ["x", "y", "u", "v"] and len(rows) > 50
    assert all(len(r) == len(header) for r in rows)
    valid = np.array([r[header.index("valid")] == "1" for r in rows[1:]])
    assert valid.mean() > 0.9


def test_sequence_of_a_120_percent_stretch_one_csv_per_frame(tmp_path, capsys):
    shape = (120, 320)
    pat = Speckle(shape, seed=7)
    paths = []
    for k, lam in enumerate((1.0, 1.3, 1.6, 1.9, 2.2)):
        img = render_stretch(pat, shape, lam, 1.0 / np.sqrt(lam))
        paths.append(str(write_image(tmp_path / f"f{k}.png",
                                     np.clip(img, 0, 255).astype(np.uint8))))
    out = tmp_path / "out"
    out.mkdir()
    rc = main(["dic", *paths, "--subset-px", "31", "--step-px", "10", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0
    assert text.count("measured against f0.png") == 4
    rows = _rows(out / "f4.csv")
    header = rows[0]
    assert header[-2:] == ["reference", "links"]
    data = np.array(rows[1:])
    valid = data[:, header.index("valid")] == "1"
    x = data[:, 0].astype(float)
    u = data[:, header.index("u")].astype(float)
    c = (shape[1] - 1) / 2.0
    # 8-bit renders, 31 px subsets: ~0.01 px of quantisation noise per solve
    inner = np.abs(x - c) < (c - 3) / 2.2 - 15  # subsets still inside the last frame
    assert valid[inner].mean() > 0.95
    np.testing.assert_allclose(u[valid], 1.2 * (x[valid] - c), atol=0.05)
    assert set(data[valid, header.index("reference")]) == {"f0.png"}


def test_zero_order_and_gaussian_weighting_from_the_cli(images, capsys):
    out = images["dir"] / "order0.csv"
    rc = main(["dic", str(images["ref"]), str(images["small"]), "--subset-px", "21",
               "--order", "0", "--weight-sigma-px", "6", "--out", str(out)])
    assert rc == 0
    rows = _rows(out)
    header = rows[0]
    # no gradient columns: a translation-only subset measures no strain
    assert header[:4] == ["x", "y", "u", "v"] and "ux" not in header
    valid = np.array([r[header.index("valid")] == "1" for r in rows[1:]])
    assert valid.mean() > 0.9
    sd = np.array([float(r[header.index("sd_u")]) for r in rows[1:]])[valid]
    assert np.all(np.isfinite(sd) & (sd > 0))
    capsys.readouterr()
