"""Tests of neighborhood: k-NN and local Delaunay graphs, symmetrisation, connected pieces."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_array
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pointparts.errors import InvalidInputError
from pointparts.graph.neighborhood import (
    _isolated_points,
    connected_parts,
    delaunay_graph,
    knn_graph,
    symmetrize,
)

LATTICE_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1))  # the 6 neighbours in (i, j)


def triangular_grid(size: int = 11) -> tuple[np.ndarray, dict[tuple[int, int], int]]:
    """Equilateral triangular lattice of unit spacing in the plane z = 0, and its (i, j) -> index map."""
    ij = [(i, j) for j in range(size) for i in range(size)]
    points = np.array([[i + 0.5 * j, j * np.sqrt(3) / 2, 0.0] for i, j in ij])
    return points, {key: n for n, key in enumerate(ij)}


def interior_rings(index: dict[tuple[int, int], int]) -> dict[int, set[int]]:
    """Every lattice point whose 6 neighbours all exist, with those neighbours."""
    rings = {}
    for (i, j), n in index.items():
        ring = {index.get((i + di, j + dj)) for di, dj in LATTICE_STEPS}
        if None not in ring:
            rings[n] = ring
    return rings


def out_neighbours(graph: csr_array, node: int) -> set[int]:
    return set(graph.indices[graph.indptr[node] : graph.indptr[node + 1]].tolist())


@pytest.mark.parametrize("with_normals", [True, False], ids=["normals", "no-normals"])
@pytest.mark.parametrize("moved", [False, True], ids=["plane-z0", "rotated"])
def test_delaunay_one_ring_of_triangular_grid(rng, with_normals, moved):
    points, index = triangular_grid()
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    if moved:  # an arbitrary rotation, scale and translation of the plane
        rot = Rotation.random(random_state=rng).as_matrix()
        points = 3.7 * points @ rot.T + rng.uniform(-5, 5, size=3)
        normals = normals @ rot.T
    graph = delaunay_graph(points, normals if with_normals else None)
    rings = interior_rings(index)
    assert len(rings) == 81  # the 9 x 9 points off the border of the 11 x 11 lattice
    for node, ring in rings.items():
        assert out_neighbours(graph, node) == ring, node
    # The stored values are the Euclidean edge lengths.
    centre = index[(5, 5)]
    np.testing.assert_allclose(graph[[centre]].data, np.full(6, 3.7 if moved else 1.0), rtol=1e-12)


def test_delaunay_ring_ignores_normal_sign():
    points, index = triangular_grid(7)
    up = delaunay_graph(points, np.tile([0.0, 0, 1], (len(points), 1)))
    down = delaunay_graph(points, np.tile([0.0, 0, -1], (len(points), 1)))
    np.testing.assert_array_equal(up.toarray(), down.toarray())


def test_delaunay_on_a_sphere_is_a_triangulation(sphere):
    points, normals = sphere
    graph = delaunay_graph(points, normals)
    degree = np.diff(graph.indptr)
    assert graph.diagonal().max() == 0.0  # no self-loops
    # A closed triangulated surface with V vertices has 3V - 6 edges: mean degree just under 6.
    assert 5.5 < degree.mean() < 6.5
    assert degree.min() >= 3
    sym = symmetrize(graph)
    assert connected_parts(sym)[0] == 1


def test_knn_graph_has_k_out_edges_to_the_nearest_points(rng):
    points = rng.random((300, 3))
    k = 7
    graph = knn_graph(points, n_neighbors=k)
    np.testing.assert_array_equal(np.diff(graph.indptr), np.full(300, k))
    assert graph.diagonal().max() == 0.0
    dist = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(dist, np.inf)
    nearest = np.argsort(dist, axis=1)[:, :k]
    for node in range(300):
        assert out_neighbours(graph, node) == set(nearest[node].tolist())
    coo = graph.tocoo()
    np.testing.assert_allclose(coo.data, dist[coo.row, coo.col], rtol=1e-12)


def test_knn_graph_with_coincident_points(rng):
    # Four copies of each of 20 points: every point still gets k out-edges, none to itself,
    # and the zero lengths are floored to a tiny positive value.
    points = np.repeat(rng.random((20, 3)), 4, axis=0)
    graph = knn_graph(points, n_neighbors=5)
    np.testing.assert_array_equal(np.diff(graph.indptr), np.full(80, 5))
    assert graph.diagonal().max() == 0.0
    assert np.all(graph.data > 0)
    assert graph.data.min() < 1e-9


def test_knn_graph_caps_k():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0]])
    graph = knn_graph(points, n_neighbors=10)
    np.testing.assert_array_equal(np.diff(graph.indptr), [2, 2, 2])


def test_symmetrize_keeps_an_edge_of_either_direction_with_the_longer_length():
    graph = csr_array(np.array([
        [0.0, 2.0, 0.0],
        [3.0, 0.0, 0.0],
        [0.0, 5.0, 0.0],
    ]))
    expected = np.array([
        [0.0, 3.0, 0.0],
        [3.0, 0.0, 5.0],
        [0.0, 5.0, 0.0],
    ])
    np.testing.assert_array_equal(symmetrize(graph).toarray(), expected)


def test_symmetrize_of_knn_graph_is_symmetric(rng):
    graph = knn_graph(rng.random((200, 3)), n_neighbors=5)
    sym = symmetrize(graph)
    assert (sym != sym.T).nnz == 0
    assert sym.nnz >= graph.nnz


def test_connected_parts_of_two_clusters(rng):
    a = rng.normal(size=(50, 3))
    b = rng.normal(size=(70, 3)) + [100.0, 0, 0]
    truth = np.repeat([1, 0], [50, 70])
    order = rng.permutation(120)
    points, truth = np.vstack([a, b])[order], truth[order]
    n, labels = connected_parts(knn_graph(points, n_neighbors=5))
    assert n == 2
    assert labels.dtype == np.int64
    # Same partition, and numbered by first node: node 0 is in part 0.
    assert labels[0] == 0
    np.testing.assert_array_equal(labels, truth if truth[0] == 0 else 1 - truth)


def test_connected_parts_counts_isolated_nodes():
    graph = csr_array(np.array([[0, 1.0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1.0, 0]]))
    n, labels = connected_parts(graph)
    assert n == 2
    np.testing.assert_array_equal(labels, [0, 0, 1, 1])


def test_inputs_not_modified(sphere):
    points, normals = sphere  # read-only: any write would raise
    delaunay_graph(points[:200], normals[:200])
    knn_graph(points, n_neighbors=4)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p, n: knn_graph(p, n_neighbors=0), "n_neighbors must be at least 1, got 0"),
        (lambda p, n: knn_graph(p, n_neighbors=2.5), "n_neighbors must be an integer, got 2.5"),
        (lambda p, n: knn_graph(p[:1]), "points must hold at least 2 points, got 1"),
        (lambda p, n: knn_graph(p[:, :2]), r"points must have shape \(n, 3\), got \(10, 2\)"),
        (lambda p, n: delaunay_graph(p, n, n_neighbors=2), "n_neighbors must be at least 3, got 2"),
        (lambda p, n: delaunay_graph(p, n[:4]), r"normals must have one row per point \(10\), got 4"),
        (lambda p, n: delaunay_graph(p[:1], n[:1]), "points must hold at least 2 points, got 1"),
        (lambda p, n: delaunay_graph(p, n * 0), "normals has 10 zero-length rows"),
        (lambda p, n: delaunay_graph(np.where(p == p.max(), np.nan, p), n), "points has 1 non-finite rows"),
    ],
)
def test_errors(rng, call, match):
    points = rng.random((10, 3))
    normals = np.tile([0.0, 0, 1], (10, 1))
    with pytest.raises(InvalidInputError, match=match):
        call(points, normals)


@pytest.mark.parametrize("build", [
    lambda p, n: knn_graph(p, n_neighbors=8),
    lambda p, n: delaunay_graph(p, n),
    lambda p, n: delaunay_graph(p, None),
], ids=["knn", "delaunay", "delaunay-no-normals"])
def test_graphs_follow_a_permutation_of_the_points(rng, sphere, build):
    points, normals = sphere[0][:400], sphere[1][:400]
    order = rng.permutation(400)
    graph = build(points, normals).toarray()
    permuted = build(points[order], normals[order]).toarray()
    np.testing.assert_allclose(permuted, graph[np.ix_(order, order)], rtol=1e-12, atol=0)


def test_isolated_points_are_the_strays_off_a_sampled_surface(rng, sphere):
    """Strays around a sphere, a pair of them close together, are isolated; a wire sampled far
    more sparsely than the sphere (its points have few neighbours) but joined to it is not."""
    points, _ = sphere
    wire = np.column_stack([np.zeros(10), np.zeros(10), 1.2 + 0.2 * np.arange(10)])
    directions = rng.normal(size=(30, 3))
    strays = 2.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    strays[:, 0] = -np.abs(strays[:, 0]) - 1.0  # away from the wire
    pair = np.array([[3.0, 0.0, 0.0], [3.0, 0.02, 0.0]])
    cloud = np.vstack([points, wire, strays, pair])
    isolated = _isolated_points(cloud)
    assert not isolated[:len(points) + len(wire)].any()
    assert isolated[len(points) + len(wire):].all()
    tree = cKDTree(cloud)
    reach = tree.query(wire, k=9)[0][:, 8]
    assert (reach > 4 * np.median(tree.query(cloud, k=9)[0][:, 8])).sum() >= 5  # sparse, yet kept
    # A wider query made for another stage, reused: the same strays.
    wide = _isolated_points(cloud, tree=tree, distances=tree.query(cloud, k=33)[0])
    np.testing.assert_array_equal(wide, isolated)


def test_isolated_points_none_on_a_uniform_sample(sphere):
    points, _ = sphere
    assert not _isolated_points(points).any()
    assert not _isolated_points(points[:5]).any()  # too few points to say
