"""Hard labels from fuzzy memberships, with min-cut boundaries in the fuzzy band (docs/ALGORITHM.md §7)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array

from .._validation import BOUNDARIES, check_float, check_option

__all__ = ["fuzzy_band", "refine_boundaries"]


def fuzzy_band(membership: np.ndarray, *, band: float = 0.1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split points into crisp and fuzzy ones.

    Parameters
    ----------
    membership : (s, k) float64
    band : float, default=0.1
        A point is fuzzy when its two largest memberships differ by less than ``band``.

    Returns
    -------
    best, second : (s,) int64
        The most and second most likely clusters of every point.
    fuzzy : (s,) bool

    Examples
    --------
    >>> b, s, f = fuzzy_band(np.array([[0.9, 0.1], [0.52, 0.48]]))
    >>> b.tolist(), s.tolist(), f.tolist()
    ([0, 0], [1, 1], [False, True])
    """
    order = np.argsort(-membership, axis=1, kind="stable")
    best, second = order[:, 0], order[:, 1]
    rows = np.arange(len(membership))
    fuzzy = membership[rows, best] - membership[rows, second] < band
    return best.astype(np.int64), second.astype(np.int64), fuzzy


def refine_boundaries(graph: csr_array, angular: csr_array, membership: np.ndarray, *, mean_angular: float,
                      band: float = 0.1, method: str = "mincut") -> tuple[np.ndarray, np.ndarray]:
    """Hard labels of a fuzzy partition, the fuzzy band cut along concave creases.

    For every pair of clusters (a, b), the points fuzzy between them are labelled by the
    minimum cut between the crisp a-points and crisp b-points adjacent to the band, edge
    capacity ``1 / (1 + ang(i, j) / mean_angular)``, so cuts follow concave edges (Katz & Tal
    2003, §3.4). With ``method="argmax"`` every point takes its most likely cluster.

    Parameters
    ----------
    graph : (s, s) csr_array
        Undirected neighbourhood graph of the component (its stored entries are the edges).
    angular : (s, s) csr_array
        Angular distance η (1 - N_i · N_j) on the same edges.
    membership : (s, k) float64
    mean_angular : float
        Normalising mean angular distance (of the whole graph).
    band : float, default=0.1
        Width of the fuzzy band, see :func:`fuzzy_band`.
    method : {"mincut", "argmax"}, default="mincut"

    Returns
    -------
    labels : (s,) int64
        Cluster of every point.
    fuzzy : (s,) bool
        Points that were in the fuzzy band.

    Examples
    --------
    >>> # A path 0-1-2-3 whose edge (2, 3) is a sharp crease; points 1 and 2 are fuzzy:
    >>> # the cut moves point 2 to the side of point 1.
    >>> g = csr_array(np.array([[0, 1, 0, 0], [1, 0, 1, 0], [0, 1, 0, 1], [0, 0, 1, 0.0]]))
    >>> ang = csr_array(np.array([[0, .01, 0, 0], [.01, 0, .01, 0], [0, .01, 0, 2], [0, 0, 2, 0]]))
    >>> p = np.array([[1.0, 0], [0.52, 0.48], [0.48, 0.52], [0, 1]])
    >>> refine_boundaries(g, ang, p, mean_angular=0.5, method="argmax")[0].tolist()
    [0, 0, 1, 1]
    >>> refine_boundaries(g, ang, p, mean_angular=0.5)[0].tolist()
    [0, 0, 0, 1]
    """
    check_option(method, BOUNDARIES, name="boundary")
    band = check_float(band, name="band", low=0.0, high=1.0)
    best, second, fuzzy = fuzzy_band(membership, band=band)
    if method == "argmax" or not fuzzy.any():
        return best.copy(), fuzzy
    coo = csr_array(graph).tocoo()
    i_all, j_all = coo.row, coo.col
    upper = i_all < j_all
    i_all, j_all = i_all[upper], j_all[upper]
    ang_all = np.asarray(csr_array(angular)[i_all, j_all]).ravel()
    return _cut_band(i_all, j_all, ang_all, best, second, fuzzy, mean_angular), fuzzy


def _cut_band(i_all: np.ndarray, j_all: np.ndarray, ang_all: np.ndarray, best: np.ndarray, second: np.ndarray,
              fuzzy: np.ndarray, mean_angular: float) -> np.ndarray:
    """Labels of :func:`refine_boundaries` from the graph's edges i < j (e,) and their angular distances (e,).

    Only the edges that touch a fuzzy point can enter a cut; they are kept, in their order, first.
    """
    import maxflow

    labels = best.copy()
    touches_band = fuzzy[i_all] | fuzzy[j_all]
    i_all, j_all, ang_all = i_all[touches_band], j_all[touches_band], ang_all[touches_band]
    cap_all = 1.0 / (1.0 + ang_all / mean_angular) if mean_angular > 0 else np.ones(len(i_all))
    pair_a = np.minimum(best, second)
    pair_b = np.maximum(best, second)
    fuzzy_pairs = np.unique(np.stack([pair_a[fuzzy], pair_b[fuzzy]], axis=1), axis=0)
    for a, b in fuzzy_pairs:
        in_band = fuzzy & (pair_a == a) & (pair_b == b)
        touches = in_band[i_all] | in_band[j_all]
        ei, ej, cap = i_all[touches], j_all[touches], cap_all[touches]
        near = np.zeros(len(labels), dtype=bool)
        near[ei] = True
        near[ej] = True
        side_a = near & ~fuzzy & (best == a)
        side_b = near & ~fuzzy & (best == b)
        if not side_a.any() or not side_b.any():
            continue
        nodes = in_band | side_a | side_b
        keep = nodes[ei] & nodes[ej]
        ei, ej, cap = ei[keep], ej[keep], cap[keep]
        index = np.full(len(labels), -1)
        members = np.flatnonzero(nodes)
        index[members] = np.arange(len(members))
        flow = maxflow.Graph[float](len(members), len(ei))
        flow.add_nodes(len(members))
        flow.add_edges(index[ei].astype(np.int32), index[ej].astype(np.int32), cap, cap)
        hard = float(cap.sum()) + 1.0
        source, sink = index[side_a], index[side_b]
        flow.add_grid_tedges(source, np.full(len(source), hard), np.zeros(len(source)))
        flow.add_grid_tedges(sink, np.zeros(len(sink)), np.full(len(sink), hard))
        flow.maxflow()
        band_nodes = np.flatnonzero(in_band)
        sink_side = flow.get_grid_segments(index[band_nodes])
        labels[band_nodes] = np.where(sink_side, b, a)
    return labels
