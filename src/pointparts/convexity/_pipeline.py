"""The convexity method's options and its pipeline, stage by stage (see the package docstring)."""

from __future__ import annotations

import copy
import logging
import warnings
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import asdict, dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .._degenerate import flat_rank, plane_normal
from .._validation import (
    MIN_POINTS,
    check_int,
    check_normals,
    check_points,
    check_run,
    one_blas_thread,
    query_threads,
    thread_count,
    unit_frame,
)
from .._workers import Forked, can_fork
from ..errors import NotClosedError, PointpartsWarning
from ..graph.boundary import _cut_band, fuzzy_band
from ..graph.distance import _angular_distances, _chord_kinks, _chord_steps, _edge_distances
from ..graph.geodesic import geodesic_distances
from ..graph.neighborhood import _isolated_points, _knn_graph, symmetrize
from ..normals import _estimate_normals
from ..result import Decomposition, PartTree, relabel_sequential, subtree_sizes
from ..sampling import random_subset
from ._options import ConvexityOptions
from .carving import (
    _carved_grid,
    _one_viewpoint,
    _plate_grid,
    estimate_viewpoint,
    hidden_from,
    orient_towards,
    per_point_viewpoints,
)
from .inside import OccupancyGrid, _occupancy_grid
from .merge import (
    MergeTree,
    kmeans_pieces,
    limit_depth,
    members,
    merge_pieces,
    piece_leaves,
    reassign_by_sight,
    spectral_embedding,
    tree_from_merges,
)
from .visibility import _farthest_point_samples, _visibility_matrix

__all__ = ["ConvexityOptions", "convexity_decomposition"]

_PLATE = "a plate (points on a plane)"
"""The occupancy of points on one plane (``params["occupancy"]``)."""

_CARVED = "carved from"
"""The start of the occupancy of a scan carved along its sensor's rays (``params["occupancy"]``:
"carved from the given viewpoint", and so on); the merge order reads it."""

log = logging.getLogger(__name__)

_GRAPH_NEIGHBOURS = 8
"""Neighbours per sample, and per point, in the graphs the method builds."""

_STEP_SAMPLES = 3.2
"""A sample's centre for its steps is the mean of this many samples' worth of its nearest points (64
at 20 points a sample, at most ``_STEP_NEIGHBOURS``): depth noise of 0.5 % of the diagonal made
hundreds of a scan's sample edges steps when the samples themselves were read, none or two when
their centres are."""

_STEP_NEIGHBOURS = 64
"""At most this many nearest points make a sample's centre for its steps (a query of the samples)."""

_Occupancy = tuple[OccupancyGrid, np.ndarray, str]
"""What :func:`_occupancy` finds: the grid, the normals to use with it, how it was made."""

_FORKED_SAMPLES = 200
"""Fewest samples whose graph is built in a forked process beside the grid. The fork saved 0.015 s
at 200 samples (a 4000-point dumbbell, in process), 0.041 s at 400, 0.128 s at 800; fewer samples'
graphs cost about what the fork and the pipe do (docs/PERFORMANCE.md, "Thirty-first session")."""

_BEHIND_ROWS = 65536
"""Rows of the cloud and its viewpoints :func:`_behind` reads at a time."""

_BAND_WIDTH = 1.25
"""A point lies on a boundary between parts when a sample of another part, at most two steps from
its own sample in the samples' graph, is less than this many sample spacings (the graph's median
edge) farther from it than its own: a band past the samples' boundary cell on either side, so the
min cut reaches a crease the samples' labels miss by a cell, whatever the points' density (one and
two steps, widths from 0.5 to 1.5, cross-validated; it replaced the 64 nearest points:
docs/CONVEXITY.md, "Thirtieth session")."""

_POINT_NEIGHBOURS = 16
"""Nearest points per point queried once for every stage (normals' PCA 16, areas 12, graph and
strays 8)."""

_NEAREST_REACH = 4.0
"""Kept points' median spacings within which a left-out point's nearest kept point is looked for first."""

_MAX_HIDDEN = 0.1
"""An open cloud with more of its points hidden from its estimated viewpoint is not one view."""


def convexity_decomposition(
    points: Any,
    normals: Any,
    options: ConvexityOptions | None = None,
    *,
    n_parts: int | None = None,
    max_depth: int | None = None,
    boundary: str = "mincut",
    random_state: int | np.random.Generator | None = 0,
    viewpoint: Any = None,
    n_jobs: int | None = -1,
    **changes: Any,
) -> Decomposition:
    """Decompose an oriented cloud into weakly convex parts; see :mod:`pointparts.convexity`.

    Parameters
    ----------
    points : (n, 3) array-like
    normals : (n, 3) array-like
        Outward unit normals.
    options : ConvexityOptions, optional
        The method's options; ``ConvexityOptions()`` by default.
    n_parts : int, optional
        Exact number of parts; by default the merge criterion decides.
    max_depth : int, optional
        Deepest level of the part tree (the binary merge tree is flattened below it: the parts
        under a node at this depth become its children). None or 0: no limit.
    boundary : {"mincut", "argmax"}, default="mincut"
        Min-cut boundaries between the final parts, or the nearest sample's label.
    random_state : int, Generator or None, default=0
        Seed of the random subset, the grid's probes and the over-segmentation's k-means.
    viewpoint : (3,) or (n, 3) array-like, optional
        The sensor position (of the cloud, or of every point); a single view is carved along
        its rays (:mod:`pointparts.convexity.carving`), from a viewpoint estimated without it.
    n_jobs : int or None, default=-1
        1 or None: everything in this process; else (Linux, more than one core) the samples'
        graph and geodesics are built in a forked process while the occupancy grid is made here.
        The labels do not depend on it.
    **changes
        Options to change, by name (``n_samples=500``), applied to ``options``.

    Returns
    -------
    Decomposition

    Raises
    ------
    NotClosedError
        When the cloud neither encloses a volume nor is one view, and no viewpoint is given
        (convexity undefined).
    InvalidInputError
        On malformed points, normals or options.

    References
    ----------
    .. [1] S. Asafi, A. Goren, D. Cohen-Or, "Weak convex decomposition by lines-of-sight",
       Computer Graphics Forum 32(5), 2013.
    .. [2] O. van Kaick, N. Fish, Y. Kleiman, S. Asafi, D. Cohen-Or, "Shape segmentation by
       approximate convexity analysis", ACM Transactions on Graphics 34(1), 2014.
    .. [3] H. Laga, H. Takahashi, S. Saito, M. Nakajima, "A multiscale decomposition of
       point-sampled 3D objects", IPSJ SIG Technical Report 2005-CG-119, 2005.

    Examples
    --------
    >>> from pointparts.datasets import dumbbell
    >>> shape = dumbbell(4000, random_state=0)
    >>> result = convexity_decomposition(shape.points, shape.normals, n_samples=500, resolution=64)
    >>> result.n_parts
    3
    """
    points = check_points(points, min_points=MIN_POINTS)
    normals = check_normals(normals, len(points))
    options = (options or ConvexityOptions()).replace(**changes)
    n_parts, max_depth, boundary, rng = check_run(n_parts, max_depth, boundary, random_state)
    local, centre, scale = unit_frame(points)
    views = per_point_viewpoints(viewpoint, len(points))
    return run(local, normals, options, n_parts=n_parts, max_depth=max_depth, boundary=boundary, rng=rng,
               n_jobs=check_int(n_jobs, name="n_jobs", allow_none=True),
               viewpoint=None if views is None else (views - centre) / scale)


@one_blas_thread
def run(points: np.ndarray, normals: np.ndarray | None, options: ConvexityOptions, *, n_parts: int | None,
        max_depth: int | None, boundary: str, rng: np.random.Generator, n_jobs: int | None = None,
        colors: np.ndarray | None = None, stage: Callable[[str], Any] | None = None,
        viewpoint: np.ndarray | None = None) -> Decomposition:
    """The method on valid input in the unit frame (the registry's entry; see :class:`pointparts.Method`).

    ``n_jobs`` other than 1 or None: the samples' graph is built in a forked process while the
    grid is made (:func:`_beside_samples`); the labels do not depend on it. ``colors`` is not
    read: the method has no colour cue. BLAS runs on one thread (:func:`.._validation.one_blas_thread`).
    ``viewpoint`` (n, 3), the sensor position of every point, or None: a cloud that encloses
    no volume is carved along its sensor rays (:mod:`.carving`), from these viewpoints or
    from one estimated (viewpoints with points on every side of them are not used, with a warning).
    A cloud of more than ``max_closed_points`` is read on a random subset of
    that many when they close it without a leak, else on one of ``max_points`` (or every point).
    ``normals`` None (none given): PCA normals of the points the method reads; every other
    point's normal in the result is its nearest read point's. Isolated points (stray returns
    far from the surface, :func:`..graph.neighborhood._isolated_points`) are left out of what
    the method reads and take the labels of their nearest read point, as the points outside the
    subset do.
    """
    stage = stage or (lambda name: nullcontext())
    all_points, all_normals, found = points, normals, None
    if viewpoint is not None and _behind(points, viewpoint):
        warnings.warn("the viewpoint given has points on every side of it (a default of 0, 0, 0 in a file?): "
                      "not used", PointpartsWarning, stacklevel=3)
        viewpoint = None
    if options.max_closed_points < min(len(points), options.max_points):
        # A closed cloud is read at the density the method was chosen at; a scan, or a subset
        # these points do not close without a leak, is read as before, with its own draws.
        trial = copy.deepcopy(rng)
        keep = random_subset(points, options.max_closed_points, trial)
        if not _one_view(points[keep], None if viewpoint is None else viewpoint[keep]):
            read = _Reading.of(points, normals, viewpoint, keep, stage)
            with stage("occupancy grid"):
                found, ahead = _beside_samples(lambda: _occupancy(
                    read.points, read.normals, read.viewpoint, options, trial, read.near.distances,
                    closed_only=True, hidden=read.hidden), read, options, n_jobs)
            if found is None:
                log.debug("convexity: %d points do not close the cloud without a leak: read %d",
                          len(read.points), min(len(points), options.max_points))
            else:
                rng = trial
    if found is None:
        keep = random_subset(points, options.max_points, rng) if len(points) > options.max_points else None
        read = _Reading.of(points, normals, viewpoint, keep, stage)
        with stage("occupancy grid"):
            found, ahead = _beside_samples(lambda: _occupancy(
                read.points, read.normals, read.viewpoint, options, rng, read.near.distances,
                hidden=read.hidden), read, options, n_jobs)
    grid, normals, occupancy = found
    points, near, keep = read.points, read.near, read.keep
    if keep is not None:
        log.debug("convexity: %d of the %d points read, the others labelled by their nearest", len(points),
                  len(all_points))
    with stage("lines of sight"):
        if ahead is None:
            ahead = _SampleGraph.build(points, normals, options,
                                       near=near if occupancy.startswith(_CARVED) else None)
        samples = _Samples.of(ahead, grid)
    with stage("pieces and merges"):
        pieces, merge, k = _pieces_and_merges(samples, grid, options, n_parts, rng, occupancy,
                                              read.given_normals)
        tree_nodes = _part_tree(merge, int(pieces.max()) + 1, k, max_depth)
    with stage("labels of the points read"):
        result = _label_points(points, normals, samples, pieces, merge, tree_nodes, boundary, near,
                               options.reassign_margin)
    params = {**asdict(options), "n_parts": n_parts, "boundary": boundary, "n_auto": int(merge.n_auto),
              "grid_ambiguity": float(grid.ambiguity), "occupancy": occupancy,
              "isolated_points": read.isolated, "read_points": len(points)}
    result = Decomposition(labels=result.labels, tree=result.tree, membership=result.membership,
                           boundary_mask=result.boundary_mask, base_indices=result.base_indices,
                           patch=result.patch, normals=result.normals, params=params)
    if keep is None:
        return result
    with stage("labels of the points not read"):
        return result.carried_to(all_points, all_normals, keep, nearest=near.nearest(all_points, keep))


def _beside_samples(occupy: Callable[[], _Occupancy | None], read: _Reading, options: ConvexityOptions,
                    n_jobs: int | None) -> tuple[_Occupancy | None, _SampleGraph | None]:
    """``occupy()`` (:func:`_occupancy`) and its grid's clearance here, while a forked process builds the
    samples' graph from the points read and the normals the grid will use; or ``occupy()`` alone,
    and None for the graph, when ``n_jobs`` is 1 or None, on one core (``OMP_NUM_THREADS=1``), where
    no process may be forked (:func:`.._workers.can_fork`) or for fewer than ``_FORKED_SAMPLES``
    samples. None too when the process fails, or when the grid took other normals than foreseen
    (a single view from its viewpoint is carved with its normals facing the sensor and steps in its
    graph; anything else keeps the normals as read, unless it is carved after all).

    The two do not depend on each other, and both hold the interpreter's lock (libigl's winding
    numbers, the distance transform, scipy's Dijkstra), so that threads would take turns. The
    samples draw nothing from the random stream the grid reads: the labels are the same either way.
    """
    if (n_jobs in (None, 1) or thread_count() < 2 or not can_fork()
            or min(options.n_samples, len(read.points)) < _FORKED_SAMPLES):
        return occupy(), None
    one_view = read.hidden <= _MAX_HIDDEN
    normals = orient_towards(read.points, read.normals, read.viewpoint) if one_view else read.normals
    with Forked(_SampleGraph.build, read.points, normals, options, read.near if one_view else None) as child:
        found = occupy()
        if found is None:
            return None, None
        grid, used, how = found
        if how.startswith(_CARVED) != one_view or not np.array_equal(used, normals):
            return found, None  # the process is killed on the way out
        _ = grid.clearance  # cached on the grid, while the samples' Dijkstra runs
        graph = child.result()
    if graph is None:
        log.debug("convexity: the process building the samples' graph failed: built here")
    return found, graph


def _occupancy(points: np.ndarray, normals: np.ndarray, viewpoint: np.ndarray | None,
               options: ConvexityOptions, rng: np.random.Generator, distances: np.ndarray | None = None, *,
               hidden: float, closed_only: bool = False) -> _Occupancy | None:
    """The occupancy grid, the normals to use with it, and how it was made (``distances``: the
    points' sorted distances to their nearest points, for the winding-number or carved grid).
    ``closed_only``: the winding-number grid when it is closed without a leak, else None.
    ``hidden``: the share of the points hidden from their viewpoint (:attr:`_Reading.hidden`; 1
    without one).

    Points on a plane are a plate (:func:`.carving.plate_grid`), their normals turned to one side.
    A single view from a given viewpoint (almost no point hidden from it) is carved along its
    rays, with its normals facing the sensor. Anything else gets the winding-number grid first
    (a thin closed object can hide few points from one side: psb 142 and 143 hide 9 and 5 %);
    when it finds no closed surface, the cloud is carved from its given viewpoints, or from an
    estimated one when it is a single view.
    """
    if flat_rank(points) == 2:
        if closed_only:
            return None
        log.debug("convexity: the points lie on a plane: a plate of no thickness")
        grid = _plate_grid(points, distances, resolution=options.resolution)
        side = plane_normal(points)
        return grid, normals * np.where(normals @ side < 0, -1.0, 1.0)[:, None], _PLATE
    if viewpoint is not None:
        single, source = viewpoint, f"{_CARVED} the given viewpoint"
    if viewpoint is None or hidden > _MAX_HIDDEN:
        grid = _occupancy_grid(points, normals, resolution=options.resolution, rng=rng,
                               decide_leaks="never" if closed_only else "closed", distances=distances)
        if grid.closed and not (closed_only and grid.leaking):
            return grid, normals, "winding number"
    if closed_only:
        return None
    if viewpoint is None:
        estimate, hidden = estimate_viewpoint(points)
        single, source = np.broadcast_to(estimate, points.shape), f"{_CARVED} an estimated viewpoint"
    if hidden <= _MAX_HIDDEN:
        log.debug("convexity: a single view (%.1f%% of the points hidden from %s at %s in the unit frame): "
                  "occupancy carved along its rays", 100 * hidden, "the estimated viewpoint"
                  if viewpoint is None else "its viewpoint", np.round(single[0], 2).tolist())
        grid = _carved_grid(points, single, resolution=options.resolution, rng=rng, distances=distances)
        return grid, orient_towards(points, normals, single), source
    if viewpoint is None:
        msg = (f"the cloud does not enclose a volume (grid ambiguity {grid.ambiguity:.2f}: not closed, or "
               f"normals not oriented) and is not a single view ({hidden:.0%} of the points hidden from "
               f"the best viewpoint found), so convexity is undefined without its viewpoints")
        raise NotClosedError(msg)
    if log.isEnabledFor(logging.DEBUG):  # counting the distinct rows sorts them
        log.debug("convexity: the cloud encloses no volume; occupancy carved from its %d viewpoints",
                  len(np.unique(viewpoint, axis=0)))
    grid = _carved_grid(points, viewpoint, resolution=options.resolution, rng=rng, distances=distances)
    return grid, orient_towards(points, normals, viewpoint), f"{_CARVED} the given viewpoints"


def _hidden_given(points: np.ndarray, viewpoint: np.ndarray) -> float:
    """Share of the points (n, 3) hidden from their viewpoint (n, 3) when it is one, else 1."""
    return hidden_from(points, viewpoint[0]) if _one_viewpoint(viewpoint) else 1.0


def _one_view(points: np.ndarray, viewpoint: np.ndarray | None) -> bool:
    """Whether the points (n, 3) are a single view from their given viewpoint (n, 3), as :func:`_occupancy`
    tells (then carved along its rays)."""
    return viewpoint is not None and _hidden_given(points, viewpoint) <= _MAX_HIDDEN


def _behind(points: np.ndarray, viewpoint: np.ndarray) -> bool:
    """Whether some point (n, 3) lies behind its viewpoint (n, 3), looking from each viewpoint at the
    cloud's centre. Read ``_BEHIND_ROWS`` rows at a time: the whole input is checked, and a chunk's
    differences stay small (at 10M points, whole-array ones took 560 MB and 0.4 s)."""
    centre = points.mean(axis=0)
    for start in range(0, len(points), _BEHIND_ROWS):
        p, v = points[start:start + _BEHIND_ROWS], viewpoint[start:start + _BEHIND_ROWS]
        if (np.einsum("ij,ij->i", p - v, centre - v) <= 0).any():
            return True
    return False


@dataclass(frozen=True)
class _Reading:
    """The points the method reads: a random subset of a larger cloud, without its isolated points."""

    keep: np.ndarray | None  # (m,) int64 indices into the cloud, or None: every point
    points: np.ndarray  # (m, 3)
    normals: np.ndarray  # (m, 3): given, or estimated (PCA, oriented) when none were
    given_normals: bool
    viewpoint: np.ndarray | None  # (m, 3)
    near: _Neighbours  # of ``points``
    isolated: int  # points left out as isolated

    @cached_property
    def hidden(self) -> float:
        """Share of the points hidden from their viewpoint when they have one (:func:`_hidden_given`),
        else 1: what :func:`_occupancy` and :func:`_beside_samples` both read."""
        return 1.0 if self.viewpoint is None else _hidden_given(self.points, self.viewpoint)

    @classmethod
    def of(cls, points: np.ndarray, normals: np.ndarray | None, viewpoint: np.ndarray | None,
           keep: np.ndarray | None, stage: Callable[[str], Any]) -> _Reading:
        """The cloud's points (n, 3) ``keep`` (m,) (None: all) without their isolated points."""
        with stage("neighbours"):
            work = points if keep is None else points[keep]
            near = _Neighbours.of(work)
            stray = _isolated_points(work, tree=near.tree, distances=near.distances)
            if len(stray) - stray.sum() < MIN_POINTS:
                stray[:] = False
            if stray.any():  # stray returns would be farthest-point samples, and carve rays through it
                keep = np.flatnonzero(~stray) if keep is None else keep[~stray]
                near = near.without(work, stray)
                log.debug("convexity: %d isolated points left out, labelled by their nearest point",
                          int(stray.sum()))
        given = normals is not None
        if keep is not None:
            work, normals = points[keep], None if normals is None else normals[keep]
            viewpoint = None if viewpoint is None else viewpoint[keep]
        if normals is None:  # none given: estimated where they are read (the subset), the others carried
            with stage("estimating normals"):
                query = None if keep is not None else (near.distances, near.indices)
                normals = _estimate_normals(points, at=keep, query=query)
        return cls(keep, work, normals, given, viewpoint, near, int(stray.sum()))


@dataclass(frozen=True)
class _Neighbours:
    """The points' k-d tree and each point's nearest neighbours, itself first: one query for every stage."""

    tree: cKDTree  # of the points (m, 3)
    distances: np.ndarray  # (m, min(_POINT_NEIGHBOURS, m - 1) + 1) float64
    indices: np.ndarray  # (m, same) int64

    @classmethod
    def of(cls, points: np.ndarray) -> _Neighbours:
        tree = cKDTree(points)
        distances, indices = tree.query(points, k=min(_POINT_NEIGHBOURS, len(points) - 1) + 1,
                                        workers=query_threads())
        return cls(tree, distances, indices)

    def without(self, points: np.ndarray, drop: np.ndarray) -> _Neighbours:
        """The neighbours among themselves of the points (m, 3) not in ``drop`` (m,) bool, as :meth:`of`
        gives them: a row whose nearest points hold none of those dropped is kept (renumbered),
        the others are queried again (a few hundred rows instead of every one, about 0.1 s at 20K).
        """
        keep = np.flatnonzero(~drop)
        if min(_POINT_NEIGHBOURS, len(keep) - 1) + 1 != self.indices.shape[1]:
            return _Neighbours.of(points[keep])
        renumber = np.full(len(points), -1, dtype=np.int64)
        renumber[keep] = np.arange(len(keep))
        tree = cKDTree(points[keep])
        distances, indices = self.distances[keep], renumber[self.indices[keep]]
        again = np.flatnonzero((indices < 0).any(axis=1))
        if len(again):
            distances[again], indices[again] = tree.query(points[keep[again]], k=indices.shape[1],
                                                          workers=query_threads())
        return _Neighbours(tree, distances, indices)

    def nearest(self, points: np.ndarray, keep: np.ndarray) -> np.ndarray:
        """(n,) position in ``keep`` of the nearest of the tree's points (``points[keep]``) to every point
        (n, 3): a kept point is its own nearest, the others are queried.

        The query first looks no farther than ``_NEAREST_REACH`` spacings of the kept points (the
        k-d tree then prunes sooner: 0.30 s instead of 0.36 s for 950,000 points of a million), and
        asks again without a bound for the few it leaves (strays, holes): the same nearest points
        (where two kept points are exactly as near, either may be the one found).
        """
        nearest = np.empty(len(points), dtype=np.int64)
        nearest[keep] = np.arange(len(keep))
        left_out = np.ones(len(points), dtype=bool)
        left_out[keep] = False
        others = np.flatnonzero(left_out)
        if len(others):
            reach = _NEAREST_REACH * float(np.median(self.distances[:, 1]))
            distance, found = self.tree.query(points[others], distance_upper_bound=reach,
                                              workers=query_threads())
            far = ~np.isfinite(distance)
            if far.any():
                found[far] = self.tree.query(points[others[far]], workers=query_threads())[1]
            nearest[others] = found
        return nearest


@dataclass(frozen=True)
class _SampleGraph:
    """Farthest-point samples with their graph, distances and creases: all that needs no grid."""

    index: np.ndarray  # (s,) into the points
    points: np.ndarray  # (s, 3)
    normals: np.ndarray  # (s, 3)
    graph: csr_array  # (s, s) undirected k-NN graph
    distances: np.ndarray  # (s, s) geodesic-plus-angular
    crease: csr_array  # (s, s) angular distance on concave edges

    @classmethod
    def build(cls, points: np.ndarray, normals: np.ndarray, options: ConvexityOptions,
              near: _Neighbours | None = None) -> _SampleGraph:
        """The samples of the points (n, 3) and normals (n, 3). ``near``, the points' neighbours, on a
        grid carved from viewpoints, whose hidden risers leave steps in the samples' graph
        (:func:`..graph.distance._chord_steps`, each sample's centre the mean of its nearest points,
        ``_STEP_SAMPLES`` samples' worth); None: no steps."""
        index = _farthest_point_samples(points, min(options.n_samples, len(points)))
        sp, sn = points[index], normals[index]
        graph = symmetrize(_knn_graph(sp, _GRAPH_NEIGHBOURS))
        kinks = None if options.min_kink is None else _chord_kinks(graph, index, points, normals,
                                                                 floor=options.min_kink)
        if near is not None and options.min_step is not None:
            k = min(_STEP_NEIGHBOURS, len(points), max(1, round(_STEP_SAMPLES * len(points) / len(index))))
            nearest = near.tree.query(sp, k=k, workers=query_threads())[1].reshape(len(index), k)
            centres = points[nearest].mean(axis=1)
            steps = _chord_steps(graph, sp, sn, centres, floor=options.min_step)
            log.debug("convexity: %d of the samples' %d edges step over a riser the view hid",
                      int(np.count_nonzero(steps.data)) // 2, graph.nnz // 2)
            kinks = steps if kinks is None else kinks.maximum(steps)
        edges = _edge_distances(graph, sp, sn, delta=options.geodesic_weight, kinks=kinks)
        dist = geodesic_distances(symmetrize(edges.weights))
        crease = symmetrize(csr_array(edges.angular.multiply(edges.concave)))
        return cls(index, sp, sn, graph, dist, crease)


@dataclass(frozen=True)
class _Samples(_SampleGraph):
    """The samples' graph with their visibility."""

    visibility: np.ndarray  # (s, s) bool

    @classmethod
    def of(cls, graph: _SampleGraph, grid: OccupancyGrid) -> _Samples:
        """The samples of ``graph`` and which of them see each other through ``grid``."""
        return cls(**vars(graph), visibility=_visibility_matrix(grid, graph.points))


def _pieces_and_merges(samples: _Samples, grid: OccupancyGrid, options: ConvexityOptions, n_parts: int | None,
                       rng: np.random.Generator, occupancy: str,
                       given_normals: bool) -> tuple[np.ndarray, MergeTree, int]:
    """Over-segment the samples and merge the pieces; return pieces, merge tree and the part count.

    The over-segmentation's k-means is run ``n_runs`` times on one spectral embedding and every
    run merged; the run kept is the medoid, the one whose parts (at its own count) are nearest
    to the others' in Rand Index, so that one unlucky k-means start does not decide the parts.
    ``occupancy`` says how the grid was made (``params["occupancy"]``). A plate has one side: no
    crease-free merge (which joins the two sides of a wall) applies, nor the wrinkle rule, which
    reads ``crease_free`` as the crease of a crumpled surface. On a carved scan the merges
    past the automatic count go by score alone (``MergeRule.size_power`` 0: shadows, not parts,
    keep the large pieces of one surface apart there), and for the same reason a crease-free
    merge needs no visible pairs (``crease_free_visibility``) nor a wide boundary
    (``crease_free_width``); with ``given_normals`` a merge
    along a wide boundary skips the thickness test there (``wide_neck``: the radii are the
    depths of shadows; estimated normals smooth the creases that keep such a boundary apart).
    """
    s = len(samples.index)
    n_pieces = min(max(options.n_pieces, (n_parts or 0) + 4), s)
    vectors = spectral_embedding(samples.visibility, samples.distances, n_pieces=n_pieces,
                                 sigma=options.sigma)
    radius = None if options.thickness_ratio is None else grid.inner_radius(samples.points, samples.normals)
    rule = options.merge_rule
    if occupancy == _PLATE:
        rule = replace(rule, crease_free=0.0, crease_free_ratio=None, wrinkle_visibility=None)
    if occupancy.startswith(_CARVED):
        rule = replace(rule, size_power=0.0, crease_free_visibility=None, crease_free_width=None,
                       wide_neck=options.wide_neck if given_normals else None)
    visible = samples.visibility.astype(np.float64)  # once for every run's tables
    runs, parts = [], []
    for seed in rng.integers(2**31 - 1, size=options.n_runs):
        pieces = kmeans_pieces(vectors, samples.graph, seed=int(seed))
        merge = merge_pieces(pieces, visible, samples.graph, samples.crease, rule, radius=radius)
        p = int(pieces.max()) + 1
        parent, _, cluster = tree_from_merges(merge, p, min(merge.n_auto if n_parts is None else n_parts, p))
        runs.append((pieces, merge))
        parts.append(piece_leaves(merge.merges, p, parent, cluster)[pieces])
    pieces, merge = runs[_medoid(parts)]
    p = int(pieces.max()) + 1
    k = merge.n_auto if n_parts is None else n_parts
    if k > p:
        warnings.warn(f"n_parts={k} cannot be reached: the over-segmentation has {p} pieces",
                      PointpartsWarning, stacklevel=4)
        k = p
    return pieces, merge, k


def _medoid(labelings: list[np.ndarray]) -> int:
    """Index of the labelling (each (s,), non-negative integers) that disagrees least with the others.

    Disagreement is the number of ordered pairs of distinct samples together in one labelling
    and apart in the other (s(s - 1) times the Rand Index error), from the part sizes of the
    two and of their overlap: a few bincounts, where the library's metric builds a sparse
    table per pair.
    """
    same = [float((np.bincount(a).astype(np.float64) ** 2).sum()) for a in labelings]
    spread = np.zeros(len(labelings))
    for i, a in enumerate(labelings):
        for j in range(i + 1, len(labelings)):
            b = labelings[j]
            both = np.bincount(a * (int(b.max()) + 1) + b).astype(np.float64)
            apart = same[i] + same[j] - 2.0 * float((both**2).sum())
            spread[[i, j]] += apart
    return int(np.argmin(spread))


def _part_tree(merge: MergeTree, p: int, k: int,
               max_depth: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parent, depth and merge-tree cluster of every node of the part tree with ``k`` leaves."""
    parent, depth, cluster = tree_from_merges(merge, p, k)
    if max_depth is not None and depth.max() > max_depth:
        parent, depth, cluster = limit_depth(parent, depth, cluster, max_depth)
    return parent, depth, cluster


def _label_points(points: np.ndarray, normals: np.ndarray, samples: _Samples, pieces: np.ndarray,
                  merge: MergeTree, tree_nodes: tuple[np.ndarray, np.ndarray, np.ndarray], boundary: str,
                  near: _Neighbours, reassign: float | None) -> Decomposition:
    """Every point takes its geodesically nearest sample's part, then boundaries are cut.

    ``near``: the points' neighbours (their graph's and their boundary band's). ``reassign``:
    the margin of :func:`reassign_by_sight`, applied to the samples' parts first (None: not).
    """
    parent, depth, cluster = tree_nodes
    p = int(pieces.max()) + 1
    leaves = np.flatnonzero(~np.isin(np.arange(len(parent)), parent))
    sample_node = piece_leaves(merge.merges, p, parent, cluster)[pieces]
    if reassign is not None and len(leaves) > 1:
        position = np.searchsorted(leaves, sample_node)  # leaves are sorted
        sample_node = leaves[reassign_by_sight(samples.visibility, samples.graph, position, margin=reassign)]

    n, s = len(points), len(samples.index)
    nd, ni = near.distances, near.indices
    k = _GRAPH_NEIGHBOURS
    rows = np.repeat(np.arange(n), k)
    lengths = np.maximum(nd[:, 1:k + 1].ravel(), 1e-12)
    point_graph = symmetrize(csr_array((lengths, (rows, ni[:, 1:k + 1].ravel())), shape=(n, n)))
    _, _, source = dijkstra(point_graph, directed=False, indices=samples.index, min_only=True,
                            return_predecessors=True)
    lost = source < 0
    if lost.any():
        source[lost] = samples.index[cKDTree(samples.points).query(points[lost])[1]]
    sample_of = np.full(n, -1, dtype=np.int64)
    sample_of[samples.index] = np.arange(s)
    patch = sample_of[source]
    point_node = sample_node[patch]
    band = np.zeros(n, dtype=bool)
    if len(leaves) > 1 and boundary == "mincut":
        position = np.searchsorted(leaves, sample_node)
        band, other = _boundary_band(points, samples.points, samples.graph, patch, position)
        point_node, band = _cut_boundaries(points, normals, point_graph, point_node, band, leaves[other],
                                           leaves)

    rep_sample = np.zeros(len(parent), dtype=np.int64)
    weight = np.zeros(len(parent))
    for node, c in enumerate(cluster):
        inside = np.flatnonzero(np.isin(pieces, members(int(c), merge.merges, p)))
        sub = samples.distances[np.ix_(inside, inside)]
        spread = np.where(np.isfinite(sub), sub, 1e9).sum(axis=1)
        rep_sample[node] = inside[int(np.argmin(spread))]
        weight[node] = merge.convexity[c]
    tree = PartTree(parent=parent, depth=depth, size=subtree_sizes(parent, point_node),
                    representative=samples.index[rep_sample], weight=weight, point_node=point_node)
    log.debug("convexity: %d samples, %d pieces, %d parts (automatic %d)", s, p, len(leaves), merge.n_auto)
    first = _membership(tree, samples.distances, rep_sample, sample_node)
    membership = None if first is None else first[patch]
    return Decomposition(labels=relabel_sequential(point_node), tree=tree, membership=membership,
                         boundary_mask=band, base_indices=samples.index, patch=patch, normals=normals)


def _membership(tree: PartTree, dist: np.ndarray, rep_sample: np.ndarray,
                sample_node: np.ndarray) -> np.ndarray | None:
    """(s, k) membership of every sample in the k children of the first split, as the paper defines it.

    P(i in c) is proportional to 1 / d(i, rep_c); a sample that reaches no representative
    belongs wholly to its own child. None when the tree is a single part.
    """
    first = tree.children(0)
    if not len(first):
        return None
    to_rep = dist[:, rep_sample[first]].astype(np.float64)
    closeness = np.where(np.isfinite(to_rep), 1.0 / np.maximum(to_rep, 1e-12), 0.0)
    total = closeness.sum(axis=1, keepdims=True)
    top = np.arange(tree.n_nodes)
    while (tree.depth[top] > 1).any():
        top = np.where(tree.depth[top] > 1, tree.parent[top], top)
    own = (top[sample_node][:, None] == first[None, :]).astype(np.float64)
    return np.where(total > 0, closeness / np.maximum(total, 1e-300), own)


def _boundary_band(points: np.ndarray, sample_points: np.ndarray, graph: csr_array, patch: np.ndarray,
                   sample_part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points (n, 3) near a boundary between parts, and the part across it.

    A point is on the band when a sample of another part, at most two steps from its own sample
    in the samples' ``graph`` (s, s, its edges' lengths), is less than ``_BAND_WIDTH`` sample
    spacings (the graph's median edge) farther from the point than its own sample
    (``sample_points`` (s, 3), ``patch`` (n,) each point's); the part across (``sample_part``
    (s,)) is that of the nearest such sample.
    Returns (n,) bool and (n,) int64 (a point's own part off the band).
    """
    s = len(sample_part)
    spacing = float(np.median(graph.data))
    step = csr_array((np.ones(graph.nnz), graph.indices, graph.indptr), shape=graph.shape)
    reach = csr_array(step @ step + step)  # the samples within two steps
    reach.sort_indices()
    rows = np.repeat(np.arange(s), np.diff(reach.indptr))
    across = sample_part[reach.indices] != sample_part[rows]
    r, c = rows[across], reach.indices[across]  # sorted by row
    count = np.bincount(r, minlength=s)
    neighbours = np.full((s, int(count.max(initial=0))), -1, dtype=np.int64)
    neighbours[r, np.arange(len(r)) - (np.cumsum(count) - count)[r]] = c
    other = sample_part[patch]
    candidates = np.flatnonzero(count[patch] > 0)
    band = np.zeros(len(points), dtype=bool)
    if not len(candidates):  # no part meets another in the graph (pieces apart)
        return band, other
    near = neighbours[patch[candidates]]  # (m, most such samples): samples of another part, or -1
    to_near = np.linalg.norm(points[candidates, None, :] - sample_points[np.maximum(near, 0)], axis=2)
    to_near[near < 0] = np.inf
    nearest = to_near.argmin(axis=1)
    gap = to_near[np.arange(len(candidates)), nearest] - np.linalg.norm(
        points[candidates] - sample_points[patch[candidates]], axis=1)
    on = gap < _BAND_WIDTH * spacing
    band[candidates[on]] = True
    other[candidates[on]] = sample_part[near[on, nearest[on]]]
    return band, other


def _cut_boundaries(points: np.ndarray, normals: np.ndarray, graph: csr_array, node: np.ndarray,
                    band: np.ndarray, across: np.ndarray,
                    leaves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Min-cut boundaries: the points of the ``band`` (n,) bool are cut between their part ``node``
    (n,) and the part ``across`` (n,) (both nodes of ``leaves``), on the points' ``graph`` (n, n)."""
    index = np.full(int(leaves.max()) + 1, -1, dtype=np.int64)
    index[leaves] = np.arange(len(leaves))
    label = index[node]
    membership = np.zeros((len(points), len(leaves)))
    membership[np.arange(len(points)), label] = 1.0
    rows = np.flatnonzero(band)
    membership[rows, label[rows]] = 0.5
    membership[rows, index[across[rows]]] = 0.5
    # The band's min cut reads the angular distance of the edges near the band and its mean over all.
    best, second, fuzzy = fuzzy_band(membership)
    # The graph is symmetric and so is the angular distance: its mean over the edges i < j is the mean.
    coo = graph.tocoo()
    upper = coo.row < coo.col
    i, j = coo.row[upper], coo.col[upper]
    angular, _ = _angular_distances(points, normals, i, j)
    mean_angular = float(angular.mean()) if angular.size else 0.0
    hard = _cut_band(i, j, angular, best, second, fuzzy, mean_angular)
    # A part that lies almost wholly in the band can be cut down to a few points: keep its own.
    before = np.bincount(label, minlength=len(leaves))
    shrunk = np.bincount(hard, minlength=len(leaves)) < 0.5 * before
    if shrunk.any():
        restore = shrunk[label]
        hard[restore] = label[restore]
    return leaves[hard], band
