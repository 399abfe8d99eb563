"""Segmentation metrics of the Princeton Segmentation Benchmark (Chen et al. 2009).

Every metric compares two labellings ``a`` and ``b`` of the same elements (faces of a mesh or
points of a cloud). ``a`` is the segmentation being judged, ``b`` the reference (a human
segmentation). Labels are arbitrary integers (``-1`` is an ordinary label here); only the
partition they induce matters. On a mesh, pass the face areas as ``weights`` so that the
measure of a set of faces is its area, as the benchmark does; without weights every element
counts once.

The region-based metrics (Rand Index, Hamming distance, consistency errors) all derive from
one contingency table (:func:`contingency_table`), which can be computed once and passed in
as ``table=``. Cut Discrepancy needs the geometry: :class:`CutDiscrepancy` holds the mesh (or
point-cloud) graph, turns a labelling into its cut once (:meth:`CutDiscrepancy.cut`) and
compares cuts cheaply, so that many segmentations of one model are scored without repeating
the shortest-path searches.

References
----------
.. [1] X. Chen, A. Golovinskiy, T. Funkhouser, "A Benchmark for 3D Mesh Segmentation",
   ACM Transactions on Graphics 28(3) (SIGGRAPH), 2009.
.. [2] H. Laga, H. Takahashi, M. Nakajima, "A Multiscale Decomposition of Point-sampled 3D
   Objects", IPSJ SIG Technical Report (CG-119), 2005.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .._validation import check_int, check_labels, check_points
from ..errors import InvalidInputError

__all__ = [
    "ConsistencyError",
    "Cut",
    "CutDiscrepancy",
    "HammingDistance",
    "consistency_error",
    "contingency_table",
    "cut_discrepancy",
    "cut_discrepancy_points",
    "hamming_distance",
    "rand_index_error",
    "segmentation_scores",
]


class HammingDistance(NamedTuple):
    """Hamming distance of a segmentation to a reference; unpacks as ``rm, rf, hd``."""

    rm: float
    """Missing rate: measure of the reference regions outside their best match in ``a``."""
    rf: float
    """False-alarm rate: measure of the regions of ``a`` outside their best match in ``b``."""
    hd: float
    """Hamming distance, ``(rm + rf) / 2``."""


class ConsistencyError(NamedTuple):
    """Global and local consistency errors; unpacks as ``gce, lce``."""

    gce: float
    lce: float


def _labels_pair(a: Any, b: Any, weights: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    a = check_labels(a, name="a")
    b = check_labels(b, a.shape[0], name="b")
    if a.shape[0] == 0:
        msg = "a and b must hold at least one label, got 0"
        raise InvalidInputError(msg)
    if weights is None:
        return a, b, None
    try:
        w = np.array(weights, dtype=np.float64)
    except (TypeError, ValueError):
        msg = f"weights must be numeric, got {type(weights).__name__}"
        raise InvalidInputError(msg) from None
    if w.shape != a.shape:
        msg = f"weights must have shape {a.shape} (one per label), got {w.shape}"
        raise InvalidInputError(msg)
    if not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
        msg = "weights must be finite, non-negative and not all zero"
        raise InvalidInputError(msg)
    return a, b, w


def contingency_table(a: Any, b: Any, *, weights: Any = None) -> sp.csr_array:
    """Contingency table of two labellings: the measure of every pair of regions' overlap.

    Parameters
    ----------
    a, b : (n,) int
        Two labellings of the same n elements (any integer values).
    weights : (n,) float, default=None
        Measure of each element (face areas on a mesh); None counts elements.

    Returns
    -------
    (ka, kb) scipy.sparse.csr_array of float64
        Entry (i, j) is the total weight of the elements with the i-th smallest label of
        ``a`` and the j-th smallest label of ``b``.

    Raises
    ------
    InvalidInputError
        If the labellings differ in length, are empty or not integers, or weights are bad.

    Examples
    --------
    >>> contingency_table([0, 0, 1, 1], [5, 5, 5, 7]).toarray().tolist()
    [[2.0, 0.0], [1.0, 1.0]]
    """
    a, b, w = _labels_pair(a, b, weights)
    return _table(a, b, w)


def _table(a: np.ndarray, b: np.ndarray, w: np.ndarray | None) -> sp.csr_array:
    _, ia = np.unique(a, return_inverse=True)
    _, ib = np.unique(b, return_inverse=True)
    ia, ib = ia.ravel(), ib.ravel()
    data = np.ones(a.shape[0]) if w is None else w
    shape = (int(ia.max()) + 1, int(ib.max()) + 1)
    table = sp.coo_array((data, (ia, ib)), shape=shape).tocsr()
    table.sum_duplicates()
    return table


def _get_table(a: Any, b: Any, weights: Any, table: sp.sparray | None) -> tuple[sp.csr_array, float]:
    """The contingency table (given or computed) and the sum of squared element weights."""
    a, b, w = _labels_pair(a, b, weights)
    if table is None:
        table = _table(a, b, w)
    else:
        table = sp.csr_array(table, dtype=np.float64)
        total = a.shape[0] if w is None else w.sum()
        if not np.isclose(table.sum(), total, rtol=1e-9, atol=0):
            msg = f"table does not match a, b and weights: it sums to {table.sum()}, expected {total}"
            raise InvalidInputError(msg)
    squares = float(a.shape[0]) if w is None else float(np.dot(w, w))
    return table, squares


def rand_index_error(a: Any, b: Any, *, weights: Any = None, table: sp.sparray | None = None) -> float:
    """Rand Index error (1 - Rand index): the share of element pairs the two labellings disagree on.

    A pair of distinct elements disagrees when one labelling puts them in the same region and
    the other does not. With weights, the pair (f, g) counts ``w_f * w_g``.

    Parameters
    ----------
    a, b : (n,) int
        Segmentation and reference labels.
    weights : (n,) float, default=None
        Element measures (face areas); None counts every element once.
    table : (ka, kb) sparse array, default=None
        ``contingency_table(a, b, weights=weights)``, if already computed.

    Returns
    -------
    float
        In [0, 1]; 0 when the labellings are equal up to renaming. Defined as 0 when n = 1.

    Raises
    ------
    InvalidInputError
        If the labellings differ in length, are empty or not integers, or weights are bad.

    Notes
    -----
    With ``n_ij`` the table entries, ``a_i`` and ``b_j`` its row and column sums,
    ``W = sum(w)`` and ``Q = sum(w**2)``, the disagreeing pair mass is
    ``(sum a_i**2 + sum b_j**2 - 2 sum n_ij**2) / 2`` (self pairs cancel out) and the total
    pair mass is ``(W**2 - Q) / 2``. Without weights this is Chen et al.'s
    ``1 - RI`` with ``RI = C(n, 2)**-1 sum_{i<j} [C_ij P_ij + (1 - C_ij)(1 - P_ij)]`` [1]_.

    References
    ----------
    .. [1] X. Chen, A. Golovinskiy, T. Funkhouser, "A Benchmark for 3D Mesh Segmentation",
       ACM Transactions on Graphics 28(3), 2009, section 4.3.

    Examples
    --------
    >>> rand_index_error([0, 0, 1, 1], [0, 0, 0, 1])
    0.5
    >>> rand_index_error([0, 0, 1], [4, 4, 2])
    0.0
    """
    table, squares = _get_table(a, b, weights, table)
    total = float(table.sum())
    pairs = total * total - squares
    if pairs <= 0:
        return 0.0
    rows = np.asarray(table.sum(axis=1)).ravel()
    cols = np.asarray(table.sum(axis=0)).ravel()
    disagree = np.dot(rows, rows) + np.dot(cols, cols) - 2.0 * np.dot(table.data, table.data)
    return float(min(max(disagree / pairs, 0.0), 1.0))


def hamming_distance(
    a: Any, b: Any, *, weights: Any = None, table: sp.sparray | None = None
) -> HammingDistance:
    """Hamming distance of segmentation ``a`` to reference ``b``: missing and false-alarm rates.

    Parameters
    ----------
    a : (n,) int
        Segmentation being judged (Chen et al.'s S1).
    b : (n,) int
        Reference segmentation (S2, the ground truth).
    weights : (n,) float, default=None
        Element measures (face areas); None counts every element once.
    table : (ka, kb) sparse array, default=None
        ``contingency_table(a, b, weights=weights)``, if already computed.

    Returns
    -------
    HammingDistance
        ``(rm, rf, hd)``, each in [0, 1).

    Raises
    ------
    InvalidInputError
        If the labellings differ in length, are empty or not integers, or weights are bad.

    Notes
    -----
    Following [1]_: ``D_H(S1 => S2) = sum_j |R2_j minus R1_t(j)|`` where ``R1_t(j)`` is the
    region of S1 that overlaps the reference region ``R2_j`` most, so
    ``Rm = D_H(S1 => S2) / |S| = 1 - sum_j max_i n_ij / W`` and
    ``Rf = D_H(S2 => S1) / |S| = 1 - sum_i max_j n_ij / W``, ``HD = (Rm + Rf) / 2``.
    A segmentation coarser than the reference has ``Rm = 0`` and ``Rf > 0``; a finer one has
    ``Rf = 0``. Ties in the best match do not change the value.

    References
    ----------
    .. [1] X. Chen, A. Golovinskiy, T. Funkhouser, "A Benchmark for 3D Mesh Segmentation",
       ACM Transactions on Graphics 28(3), 2009, section 4.2.

    Examples
    --------
    >>> hamming_distance([0, 0, 0, 0], [0, 0, 1, 1])
    HammingDistance(rm=0.0, rf=0.5, hd=0.25)
    """
    table, _ = _get_table(a, b, weights, table)
    total = float(table.sum())
    best_for_b = float(np.asarray(table.max(axis=0).toarray()).sum())
    best_for_a = float(np.asarray(table.max(axis=1).toarray()).sum())
    rm = max(0.0, 1.0 - best_for_b / total)
    rf = max(0.0, 1.0 - best_for_a / total)
    return HammingDistance(rm, rf, 0.5 * (rm + rf))


def consistency_error(
    a: Any, b: Any, *, weights: Any = None, table: sp.sparray | None = None
) -> ConsistencyError:
    """Global and local consistency errors (GCE, LCE) of two segmentations.

    Both are 0 when one segmentation refines the other, so they do not punish a difference
    of granularity, only inconsistent boundaries.

    Parameters
    ----------
    a, b : (n,) int
        Segmentation and reference labels (the measures are symmetric).
    weights : (n,) float, default=None
        Element measures (face areas); None counts every element once.
    table : (ka, kb) sparse array, default=None
        ``contingency_table(a, b, weights=weights)``, if already computed.

    Returns
    -------
    ConsistencyError
        ``(gce, lce)``, each in [0, 1), ``lce <= gce``.

    Raises
    ------
    InvalidInputError
        If the labellings differ in length, are empty or not integers, or weights are bad.

    Notes
    -----
    Following [1]_: for an element f with region ``R(S1, f)`` in S1 and ``R(S2, f)`` in S2,
    ``E(S1, S2, f) = |R(S1, f) minus R(S2, f)| / |R(S1, f)|``;
    ``GCE = min(sum_f w_f E(S1, S2, f), sum_f w_f E(S2, S1, f)) / W`` and
    ``LCE = sum_f w_f min(E(S1, S2, f), E(S2, S1, f)) / W``. In table terms an element of
    cell (i, j) has ``E(S1, S2, f) = (a_i - n_ij) / a_i``. Without weights (w = 1) these are
    exactly the paper's definitions.

    References
    ----------
    .. [1] X. Chen, A. Golovinskiy, T. Funkhouser, "A Benchmark for 3D Mesh Segmentation",
       ACM Transactions on Graphics 28(3), 2009, section 4.4.

    Examples
    --------
    >>> consistency_error([0, 0, 1, 1], [0, 0, 0, 1])
    ConsistencyError(gce=0.25, lce=0.125)
    >>> consistency_error([0, 0, 1, 1], [0, 1, 2, 3])  # b refines a
    ConsistencyError(gce=0.0, lce=0.0)
    """
    table, _ = _get_table(a, b, weights, table)
    coo = table.tocoo()
    rows = np.asarray(table.sum(axis=1)).ravel()
    cols = np.asarray(table.sum(axis=0)).ravel()
    n = coo.data
    e12 = (rows[coo.row] - n) / rows[coo.row]
    e21 = (cols[coo.col] - n) / cols[coo.col]
    total = float(n.sum())
    gce = min(float(np.dot(n, e12)), float(np.dot(n, e21))) / total
    lce = float(np.dot(n, np.minimum(e12, e21))) / total
    return ConsistencyError(max(gce, 0.0), max(lce, 0.0))


@dataclass(frozen=True, eq=False)
class Cut:
    """The cut of one labelling on a :class:`CutDiscrepancy` graph.

    Attributes
    ----------
    nodes : (c,) int64
        Graph nodes on the cut (mesh vertices on an edge between faces of different labels,
        or cloud points with a neighbour of another label).
    distance : (v,) float64 or None
        Shortest-path distance of every graph node to the nearest cut node; None when the
        cut is empty.
    """

    nodes: np.ndarray
    distance: np.ndarray | None


class CutDiscrepancy:
    """Cut Discrepancy of segmentations on one mesh or point cloud.

    Build it once per shape with :meth:`from_mesh` or :meth:`from_points`, turn every
    labelling into a :class:`Cut` with :meth:`cut` (one multi-source Dijkstra search), then
    compare cuts with :meth:`discrepancy` at the cost of an index lookup. Calling the object
    on two labellings does both steps.

    Parameters
    ----------
    graph : (v, v) sparse array
        Symmetric graph with edge lengths.
    labels_to_cut : callable
        Maps a validated (e,) int64 labelling to the (c,) cut nodes.
    n_elements : int
        Number of labelled elements (faces or points).
    avg_radius : float
        Normalising length (average distance of the surface to its centroid).

    Notes
    -----
    What is computed, with C1 and C2 the cut nodes of the two labellings and ``d_G`` the
    shortest-path distance along graph edges (mesh edges, as the benchmark's own code does;
    k-NN edges on a cloud)::

        CD(S1, S2) = (sum_{p in C1} d_G(p, C2) + sum_{q in C2} d_G(q, C1))
                     / ((|C1| + |C2|) * avgRadius)

    that is the mean, over the cut nodes of both segmentations pooled, of the distance to the
    other segmentation's cut, divided by avgRadius, the area-weighted mean distance from the
    face centroids to the area-weighted centroid (for a cloud: the mean distance of the
    points to their centroid). Chen et al. [1]_ describe CD as "the mean of the directional
    functions in both directions" divided by avgRadius, while their displayed formula is the
    sum ``DCD(S1 => S2) + DCD(S2 => S1)``; the pooled mean above is the reading of the text
    that the benchmark's code is reported to implement, and equals the mean of the two
    directional means when both cuts have the same number of nodes. Multiply by about 2 to
    compare with values computed by the displayed formula.

    CD is undefined (NaN here) when either cut is empty (a segmentation with one region).
    Cut nodes that cannot reach the other cut (another connected component) are left out of
    the mean; if none can, CD is NaN. Distances follow mesh edges, so they overestimate true
    geodesics by a few percent on irregular triangulations.

    References
    ----------
    .. [1] X. Chen, A. Golovinskiy, T. Funkhouser, "A Benchmark for 3D Mesh Segmentation",
       ACM Transactions on Graphics 28(3), 2009, section 4.1.

    Examples
    --------
    >>> v = np.array([[x, y, 0.0] for x in range(4) for y in range(2)])
    >>> f = np.array([[2 * x, 2 * x + 2, 2 * x + 3] for x in range(3)]
    ...              + [[2 * x, 2 * x + 3, 2 * x + 1] for x in range(3)])
    >>> cd = CutDiscrepancy.from_mesh(v, f)
    >>> a = np.array([0, 1, 1, 0, 1, 1])  # cut at x = 1
    >>> b = np.array([0, 0, 1, 0, 0, 1])  # cut at x = 2
    >>> round(cd(a, b) * cd.avg_radius, 6)  # every cut vertex is one edge from the other cut
    1.0
    """

    def __init__(self, graph: sp.sparray, labels_to_cut: Any, n_elements: int, avg_radius: float) -> None:
        self.graph = sp.csr_array(graph)
        self._labels_to_cut = labels_to_cut
        self.n_elements = int(n_elements)
        self.avg_radius = float(avg_radius)

    @classmethod
    def from_mesh(cls, vertices: Any, faces: Any) -> CutDiscrepancy:
        """Cut Discrepancy on a triangle mesh, for per-face labels.

        Parameters
        ----------
        vertices : (v, 3) float64
        faces : (f, 3) int64

        Returns
        -------
        CutDiscrepancy

        Raises
        ------
        InvalidInputError
            If the arrays have the wrong shape, a face index is out of range, or the mesh
            has zero area.
        """
        v = check_points(vertices, name="vertices")
        f = _check_faces(faces, len(v))
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        edges.sort(axis=1)
        edge_face = np.tile(np.arange(len(f)), 3)
        key = edges[:, 0] * len(v) + edges[:, 1]
        order = np.argsort(key, kind="stable")
        key, edges, edge_face = key[order], edges[order], edge_face[order]
        start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        unique_edges = edges[start]
        length = np.maximum(np.linalg.norm(v[unique_edges[:, 0]] - v[unique_edges[:, 1]], axis=1), 1e-12)
        n = len(v)
        graph = sp.coo_array(
            (np.r_[length, length], (np.r_[unique_edges[:, 0], unique_edges[:, 1]],
                                     np.r_[unique_edges[:, 1], unique_edges[:, 0]])),
            shape=(n, n),
        ).tocsr()

        def labels_to_cut(labels: np.ndarray) -> np.ndarray:
            lab = labels[edge_face]
            differs = np.minimum.reduceat(lab, start) != np.maximum.reduceat(lab, start)
            return np.unique(unique_edges[differs])

        cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        area = 0.5 * np.linalg.norm(cross, axis=1)
        if not area.sum() > 0:
            msg = "the mesh has zero surface area"
            raise InvalidInputError(msg)
        centroid_f = v[f].mean(axis=1)
        center = area @ centroid_f / area.sum()
        avg_radius = float(area @ np.linalg.norm(centroid_f - center, axis=1) / area.sum())
        return cls(graph, labels_to_cut, len(f), avg_radius)

    @classmethod
    def from_points(cls, points: Any, *, n_neighbors: int = 8) -> CutDiscrepancy:
        """Cut Discrepancy on a point cloud, for per-point labels, over a k-NN graph.

        Parameters
        ----------
        points : (n, 3) float64
        n_neighbors : int, default=8
            Neighbours per point in the (symmetrised) graph.

        Returns
        -------
        CutDiscrepancy

        Raises
        ------
        InvalidInputError
            If ``points`` is not (n, 3) with n > n_neighbors, or all points coincide.
        """
        k = check_int(n_neighbors, name="n_neighbors", minimum=1)
        p = check_points(points, min_points=k + 1)
        _, idx = cKDTree(p).query(p, k=k + 1)
        pairs = np.sort(np.c_[np.repeat(np.arange(len(p)), k), idx[:, 1:].ravel()], axis=1)
        pairs = np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)
        length = np.maximum(np.linalg.norm(p[pairs[:, 0]] - p[pairs[:, 1]], axis=1), 1e-12)
        edge_rows = np.r_[pairs[:, 0], pairs[:, 1]]
        edge_cols = np.r_[pairs[:, 1], pairs[:, 0]]
        graph = sp.coo_array((np.r_[length, length], (edge_rows, edge_cols)), shape=(len(p), len(p))).tocsr()

        def labels_to_cut(labels: np.ndarray) -> np.ndarray:
            differs = labels[edge_rows] != labels[edge_cols]
            return np.unique(edge_rows[differs])

        radius = float(np.linalg.norm(p - p.mean(axis=0), axis=1).mean())
        if not radius > 0:
            msg = "points must not all coincide"
            raise InvalidInputError(msg)
        return cls(graph, labels_to_cut, len(p), radius)

    def cut(self, labels: Any) -> Cut:
        """The cut nodes of a labelling and the distance field to them.

        Parameters
        ----------
        labels : (e,) int
            One label per face (mesh) or point (cloud).

        Returns
        -------
        Cut

        Raises
        ------
        InvalidInputError
            If ``labels`` does not have one integer per element.
        """
        labels = check_labels(labels, self.n_elements)
        nodes = self._labels_to_cut(labels).astype(np.int64)
        if nodes.size == 0:
            return Cut(nodes=nodes, distance=None)
        distance = dijkstra(self.graph, directed=False, indices=nodes, min_only=True)
        return Cut(nodes=nodes, distance=np.asarray(distance, dtype=np.float64))

    def discrepancy(self, cut_a: Cut, cut_b: Cut) -> float:
        """Cut Discrepancy of two cuts made by :meth:`cut` (NaN if one is empty).

        Parameters
        ----------
        cut_a, cut_b : Cut

        Returns
        -------
        float
            Non-negative; 0 for equal cuts; NaN when undefined (see the class Notes).
        """
        if cut_a.distance is None or cut_b.distance is None:
            return float("nan")
        d = np.r_[cut_b.distance[cut_a.nodes], cut_a.distance[cut_b.nodes]]
        d = d[np.isfinite(d)]
        if d.size == 0:
            return float("nan")
        return float(d.mean() / self.avg_radius)

    def __call__(self, a: Any, b: Any) -> float:
        """Cut Discrepancy of two labellings: ``discrepancy(cut(a), cut(b))``."""
        return self.discrepancy(self.cut(a), self.cut(b))


def _check_faces(faces: Any, n_vertices: int) -> np.ndarray:
    arr = np.asarray(faces)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        msg = f"faces must have shape (f, 3) with f > 0, got {arr.shape}"
        raise InvalidInputError(msg)
    if not np.issubdtype(arr.dtype, np.integer):
        msg = f"faces must hold integer vertex indices, got dtype {arr.dtype}"
        raise InvalidInputError(msg)
    if arr.min() < 0 or arr.max() >= n_vertices:
        msg = f"faces index vertices 0..{n_vertices - 1}, got indices {arr.min()}..{arr.max()}"
        raise InvalidInputError(msg)
    return arr.astype(np.int64)


def cut_discrepancy(vertices: Any, faces: Any, a: Any, b: Any) -> float:
    """Cut Discrepancy of two per-face segmentations of a triangle mesh.

    One-off form of :class:`CutDiscrepancy` (see its Notes for the exact definition).

    Parameters
    ----------
    vertices : (v, 3) float64
    faces : (f, 3) int64
    a, b : (f,) int
        Per-face labels.

    Returns
    -------
    float
        Mean distance along mesh edges from the cut vertices of each segmentation to the
        other's cut, over the mesh's average radius; NaN if either has a single region.

    Raises
    ------
    InvalidInputError
        If the mesh or the labels are malformed.

    Examples
    --------
    >>> v = np.array([[x, y, 0.0] for x in range(4) for y in range(2)])
    >>> f = np.array([[2 * x, 2 * x + 2, 2 * x + 3] for x in range(3)]
    ...              + [[2 * x, 2 * x + 3, 2 * x + 1] for x in range(3)])
    >>> cut_discrepancy(v, f, [0, 1, 1, 0, 1, 1], [0, 1, 1, 0, 1, 1])
    0.0
    """
    return CutDiscrepancy.from_mesh(vertices, faces)(a, b)


def cut_discrepancy_points(points: Any, a: Any, b: Any, *, n_neighbors: int = 8) -> float:
    """Cut Discrepancy of two per-point segmentations of a point cloud, over a k-NN graph.

    The cut of a labelling is the set of points with a graph neighbour of another label;
    distances follow the symmetrised k-NN graph; the normaliser is the mean distance of the
    points to their centroid. See :class:`CutDiscrepancy` for the formula.

    Parameters
    ----------
    points : (n, 3) float64
    a, b : (n,) int
        Per-point labels.
    n_neighbors : int, default=8
        Neighbours per point in the graph.

    Returns
    -------
    float
        NaN if either segmentation has a single region.

    Raises
    ------
    InvalidInputError
        If the points or labels are malformed.

    Examples
    --------
    >>> x = np.linspace(0.0, 1.0, 11)
    >>> pts = np.c_[x, np.zeros(11), np.zeros(11)]
    >>> lab = (x > 0.5).astype(int)
    >>> cut_discrepancy_points(pts, lab, lab, n_neighbors=2)
    0.0
    """
    return CutDiscrepancy.from_points(points, n_neighbors=n_neighbors)(a, b)


def segmentation_scores(
    a: Any, b: Any, *, weights: Any = None, table: sp.sparray | None = None
) -> dict[str, float]:
    """All region-based benchmark metrics of segmentation ``a`` against reference ``b``.

    Parameters
    ----------
    a, b : (n,) int
        Segmentation and reference labels.
    weights : (n,) float, default=None
        Element measures (face areas); None counts every element once.
    table : (ka, kb) sparse array, default=None
        ``contingency_table(a, b, weights=weights)``, if already computed.

    Returns
    -------
    dict
        Keys ``ri`` (Rand Index error), ``rm``, ``rf``, ``hd`` (Hamming), ``gce``, ``lce``;
        one contingency table is shared by all of them.

    Raises
    ------
    InvalidInputError
        If the labellings differ in length, are empty or not integers, or weights are bad.

    Examples
    --------
    >>> s = segmentation_scores([0, 0, 1, 1], [0, 0, 0, 1])
    >>> {k: round(v, 3) for k, v in s.items()}
    {'ri': 0.5, 'rm': 0.25, 'rf': 0.25, 'hd': 0.25, 'gce': 0.25, 'lce': 0.125}
    """
    a, b, w = _labels_pair(a, b, weights)
    table, _ = _get_table(a, b, w, table)
    rm, rf, hd = hamming_distance(a, b, weights=w, table=table)
    gce, lce = consistency_error(a, b, weights=w, table=table)
    return {
        "ri": rand_index_error(a, b, weights=w, table=table),
        "rm": rm,
        "rf": rf,
        "hd": hd,
        "gce": gce,
        "lce": lce,
    }
