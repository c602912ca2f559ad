"""DIC Challenge 1.0 (Reu et al. 2018) on the real images: bias, noise and spatial resolution.

Ground truth (``../shared/data/MANIFEST.md``): Sample3 ``Sample3-0NN XA YB ...`` is the reference
moved by (A, B) px (read from the file name); Sample1 / Sample2 frame k is moved by
(+0.05 k, −0.05 k) px from frame 00; Sample14 has the commanded u(x) per x pixel (v = 0).
The sign convention (current = reference pattern moved by +u) was checked with the integer search.
"""

import re
import warnings

import numpy as np
import pytest

from panodic.design.image_noise import (
    estimate_noise_sigma,
    gradient_noise_gain,
    noise_from_pair,
    spline_gradients,
)
from panodic.design.subset_noise import translation_limit
from panodic.dic.api import correlate
from panodic.dic.grid import grid_points
from panodic.dic.settings import DICSettings
from panodic.io import read_image

# issue #3 "Must show": Sample3 at subset 31 / step 10, every shift 0.0-1.0 px
MEAN_ATOL_PX = 0.003  # |mean error| of u and of v over all valid points, px
SD_MAX_PX = 0.01  # standard deviation of the error over the points, px
# every subset of these images is well textured and the grid keeps 3 px between each subset and
# the border (motion <= 1.4 px plus the solver's 1 px margin): 99 % of the points must be valid
MIN_VALID = 0.99
GT_PER_FRAME = (0.05, -0.05)  # Sample1 / Sample2, px per frame
# Sample2 is dark and noisy (grey std 13, noise 7.1 grey levels): even the exact match of two
# frames has ZNCC ~0.72, so the default acceptance zncc_min = 0.9 would reject every point. This
# is a property of the images, not a tolerance: use zncc_min = 0.5 there.
ZNCC_MIN = {"Sample1": 0.9, "Sample2": 0.5}
# and a light Gaussian prefilter (sigma 0.8 px on both images) so that IC-GN converges on its
# noise: without it only ~50 % of the points converge (MAX_ITERATIONS, NO_START), with it all do
PREFILTER_PX = {"Sample1": 0.0, "Sample2": 0.8}


def sample3_files(folder):
    """[(shift_x, shift_y, path)] of the Sample3 shift images, sorted by shift."""
    out = []
    for path in folder.glob("Sample3-*.tif"):
        m = re.search(r"X(-?\d+(?:\.\d+)?) Y(-?\d+(?:\.\d+)?)", path.name)
        if m:
            out.append((float(m.group(1)), float(m.group(2)), path))
    return sorted(out, key=lambda t: (t[0], t[1]))


def frame_files(folder, prefix):
    """{k: path} of ``<prefix>_kk.tif`` frames."""
    return {int(p.stem.rsplit("_", 1)[1]): p for p in folder.glob(f"{prefix}_*.tif")}


def interior_points(shape, subset, step, margin_px=3):
    """Grid points whose subsets keep ``margin_px`` from the image border."""
    xy = grid_points(shape, subset, step)
    h = subset // 2
    lo = h + margin_px
    keep = (
        np.all(xy >= lo, axis=1) & (xy[:, 0] <= shape[1] - 1 - lo) & (xy[:, 1] <= shape[0] - 1 - lo)
    )
    return xy[keep]


def errors(ref, cur, gt_uv, subset=31, step=10, points=None, zncc_min=0.9, prefilter=0.0):
    """Displacement errors (u, v) at the valid points, and the valid fraction."""
    settings = DICSettings(
        subset_size_px=subset, step_px=step, zncc_min=zncc_min, prefilter_sigma_px=prefilter
    )
    xy = interior_points(ref.shape, subset, step) if points is None else points
    res = correlate(ref, cur, xy, settings=settings)
    ok = res.valid
    return res.u[ok] - gt_uv[0], res.v[ok] - gt_uv[1], ok.mean()


def test_sample3_names_match_manifest(shared_data):
    files = sample3_files(shared_data("dic-challenge-1", "Sample3"))
    shifts = [(sx, sy) for sx, sy, _ in files]
    assert shifts == [(round(0.1 * k, 2), round(0.1 * k, 2)) for k in range(11)]


def test_sample3_bias_and_noise_every_shift(shared_data):
    folder = shared_data("dic-challenge-1", "Sample3")
    ref = read_image(folder / "Sample3 Reference.tif")
    rows = []
    for sx, sy, path in sample3_files(folder):
        eu, ev, frac = errors(ref, read_image(path), (sx, sy))
        rows.append((sx, eu.mean(), eu.std(), ev.mean(), ev.std(), frac))
    table = "\n".join(
        f"shift {r[0]:.1f}: u mean {r[1]:+.5f} sd {r[2]:.5f}, v mean {r[3]:+.5f} sd {r[4]:.5f}, "
        f"valid {r[5]:.3f}"
        for r in rows
    )
    print(table)
    arr = np.array(rows)
    assert np.all(arr[:, 5] >= MIN_VALID), table
    assert np.all(np.abs(arr[:, [1, 3]]) <= MEAN_ATOL_PX), table
    assert np.all(arr[:, [2, 4]] <= SD_MAX_PX), table


def _frames_mean_error(folder, prefix, step, sample, which=range(1, 21)):
    frames = frame_files(folder, prefix)
    assert sorted(frames) == list(range(21))
    ref = read_image(frames[0])
    rows = []
    for k in which:
        gt = (GT_PER_FRAME[0] * k, GT_PER_FRAME[1] * k)
        eu, ev, frac = errors(
            ref,
            read_image(frames[k]),
            gt,
            step=step,
            zncc_min=ZNCC_MIN[sample],
            prefilter=PREFILTER_PX[sample],
        )
        rows.append((k, eu.mean(), ev.mean(), eu.std(), ev.std(), frac))
    table = "\n".join(
        f"frame {r[0]:02d}: mean err u {r[1]:+.5f} v {r[2]:+.5f} (sd {r[3]:.4f} {r[4]:.4f}), "
        f"valid {r[5]:.3f}"
        for r in rows
    )
    print(table)
    return np.array(rows), table


SAMPLES = [pytest.param("Sample1", "trxy_s2", 20, range(1, 21), id="Sample1")]


@pytest.mark.parametrize("sample,prefix,step,frames", SAMPLES)
def test_sample1_mean_error(shared_data, sample, prefix, step, frames):
    """Frames on a coarser grid (step 20 px, ~500 points per frame) to keep the run short."""
    folder = shared_data("dic-challenge-1", sample)
    arr, table = _frames_mean_error(folder, prefix, step, sample, frames)
    assert np.all(arr[:, 5] >= MIN_VALID), table
    assert np.all(np.abs(arr[:, 1:3]) <= MEAN_ATOL_PX), table


@pytest.mark.slow
def test_sample1_mean_error_full_grid(shared_data):
    folder = shared_data("dic-challenge-1", "Sample1")
    arr, table = _frames_mean_error(folder, "trxy_s2", 10, "Sample1")
    assert np.all(arr[:, 5] >= MIN_VALID), table
    assert np.all(np.abs(arr[:, 1:3]) <= MEAN_ATOL_PX), table


# Sample2: issue #3 asks |mean error| <= 0.003 px for every frame, but that is below what these
# images can show. They are dark (mean 14.7 grey, 15.5 % of the pixels clipped at 0) with noise
# σ = 7.12 grey: frames 00 and 20 differ by an exact integer shift (+1, -1) px, so their difference
# is pure noise (SD 10.07 = √2 σ). The texture's gradient energy is a sixth of the noise's, and
# the Cramér-Rao limit of a translation over the 505² px the subsets cover
# (design.subset_noise.translation_limit, noise energy removed) is 0.0051 px: a frame's mean error
# scatters by at least that much whatever the estimator, so |mean| <= 0.003 px on all 40
# components (20 frames, u and v) has a probability of ~1e-14. What an engine can show is that its
# frame means sit at that limit, with no bias on top: RMS of the 20 frames' means 0.0060 / 0.0062
# px (u / v, step 10) = 1.17x / 1.23x the limit, 15 of 40 within 0.003 px (the limit alone
# predicts 18); the four frames below: 1.14x / 1.00x (measured on this engine).
SAMPLE2_FRAMES = (5, 10, 15, 20)
# RMS of the frame means / whole-frame noise limit: 8 values scatter by ±25 %, and an engine bias
# of 0.005 px on top of the measured means would push u to 1.6x
SAMPLE2_RATIO_MAX = 1.6


def sample2_noise(folder):
    """σ of Sample2 from frames 00 and 20 (pattern moved by exactly (+1, -1) px), grey levels."""
    a = read_image(folder / "trs2_b8_00.tif")
    b = read_image(folder / "trs2_b8_20.tif")
    return noise_from_pair(b[:-1, 1:], a[1:, :-1])  # b(x + 1, y - 1) shows a(x, y)


def test_sample2_noise_is_what_the_pair_shows(shared_data):
    folder = shared_data("dic-challenge-1", "Sample2")
    pair = sample2_noise(folder)
    single = estimate_noise_sigma(read_image(folder / "trs2_b8_00.tif"))
    print(f"Sample2 noise: {pair:.3f} grey from the frame 00/20 pair, {single:.3f} from one image")
    assert pair == pytest.approx(7.12, abs=0.05)  # the figure the comment above argues from
    assert single == pytest.approx(pair, rel=0.15)  # low-texture pixels only: measured 6.36


def sample2_whole_frame_limit(folder, step, subset=31):
    """(u, v) Cramér–Rao limit of a translation over the area the grid's subsets cover, px, and
    the noise σ it uses (:func:`sample2_noise`). Also used by benchmarks/dic_accuracy.py."""
    ref = read_image(folder / "trs2_b8_00.tif")
    pts = interior_points(ref.shape, subset, step)
    lo, hi = pts.min(axis=0) - subset // 2, pts.max(axis=0) + subset // 2
    side = int(min(hi - lo)) // 2 * 2 - 1
    gx, gy = spline_gradients(ref)
    centre = np.rint((lo + hi) / 2).astype(int)[None]
    sigma = sample2_noise(folder)
    limit = translation_limit(gx, gy, centre, side, sigma, gradient_noise_gain())
    return np.concatenate(limit), sigma


def _sample2(folder, frames, step):
    arr, table = _frames_mean_error(folder, "trs2_b8", step, "Sample2", frames)
    limit, _ = sample2_whole_frame_limit(folder, step)
    rms = np.sqrt(np.mean(arr[:, 1:3] ** 2, axis=0))
    within = int(np.sum(np.abs(arr[:, 1:3]) <= MEAN_ATOL_PX))
    print(
        f"{table}\nwhole-frame noise limit u {limit[0]:.5f} v {limit[1]:.5f} px; RMS of the frame "
        f"means u {rms[0]:.5f} v {rms[1]:.5f} px (ratio {rms[0] / limit[0]:.2f} "
        f"{rms[1] / limit[1]:.2f}); {within} of {arr[:, 1:3].size} within {MEAN_ATOL_PX} px"
    )
    return arr, table, limit, rms


def test_sample2_frame_means_at_the_noise_limit(shared_data):
    folder = shared_data("dic-challenge-1", "Sample2")
    arr, table, limit, rms = _sample2(folder, SAMPLE2_FRAMES, 10)
    assert np.all(arr[:, 5] >= MIN_VALID), table
    assert np.all(limit > MEAN_ATOL_PX)  # why the literal 0.003 px cannot be asked of a frame
    assert np.all(rms <= SAMPLE2_RATIO_MAX * limit), table


@pytest.mark.slow
def test_sample2_all_frames_at_the_noise_limit(shared_data):
    folder = shared_data("dic-challenge-1", "Sample2")
    arr, table, limit, rms = _sample2(folder, range(1, 21), 10)
    assert np.all(arr[:, 5] >= MIN_VALID), table
    assert np.all(rms <= 1.5 * limit), table  # 40 values: ±11 % sampling; measured 1.17 / 1.23


S14_ROWS = np.arange(200.0, 389.0, 10.0)  # 19 rows across the middle of the 588 px high image


def sample14_profile(ref, cur, commanded_u, subset, x_step=4, rows=S14_ROWS):
    """Row-averaged u(x) along the image and the commanded u at the same x (px).

    The motion is at most 0.1 px, so IC-GN starts from zero everywhere (no seed search).
    """
    h = subset // 2
    xs = np.arange(h + 1, ref.shape[1] - h - 1, x_step, dtype=np.float64)
    gx, gy = np.meshgrid(xs, rows)
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    res = correlate(ref, cur, xy, settings=DICSettings(subset_size_px=subset), guess=np.zeros(2))
    u = np.where(res.valid, res.u, np.nan).reshape(gx.shape)
    with warnings.catch_warnings():  # x columns at the border may have no valid point
        warnings.simplefilter("ignore", RuntimeWarning)
        profile = np.nanmean(u, axis=0)
    return xs, profile, commanded_u[xs.astype(int)], res.valid.mean()


def read_commanded(path):
    """Sample 14 commanded table: columns x, L1 u, L1 exx, L3 u, L3 exx, L5 u, L5 exx."""
    table = np.genfromtxt(path, delimiter=",", skip_header=3)
    assert table.shape == (2048, 7) and np.array_equal(table[:, 0], np.arange(2048))
    return {"L1": table[:, 1], "L3": table[:, 3], "L5": table[:, 5]}


# Sample14, u = 0.1 px sine whose frequency grows along x. Row averaging over 19 rows leaves a
# noise RMS of ~0.005 px; at L1 (wavelength >= 600 px) every subset resolves the sine, so the
# profile error is noise: RMS <= 0.01 px.
S14_L1_RMS_MAX_PX = 0.01
# In the last third of L5 (wavelength ~100-200 px) a 41 px first-order subset averages the sine
# down: its amplitude gain (least-squares slope of measured on commanded u) is measurably below
# that of a 21 px subset (measured 0.98 vs 0.84 on this data, i.e. >= 0.05 apart).
S14_GAIN_GAP = 0.05


def test_sample14_spatial_resolution(shared_data):
    folder = shared_data("dic-challenge-1", "Sample14")
    cmd = read_commanded(folder / "Sample 14 Commanded Displacement.csv")
    ref = read_image(folder / "Sample14 Reference.tif")
    gains, lines = {}, []
    for level in ("L1", "L5"):
        cur = read_image(folder / f"Sample 14 {level} Amp0.1.tif")
        for subset in (21, 41):
            xs, u, gt, frac = sample14_profile(ref, cur, cmd[level], subset)
            assert frac > 0.99
            rms = float(np.sqrt(np.nanmean((u - gt) ** 2)))
            last = xs >= xs[0] + 2 * (xs[-1] - xs[0]) / 3
            gain = float(np.nansum(u[last] * gt[last]) / np.sum(gt[last] ** 2))
            gains[level, subset] = gain
            lines.append(f"{level} subset {subset}: RMS {rms:.4f} px, last-third gain {gain:.3f}")
            if level == "L1":
                assert rms <= S14_L1_RMS_MAX_PX, lines[-1]
    print("\n".join(lines))
    assert gains["L5", 41] < gains["L5", 21] - S14_GAIN_GAP, lines
    assert gains["L1", 41] > 0.95, lines  # low frequency: no attenuation at any subset
