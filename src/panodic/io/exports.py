"""Plain exports for other tools: PLY meshes (points, triangles, per-vertex fields) and CSV tables.

PLY: own writer, ``binary_little_endian`` (default) or ``ascii``; vertex properties ``x y z``
(double) followed by one double property per field component (``E1``, ``dir1_0 dir1_1 dir1_2``
...), faces as ``list uchar int vertex_indices``. MeshLab, CloudCompare, Open3D and meshio read
it. Points that are not valid (or have NaN coordinates) are left out, with the faces that use
them; the property ``index`` gives each written vertex's row in the full point set.
CSV: one row per point (or per triangle, with centroids), a header line naming every column with
its unit where it has one; NaN is written ``nan``.
"""

from __future__ import annotations

import pathlib

import numpy as np

from panodic.errors import InputError
from panodic.io.atomic import atomic_path

__all__ = ["write_ply", "write_csv", "flatten_fields"]


def flatten_fields(fields: dict | None, rows: int) -> dict[str, np.ndarray]:
    """Split (rows, ...) fields into float64 (rows,) columns: ``name`` or ``name_0, name_1 ...``."""
    out: dict[str, np.ndarray] = {}
    for name, values in (fields or {}).items():
        arr = np.asarray(values)
        if arr.shape[:1] != (rows,):
            raise InputError(f"field {name!r} must have {rows} rows; got shape {arr.shape}")
        if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
            raise InputError(f"field {name!r} must be numeric; got dtype {arr.dtype}")
        if any(c in name for c in " ,\n"):
            raise InputError(f"field name {name!r} must not contain spaces, commas or newlines")
        flat = arr.astype(np.float64).reshape(rows, int(np.prod(arr.shape[1:], dtype=int)))
        if flat.shape[1] == 1 and arr.ndim == 1:
            out[name] = flat[:, 0]
        else:
            for k in range(flat.shape[1]):
                out[f"{name}_{k}"] = flat[:, k]
    return out


def _points(points) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3); got {pts.shape}")
    return pts


def write_ply(
    path,
    points,
    triangles=None,
    point_fields: dict | None = None,
    binary: bool = True,
    *,
    valid=None,
) -> pathlib.Path:
    """Write a point cloud or triangle mesh with per-vertex fields to a PLY file (mm).

    Only the points that are ``valid`` (default: all) and have finite coordinates are written,
    with an ``index`` property (their row in ``points``); faces with a corner left out are
    dropped.
    """
    pts = _points(points)
    tri = (
        np.zeros((0, 3), np.int64)
        if triangles is None
        else np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    )
    if tri.size and (tri.min() < 0 or tri.max() >= len(pts)):
        raise InputError(f"triangle indices must lie in [0, {len(pts)})")
    keep = np.all(np.isfinite(pts), axis=1)
    if valid is not None:
        ok = np.asarray(valid, bool).reshape(-1)
        if ok.shape != keep.shape:
            raise InputError(f"valid must have {len(pts)} rows; got {ok.shape[0]}")
        keep &= ok
    fields = {"index": np.arange(len(pts), dtype=np.float64),
              **flatten_fields(point_fields, len(pts))}
    if not keep.all():
        new_index = np.cumsum(keep) - 1
        tri = new_index[tri[np.all(keep[tri], axis=1)]] if len(tri) else tri
        fields = {k: v[keep] for k, v in fields.items()}
        pts = pts[keep]
    cols = {"x": pts[:, 0], "y": pts[:, 1], "z": pts[:, 2]}
    cols.update(fields)
    fmt = "binary_little_endian" if binary else "ascii"
    header = [
        "ply",
        f"format {fmt} 1.0",
        "comment panodic export, lengths in mm",
        f"element vertex {len(pts)}",
    ]
    header += [f"property double {name}" for name in cols]
    if len(tri):
        header += [f"element face {len(tri)}", "property list uchar int vertex_indices"]
    header.append("end_header")
    head = ("\n".join(header) + "\n").encode("ascii")
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".ply") as tmp:
        with open(tmp, "wb") as fh:
            fh.write(head)
            if binary:
                vert = np.empty(len(pts), dtype=[(name, "<f8") for name in cols])
                for name, col in cols.items():
                    vert[name] = col
                fh.write(vert.tobytes())
                if len(tri):
                    face = np.empty(len(tri), dtype=[("n", "u1"), ("v", "<i4", (3,))])
                    face["n"] = 3
                    face["v"] = tri
                    fh.write(face.tobytes())
            else:
                np.savetxt(fh, np.column_stack(list(cols.values())), fmt="%.17g")
                if len(tri):
                    np.savetxt(fh, np.column_stack([np.full(len(tri), 3), tri]), fmt="%d")
    return path


def write_csv(path, points, fields: dict | None = None, *, index: bool = True) -> pathlib.Path:
    """Write one row per point: ``index, x_mm, y_mm, z_mm`` then every field column (NaN as
    ``nan``).

    For per-triangle values pass the triangle centroids as ``points``.
    """
    pts = _points(points)
    cols = {}
    if index:
        cols["index"] = np.arange(len(pts), dtype=np.float64)
    cols.update({"x_mm": pts[:, 0], "y_mm": pts[:, 1], "z_mm": pts[:, 2]})
    cols.update(flatten_fields(fields, len(pts)))
    fmts = ["%d" if name == "index" else "%.10g" for name in cols]
    path = pathlib.Path(path)
    with atomic_path(path, suffix=".csv") as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(",".join(cols) + "\n")
            np.savetxt(fh, np.column_stack(list(cols.values())), fmt=fmts, delimiter=",")
    return path
