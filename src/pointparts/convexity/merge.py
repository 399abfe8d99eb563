"""Pieces and their merges: spectral over-segmentation, greedy weakly convex merging, the part tree.

The samples are over-segmented by spectral clustering of the affinity
``visible(i, j) · exp(-d(i, j) / σ)`` (d the paper's geodesic-plus-angular distance), so that
pieces are both convex and bounded by concave creases; adjacent pieces are then merged best
first while :class:`MergeRule` allows it, and on to a single part. The merge order, read
backwards, is the part tree. Last, the samples at the parts' boundaries may move to the part they
see most of (:func:`reassign_by_sight`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.cluster.vq import kmeans2
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import eigsh
from scipy.spatial.distance import cdist

from .._validation import (
    check_float,
    check_int,
    check_option,
    check_random_state,
)
from ..errors import InvalidInputError
from ..result import relabel_sequential

__all__ = ["MergeRule", "MergeTree", "kmeans_pieces", "merge_pieces", "over_segment", "piece_leaves",
           "reassign_by_sight", "spectral_embedding"]

log = logging.getLogger(__name__)

SOLID = 0.99
"""A union in which this fraction of the sample pairs see each other is one convex solid (up to the
grid's resolution): no thickness ratio keeps it apart."""


def over_segment(visibility: np.ndarray, distances: np.ndarray, graph: csr_array, *, n_pieces: int = 24,
                 sigma: float = 0.5, random_state: int | np.random.Generator | None = 0) -> np.ndarray:
    """Pieces of the samples: spectral clustering of visibility times a distance kernel.

    Parameters
    ----------
    visibility : (s, s) bool
        Mutual visibility of the samples.
    distances : (s, s) float
        Geodesic-plus-angular distances between the samples (inf between components).
    graph : (s, s) csr_array
        Undirected neighbourhood graph of the samples; pieces are made connected in it.
    n_pieces : int, default=24
        Number of clusters of the spectral step (a piece split by the graph counts twice).
    sigma : float, default=0.5
        Kernel width, as a fraction of the mean finite distance.
    random_state : int, Generator or None, default=0
        Seed of k-means.

    Returns
    -------
    (s,) int64
        Piece of every sample, 0..p-1, every piece connected in ``graph``.

    Examples
    --------
    >>> # Two groups of samples that see only their own group.
    >>> vis = np.kron(np.eye(2, dtype=bool), np.ones((5, 5), bool))
    >>> dist = np.abs(np.subtract.outer(np.arange(10.0), np.arange(10.0)))
    >>> chain = csr_array((np.ones(9), (np.arange(9), np.arange(1, 10))), shape=(10, 10))
    >>> over_segment(vis, dist, chain + chain.T, n_pieces=2).tolist()
    [0, 0, 0, 0, 0, 1, 1, 1, 1, 1]
    """
    n_pieces = check_int(n_pieces, name="n_pieces", minimum=1)
    sigma = check_float(sigma, name="sigma", low=1e-9)
    rng = check_random_state(random_state)
    vectors = spectral_embedding(visibility, distances, n_pieces=n_pieces, sigma=sigma)
    return kmeans_pieces(vectors, graph, seed=int(rng.integers(2**31 - 1)))


def spectral_embedding(visibility: np.ndarray, distances: np.ndarray, *, n_pieces: int = 24,
                       sigma: float = 0.5) -> np.ndarray:
    """(s, k) unit rows: the leading eigenvectors of the normalised affinity of :func:`over_segment`.

    ``k = min(n_pieces, s)``. Deterministic (a fixed start vector), so several k-means runs
    can share it.
    """
    s = len(visibility)
    k = min(n_pieces, s)
    finite = np.isfinite(distances)
    scale = sigma * float(distances[finite].mean()) if finite.any() else 1.0
    kernel = np.exp(-np.where(finite, distances, 0.0) / max(scale, 1e-12))
    affinity = np.where(visibility & finite, kernel, 0.0)
    affinity = 0.5 * (affinity + affinity.T)
    degree = np.maximum(affinity.sum(axis=1), 1e-12)
    norm = affinity / np.sqrt(np.outer(degree, degree))
    if k + 1 < s // 4:
        _, vectors = eigsh(norm, k=k, which="LA", v0=np.ones(s) / np.sqrt(s), tol=1e-6)
    else:
        vectors = np.linalg.eigh(norm)[1][:, s - k:]
    return vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-12)


def kmeans_pieces(vectors: np.ndarray, graph: csr_array, *, seed: int) -> np.ndarray:
    """(s,) pieces 0..p-1: k-means (k-means++ start, ``seed``) of the (s, k) embedding, split connected."""
    _, labels = kmeans2(vectors, _plus_plus_start(vectors, vectors.shape[1], seed), minit="matrix")
    return _connected_pieces(labels, graph)


def _plus_plus_start(vectors: np.ndarray, k: int, seed: int) -> np.ndarray:
    """(k, d) k-means++ centres of the (s, d) rows: the draws and centres of ``kmeans2(minit="++")``.

    scipy's start recomputes the distances to every centre chosen so far at each step (k² s);
    here each row keeps its squared distance to the nearest centre (k s), computed by the same
    ``cdist``, so the values, the random draws and the centres are exactly scipy's.
    """
    rng = np.random.RandomState(seed)  # what kmeans2 makes of an integer seed
    chosen = [rng.randint(len(vectors))]
    nearest = cdist(vectors[chosen], vectors, metric="sqeuclidean")[0]
    for _ in range(1, k):
        chosen.append(int(np.searchsorted((nearest / nearest.sum()).cumsum(), rng.uniform())))
        np.minimum(nearest, cdist(vectors[chosen[-1:]], vectors, metric="sqeuclidean")[0], out=nearest)
    return vectors[chosen]


def _connected_pieces(labels: np.ndarray, graph: csr_array, min_size: int = 3) -> np.ndarray:
    """Split labels into connected pieces of ``graph``; absorb pieces smaller than ``min_size``."""
    graph = csr_array(graph)
    coo = graph.tocoo()
    same = labels[coo.row] == labels[coo.col]
    inner = csr_array((np.ones(int(same.sum())), (coo.row[same], coo.col[same])), shape=graph.shape)
    _, pieces = connected_components(inner, directed=False)
    counts = np.bincount(pieces)
    small = counts[pieces] < min_size
    if small.any() and not small.all():
        # Every sample of a small piece joins the piece most of its neighbours are in.
        for _ in range(min_size + 2):
            idx = np.flatnonzero(counts[pieces] < min_size)
            if idx.size == 0:
                break
            for i in idx:
                nbrs = graph.indices[graph.indptr[i]:graph.indptr[i + 1]]
                nbrs = nbrs[counts[pieces[nbrs]] >= min_size]
                if nbrs.size:
                    pieces[i] = np.bincount(pieces[nbrs]).argmax()
            counts = np.bincount(pieces, minlength=len(counts))
    return relabel_sequential(pieces)


@dataclass(frozen=True)
class MergeTree:
    """Greedy merges of pieces into one part.

    Attributes
    ----------
    merges : (p - 1, 2) int64
        Clusters merged at each step; clusters 0..p-1 are the pieces, cluster p + t is made
        by merge t (as in scikit-learn's ``children_``).
    convexity : (2p - 1,) float64
        Fraction of mutually visible sample pairs in every cluster.
    crease : (p - 1,) float64
        Mean concave angular distance along the boundary of each merge (inf: not adjacent).
    n_auto : int
        Number of parts when the merge criterion stops (every merge before it kept the union
        weakly convex and uncreased).
    """

    merges: np.ndarray
    convexity: np.ndarray
    crease: np.ndarray
    n_auto: int


@dataclass(frozen=True)
class MergeRule:
    """When two adjacent clusters may merge, and in which order (the method's defaults).

    Attributes
    ----------
    tau : float, default=0.9
        τ, weak-convexity threshold: ``conv ≥ tau``.
    kappa : float, default=0.2
        κ, largest mean concave crease a convex merge may cross.
    crease_free : float, default=0.02
        Merges whose mean crease is below this are allowed whatever their convexity (the two
        sides of a thin wall, a cup's body).
    wrinkle_visibility : float or None, default=0.98
        A merge whose fraction of visible pairs (``measure``) is at least this, between clusters
        whose own surface creases (the mean crease of the edges inside the two at least
        ``crease_free``), is convex whatever its boundary's crease: nearly every line of sight
        between the two runs inside, so the crease is one more wrinkle of a crumpled convex
        surface (a chin, the folds of a neck), not a boundary people cut. A sharp step between
        two smooth surfaces (a shaft's shoulder) still counts. None: κ always applies.
    crease_free_visibility : float or None, default=0.05
        Smallest fraction of visible pairs (``measure``) a crease-free merge needs: the two
        sides of a wall see each other over its rim, two pieces that only touch along a thin
        hinge hardly at all. None: no such floor.
    crease_weight : float, default=0.5
        Weight of the crease in the merge order.
    measure : {"union", "cross"}, default="cross"
        ``conv`` is the fraction of visible pairs in a ∪ b, or only of the pairs between a and
        b (which a small part cannot pass by being small).
    thickness_ratio : float or None, default=None
        Largest ratio (≥ 1) of the clusters' geometric-mean radii a merge may join; None
        ignores thickness (the method itself uses 2, with a radius per sample). A union in
        which (nearly, :data:`SOLID`) every sample sees every other is convex and merges
        whatever its thickness: a cone's tip or a cube's corner is not a part.
    crease_free_thickness_ratio : float or None, default=None
        The same ratio for the merges allowed by ``crease_free`` alone; None: ``thickness_ratio``.
    split_order : {"score", "size"}, default="size"
        Which allowed merges are undone first when more parts than :attr:`MergeTree.n_auto`
        are asked for: the last made (the lowest scores), or those whose two clusters have the
        smallest product of sizes (a wrong cut then separates the fewest pairs of samples).
        And which merges come first past :attr:`MergeTree.n_auto` (fewer parts): the best
        scores, or the least doubt (1 - score) weighed by the product of the two sizes to the
        power ``size_power`` (a wrong merge of two small clusters joins few pairs).
    crease_free_ratio : float or None, default=3.0
        A boundary whose mean crease is below this multiple of the mean crease inside the two
        clusters, or of ``crease_free`` where that is less, is crease free too (a faceted wall
        creases its own pieces as much as their boundary; depth noise, which creases every edge,
        cannot raise the threshold past ``crease_free_ratio · crease_free``); None:
        ``crease_free`` alone.
    wide_neck : float or None, default=None
        A merge whose boundary's mean crease is below ``crease_free`` and which crosses at least
        this many edges of the samples' graph per square root of the two clusters' geometric
        mean of samples skips the thickness test, as a solid union does: a thin part meets what
        it grows from along a boundary short for the two of them, two pieces of one smooth
        surface along one as long as they are wide. Meant for radii that cannot be trusted (on
        a grid carved from a viewpoint they are the depths of shadows). Boundaries crease free
        only by ``crease_free_ratio`` (a noisy or faceted surface) keep the test. None: the
        thickness test always applies.
    girth_visibility : float or None, default=None
        A merge that is not creased (``kappa``), whose two clusters are about equally thick
        (their geometric-mean radii within ``girth_ratio``) and meet along a boundary that crosses
        at least ``girth_width`` edges of the samples' graph per square root of the two
        clusters' geometric mean of samples, is convex from this fraction of visible pairs
        (``measure``) instead of ``tau``: such a boundary runs round a body's whole girth (between
        the front and back halves of an animal's body or of a bust), where a part would meet
        what it grows from along a narrow neck and be thinner than it. Needs
        ``thickness_ratio``; None: ``tau`` always applies.
    girth_ratio : float, default=1.25
        The largest ratio (≥ 1) of the two clusters' radii for ``girth_visibility``.
    girth_width : float, default=3.5
        The boundary's width for ``girth_visibility``, counted as for ``wide_neck``.
    crease_free_width : float or None, default=None
        Edges of the samples' graph the boundary of a crease-free merge that is not weakly convex
        must cross, per square root of the two clusters' geometric mean of samples (counted as
        for ``wide_neck``): two sides of a wall meet along its rim, a part grows smoothly from
        another along a narrow neck. None: no floor.
    size_power : float, default=0.25
        The power of the sizes in that order past :attr:`MergeTree.n_auto` (0 to 1
        cross-validated with the people's counts: docs/CONVEXITY.md, "Sixteenth session"); 0:
        by score alone, as the method orders a carved scan, whose shadows leave the large
        pieces of one surface seeing each other little.
    """

    tau: float = 0.9
    kappa: float = 0.2
    crease_free: float = 0.02
    wrinkle_visibility: float | None = 0.98
    crease_free_visibility: float | None = 0.05
    crease_weight: float = 0.5
    measure: str = "cross"
    thickness_ratio: float | None = None
    crease_free_thickness_ratio: float | None = None
    split_order: str = "size"
    crease_free_ratio: float | None = 3.0
    size_power: float = 0.25
    wide_neck: float | None = None
    girth_visibility: float | None = None
    girth_ratio: float = 1.25
    girth_width: float = 3.5
    crease_free_width: float | None = None

    def __post_init__(self) -> None:
        check_float(self.tau, name="tau", low=0.0, high=1.0)
        check_float(self.kappa, name="kappa", low=0.0)
        check_float(self.crease_free, name="crease_free", low=0.0)
        check_float(self.crease_weight, name="crease_weight", low=0.0)
        check_float(self.size_power, name="size_power", low=0.0)
        check_option(self.measure, ("union", "cross"), name="measure")
        check_option(self.split_order, ("score", "size"), name="split_order")
        check_float(self.girth_width, name="girth_width", low=0.0)
        check_float(self.girth_ratio, name="girth_ratio", low=1.0)
        if self.wide_neck is not None:
            check_float(self.wide_neck, name="wide_neck", low=0.0)
        if self.crease_free_width is not None:
            check_float(self.crease_free_width, name="crease_free_width", low=0.0)
        for name in ("wrinkle_visibility", "crease_free_visibility", "girth_visibility"):
            if getattr(self, name) is not None:
                check_float(getattr(self, name), name=name, low=0.0, high=1.0)
        for name in ("thickness_ratio", "crease_free_thickness_ratio", "crease_free_ratio"):
            if getattr(self, name) is not None:
                check_float(getattr(self, name), name=name, low=1.0)


class _MergeState:
    """Per-cluster tables of the greedy merge: sizes, visible pairs, cut and inner edges, their creases."""

    def __init__(self, pieces: np.ndarray, visibility: np.ndarray, graph: csr_array, crease: csr_array,
                 log_radius: np.ndarray | None) -> None:
        p = int(pieces.max()) + 1
        onehot = np.zeros((len(pieces), p))
        onehot[np.arange(len(pieces)), pieces] = 1.0
        total = 2 * p - 1
        self.p = p
        self.size = np.zeros(total)
        self.size[:p] = onehot.sum(axis=0)
        self.log_radius = np.zeros(total)
        if log_radius is not None:
            self.log_radius[:p] = log_radius @ onehot
        self.vis = np.zeros((total, total))
        self.vis[:p, :p] = onehot.T @ (np.asarray(visibility, dtype=np.float64) @ onehot)
        coo = csr_array(graph).tocoo()
        ang = np.asarray(csr_array(crease)[coo.row, coo.col]).ravel()
        a, b = pieces[coo.row], pieces[coo.col]
        cut = a != b
        self.edges = np.zeros((total, total))
        self.crease_sum = np.zeros((total, total))
        np.add.at(self.edges, (a[cut], b[cut]), 1.0)
        np.add.at(self.crease_sum, (a[cut], b[cut]), ang[cut])
        self.inner_edges = np.zeros(total)
        self.inner_crease = np.zeros(total)
        np.add.at(self.inner_edges, a[~cut], 1.0)
        np.add.at(self.inner_crease, a[~cut], ang[~cut])
        self.alive = np.zeros(total, dtype=bool)
        self.alive[:p] = True
        self.convexity = np.zeros(total)
        self.convexity[:p] = np.diag(self.vis)[:p] / np.maximum(self.size[:p] ** 2, 1.0)

    def candidates(self, rule: MergeRule) -> tuple[np.ndarray, ...]:
        """Alive ids, and for every pair of them: score, crease, adjacency and whether the rule allows it."""
        ids = np.flatnonzero(self.alive)
        pairs = np.ix_(ids, ids)
        sub_vis = self.vis[pairs]
        diag = np.diag(sub_vis)
        size = self.size[ids]
        pair_size = size[:, None] + size[None, :]
        every_pair = (diag[:, None] + diag[None, :] + 2.0 * sub_vis) / pair_size**2
        union = every_pair if rule.measure == "union" else sub_vis / np.maximum(np.outer(size, size), 1.0)
        n_edges = self.edges[pairs]
        n_edges = n_edges + n_edges.T
        adjacent = n_edges > 0
        sub_crease = self.crease_sum[pairs]
        crease = np.where(adjacent, (sub_crease + sub_crease.T) / np.maximum(n_edges, 1.0), np.inf)
        score = union - rule.crease_weight * np.where(adjacent, crease, 0.0)
        np.fill_diagonal(score, -np.inf)
        inner_edges, inner_crease = self.inner_edges[ids], self.inner_crease[ids]
        inner = ((inner_crease[:, None] + inner_crease[None, :])
                 / np.maximum(inner_edges[:, None] + inner_edges[None, :], 1.0))
        creased = crease > rule.kappa
        if rule.wrinkle_visibility is not None:  # a crumpled convex surface: its creases are wrinkles
            creased &= (union < rule.wrinkle_visibility) | (inner < rule.crease_free)
        convex = (union >= rule.tau) & ~creased
        uncreased = crease < rule.crease_free
        if rule.crease_free_ratio is not None:
            uncreased |= crease < rule.crease_free_ratio * np.minimum(inner, rule.crease_free)
        if rule.crease_free_visibility is not None:
            uncreased &= union >= rule.crease_free_visibility
        root = np.sqrt(np.sqrt(np.outer(size, size)))

        def wider_than(width: float) -> np.ndarray:
            """Pairs whose boundary crosses at least ``width`` edges per square root of the two
            clusters' geometric mean of samples (``n_edges`` counts every edge from both ends)."""
            return n_edges >= 2.0 * width * root

        if rule.crease_free_width is not None:
            uncreased &= wider_than(rule.crease_free_width)
        if rule.thickness_ratio is not None:
            mean_log = self.log_radius[ids] / size
            ratio = np.abs(mean_log[:, None] - mean_log[None, :])
            free_ratio = rule.crease_free_thickness_ratio or rule.thickness_ratio
            untested = every_pair >= SOLID
            smooth_untested = untested
            if rule.wide_neck is not None:
                smooth_untested = untested | (wider_than(rule.wide_neck) & (crease < rule.crease_free))
            convex &= untested | (ratio <= np.log(rule.thickness_ratio))
            uncreased &= smooth_untested | (ratio <= np.log(free_ratio))
            if rule.girth_visibility is not None:
                convex |= ((union >= rule.girth_visibility) & ~creased & (ratio <= np.log(rule.girth_ratio))
                           & wider_than(rule.girth_width))
        allowed = adjacent & (convex | uncreased)
        np.fill_diagonal(allowed, False)
        return ids, score, crease, adjacent, allowed

    def merge(self, i: int, j: int, new: int) -> None:
        """Make cluster ``new`` of clusters ``i`` and ``j``."""
        self.size[new] = self.size[i] + self.size[j]
        for inner, between in ((self.inner_edges, self.edges), (self.inner_crease, self.crease_sum)):
            inner[new] = inner[i] + inner[j] + between[i, j] + between[j, i]
        self.log_radius[new] = self.log_radius[i] + self.log_radius[j]
        vis = self.vis
        vis[new, :] = vis[i, :] + vis[j, :]
        vis[:, new] = vis[:, i] + vis[:, j]
        vis[new, new] = vis[i, i] + vis[j, j] + 2.0 * vis[i, j]
        for table in (self.edges, self.crease_sum):
            table[new, :] = table[i, :] + table[j, :]
            table[:, new] = table[:, i] + table[:, j]
            table[new, new] = 0.0
        self.convexity[new] = vis[new, new] / self.size[new] ** 2
        self.alive[[i, j]] = False
        self.alive[new] = True


def merge_pieces(pieces: np.ndarray, visibility: np.ndarray, graph: csr_array, crease: csr_array,
                 rule: MergeRule | None = None, *, radius: np.ndarray | None = None) -> MergeTree:
    """Merge adjacent pieces best first while their union stays weakly convex and uncreased.

    The score of merging adjacent clusters a and b is
    ``conv(a ∪ b) - crease_weight · crease(a, b)``, ``conv`` the fraction of mutually visible
    sample pairs and ``crease`` the mean of the concave angular distance over the graph edges
    between them. Merges that :class:`MergeRule` allows (weakly convex and uncreased, or crease
    free, and of similar thickness; or round a body's girth) come first; the number of clusters
    when none is left is :attr:`MergeTree.n_auto`. The remaining merges, best first in the order of
    ``rule.split_order`` (non-adjacent clusters last), complete the tree.

    Parameters
    ----------
    pieces : (s,) int64
        Piece of every sample, 0..p-1.
    visibility : (s, s) bool, or float64 of 0 and 1
    graph : (s, s) csr_array
        Undirected neighbourhood graph of the samples.
    crease : (s, s) csr_array
        The paper's angular distance η (1 - N_i · N_j) on the concave edges of ``graph``
        (no entry, or 0, on convex ones).
    rule : MergeRule, optional
        The thresholds; ``MergeRule()`` by default.
    radius : (s,) float64, optional
        Local thickness of every sample (inner radius), needed by ``rule.thickness_ratio``.

    Returns
    -------
    MergeTree

    Examples
    --------
    >>> vis = np.kron(np.eye(2, dtype=bool), np.ones((3, 3), bool))  # two convex halves
    >>> chain = csr_array((np.ones(5), (np.arange(5), np.arange(1, 6))), shape=(6, 6))
    >>> chain = chain + chain.T
    >>> rule = MergeRule(crease_free=0.0)  # no crease anywhere: only weak convexity decides
    >>> tree = merge_pieces(np.array([0, 0, 0, 1, 1, 2]), vis, chain, 0.0 * chain, rule)
    >>> tree.merges.tolist(), tree.n_auto
    ([[1, 2], [0, 3]], 2)
    """
    rule = MergeRule() if rule is None else rule
    log_radius = None
    if rule.thickness_ratio is not None:
        if radius is None or np.shape(radius) != np.shape(pieces):
            msg = f"thickness needs a radius per sample, shape {np.shape(pieces)}, got {np.shape(radius)}"
            raise InvalidInputError(msg)
        log_radius = np.log(np.maximum(radius, 1e-12))
    state = _MergeState(pieces, visibility, graph, crease, log_radius)
    p = state.p
    merges = np.zeros((max(p - 1, 0), 2), dtype=np.int64)
    creases = np.zeros(max(p - 1, 0))
    n_auto = None
    for t in range(p - 1):
        ids, score, crease_ij, adjacent, allowed = state.candidates(rule)
        if n_auto is None and not allowed.any():
            n_auto = len(ids)
        if allowed.any():
            pick = np.where(allowed, score, -np.inf)
        elif adjacent.any():  # only cut edges are counted, so no cluster is adjacent to itself
            order = score
            if rule.split_order == "size" and rule.size_power > 0:  # least doubt per pair joined
                size = state.size[ids]  # (doubt at least 1e-6: the sizes break its ties)
                order = -np.maximum(1.0 - score, 1e-6) * np.outer(size, size) ** rule.size_power
            pick = np.where(adjacent, order, -np.inf)
        else:
            pick = score
        flat = int(np.argmax(pick))
        i, j = sorted((ids[flat // len(ids)], ids[flat % len(ids)]))
        merges[t] = (i, j)
        creases[t] = crease_ij[flat // len(ids), flat % len(ids)]
        state.merge(i, j, p + t)
    n_auto = 1 if n_auto is None else n_auto
    tree = MergeTree(merges=merges, convexity=state.convexity, crease=creases, n_auto=n_auto)
    return _smallest_splits_first(tree, state.size) if rule.split_order == "size" else tree


def _smallest_splits_first(tree: MergeTree, cluster_size: np.ndarray) -> MergeTree:
    """Reorder the allowed merges so that the one with the smallest product of sizes is undone first.

    ``cluster_size`` (2p - 1,) is the size of every cluster of ``tree``. The allowed merges (the
    first ``p - n_auto``) build a forest under the ``n_auto`` clusters; going down from those,
    the open merge whose two clusters have the smallest product of sizes takes the latest place
    left, so every merge still comes after the merges of its clusters. The merges after
    ``n_auto`` keep their order; cluster ids are renumbered to the new order.
    """
    p = len(tree.merges) + 1
    n_allowed = p - tree.n_auto
    roots = set(range(n_allowed))  # the allowed merges that made the n_auto clusters
    for t in range(n_allowed):
        roots.difference_update(int(c) - p for c in tree.merges[t] if c >= p)
    open_merges, place, last = sorted(roots), np.arange(p - 1), n_allowed - 1
    while open_merges:
        products = [cluster_size[tree.merges[t][0]] * cluster_size[tree.merges[t][1]] for t in open_merges]
        t = open_merges.pop(int(np.argmin(products)))
        place[t], last = last, last - 1
        open_merges.extend(int(c) - p for c in tree.merges[t] if c >= p)
    renumber = np.concatenate([np.arange(p), p + place])
    merges = np.zeros_like(tree.merges)
    merges[place] = renumber[tree.merges]
    convexity = tree.convexity.copy()
    convexity[renumber] = tree.convexity
    crease = np.zeros_like(tree.crease)
    crease[place] = tree.crease
    return MergeTree(merges=merges, convexity=convexity, crease=crease, n_auto=tree.n_auto)


def tree_from_merges(merge: MergeTree, n_pieces: int,
                      n_leaves: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Undo the last ``n_leaves - 1`` merges from the root: parent, depth and cluster of every node."""
    parent = [-1]
    depth = [0]
    cluster = [2 * n_pieces - 2]
    open_nodes = {cluster[0]: 0}
    for t in range(n_pieces - 2, n_pieces - 1 - n_leaves, -1):
        made = n_pieces + t
        node = open_nodes.pop(made)
        for child in merge.merges[t]:
            parent.append(node)
            depth.append(depth[node] + 1)
            cluster.append(int(child))
            open_nodes[int(child)] = len(cluster) - 1
    as_array = [np.array(x, dtype=np.int64) for x in (parent, depth, cluster)]
    return as_array[0], as_array[1], as_array[2]


def limit_depth(parent: np.ndarray, depth: np.ndarray, cluster: np.ndarray,
                 max_depth: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drop the inner nodes at depth >= max_depth (> 0); their leaves hang from the level above."""
    is_leaf = ~np.isin(np.arange(len(parent)), parent)
    keep = (depth < max_depth) | is_leaf
    new_index = np.cumsum(keep) - 1
    new_parent, new_depth = [], []
    for node in np.flatnonzero(keep):
        up = parent[node]
        while up >= 0 and not (keep[up] and depth[up] < max_depth):
            up = parent[up]
        new_parent.append(-1 if up < 0 else int(new_index[up]))
        new_depth.append(0 if up < 0 else new_depth[int(new_index[up])] + 1)
    return np.array(new_parent, dtype=np.int64), np.array(new_depth, dtype=np.int64), cluster[keep]


def members(cluster: int, merges: np.ndarray, n_pieces: int) -> list[int]:
    """Pieces under a cluster of the merge tree."""
    stack, out = [cluster], []
    while stack:
        c = stack.pop()
        if c < n_pieces:
            out.append(c)
        else:
            stack.extend(int(x) for x in merges[c - n_pieces])
    return out


def piece_leaves(merges: np.ndarray, n_pieces: int, parent: np.ndarray, cluster: np.ndarray) -> np.ndarray:
    """(p,) int64: the leaf of the part tree (``parent``, ``cluster`` of its nodes) every piece lies under."""
    leaf_of = np.zeros(n_pieces, dtype=np.int64)
    for leaf in np.flatnonzero(~np.isin(np.arange(len(parent)), parent)):
        leaf_of[members(int(cluster[leaf]), merges, n_pieces)] = leaf
    return leaf_of


def reassign_by_sight(visibility: np.ndarray, graph: csr_array, labels: np.ndarray, *,
                      margin: float = 1.1) -> np.ndarray:
    """(s,) int64: the parts after one pass that moves boundary samples to the part they see most of.

    A sample whose graph neighbours include a sample of another part moves to the part, of its
    own and those neighbouring ones, of whose samples it sees the largest share, when that share
    is more than ``margin`` times the share of its own part it sees. The shares are taken before
    any sample moves; a part that would lose every sample keeps them. The pieces of the
    over-segmentation end where k-means puts them, and a piece that straddles the foot of a finger
    joins one side whole, though its samples on the palm's side should see more of the palm than of
    the finger.

    Parameters
    ----------
    visibility : (s, s) bool
        Whether samples i and j see each other.
    graph : (s, s) csr_array
        Undirected neighbourhood graph of the samples.
    labels : (s,) int
        Part of every sample, 0..k-1.
    margin : float, default=1.1
        At least 1.

    Examples
    --------
    >>> vis = np.kron(np.eye(2, dtype=bool), np.ones((3, 3), bool))  # two convex halves
    >>> chain = csr_array((np.ones(5), (np.arange(5), np.arange(1, 6))), shape=(6, 6))
    >>> reassign_by_sight(vis, chain + chain.T, np.array([0, 0, 0, 0, 1, 1])).tolist()
    [0, 0, 0, 1, 1, 1]
    """
    margin = check_float(margin, name="margin", low=1.0)
    labels = np.asarray(labels, dtype=np.int64)
    s, k = len(labels), int(labels.max()) + 1
    rows = np.arange(s)
    onehot = np.zeros((s, k), dtype=np.float32)  # counts below 2**24 are exact in float32
    onehot[rows, labels] = 1.0
    share = (np.asarray(visibility, dtype=np.float32) @ onehot) / np.maximum(onehot.sum(axis=0), 1.0)
    beside = csr_array(graph) @ onehot > 0
    beside[rows, labels] = True
    share = np.where(beside, share, -np.inf)
    best = np.argmax(share, axis=1)
    moved = np.where(share[rows, best] > margin * share[rows, labels], best, labels)
    emptied = np.bincount(moved, minlength=k) == 0
    return np.where(emptied[labels], labels, moved)
