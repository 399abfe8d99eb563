"""PNG pictures of a decomposition: every hierarchy level from several views (matplotlib, Agg).

Points are drawn as an orthographic projection, nearest points last (painter's order) and
slightly brighter than far ones, so that the shape reads without a 3D renderer. Colours come
from :meth:`PartTree.colors`: the parts of a level all differ, and a part that does not split
keeps its colour from level to level. Each level has a legend: every part's label (the
value of ``level_<d>`` in the files) and its size. matplotlib is an optional extra
(``pointparts[render]``) imported only inside the functions that draw.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_option, check_points, check_random_state
from ..errors import InvalidInputError, MissingDependencyError
from ..result import Decomposition, PartTree
from ._views import FRAMES, VIEW_AXES, VIEWS, check_levels, frame_axes, legend_entries, unpack_tree

__all__ = ["render_levels", "save_png"]

log = logging.getLogger(__name__)



# (right, up, toward the camera) as signed indices into the frame axes (a1, a2, a3); every
# triple is right-handed (right x up = toward), so no view is a mirror image.

_DPI = 100
_LEGEND_ROWS = 24  # parts listed in a level's legend; the rest are counted


def _require_matplotlib() -> Any:
    """Import matplotlib's object-oriented API with the Agg canvas, or raise."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        msg = "pictures need matplotlib: pip install pointparts[render]"
        raise MissingDependencyError(msg) from None
    return Figure, FigureCanvasAgg














def _check_size(size: Any) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        msg = f"size must be a pair of pixel counts (width, height), got {size!r}"
        raise InvalidInputError(msg) from None
    if width < 64 or height < 64:
        msg = f"size must be at least 64 x 64 pixels, got {width} x {height}"
        raise InvalidInputError(msg)
    return width, height






def _point_spacing(points: np.ndarray) -> float:
    """Median distance from a point to its nearest neighbour (0 for a single point)."""
    from scipy.spatial import cKDTree

    if len(points) < 2:
        return 0.0
    dist, _ = cKDTree(points).query(points, k=2)
    return float(np.median(dist[:, 1]))


def _marker_area(spacing: float, px_per_unit: float) -> float:
    """Marker area (points^2) so that the drawn points cover a surface seen face-on.

    The diameter is a multiple of the nearest-neighbour spacing of the drawn points, which
    (in an orthographic view) does not depend on the direction of view.
    """
    diameter = float(np.clip(3.0 * spacing * px_per_unit, 1.0, 14.0)) if spacing > 0 else 6.0
    return (diameter * 72.0 / _DPI) ** 2


def render_levels(
    points: Any,
    tree: PartTree | Decomposition,
    *,
    membership: Any = None,
    levels: str | int | Sequence[int] = "all",
    views: Sequence[str] = ("front", "back"),
    frame: str = "box",
    size: tuple[int, int] | None = None,
    max_points: int = 40_000,
    random_state: int | np.random.Generator | None = 0,
    title: str | None = None,
) -> Any:
    """Draw every hierarchy level of a decomposition from several views.

    One row per level, one column per view; points are coloured by their part at that
    level with ``tree.colors()[tree.nodes_at_depth(d)]``, so the colours of a part and of
    its sub-parts are related from row to row. When a membership matrix is available, a
    last row shows the first split's membership probability (the paper's Fig. 3b) with a
    colour bar.

    Parameters
    ----------
    points : (n, 3) float64
        The input points.
    tree : PartTree or Decomposition
        The hierarchy; a Decomposition also supplies its ``membership``.
    membership : (n, k) float64, default=None
        Probability of every point to belong to each child of the first split. The
        picture shows, for every point, the probability of its most likely child
        (``membership.max(axis=1)``): 1 deep inside a part, near 1/k in the fuzzy zone
        between parts. Default: the Decomposition's, if any; no probability row otherwise.
    levels : "all", int or sequence of int, default="all"
        Levels to draw; "all" is 1..max_depth (level 0, the whole object, only when the
        object was not split).
    views : sequence of str, default=("front", "back")
        Any of "front", "back", "left", "right", "top", "bottom"; see :func:`view_basis`.
    frame : {"box", "principal", "world"}, default="box"
        Axes the views are defined in; see :func:`view_basis`.
    size : (int, int), default=None
        Width and height of the picture in pixels (at 100 dpi). Default: 420 pixels per
        view, and per row a height that follows the shape of the first view.
    max_points : int, default=40000
        Above this many points a random subsample (the same in every panel) is drawn;
        the result itself is never subsampled.
    random_state : int, Generator or None, default=0
        Seed of the drawing subsample.
    title : str, default=None
        Title above the panels.

    Returns
    -------
    matplotlib.figure.Figure
        A figure on an Agg canvas (no display needed) of exactly ``size`` pixels.
        The level rows come first, then the probability row.

    Raises
    ------
    InvalidInputError
        If an array has the wrong shape, the tree does not match the points, or an option
        is unknown.
    MissingDependencyError
        If matplotlib is not installed (``pip install pointparts[render]``).

    See Also
    --------
    save_png : the same picture written to a file.
    pointparts.viz.write_html : an interactive view of the same levels.

    References
    ----------
    .. [1] H. Laga, H. Takahashi, M. Saito, M. Nakajima, "A Multiscale Decomposition of
       Point-sampled 3D Objects", IPSJ SIG-CG-119, 2005 (Figs. 3 and 5).

    Examples
    --------
    >>> from pointparts import tree_from_levels
    >>> rng = np.random.default_rng(0)
    >>> pts = rng.normal(size=(200, 3)) * [3.0, 1.0, 0.5]
    >>> tree = tree_from_levels([(pts[:, 0] > 0).astype(int)])
    >>> fig = render_levels(pts, tree, size=(400, 200))
    >>> fig.canvas.get_width_height()
    (400, 200)
    """
    pts = check_points(points)
    tree, member = unpack_tree(tree, membership, len(pts))
    depths = check_levels(levels, tree.max_depth)
    views = [views] if isinstance(views, str) else list(views)
    if not views:
        msg = "views must name at least one view, got an empty sequence"
        raise InvalidInputError(msg)
    for view in views:
        check_option(view, VIEWS, name="views")
    check_option(frame, FRAMES, name="frame")
    if size is not None:
        size = _check_size(size)
    max_points = check_int(max_points, name="max_points", minimum=1)
    rng = check_random_state(random_state)
    Figure, FigureCanvasAgg = _require_matplotlib()
    from matplotlib.patches import Patch

    n = len(pts)
    keep = np.arange(n)
    if n > max_points:
        keep = np.sort(rng.choice(n, size=max_points, replace=False))
        log.info("drawing %d of %d points (seeded random subsample)", max_points, n)
    axes3 = frame_axes(pts, frame)
    centred = pts[keep] - pts.mean(axis=0)
    palette = tree.colors().astype(np.float64) / 255.0

    rows: list[tuple[str, Any]] = []
    legends: dict[int, list[tuple[str, np.ndarray]]] = {}
    for d in depths:
        node = tree.nodes_at_depth(d)[keep]
        k = len(np.unique(tree.nodes_at_depth(d)))
        legends[len(rows)] = legend_entries(tree, d)
        rows.append((f"level {d}: {k} part{'s' if k != 1 else ''}", palette[node]))
    if member is not None:
        rows.append(("first split: P(most likely part)", member[keep].max(axis=1)))

    bases = [np.array([sign * axes3[i] for sign, i in VIEW_AXES[view]]) for view in views]
    if size is None:
        extent = np.ptp(centred @ bases[0][:2].T, axis=0)
        aspect = float(np.clip(extent[1] / max(float(extent[0]), 1e-12), 0.4, 1.5))
        size = (420 * len(views), int(len(rows) * (420 * aspect + 40) + (40 if title else 0)))
    width, height = size
    fig = Figure(figsize=(width / _DPI, height / _DPI), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(len(rows), len(views), squeeze=False)
    fontsize = float(np.clip(min(width / len(views), height / len(rows)) / 28.0, 6.0, 12.0))
    panel_w = width / len(views) * 0.92
    panel_h = height / len(rows) * 0.82
    spacing = _point_spacing(centred)
    projected = []
    for basis in bases:
        screen = centred @ basis.T
        order = np.argsort(screen[:, 2], kind="stable")  # far first, near last
        span = np.ptp(screen[:, :2], axis=0)
        span = np.where(span > 0, span, 1.0)
        px_per_unit = min(panel_w / span[0], panel_h / span[1])
        depth = screen[order, 2]
        shade = 0.6 + 0.4 * (depth - depth.min()) / max(float(np.ptp(depth)), 1e-12)
        projected.append((screen[order, :2], order, shade, _marker_area(spacing, px_per_unit)))
    vmin = 1.0 / member.shape[1] if member is not None and member.shape[1] > 1 else 0.0
    for r, (label, values) in enumerate(rows):
        for c, view in enumerate(views):
            ax = grid[r, c]
            xy, order, shade, area = projected[c]
            if values.ndim == 2:
                colour = values[order] * shade[:, None]
                ax.scatter(xy[:, 0], xy[:, 1], c=colour, s=area, linewidths=0, marker="o")
            else:
                sc = ax.scatter(xy[:, 0], xy[:, 1], c=values[order], s=area, linewidths=0, marker="o",
                                cmap="viridis", vmin=vmin, vmax=1.0)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"{label} ({view})", fontsize=fontsize)
            ax.set_axis_off()
        if r in legends:
            entries = legends[r]
            handles = [Patch(facecolor=rgb / 255.0, label=text) for text, rgb in entries[:_LEGEND_ROWS]]
            if len(entries) > _LEGEND_ROWS:
                handles.append(Patch(facecolor="none", edgecolor="none",
                                     label=f"... {len(entries) - _LEGEND_ROWS} more"))
            grid[r, -1].legend(handles=handles, title="part: points", loc="center left",
                               bbox_to_anchor=(1.0, 0.5), fontsize=fontsize * 0.8,
                               title_fontsize=fontsize * 0.85, frameon=False,
                               ncols=1 + (len(handles) - 1) // 12)
        if values.ndim == 1:
            bar = fig.colorbar(sc, ax=list(grid[r]), shrink=0.85, pad=0.01)
            bar.set_label("probability", fontsize=fontsize)
            bar.ax.tick_params(labelsize=fontsize * 0.85)
    if title:
        fig.suptitle(title, fontsize=fontsize * 1.2)
    if n > max_points:
        fig.text(0.995, 0.003, f"drawn: {max_points:,} of {n:,} points", ha="right", va="bottom",
                 fontsize=fontsize * 0.8, color="0.4")
    return fig


def save_png(
    path: str | os.PathLike[str],
    points: Any,
    tree: PartTree | Decomposition,
    *,
    overwrite: bool = False,
    **kwargs: Any,
) -> Path:
    """Draw the levels of a decomposition (see :func:`render_levels`) into a PNG file.

    Parameters
    ----------
    path : str or PathLike
        Output file; its folder must exist.
    points : (n, 3) float64
        The input points.
    tree : PartTree or Decomposition
        The hierarchy.
    overwrite : bool, default=False
        Replace an existing file.
    **kwargs
        Options of :func:`render_levels` (``membership``, ``levels``, ``views``,
        ``frame``, ``size``, ``max_points``, ``random_state``, ``title``).

    Returns
    -------
    Path
        The file written (through a temporary file renamed into place), of exactly
        ``size`` pixels.

    Raises
    ------
    InvalidInputError
        As :func:`render_levels`; also if ``path`` exists and ``overwrite`` is False, or its
        folder does not exist (checked before drawing).
    MissingDependencyError
        If matplotlib is not installed (``pip install pointparts[render]``).

    Examples
    --------
    >>> import tempfile
    >>> from pointparts import tree_from_levels
    >>> pts = np.random.default_rng(0).normal(size=(100, 3))
    >>> tree = tree_from_levels([(pts[:, 0] > 0).astype(int)])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = save_png(Path(tmp) / "parts.png", pts, tree, size=(300, 200))
    ...     out.stat().st_size > 0
    True
    """
    from ..io._atomic import atomic_output, check_output_path

    path = check_output_path(path, overwrite=overwrite)
    fig = render_levels(points, tree, **kwargs)
    with atomic_output(path, overwrite=overwrite) as fh:
        fig.savefig(fh, dpi=_DPI, format="png", facecolor="white")
    log.debug("wrote %s", path)
    return path
