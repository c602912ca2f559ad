"""Exact-Snell refractive calibration: AquaCal's synthetic set and a synthetic bath wall."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.calib.refractive import FlatRefraction, RefractiveObservation, refractive_bundle_adjust
from panodic.camera.pinhole import Camera, intrinsic_matrix
from panodic.errors import InputError

REL_TOL = 1e-6  # issue #5: noise-free detections -> parameters to 1e-6 relative


def _aquacal(folder):
    gt = json.loads((folder / "ground_truth.json").read_text())
    det = json.loads((folder / "detections.json").read_text())
    names = det["camera_names"]
    cams = []
    for n in names:  # AquaCal works in metres; panodic in mm
        i, e = gt["intrinsics"][n], gt["extrinsics"][n]
        cams.append(
            Camera(
                i["K"], i["dist_coeffs"], e["R"], np.array(e["t"]) * 1000, tuple(i["image_size"]), n
            )
        )
    board = gt["board_config"]
    nx, ny = board["squares_x"] - 1, board["squares_y"] - 1
    ids = np.arange(nx * ny)  # ChArUco inner corner id = row * (squares_x - 1) + column
    square = board["square_size"] * 1000
    corners = np.column_stack([(ids % nx) * square, (ids // nx) * square, np.zeros(len(ids))])
    frames = sorted(int(f) for f, v in det["frames"].items() if v["detections"])
    obs = [
        RefractiveObservation(names.index(n), k, d["corner_ids"], d["corners_2d"])
        for k, f in enumerate(frames)
        for n, d in det["frames"][str(f)]["detections"].items()
    ]
    poses = []
    for f in frames:  # world_from_board
        p = gt["board_poses"][f]
        poses.append((Rotation.from_rotvec(p["rvec"]).as_matrix(), np.array(p["tvec"]) * 1000))
    # AquaCal's per-camera interface distance: the water surface z seen by each camera
    water = np.array([gt["water_zs"][n] * 1000 for n in names])
    return cams, corners, obs, poses, water


def test_aquacal_water_surface_and_poses_from_perturbed_start(shared_data):
    cams, corners, obs, poses, water = _aquacal(shared_data("aquacal", "small_synthetic"))
    rng = np.random.default_rng(0)
    start_cams = (
        [cams[0]]
        + [  # camera 0 is the world frame (AquaCal's gauge)
            c.with_pose(
                Rotation.from_rotvec(rng.normal(0, 0.01, 3)).as_matrix() @ c.R,
                c.t + rng.normal(0, 3, 3),
            )
            for c in cams[1:]
        ]
    )
    start_poses = [
        (Rotation.from_rotvec(rng.normal(0, 0.02, 3)).as_matrix() @ r, t + rng.normal(0, 5, 3))
        for r, t in poses
    ]
    # start: surface tilted by 0.8 deg, 5 mm off per camera, water index 1.36 instead of 1.333
    tilted = Rotation.from_rotvec([0.01, -0.01, 0.0]).apply([0, 0, 1.0])
    start = FlatRefraction(tilted, water + rng.normal(0, 5.0, len(water)), indices=(1.0, 1.36))
    res = refractive_bundle_adjust(
        start_cams, corners, obs, start, start_poses, refine_normal=True, refine_indices=(1,)
    )
    assert res.rms_px < 1e-9
    assert np.degrees(np.arccos(min(1.0, res.refraction.normal[2]))) < 1e-6  # surface level
    assert abs(res.refraction.indices[1] - 1.333) < REL_TOL * 1.333
    assert np.abs(res.refraction.distances_mm / water - 1).max() < REL_TOL
    for est, cam in zip(res.cameras, cams, strict=True):
        assert np.abs(est.R - cam.R).max() < REL_TOL
        assert np.linalg.norm(est.t - cam.t) <= REL_TOL * max(np.linalg.norm(cam.t), 1.0)
    for (r, t), (r0, t0) in zip(res.board_poses, poses, strict=True):
        assert np.abs(r - r0).max() < REL_TOL and np.linalg.norm(t - t0) < REL_TOL * np.linalg.norm(
            t0
        )


def _prism_dots(half=12.5):
    """Dots on the four faces of a square prism; returns points and each point's face normal."""
    s = np.linspace(-10, 10, 6)
    pts, normals = [], []
    for a in np.radians([0.0, 90.0, 180.0, 270.0]):
        n, tng = np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])
        pts += [half * n + u * tng + [0.0, 0.0, z] for u in s for z in np.linspace(-15, 15, 6)]
        normals += [n] * 36
    return np.array(pts), np.array(normals)


def test_bath_wall_pose_thickness_and_index():
    """Two cameras ~40 deg off the normal of a tilted 5 mm acrylic wall, a prism in the water
    fixed in the world (each camera sees two faces). All of wall pose, thickness, water index and
    camera poses from a perturbed start."""
    k = intrinsic_matrix(4000.0, 4000.0, 1024.0, 1024.0)
    target, face_normals = _prism_dots()
    normal = Rotation.from_euler("xz", [0.7, -1.2], degrees=True).apply([1.0, 0.0, 0.0])
    truth = FlatRefraction(
        normal, offset_mm=-60.0, thicknesses_mm=(5.0,), indices=(1.0, 1.49, 1.333)
    )
    cams = [
        Camera.look_at(k, [-220.0, y, 20.0], [0, 0, 0], image_size=(2048, 2048), name=f"c{j}")
        for j, y in enumerate((-200.0, 200.0))
    ]
    obs = []
    for j, cam in enumerate(cams):
        xy, ok = truth.view(cam, j).project(target)
        facing = np.einsum("ij,ij->i", cam.center - target, face_normals) > 0  # faces it can see
        ids = np.flatnonzero(ok & facing)
        assert len(ids) == 72
        obs.append(RefractiveObservation(j, -1, ids, xy[ids]))
    rng = np.random.default_rng(5)
    start_cams = [
        c.with_pose(
            Rotation.from_rotvec(rng.normal(0, 0.005, 3)).as_matrix() @ c.R,
            c.t + rng.normal(0, 1.0, 3),
        )
        for c in cams
    ]
    start = FlatRefraction(
        Rotation.from_rotvec([0, 0.01, 0.01]).apply(normal),
        offset_mm=-61.0,
        thicknesses_mm=(5.5,),
        indices=(1.0, 1.49, 1.34),
    )
    res = refractive_bundle_adjust(
        start_cams,
        target,
        obs,
        start,
        None,
        fixed_cameras=(),
        refine_normal=True,
        refine_thickness=True,
        refine_indices=(2,),
    )
    assert res.rms_px < 1e-9
    r = res.refraction
    assert np.degrees(np.arccos(min(1.0, r.normal @ normal))) < 1e-6  # wall orientation, deg
    assert abs(r.offset_mm + 60.0) < 1e-6 * 60.0 and abs(r.thicknesses_mm[0] - 5.0) < 1e-6 * 5.0
    assert abs(r.indices[2] - 1.333) < 1e-6
    for est, cam in zip(res.cameras, cams, strict=True):
        assert np.linalg.norm(est.center - cam.center) < 1e-6 * np.linalg.norm(cam.center)


def test_input_errors():
    cam = Camera.look_at(
        intrinsic_matrix(1000, 1000, 500, 500),
        [0, 0, -100],
        [0, 0, 0],
        up=(0, 1, 0),
        image_size=(1000, 1000),
    )
    with pytest.raises(InputError):
        FlatRefraction([0, 0, 1], [10.0], indices=(1.0,))
    refr = FlatRefraction([0, 0, 1], [10.0, 20.0])
    with pytest.raises(InputError, match="distances_mm"):
        refractive_bundle_adjust([cam], np.zeros((1, 3)), [], refr)
    with pytest.raises(InputError, match="frame"):
        refractive_bundle_adjust(
            [cam, cam], np.zeros((1, 3)), [RefractiveObservation(0, 3, [0], [[1, 2]])], refr
        )
