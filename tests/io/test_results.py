"""HDF5 results round trip, provenance, atomic writing and clear errors."""

import json

import h5py
import numpy as np
import pytest

from panodic.errors import InputError
from panodic.io.results import (
    FORMAT,
    Provenance,
    StateResult,
    SurfaceResults,
    load_results,
    save_results,
    software_versions,
    state_from_strain,
)
from panodic.surface.mesh import tube_mesh
from panodic.surface.strain import smoothed_strain, triangle_strain


def _results(n_states=3):
    psi = np.linspace(-np.pi, np.pi, 40, endpoint=False)
    P, Z = np.meshgrid(psi, np.linspace(0, 5, 12))
    ref = np.column_stack([4 * np.cos(P.ravel()), 4 * np.sin(P.ravel()), Z.ravel()])
    axis = ([0, 0, 0], [0, 0, 1])
    tri = tube_mesh(ref, *axis)
    rng = np.random.default_rng(0)
    states = []
    for k in range(n_states):
        cur = ref * [1 + 0.02 * k, 1 + 0.02 * k, 1 + 0.01 * k]
        s = triangle_strain(ref, cur, tri, axis=axis)
        sm = smoothed_strain(ref, cur, 2.0, axis=axis)
        quality = {
            "zncc": rng.uniform(0.9, 1, len(ref)),
            "ray_distance_mm": rng.uniform(0, 0.01, len(ref)),
            "n_rays": np.full(len(ref), 2, np.int32),
        }
        states.append(
            state_from_strain(f"config_{k + 1}", cur, s, sm, reference_points=ref, quality=quality)
        )
    prov = Provenance(
        config_text="[dic]\nsubset_size_px = 31  # ünïcode\n",
        calibration_json=json.dumps({"format": "panodic-rig-calibration", "cameras": []}),
    )
    return SurfaceResults(
        triangles=tri,
        states=tuple(states),
        provenance=prov,
        metadata={"axis_point": [0.0, 0.0, 0.0], "radius_mm": 4.0},
    )


def _assert_same(a: SurfaceResults, b: SurfaceResults):
    np.testing.assert_array_equal(a.triangles, b.triangles)
    assert [s.name for s in a.states] == [s.name for s in b.states]
    for sa, sb in zip(a.states, b.states, strict=True):
        np.testing.assert_array_equal(sa.points, sb.points)
        np.testing.assert_array_equal(sa.valid, sb.valid)
        for fa, fb in (
            (sa.point_fields, sb.point_fields),
            (sa.cell_fields, sb.cell_fields),
            (sa.quality, sb.quality),
        ):
            assert set(fa) == set(fb)
            for k in fa:
                np.testing.assert_array_equal(np.asarray(fa[k]), fb[k])
                assert np.asarray(fa[k]).dtype == fb[k].dtype
    assert a.provenance == b.provenance
    assert a.metadata == b.metadata


def test_round_trip(tmp_path):
    res = _results()
    path = save_results(tmp_path / "out" / "results.h5", res)
    back = load_results(path)
    _assert_same(res, back)
    assert back.state("config_2").cell_fields["E_cc"].shape == (len(res.triangles),)
    assert back.n_points == res.n_points
    with h5py.File(path) as f:
        assert f.attrs["format"] == FORMAT and f.attrs["n_states"] == 3
    assert not list((tmp_path / "out").glob(".*"))  # no temporary file left behind


def test_provenance_has_software_versions():
    v = software_versions()
    for key in ("numpy", "scipy", "opencv", "panodic", "python"):
        assert key in v and v[key] not in ("", "absent")


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    path = tmp_path / "r.h5"
    save_results(path, _results(1))
    bad = SurfaceResults(
        triangles=np.zeros((0, 3), int),
        states=(
            StateResult(
                "a",
                np.zeros((2, 3)),
                np.ones(2, bool),
                point_fields={"x": np.array([{}, {}], dtype=object)},
            ),
        ),
    )
    with pytest.raises(TypeError):
        save_results(path, bad)
    assert len(load_results(path).states) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]


def test_errors(tmp_path):
    with pytest.raises(InputError):
        load_results(tmp_path / "missing.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(InputError):
        load_results(tmp_path / "text.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(InputError):
        load_results(tmp_path / "other.h5")
    res = _results(1)
    s = res.states[0]
    wrong = StateResult("b", s.points[:-1], s.valid[:-1])
    with pytest.raises(InputError):
        save_results(tmp_path / "x.h5", SurfaceResults(res.triangles, (s, wrong)))
    with pytest.raises(InputError):
        save_results(tmp_path / "x.h5", SurfaceResults(res.triangles, (s, s)))  # duplicate names
    with pytest.raises(InputError):
        res.state("nope")
