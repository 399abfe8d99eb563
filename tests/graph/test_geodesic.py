"""Tests of geodesic.geodesic_distances: exact shortest paths on hand-built graphs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_array

from pointparts.errors import InvalidInputError
from pointparts.graph.geodesic import geodesic_distances

EXACT = dict(rtol=0.0, atol=0.0)  # small integer sums are exact in float32 and float64


def directed(n: int, edges: list[tuple[int, int, float]]) -> csr_array:
    """Graph with one stored entry i -> j of weight w for every (i, j, w)."""
    rows, cols, weights = zip(*edges, strict=True)
    return csr_array((np.array(weights, dtype=float), (np.array(rows), np.array(cols))), shape=(n, n))


def undirected(n: int, edges: list[tuple[int, int, float]]) -> csr_array:
    return directed(n, edges + [(j, i, w) for i, j, w in edges])


def test_path_exact_lengths():
    # 0 -1- 1 -2- 2 -3- 3: the distance is the sum of the weights between the two nodes.
    graph = undirected(4, [(0, 1, 1.0), (1, 2, 2.0), (2, 3, 3.0)])
    expected = np.array([
        [0, 1, 3, 6],
        [1, 0, 2, 5],
        [3, 2, 0, 3],
        [6, 5, 3, 0],
    ], dtype=float)
    np.testing.assert_allclose(geodesic_distances(graph, dtype=np.float64), expected, **EXACT)


def test_weighted_grid_exact_lengths():
    # 3 x 3 grid, node 3 r + c. Horizontal edges cost 1, vertical ones 2, except the
    # horizontal edge (0,0)-(0,1) which costs 10: going round it (down 2, right 1, up 2) costs 5.
    def node(r, c):
        return 3 * r + c

    edges = []
    for r in range(3):
        for c in range(3):
            if c < 2:
                edges.append((node(r, c), node(r, c + 1), 10.0 if (r, c) == (0, 0) else 1.0))
            if r < 2:
                edges.append((node(r, c), node(r + 1, c), 2.0))
    # Every pair whose shortest path avoids that edge: weighted Manhattan |dc| * 1 + |dr| * 2.
    r, c = np.divmod(np.arange(9), 3)
    expected = np.abs(c[:, None] - c[None, :]) + 2.0 * np.abs(r[:, None] - r[None, :])
    # The two pairs that would use it: (0,0)-(0,1) goes round for 2 + 1 + 2 = 5 (not 10, not 1);
    # (0,0)-(0,2) goes down, right, right, up for 2 + 1 + 1 + 2 = 6 (not 11, not 2).
    for other, length in ((node(0, 1), 5.0), (node(0, 2), 6.0)):
        expected[node(0, 0), other] = expected[other, node(0, 0)] = length
    dist = geodesic_distances(undirected(9, edges), dtype=np.float64)
    np.testing.assert_allclose(dist, expected, **EXACT)


def test_directed_cycle_min_symmetrisation():
    # 0 -> 1 (1), 1 -> 2 (2), 2 -> 0 (10), one direction each.
    # d(0->2) = 3 while d(2->0) = 10: A = 3.  d(1->0) = 12, d(0->1) = 1: A = 1.
    # d(2->1) = 10 + 1 = 11, d(1->2) = 2: A = 2.
    graph = directed(3, [(0, 1, 1.0), (1, 2, 2.0), (2, 0, 10.0)])
    expected = np.array([[0, 1, 3], [1, 0, 2], [3, 2, 0]], dtype=float)
    np.testing.assert_allclose(geodesic_distances(graph, dtype=np.float64), expected, **EXACT)


def test_single_direction_edge_and_unequal_directions():
    # Only 0 -> 1 exists: A[0, 1] = A[1, 0] = 4. Both 2 -> 3 (7) and 3 -> 2 (1) exist: min is 1.
    graph = directed(4, [(0, 1, 4.0), (2, 3, 7.0), (3, 2, 1.0), (1, 2, 1.0)])
    dist = geodesic_distances(graph, dtype=np.float64)
    assert dist[0, 1] == dist[1, 0] == 4.0
    assert dist[2, 3] == dist[3, 2] == 1.0
    assert dist[0, 3] == 4.0 + 1.0 + 7.0  # 0 -> 1 -> 2 -> 3, the only route in either direction


def test_two_pieces_are_infinitely_apart():
    graph = undirected(5, [(0, 1, 1.0), (2, 3, 2.0), (3, 4, 0.5)])
    dist = geodesic_distances(graph, dtype=np.float64)
    assert not np.isnan(dist).any()
    assert np.all(np.isinf(dist[np.ix_([0, 1], [2, 3, 4])]))
    assert np.all(np.isinf(dist[np.ix_([2, 3, 4], [0, 1])]))
    np.testing.assert_allclose(dist[np.ix_([2, 3, 4], [2, 3, 4])], [[0, 2, 2.5], [2, 0, 0.5], [2.5, 0.5, 0]],
                               **EXACT)
    assert dist[0, 1] == 1.0


def test_weakly_connected_falls_back_to_undirected_distance():
    # 0 -> 1 (1), 2 -> 1 (2), 2 -> 3 (5). Neither 0 -> 2 nor 2 -> 0 exists, so A[0, 2] is the
    # undirected distance 1 + 2 = 3; likewise A[0, 3] = 1 + 2 + 5 = 8 and A[1, 3] = 2 + 5 = 7.
    # Pairs with a directed path keep it: A[2, 3] = 5, A[1, 2] = 2, A[0, 1] = 1.
    graph = directed(4, [(0, 1, 1.0), (2, 1, 2.0), (2, 3, 5.0)])
    expected = np.array([
        [0, 1, 3, 8],
        [1, 0, 2, 7],
        [3, 2, 0, 5],
        [8, 7, 5, 0],
    ], dtype=float)
    np.testing.assert_allclose(geodesic_distances(graph, dtype=np.float64), expected, **EXACT)


def test_fallback_only_where_neither_direction_has_a_path():
    # 0 -> 1 (1), 2 -> 1 (1), 2 -> 0 (5). The undirected route 0 - 1 - 2 costs 2, but the
    # directed path 2 -> 0 exists, so A[0, 2] keeps its length 5.
    graph = directed(3, [(0, 1, 1.0), (2, 1, 1.0), (2, 0, 5.0)])
    dist = geodesic_distances(graph, dtype=np.float64)
    assert dist[0, 2] == dist[2, 0] == 5.0
    assert dist[0, 1] == dist[1, 2] == 1.0


def test_long_path_spans_several_row_chunks():
    # 1300 nodes > 2 chunks of 512 source rows: A[i, j] = |i - j| exactly (integers < 2**24).
    n = 1300
    graph = undirected(n, [(i, i + 1, 1.0) for i in range(n - 1)])
    dist = geodesic_distances(graph)
    assert dist.dtype == np.float32
    idx = np.arange(n)
    np.testing.assert_array_equal(dist, np.abs(idx[:, None] - idx[None, :]).astype(np.float32))


def test_result_is_symmetric_with_zero_diagonal_and_input_unchanged(rng):
    n = 60
    dense = rng.uniform(0.5, 2.0, size=(n, n)) * (rng.random((n, n)) < 0.08)
    np.fill_diagonal(dense, 0.0)
    graph = csr_array(dense)
    before = graph.copy()
    dist = geodesic_distances(graph, dtype=np.float64)
    np.testing.assert_array_equal(dist, dist.T)
    np.testing.assert_array_equal(np.diag(dist), np.zeros(n))
    np.testing.assert_array_equal(graph.toarray(), before.toarray())
    # min symmetrisation: never longer than the direct edge in either direction
    rows, cols = np.nonzero(dense)
    assert np.all(dist[rows, cols] <= dense[rows, cols] + 1e-12)


@pytest.mark.filterwarnings("ignore:Graph has negative weights")
def test_negative_weight_is_rejected():
    graph = directed(2, [(0, 1, -1.0)])
    with pytest.raises(InvalidInputError, match="negative"):
        geodesic_distances(graph)


def test_non_square_graph_is_rejected():
    with pytest.raises(InvalidInputError, match="square"):
        geodesic_distances(csr_array(np.ones((2, 3))))


def test_worker_processes_give_the_same_distances():
    # A 45 x 45 grid (2025 nodes) is large enough for the work to be shared by two processes.
    n = 45
    idx = np.arange(n * n).reshape(n, n)
    rows = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    cols = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    weights = 1.0 + (rows % 7) / 10.0
    graph = csr_array((weights, (rows, cols)), shape=(n * n, n * n))
    serial = geodesic_distances(graph, dtype=np.float64, n_jobs=1)
    shared = geodesic_distances(graph, dtype=np.float64, n_jobs=2)
    np.testing.assert_array_equal(serial, shared)
    assert np.isfinite(serial).all()
