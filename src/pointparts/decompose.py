"""The whole pipeline: ``decompose()`` and the estimator ``PartDecomposer``."""

from __future__ import annotations

import inspect
import logging
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np

from ._validation import (
    check_float,
    check_int,
    check_normals,
    check_option,
    check_points,
    check_random_state,
)
from .convexity import convexity_decomposition
from .distance import edge_distances
from .errors import InvalidInputError, NotFittedError, PointpartsWarning
from .geodesic import geodesic_distances
from .hierarchy import SplitOptions, build_hierarchy
from .neighborhood import delaunay_graph, knn_graph, symmetrize
from .normals import estimate_normals
from .normals import smooth_normals as _smooth_normals
from .result import Decomposition, PartTree, relabel_sequential
from .simplify import simplify

__all__ = ["MIN_POINTS", "PartDecomposer", "decompose"]

log = logging.getLogger(__name__)

MIN_POINTS = 10
"""Fewest points the method works with."""


@contextmanager
def _stages(enabled: bool) -> Iterator[Callable[[str], Any]]:
    """Yield ``stage(name)``, a context manager that logs (and shows, if enabled) a stage's time."""
    progress = None
    if enabled:
        from rich.console import Console
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                            console=Console(stderr=True), transient=True)
        progress.start()

    @contextmanager
    def stage(name: str) -> Iterator[None]:
        task = progress.add_task(name, total=None) if progress is not None else None
        start = time.perf_counter()
        yield
        log.debug("%s: %.3f s", name, time.perf_counter() - start)
        if progress is not None:
            progress.remove_task(task)

    try:
        yield stage
    finally:
        if progress is not None:
            progress.stop()


def decompose(
    points: Any,
    normals: Any = None,
    *,
    n_parts: int | None = None,
    max_depth: int | None = None,
    mode: str = "kway",
    graph: str = "delaunay",
    n_neighbors: int = 22,
    base_size: int = 3000,
    delta: float = 0.02,
    eta_convex: float = 0.1,
    eta_concave: float = 1.0,
    boundary: str = "mincut",
    concavity: str = "either",
    priority: str = "sized",
    medoid_power: float = 2.0,
    average_refine: bool = True,
    max_parts: int = 20,
    smooth_normals: bool = False,
    random_state: int | np.random.Generator | None = 0,
    n_jobs: int | None = -1,
    progress: bool = False,
    method: str = "convexity",
    convexity_options: dict[str, Any] | None = None,
) -> Decomposition:
    """Decompose a point-sampled object into a hierarchy of parts.

    Normals (given, or estimated by PCA and oriented outward) → simplification to a base set
    with its patch map → neighbourhood graph → edge distances (geodesic + angular, concave
    pairs penalised) → all-pairs shortest paths → hierarchical fuzzy clustering with a
    priority queue and min-cut boundaries → every input point takes its patch's label.

    Parameters
    ----------
    points : (n, 3) array-like
        Point positions (any float dtype); n >= 10.
    normals : (n, 3) array-like, optional
        Outward normals; estimated from the points when omitted.
    n_parts : int, optional
        Exact number of final parts; by default chosen automatically.
    max_depth : int, optional
        Deepest hierarchy level; default 8 with automatic parts, unlimited with ``n_parts``.
    mode : {"kway", "binary"}, default="kway"
        k-way splits with k chosen from G(k) at every split, or the paper's binary splits.
    graph : {"delaunay", "knn"}, default="delaunay"
        Local 2D Delaunay one-rings or k nearest neighbours on the base set.
    n_neighbors : int, default=22
        K of either graph.
    base_size : int, default=3000
        Size of the simplified base set.
    delta : float, default=0.02
        Weight of the geodesic term in the edge distance.
    eta_convex, eta_concave : float, default=0.1, 1.0
        Angular scale for convex and concave pairs.
    boundary : {"mincut", "argmax"}, default="mincut"
        Labelling of the fuzzy band between parts.
    concavity : {"either", "sum"}, default="either"
        Concavity test of a pair: concave when either point lies above the other's tangent
        plane, or the specification's symmetric sum of the two tests (see ``is_concave``).
    priority : {"sized", "paper"}, default="sized"
        Priority of a part: the paper's eq. (5), or eq. (5) times the part's share of points.
    medoid_power : float, default=2.0
        Exponent of the memberships in the representative update (1: Katz & Tal).
    average_refine : bool, default=True
        Katz & Tal's average-distance stabiliser of the memberships.
    max_parts : int, default=20
        Cap on the number of parts when it is chosen automatically.
    smooth_normals : bool, default=False
        With given normals, use the PCA normals of the cloud instead, signed like the given
        ones (see ``normals.smooth_normals``).
    random_state : int, Generator or None, default=0
        Seed. The method has no random step today; the seed is kept for reproducibility of
        future randomised stages and recorded in ``params``.
    n_jobs : int or None, default=-1
        Processes for the all-pairs shortest paths, the costliest stage (-1: one per core;
        Linux only, see ``geodesic_distances``). Results do not depend on it.
    progress : bool, default=False
        Show progress of the stages on stderr.
    method : {"convexity", "fuzzy"}, default="convexity"
        Parts by weak convexity (the default since it scores better on the Princeton
        benchmark, see docs/CONVEXITY.md), or the paper's hierarchical fuzzy clustering. The
        convexity method finds parts by weak convexity (lines of sight
        through the inside, joined with the concave-crease cue; see
        :func:`pointparts.convexity.convexity_decomposition`), which uses only ``n_parts``,
        ``max_depth``, ``boundary``, ``smooth_normals`` and ``random_state`` of the options
        above. A cloud that does not enclose a volume falls back to "fuzzy" with a warning.
    convexity_options : dict, optional
        Further keywords of :func:`pointparts.convexity.convexity_decomposition` (``tau``,
        ``kappa``, ``smooth``, ``thickness``, ``smooth_thickness``, ``measure``, ``n_samples``,
        ``resolution``, ``n_pieces``, ``sigma``, ``delta``, ``max_points``), e.g.
        ``{"thickness": None, "tau": 0.8}`` for the method without its thickness cue.

    Returns
    -------
    Decomposition

    Raises
    ------
    InvalidInputError
        On malformed points, normals or options.

    Warns
    -----
    PointpartsWarning
        When ``n_parts`` cannot be reached, or when ``method="convexity"`` falls back to the
        fuzzy method on a cloud that is not closed.

    See Also
    --------
    PartDecomposer : the same as an estimator object.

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
    >>> result = decompose(shape.points, shape.normals)
    >>> result.n_parts, result.labels.shape
    (3, (2000,))
    """
    points = check_points(points, min_points=MIN_POINTS)
    n = len(points)
    if normals is not None:
        normals = check_normals(normals, n)
    params = dict(
        n_parts=check_int(n_parts, name="n_parts", minimum=1, allow_none=True),
        max_depth=check_int(max_depth, name="max_depth", minimum=0, allow_none=True),
        mode=check_option(mode, ("kway", "binary"), name="mode"),
        graph=check_option(graph, ("delaunay", "knn"), name="graph"),
        n_neighbors=check_int(n_neighbors, name="n_neighbors", minimum=3),
        base_size=check_int(base_size, name="base_size", minimum=MIN_POINTS),
        delta=check_float(delta, name="delta", low=0.0, high=1.0),
        eta_convex=check_float(eta_convex, name="eta_convex", low=0.0),
        eta_concave=check_float(eta_concave, name="eta_concave", low=0.0),
        boundary=check_option(boundary, ("mincut", "argmax"), name="boundary"),
        concavity=check_option(concavity, ("either", "sum"), name="concavity"),
        priority=check_option(priority, ("sized", "paper"), name="priority"),
        medoid_power=check_float(medoid_power, name="medoid_power", low=0.0),
        average_refine=bool(average_refine),
        max_parts=check_int(max_parts, name="max_parts", minimum=1),
        random_state=random_state if isinstance(random_state, (int, type(None))) else "Generator",
        normals_given=normals is not None,
        smooth_normals=bool(smooth_normals),
        method=check_option(method, ("fuzzy", "convexity"), name="method"),
        convexity_options=_check_convexity_options(convexity_options),
    )
    check_random_state(random_state)
    if check_int(n_jobs, name="n_jobs", allow_none=True) == 0:
        msg = "n_jobs must be a positive number of processes, -1 (all cores) or None, got 0"
        raise InvalidInputError(msg)
    # Work in a centred, unit-sized frame: results do not depend on position or scale.
    centre = points.mean(axis=0)
    scale = float(np.linalg.norm(points - centre, axis=1).max()) or 1.0
    local = (points - centre) / scale

    with _stages(progress) as stage:
        if normals is None:
            with stage("estimating normals"):
                normals = estimate_normals(local)
        elif params["smooth_normals"]:
            with stage("smoothing normals"):
                normals = _smooth_normals(local, normals)
        if params["method"] == "convexity":
            with stage("parts by convexity"):
                convex = convexity_decomposition(local, normals, n_parts=params["n_parts"],
                                                 max_depth=params["max_depth"], boundary=params["boundary"],
                                                 random_state=random_state, **params["convexity_options"])
            if convex is not None:
                return replace(convex, params={**params, **convex.params, "method": "convexity"})
            msg = ("method='convexity': the cloud does not enclose a volume (not closed, or normals "
                   "not oriented), so convexity is undefined; using method='fuzzy'")
            warnings.warn(msg, PointpartsWarning, stacklevel=2)
            params["method"] = "fuzzy"
        with stage("simplifying"):
            base = simplify(local, n_base=params["base_size"])
        bp, bn = local[base.indices], normals[base.indices]
        with stage("neighbourhood graph"):
            if params["graph"] == "delaunay":
                nbr = delaunay_graph(bp, bn, n_neighbors=params["n_neighbors"])
            else:
                nbr = knn_graph(bp, n_neighbors=params["n_neighbors"])
        with stage("edge distances"):
            edges = edge_distances(nbr, bp, bn, delta=params["delta"], eta_convex=params["eta_convex"],
                                   eta_concave=params["eta_concave"], concavity=params["concavity"])
        with stage("shortest paths"):
            dist = geodesic_distances(edges.weights, n_jobs=n_jobs)
        with stage("hierarchical clustering"):
            options = SplitOptions(
                n_parts=params["n_parts"], max_depth=params["max_depth"], mode=params["mode"],
                max_parts=params["max_parts"], priority=params["priority"], boundary=params["boundary"],
                medoid_power=params["medoid_power"], average_refine=params["average_refine"],
            )
            hier = build_hierarchy(dist, symmetrize(nbr), symmetrize(edges.angular),
                                   symmetrize(edges.concave), bn,
                                   mean_angular=edges.mean_angular, options=options)

    point_node = hier.base_node[base.patch]
    tree = PartTree(
        parent=hier.parent,
        depth=hier.depth,
        size=_node_sizes(hier.parent, point_node),
        representative=base.indices[hier.representative],
        weight=hier.weight,
        point_node=point_node,
    )
    membership = None if hier.membership is None else hier.membership[base.patch]
    return Decomposition(
        labels=relabel_sequential(point_node),
        tree=tree,
        membership=membership,
        boundary_mask=hier.fuzzy[base.patch],
        base_indices=base.indices,
        patch=base.patch,
        normals=normals,
        params=params,
    )


def _node_sizes(parent: np.ndarray, point_node: np.ndarray) -> np.ndarray:
    """Input points under every node (leaves counted, then summed up the tree)."""
    size = np.bincount(point_node, minlength=len(parent)).astype(np.int64)
    for node in range(len(parent) - 1, 0, -1):  # children are created after their parents
        size[parent[node]] += size[node]
    return size


def _check_convexity_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Keywords for convexity_decomposition, minus those decompose passes itself."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        msg = f"convexity_options must be a dict, got {type(options).__name__}"
        raise InvalidInputError(msg)
    known = set(inspect.signature(convexity_decomposition).parameters) - _CONVEXITY_OWN
    unknown = sorted(set(options) - known)
    if unknown:
        msg = f"convexity_options: unknown option {unknown[0]!r}; known: {', '.join(sorted(known))}"
        raise InvalidInputError(msg)
    return dict(options)


_CONVEXITY_OWN = {"points", "normals", "n_parts", "max_depth", "boundary", "random_state"}


class PartDecomposer:
    """Estimator interface to :func:`decompose` (the same parameters, stored unchanged).

    Attributes
    ----------
    labels_ : (n,) int64
        Final labels, after :meth:`fit`.
    hierarchy_ : PartTree
    result_ : Decomposition

    Examples
    --------
    >>> from pointparts.datasets import dumbbell
    >>> shape = dumbbell(2000, random_state=0)
    >>> int(PartDecomposer(n_parts=2).fit_predict(shape.points, shape.normals).max())
    1
    """

    def __init__(self, n_parts: int | None = None, *, max_depth: int | None = None, mode: str = "kway",
                 graph: str = "delaunay", n_neighbors: int = 22, base_size: int = 3000, delta: float = 0.02,
                 eta_convex: float = 0.1, eta_concave: float = 1.0, boundary: str = "mincut",
                 concavity: str = "either", priority: str = "sized", medoid_power: float = 2.0,
                 average_refine: bool = True, max_parts: int = 20, random_state: int | None = 0,
                 n_jobs: int | None = -1, method: str = "convexity",
                 convexity_options: dict[str, Any] | None = None) -> None:
        self.n_parts = n_parts
        self.max_depth = max_depth
        self.mode = mode
        self.graph = graph
        self.n_neighbors = n_neighbors
        self.base_size = base_size
        self.delta = delta
        self.eta_convex = eta_convex
        self.eta_concave = eta_concave
        self.boundary = boundary
        self.concavity = concavity
        self.priority = priority
        self.medoid_power = medoid_power
        self.average_refine = average_refine
        self.max_parts = max_parts
        self.random_state = random_state
        self.n_jobs = n_jobs
        self.method = method
        self.convexity_options = convexity_options

    def get_params(self) -> dict[str, Any]:
        """The constructor's parameters."""
        names = [name for name in inspect.signature(type(self).__init__).parameters if name != "self"]
        return {name: getattr(self, name) for name in names}

    def fit(self, points: Any, normals: Any = None) -> PartDecomposer:
        """Decompose ``points`` (n, 3) with optional ``normals`` (n, 3); return self."""
        self.result_ = decompose(points, normals, **self.get_params())
        self.labels_ = self.result_.labels
        self.hierarchy_ = self.result_.tree
        return self

    def fit_predict(self, points: Any, normals: Any = None) -> np.ndarray:
        """Fit and return the labels (n,) int64."""
        return self.fit(points, normals).labels_

    def __getattr__(self, name: str) -> Any:
        if name in ("labels_", "hierarchy_", "result_"):
            msg = f"this PartDecomposer is not fitted yet: call fit() before using {name}"
            raise NotFittedError(msg)
        raise AttributeError(name)
