"""Parts by weak convexity: lines of sight joined with the paper's concave-crease cue.

A part is *weakly convex* when most pairs of its surface samples see each other through the
inside of the object (Asafi, Goren and Cohen-Or 2013; van Kaick et al. 2014 on oriented
clouds). The method:

1. an occupancy grid of the cloud from its winding numbers (:mod:`pointparts.inside`);
2. farthest-point samples and their visibility matrix (:mod:`pointparts.visibility`);
3. an over-segmentation of the samples by spectral clustering of the affinity
   ``visible(i, j) · exp(-d(i, j) / σ)``, d the paper's geodesic-plus-angular distance, so
   that pieces are both convex and bounded by concave creases;
4. greedy merging of adjacent pieces, best first by the convexity of their union, while the
   union stays weakly convex (visible pairs ≥ τ), no concave crease separates them (the
   mean angular distance, with the paper's η, along their common boundary ≤ κ) and they are
   about as thick (inner radius, :meth:`pointparts.inside.OccupancyGrid.inner_radius`,
   within a factor of 2: a leg against a body, a neck against a head). The merges continue
   to a single part, and the merge order, read backwards, is the part tree;
5. every point takes the label of its geodesically nearest sample, and the boundaries between
   final parts are placed by a minimum cut in a band around them
   (:func:`pointparts.boundary.refine_boundaries`), cheap along concave edges.

A cloud of more than ``max_points`` points is decomposed on a random subset of that many, and
every other point takes the label of its nearest subset point.

Convexity is undefined for a cloud that does not enclose a volume (one scan from one side):
:func:`convexity_decomposition` then returns None and :func:`pointparts.decompose.decompose`
falls back to the fuzzy method with a warning.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.cluster.vq import kmeans2
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.sparse.linalg import eigsh
from scipy.spatial import cKDTree

from ._validation import check_float, check_int, check_normals, check_option, check_points, check_random_state
from .boundary import refine_boundaries
from .distance import edge_distances
from .errors import InvalidInputError, PointpartsWarning
from .geodesic import geodesic_distances
from .inside import occupancy_grid
from .neighborhood import knn_graph, symmetrize
from .result import Decomposition, PartTree, relabel_sequential
from .sampling import random_subset
from .visibility import farthest_point_samples, visibility_matrix

__all__ = ["MergeTree", "convexity_decomposition", "merge_pieces", "over_segment"]

log = logging.getLogger(__name__)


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
    vectors = vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-12)
    seed = int(rng.integers(2**31 - 1))
    _, labels = kmeans2(vectors, k, minit="++", seed=seed)
    return _connected_pieces(labels, graph)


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


def merge_pieces(pieces: np.ndarray, visibility: np.ndarray, graph: csr_array, crease: csr_array, *,
                 tau: float = 0.8, kappa: float = 0.1, smooth: float = 0.0,
                 crease_weight: float = 0.5, measure: str = "union", radius: np.ndarray | None = None,
                 thickness: float | None = None, smooth_thickness: float | None = None) -> MergeTree:
    """Merge adjacent pieces best first while their union stays weakly convex and uncreased.

    The score of merging adjacent clusters a and b is
    ``conv(a ∪ b) - crease_weight · crease(a, b)``, ``conv`` the fraction of mutually visible
    sample pairs and ``crease`` the mean of the concave angular distance over the graph edges
    between them. Merges that keep ``conv ≥ tau`` and ``crease ≤ kappa``, or that cross no
    crease at all (``crease < smooth``: the two sides of a thin wall, a cup's body), and that
    join clusters whose geometric-mean ``radius`` differ by at most the factor ``thickness``
    (``smooth_thickness`` for the crease-free merges: two sides of one wall are equally thick),
    come first; the number of clusters when none is left is :attr:`MergeTree.n_auto`. The
    remaining merges, still best first (non-adjacent clusters last), complete the tree.

    Parameters
    ----------
    pieces : (s,) int64
        Piece of every sample, 0..p-1.
    visibility : (s, s) bool
    graph : (s, s) csr_array
        Undirected neighbourhood graph of the samples.
    crease : (s, s) csr_array
        The paper's angular distance η (1 - N_i · N_j) on the concave edges of ``graph``
        (no entry, or 0, on convex ones).
    tau : float, default=0.8
        Weak-convexity threshold.
    kappa : float, default=0.1
        Largest mean crease a merge may cross.
    smooth : float, default=0.0
        Merges whose mean crease is below this are allowed whatever their convexity.
    crease_weight : float, default=0.5
        Weight of the crease in the merge order.
    measure : {"union", "cross"}, default="union"
        ``conv`` is the fraction of visible pairs in a ∪ b, or only of the pairs between a and
        b (which a small part cannot pass by being small).
    radius : (s,) float64, optional
        Local thickness of every sample (inner radius), needed by ``thickness``.
    thickness : float, optional
        Largest ratio (≥ 1) of the clusters' geometric-mean radii a merge may join; None
        ignores thickness.
    smooth_thickness : float, optional
        The same ratio for the merges allowed by ``smooth`` alone; None: ``thickness``.

    Returns
    -------
    MergeTree

    Examples
    --------
    >>> vis = np.kron(np.eye(2, dtype=bool), np.ones((3, 3), bool))  # two convex halves
    >>> chain = csr_array((np.ones(5), (np.arange(5), np.arange(1, 6))), shape=(6, 6))
    >>> chain = chain + chain.T
    >>> tree = merge_pieces(np.array([0, 0, 0, 1, 1, 2]), vis, chain, 0.0 * chain)
    >>> tree.merges.tolist(), tree.n_auto
    ([[1, 2], [0, 3]], 2)
    """
    tau = check_float(tau, name="tau", low=0.0, high=1.0)
    measure = check_option(measure, ("union", "cross"), name="measure")
    kappa = check_float(kappa, name="kappa", low=0.0)
    if thickness is not None:
        thickness = check_float(thickness, name="thickness", low=1.0)
        smooth_thickness = thickness if smooth_thickness is None else check_float(
            smooth_thickness, name="smooth_thickness", low=1.0)
        if radius is None or np.shape(radius) != np.shape(pieces):
            msg = f"thickness needs a radius per sample, shape {np.shape(pieces)}, got {np.shape(radius)}"
            raise InvalidInputError(msg)
    p = int(pieces.max()) + 1
    onehot = np.zeros((len(pieces), p))
    onehot[np.arange(len(pieces)), pieces] = 1.0
    total = 2 * p - 1
    size = np.zeros(total)
    size[:p] = onehot.sum(axis=0)
    log_radius = np.zeros(total)
    if thickness is not None:
        log_radius[:p] = np.log(np.maximum(radius, 1e-12)) @ onehot
    vis = np.zeros((total, total))
    vis[:p, :p] = onehot.T @ visibility.astype(np.float64) @ onehot
    coo = csr_array(graph).tocoo()
    ang = np.asarray(csr_array(crease)[coo.row, coo.col]).ravel()
    a, b = pieces[coo.row], pieces[coo.col]
    cut = a != b
    edges = np.zeros((total, total))
    crease_sum = np.zeros((total, total))
    np.add.at(edges, (a[cut], b[cut]), 1.0)
    np.add.at(crease_sum, (a[cut], b[cut]), ang[cut])
    alive = np.zeros(total, dtype=bool)
    alive[:p] = True
    convexity = np.zeros(total)
    convexity[:p] = np.diag(vis)[:p] / np.maximum(size[:p] ** 2, 1.0)
    merges = np.zeros((max(p - 1, 0), 2), dtype=np.int64)
    creases = np.zeros(max(p - 1, 0))
    n_auto = None
    for t in range(p - 1):
        ids = np.flatnonzero(alive)
        sub_vis = vis[np.ix_(ids, ids)]
        diag = np.diag(sub_vis)
        pair_size = size[ids][:, None] + size[ids][None, :]
        if measure == "union":
            union = (diag[:, None] + diag[None, :] + 2.0 * sub_vis) / pair_size**2
        else:
            union = sub_vis / np.maximum(np.outer(size[ids], size[ids]), 1.0)
        n_edges = edges[np.ix_(ids, ids)]
        n_edges = n_edges + n_edges.T
        adjacent = n_edges > 0
        sub_crease = crease_sum[np.ix_(ids, ids)]
        crease = np.where(adjacent, (sub_crease + sub_crease.T) / np.maximum(n_edges, 1.0), np.inf)
        score = union - crease_weight * np.where(adjacent, crease, 0.0)
        np.fill_diagonal(score, -np.inf)
        convex = (union >= tau) & (crease <= kappa)
        uncreased = crease < smooth
        if thickness is not None:
            mean_log = log_radius[ids] / size[ids]
            ratio = np.abs(mean_log[:, None] - mean_log[None, :])
            convex &= ratio <= np.log(thickness)
            uncreased &= ratio <= np.log(smooth_thickness)
        allowed = adjacent & (convex | uncreased)
        np.fill_diagonal(allowed, False)
        if n_auto is None and not allowed.any():
            n_auto = len(ids)
        if allowed.any():
            pick = np.where(allowed, score, -np.inf)
        elif adjacent.any():  # only cut edges are counted, so no cluster is adjacent to itself
            pick = np.where(adjacent, score, -np.inf)
        else:
            pick = score
        flat = int(np.argmax(pick))
        i, j = sorted((ids[flat // len(ids)], ids[flat % len(ids)]))
        new = p + t
        merges[t] = (i, j)
        creases[t] = crease[flat // len(ids), flat % len(ids)]
        size[new] = size[i] + size[j]
        log_radius[new] = log_radius[i] + log_radius[j]
        vis[new, :] = vis[i, :] + vis[j, :]
        vis[:, new] = vis[:, i] + vis[:, j]
        vis[new, new] = vis[i, i] + vis[j, j] + 2.0 * vis[i, j]
        for table in (edges, crease_sum):
            table[new, :] = table[i, :] + table[j, :]
            table[:, new] = table[:, i] + table[:, j]
            table[new, new] = 0.0
        convexity[new] = vis[new, new] / size[new] ** 2
        alive[[i, j]] = False
        alive[new] = True
    return MergeTree(merges=merges, convexity=convexity, crease=creases,
                     n_auto=1 if n_auto is None else n_auto)


def _tree_from_merges(merge: MergeTree, n_pieces: int,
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


def _limit_depth(parent: np.ndarray, depth: np.ndarray, cluster: np.ndarray,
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


def _members(cluster: int, merges: np.ndarray, n_pieces: int) -> list[int]:
    """Pieces under a cluster of the merge tree."""
    stack, out = [cluster], []
    while stack:
        c = stack.pop()
        if c < n_pieces:
            out.append(c)
        else:
            stack.extend(int(x) for x in merges[c - n_pieces])
    return out


def convexity_decomposition(
    points: Any,
    normals: Any,
    *,
    n_parts: int | None = None,
    max_depth: int | None = None,
    n_samples: int = 1000,
    resolution: int = 128,
    n_pieces: int = 24,
    tau: float = 0.9,
    kappa: float = 0.2,
    smooth: float = 0.02,
    measure: str = "cross",
    thickness: float | None = 2.0,
    smooth_thickness: float | None = 1.5,
    sigma: float = 0.5,
    delta: float = 0.5,
    boundary: str = "mincut",
    max_points: int = 50_000,
    random_state: int | np.random.Generator | None = 0,
) -> Decomposition | None:
    """Decompose an oriented, closed cloud into weakly convex parts; see the module docstring.

    Parameters
    ----------
    points : (n, 3) array-like
    normals : (n, 3) array-like
        Outward unit normals.
    n_parts : int, optional
        Exact number of parts; by default the merge criterion decides.
    max_depth : int, optional
        Deepest level of the part tree (the binary merge tree is flattened below it: the parts
        under a node at this depth become its children). None or 0: no limit.
    n_samples : int, default=1000
        Farthest-point samples whose visibility is computed.
    resolution : int, default=128
        Cells along the longest side of the occupancy grid.
    n_pieces : int, default=24
        Pieces of the over-segmentation (at least ``n_parts``).
    tau : float, default=0.9
        Weak-convexity threshold of a merge.
    kappa : float, default=0.2
        Largest mean concave angular distance along a boundary a merge may cross.
    smooth : float, default=0.02
        Adjacent parts whose boundary's mean concave angular distance is below this merge
        even when their union is not weakly convex.
    measure : {"union", "cross"}, default="cross"
        Visibility measure of a merge, see :func:`merge_pieces`.
    thickness : float or None, default=2.0
        Largest ratio of inner radii between two parts a merge may join; None ignores
        thickness (the method before it was added).
    smooth_thickness : float or None, default=1.5
        The same for the merges that ``smooth`` alone allows (the two sides of one wall are
        equally thick; a finger that meets the palm without a crease is not); None: ``thickness``.
    sigma : float, default=0.5
        Width of the distance kernel of the over-segmentation.
    delta : float, default=0.5
        Weight of the geodesic term in the distances of the over-segmentation.
    boundary : {"mincut", "argmax"}, default="mincut"
        Min-cut boundaries between the final parts, or the nearest sample's label.
    max_points : int, default=50000
        A larger cloud is decomposed on a random subset of this many points (the same for any
        input order), and every other point takes the label of its nearest subset point.
    random_state : int, Generator or None, default=0
        Seed of the over-segmentation's k-means.

    Returns
    -------
    Decomposition or None
        None when the cloud does not enclose a volume (convexity undefined).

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
    points = check_points(points, min_points=10)
    normals = check_normals(normals, len(points))
    n_parts = check_int(n_parts, name="n_parts", minimum=1, allow_none=True)
    max_depth = check_int(max_depth, name="max_depth", minimum=0, allow_none=True)
    n_samples = check_int(n_samples, name="n_samples", minimum=10)
    n_pieces = check_int(n_pieces, name="n_pieces", minimum=1)
    boundary = check_option(boundary, ("mincut", "argmax"), name="boundary")
    max_points = check_int(max_points, name="max_points", minimum=10)
    rng = check_random_state(random_state)
    all_points, all_normals, keep = points, normals, None
    if len(points) > max_points:
        keep = random_subset(points, max_points, rng)
        points, normals = points[keep], normals[keep]
    centre = points.mean(axis=0)
    scale = float(np.linalg.norm(points - centre, axis=1).max()) or 1.0
    local = (points - centre) / scale
    n = len(local)

    grid = occupancy_grid(local, normals, resolution=resolution, random_state=rng)
    if not grid.closed:
        log.info("the cloud does not enclose a volume (ambiguity %.2f): convexity undefined", grid.ambiguity)
        return None
    samples = farthest_point_samples(local, min(n_samples, n))
    sp, sn = local[samples], normals[samples]
    s = len(samples)
    vis = visibility_matrix(grid, sp)
    graph = symmetrize(knn_graph(sp, n_neighbors=8))
    edges = edge_distances(graph, sp, sn, delta=delta)
    dist = geodesic_distances(symmetrize(edges.weights))
    crease = symmetrize(csr_array(edges.angular.multiply(edges.concave)))
    n_pieces = min(max(n_pieces, (n_parts or 0) + 4), s)
    pieces = over_segment(vis, dist, graph, n_pieces=n_pieces, sigma=sigma, random_state=rng)
    p = int(pieces.max()) + 1
    radius = None if thickness is None else grid.inner_radius(sp, sn)
    merge = merge_pieces(pieces, vis, graph, crease, tau=tau, kappa=kappa, smooth=smooth,
                         measure=measure, radius=radius, thickness=thickness,
                         smooth_thickness=smooth_thickness)
    k = merge.n_auto if n_parts is None else n_parts
    if k > p:
        warnings.warn(f"n_parts={k} cannot be reached: the over-segmentation has {p} pieces",
                      PointpartsWarning, stacklevel=2)
        k = p
    parent, depth, cluster = _tree_from_merges(merge, p, k)
    if max_depth is not None and max_depth > 0 and depth.max() > max_depth:
        parent, depth, cluster = _limit_depth(parent, depth, cluster, max_depth)
    leaves = np.flatnonzero(~np.isin(np.arange(len(parent)), parent))
    piece_leaf = np.zeros(p, dtype=np.int64)
    for leaf in leaves:
        piece_leaf[_members(int(cluster[leaf]), merge.merges, p)] = leaf
    sample_node = piece_leaf[pieces]

    # Every point takes its geodesically nearest sample, then boundaries are cut.
    kd = cKDTree(local)
    n_band = min(32, n - 1)
    nd, ni = kd.query(local, k=n_band + 1)
    rows = np.repeat(np.arange(n), 8)
    cols = ni[:, 1:9].ravel()
    lengths = np.maximum(nd[:, 1:9].ravel(), 1e-12)
    point_graph = symmetrize(csr_array((lengths, (rows, cols)), shape=(n, n)))
    _, _, source = dijkstra(point_graph, directed=False, indices=samples, min_only=True,
                            return_predecessors=True)
    lost = source < 0
    if lost.any():
        source[lost] = samples[cKDTree(sp).query(local[lost])[1]]
    sample_of = np.full(n, -1, dtype=np.int64)
    sample_of[samples] = np.arange(s)
    patch = sample_of[source]
    point_node = sample_node[patch]
    band = np.zeros(n, dtype=bool)
    if len(leaves) > 1 and boundary == "mincut":
        point_node, band = _refine(local, normals, point_graph, point_node, ni[:, 1:], leaves)

    size = _subtree_sizes(parent, point_node)
    rep_sample = np.zeros(len(parent), dtype=np.int64)
    weight = np.zeros(len(parent))
    for node, c in enumerate(cluster):
        members = np.flatnonzero(np.isin(pieces, _members(int(c), merge.merges, p)))
        sub = dist[np.ix_(members, members)]
        spread = np.where(np.isfinite(sub), sub, 1e9).sum(axis=1)
        rep_sample[node] = members[int(np.argmin(spread))]
        weight[node] = merge.convexity[c]
    representative = samples[rep_sample]
    tree = PartTree(parent=parent, depth=depth, size=size, representative=representative, weight=weight,
                    point_node=point_node)
    params = dict(n_parts=n_parts, n_samples=n_samples, resolution=resolution, n_pieces=n_pieces, tau=tau,
                  kappa=kappa, smooth=smooth, measure=measure, thickness=thickness,
                  smooth_thickness=smooth_thickness, sigma=sigma, delta=delta,
                  boundary=boundary, max_points=max_points, n_auto=int(merge.n_auto),
                  grid_ambiguity=float(grid.ambiguity))
    log.debug("convexity: %d samples, %d pieces, %d parts (automatic %d)", s, p, len(leaves), merge.n_auto)
    # Membership in the children of the first split, as the paper defines it from the distances
    # to their representatives: P(i in c) proportional to 1 / d(i, rep_c).
    membership = None
    first = tree.children(0)
    if len(first):
        to_rep = dist[:, rep_sample[first]].astype(np.float64)
        closeness = np.where(np.isfinite(to_rep), 1.0 / np.maximum(to_rep, 1e-12), 0.0)
        total = closeness.sum(axis=1, keepdims=True)
        top = np.arange(len(parent))
        while (depth[top] > 1).any():
            top = np.where(depth[top] > 1, parent[top], top)
        own = (top[sample_node][:, None] == first[None, :]).astype(np.float64)
        closeness = np.where(total > 0, closeness / np.maximum(total, 1e-300), own)
        membership = closeness[patch]
    result = Decomposition(labels=relabel_sequential(point_node), tree=tree, membership=membership,
                           boundary_mask=band, base_indices=samples, patch=patch, normals=normals,
                           params=params)
    return result if keep is None else _expand(result, all_points, all_normals, keep)


def _subtree_sizes(parent: np.ndarray, point_node: np.ndarray) -> np.ndarray:
    """Points under every node (children come after their parents in ``parent``)."""
    size = np.bincount(point_node, minlength=len(parent)).astype(np.int64)
    for node in range(len(parent) - 1, 0, -1):
        size[parent[node]] += size[node]
    return size


def _expand(part: Decomposition, points: np.ndarray, normals: np.ndarray, keep: np.ndarray) -> Decomposition:
    """The decomposition of the subset ``points[keep]`` carried to every point by its nearest subset point."""
    nearest = cKDTree(points[keep]).query(points)[1]
    tree = part.tree
    point_node = tree.point_node[nearest]
    size = _subtree_sizes(tree.parent, point_node)
    full = PartTree(parent=tree.parent, depth=tree.depth, size=size, representative=keep[tree.representative],
                    weight=tree.weight, point_node=point_node)
    membership = None if part.membership is None else part.membership[nearest]
    return Decomposition(labels=relabel_sequential(point_node), tree=full, membership=membership,
                         boundary_mask=part.boundary_mask[nearest], base_indices=keep[part.base_indices],
                         patch=part.patch[nearest], normals=normals, params=part.params)


def _refine(points: np.ndarray, normals: np.ndarray, graph: csr_array, node: np.ndarray,
            neighbours: np.ndarray, leaves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Min-cut boundaries: points with another part among their neighbours are cut between the two."""
    index = np.full(int(leaves.max()) + 1, -1, dtype=np.int64)
    index[leaves] = np.arange(len(leaves))
    label = index[node]
    other = label[neighbours]
    differs = other != label[:, None]
    band = differs.any(axis=1)
    membership = np.zeros((len(points), len(leaves)))
    membership[np.arange(len(points)), label] = 1.0
    rows = np.flatnonzero(band)
    if rows.size:
        votes = np.where(differs[rows], other[rows], -1)
        second = np.array([np.bincount(v[v >= 0]).argmax() for v in votes])
        membership[rows, label[rows]] = 0.5
        membership[rows, second] = 0.5
    edges = edge_distances(graph, points, normals)
    hard, _ = refine_boundaries(graph, symmetrize(edges.angular), membership, mean_angular=edges.mean_angular)
    # A part that lies almost wholly in the band can be cut down to a few points: keep its own.
    before = np.bincount(label, minlength=len(leaves))
    shrunk = np.bincount(hard, minlength=len(leaves)) < 0.5 * before
    if shrunk.any():
        restore = shrunk[label]
        hard[restore] = label[restore]
    return leaves[hard], band
