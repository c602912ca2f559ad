"""One self-contained HTML report (works offline): interactive 3-D surface, state slider, tables.

plotly.js is embedded in the page, PNG figures are embedded as data URIs, so the file can be mailed
or opened on a machine without network access.
"""

from __future__ import annotations

import base64
import html
import pathlib
from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go

from panodic.errors import InputError
from panodic.io.atomic import atomic_path


def _fill(values) -> np.ndarray:
    """A field with its NaNs replaced by the median (they belong to no drawn triangle), so the
    colour range is that of the measured values."""
    v = np.asarray(values, float)
    ok = np.isfinite(v)
    return np.where(ok, v, np.median(v[ok]) if ok.any() else 0.0)


def _surface_figure(states, points, triangles, fields) -> go.Figure:
    tri = np.asarray(triangles, int)
    names = list(fields)
    first = names[0] if names else None
    fig = go.Figure()
    for k, (state, pts) in enumerate(zip(states, points, strict=False)):
        p = np.asarray(pts, float)
        # Triangles touching a vertex without a value (invalid point, NaN in any field) are left
        # out, so holes show as holes instead of as a misleading colour.
        bad = ~np.all(np.isfinite(p), axis=1)
        for n in names:
            bad |= ~np.isfinite(np.asarray(fields[n][k], float))
        tk = tri[~bad[tri].any(axis=1)] if len(tri) else tri
        inten = None if first is None else _fill(fields[first][k])
        fig.add_trace(
            go.Mesh3d(
                x=p[:, 0],
                y=p[:, 1],
                z=p[:, 2],
                i=tk[:, 0],
                j=tk[:, 1],
                k=tk[:, 2],
                intensity=inten,
                colorscale="Viridis",
                name=state,
                visible=(k == 0),
                colorbar={"title": first or ""},
                flatshading=False,
                hovertemplate="x %{x:.4f} mm<br>y %{y:.4f} mm<br>z %{z:.4f} mm<extra>"
                + state
                + "</extra>",
            )
        )
    steps = [
        {
            "label": s,
            "method": "update",
            "args": [{"visible": [j == k for j in range(len(states))]}, {"title": f"state {s}"}],
        }
        for k, s in enumerate(states)
    ]
    menus = (
        [
            {
                "buttons": [
                    {
                        "label": n,
                        "method": "restyle",
                        "args": [
                            {
                                "intensity": [
                                    _fill(fields[n][k]).tolist() for k in range(len(states))
                                ],
                                "colorbar.title.text": n,
                            }
                        ],
                    }
                    for n in names
                ],
                "direction": "down",
                "x": 0.0,
                "y": 1.12,
                "showactive": True,
            }
        ]
        if names
        else []
    )
    fig.update_layout(
        title=f"state {states[0]}",
        height=640,
        margin={"l": 0, "r": 0, "t": 60, "b": 0},
        scene={
            "aspectmode": "data",
            "xaxis_title": "x (mm)",
            "yaxis_title": "y (mm)",
            "zaxis_title": "z (mm)",
        },
        sliders=[{"active": 0, "steps": steps, "currentvalue": {"prefix": "state: "}}],
        updatemenus=menus,
    )
    return fig


def _table(title: str, rows: Mapping | Sequence) -> str:
    """An HTML table from a mapping (key, value rows) or a list of row tuples."""
    items = list(rows.items()) if isinstance(rows, Mapping) else list(rows)
    cells = (
        "".join(
            f"<td>{html.escape(_fmt(c))}</td>"
            for c in (r if isinstance(r, (list, tuple)) else (r,))
        )
        for r in items
    )
    body = "".join(f"<tr>{c}</tr>" for c in cells)
    return f"<h2>{html.escape(title)}</h2><table>{body}</table>"


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def write_html_report(
    path,
    *,
    title: str,
    states: Sequence[str],
    points: Sequence[np.ndarray],
    triangles: np.ndarray,
    fields: Mapping[str, Sequence[np.ndarray]],
    tables: Mapping[str, Mapping | Sequence] | None = None,
    figures: Mapping[str, str | pathlib.Path] | None = None,
) -> pathlib.Path:
    """Write the report page.

    Parameters
    ----------
    states : names of the states, in order (the slider)
    points : one (N, 3) array per state, mm (same N and order for every state)
    triangles : (T, 3) int array, connectivity shared by all states
    fields : field name -> one (N,) array per state (the colour of the surface; a dropdown picks it)
    tables : table title -> mapping or list of rows (quality figures)
    figures : caption -> PNG path, embedded in the page
    """
    if len(states) != len(points) or not states:
        raise InputError("the report needs one point array per state and at least one state")
    for name, per_state in fields.items():
        if len(per_state) != len(states):
            raise InputError(f"field {name!r} has {len(per_state)} states, expected {len(states)}")
    fig = _surface_figure(list(states), points, triangles, fields)
    plot = fig.to_html(full_html=False, include_plotlyjs=True, config={"responsive": True})
    parts = [_table(t, rows) for t, rows in (tables or {}).items()]
    for caption, png in (figures or {}).items():
        data = base64.b64encode(pathlib.Path(png).read_bytes()).decode("ascii")
        parts.append(
            f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1em; }}
td {{ border: 1px solid #ccc; padding: 3px 8px; }}
figure {{ display: inline-block; margin: 0.5em; }} img {{ max-width: 640px; }}
</style></head>
<body><h1>{html.escape(title)}</h1>
<div id="surface">{plot}</div>
{"".join(parts)}
</body></html>
"""
    out = pathlib.Path(path)
    with atomic_path(out, suffix=".html") as tmp:
        tmp.write_text(page, encoding="utf-8")
    return out
