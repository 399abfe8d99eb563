"""Degenerate clouds, handled before any method runs: repeated points, and points on a line.

- Repeated points (a point written several times, a scan merged with itself) carry no shape
  but break what the methods read of the sampling (spacing, density, areas): the methods run
  on one copy of each position, and every copy gets the label of its position.
- Points on one straight line (or all at one place) bound no surface and no volume: a segment
  is convex, so they are one part, whatever the method. Points on a plane are a plate of no
  thickness to the convexity method (:func:`pointparts.convexity.carving.plate_grid`): an L is
  two parts, a disc one.
"""

from __future__ import annotations

import numpy as np

from .result import Decomposition, tree_from_levels

__all__ = ["COLLINEAR_TOLERANCE", "distinct_points", "flat_rank", "plane_normal", "single_part"]

COLLINEAR_TOLERANCE = 1e-9
"""Points are on a line (a plane) when they leave it by less than this fraction of their extent."""


def distinct_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The distinct rows of ``points`` (n, 3): where they first occur, and which one every row is.

    Returns
    -------
    (m,) int64 and (n,) int64, or None
        The index of the first copy of every distinct row, ascending, and for every row the
        position of its copy in that list; None when no row repeats (the common case).

    Examples
    --------
    >>> first, copy = distinct_points(np.array([[1.0, 0, 0], [0, 0, 0], [1, 0, 0]]))
    >>> first.tolist(), copy.tolist()
    ([0, 1], [0, 1, 0])
    >>> distinct_points(np.eye(3)) is None
    True
    """
    n = len(points)
    x = np.sort(points[:, 0])  # only rows of equal x can repeat: a sort of values is the cheap test
    repeated_x = x[1:][x[1:] == x[:-1]]
    if not repeated_x.size:
        return None
    candidates = np.flatnonzero(np.isin(points[:, 0], repeated_x))
    order = np.lexsort(points[candidates].T[::-1])  # stable: copies in ascending index order
    ordered = points[candidates[order]]
    new = np.ones(len(candidates), dtype=bool)
    new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    if new.all():
        return None
    firsts = candidates[order[new]]
    representative = np.arange(n)
    representative[candidates[order]] = firsts[np.cumsum(new) - 1]
    first = np.flatnonzero(representative == np.arange(n))
    position = np.empty(n, dtype=np.int64)
    position[first] = np.arange(len(first))
    return first, position[representative]


def _principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points (n, 3) centred, and the variances (3,) ascending and axes (3 columns) of their scatter."""
    centred = points - points.mean(axis=0)
    variance, axes = np.linalg.eigh(centred.T @ centred)
    return centred, variance, axes


def plane_normal(points: np.ndarray) -> np.ndarray:
    """Unit normal (3,) of the plane the points (n, 3) lie nearest to (their axis of least spread)."""
    return _principal_axes(points)[2][:, 0]


def flat_rank(local: np.ndarray) -> int:
    """How many directions the unit-frame points (n, 3) spread in: 0 (one place), 1 (a line), 2, 3.

    A direction counts when the points leave the line (or plane) of the others by more than
    :data:`COLLINEAR_TOLERANCE` of their extent.

    Examples
    --------
    >>> t = np.linspace(-1, 1, 5)[:, None]
    >>> flat_rank(t * [1.0, 2, 3]), flat_rank(np.c_[t, t**2, 0 * t]), flat_rank(np.c_[t, t**2, t**3])
    (1, 2, 3)
    """
    centred, variance, axes = _principal_axes(local)
    if 0.0 < 1e-6 * variance[2] < variance[0]:  # clearly spread in three directions (the cheap test)
        return 3
    extent = float(np.abs(centred @ axes[:, 2]).max()) if len(local) else 0.0
    if extent == 0.0:
        return 0
    if np.abs(centred @ axes[:, 0]).max() > COLLINEAR_TOLERANCE * extent:
        return 3
    if variance[1] > 1e-6 * variance[2]:
        return 2
    across = np.linalg.norm(centred - np.outer(centred @ axes[:, 2], axes[:, 2]), axis=1)
    return 1 if across.max() <= COLLINEAR_TOLERANCE * extent else 2


def single_part(normals: np.ndarray, params: dict) -> Decomposition:
    """The decomposition of n points into one part, a tree of one node; ``normals`` (n, 3).

    Examples
    --------
    >>> one = single_part(np.tile([0.0, 0, 1], (4, 1)), {})
    >>> one.labels.tolist(), one.tree.n_nodes, one.max_depth
    ([0, 0, 0, 0], 1, 0)
    """
    n = len(normals)
    tree = tree_from_levels(np.zeros((1, n), dtype=np.int64))
    return Decomposition(labels=np.zeros(n, dtype=np.int64), tree=tree, membership=None,
                         boundary_mask=np.zeros(n, dtype=bool), base_indices=np.arange(n, dtype=np.int64),
                         patch=np.arange(n, dtype=np.int64), normals=normals, params=params)
