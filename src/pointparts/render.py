"""PNG pictures of a decomposition: every hierarchy level from several views (matplotlib, Agg).

Points are drawn as an orthographic projection, nearest points last (painter's order) and
slightly brighter than far ones, so that the shape reads without a 3D renderer. Colours come
from :meth:`PartTree.colors`, in which a child's colour derives from its parent's, so a part
keeps its hue from level to level. matplotlib is an optional extra (``pointparts[render]``)
imported only inside the functions that draw.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._validation import check_int, check_labels, check_option, check_points, check_random_state
from .errors import FileFormatError, InvalidInputError, MissingDependencyError
from .result import Decomposition, PartTree

__all__ = ["VIEWS", "load_result", "render_levels", "save_png", "tree_from_levels", "view_basis"]

log = logging.getLogger(__name__)

VIEWS = ("front", "back", "left", "right", "top", "bottom")
"""Names of the views, see :func:`view_basis`."""

FRAMES = ("box", "principal", "world")

# (right, up, toward the camera) as signed indices into the frame axes (a1, a2, a3); every
# triple is right-handed (right x up = toward), so no view is a mirror image.
_VIEW_AXES = {
    "front": ((1, 0), (1, 1), (1, 2)),
    "back": ((-1, 0), (1, 1), (-1, 2)),
    "left": ((1, 2), (1, 1), (-1, 0)),
    "right": ((-1, 2), (1, 1), (1, 0)),
    "top": ((1, 0), (-1, 2), (1, 1)),
    "bottom": ((1, 0), (1, 2), (-1, 1)),
}

_DPI = 100


def _require_matplotlib() -> Any:
    """Import matplotlib's object-oriented API with the Agg canvas, or raise."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        msg = "pictures need matplotlib: pip install pointparts[render]"
        raise MissingDependencyError(msg) from None
    return Figure, FigureCanvasAgg


def _box_axes(points: np.ndarray) -> np.ndarray | None:
    """Axes of the minimum-volume oriented bounding box (trimesh), longest first."""
    from scipy.spatial import QhullError
    from trimesh.bounds import oriented_bounds

    try:
        to_origin, extents = oriented_bounds(points, angle_digits=1)
    except (ValueError, QhullError):
        return None  # degenerate (collinear) clouds: fall back to principal axes
    order = np.argsort(-np.asarray(extents), kind="stable")
    return np.asarray(to_origin)[:3, :3][order]


def _frame_axes(points: np.ndarray, frame: str) -> np.ndarray:
    """Rows a1, a2, a3 of the drawing frame: a right-handed orthonormal basis."""
    if frame == "world":
        return np.eye(3)
    centred = points - points.mean(axis=0)
    axes = _box_axes(points) if frame == "box" and len(points) >= 4 else None
    if axes is None:
        _, vecs = np.linalg.eigh(centred.T @ centred)
        axes = vecs[:, ::-1].T.copy()  # largest spread first
    axes = np.array(axes, dtype=np.float64)
    for i in (0, 1):
        # Fix the sign so that the long thin side of the cloud (legs, a handle) points to
        # -a (down, left): third moment <= 0; else by the largest component. Neither
        # depends on the order of the points.
        coord = centred @ axes[i]
        skew = float(np.mean(coord**3))
        scale = float(np.mean(coord**2)) ** 1.5 + 1e-300
        if abs(skew) / scale > 1e-6:
            sign = -np.sign(skew)
        else:
            sign = np.sign(axes[i][np.argmax(np.abs(axes[i]))])
        axes[i] *= sign
    axes[2] = np.cross(axes[0], axes[1])
    return axes


def view_basis(points: Any, view: str, *, frame: str = "box") -> np.ndarray:
    """Screen axes of a named view: rows right, up and toward the camera.

    Parameters
    ----------
    points : (n, 3) float64
        The cloud; not used when ``frame="world"``.
    view : {"front", "back", "left", "right", "top", "bottom"}
        "front" looks at the plane of the first two frame axes a1 (to the right) and
        a2 (up) from the +a3 side; "back" from the -a3 side; "left" and "right" from the
        -a1 and +a1 sides; "top" and "bottom" from the +a2 and -a2 sides.
    frame : {"box", "principal", "world"}, default="box"
        "box": a1, a2, a3 are the axes of the cloud's minimum-volume oriented bounding box
        (trimesh's ``oriented_bounds``), longest first, so "front" shows the two largest
        extents; "principal": the principal axes (PCA), largest spread first. For both,
        the signs of a1 and a2 are chosen so that the long thin side of the cloud points
        left and down (third moment <= 0), and a3 = a1 x a2; the pictures do not depend on
        the pose of the input. "world": a1, a2, a3 = x, y, z (y up).

    Returns
    -------
    (3, 3) float64
        Orthonormal rows (right, up, toward); right x up = toward, so no view is mirrored.

    Raises
    ------
    InvalidInputError
        If ``view`` or ``frame`` is unknown.

    Examples
    --------
    >>> view_basis(np.zeros((1, 3)), "left", frame="world").astype(int).tolist()
    [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
    """
    check_option(view, VIEWS, name="view")
    check_option(frame, FRAMES, name="frame")
    axes = _frame_axes(check_points(points), frame)
    return np.array([sign * axes[i] for sign, i in _VIEW_AXES[view]])


def tree_from_levels(levels: Any) -> PartTree:
    """Rebuild a part tree from the labels of every hierarchy level.

    Parameters
    ----------
    levels : (n_levels, n) int
        Row d holds the labels at level d (as written in the ``level_<d>`` columns of a
        result PLY, or by :meth:`Decomposition.level_labels`); row 0 may be omitted when
        every point is in one part. Levels must nest: the points of a level-d part all lie
        in one level-(d-1) part. A part whose points are the same at the next level is not
        split again (it stays a leaf), as in :meth:`PartTree.nodes_at_depth`.

    Returns
    -------
    PartTree
        Nodes in level order, children in order of their first point. ``representative``
        is the first point of each part and ``weight`` is NaN (neither is in the labels).

    Raises
    ------
    InvalidInputError
        If ``levels`` is not a 2-D integer array with at least one point, or the levels do
        not nest.

    Examples
    --------
    >>> tree = tree_from_levels([[0, 0, 0, 0], [0, 0, 1, 1], [0, 0, 1, 2]])
    >>> tree.parent.tolist(), tree.depth.tolist(), tree.size.tolist()
    ([-1, 0, 0, 2, 2], [0, 1, 1, 2, 2], [4, 2, 2, 1, 1])
    >>> tree.labels_at_depth(2).tolist()
    [0, 0, 1, 2]
    """
    arr = np.asarray(levels)
    if arr.ndim != 2 or arr.shape[1] == 0:
        msg = f"levels must have shape (n_levels, n) with n >= 1, got {arr.shape}"
        raise InvalidInputError(msg)
    rows = [check_labels(row, arr.shape[1], name=f"levels[{d}]") for d, row in enumerate(arr)]
    if np.unique(rows[0]).size > 1:
        rows.insert(0, np.zeros(arr.shape[1], dtype=np.int64))
    n = arr.shape[1]
    parent, depth, size, rep = [-1], [0], [n], [0]
    node = np.zeros(n, dtype=np.int64)  # current node of every point
    for d, row in enumerate(rows[1:], start=1):
        # Group the points by (current node, label at this level), in order of first point.
        pairs = np.stack([node, row], axis=1)
        _, first, inverse = np.unique(pairs, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        _, label_first, label_inverse = np.unique(row, return_index=True, return_inverse=True)
        # Nesting: each label of this level must occur under one node only.
        owners = np.unique(np.stack([label_inverse.ravel(), node], axis=1), axis=0)
        if len(owners) != len(label_first):
            split = owners[np.flatnonzero(np.diff(owners[:, 0]) == 0)[0], 0]
            msg = (f"levels do not nest: label {row[label_first[split]]} of level {d} spans "
                   f"several parts of level {d - 1}")
            raise InvalidInputError(msg)
        n_groups_of = np.bincount(node[first], minlength=len(parent))
        new_node = node.copy()
        for g in np.argsort(first, kind="stable"):
            owner = int(node[first[g]])
            if n_groups_of[owner] == 1:
                continue  # not split at this level: the part stays a leaf
            members = inverse == g
            parent.append(owner)
            depth.append(d)
            size.append(int(members.sum()))
            rep.append(int(first[g]))
            new_node[members] = len(parent) - 1
        node = new_node
    return PartTree(
        parent=np.array(parent, dtype=np.int64),
        depth=np.array(depth, dtype=np.int64),
        size=np.array(size, dtype=np.int64),
        representative=np.array(rep, dtype=np.int64),
        weight=np.full(len(parent), np.nan),
        point_node=node,
    )


def load_result(
    path: str | os.PathLike[str], *, tree: str | os.PathLike[str] | None = None
) -> tuple[np.ndarray, PartTree]:
    """Read the points and part tree of a saved decomposition.

    Parameters
    ----------
    path : str or PathLike
        A point file written by ``pointparts decompose -o`` (its ``level_<d>`` properties,
        or failing that its ``label`` property, give the hierarchy), or with ``tree`` any
        point cloud that :func:`pointparts.io.read_points` reads.
    tree : str or PathLike, default=None
        Part-tree JSON written by ``pointparts decompose --tree``; it is used instead of
        the label properties (and keeps the tree's own node ids and colours).

    Returns
    -------
    points : (n, 3) float64
    tree : PartTree

    Raises
    ------
    InvalidInputError
        If the file has no hierarchy and no ``tree`` is given, the levels do not nest, or
        the tree does not have one entry per point.
    FileFormatError
        If a file is malformed (as :func:`pointparts.io.read_points`).

    Examples
    --------
    >>> import tempfile
    >>> from pointparts.io import PointCloudData, write_points
    >>> pts = np.arange(36.0).reshape(12, 3)
    >>> lv = {"level_0": np.zeros(12, np.int32), "level_1": (np.arange(12) > 5).astype(np.int32)}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_points(Path(tmp) / "r.ply", PointCloudData(pts, attributes=lv))
    ...     points, tree = load_result(Path(tmp) / "r.ply")
    >>> points.shape, tree.labels_at_depth(1).tolist()
    ((12, 3), [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1])
    """
    import json

    from .io import read_points

    data = read_points(path)
    name = os.fspath(path)
    if tree is not None:
        tree_name = os.fspath(tree)
        try:
            with open(tree, encoding="utf-8") as fh:
                content = json.load(fh)
        except json.JSONDecodeError as exc:
            msg = f"{tree_name}: not valid JSON ({exc})"
            raise FileFormatError(msg) from None
        try:
            part_tree = PartTree.from_dict(content)
        except InvalidInputError as exc:
            msg = f"{tree_name}: {exc}"
            raise InvalidInputError(msg) from None
        if part_tree.n_points != data.n_points:
            msg = (f"{tree_name}: the tree describes {part_tree.n_points} points "
                   f"but {name} has {data.n_points}")
            raise InvalidInputError(msg)
        return data.points, part_tree
    attrs = data.attributes
    depths = sorted(int(k[6:]) for k in attrs if k.startswith("level_") and k[6:].isdigit())
    if depths:
        if depths != list(range(depths[0], depths[0] + len(depths))) or depths[0] > 1:
            msg = f"{name}: level properties must be consecutive from level_0 or level_1, got {depths}"
            raise InvalidInputError(msg)
        rows = np.stack([attrs[f"level_{d}"] for d in depths])
    elif "label" in attrs:
        rows = np.asarray(attrs["label"])[None, :]
    else:
        msg = (f"{name}: no 'level_<d>' or 'label' property, so no parts to show; "
               "pass the part tree JSON (--tree) or a file written by 'pointparts decompose -o'")
        raise InvalidInputError(msg)
    try:
        return data.points, tree_from_levels(rows)
    except InvalidInputError as exc:
        msg = f"{name}: {exc}"
        raise InvalidInputError(msg) from None


def _check_levels(levels: Any, max_depth: int) -> list[int]:
    if isinstance(levels, str):
        check_option(levels, ("all",), name="levels")
        return list(range(1, max_depth + 1)) or [0]
    seq = [levels] if np.isscalar(levels) else list(levels)
    if not seq:
        msg = "levels must name at least one level, got an empty sequence"
        raise InvalidInputError(msg)
    out = []
    for value in seq:
        d = check_int(value, name="levels", minimum=0)
        if d > max_depth:
            msg = f"levels must be at most the tree's max depth {max_depth}, got {d}"
            raise InvalidInputError(msg)
        out.append(d)
    return out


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


def _check_membership(membership: Any, n_points: int) -> np.ndarray:
    arr = np.asarray(membership, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] != n_points or arr.shape[1] < 1:
        msg = f"membership must have shape ({n_points}, k) with k >= 1, got {arr.shape}"
        raise InvalidInputError(msg)
    if not np.isfinite(arr).all():
        msg = "membership has non-finite values (NaN or infinity)"
        raise InvalidInputError(msg)
    return arr


def _unpack(tree: Any, membership: Any, n_points: int) -> tuple[PartTree, np.ndarray | None]:
    if isinstance(tree, Decomposition):
        if membership is None:
            membership = tree.membership
        tree = tree.tree
    if not isinstance(tree, PartTree):
        msg = f"tree must be a PartTree or a Decomposition, got {type(tree).__name__}"
        raise InvalidInputError(msg)
    if tree.n_points != n_points:
        msg = f"tree describes {tree.n_points} points but points has {n_points}"
        raise InvalidInputError(msg)
    return tree, None if membership is None else _check_membership(membership, n_points)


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
    pointparts.viewer.write_html : an interactive view of the same levels.

    References
    ----------
    .. [1] H. Laga, H. Takahashi, M. Saito, M. Nakajima, "A Multiscale Decomposition of
       Point-sampled 3D Objects", IPSJ SIG-CG-119, 2005 (Figs. 3 and 5).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> pts = rng.normal(size=(200, 3)) * [3.0, 1.0, 0.5]
    >>> tree = tree_from_levels([(pts[:, 0] > 0).astype(int)])
    >>> fig = render_levels(pts, tree, size=(400, 200))
    >>> fig.canvas.get_width_height()
    (400, 200)
    """
    pts = check_points(points)
    tree, member = _unpack(tree, membership, len(pts))
    depths = _check_levels(levels, tree.max_depth)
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

    n = len(pts)
    keep = np.arange(n)
    if n > max_points:
        keep = np.sort(rng.choice(n, size=max_points, replace=False))
        log.info("drawing %d of %d points (seeded random subsample)", max_points, n)
    axes3 = _frame_axes(pts, frame)
    centred = pts[keep] - pts.mean(axis=0)
    palette = tree.colors().astype(np.float64) / 255.0

    rows: list[tuple[str, Any]] = []
    for d in depths:
        node = tree.nodes_at_depth(d)[keep]
        k = len(np.unique(tree.nodes_at_depth(d)))
        rows.append((f"level {d}: {k} part{'s' if k != 1 else ''}", palette[node]))
    if member is not None:
        rows.append(("first split: P(most likely part)", member[keep].max(axis=1)))

    bases = [np.array([sign * axes3[i] for sign, i in _VIEW_AXES[view]]) for view in views]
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
    >>> pts = np.random.default_rng(0).normal(size=(100, 3))
    >>> tree = tree_from_levels([(pts[:, 0] > 0).astype(int)])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = save_png(Path(tmp) / "parts.png", pts, tree, size=(300, 200))
    ...     out.stat().st_size > 0
    True
    """
    from .io._atomic import atomic_output, check_output_path

    path = check_output_path(path, overwrite=overwrite)
    fig = render_levels(points, tree, **kwargs)
    with atomic_output(path, overwrite=overwrite) as fh:
        fig.savefig(fh, dpi=_DPI, format="png", facecolor="white")
    log.info("wrote %s", path)
    return path
