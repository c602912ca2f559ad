"""Camera JSON files: exact round trip, versioning, clear errors."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.camera import Camera, DLTCamera, intrinsic_matrix, load_camera_json, save_camera_json
from panodic.camera.io import camera_from_document, camera_to_document
from panodic.errors import CalibrationError

K = intrinsic_matrix(2401.123456789, 2379.5, 1630.25, 1221.75, skew=0.3)
CAM = Camera(
    K,
    [-0.21, 0.09, 0.0012, -0.0015, -0.012],
    Rotation.from_rotvec([0.1, -0.2, 0.05]).as_matrix(),
    [5.0, -3.0, 250.0],
    (3264, 2448),
    name="cam0",
)


def test_pinhole_round_trip_is_exact(tmp_path):
    path = tmp_path / "cam.json"
    save_camera_json(path, CAM)
    doc = json.loads(path.read_text())
    assert doc["format"] == "panodic-camera" and doc["version"] == 1
    assert doc["units"] == {"length": "mm", "image": "px"}
    back = load_camera_json(path)
    assert isinstance(back, Camera) and back.name == "cam0" and back.image_size == (3264, 2448)
    for name in ("K", "dist", "R", "t"):
        np.testing.assert_array_equal(getattr(back, name), getattr(CAM, name))  # repr floats: exact


def test_dlt_round_trip_is_exact(tmp_path):
    dcam = DLTCamera(CAM.projection_matrix, (3264, 2448), name="d1")
    path = tmp_path / "d.json"
    save_camera_json(path, dcam)
    back = load_camera_json(path)
    assert isinstance(back, DLTCamera) and back.name == "d1"
    np.testing.assert_array_equal(back.P, dcam.P)


def test_dlt_with_undefined_L_saves(tmp_path):
    P = CAM.projection_matrix.copy()
    P[2, 3] = 0.0  # world origin on the principal plane: L undefined
    path = tmp_path / "d.json"
    save_camera_json(path, DLTCamera(P, (10, 10)))
    assert json.loads(path.read_text())["camera"]["L"][0] is None
    np.testing.assert_array_equal(load_camera_json(path).P, P)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.pop("format"), "not a panodic camera file"),
        (lambda d: d.update(version=99), "version 99"),
        (lambda d: d.update(units={"length": "m", "image": "px"}), "units"),
        (lambda d: d["camera"].update(model="fisheye"), "unknown camera model"),
        (lambda d: d["camera"].pop("K"), "lacks the key 'K'"),
        (lambda d: d["camera"].update(R=[[1, 0, 0], [0, 1, 0], [0, 0, -1]]), "proper rotation"),
    ],
)
def test_bad_documents_raise_clear_errors(mutate, message):
    doc = camera_to_document(CAM)
    mutate(doc)
    with pytest.raises(CalibrationError, match=message):
        camera_from_document(doc)


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(CalibrationError, match="not found"):
        load_camera_json(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(CalibrationError, match="not valid JSON"):
        load_camera_json(bad)
