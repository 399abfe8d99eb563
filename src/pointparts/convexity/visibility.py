"""Lines of sight through an occupancy grid: which surface samples see each other.

Two samples *see* each other when the segment between them stays inside the object (Asafi,
Goren and Cohen-Or 2013): an object is weakly convex when most of its sample pairs do. The
segments are walked through the cells of an :class:`~pointparts.convexity.inside.OccupancyGrid`,
all at once, by sphere tracing on the grid's clearance field: deep inside the object a walk
jumps many cells, and a pair leaves the active set as soon as it reaches a free cell.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree

from .._validation import check_float, check_int, check_points, thread_count
from ..errors import InvalidInputError
from .inside import OccupancyGrid

_SQRT3 = 3.0**0.5

_FULL_PASSES = 32
"""Farthest-point steps that update every point before the k-d tree balls take over."""

_MIN_SEGMENTS_PER_THREAD = 50_000
"""Fewer segments than this per thread are walked on one thread (a thread's start costs more)."""

__all__ = ["farthest_point_samples", "segment_visibility", "visibility_matrix"]

def farthest_point_samples(points: np.ndarray, n_samples: int) -> np.ndarray:
    """Indices of ``n_samples`` points spread evenly by farthest-point sampling.

    The first sample is the point farthest from the centroid; each next one is the point
    farthest from those already chosen. Deterministic, and the same samples (as positions)
    for any order of the input points, barring ties.

    Parameters
    ----------
    points : (n, 3) float64
    n_samples : int
        Capped at n.

    Returns
    -------
    (s,) int64
        Indices into ``points``, in the order chosen.

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [10, 0, 0]])
    >>> farthest_point_samples(pts, 2).tolist()
    [3, 0]
    """
    points = check_points(points)
    n_samples = min(check_int(n_samples, name="n_samples", minimum=1), len(points))
    return _farthest_point_samples(points, n_samples)


def _farthest_point_samples(points: np.ndarray, n_samples: int) -> np.ndarray:
    """:func:`farthest_point_samples` of valid points, ``n_samples <= n`` (no checks, no copies).

    A new sample c can only bring nearer the points within the distance R at which it was
    chosen (every point is at most R from the samples before it), so after the first few steps
    only the points of a k-d tree ball of radius R (a little more, against rounding) are
    updated: about n log(s) distances instead of n s, the same squared distances, hence the
    same samples.
    """
    n = len(points)
    chosen = np.empty(n_samples, dtype=np.int64)
    centred = points - points.mean(axis=0)
    chosen[0] = int(np.argmax(np.einsum("ij,ij->i", centred, centred)))
    x, y, z = (np.ascontiguousarray(points[:, k]) for k in range(3))
    nearest = np.full(n, np.inf)
    tree = cKDTree(points) if n_samples > _FULL_PASSES else None
    for k in range(1, n_samples):
        c = chosen[k - 1]
        px, py, pz = points[c]
        if k < _FULL_PASSES:  # the first balls hold most of the points: a full pass is cheaper
            near = slice(None)
        else:
            radius = float(np.sqrt(nearest[c])) * (1.0 + 1e-9) + 1e-300
            near = np.asarray(tree.query_ball_point(points[c], radius, return_sorted=False), dtype=np.intp)
        d = x[near] - px
        d *= d
        tmp = y[near] - py
        d += tmp * tmp
        tmp = z[near] - pz
        d += tmp * tmp
        nearest[near] = np.minimum(nearest[near], d)
        chosen[k] = int(np.argmax(nearest))
    return chosen


def _trace(grid: OccupancyGrid, start: np.ndarray, delta: np.ndarray, step: float) -> np.ndarray:
    """Whether the segments start + t·delta (m, 3; cell units, t in [0, 1]) stay in occupied cells.

    Sphere tracing on the clearance field: from a cell of clearance c (distance to the nearest
    free cell) the walk jumps c - √3 cells at once (every cell it skips is occupied), and at
    least ``step`` cells. Every segment is walked on its own, so the segments are split over
    threads (:func:`~pointparts._validation.thread_count`; numpy releases the lock in its
    loops): the same result on any number of them.
    """
    clearance = grid.clearance.ravel()
    shape = grid.occupied.shape
    threads = min(thread_count(), len(start) // _MIN_SEGMENTS_PER_THREAD)
    if threads <= 1:
        return _trace_chunk(clearance, shape, start, delta, step)
    ok = np.empty(len(start), dtype=bool)
    with ThreadPoolExecutor(threads) as pool:  # every threads-th segment, so that the work is even
        parts = pool.map(lambda k: _trace_chunk(clearance, shape, start[k::threads], delta[k::threads], step),
                         range(threads))
        for k, part in enumerate(parts):
            ok[k::threads] = part
    return ok


def _trace_chunk(clearance: np.ndarray, shape: tuple[int, ...], start: np.ndarray, delta: np.ndarray,
                 step: float) -> np.ndarray:
    """:func:`_trace` on one thread, ``clearance`` flattened: all segments advance together, and
    finished ones are dropped from the arrays once they are half of them (until then they walk
    on, ignored)."""
    index_type = np.int32 if clearance.size < 2**31 else np.int64
    m = len(start)
    ok = np.zeros(m, dtype=bool)
    which = np.arange(m)
    axes = [[np.ascontiguousarray(start[:, k], dtype=np.float32) for k in range(3)],
            [np.ascontiguousarray(delta[:, k], dtype=np.float32) for k in range(3)]]
    inv = (1.0 / np.maximum(np.linalg.norm(delta, axis=1), 1e-6)).astype(np.float32)
    t = np.zeros(m, dtype=np.float32)
    live = np.ones(m, dtype=bool)
    # Work arrays, reused by every step (views of their first ``len(which)`` entries).
    flat_buf, coord_buf = np.empty(m, dtype=index_type), np.empty(m, dtype=index_type)
    real_buf, c_buf = np.empty(m, dtype=np.float32), np.empty(m, dtype=np.float32)
    while which.size:
        size_now = len(which)
        flat, coord = flat_buf[:size_now], coord_buf[:size_now]
        real, c = real_buf[:size_now], c_buf[:size_now]
        flat[:] = 0
        for k, size in enumerate(shape):
            np.multiply(t, axes[1][k], out=real)
            real += axes[0][k]
            np.rint(real, out=real)
            np.copyto(coord, real, casting="unsafe")
            np.clip(coord, 0, size - 1, out=coord)
            flat *= size
            flat += coord
        np.take(clearance, flat, out=c)
        blocked = c <= 0
        np.subtract(c, _SQRT3, out=c)
        np.maximum(c, step, out=c)
        c *= inv
        t += c
        ended = live & (blocked | (t >= 1.0))
        ok[which[ended & ~blocked]] = True
        live &= ~ended
        n_live = int(np.count_nonzero(live))
        if n_live == 0:
            break
        if n_live <= size_now // 2:
            axes = [[a[live] for a in group] for group in axes]
            inv, t, which = inv[live], t[live], which[live]
            live = np.ones(n_live, dtype=bool)
    return ok


def segment_visibility(grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, *, step: float = 1.0) -> np.ndarray:
    """Whether each segment a[i]–b[i] stays in occupied cells of ``grid``.

    Parameters
    ----------
    grid : OccupancyGrid
    a, b : (m, 3) float64
        End points.
    step : float, default=1.0
        Walking step, in cells.

    Returns
    -------
    (m,) bool

    Examples
    --------
    >>> from pointparts.convexity.inside import OccupancyGrid
    >>> occ = np.zeros((5, 5, 1), bool); occ[:, 0] = True; occ[0, :] = True  # an L of cells
    >>> grid = OccupancyGrid(origin=np.zeros(3), cell=1.0, occupied=occ, shell=occ, closed=True,
    ...                      ambiguity=0.0)
    >>> a = np.array([[4.0, 0, 0], [4.0, 0, 0]]); b = np.array([[0.0, 0, 0], [0.0, 4, 0]])
    >>> segment_visibility(grid, a, b).tolist()
    [True, False]
    """
    a = check_points(a, name="a")
    b = check_points(b, name="b")
    if a.shape != b.shape:
        msg = f"a and b must have the same shape, got {a.shape} and {b.shape}"
        raise InvalidInputError(msg)
    step = check_float(step, name="step", low=1e-3)
    start = (a - grid.origin) / grid.cell
    return _trace(grid, start, (b - a) / grid.cell, step) & grid.contains(b)


def visibility_matrix(grid: OccupancyGrid, points: np.ndarray, *, step: float = 1.0) -> np.ndarray:
    """Mutual visibility of sample points: entry (i, j) is True when i and j see each other.

    Parameters
    ----------
    grid : OccupancyGrid
    points : (s, 3) float64
        Samples on the surface (typically :func:`farthest_point_samples` of the cloud).
    step : float, default=1.0
        Smallest walking step, in cells.

    Returns
    -------
    (s, s) bool
        Symmetric, True on the diagonal.

    Examples
    --------
    >>> from pointparts.convexity.inside import OccupancyGrid
    >>> occ = np.zeros((5, 5, 1), bool); occ[:, 0] = True; occ[0, :] = True
    >>> grid = OccupancyGrid(origin=np.zeros(3), cell=1.0, occupied=occ, shell=occ, closed=True,
    ...                      ambiguity=0.0)
    >>> visibility_matrix(grid, np.array([[4.0, 0, 0], [0, 0, 0], [0, 4, 0]])).astype(int).tolist()
    [[1, 1, 0], [1, 1, 1], [0, 1, 1]]
    """
    points = check_points(points)
    step = check_float(step, name="step", low=1e-3)
    return _visibility_matrix(grid, points, step)


def _visibility_matrix(grid: OccupancyGrid, points: np.ndarray, step: float = 1.0) -> np.ndarray:
    """:func:`visibility_matrix` of valid points (the pipeline's entry: no checks, no copies)."""
    s = len(points)
    i, j = np.triu_indices(s, k=1)
    local = (points - grid.origin) / grid.cell
    ok = _trace(grid, local[i], local[j] - local[i], step) & grid.contains(points)[j]
    vis = np.eye(s, dtype=bool)
    vis[i[ok], j[ok]] = True
    vis[j[ok], i[ok]] = True
    return vis
