"""Normals: PCA estimation and consistent outward orientation (docs/ALGORITHM.md §1)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_array
from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree
from scipy.spatial import cKDTree

from ._validation import check_int, check_normals, check_points, query_threads

__all__ = ["estimate_normals", "orient_normals", "smooth_normals", "surface_variation"]

_CHUNK = 200_000


def _local_pca(points: np.ndarray, n_neighbors: int, at: np.ndarray | None = None,
               neighbours: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Smallest eigenvector and surface variation of the k-neighbourhood of each point (of ``points[at]``).

    ``neighbours`` (n, >= k), each point's nearest points sorted by distance, itself first: a
    query of every point already made (``at`` None), read instead of a new one.
    """
    k = min(n_neighbors, len(points))
    tree = cKDTree(points) if neighbours is None else None
    centres = points if at is None else points[at]
    n = len(centres)
    normals = np.empty((n, 3))
    variation = np.empty(n)
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        if tree is None:
            idx = neighbours[start:stop, :k]
        else:
            _, idx = tree.query(centres[start:stop], k=k, workers=query_threads())
        nb = points[idx.reshape(stop - start, k)]
        nb = nb - nb.mean(axis=1, keepdims=True)
        cov = np.einsum("nki,nkj->nij", nb, nb)
        evals, evecs = np.linalg.eigh(cov)
        normals[start:stop] = evecs[:, :, 0]
        total = evals.sum(axis=1)
        variation[start:stop] = np.divide(evals[:, 0], total, out=np.zeros(stop - start), where=total > 0)
    return normals, variation


def surface_variation(points: np.ndarray, *, n_neighbors: int = 16) -> np.ndarray:
    """Surface variation λ0 / (λ0 + λ1 + λ2) of each point's neighbourhood (Pauly et al. 2002).

    Parameters
    ----------
    points : (n, 3) float64
    n_neighbors : int, default=16
        Neighbourhood size, the point included.

    Returns
    -------
    (n,) float64
        0 on a plane, up to 1/3 for isotropic scatter.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), -1).reshape(-1, 2)
    >>> plane = np.column_stack([g, np.zeros(25)])
    >>> float(surface_variation(plane, n_neighbors=9).max()) < 1e-12
    True
    """
    points = check_points(points)
    n_neighbors = check_int(n_neighbors, name="n_neighbors", minimum=3)
    return _local_pca(points, n_neighbors)[1]


def orient_normals(points: np.ndarray, normals: np.ndarray, *, n_neighbors: int = 10) -> np.ndarray:
    """Orient unoriented normals consistently and outward (Hoppe et al. 1992).

    A spanning tree of the k-nearest-neighbour graph is grown where neighbouring tangent
    planes agree (cost ``1 - |N_i . N_j|`` plus how far the edge leaves the tangent plane,
    which keeps the tree from jumping across thin sheets); normals are flipped along it.
    In every connected piece, the highest point's normal is made to point up, and the whole
    piece is flipped if its normals then point on the whole towards its centroid.

    Parameters
    ----------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit normals with arbitrary signs.
    n_neighbors : int, default=10
        Neighbours per point in the graph the tree is grown on.

    Returns
    -------
    (n, 3) float64
        The same normals with consistent signs.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p = rng.normal(size=(500, 3)); p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> signs = rng.choice([-1.0, 1.0], size=(500, 1))
    >>> n = orient_normals(p, p * signs)
    >>> bool(np.all(np.sum(n * p, axis=1) > 0))
    True
    """
    points = check_points(points)
    normals = check_normals(normals, len(points))
    return _orient_normals(points, normals, n_neighbors)


def _orient_normals(points: np.ndarray, normals: np.ndarray, n_neighbors: int,
                    query: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """:func:`orient_normals` of valid arrays, unit normals (no checks, no copies); ``query``, the
    distances and indices (n, >= n_neighbors + 1) of every point's nearest points sorted, itself
    first, a query already made."""
    n = len(points)
    if n < 2:
        return normals
    k = min(n_neighbors + 1, n)
    if query is None:
        dist, idx = cKDTree(points).query(points, k=k, workers=query_threads())
    else:
        dist, idx = query[0][:, :k], query[1][:, :k]
    rows = np.repeat(np.arange(n), k - 1)
    cols = idx[:, 1:].ravel()
    length = dist[:, 1:].ravel()
    keep = cols != rows
    rows, cols, length = rows[keep], cols[keep], length[keep]
    dots = np.abs(np.einsum("ij,ij->i", normals[rows], normals[cols]))
    edge = points[cols] - points[rows]
    safe = np.maximum(length, 1e-300)
    off_plane = np.abs(np.einsum("ij,ij->i", normals[rows], edge)) / safe
    mean_len = length.mean() if length.size else 1.0
    cost = (1.0 - dots) + off_plane + 1e-6 * (1.0 + length / max(mean_len, 1e-300))
    graph = coo_array((cost, (rows, cols)), shape=(n, n)).tocsr()
    graph = graph.maximum(graph.T)
    tree = minimum_spanning_tree(graph)
    tree = tree + tree.T
    n_comp, comp = connected_components(tree, directed=False)
    sign = np.ones(n)
    for c in range(n_comp):
        members = np.flatnonzero(comp == c)
        seed = members[np.argmax(points[members, 2])]
        order, pred = breadth_first_order(tree, seed, directed=False, return_predecessors=True)
        # Sign of each node relative to its tree parent, multiplied up to the seed by doubling.
        pos = np.empty(n, dtype=np.int64)
        pos[order] = np.arange(len(order))
        anc = pos[np.maximum(pred[order], 0)]
        anc[0] = 0
        rel = np.sign(np.einsum("ij,ij->i", normals[order], normals[order[anc]]))
        rel[rel == 0] = 1.0
        rel[0] = 1.0
        while np.any(anc != 0):
            rel = rel * rel[anc]
            anc = anc[anc]
        rel *= 1.0 if normals[seed, 2] >= 0 else -1.0
        sign[order] = rel
        oriented = normals[order] * rel[:, None]
        outward = np.einsum("ij,ij->i", oriented, points[order] - points[order].mean(axis=0))
        if outward.sum() < -0.1 * np.abs(outward).sum():
            sign[order] *= -1.0
    return normals * sign[:, None]


def estimate_normals(points: np.ndarray, *, n_neighbors: int = 16, orient: bool = True) -> np.ndarray:
    """PCA normals of a point cloud, oriented outward.

    Parameters
    ----------
    points : (n, 3) float64
    n_neighbors : int, default=16
        Points in each PCA neighbourhood, the point included.
    orient : bool, default=True
        Orient the normals consistently outward with :func:`orient_normals`.

    Returns
    -------
    (n, 3) float64
        Unit normals.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> p = rng.normal(size=(800, 3)); p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> n = estimate_normals(p)
    >>> bool(np.mean(np.sum(n * p, axis=1)) > 0.99)
    True
    """
    points = check_points(points, min_points=3)
    n_neighbors = check_int(n_neighbors, name="n_neighbors", minimum=3)
    return _estimate_normals(points, n_neighbors, orient=orient)


def _estimate_normals(points: np.ndarray, n_neighbors: int = 16, *, orient: bool = True,
                      at: np.ndarray | None = None,
                      query: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """:func:`estimate_normals` of valid points, n >= 3 (the front's entry: no checks, no copies).

    With ``at`` (m,) int64, only the normals of ``points[at]``, (m, 3): each from its
    neighbourhood in the whole cloud (the same PCA as without ``at``), oriented by a spanning
    tree among those m points alone (a method that reads the normals of a subset pays for m).
    ``query``: the distances and indices (n, >= max(n_neighbors, 11)) of every point's nearest
    points, sorted, itself first, a query already made: read instead of two new ones (without
    ``at`` only: the caller knows whether its query is of these points).
    """
    normals, _ = _local_pca(points, n_neighbors, at, None if query is None else query[1])
    if orient:
        # Unit length to the last bit, as check_normals makes them (eigh's vectors are within an ulp).
        normals = _orient_normals(points if at is None else points[at],
                                  normals / np.linalg.norm(normals, axis=1)[:, None], 10, query)
    return normals


def smooth_normals(points: np.ndarray, normals: np.ndarray, *, n_neighbors: int = 16) -> np.ndarray:
    """PCA normals of the cloud, each signed to agree with the given normal of its point.

    Given normals that are exact per facet (a coarse mesh's face normals, say) jump at every
    facet edge; the PCA normals over ``n_neighbors`` points vary smoothly, and the given
    normals still settle the orientation, so no spanning tree is needed.

    Parameters
    ----------
    points : (n, 3) float64
    normals : (n, 3) float64
        Oriented normals.
    n_neighbors : int, default=16
        Points in each PCA neighbourhood, the point included.

    Returns
    -------
    (n, 3) float64
        Unit normals.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0)), -1).reshape(-1, 2)
    >>> plane = np.column_stack([g, np.zeros(36)])
    >>> tilted = np.tile([0.3, 0.0, -1.0], (36, 1))
    >>> smooth_normals(plane, tilted)[0, 2]
    np.float64(-1.0)
    """
    points = check_points(points, min_points=3)
    normals = check_normals(normals, len(points))
    n_neighbors = check_int(n_neighbors, name="n_neighbors", minimum=3)
    return _smooth_normals(points, normals, n_neighbors)


def _smooth_normals(points: np.ndarray, normals: np.ndarray, n_neighbors: int = 16) -> np.ndarray:
    """:func:`smooth_normals` of valid arrays, n >= 3 (the front's entry: no checks, no copies)."""
    pca, _ = _local_pca(points, n_neighbors)
    sign = np.sign(np.einsum("ij,ij->i", pca, normals))
    sign[sign == 0] = 1.0
    return pca * sign[:, None]
