"""Image file reading / writing: round trips, formats, and clear errors for bad files."""

import numpy as np
import pytest

from panodic.errors import ImageError, InputError
from panodic.io import read_image, read_mask, write_image


@pytest.mark.parametrize(
    "suffix,dtype",
    [
        (".tif", np.uint8),
        (".tif", np.uint16),
        (".tiff", np.float32),
        (".png", np.uint8),
        (".png", np.uint16),
        (".bmp", np.uint8),
    ],
)
def test_round_trip_grey(tmp_path, suffix, dtype):
    rng = np.random.default_rng(1)
    hi = 1.0 if np.dtype(dtype).kind == "f" else np.iinfo(dtype).max
    arr = (rng.random((37, 53)) * hi).astype(dtype)
    path = write_image(tmp_path / f"a{suffix}", arr)
    back = read_image(path)
    assert back.dtype == dtype and back.shape == (37, 53)
    np.testing.assert_array_equal(back, arr)  # lossless formats: exact
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"a{suffix}"]  # no temp file left


def test_round_trip_colour_is_rgb(tmp_path):
    arr = np.zeros((8, 9, 3), np.uint8)
    arr[..., 0] = 200  # red channel
    for suffix in (".png", ".tif"):
        back = read_image(write_image(tmp_path / f"c{suffix}", arr))
        np.testing.assert_array_equal(back, arr)


def test_jpeg_reads(tmp_path):
    arr = np.full((16, 16), 128, np.uint8)
    back = read_image(write_image(tmp_path / "g.jpg", arr))
    assert back.shape[:2] == (16, 16)
    assert abs(float(np.mean(back)) - 128) < 2  # lossy, but a flat grey stays grey


def test_missing_file_names_it(tmp_path):
    with pytest.raises(ImageError, match="not found.*nope.tif"):
        read_image(tmp_path / "nope.tif")


@pytest.mark.parametrize("name", ["text.png", "text.tif", "text.dat"])
def test_not_an_image(tmp_path, name):
    path = tmp_path / name
    path.write_text("this is not an image\n")
    with pytest.raises(ImageError, match=name):
        read_image(path)


def test_empty_and_folder(tmp_path):
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(ImageError, match="empty"):
        read_image(tmp_path / "empty.png")
    with pytest.raises(ImageError, match="folder"):
        read_image(tmp_path)


def test_corrupt_truncated_png(tmp_path):
    good = write_image(tmp_path / "x.png", np.arange(64 * 64, dtype=np.uint16).reshape(64, 64))
    data = good.read_bytes()
    bad = tmp_path / "bad.png"
    bad.write_bytes(data[: len(data) // 3])
    with pytest.raises(ImageError, match="bad.png"):
        read_image(bad)


def test_read_mask(tmp_path):
    m = np.zeros((20, 30), np.uint8)
    m[5:15, 10:20] = 255
    path = write_image(tmp_path / "m.png", m)
    mask = read_mask(path, shape=(20, 30))
    assert mask.dtype == bool and mask.sum() == 100
    with pytest.raises(ImageError, match="shape"):
        read_mask(path, shape=(21, 30))


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    path = write_image(tmp_path / "k.png", np.ones((4, 4), np.uint8))
    with pytest.raises(InputError, match="float"):
        write_image(path, np.ones((4, 4), np.float64))
    np.testing.assert_array_equal(read_image(path), np.ones((4, 4), np.uint8))
    assert [p.name for p in tmp_path.iterdir()] == ["k.png"]


def test_write_into_missing_folder(tmp_path):
    with pytest.raises(ImageError, match="does not exist"):
        write_image(tmp_path / "no" / "a.png", np.ones((4, 4), np.uint8))


def test_real_challenge_image(shared_data):
    path = shared_data("dic-challenge-1", "Sample3", "Sample3 Reference.tif")
    img = read_image(path)
    assert img.shape == (512, 512) and img.dtype == np.uint8
