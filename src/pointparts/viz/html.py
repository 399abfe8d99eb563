"""Interactive HTML viewer of a decomposition: one self-contained, offline file (plotly).

The page shows the points in 3D (rotate, zoom, pan), a drop-down switches the hierarchy
level, and hovering a point shows its part (the node id of the part tree) and the part's
size. plotly is an optional extra (``pointparts[viewer]``); its JavaScript is embedded in
the file, so the page needs no network.
"""

from __future__ import annotations

import base64
import html
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_points, check_random_state
from ..errors import InvalidInputError, MissingDependencyError
from ..result import Decomposition, PartTree
from ._views import check_levels, frame_axes, legend_entries, unpack_tree

__all__ = ["viewer_figure", "write_html"]

log = logging.getLogger(__name__)


def _require_plotly() -> Any:
    try:
        import plotly.graph_objects as go
        import plotly.io as pio
    except ImportError:
        msg = "the HTML viewer needs plotly: pip install pointparts[viewer]"
        raise MissingDependencyError(msg) from None
    return go, pio


def _typed_array(values: np.ndarray) -> dict[str, str]:
    """plotly.js typed-array spec (base64 little-endian) of a 1-D or 2-D numeric array.

    Used for the data that the level drop-down swaps in, which plotly.py would otherwise
    write as long JSON lists.
    """
    codes = {np.dtype("<u2"): "u2", np.dtype("<i4"): "i4", np.dtype("<f4"): "f4"}
    arr = np.ascontiguousarray(values)
    arr = arr.astype(arr.dtype.newbyteorder("<"), copy=False)
    spec = {"dtype": codes[arr.dtype], "bdata": base64.b64encode(arr.tobytes()).decode("ascii")}
    if arr.ndim == 2:
        spec["shape"] = f"{arr.shape[0]}, {arr.shape[1]}"
    return spec


def _stepped_colorscale(colors: np.ndarray) -> list[list[Any]]:
    """A colour scale mapping the integer i (with cmin=-0.5, cmax=N-0.5) to ``colors[i]``."""
    n = len(colors)
    scale: list[list[Any]] = []
    for i, (r, g, b) in enumerate(colors.tolist()):
        scale.append([i / n, f"rgb({r},{g},{b})"])
        scale.append([(i + 1) / n, f"rgb({r},{g},{b})"])
    return scale


def viewer_figure(
    points: Any,
    tree: PartTree | Decomposition,
    *,
    levels: Any = "all",
    max_points: int = 300_000,
    marker_size: float | None = None,
    random_state: int | np.random.Generator | None = 0,
    title: str | None = None,
) -> Any:
    """Build the plotly figure of :func:`write_html`.

    Parameters
    ----------
    points : (n, 3) float64
        The input points.
    tree : PartTree or Decomposition
        The hierarchy.
    levels : "all", int or sequence of int, default="all"
        Levels offered by the drop-down; "all" is 1..max_depth (level 0 only when the object
        was not split). The page opens on the last one.
    max_points : int, default=300000
        Above this many points, a seeded random subsample is displayed and the page says so;
        hover still reports the size of the part in the full cloud.
    marker_size : float, default=None
        Point size in pixels; default 2 to 4 depending on the number of points shown.
    random_state : int, Generator or None, default=0
        Seed of the display subsample.
    title : str, default=None
        Title of the page and the figure.

    Returns
    -------
    plotly.graph_objects.Figure
        One Scatter3d trace coloured by part; the drop-down restyles its colours and hover
        data. The camera looks at the "front" view of :func:`pointparts.viz.view_basis`
        (``frame="box"``).

    Raises
    ------
    InvalidInputError
        If the tree does not match the points or an option is invalid.
    MissingDependencyError
        If plotly is not installed (``pip install pointparts[viewer]``).

    Examples
    --------
    >>> from pointparts import tree_from_levels
    >>> pts = np.random.default_rng(0).normal(size=(50, 3))
    >>> fig = viewer_figure(pts, tree_from_levels([(pts[:, 0] > 0).astype(int)]))
    >>> len(fig.data), [b.label for b in fig.layout.updatemenus[0].buttons]
    (1, ['level 1: 2 parts'])
    """
    pts = check_points(points)
    tree, _ = unpack_tree(tree, None, len(pts))
    depths = check_levels(levels, tree.max_depth)
    max_points = check_int(max_points, name="max_points", minimum=1)
    if marker_size is not None and not (np.isfinite(marker_size) and marker_size > 0):
        msg = f"marker_size must be a positive number, got {marker_size!r}"
        raise InvalidInputError(msg)
    rng = check_random_state(random_state)
    go, _ = _require_plotly()

    n = len(pts)
    keep = np.arange(n)
    notice = None
    if n > max_points:
        keep = np.sort(rng.choice(n, size=max_points, replace=False))
        notice = (f"Showing a random subsample of {max_points:,} of the {n:,} points; "
                  "the parts and their sizes are those of the full cloud.")
        log.info("viewer: displaying %d of %d points (seeded random subsample)", max_points, n)
    shown = pts[keep]
    if marker_size is None:
        marker_size = 2.0 if len(keep) > 50_000 else (3.0 if len(keep) > 5_000 else 4.0)

    node_dtype = np.dtype("<u2") if tree.n_nodes <= np.iinfo(np.uint16).max else np.dtype("<i4")
    per_level = []
    for d in depths:
        node = tree.nodes_at_depth(d)
        k = len(np.unique(node))
        node = node[keep]
        label = tree.labels_at_depth(d)[keep]
        custom = np.stack([node, tree.size[node], label], axis=1).astype("<i4")
        template = (f"<b>part %{{customdata[2]}}</b> (tree node %{{customdata[0]}})<br>"
                    f"%{{customdata[1]:,}} points<extra>level {d}</extra>")
        per_level.append((d, k, node.astype(node_dtype), custom, template))

    d0, _, node0, custom0, template0 = per_level[-1]
    trace = go.Scatter3d(
        x=shown[:, 0].astype(np.float32), y=shown[:, 1].astype(np.float32), z=shown[:, 2].astype(np.float32),
        mode="markers",
        marker=dict(size=marker_size, color=node0, colorscale=_stepped_colorscale(tree.colors()),
                    cmin=-0.5, cmax=tree.n_nodes - 0.5, showscale=False, line=dict(width=0)),
        customdata=custom0, hovertemplate=template0, name="points",
    )
    annotations = []
    if notice:
        annotations.append(dict(text=notice, xref="paper", yref="paper", x=0.0, y=1.0, xanchor="left",
                                yanchor="bottom", showarrow=False, font=dict(size=13, color="#a33")))
    buttons = [
        dict(label=f"level {d}: {k} part{'s' if k != 1 else ''}", method="update",
             args=[{"marker.color": [_typed_array(node)], "customdata": [_typed_array(custom)],
                    "hovertemplate": [template]}, {"annotations": [*annotations, _legend(tree, d)]}])
        for d, k, node, custom, template in per_level
    ]
    annotations.append(_legend(tree, d0))
    axes = frame_axes(pts, "box")
    eye = 1.8 * axes[2]
    fig = go.Figure(trace)
    fig.update_layout(
        title=dict(text=title) if title else None,
        template="plotly_white",
        margin=dict(l=0, r=0, t=60 if (title or notice) else 10, b=0),
        showlegend=False,
        annotations=annotations,
        updatemenus=[dict(type="dropdown", buttons=buttons, active=len(buttons) - 1, x=0.0, y=0.98,
                          xanchor="left", yanchor="top", showactive=True)],
        scene=dict(
            aspectmode="data",
            xaxis=dict(visible=False), yaxis=dict(visible=False), zaxis=dict(visible=False),
            camera=dict(eye=dict(x=float(eye[0]), y=float(eye[1]), z=float(eye[2])),
                        up=dict(x=float(axes[1][0]), y=float(axes[1][1]), z=float(axes[1][2]))),
        ),
    )
    return fig


_LEGEND_ROWS = 30  # parts listed in the legend; the rest are counted


def _legend(tree: PartTree, depth: int) -> dict:
    """The legend of a level as a plotly annotation: a coloured square, label and size per part."""
    entries = legend_entries(tree, depth)
    lines = [f'<span style="color:rgb({r},{g},{b})">\u25a0</span> {text}'
             for text, (r, g, b) in entries[:_LEGEND_ROWS]]
    if len(entries) > _LEGEND_ROWS:
        lines.append(f"... {len(entries) - _LEGEND_ROWS} more")
    return dict(text="<b>part: points</b><br>" + "<br>".join(lines), xref="paper", yref="paper",
                x=1.0, y=0.98, xanchor="right", yanchor="top", align="left", showarrow=False,
                font=dict(size=13), bgcolor="rgba(255,255,255,0.8)", name="legend")


def write_html(
    path: str | os.PathLike[str],
    points: Any,
    tree: PartTree | Decomposition,
    *,
    max_points: int = 300_000,
    overwrite: bool = False,
    **kwargs: Any,
) -> Path:
    """Write a self-contained interactive HTML view of a decomposition.

    Parameters
    ----------
    path : str or PathLike
        Output file; its folder must exist.
    points : (n, 3) float64
        The input points.
    tree : PartTree or Decomposition
        The hierarchy.
    max_points : int, default=300000
        Above this many points, a seeded random subsample is displayed and the page says so.
    overwrite : bool, default=False
        Replace an existing file.
    **kwargs
        Other options of :func:`viewer_figure` (``levels``, ``marker_size``,
        ``random_state``, ``title``).

    Returns
    -------
    Path
        The file written. It embeds plotly.js (about 5 MB) and opens offline in a browser.

    Raises
    ------
    InvalidInputError
        As :func:`viewer_figure`; also if ``path`` exists and ``overwrite`` is False, or its
        folder does not exist (checked before the page is built).
    MissingDependencyError
        If plotly is not installed (``pip install pointparts[viewer]``).

    Examples
    --------
    >>> import tempfile
    >>> from pointparts import tree_from_levels
    >>> pts = np.random.default_rng(0).normal(size=(50, 3))
    >>> tree = tree_from_levels([(pts[:, 0] > 0).astype(int)])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = write_html(Path(tmp) / "parts.html", pts, tree)
    ...     "level 1: 2 parts" in out.read_text(encoding="utf-8")
    True
    """
    from ..io._atomic import atomic_output, check_output_path

    path = check_output_path(path, overwrite=overwrite)
    fig = viewer_figure(points, tree, max_points=max_points, **kwargs)
    _, pio = _require_plotly()
    page = pio.to_html(fig, include_plotlyjs=True, full_html=True, default_height="100vh",
                       config={"displaylogo": False, "responsive": True})
    page_title = html.escape(kwargs.get("title") or "pointparts decomposition")
    page = page.replace("<head>", f"<head><title>{page_title}</title><style>body{{margin:0}}</style>", 1)
    with atomic_output(path, overwrite=overwrite) as fh:
        fh.write(page.encode("utf-8"))
    log.debug("wrote %s", path)
    return path
