"""Speckle quality and predicted subset noise: known answers, and the DIC engine on real images."""

import glob
import json

import numpy as np
import pytest
from scipy import ndimage

from panodic.cli.main import main
from panodic.design.image_noise import (
    estimate_noise_sigma,
    gradient_noise_gain,
    noise_from_pair,
    spline_gradients,
)
from panodic.design.speckle import analyse_speckle, autocorrelation_diameter_px


def _gaussian_speckle(shape, fwhm_px, density=0.02, seed=0):
    """Sum of Gaussian dots with random positions and amplitudes, intensity FWHM ``fwhm_px``."""
    rng = np.random.default_rng(seed)
    h, w = shape
    img = np.zeros(shape)
    n = int(density * h * w)
    img[rng.integers(0, h, n), rng.integers(0, w, n)] += rng.uniform(0.5, 1.0, n)
    s = fwhm_px / (2 * np.sqrt(2 * np.log(2)))
    return 40 + 4000 * ndimage.gaussian_filter(img, s, mode="wrap") * s * s


def test_spline_gradients_are_the_interpolant_derivative():
    img = _gaussian_speckle((64, 80), 4.0)
    gx, gy = spline_gradients(img)
    coef = ndimage.spline_filter(img, order=5, mode="mirror")
    y, x = np.mgrid[8:56, 8:72].astype(float)
    e = 1e-4

    def f(yy, xx):
        return ndimage.map_coordinates(coef, [yy, xx], order=5, prefilter=False, mode="mirror")

    fdx = (f(y, x + e) - f(y, x - e)) / (2 * e)
    fdy = (f(y + e, x) - f(y - e, x)) / (2 * e)
    scale = np.abs(gx).max()
    # 1e-6 relative: central differences of step 1e-4 on a quintic are exact to ~1e-9
    np.testing.assert_allclose(gx[8:56, 8:72], fdx, atol=1e-6 * scale)
    np.testing.assert_allclose(gy[8:56, 8:72], fdy, atol=1e-6 * scale)


def test_gradient_noise_gain_matches_white_noise_variance():
    rng = np.random.default_rng(1)
    gx, gy = spline_gradients(rng.standard_normal((400, 400)))
    # 2 %: sampling error of a variance from 1.3e5 correlated values is ~0.5 %
    assert np.var(gx[20:-20, 20:-20]) == pytest.approx(gradient_noise_gain(), rel=0.02)
    assert np.var(gy[20:-20, 20:-20]) == pytest.approx(gradient_noise_gain(), rel=0.02)


def test_autocorrelation_diameter_of_gaussian_speckle():
    # a random sum of Gaussians of intensity FWHM w has an autocorrelation of FWHM sqrt(2) w
    for w in (3.0, 6.0):
        d, dx, dy = autocorrelation_diameter_px(_gaussian_speckle((256, 256), w, seed=2))
        assert d == pytest.approx(np.sqrt(2) * w, rel=0.03)  # 3 %: finite-sample speckle statistics
        assert dx == pytest.approx(dy, rel=0.08)


def test_noise_estimators_on_known_noise():
    rng = np.random.default_rng(3)
    clean = _gaussian_speckle((256, 256), 8.0, seed=4)
    a = clean + rng.normal(0, 2.0, clean.shape)
    b = clean + rng.normal(0, 2.0, clean.shape)
    assert noise_from_pair(a, b) == pytest.approx(2.0, rel=0.02)  # 2 %: SD from 65k samples
    # a smooth (8 px) pattern leaks little texture into Immerkaer's operator: 10 %
    assert estimate_noise_sigma(a) == pytest.approx(2.0, rel=0.10)


def test_saturation_contrast_and_recommendation():
    img = np.clip(_gaussian_speckle((128, 128), 5.0, seed=5), 0, 255).astype(np.uint8)
    img[:8, :16] = 255  # 128 saturated pixels
    img[-4:, :8] = 0  # 32 black pixels
    rep = analyse_speckle(
        img,
        noise_sigma=1.0,
        target_noise_px=0.02,
        subset_sizes=(21,),
        candidate_subsets=(11, 15, 21, 31, 41, 51),
    )
    assert rep.saturated_high_fraction == pytest.approx(np.mean(img == 255), abs=1e-12)
    assert rep.saturated_low_fraction == pytest.approx(np.mean(img == 0), abs=1e-12)
    assert rep.contrast == pytest.approx(img.std() / img.mean(), rel=1e-9)
    best = rep.recommended_subset_px
    assert best is not None and rep.subset(best).sigma_px <= 0.02
    smaller = [c for c in rep.candidates if c.subset_size_px < best]
    assert all(c.sigma_px > 0.02 for c in smaller)  # the smallest subset that meets the target


def _robust_sd(values):
    """SD after removing gross outliers (non-converged subsets): > 6 robust SDs from the median."""
    med = np.median(values)
    mad = 1.4826 * np.median(np.abs(values - med))
    keep = np.abs(values - med) < 6 * mad
    return float(np.std(values[keep]))


CASES = {
    # sample: (reference, zero-shift image, integer-shift image)
    "Sample3": ("Sample3 Reference.tif", "Sample3-000 *.tif", "Sample3-010 *.tif"),
    "Sample4": ("Sample 4 Reference.tif", "Sample4-000 *.tif", "Sample4-010 *.tif"),
}


def _load(shared_data, sample):
    import tifffile

    root = shared_data("dic-challenge-1", sample)
    ref_name, zero_pat, one_pat = CASES[sample]
    ref = tifffile.imread(root / ref_name)
    zero = tifffile.imread(glob.glob(str(root / zero_pat))[0])
    one = tifffile.imread(glob.glob(str(root / one_pat))[0])
    return ref, zero, one


def _compare(shared_data, sample, sizes, step_px, shifted):
    from panodic.dic import DICSettings, correlate

    ref, zero, one = _load(shared_data, sample)
    rep = analyse_speckle(ref, second_image=zero, subset_sizes=sizes)
    rows = []
    for n in sizes:
        pred = 0.5 * (rep.subset(n).sigma_u_px + rep.subset(n).sigma_v_px)
        meas = []
        for cur in [zero] + ([one] if shifted else []):
            # zncc_min 0: Sample 4 (contrast 50 grey levels, noise 1.8) has ZNCC ~0.5 at 21 px
            res = correlate(
                ref,
                cur,
                # the model assumes first-order shape functions and quintic-spline gradients
                settings=DICSettings(
                    subset_size_px=n,
                    step_px=step_px,
                    zncc_min=0.0,
                    order=1,
                    interpolation="bspline5",
                ),
            )
            ok = res.valid
            assert ok.mean() > 0.9
            meas += [_robust_sd(res.u[ok]), _robust_sd(res.v[ok])]
        sub = rep.subset(n)
        limit = 0.5 * (sub.limit_u_px + sub.limit_v_px)
        rows.append((n, pred, float(np.mean(meas)), sub.sssig_u_px, limit))
    print(f"\n{sample}: noise sigma {rep.noise_sigma:.3f} (pair)")
    for n, pred, meas, sssig, limit in rows:
        print(
            f"  subset {n}: predicted {pred:.5f} px (SSSIG formula {sssig:.5f}, Cramér-Rao limit "
            f"{limit:.5f}), DIC engine {meas:.5f} px, ratio {pred / meas:.3f}"
        )
    for n, pred, meas, _, limit in rows:
        # 20 %: the tolerance; the model is linear and ignores the scale-noise coupling
        assert pred == pytest.approx(meas, rel=0.20), f"{sample} subset {n}"
        # no estimator beats the limit (10 %: the limit's own sampling error over the subsets)
        assert meas > 0.9 * limit, f"{sample} subset {n}"


@pytest.mark.parametrize("sample", ["Sample3", "Sample4"])
def test_predicted_noise_matches_dic_engine(shared_data, sample):
    _compare(shared_data, sample, (21, 31, 41), step_px=16, shifted=False)


@pytest.mark.slow
@pytest.mark.parametrize("sample", ["Sample3", "Sample4"])
def test_predicted_noise_matches_dic_engine_dense_and_shifted(shared_data, sample):
    _compare(shared_data, sample, (21, 31, 41), step_px=8, shifted=True)


def test_single_image_noise_estimate_on_challenge_images(shared_data):
    ref3, zero3, _ = _load(shared_data, "Sample3")
    ref4, zero4, _ = _load(shared_data, "Sample4")
    # Sample 4 (both images noisy, coarse low-contrast speckle): within 10 % of the pair value
    assert estimate_noise_sigma(ref4) == pytest.approx(noise_from_pair(ref4, zero4), rel=0.10)
    # Sample 3 (fine, sharp speckle, noise-free reference): texture leaks in, an upper bound
    assert estimate_noise_sigma(zero3) > noise_from_pair(ref3, zero3)


def test_speckle_cli_json_and_map(shared_data, tmp_path, capsys):
    import tifffile

    root = shared_data("dic-challenge-1", "Sample3")
    crop = tmp_path / "crop.tif"  # a 256 x 256 crop keeps the test fast
    tifffile.imwrite(crop, tifffile.imread(root / "Sample3 Reference.tif")[128:384, 128:384])
    png = tmp_path / "map.png"
    argv = ["speckle", str(crop), "--noise-sigma", "1.08", "--target-noise-px", "0.004"]
    assert main([*argv, "--map", str(png), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # Sample 3 at sigma 1.08: 31 px gives ~0.0037 px, 25 px ~0.0045 px (engine-checked above)
    assert out["noise_source"] == "given" and out["recommended_subset_px"] == 31
    assert [s["subset_size_px"] for s in out["subsets"]] == [21, 31, 41]
    assert 8 < out["speckle_diameter_px"] < 11  # Sample 3 speckles: ~9.5 px autocorrelation FWHM
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "extra",
    [
        ["--subsets", "20"],
        ["--subsets", "a,b"],
        ["--noise-sigma", "-1"],
        ["--target-noise-px", "0"],
        ["--noise-sigma", "1", "--noise-pair", "x.tif"],
        ["--map", "map.jpg", "--noise-sigma", "1"],
    ],
)
def test_speckle_cli_bad_input(shared_data, extra, capsys):
    root = shared_data("dic-challenge-1", "Sample3")
    assert main(["speckle", str(root / "Sample3 Reference.tif"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_speckle_cli_missing_file(tmp_path, capsys):
    assert main(["speckle", str(tmp_path / "none.tif")]) == 2
    assert "none.tif" in capsys.readouterr().err


def test_roi_limits_the_analysis():
    img = _gaussian_speckle((160, 160), 4.0, seed=6)
    img[:, 80:] = 40.0  # right half blank: no texture
    roi = np.zeros(img.shape, bool)
    roi[10:150, 10:78] = True
    rep = analyse_speckle(img, roi=roi, noise_sigma=1.0, subset_sizes=(21,))
    assert rep.roi_pixels == roi.sum()
    # centres whose 21 x 21 subset fits in the 140 x 68 ROI: (140 - 20) * (68 - 20)
    assert rep.subset(21).n_subsets == 120 * 48
    full = analyse_speckle(img, noise_sigma=1.0, subset_sizes=(21,))
    assert full.subset(21).weak_fraction > 0.3  # blank half: texture too weak there
    assert rep.subset(21).weak_fraction == 0.0


def test_translation_limit_removes_the_noise_energy():
    # clean gradients + σ: the limit from the noisy image equals the one from the clean image
    # (to 4 %: the noise energy of a 31 px subset scatters by ~8 %, the median by less)
    from panodic.design.subset_noise import translation_limit

    rng = np.random.default_rng(9)
    clean = ndimage.gaussian_filter(rng.normal(0, 60, (160, 160)), 2.2) * 6 + 100
    sigma = 5.0
    noisy = clean + rng.normal(0, sigma, clean.shape)
    centres = np.array([[x, y] for y in range(24, 140, 12) for x in range(24, 140, 12)])
    gain = gradient_noise_gain()
    ref_u, ref_v = translation_limit(*spline_gradients(clean), centres, 31, sigma, 0.0)
    got_u, got_v = translation_limit(*spline_gradients(noisy), centres, 31, sigma, gain)
    naive_u, _ = translation_limit(*spline_gradients(noisy), centres, 31, sigma, 0.0)
    print(
        f"limit noisy / clean median {np.median(got_u / ref_u):.3f} {np.median(got_v / ref_v):.3f}"
        f", without the correction {np.median(naive_u / ref_u):.3f}"
    )
    assert np.median(got_u / ref_u) == pytest.approx(1.0, abs=0.04)
    assert np.median(got_v / ref_v) == pytest.approx(1.0, abs=0.04)
    assert np.median(naive_u / ref_u) < 0.95  # the textbook formula is optimistic on noisy images
    # noise only: the texture energy left is the noise energy's scatter around zero, so about half
    # of the subsets have none (inf) and the rest a limit well above the textured image's
    pure = rng.normal(0, sigma, (160, 160))
    flat_u, _ = translation_limit(*spline_gradients(pure), centres, 31, sigma, gain)
    assert 0.3 < np.mean(np.isinf(flat_u)) < 0.7
    assert np.min(flat_u) > 3 * np.max(got_u)  # measured 4.2x


@pytest.mark.parametrize("order", [1, 2])
def test_point_noise_matches_the_engine_point_by_point(order):
    # the per-point prediction that `panodic dic` writes (sd_u, sd_v) against the SD of the engine
    # over 8 noise realisations of a zero-motion pair (σ = 3 grey, 21 px subsets, 49 points):
    # over all points within 15 % (the SD of an 8-sample SD is ~25 % per point, ~4 % pooled)
    from panodic.design.subset_noise import point_noise
    from panodic.dic import DICSettings, correlate

    clean = _gaussian_speckle((200, 200), 4.0, seed=5)
    sigma = 3.0
    xy = np.array([[x, y] for y in range(40, 161, 20) for x in range(40, 161, 20)], float)
    rng = np.random.default_rng(6)
    us, vs = [], []
    settings = DICSettings(subset_size_px=21, order=order)
    for _ in range(8):
        f = clean + rng.normal(0, sigma, clean.shape)
        g = clean + rng.normal(0, sigma, clean.shape)
        r = correlate(f, g, xy, settings=settings, guess=np.zeros(2))
        assert r.valid.all()
        us.append(r.u), vs.append(r.v)
    meas_u, meas_v = np.std(us, axis=0), np.std(vs, axis=0)
    pred_u, pred_v = point_noise(clean + rng.normal(0, sigma, clean.shape), xy, 21, sigma,
                                 order=order)
    ratio = np.sqrt(np.mean(pred_u**2 + pred_v**2) / np.mean(meas_u**2 + meas_v**2))
    print(f"point noise, order {order}: predicted RMS {np.sqrt(np.mean(pred_u**2)):.4f} px, "
          f"engine {np.sqrt(np.mean(meas_u**2)):.4f} px, ratio {ratio:.3f}")
    assert ratio == pytest.approx(1.0, abs=0.15)
    out_u, _ = point_noise(clean, [[2.0, 2.0]], 21, sigma)  # the subset leaves the image
    assert np.isnan(out_u[0])
