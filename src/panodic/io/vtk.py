"""VTK files that ParaView opens: one ``.vtu`` unstructured grid per state and a ``.pvd`` time
series.

Every point field, per-point quality value and cell field of a state is written (vectors as
multi-component arrays; tensors such as (N, 2, 2) are flattened to (N, 4) row-major); booleans
become uint8. ``.vtu`` files are written with meshio (binary, zlib-compressed: ParaView's
``vtkXMLUnstructuredGridReader`` reads them), the ``.pvd`` collection is plain XML listing each
state file with its time step and the state's name (``name`` attribute; the file names carry it
too: ``state_0001_inflate.vtu``). Every file is written atomically.

Invalid points (``valid`` 0, ``status`` why, :class:`panodic.io.results.PointStatus`) keep
their row, with NaN coordinates and NaN fields, so every time step has the same point numbering;
the triangles with such a corner are left out of that state's file (no cell is drawn through a
point that was not measured). VTK's ranges and bounds skip NaN values, so they span the measured
points only.
"""

from __future__ import annotations

import pathlib
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from panodic.errors import InputError
from panodic.io.atomic import atomic_path

__all__ = ["write_vtu", "write_pvd", "write_time_series", "vtk_array"]


def vtk_array(values, rows: int, name: str) -> np.ndarray:
    """``values`` as a VTK-friendly array: (rows,) or (rows, k) numeric, bool -> uint8."""
    arr = np.asarray(values)
    if arr.shape[:1] != (rows,):
        raise InputError(f"field {name!r} must have {rows} rows; got shape {arr.shape}")
    if arr.dtype == bool:
        arr = arr.astype(np.uint8)
    if not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"field {name!r} must be numeric; got dtype {arr.dtype}")
    if arr.ndim > 2:
        arr = arr.reshape(rows, int(np.prod(arr.shape[1:], dtype=int)))
    return np.ascontiguousarray(arr)


def write_vtu(
    path, points, triangles, point_data: dict | None = None, cell_data: dict | None = None
) -> pathlib.Path:
    """Write one triangle mesh with its fields to a ``.vtu`` file.

    Parameters
    ----------
    points : (N, 3) float64, mm; triangles : (T, 3) int
    point_data : name -> (N, ...) arrays; cell_data : name -> (T, ...) arrays.
    """
    pts = np.array(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3); got {pts.shape}")
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    pd = {k: vtk_array(v, pts.shape[0], k) for k, v in (point_data or {}).items()}
    cd = {k: [vtk_array(v, tri.shape[0], k)] for k, v in (cell_data or {}).items()}
    mesh = meshio.Mesh(pts, [("triangle", tri)], point_data=pd, cell_data=cd)
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".vtu") as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return path


def write_pvd(path, entries) -> pathlib.Path:
    """Write a ParaView collection of ``(time, file)`` or ``(time, file, name)`` entries (files
    relative to the .pvd; ``name``: the state's name)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for time, file, *name in entries:
        named = f" name={quoteattr(str(name[0]))}" if name else ""
        lines.append(
            f'    <DataSet timestep="{float(time)!r}" group="" part="0"{named} '
            f"file={quoteattr(str(file))}/>"
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".pvd") as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    return path


def write_time_series(directory, results, basename: str = "state", times=None) -> pathlib.Path:
    """Write every state of a :class:`panodic.io.results.SurfaceResults` as ``.vtu`` plus one
    ``.pvd``.

    Each state file (``<basename>_<index>_<state>.vtu``) holds its point fields, its quality
    values (prefixed ``quality_``), ``valid``, ``status``, the displacement from state 0
    (``displacement_from_reference_mm``) and its cell fields, on the triangles whose corners are
    all valid in that state; a field that some states lack is written as NaN there, so every
    time step has the same arrays. ``times`` defaults to the state index. Returns the ``.pvd``
    path (``<directory>/<basename>.pvd``).
    """
    out = pathlib.Path(directory)
    states = list(results.states)
    if not states:
        raise InputError("results have no state to write")
    times = list(range(len(states))) if times is None else list(times)
    if len(times) != len(states):
        raise InputError(f"times must have one value per state ({len(states)}); got {len(times)}")
    ref = np.asarray(states[0].points, dtype=np.float64)
    tri = np.asarray(results.triangles, dtype=np.int64).reshape(-1, 3)
    point_sets = [_point_fields(s, ref) for s in states]
    kept = [np.all(np.asarray(s.valid, bool)[tri], axis=1) if len(tri) else np.zeros(0, bool)
            for s in states]
    cell_sets = [{k: np.asarray(v)[keep] for k, v in s.cell_fields.items()}
                 for s, keep in zip(states, kept, strict=True)]
    _fill_missing(point_sets, [len(s.points) for s in states])
    _fill_missing(cell_sets, [int(k.sum()) for k in kept])
    entries = []
    for i, s in enumerate(states):
        name = f"{basename}_{i:04d}_{_file_part(s.name)}.vtu"
        write_vtu(out / name, s.points, tri[kept[i]], point_sets[i], cell_sets[i])
        entries.append((times[i], name, s.name))
    return write_pvd(out / f"{basename}.pvd", entries)


def _file_part(name: str) -> str:
    """A state name as part of a file name (letters, digits, ``-``, ``_``, ``.``)."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in str(name)) or "state"


def _point_fields(state, ref) -> dict:
    pd = dict(state.point_fields)
    pd.update({f"quality_{k}": v for k, v in state.quality.items()})
    pd["valid"] = state.valid
    pd["status"] = np.asarray(state.status, np.int8)
    pd["displacement_from_reference_mm"] = np.asarray(state.points, np.float64) - ref
    return pd


def _fill_missing(field_sets: list, rows: list) -> None:
    """Give every state every field (NaN where a state lacks it, e.g. strain of the reference).

    ParaView keeps one array list for the whole series; a field missing at some time steps
    cannot be used to colour them.
    """
    trailing = {}
    for fields in field_sets:
        for key, val in fields.items():
            trailing.setdefault(key, np.shape(val)[1:])
    for fields, n in zip(field_sets, rows, strict=True):
        for key, shape in trailing.items():
            if key not in fields:
                fields[key] = np.full((n, *shape), np.nan)
