"""Alignment check: similarity from SIFT on analytically warped speckle, annulus centre, CLI."""

import json
import math

import numpy as np
import pytest
from scipy import ndimage

from panodic.cli.main import main
from panodic.design.align import align_images, fit_similarity
from panodic.design.annulus import fit_annulus
from panodic.errors import DegenerateInputError

SIZE = 448


def _similarity(shift, rot_deg, scale, pivot):
    th = math.radians(rot_deg)
    a = scale * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return np.column_stack([a, pivot + np.asarray(shift) - a @ pivot])


def _render(dots, amps, sigma_px, m=None, size=SIZE):
    """Sum of Gaussian dots evaluated at every pixel. With ``m`` (B from A) this is the analytic
    image of the warped pattern, I_b(x) = I_a(m^-1 x): a Gaussian maps to a Gaussian centred at
    m p with width scale * sigma, so nothing is interpolated."""
    p = dots if m is None else dots @ m[:, :2].T + m[:, 2]
    s = sigma_px * (1.0 if m is None else math.hypot(m[0, 0], m[1, 0]))
    pad = 24
    img = np.zeros((size + 2 * pad, size + 2 * pad))
    off = np.arange(-int(np.ceil(5 * s)), int(np.ceil(5 * s)) + 1)
    ix, iy = np.floor(p[:, 0]).astype(int), np.floor(p[:, 1]).astype(int)
    x = ix[:, None, None] + off[None, None, :]
    y = iy[:, None, None] + off[None, :, None]
    val = amps[:, None, None] * np.exp(
        -((x - p[:, 0, None, None]) ** 2 + (y - p[:, 1, None, None]) ** 2) / (2 * s * s)
    )
    x, y = np.broadcast_to(x, val.shape), np.broadcast_to(y, val.shape)
    keep = (x >= -pad) & (x < size + pad) & (y >= -pad) & (y < size + pad)
    np.add.at(img, (y[keep] + pad, x[keep] + pad), val[keep])
    return 20.0 + 200.0 * img[pad:-pad, pad:-pad]


@pytest.fixture(scope="module")
def speckle_dots():
    rng = np.random.default_rng(11)
    n = int(0.03 * (SIZE + 120) ** 2)
    return rng.uniform(-60, SIZE + 60, (n, 2)), rng.uniform(0.4, 1.0, n)


@pytest.mark.parametrize(
    ("shift", "rot_deg", "scale"), [((1.37, -0.82), 0.35, 1.0012), ((-4.2, 2.6), -1.7, 0.9965)]
)
def test_recovers_known_similarity(speckle_dots, shift, rot_deg, scale):
    dots, amps = speckle_dots
    pivot = np.array([(SIZE - 1) / 2, (SIZE - 1) / 2])
    m = _similarity(shift, rot_deg, scale, pivot)
    a = np.rint(_render(dots, amps, 1.6)).clip(0, 255).astype(np.uint8)  # 8-bit camera images
    b = np.rint(_render(dots, amps, 1.6, m)).clip(0, 255).astype(np.uint8)
    al = align_images(a, b)
    f = al.fit
    # the tolerances; thousands of SIFT matches average keypoint noise (~0.07 px each)
    np.testing.assert_allclose(f.shift_px, shift, atol=0.05)
    assert f.rotation_deg == pytest.approx(rot_deg, abs=0.01)
    assert f.scale == pytest.approx(scale, abs=1e-4)
    assert al.rms_after < 0.1 * al.rms_before  # the aligned difference image is nearly flat


def test_fit_similarity_exact_with_outliers():
    rng = np.random.default_rng(2)
    src = rng.uniform(0, 500, (300, 2))
    m = _similarity((3.0, -1.0), 12.0, 1.05, np.array([250.0, 250.0]))
    dst = src @ m[:, :2].T + m[:, 2]
    dst[:60] += rng.uniform(-40, 40, (60, 2))  # 20 % gross outliers
    f = fit_similarity(src, dst, pivot_xy=(250.0, 250.0))
    np.testing.assert_allclose(f.matrix, m, atol=1e-9)  # exact points: LS on inliers is exact
    assert f.inliers[60:].all() and f.inliers[:60].sum() <= 2


def test_fit_similarity_refuses_too_few_matches():
    with pytest.raises(DegenerateInputError, match="matches"):
        fit_similarity(np.zeros((3, 2)), np.zeros((3, 2)))


def _annulus_image(centre, r_in=80.0, r_out=200.0, shape=(480, 520), seed=0):
    rng = np.random.default_rng(seed)
    tex = ndimage.gaussian_filter(rng.normal(size=shape), 1.5)
    tex = (tex - tex.mean()) / tex.std()
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    r = np.hypot(x - centre[0], y - centre[1])
    ring = np.clip(r - r_in + 0.5, 0, 1) * np.clip(r_out - r + 0.5, 0, 1)  # anti-aliased ring
    return 60 + ring * (100 + 40 * tex) + rng.normal(0, 2, shape)


@pytest.mark.parametrize("centre", [(260.3, 247.8), (250.7, 231.2)])
def test_annulus_centre(centre):
    fit = fit_annulus(_annulus_image(centre), axis_xy=(259.5, 239.5))
    # 0.15 px: thousands of edge pixels, symmetric bias of the texture mask cancels in the centre
    np.testing.assert_allclose(fit.centre_xy, centre, atol=0.15)
    np.testing.assert_allclose(fit.offset_px, np.array(centre) - (259.5, 239.5), atol=0.15)
    assert fit.inner_radius_px < fit.outer_radius_px


def test_align_cli_conical_json_and_diff(tmp_path, capsys):
    import tifffile

    # B = A shifted by exactly (+2, -1) px (an integer roll: the truth is exact, no resampling)
    a = _annulus_image((260.3, 247.8), seed=4)
    b = np.roll(a, (-1, 2), axis=(0, 1))
    tifffile.imwrite(tmp_path / "a.tif", a.astype(np.float32))
    tifffile.imwrite(tmp_path / "b.tif", b.astype(np.float32))
    png = tmp_path / "diff.png"
    argv = [
        "align",
        str(tmp_path / "a.tif"),
        str(tmp_path / "b.tif"),
        "--rig",
        "conical",
        "--diff",
        str(png),
        "--json",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["shift_px"], [2.0, -1.0], atol=0.05)
    np.testing.assert_allclose(out["annulus"]["centre_shift_b_minus_a_px"], [2.0, -1.0], atol=0.15)
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "extra",
    [
        ["--ratio", "2"],
        ["--axis-px", "1,2,3", "--rig", "conical"],
        ["--axis-px", "5,5"],
        ["--diff", "d.jpg"],
    ],
)
def test_align_cli_bad_input(tmp_path, extra, capsys):
    import tifffile

    img = _annulus_image((260.0, 240.0), seed=5).astype(np.float32)
    tifffile.imwrite(tmp_path / "a.tif", img)
    assert main(["align", str(tmp_path / "a.tif"), str(tmp_path / "a.tif"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_align_cli_uniform_images(tmp_path, capsys):
    import tifffile

    tifffile.imwrite(tmp_path / "u.tif", np.full((64, 64), 7, np.uint8))
    assert main(["align", str(tmp_path / "u.tif"), str(tmp_path / "u.tif")]) == 2
    err = capsys.readouterr().err
    assert "uniform" in err or "keypoints" in err
