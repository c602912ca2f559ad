"""Dot detection (sub-pixel centres), planar-grid ordering, MultiDIC's real cylindrical target."""

import cv2
import numpy as np
import pytest

from panodic.calib.dots import detect_dots, order_cylinder_columns, order_planar_grid
from panodic.calib.multidic import calibrate_multidic
from panodic.errors import CalibrationError

MULTIDIC_RMS_3D_MM = (
    0.060  # MultiDIC's own reconstruction of its 100 shared dots (reference result)
)


def _render_dots(centres, radius, shape=(480, 640), ss=8, bright=220.0, dark=40.0):
    """Anti-aliased dark disks (ss x supersampling); pixel centres at integer coordinates."""
    big = np.full((shape[0] * ss, shape[1] * ss), 255, np.uint8)
    for x, y in centres:
        c = (int(round((x + 0.5 - 0.5 / ss) * ss * 16)), int(round((y + 0.5 - 0.5 / ss) * ss * 16)))
        cv2.circle(big, c, int(round(radius * ss * 16)), 0, -1, lineType=cv2.LINE_8, shift=4)
    img = big.reshape(shape[0], ss, shape[1], ss).mean(axis=(1, 3)) / 255.0
    return dark + (bright - dark) * img


def test_subpixel_centres_on_a_perspective_grid():
    rng = np.random.default_rng(3)
    grid = np.stack(np.meshgrid(np.arange(8), np.arange(6)), axis=-1).reshape(-1, 2).astype(float)
    H = np.array([[48.0, 6.0, 90.0], [-4.0, 50.0, 70.0], [1e-4, 2e-4, 1.0]])
    centres = cv2.perspectiveTransform(grid.reshape(-1, 1, 2), H).reshape(-1, 2)
    centres += rng.uniform(-0.5, 0.5, centres.shape)  # arbitrary sub-pixel positions
    image = _render_dots(centres, radius=9.0)
    image += rng.normal(0, 1.0, image.shape)  # 1 grey level of noise
    dots = detect_dots(image, dot_size_px=24)
    assert len(dots) == 48
    ordered = order_planar_grid(dots.xy, 8, 6)
    assert not np.isnan(ordered).any()
    err = ordered.reshape(-1, 2) - centres
    # disks of 9 px radius, 8x supersampled edges, noise 1 grey level: centroid error << 0.05 px
    assert np.abs(err).max() < 0.05
    assert np.sqrt(np.mean(err**2)) < 0.02


def test_contrast_and_size_filters_reject_clutter():
    image = _render_dots([(100.0, 100.0), (200.0, 100.0)], radius=8.0)
    image[300:304, 50:400] = 40.0  # a long dark line: elongated, rejected
    image[400:460, 500:560] = 40.0  # a large dark block: too big
    image[380:384, 100:104] = 200.0  # faint speck: too small and low contrast
    dots = detect_dots(image, dot_size_px=20)
    assert np.allclose(np.sort(dots.xy[:, 0]), [100.0, 200.0], atol=0.05)


def test_cylinder_columns_are_chained_bottom_up():
    xs, ys = np.meshgrid([100.0, 160.0, 215.0], 400.0 - 30.0 * np.arange(10))
    pts = np.column_stack([xs.T.ravel(), ys.T.ravel()])
    pts = np.vstack(
        [pts, [[300.0, 50.0], [160.0, 100.0]]]
    )  # a stray dot and a label above a column
    cols = order_cylinder_columns(pts, 10)
    assert len(cols) == 2  # the middle column has an extra dot on top -> not 10 long
    assert cols[0][0, 1] == 400.0 and cols[0][-1, 1] == 130.0 and cols[1][0, 0] == 215.0
    areas = np.r_[np.full(30, 100.0), 100.0, 20.0]  # the label is much smaller than a dot
    assert len(order_cylinder_columns(pts, 10, areas)) == 3
    with pytest.raises(CalibrationError):
        order_cylinder_columns(pts[:5], 10)


@pytest.fixture(scope="module")
def multidic(shared_data):
    # every 3rd checkerboard image (9 of 25) keeps the default run short; the full set is below
    return calibrate_multidic(shared_data("multidic"), checkerboard_step=3)


def test_multidic_two_view_reconstruction_beats_multidic(multidic):
    """DLT for 201 and 202 from our dots (undistorted with our checkerboard intrinsics)."""
    rms = multidic.rms_3d_mm
    print(
        f"\nMultiDIC target, {len(multidic.shared_labels)} shared dots: RMS 3-D error {rms:.4f} mm "
        f"(MultiDIC {MULTIDIC_RMS_3D_MM} mm); DLT RMS {multidic.dlt_rms_px}"
    )
    assert len(multidic.shared_labels) == 100  # MultiDIC's shared set: printed columns 5..9
    assert rms <= MULTIDIC_RMS_3D_MM  # issue #5 goal
    assert np.abs(multidic.errors_mm.mean(axis=0)).max() < 0.01  # no bias beyond 10 um
    assert all(v < 0.5 for v in multidic.dlt_rms_px.values())  # px
    # pinhole + distortion refined on the 3-D target: better still (0.048 mm with all images)
    print(f"refined pinhole cameras: RMS 3-D error {multidic.rms_3d_pinhole_mm:.4f} mm")
    assert multidic.rms_3d_pinhole_mm < 0.9 * MULTIDIC_RMS_3D_MM


def test_multidic_centroids_agree_with_multidics(multidic, shared_data):
    """Our undistorted centres vs MultiDIC's (its own distortion model, 1-based pixels)."""
    folder = shared_data("multidic", "exported_text")
    for name, columns in (("201", range(2, 9)), ("202", range(4, 12))):
        theirs = np.loadtxt(folder / f"DLT_cam{name}_imageCentroids.csv", delimiter=",") - 1.0
        lab, ours = multidic.labels[name], multidic.xy_undistorted_px[name]
        index = {tuple(v): k for k, v in enumerate(lab)}
        mine = np.array([ours[index[(r, c)]] for c in columns for r in range(20)])
        diff = np.linalg.norm(mine - theirs, axis=1)
        print(
            f"\ncamera {name}: |ours - MultiDIC| median {np.median(diff):.3f} px, "
            f"max {diff.max():.3f} px"
        )
        # the two undistortions differ (different checkerboard calibrations): agree within ~1 px
        assert np.median(diff) < 1.0 and diff.max() < 3.0


@pytest.mark.slow
def test_multidic_full_checkerboard_set(shared_data):
    result = calibrate_multidic(shared_data("multidic"))
    print(
        f"\nfull set: RMS 3-D error {result.rms_3d_mm:.4f} mm (DLT), "
        f"{result.rms_3d_pinhole_mm:.4f} mm (refined pinhole), DLT RMS {result.dlt_rms_px}"
    )
    assert result.rms_3d_mm <= MULTIDIC_RMS_3D_MM
    assert result.rms_3d_pinhole_mm < 0.85 * MULTIDIC_RMS_3D_MM


def test_multidic_target_file_not_matching_is_reported(shared_data, tmp_path):
    """A target file that does not match the images: the error names the image and what to check."""
    import shutil

    src = shared_data("multidic")
    (tmp_path / "calibrationObjectImages").symlink_to(src / "calibrationObjectImages")
    (tmp_path / "exported_text").mkdir()
    rows = np.loadtxt(src / "exported_text" / "calibrationObject_P3d_20x14x3.csv", delimiter=",")
    shuffled = rows[np.random.default_rng(0).permutation(len(rows))]
    np.savetxt(
        tmp_path / "exported_text" / "calibrationObject_P3d_20x14x3.csv", shuffled, delimiter=","
    )
    for name in ("201", "202"):  # three checkerboard views are enough to reach the dot stage
        (tmp_path / "BAcheckerboardImages" / name).mkdir(parents=True)
        for f in sorted((src / "BAcheckerboardImages" / name).glob("*.jpg"))[:3]:
            shutil.copy(f, tmp_path / "BAcheckerboardImages" / name / f.name)
    with pytest.raises(CalibrationError, match=r"201\.jpg.*do not fit the target.*target file"):
        calibrate_multidic(tmp_path)
