"""What the PNG and the HTML viewer share: named views, their frames, and checks of levels and trees."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validation import check_int, check_option, check_points
from ..errors import InvalidInputError
from ..result import Decomposition, PartTree

__all__ = ["FRAMES", "VIEWS", "VIEW_AXES", "check_levels", "check_membership", "frame_axes", "legend_entries",
           "unpack_tree", "view_basis"]

VIEWS = ("front", "back", "left", "right", "top", "bottom")
"""Names of the views, see :func:`view_basis`."""


FRAMES = ("box", "principal", "world")


VIEW_AXES = {
    "front": ((1, 0), (1, 1), (1, 2)),
    "back": ((-1, 0), (1, 1), (-1, 2)),
    "left": ((1, 2), (1, 1), (-1, 0)),
    "right": ((-1, 2), (1, 1), (1, 0)),
    "top": ((1, 0), (-1, 2), (1, 1)),
    "bottom": ((1, 0), (1, 2), (-1, 1)),
}


def box_axes(points: np.ndarray) -> np.ndarray | None:
    """Axes of the minimum-volume oriented bounding box (trimesh), longest first."""
    from scipy.spatial import QhullError
    from trimesh.bounds import oriented_bounds

    try:
        to_origin, extents = oriented_bounds(points, angle_digits=1)
    except (ValueError, QhullError):
        return None  # degenerate (collinear) clouds: fall back to principal axes
    order = np.argsort(-np.asarray(extents), kind="stable")
    return np.asarray(to_origin)[:3, :3][order]


def frame_axes(points: np.ndarray, frame: str) -> np.ndarray:
    """Rows a1, a2, a3 of the drawing frame: a right-handed orthonormal basis."""
    if frame == "world":
        return np.eye(3)
    centred = points - points.mean(axis=0)
    axes = box_axes(points) if frame == "box" and len(points) >= 4 else None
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
    axes = frame_axes(check_points(points), frame)
    return np.array([sign * axes[i] for sign, i in VIEW_AXES[view]])


def check_levels(levels: Any, max_depth: int) -> list[int]:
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


def check_membership(membership: Any, n_points: int) -> np.ndarray:
    arr = np.asarray(membership, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] != n_points or arr.shape[1] < 1:
        msg = f"membership must have shape ({n_points}, k) with k >= 1, got {arr.shape}"
        raise InvalidInputError(msg)
    if not np.isfinite(arr).all():
        msg = "membership has non-finite values (NaN or infinity)"
        raise InvalidInputError(msg)
    return arr


def unpack_tree(tree: Any, membership: Any, n_points: int) -> tuple[PartTree, np.ndarray | None]:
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
    return tree, None if membership is None else check_membership(membership, n_points)


def legend_entries(tree: PartTree, depth: int) -> list[tuple[str, np.ndarray]]:
    """The legend of a level: ``("<label>: <points>", rgb)`` per part, by label.

    The label is the part's number at that level, as ``labels_at_depth`` (and the
    ``level_<d>`` property of the files) gives it; the colour is the part's node colour.

    Examples
    --------
    >>> from pointparts import tree_from_levels
    >>> tree = tree_from_levels([[0, 0, 1]])
    >>> [text for text, _ in legend_entries(tree, 1)]
    ['0: 2', '1: 1']
    """
    nodes = tree.nodes_at_depth(depth)
    labels = tree.labels_at_depth(depth)
    first = np.unique(labels, return_index=True)[1]
    colors = tree.colors()
    return [(f"{int(labels[i])}: {int(tree.size[nodes[i]]):,}", colors[nodes[i]]) for i in first]
