"""Neighbourhood graphs on the base set: k-NN and local 2D Delaunay one-rings (docs/ALGORITHM.md §3)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_array, csr_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, QhullError, cKDTree

from .._validation import check_int, check_normals, check_points, query_threads

__all__ = ["connected_parts", "delaunay_graph", "knn_graph", "symmetrize"]

_MIN_LENGTH = 1e-12


def _edges_to_graph(rows: np.ndarray, cols: np.ndarray, points: np.ndarray) -> csr_array:
    """Directed graph with Euclidean edge lengths (floored so no edge has weight zero)."""
    n = len(points)
    length = np.linalg.norm(points[cols] - points[rows], axis=1)
    scale = max(float(np.ptp(points, axis=0).max()), 1.0) if n else 1.0
    length = np.maximum(length, _MIN_LENGTH * scale)
    graph = coo_array((length, (rows, cols)), shape=(n, n)).tocsr()
    graph.sum_duplicates()
    return graph


def knn_graph(points: np.ndarray, *, n_neighbors: int = 22) -> csr_array:
    """Directed k-nearest-neighbour graph: i -> j for the k points nearest to i.

    Parameters
    ----------
    points : (m, 3) float64
    n_neighbors : int, default=22
        Neighbours per point (capped at m - 1).

    Returns
    -------
    (m, m) csr_array
        Entry (i, j) is the Euclidean length of edge i -> j.

    Examples
    --------
    >>> g = knn_graph(np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0]]), n_neighbors=1)
    >>> g.toarray().tolist()
    [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]
    """
    points = check_points(points, min_points=2)
    n_neighbors = check_int(n_neighbors, name="n_neighbors", minimum=1)
    return _knn_graph(points, n_neighbors)


def _knn_graph(points: np.ndarray, n_neighbors: int) -> csr_array:
    """:func:`knn_graph` of valid points, m >= 2 (the pipelines' entry: no checks, no copies)."""
    m = len(points)
    k = min(n_neighbors, m - 1)
    _, idx = cKDTree(points).query(points, k=k + 1)
    rows = np.repeat(np.arange(m), k + 1)
    cols = idx.ravel()
    keep = rows != cols
    rows, cols = rows[keep], cols[keep]
    # A point coincident with others may not list itself first; keep k edges per point.
    order = np.argsort(rows, kind="stable")
    rows, cols = rows[order], cols[order]
    first = np.searchsorted(rows, np.arange(m))
    rank = np.arange(len(rows)) - first[rows]
    keep = rank < k
    return _edges_to_graph(rows[keep], cols[keep], points)


def _tangent_basis(normal: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal basis of the plane orthogonal to ``normal``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)])


def delaunay_graph(points: np.ndarray, normals: np.ndarray | None = None, *,
                   n_neighbors: int = 22) -> csr_array:
    """Directed local-Delaunay graph: i -> j for the one-ring of i (Floater & Reimers 2001).

    The ``n_neighbors`` points nearest to p_i are projected with p_i onto its tangent plane
    (orthogonal to N_i, or to the least-squares plane when no normals are given) and
    triangulated in 2D; the neighbours of i are the points sharing a Delaunay edge with it.
    Where the triangulation fails, the nearest neighbours are used instead.

    Parameters
    ----------
    points : (m, 3) float64
    normals : (m, 3) float64, optional
        Unit normals defining the tangent planes.
    n_neighbors : int, default=22
        Maximum neighbourhood size K.

    Returns
    -------
    (m, m) csr_array
        Entry (i, j) is the Euclidean length of edge i -> j.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(7.0), np.arange(7.0)), -1).reshape(-1, 2)
    >>> grid = np.column_stack([g[:, 0] + 0.5 * g[:, 1], g[:, 1] * np.sqrt(3) / 2, 0 * g[:, 0]])
    >>> ring = delaunay_graph(grid, np.tile([0.0, 0, 1], (49, 1)))[[24]].indices
    >>> sorted(np.round(np.linalg.norm(grid[ring] - grid[24], axis=1), 6).tolist())
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    """
    points = check_points(points, min_points=2)
    n_neighbors = check_int(n_neighbors, name="n_neighbors", minimum=3)
    if normals is not None:
        normals = check_normals(normals, len(points))
    return _delaunay_graph(points, normals, n_neighbors)


def _delaunay_graph(points: np.ndarray, normals: np.ndarray | None, n_neighbors: int) -> csr_array:
    """:func:`delaunay_graph` of valid arrays, m >= 2 (the pipelines' entry: no checks, no copies)."""
    m = len(points)
    k = min(n_neighbors, m - 1)
    _, idx = cKDTree(points).query(points, k=k + 1)
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    for i in range(m):
        nb = idx[i][idx[i] != i][:k]
        local = np.vstack([points[i], points[nb]]) - points[i]
        if normals is not None:
            axis = normals[i]
        else:
            axis = np.linalg.eigh(local.T @ local)[1][:, 0]
        flat = local @ _tangent_basis(axis).T
        ring = nb
        if len(nb) >= 3:
            try:
                tri = Delaunay(flat)
                indptr, neighbours = tri.vertex_neighbor_vertices
                found = neighbours[indptr[0] : indptr[1]]
                found = found[(found > 0) & (found <= len(nb))]
                if found.size:
                    ring = nb[found - 1]
            except (QhullError, ValueError):
                ring = nb
        rows.append(np.full(len(ring), i))
        cols.append(ring)
    return _edges_to_graph(np.concatenate(rows), np.concatenate(cols), points)


def symmetrize(graph: csr_array) -> csr_array:
    """Undirected version G_sym: edge {i, j} when i -> j or j -> i (lengths by the maximum).

    Examples
    --------
    >>> g = csr_array(np.array([[0.0, 2.0], [0.0, 0.0]]))
    >>> symmetrize(g).toarray().tolist()
    [[0.0, 2.0], [2.0, 0.0]]
    """
    graph = csr_array(graph)
    return csr_array(graph.maximum(graph.T))


def connected_parts(graph: csr_array) -> tuple[int, np.ndarray]:
    """Connected components of the undirected version of ``graph``.

    Returns
    -------
    n_parts : int
    labels : (m,) int64
        Component of every node, numbered by first node.

    Examples
    --------
    >>> g = csr_array(np.array([[0, 1.0, 0], [0, 0, 0], [0, 0, 0]]))
    >>> n, lab = connected_parts(g)
    >>> n, lab.tolist()
    (2, [0, 0, 1])
    """
    n, labels = connected_components(csr_array(graph), directed=True, connection="weak")
    return int(n), labels.astype(np.int64)


def _isolated_points(points: np.ndarray, *, n_neighbors: int = 8, factor: float = 4.0,
                     tree: cKDTree | None = None, distances: np.ndarray | None = None) -> np.ndarray:
    """Points (m, 3) cut off from the sampled surface: stray returns, not samples of it.

    Let r be ``factor`` times the median distance of a point to its ``n_neighbors``-th
    neighbour. A point with at least that many neighbours within r is dense; a point is
    isolated when no chain of steps shorter than r joins it to a dense point. A surface sampled
    unevenly (a scan's grazing or far side) stays joined to its dense parts; an outlier in empty
    space, or a small cluster of them, does not. Uniform samples of a surface have no point
    over 2.3 times the median (psb-dev, 20K points), so nothing is isolated in them; single-view
    scans of psb-dev lose at most 11 of 20K points, and 88 % of 1 % outliers scattered in the
    box are found (the others lie near the surface).

    ``tree`` (a k-d tree of the points) and ``distances`` (m, > n_neighbors), each point's sorted
    distances to its nearest points, itself first: a query already made, reused.

    Returns
    -------
    (m,) bool

    Examples
    --------
    >>> t = np.linspace(0, 1, 30)
    >>> sheet = np.column_stack([np.repeat(t, 30), np.tile(t, 30), np.zeros(900)])
    >>> stray = np.array([[0.5, 0.5, 3.0], [0.5, 0.52, 3.0]])
    >>> np.flatnonzero(_isolated_points(np.vstack([sheet, stray]))).tolist()
    [900, 901]
    """
    m = len(points)
    if m <= n_neighbors:
        return np.zeros(m, dtype=bool)
    if tree is None:
        tree = cKDTree(points)
    if distances is None:
        distances = tree.query(points, k=n_neighbors + 1, workers=query_threads())[0]
    reach = distances[:, n_neighbors]
    radius = factor * float(np.median(reach))
    sparse = np.flatnonzero(reach > radius)
    if not sparse.size:
        return np.zeros(m, dtype=bool)
    near = tree.query_ball_point(points[sparse], radius, return_sorted=False)
    rows = np.repeat(sparse, [len(j) for j in near])
    cols = np.concatenate(near).astype(np.int64)
    _, part = connected_parts(_edges_to_graph(rows, cols, points))
    dense = np.ones(m, dtype=bool)
    dense[sparse] = False
    joined = np.zeros(int(part.max()) + 1, dtype=bool)
    joined[part[dense]] = True
    return ~joined[part]
