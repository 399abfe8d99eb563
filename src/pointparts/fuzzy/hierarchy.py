"""Hierarchical splitting of the base set driven by a priority queue (docs/ALGORITHM.md §5-§8)."""

from __future__ import annotations

import heapq
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_array

from .._validation import BOUNDARIES, check_option
from ..errors import PointpartsWarning
from ..graph.boundary import refine_boundaries
from ..graph.neighborhood import connected_parts
from .clustering import choose_representatives, fuzzy_partition

__all__ = ["BaseHierarchy", "SplitOptions", "build_hierarchy"]


@dataclass(frozen=True)
class SplitOptions:
    """Options of the hierarchical splitting (defaults in docs/ALGORITHM.md §10 and the README).

    Attributes
    ----------
    n_parts : int or None
        Exact number of final parts; None chooses it with the stopping rules.
    max_depth : int or None
        Deepest level; None means 8 with automatic parts (chosen on psb-dev; docs/ALGORITHM.md suggests
        4) and no limit with ``n_parts``.
    mode : {"kway", "binary"}
        k-way splits with automatic k (G(k)), or the paper's binary splits.
    max_k : int
        K_max for G(k).
    max_parts : int
        N_max, cap on the number of parts with automatic stopping.
    priority : {"sized", "paper"}
        Queue weight: "paper" is eq. (5), the mean distance from a part's representative to its
        points; "sized" multiplies it by the part's share of the object, so large parts are
        split before their small extremities.
    boundary : {"mincut", "argmax"}
        Labelling of the fuzzy band.
    band : float
        τ_f, width of the fuzzy band.
    medoid_power : float
        Exponent of the memberships in the representative update.
    average_refine : bool
        Katz & Tal's average-distance stabiliser.
    tau_rep, tau_ang, tau_avg : float
        Stopping thresholds: representatives closer than ``tau_rep · max(A)``; no concave
        crease, i.e. too few concave edges whose normals differ by more than ``tau_ang``
        radians (see ``min_crease_edges`` and ``crease_fraction``); mean distance in the part
        below ``tau_avg`` times that of the whole object.
    tau_cut : float
        With automatic stopping, two neighbouring children whose common boundary has a mean
        concave angular distance below ``tau_cut`` times the graph's mean angular distance are
        merged back: the cut did not follow a concave crease. 0.25 was chosen on psb-dev
        (mean Rand Index error with automatic part counts 0.268, against 0.343 with 2.0).
    min_crease_edges, crease_fraction : int, float
        A part has a concave crease when at least ``max(min_crease_edges, crease_fraction ·
        its edge count)`` of its edges are concave and sharper than ``tau_ang``.
    min_split_size : int
        Parts with fewer base points are never split.
    """

    n_parts: int | None = None
    max_depth: int | None = None
    mode: str = "kway"
    max_k: int = 20
    max_parts: int = 20
    priority: str = "sized"
    boundary: str = "mincut"
    band: float = 0.1
    medoid_power: float = 2.0
    average_refine: bool = True
    tau_rep: float = 0.1
    tau_ang: float = 0.3
    tau_avg: float = 0.2
    tau_cut: float = 0.25
    min_crease_edges: int = 4
    crease_fraction: float = 0.002
    min_split_size: int = 10


@dataclass(frozen=True)
class BaseHierarchy:
    """Part hierarchy over the base points.

    Attributes
    ----------
    parent, depth : (n_nodes,) int64
    representative : (n_nodes,) int64
        Base point representing every node.
    weight : (n_nodes,) float64
        Priority weight of every node.
    base_node : (m,) int64
        Leaf of every base point.
    membership : (m, k1) float64 or None
        Memberships of the first fuzzy split (zero rows outside the split part).
    fuzzy : (m,) bool
        Base points that were in some split's fuzzy band.
    """

    parent: np.ndarray
    depth: np.ndarray
    representative: np.ndarray
    weight: np.ndarray
    base_node: np.ndarray
    membership: np.ndarray | None
    fuzzy: np.ndarray


class _Builder:
    """Mutable state of one hierarchy construction."""

    def __init__(self, distances: np.ndarray, graph: csr_array, angular: csr_array, concave: csr_array,
                 mean_angular: float, normals: np.ndarray, opts: SplitOptions) -> None:
        self.A = distances
        self.graph = csr_array(graph)
        self.angular = csr_array(angular)
        self.mean_angular = mean_angular
        self.opts = opts
        m = len(distances)
        finite = np.isfinite(distances)
        self.max_dist = float(distances[finite].max()) if finite.any() else 0.0
        self.mean_dist = float(distances[finite].mean()) if finite.any() else 0.0
        coo = self.graph.tocoo()
        upper = coo.row < coo.col
        self.ei, self.ej = coo.row[upper], coo.col[upper]
        cos = np.clip(np.einsum("ij,ij->i", normals[self.ei], normals[self.ej]), -1.0, 1.0)
        is_concave = np.asarray(csr_array(concave)[self.ei, self.ej]).ravel() != 0
        self.concave_ang = np.where(is_concave, np.asarray(self.angular[self.ei, self.ej]).ravel(), 0.0)
        self.crease = is_concave & (np.arccos(cos) > opts.tau_ang)
        self.parent: list[int] = [-1]
        self.depth: list[int] = [0]
        self.rep: list[int] = [self._medoid(np.arange(m))]
        self.weight: list[float] = [self._spread(self.rep[0], np.arange(m))]
        self.members: list[np.ndarray] = [np.arange(m)]
        self.base_node = np.zeros(m, dtype=np.int64)
        self.membership: np.ndarray | None = None
        self.fuzzy = np.zeros(m, dtype=bool)
        self.n_leaves = 1

    def _medoid(self, members: np.ndarray) -> int:
        block = self.A[np.ix_(members, members)]
        return int(members[np.argmin(block.sum(axis=1, dtype=np.float64))])

    def _spread(self, rep: int, members: np.ndarray) -> float:
        return float(np.mean(self.A[rep, members], dtype=np.float64))

    def priority(self, node: int) -> float:
        w = self.weight[node]
        if self.opts.priority == "sized":
            w *= len(self.members[node]) / len(self.A)
        return w

    def add_child(self, parent: int, members: np.ndarray) -> int:
        node = len(self.parent)
        rep = self._medoid(members)
        self.parent.append(parent)
        self.depth.append(self.depth[parent] + 1)
        self.rep.append(rep)
        self.weight.append(self._spread(rep, members))
        self.members.append(members)
        self.base_node[members] = node
        return node

    def splittable(self, node: int, max_depth: float) -> bool:
        return self.depth[node] < max_depth and len(self.members[node]) >= self.opts.min_split_size

    def too_simple(self, members: np.ndarray, block: np.ndarray) -> bool:
        """Stopping rules (ii) and (iii): no concave crease, or small compared with the object.

        ``block`` is the distance matrix among ``members``.
        """
        inside = np.zeros(len(self.A), dtype=bool)
        inside[members] = True
        edges = inside[self.ei] & inside[self.ej]
        n_crease = int(np.count_nonzero(self.crease[edges]))
        if n_crease < max(self.opts.min_crease_edges, self.opts.crease_fraction * np.count_nonzero(edges)):
            return True
        return float(block.mean(dtype=np.float64)) < self.opts.tau_avg * self.mean_dist

    def merge_uncreased(self, members: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """Merge neighbouring children whose common boundary is not a concave crease.

        The quality of the boundary between two children is the mean concave angular
        distance (convex edges count 0) over the edges joining them, relative to the mean
        angular distance of the whole graph. While the weakest boundary scores below
        ``tau_cut``, its two children are merged.
        """
        labels = labels.copy()
        full = np.full(len(self.A), -1)
        full[members] = labels
        li, lj = full[self.ei], full[self.ej]
        cross = (li >= 0) & (lj >= 0) & (li != lj)
        lo = np.minimum(li[cross], lj[cross])
        hi = np.maximum(li[cross], lj[cross])
        ang = self.concave_ang[cross]
        scale = self.mean_angular if self.mean_angular > 0 else 1.0
        while lo.size:
            pairs, inverse = np.unique(np.stack([lo, hi], axis=1), axis=0, return_inverse=True)
            inverse = inverse.ravel()
            score = np.bincount(inverse, weights=ang) / np.bincount(inverse) / scale
            weakest = int(np.argmin(score))
            if score[weakest] >= self.opts.tau_cut:
                break
            keep, gone = pairs[weakest]
            labels[labels == gone] = keep
            lo[lo == gone] = keep
            hi[hi == gone] = keep
            lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
            stay = lo != hi
            lo, hi, ang = lo[stay], hi[stay], ang[stay]
        return labels

    def split(self, node: int, limit: int, automatic: bool) -> list[int]:
        """Split ``node``; return its children (empty when it stays whole)."""
        opts = self.opts
        members = self.members[node]
        block = self.A[np.ix_(members, members)]
        if automatic and self.too_simple(members, block):
            return []
        reps, _ = choose_representatives(block, mode=opts.mode, max_k=opts.max_k, limit=limit)
        if automatic and float(block[np.ix_(reps, reps)].max()) < opts.tau_rep * self.max_dist:
            return []
        fp = fuzzy_partition(block, reps, medoid_power=opts.medoid_power, average_refine=opts.average_refine)
        if fp.n_clusters < 2:
            return []
        sub = np.ix_(members, members)
        labels, fuzzy = refine_boundaries(self.graph[sub], self.angular[sub], fp.membership,
                                          mean_angular=self.mean_angular, band=opts.band,
                                          method=opts.boundary)
        if len(np.unique(labels)) < 2:
            labels = fp.membership.argmax(axis=1)  # the cut swallowed a cluster: keep the clustering's
        if automatic:
            labels = self.merge_uncreased(members, labels)
        groups = [members[labels == c] for c in range(fp.n_clusters)]
        groups = [g for g in groups if len(g)]
        if len(groups) < 2:
            return []
        if self.membership is None:
            self.membership = np.zeros((len(self.A), fp.n_clusters))
            self.membership[members] = fp.membership
        self.fuzzy[members[fuzzy]] = True
        self.n_leaves += len(groups) - 1
        return [self.add_child(node, g) for g in groups]

    def result(self) -> BaseHierarchy:
        return BaseHierarchy(
            parent=np.array(self.parent, dtype=np.int64),
            depth=np.array(self.depth, dtype=np.int64),
            representative=np.array(self.rep, dtype=np.int64),
            weight=np.array(self.weight, dtype=np.float64),
            base_node=self.base_node,
            membership=self.membership,
            fuzzy=self.fuzzy,
        )


def build_hierarchy(distances: np.ndarray, graph: csr_array, angular: csr_array, concave: csr_array,
                    normals: np.ndarray, *, mean_angular: float,
                    options: SplitOptions | None = None) -> BaseHierarchy:
    """Split the base set into a hierarchy of parts, most concave part first.

    A part's priority is its weight (see ``SplitOptions.priority``); the part of highest
    priority is popped from a max-heap and split into k children (k from G(k), or 2 in
    binary mode) by fuzzy clustering on ``distances`` and boundary refinement; the children
    are pushed back. Each connected piece of ``graph`` is its own part of the first level.
    Splitting stops when the heap is empty, when ``n_parts`` (or ``max_parts``) parts exist,
    or at ``max_depth``; with automatic stopping, parts without creases or too small
    compared with the object are left whole (Katz & Tal's conditions).

    Parameters
    ----------
    distances : (m, m) float
        Symmetric shortest-path distances A (inf between pieces).
    graph : (m, m) csr_array
        Undirected neighbourhood graph G_sym.
    angular : (m, m) csr_array
        Angular distances on the edges of ``graph``.
    concave : (m, m) csr_array
        Non-zero on the concave edges of ``graph``.
    normals : (m, 3) float64
        Unit normals of the base points.
    mean_angular : float
        Mean angular distance over all edges.
    options : SplitOptions, optional

    Returns
    -------
    BaseHierarchy

    Warns
    -----
    PointpartsWarning
        If ``n_parts`` cannot be reached (fewer splittable points, or more pieces than parts).

    Examples
    --------
    >>> x = np.array([0.0, 0.1, 0.2, 0.3, 5.0, 5.1, 5.2, 5.3])
    >>> a = np.abs(x[:, None] - x[None, :])
    >>> g = csr_array(np.eye(8, k=1) + np.eye(8, k=-1))
    >>> h = build_hierarchy(a, g, g * 0, g * 0, np.tile([0.0, 0, 1], (8, 1)), mean_angular=0.0,
    ...                     options=SplitOptions(n_parts=2, min_split_size=2))
    >>> h.base_node.tolist()
    [1, 1, 1, 1, 2, 2, 2, 2]
    """
    opts = options or SplitOptions()
    check_option(opts.mode, ("kway", "binary"), name="mode")
    check_option(opts.priority, ("sized", "paper"), name="priority")
    check_option(opts.boundary, BOUNDARIES, name="boundary")
    automatic = opts.n_parts is None
    if opts.max_depth is not None:
        max_depth: float = opts.max_depth
    else:
        max_depth = 8 if automatic else np.inf
    target = opts.max_parts if automatic else opts.n_parts
    b = _Builder(distances, graph, angular, concave, mean_angular, normals, opts)

    heap: list[tuple[float, int]] = []

    def push(node: int) -> None:
        if b.splittable(node, max_depth):
            heapq.heappush(heap, (-b.priority(node), node))

    n_pieces, piece = connected_parts(graph)
    if n_pieces > 1 and max_depth >= 1:
        if not automatic and n_pieces > opts.n_parts:
            msg = f"the neighbourhood graph has {n_pieces} separate pieces, more than n_parts={opts.n_parts}"
            warnings.warn(msg, PointpartsWarning, stacklevel=3)
        for c in range(n_pieces):
            push(b.add_child(0, np.flatnonzero(piece == c)))
        b.n_leaves = n_pieces
    else:
        push(0)
    while heap and b.n_leaves < target:
        _, node = heapq.heappop(heap)
        limit = target - b.n_leaves + 1
        for child in b.split(node, limit, automatic):
            push(child)
    if not automatic and b.n_leaves < target:
        msg = f"found only {b.n_leaves} parts where n_parts={target} were asked for"
        warnings.warn(msg, PointpartsWarning, stacklevel=3)
    return b.result()
