"""panodic's own results file (HDF5): every state, the mesh, all fields, per-point quality,
provenance.

Layout (format ``panodic-results``, version 2; lengths in mm, angles in rad, strains
dimensionless; every dataset carries its unit in ``attrs["units"]``, :func:`units_of`)::

    /                      attrs: format, version, units (JSON), metadata (JSON), n_states,
                           status_codes (JSON: code -> name, :class:`PointStatus`)
    /mesh/triangles        (T, 3) int64, reference connectivity shared by every state
    /states/0000 ...       one group per state, in order; attrs: name
        points             (N, 3) float64, mm, world frame; NaN where not valid
        valid              (N,) bool
        status             (N,) int8, :class:`PointStatus` (0 = valid, else why not)
        point_fields/<k>   (N, ...) per-point fields (displacement, smoothed strain, ...)
        cell_fields/<k>    (T, ...) per-triangle fields (E1, E2, E_cc, ...)
        quality/<k>        (N, ...) per-point quality (max_ray_distance_mm, conditioning, n_rays,
                           ...); where the runner records them seen_per_view (N, V) bool (the
                           view matched the point) and zncc_per_view (N, V) float64 (its match's
                           ZNCC, NaN where not matched), views named in metadata["views"]
    /provenance            attrs: created_utc, software (JSON); datasets config_text,
    calibration_json
    /mechanics/<k>         optional: the run's mechanics table (panodic.mechanics.table), one
                           dataset per quantity, unit in the name (per state (S,), per sector or
                           axial ring (S, M), per pressure interval (I,); "states" the names)

Validity is enforced where results are made (:class:`SurfaceResults`): a point that is not valid
has NaN coordinates and NaN in every floating point field, a triangle with such a corner has NaN
in every floating cell field; integer fields (counts, indices) and the per-point quality (why a
point failed: its ray gap, its ray count) are kept as measured. So no export, statistic or figure
can show a failed point as data.

The writer is atomic (the file is built in memory, then written to a temporary file in the
destination folder and renamed when complete), so a results file is either whole or absent, and
a full disk ends with one :class:`~panodic.errors.OutputError`. :func:`load_results` returns the
same structures.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import io
import json
import pathlib
import platform
from dataclasses import dataclass, field

import h5py
import numpy as np

from panodic.errors import InputError
from panodic.io.atomic import atomic_write_bytes
from panodic.io.result_fields import PointStatus, status_codes, units_of

FORMAT = "panodic-results"
VERSION = 2
UNITS = {"length": "mm", "angle": "rad", "strain": "1", "image": "px"}

__all__ = [
    "FORMAT",
    "VERSION",
    "PointStatus",
    "Provenance",
    "StateResult",
    "SurfaceResults",
    "software_versions",
    "state_from_strain",
    "save_results",
    "load_results",
    "units_of",
]


def software_versions() -> dict[str, str]:
    """Versions of python, numpy, scipy, opencv, h5py, meshio and panodic (missing: "absent")."""
    out = {"python": platform.python_version()}
    for name, module in (
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("opencv", "cv2"),
        ("h5py", "h5py"),
        ("meshio", "meshio"),
        ("panodic", "panodic"),
    ):
        try:
            mod = __import__(module)
            out[name] = str(getattr(mod, "__version__", "unknown"))
        except ImportError:
            out[name] = "absent"
    if out.get("panodic") == "unknown":
        from importlib.metadata import PackageNotFoundError, version

        try:
            out["panodic"] = version("panodic")
        except PackageNotFoundError:
            pass
    return out


@dataclass(frozen=True)
class Provenance:
    """Where a result came from: the configuration text, the calibration JSON, software versions."""

    config_text: str = ""
    calibration_json: str = ""
    software: dict = field(default_factory=software_versions)
    created_utc: str = field(
        default_factory=lambda: _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    )


def _nan_where(values, bad: np.ndarray):
    """``values`` with NaN in the rows ``bad`` when it is a floating array of len(bad) rows."""
    arr = np.asarray(values)
    if arr.ndim == 0 or arr.shape[0] != bad.shape[0] or not np.issubdtype(arr.dtype, np.floating):
        return values
    if not bad.any():
        return arr
    out = arr.copy()
    out[bad] = np.nan
    return out


@dataclass(frozen=True)
class StateResult:
    """One state: points (N, 3) mm, valid (N,), point fields, cell fields, per-point quality,
    status (N,) int8 (:class:`PointStatus`).

    On construction ``valid`` becomes ``valid & (status == 0)`` and finite coordinates; a point
    that is not valid gets NaN coordinates and NaN in its floating point fields and a non-zero
    status (``NOT_MEASURED`` where none was given). ``status`` defaults to MEASURED /
    NOT_MEASURED from ``valid``.
    """

    name: str
    points: np.ndarray
    valid: np.ndarray
    point_fields: dict = field(default_factory=dict)
    cell_fields: dict = field(default_factory=dict)
    quality: dict = field(default_factory=dict)
    status: np.ndarray | None = None

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=np.float64)
        valid = np.asarray(self.valid, bool).reshape(-1)
        if pts.ndim != 2 or pts.shape[1] != 3 or valid.shape[0] != pts.shape[0]:
            raise InputError(f"state {self.name!r}: points must be (N, 3) and valid (N,); got "
                             f"{pts.shape} and {np.shape(self.valid)}")
        if self.status is None:
            status = np.zeros(len(valid), np.int8)
        else:
            status = np.asarray(self.status).astype(np.int8).reshape(-1)
            if status.shape != valid.shape:
                raise InputError(f"state {self.name!r}: status must have {len(valid)} rows")
        valid = valid & (status == PointStatus.MEASURED) & np.all(np.isfinite(pts), axis=1)
        status = np.where(~valid & (status == PointStatus.MEASURED), PointStatus.NOT_MEASURED,
                          np.where(valid, PointStatus.MEASURED, status)).astype(np.int8)
        bad = ~valid
        object.__setattr__(self, "points", _nan_where(pts, bad))
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "status", status)
        object.__setattr__(self, "point_fields",
                           {k: _nan_where(v, bad) for k, v in self.point_fields.items()})


@dataclass(frozen=True)
class SurfaceResults:
    """A whole measurement: the shared mesh, the states (state 0 = reference) and the provenance.

    On construction every later state's points that are not valid in the reference become
    ``REFERENCE_NOT_MEASURED`` (no displacement, no strain), and every floating cell field is NaN on
    the triangles with a corner that is not valid in that state.
    """

    triangles: np.ndarray
    states: tuple
    provenance: Provenance = field(default_factory=Provenance)
    metadata: dict = field(default_factory=dict)
    mechanics: dict = field(default_factory=dict)  # name -> array (MechanicsTable.arrays())

    def __post_init__(self):
        states = tuple(self.states)
        if not states:
            object.__setattr__(self, "states", states)
            return
        ref_ok = states[0].valid
        tri = np.asarray(self.triangles)
        tri = tri.reshape(-1, 3).astype(np.int64) if tri.size else np.zeros((0, 3), np.int64)
        fixed = []
        for k, s in enumerate(states):
            if k and s.valid.shape == ref_ok.shape and np.any(s.valid & ~ref_ok):
                status = np.where(s.valid & ~ref_ok, PointStatus.REFERENCE_NOT_MEASURED,
                                  s.status)
                s = dataclasses.replace(s, valid=s.valid & ref_ok, status=status)
            if len(tri) and s.cell_fields and tri.max() < len(s.valid):
                bad_tri = ~np.all(s.valid[tri], axis=1)
                if bad_tri.any():
                    cells = {n: _nan_where(v, bad_tri) for n, v in s.cell_fields.items()}
                    s = dataclasses.replace(s, cell_fields=cells)
            fixed.append(s)
        object.__setattr__(self, "states", tuple(fixed))

    @property
    def n_points(self) -> int:
        return int(self.states[0].points.shape[0]) if self.states else 0

    def state(self, name: str) -> StateResult:
        for s in self.states:
            if s.name == name:
                return s
        raise InputError(f"no state named {name!r}; states are {[s.name for s in self.states]}")


def state_from_strain(
    name,
    points,
    strain=None,
    smoothed=None,
    *,
    reference_points=None,
    valid=None,
    quality=None,
    extra_point_fields=None,
) -> StateResult:
    """A :class:`StateResult` from surface results.

    ``strain`` (TriangleStrain) fills cell fields and their area-weighted nodal averages;
    ``smoothed`` (SmoothedStrain) fills point fields; with ``reference_points`` the displacement
    (mm) and its magnitude are added.
    """
    pts = np.asarray(points, dtype=np.float64)
    point_fields, cell_fields = dict(extra_point_fields or {}), {}
    if reference_points is not None:
        disp = pts - np.asarray(reference_points, dtype=np.float64)
        point_fields["displacement_mm"] = disp
        point_fields["displacement_magnitude_mm"] = np.linalg.norm(disp, axis=1)
    if strain is not None:
        cell_fields.update(strain.fields())
    if smoothed is not None:
        point_fields.update(smoothed.fields())
    ok = np.all(np.isfinite(pts), axis=1) if valid is None else np.asarray(valid, bool)
    return StateResult(
        name=str(name),
        points=pts,
        valid=ok,
        point_fields=point_fields,
        cell_fields=cell_fields,
        quality=dict(quality or {}),
    )


def _check(results: SurfaceResults) -> None:
    if not results.states:
        raise InputError("results need at least one state (the reference)")
    tri = np.asarray(results.triangles)
    n = results.n_points
    if tri.size and (tri.ndim != 2 or tri.shape[1] != 3 or tri.min() < 0 or tri.max() >= n):
        raise InputError(f"triangles must be (T, 3) indices into the {n} points")
    n_tri = tri.shape[0] if tri.size else 0
    names = [s.name for s in results.states]
    if len(set(names)) != len(names):
        raise InputError(f"state names must be unique; got {names}")
    for s in results.states:
        if np.shape(s.points) != (n, 3):
            raise InputError(
                f"state {s.name!r}: points must be ({n}, 3) like the reference; "
                f"got {np.shape(s.points)}"
            )
        for kind, fields, rows in (
            ("point field", s.point_fields, n),
            ("quality", s.quality, n),
            ("cell field", s.cell_fields, n_tri),
        ):
            for key, val in fields.items():
                if "/" in key or np.shape(val)[:1] != (rows,):
                    raise InputError(
                        f"state {s.name!r}: {kind} {key!r} must have {rows} rows "
                        "and no '/' in its name"
                    )


def _dataset(group, key: str, val, *, compress: bool | None = None):
    arr = np.asarray(val)
    if compress is None:
        compress = arr.size > 1024
    ds = group.create_dataset(key, data=arr, compression="gzip" if compress else None)
    ds.attrs["units"] = units_of(key)
    return ds


def _write_dict(group, fields: dict) -> None:
    for key, val in fields.items():
        _dataset(group, key, val)


def results_bytes(results: SurfaceResults) -> bytes:
    """The HDF5 file of ``results`` as bytes (built in memory: no partial file on any disk)."""
    _check(results)
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["version"] = VERSION
        f.attrs["units"] = json.dumps(UNITS)
        f.attrs["metadata"] = json.dumps(results.metadata, default=_json_default)
        f.attrs["n_states"] = len(results.states)
        f.attrs["status_codes"] = json.dumps(status_codes())
        _dataset(f.create_group("mesh"), "triangles",
                 np.asarray(results.triangles, np.int64).reshape(-1, 3), compress=False)
        states = f.create_group("states")
        for i, s in enumerate(results.states):
            g = states.create_group(f"{i:04d}")
            g.attrs["name"] = s.name
            _dataset(g, "points", np.asarray(s.points, np.float64), compress=True)
            _dataset(g, "valid", np.asarray(s.valid, bool), compress=False)
            _dataset(g, "status", np.asarray(s.status, np.int8), compress=False)
            for sub, fields in (
                ("point_fields", s.point_fields),
                ("cell_fields", s.cell_fields),
                ("quality", s.quality),
            ):
                _write_dict(g.create_group(sub), fields)
        if results.mechanics:
            mech = f.create_group("mechanics")
            for key, val in results.mechanics.items():
                arr = np.asarray(val)
                if arr.dtype.kind in "OUS":
                    arr = np.asarray(arr, dtype=h5py.string_dtype("utf-8"))
                mech.create_dataset(key, data=arr)
        prov = f.create_group("provenance")
        prov.attrs["created_utc"] = results.provenance.created_utc
        prov.attrs["software"] = json.dumps(results.provenance.software)
        str_dt = h5py.string_dtype("utf-8")
        prov.create_dataset("config_text", data=results.provenance.config_text, dtype=str_dt)
        prov.create_dataset(
            "calibration_json", data=results.provenance.calibration_json, dtype=str_dt
        )
    return buf.getvalue()


def save_results(path, results: SurfaceResults) -> pathlib.Path:
    """Write ``results`` to an HDF5 file at ``path`` atomically; returns the path.

    The file is built in memory and written in one go (:func:`~panodic.io.atomic.
    atomic_write_bytes`), so a full disk or another write error raises one
    :class:`~panodic.errors.OutputError` naming the file and leaves neither a partial file nor
    a temporary one (HDF5 itself never meets the failing disk).
    """
    path = pathlib.Path(path)
    atomic_write_bytes(path, results_bytes(results), suffix=".h5")
    return path


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"metadata value of type {type(obj).__name__} is not JSON serialisable")


def _read_dict(group) -> dict:
    return {key: group[key][()] for key in group.keys()}


def _text(ds) -> str:
    val = ds[()]
    return val.decode("utf-8") if isinstance(val, bytes) else str(val)


def load_results(path) -> SurfaceResults:
    """Read a results file written by :func:`save_results`.

    Raises :class:`InputError` when the file is missing, not HDF5, or not a panodic results file.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise InputError(f"results file not found: {path}")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise InputError(
            f"{path} is not an HDF5 file; pass a file written by panodic (save_results)"
        ) from None
    try:
        with f:
            return _read_results(f, path)
    except InputError:
        raise
    except (KeyError, OSError, ValueError, TypeError, RuntimeError) as exc:
        raise InputError(
            f"{path} is damaged ({type(exc).__name__}: {exc}); write it again with `panodic run`"
        ) from None


def _read_results(f, path) -> SurfaceResults:
    if f.attrs.get("format") != FORMAT:
        raise InputError(
            f"{path} is not a panodic results file (format attribute {f.attrs.get('format')!r})"
        )
    if int(f.attrs.get("version", 0)) > VERSION:
        raise InputError(
            f"{path} has results version {f.attrs['version']}; "
            f"this panodic reads up to {VERSION}"
        )
    tri = f["mesh/triangles"][()]
    states = []
    for key in sorted(f["states"].keys()):
        g = f["states"][key]
        states.append(
            StateResult(
                name=str(g.attrs["name"]),
                points=g["points"][()],
                valid=g["valid"][()],
                point_fields=_read_dict(g["point_fields"]),
                cell_fields=_read_dict(g["cell_fields"]),
                quality=_read_dict(g["quality"]),
                status=g["status"][()] if "status" in g else None,
            )
        )
    prov = f["provenance"]
    provenance = Provenance(
        config_text=_text(prov["config_text"]),
        calibration_json=_text(prov["calibration_json"]),
        software=json.loads(prov.attrs["software"]),
        created_utc=str(prov.attrs["created_utc"]),
    )
    metadata = json.loads(f.attrs["metadata"])
    mechanics = {}
    if "mechanics" in f:
        for key, ds in f["mechanics"].items():
            val = ds[()]
            if ds.dtype.kind == "O" or h5py.check_string_dtype(ds.dtype):
                val = np.array([v.decode() if isinstance(v, bytes) else str(v)
                                for v in np.atleast_1d(val)], dtype=object)
            mechanics[key] = val
    return SurfaceResults(
        triangles=tri, states=tuple(states), provenance=provenance, metadata=metadata,
        mechanics=mechanics,
    )
