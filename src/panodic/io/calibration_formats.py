"""Calibration files of other DIC tools, read into (and OpenCV written from) a RigCalibration.

- OpenCV FileStorage YAML / XML (``cv2.FileStorage``): panodic's own export (``cam<i>_K`` ...),
  OpenCV's sample calibration keys (``camera_matrix``, ``distortion_coefficients``,
  ``image_width``, ``image_height``) and stereo keys (``M1 D1 M2 D2 R T``).
- DICe camera-system XML (``xml_file_format = DICe_xml_camera_system_file``); Euler angles in
  degrees, ``R = Rz(gamma) Ry(beta) Rx(alpha)``, world->camera (or camera 0 -> camera 1 when
  ``extrinsics_relative_camera_to_camera`` is true).
- VIC-3D ``cal.xml`` (the layout DICe reads: ``INTRINSICS cx cy fx fy skew``, ``ORIENTATION
  alpha beta gamma tx ty tz`` world->camera, radial kappa1..3 as the last three ``DISTORTION``
  numbers, image size from ``polygonmask``).
- MultiDIC DLT parameters (``DLT_cam*_params.txt``: 11 numbers, ``#`` comments).

:func:`panodic.io.calibration_files.load_calibration` recognises these by content. Every error
names the file.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from panodic.camera.dlt import DLTCamera
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import CalibrationError, PanodicError
from panodic.io.calibration_files import RigCalibration, fail, read_text, unique_names

__all__ = [
    "read_opencv_storage",
    "write_opencv_yaml",
    "read_dice_xml",
    "read_vic3d_xml",
    "read_multidic_dlt",
    "numbers",
]


# ------------------------------------------------------------------------------ OpenCV
def _fs_mat(fs, key):
    node = fs.getNode(key)
    if node.empty():
        return None
    if node.isString():
        return node.string()
    if node.isReal() or node.isInt():
        return node.real()
    mat = node.mat()
    return None if mat is None else np.asarray(mat, dtype=np.float64)


def _dist5(d) -> np.ndarray:
    d = np.zeros(5) if d is None else np.asarray(d, dtype=float).ravel()
    if d.size > 5 and np.any(d[5:] != 0):
        raise CalibrationError(
            f"distortion with {d.size} non-zero coefficients (rational / thin-prism model) is not "
            "supported: recalibrate with k1, k2, p1, p2, k3 only"
        )
    return np.pad(d[:5], (0, max(0, 5 - d.size)))


def read_opencv_storage(path) -> RigCalibration:
    """Cameras from an OpenCV FileStorage YAML / XML file (see the module docstring for keys)."""
    if not os.path.exists(path):
        raise CalibrationError(f"calibration file not found: {os.fspath(path)!r}")
    try:
        fs = cv2.FileStorage(os.fspath(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise fail(path, f"is not an OpenCV FileStorage file ({exc.msg.strip()})") from None
    if not fs.isOpened():
        raise fail(path, "cannot be opened as an OpenCV FileStorage file")
    try:
        cams = []
        width, height = _fs_mat(fs, "image_width"), _fs_mat(fs, "image_height")
        size = (int(width), int(height)) if width is not None and height is not None else None
        n = _fs_mat(fs, "n_cameras")
        if n is not None:
            for i in range(int(n)):
                sz = _fs_mat(fs, f"cam{i}_image_size")
                cams.append(
                    Camera(
                        _fs_mat(fs, f"cam{i}_K"),
                        _dist5(_fs_mat(fs, f"cam{i}_dist")),
                        _fs_mat(fs, f"cam{i}_R"),
                        _fs_mat(fs, f"cam{i}_t").ravel(),
                        tuple(int(v) for v in np.ravel(sz)),
                        _fs_mat(fs, f"cam{i}_name") or "",
                    )
                )
        elif _fs_mat(fs, "M1") is not None:
            if size is None:
                raise fail(path, "lacks image_width / image_height")
            r, t = _fs_mat(fs, "R"), _fs_mat(fs, "T")
            cams.append(
                Camera(
                    _fs_mat(fs, "M1"),
                    _dist5(_fs_mat(fs, "D1")),
                    np.eye(3),
                    np.zeros(3),
                    size,
                    "cam0",
                )
            )
            cams.append(
                Camera(
                    _fs_mat(fs, "M2"),
                    _dist5(_fs_mat(fs, "D2")),
                    np.eye(3) if r is None else r,
                    np.zeros(3) if t is None else t.ravel(),
                    size,
                    "cam1",
                )
            )
        else:
            k = next(
                (
                    m
                    for m in (_fs_mat(fs, key) for key in ("camera_matrix", "cameraMatrix", "K"))
                    if m is not None
                ),
                None,
            )
            if k is None:
                raise fail(
                    path, "has none of the keys n_cameras, M1, camera_matrix, cameraMatrix, K"
                )
            if size is None:
                raise fail(path, "lacks image_width / image_height")
            d = next(
                (
                    m
                    for m in (
                        _fs_mat(fs, key)
                        for key in ("distortion_coefficients", "dist_coeffs", "distCoeffs", "D")
                    )
                    if m is not None
                ),
                None,
            )
            cams.append(Camera(k, _dist5(d), np.eye(3), np.zeros(3), size, "cam0"))
    except PanodicError as exc:
        raise fail(path, str(exc)) from None
    finally:
        fs.release()
    return RigCalibration(unique_names(cams), source=os.fspath(path))


def write_opencv_yaml(path, cameras) -> None:
    """Export pinhole cameras (dict name -> Camera, or RigCalibration) to OpenCV FileStorage YAML.

    Writes ``n_cameras`` and ``cam<i>_{name,K,dist,R,t,image_size}``; one camera also gets
    OpenCV's sample keys, two cameras the stereo keys ``M1 D1 M2 D2 R T`` (cam1_from_cam0).
    """
    cams = cameras.cameras if isinstance(cameras, RigCalibration) else dict(cameras)
    for name, cam in cams.items():
        if not isinstance(cam, Camera):
            raise CalibrationError(
                f"camera {name!r} is a {type(cam).__name__}; only pinhole cameras "
                "can be exported to OpenCV YAML"
            )
    fs = cv2.FileStorage(os.fspath(path), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
    if not fs.isOpened():
        raise fail(path, "cannot be written")
    try:
        fs.write("n_cameras", len(cams))
        for i, (name, cam) in enumerate(cams.items()):
            fs.write(f"cam{i}_name", name)
            fs.write(f"cam{i}_K", cam.K)
            fs.write(f"cam{i}_dist", cam.dist.reshape(1, 5))
            fs.write(f"cam{i}_R", cam.R)
            fs.write(f"cam{i}_t", cam.t.reshape(3, 1))
            fs.write(f"cam{i}_image_size", np.array(cam.image_size, dtype=np.float64).reshape(1, 2))
        first = next(iter(cams.values()))
        fs.write("image_width", int(first.image_size[0]))
        fs.write("image_height", int(first.image_size[1]))
        if len(cams) == 1:
            fs.write("camera_matrix", first.K)
            fs.write("distortion_coefficients", first.dist.reshape(1, 5))
        elif len(cams) == 2:
            a, b = cams.values()
            r = b.R @ a.R.T
            fs.write("M1", a.K), fs.write("D1", a.dist.reshape(1, 5))
            fs.write("M2", b.K), fs.write("D2", b.dist.reshape(1, 5))
            fs.write("R", r), fs.write("T", (b.t - r @ a.t).reshape(3, 1))
    finally:
        fs.release()


# ------------------------------------------------------------------------------ DICe / VIC-3D
def _euler_deg(alpha, beta, gamma) -> np.ndarray:
    """DICe / VIC-3D angles (deg) -> rotation ``Rz(gamma) Ry(beta) Rx(alpha)``."""
    return Rotation.from_euler("xyz", [alpha, beta, gamma], degrees=True).as_matrix()


def numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", text or "")]


def read_dice_xml(path) -> RigCalibration:
    """Cameras from a DICe camera-system XML file."""
    try:
        root = ET.fromstring(read_text(path))
    except ET.ParseError as exc:
        raise fail(path, f"is not valid XML ({exc})") from None
    top = {p.get("name"): p.get("value") for p in root.findall("Parameter")}
    if top.get("xml_file_format") != "DICe_xml_camera_system_file":
        raise fail(
            path,
            "is not a DICe camera-system file (xml_file_format must be "
            "DICe_xml_camera_system_file)",
        )
    relative = str(top.get("extrinsics_relative_camera_to_camera", "false")).lower() == "true"
    cams, poses = [], []
    for i in range(10):
        plist = root.find(f"ParameterList[@name='CAMERA {i}']")
        if plist is None:
            break
        p = {q.get("name"): q.get("value") for q in plist.findall("Parameter")}
        try:
            h, w = (int(v) for v in numbers(p["IMAGE_HEIGHT_WIDTH"]))
            g = {
                k: float(p.get(k, 0.0))
                for k in (
                    "CX",
                    "CY",
                    "FX",
                    "FY",
                    "FS",
                    "K1",
                    "K2",
                    "K3",
                    "P1",
                    "P2",
                    "TX",
                    "TY",
                    "TZ",
                    "ALPHA",
                    "BETA",
                    "GAMMA",
                )
            }
        except (KeyError, ValueError) as exc:
            raise fail(path, f"CAMERA {i} lacks or has a bad {exc}") from None
        model = p.get("LENS_DISTORTION_MODEL", "NO_LENS_DISTORTION")
        if model not in ("OPENCV_LENS_DISTORTION", "NO_LENS_DISTORTION"):
            raise fail(
                path, f"CAMERA {i} uses the lens model {model}; only OPENCV_LENS_DISTORTION is read"
            )
        rot_list = plist.find("ParameterList[@name='rotation_3x3_matrix']")
        if rot_list is not None:
            rows = {q.get("name"): numbers(q.get("value")) for q in rot_list.findall("Parameter")}
            rot = np.array([rows[f"ROW {r}"] for r in range(3)])
        else:
            rot = _euler_deg(g["ALPHA"], g["BETA"], g["GAMMA"])
        poses.append((rot, np.array([g["TX"], g["TY"], g["TZ"]])))
        k = intrinsic_matrix(g["FX"], g["FY"], g["CX"], g["CY"], g["FS"])
        cams.append(
            (
                k,
                np.array([g["K1"], g["K2"], g["P1"], g["P2"], g["K3"]]),
                (w, h),
                p.get("CAMERA_ID") or f"CAMERA {i}",
            )
        )
    if not cams:
        raise fail(path, "has no 'CAMERA 0' parameter list")
    if relative and len(poses) == 2:  # camera 1 given as cam1_from_cam0
        (r0, t0), (r1, t1) = poses
        poses[1] = (r1 @ r0, r1 @ t0 + t1)
    try:
        out = [
            Camera(k, d, r, t, size, name)
            for (k, d, size, name), (r, t) in zip(cams, poses, strict=True)
        ]
    except PanodicError as exc:
        raise fail(path, str(exc)) from None
    return RigCalibration(
        unique_names(out),
        world_frame="camera 0 frame" if not np.any(poses[0][1]) else "",
        source=os.fspath(path),
    )


def read_vic3d_xml(path) -> RigCalibration:
    """Cameras from a VIC-3D ``cal.xml`` file (layout as read by DICe; see the module docstring)."""
    text = read_text(path)
    size_match = re.search(
        r"polygonmask[^>]*width\s*=\s*\"?(\d+)\"?[^>]*height\s*=\s*\"?(\d+)", text, re.I
    )
    if size_match is None:
        raise fail(path, "has no image size (polygonmask width/height); VIC-3D cal.xml expected")
    size = (int(size_match.group(1)), int(size_match.group(2)))
    intr = re.findall(r"<INTRINSICS[^>]*>(.*?)</INTRINSICS>", text, re.S | re.I)
    orient = re.findall(r"<ORIENTATION[^>]*>(.*?)</ORIENTATION>", text, re.S | re.I)
    dist = re.findall(r"<DISTORTION[^>]*>(.*?)</DISTORTION>", text, re.S | re.I)
    if not intr or len(intr) != len(orient):
        raise fail(
            path,
            f"has {len(intr)} INTRINSICS and {len(orient)} ORIENTATION blocks; "
            "expected one of each per camera",
        )
    cams = []
    for i, (it, ot) in enumerate(zip(intr, orient, strict=True)):
        a, o = numbers(it), numbers(ot)
        if len(a) < 4 or len(o) < 6:
            raise fail(
                path,
                f"camera {i}: INTRINSICS needs cx cy fx fy [skew], ORIENTATION needs 6 numbers",
            )
        kappa = numbers(dist[i])[-3:] if i < len(dist) else [0.0, 0.0, 0.0]
        kappa = kappa + [0.0] * (3 - len(kappa))
        k = intrinsic_matrix(a[2], a[3], a[0], a[1], a[4] if len(a) > 4 else 0.0)
        try:
            cams.append(
                Camera(
                    k,
                    [kappa[0], kappa[1], 0.0, 0.0, kappa[2]],
                    _euler_deg(*o[:3]),
                    np.array(o[3:6]),
                    size,
                    f"cam{i}",
                )
            )
        except PanodicError as exc:
            raise fail(path, f"camera {i}: {exc}") from None
    return RigCalibration(unique_names(cams), source=os.fspath(path))


# ------------------------------------------------------------------------------ MultiDIC
def read_multidic_dlt(
    path, image_size=(2464, 3280), name: str | None = None, one_based: bool = True
) -> DLTCamera:
    """A DLT camera from MultiDIC's ``DLT_cam*_params.txt`` (11 numbers; ``#`` lines are comments).

    ``image_size`` is not stored in the file (default: MultiDIC's sample cameras, 2464 x 3280).
    MultiDIC (MATLAB) puts the first pixel's centre at (1, 1); with ``one_based`` the projection is
    shifted by -1 px in x and y to panodic's convention (first pixel centre at (0, 0)).
    """
    values = []
    for line in read_text(path).splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            try:
                values.extend(float(v) for v in line.replace(",", " ").split())
            except ValueError:
                raise fail(
                    path, f"has a non-numeric line {line!r}; expected 11 DLT parameters"
                ) from None
    if len(values) != 11:
        raise fail(
            path, f"holds {len(values)} numbers; a MultiDIC DLT file has exactly 11 (L1..L11)"
        )
    if name is None:
        m = re.search(r"cam(\w+?)_params", os.path.basename(os.fspath(path)))
        name = m.group(1) if m else os.path.splitext(os.path.basename(os.fspath(path)))[0]
    P = np.append(values, 1.0).reshape(3, 4)
    if one_based:
        P = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, -1.0], [0.0, 0.0, 1.0]]) @ P
    try:
        return DLTCamera(P, image_size, name)
    except PanodicError as exc:
        raise fail(path, str(exc)) from None
