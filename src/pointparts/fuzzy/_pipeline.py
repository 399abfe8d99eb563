"""The fuzzy method's options and its pipeline: simplify, graph, distances, shortest paths, hierarchy."""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import asdict
from typing import Any

import numpy as np

from .._validation import (
    MIN_POINTS,
    check_colors,
    check_normals,
    check_points,
    check_run,
    one_blas_thread,
    unit_frame,
)
from ..graph.distance import _edge_distances
from ..graph.geodesic import geodesic_distances
from ..graph.neighborhood import _delaunay_graph, _knn_graph, symmetrize
from ..normals import estimate_normals, surface_variation
from ..result import Decomposition, PartTree, relabel_sequential, subtree_sizes
from ._options import FuzzyOptions
from .hierarchy import SplitOptions, build_hierarchy
from .simplify import _simplify

__all__ = ["FuzzyOptions", "fuzzy_decomposition"]


def fuzzy_decomposition(
    points: Any,
    normals: Any = None,
    options: FuzzyOptions | None = None,
    *,
    colors: Any = None,
    n_parts: int | None = None,
    max_depth: int | None = None,
    boundary: str = "mincut",
    random_state: int | np.random.Generator | None = 0,
    n_jobs: int | None = -1,
    **changes: Any,
) -> Decomposition:
    """Decompose a cloud by hierarchical fuzzy clustering and cuts (Laga et al. 2005).

    Normals (given, or estimated) → simplification to a base set with its patch map →
    neighbourhood graph → edge distances (geodesic + angular, concave pairs penalised) →
    all-pairs shortest paths → hierarchical fuzzy clustering with a priority queue and min-cut
    boundaries → every input point takes its patch's label.

    Parameters
    ----------
    points : (n, 3) array-like
    normals : (n, 3) array-like, optional
        Outward normals; estimated by PCA and oriented when omitted.
    options : FuzzyOptions, optional
        The method's options; ``FuzzyOptions()`` by default.
    colors : (n, 3) array-like, optional
        Colours (0..1, or 0..255 integers), read when ``color_weight > 0``.
    n_parts : int, optional
        Exact number of final parts; by default chosen by the stopping rules.
    max_depth : int, optional
        Deepest hierarchy level; default 8 with automatic parts, unlimited with ``n_parts``.
    boundary : {"mincut", "argmax"}, default="mincut"
        Labelling of the fuzzy band between parts.
    random_state : int, Generator or None, default=0
        Seed (the method has no random step; recorded in ``params``).
    n_jobs : int or None, default=-1
        Processes for the all-pairs shortest paths (see ``geodesic_distances``).
    **changes
        Options to change, by name (``delta=0.1``), applied to ``options``.

    Returns
    -------
    Decomposition

    References
    ----------
    .. [1] H. Laga, H. Takahashi, S. Saito, M. Nakajima, "A multiscale decomposition of
       point-sampled 3D objects", IPSJ SIG Technical Report 2005-CG-119, 2005.
    .. [2] S. Katz and A. Tal, "Hierarchical mesh decomposition using fuzzy clustering and
       cuts", ACM Transactions on Graphics 22(3), 2003.

    Examples
    --------
    >>> from pointparts.datasets import dumbbell
    >>> shape = dumbbell(2000, random_state=0)
    >>> fuzzy_decomposition(shape.points, shape.normals, n_jobs=1).n_parts
    3
    """
    points = check_points(points, min_points=MIN_POINTS)
    if normals is not None:
        normals = check_normals(normals, len(points))
    options = (options or FuzzyOptions()).replace(**changes)
    n_parts, max_depth, boundary, rng = check_run(n_parts, max_depth, boundary, random_state)
    local, _, _ = unit_frame(points)
    if normals is None:
        normals = estimate_normals(local)
    colors = None if colors is None else check_colors(colors, len(points))
    return run(local, normals, options, n_parts=n_parts, max_depth=max_depth, boundary=boundary, rng=rng,
               n_jobs=n_jobs, colors=colors)


@one_blas_thread
def run(points: np.ndarray, normals: np.ndarray, options: FuzzyOptions, *, n_parts: int | None,
        max_depth: int | None, boundary: str, rng: np.random.Generator, n_jobs: int | None = -1,
        colors: np.ndarray | None = None, stage: Callable[[str], Any] | None = None,
        viewpoint: np.ndarray | None = None) -> Decomposition:
    """The method on valid input in the unit frame (the registry's entry; see :class:`pointparts.Method`).

    ``viewpoint`` is not read: the fuzzy method needs no inside. BLAS runs on one thread
    (:func:`.._validation.one_blas_thread`).
    """
    stage = stage or (lambda name: nullcontext())
    with stage("simplifying"):
        base = _simplify(points, options.base_size)
    bp, bn = points[base.indices], normals[base.indices]
    with stage("neighbourhood graph"):
        if options.graph == "delaunay":
            nbr = _delaunay_graph(bp, bn, options.n_neighbors)
        else:
            nbr = _knn_graph(bp, options.n_neighbors)
    with stage("edge distances"):
        variation = surface_variation(points)[base.indices] if options.variation_weight > 0 else None
        base_colors = None if colors is None or options.color_weight == 0 else colors[base.indices]
        edges = _edge_distances(nbr, bp, bn, delta=options.delta, eta_convex=options.eta_convex,
                                eta_concave=options.eta_concave, concavity=options.concavity,
                                variation=variation, variation_weight=options.variation_weight,
                                colors=base_colors,
                                color_weight=0.0 if base_colors is None else options.color_weight)
    with stage("shortest paths"):
        dist = geodesic_distances(edges.weights, n_jobs=n_jobs)
    with stage("hierarchical clustering"):
        split = SplitOptions(n_parts=n_parts, max_depth=max_depth, mode=options.mode,
                             max_parts=options.max_parts, priority=options.priority, boundary=boundary,
                             medoid_power=options.medoid_power, average_refine=options.average_refine)
        hier = build_hierarchy(dist, symmetrize(nbr), symmetrize(edges.angular), symmetrize(edges.concave),
                               bn, mean_angular=edges.mean_angular, options=split)
    point_node = hier.base_node[base.patch]
    tree = PartTree(parent=hier.parent, depth=hier.depth, size=subtree_sizes(hier.parent, point_node),
                    representative=base.indices[hier.representative], weight=hier.weight,
                    point_node=point_node)
    membership = None if hier.membership is None else hier.membership[base.patch]
    params = {**asdict(options), "n_parts": n_parts, "max_depth": max_depth, "boundary": boundary}
    return Decomposition(labels=relabel_sequential(point_node), tree=tree, membership=membership,
                         boundary_mask=hier.fuzzy[base.patch], base_indices=base.indices, patch=base.patch,
                         normals=normals, params=params)
