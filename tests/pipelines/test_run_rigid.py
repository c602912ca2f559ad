"""[strain] rigid-motion options of `panodic run` (pipelines.run_rigid) on known motions."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from panodic.errors import ConfigError
from panodic.io.config import validate
from panodic.io.results import StateResult, SurfaceResults
from panodic.pipelines.run_rigid import apply_rigid_options, report_tables
from panodic.surface.mesh import tube_mesh
from panodic.surface.smoothing import smoothed_strain
from panodic.surface.strain import triangle_strain

NOISE_MM = 0.002  # position noise per point and state
AXIS = (np.zeros(3), np.array([0.0, 0.0, 1.0]))


def _config(**strain):
    return validate({
        "rig": {"type": "surround"},
        "images": {"pattern": "{camera}/{state}.tif", "cameras": ["a", "b"],
                   "states": ["ref", "shift", "inflate"]},
        "strain": {"gauge_length_mm": 1.5, **strain},
    })


def _state(name, ref, pts, tri):
    ts = triangle_strain(ref, pts, tri, axis=AXIS)
    sm = smoothed_strain(ref, pts, 1.5, axis=AXIS)
    pf = {"displacement_mm": pts - ref, "smoothed_E1": sm.E1, "smoothed_E_cc": sm.E_cc,
          "smoothed_E_aa": sm.E_aa, "smoothed_E_ca": sm.E_ca}
    cf = {k: v for k, v in ts.fields().items() if np.ndim(v) == 1}
    return StateResult(name, pts, np.ones(len(pts), bool), pf, cf)


@pytest.fixture(scope="module")
def results():
    rng = np.random.default_rng(0)
    psi, z = np.meshgrid(np.linspace(-np.pi, np.pi, 90, endpoint=False), np.arange(12) * 0.3)
    ref0 = np.column_stack([4 * np.cos(psi.ravel()), 4 * np.sin(psi.ravel()), z.ravel()])
    tri = tube_mesh(ref0, *AXIS)
    rot = Rotation.from_euler("xyz", [0.3, -0.2, 1.0], degrees=True).as_matrix()
    move = np.array([0.5, -0.2, 0.1])

    def noisy(p):
        return p + rng.normal(0, NOISE_MM, p.shape)

    ref = noisy(ref0)
    shift = noisy(ref0 @ rot.T + move)
    inflate = noisy((ref0 * [1.05, 1.05, 1.0]) @ rot.T + move)
    states = (StateResult("ref", ref, np.ones(len(ref), bool)), _state("shift", ref, shift, tri),
              _state("inflate", ref, inflate, tri))
    return SurfaceResults(tri, states), rot, move


def test_rigid_motion_reported_and_removed(results):
    res, rot, move = results
    out, rep = apply_rigid_options(_config(remove_rigid_motion=True), res)
    m = rep["rigid_motion"]["shift"]
    # Kabsch on 1080 points with 2 um noise: the translation (about the origin, 4 mm from the
    # points: rotation noise x lever arm) to 0.5 um, the rotation to 1e-3 deg
    np.testing.assert_allclose(m["translation_mm"], move, atol=5e-4)
    angle = np.degrees(np.arccos((np.trace(rot) - 1) / 2))
    assert m["rotation_deg"] == pytest.approx(angle, abs=1e-3)
    # what is left of a rigid state: the noise of both states, √2 · √3 · 2 um in 3-D
    assert m["residual_rms_mm"] == pytest.approx(np.sqrt(6) * NOISE_MM, rel=0.1)
    d = out.state("shift").point_fields["displacement_mm"]
    assert np.sqrt(np.mean(np.sum(d**2, axis=1))) == pytest.approx(m["residual_rms_mm"], rel=1e-6)
    # the inflation keeps its radial 5 % (0.2 mm at r = 4 mm) once the rigid part is gone
    di = out.state("inflate").point_fields["displacement_mm"]
    radial = np.einsum("ij,ij->i", di[:, :2], out.states[0].points[:, :2]) / 4.0
    assert np.median(radial) == pytest.approx(0.2, abs=0.01)
    assert out.metadata["rigid_motion_removed"] is True
    assert "noise_floor" not in rep
    # strains are untouched (rigid motion does not strain)
    np.testing.assert_array_equal(out.state("inflate").cell_fields["E1"],
                                  res.state("inflate").cell_fields["E1"])


def test_noise_floor_of_a_rigid_state(results):
    res, _, _ = results
    out, rep = apply_rigid_options(_config(rigid_states=["shift"]), res)
    # displacements kept as measured without remove_rigid_motion; the report is in the metadata
    np.testing.assert_array_equal(out.state("shift").point_fields["displacement_mm"],
                                  res.state("shift").point_fields["displacement_mm"])
    assert out.metadata["noise_floor"] == rep["noise_floor"]
    assert "rigid_motion_removed" not in out.metadata
    floor = rep["noise_floor"]["shift"]
    assert floor["displacement_rms_mm"] == pytest.approx(np.sqrt(6) * NOISE_MM, rel=0.1)
    # strain of pure noise: zero-mean components, E1 biased positive (2 um over 0.3 mm triangles)
    for key in ("smoothed_E_cc_rms", "smoothed_E_aa_rms", "triangle_E_cc_rms"):
        assert 0 < floor[key] < 0.02
    assert floor["smoothed_E_cc_rms"] < floor["triangle_E_cc_rms"]  # the gauge averages noise
    assert floor["triangle_E1_mean"] > 0
    tables = report_tables(rep)
    assert "noise floor: rigid state shift" in tables
    assert "shift" in tables["rigid motion per state (best fit)"]


@pytest.mark.parametrize("states", [["ref"], ["nope"]])
def test_rigid_states_must_be_measured_states(states):
    with pytest.raises(ConfigError, match="strain.rigid_states"):
        _config(rigid_states=states)
