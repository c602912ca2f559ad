"""VTK files that ParaView opens: one ``.vtu`` unstructured grid per state and a ``.pvd`` time
series.

Every point field, per-point quality value and cell field of a state is written (vectors as
multi-component arrays; tensors such as (N, 2, 2) are flattened to (N, 4) row-major); booleans
become uint8. ``.vtu`` files are written with meshio (binary, zlib-compressed: ParaView's
``vtkXMLUnstructuredGridReader`` reads them), the ``.pvd`` collection is plain XML listing each
state
file with its time step. Every file is written atomically.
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
    # VTK computes bounds over every point: NaN coordinates (unmeasured points, used by no cell)
    # would spoil them, so they sit at the centroid of the measured ones (flag them in a field)
    bad = ~np.all(np.isfinite(pts), axis=1)
    if np.any(bad):
        pts[bad] = pts[~bad].mean(axis=0) if np.any(~bad) else 0.0
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    pd = {k: vtk_array(v, pts.shape[0], k) for k, v in (point_data or {}).items()}
    cd = {k: [vtk_array(v, tri.shape[0], k)] for k, v in (cell_data or {}).items()}
    mesh = meshio.Mesh(pts, [("triangle", tri)], point_data=pd, cell_data=cd)
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".vtu") as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return path


def write_pvd(path, entries) -> pathlib.Path:
    """Write a ParaView collection of ``(time, file)`` entries (files relative to the .pvd)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for time, file in entries:
        lines.append(
            f'    <DataSet timestep="{float(time)!r}" group="" part="0" '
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

    Each state file holds its point fields, its quality values (prefixed ``quality_``), ``valid``,
    the displacement from state 0 (``displacement_from_reference_mm``) and its cell fields; a field
    that some states lack is written as NaN there, so every time step has the same arrays.
    ``times`` defaults to the state index. Returns the ``.pvd`` path
    (``<directory>/<basename>.pvd``).
    """
    out = pathlib.Path(directory)
    states = list(results.states)
    if not states:
        raise InputError("results have no state to write")
    times = list(range(len(states))) if times is None else list(times)
    if len(times) != len(states):
        raise InputError(f"times must have one value per state ({len(states)}); got {len(times)}")
    ref = np.asarray(states[0].points, dtype=np.float64)
    point_sets = [_point_fields(s, ref) for s in states]
    cell_sets = [dict(s.cell_fields) for s in states]
    _fill_missing(point_sets)
    _fill_missing(cell_sets)
    entries = []
    for i, s in enumerate(states):
        name = f"{basename}_{i:04d}.vtu"
        write_vtu(out / name, s.points, results.triangles, point_sets[i], cell_sets[i])
        entries.append((times[i], name))
    return write_pvd(out / f"{basename}.pvd", entries)


def _point_fields(state, ref) -> dict:
    pd = dict(state.point_fields)
    pd.update({f"quality_{k}": v for k, v in state.quality.items()})
    pd["valid"] = state.valid
    pd["displacement_from_reference_mm"] = np.asarray(state.points, np.float64) - ref
    return pd


def _fill_missing(field_sets: list) -> None:
    """Give every state every field (NaN where a state lacks it, e.g. strain of the reference).

    ParaView keeps one array list for the whole series; a field missing at some time steps
    cannot be used to colour them.
    """
    shapes = {}
    for fields in field_sets:
        for key, val in fields.items():
            shapes.setdefault(key, np.shape(val))
    for fields in field_sets:
        for key, shape in shapes.items():
            if key not in fields:
                fields[key] = np.full(shape, np.nan)
