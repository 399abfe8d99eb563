"""Tests of hierarchy.build_hierarchy: exact part counts, pieces, depth bound, stopping rules."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.sparse import csr_array

from pointparts import datasets
from pointparts.errors import InvalidInputError, PointpartsWarning
from pointparts.fuzzy.hierarchy import BaseHierarchy, SplitOptions, build_hierarchy
from pointparts.fuzzy.simplify import simplify
from pointparts.graph.distance import edge_distances
from pointparts.graph.geodesic import geodesic_distances
from pointparts.graph.neighborhood import delaunay_graph, symmetrize

# Three groups of four points on a line, 5 apart: 0.0-0.3, 5.0-5.3, 10.0-10.3.
GROUPS3 = np.r_[np.arange(4) * 0.1, 5 + np.arange(4) * 0.1, 10 + np.arange(4) * 0.1]


def line_inputs(x, cuts=()):
    """Distances along a path through ``x``, cut after the given nodes (inf across a cut)."""
    x = np.asarray(x, dtype=float)
    m = len(x)
    dist = np.abs(x[:, None] - x[None, :])
    adjacency = np.eye(m, k=1) + np.eye(m, k=-1)
    piece = np.zeros(m, dtype=int)
    for c in cuts:
        adjacency[c, c + 1] = adjacency[c + 1, c] = 0.0
        piece[c + 1 :] += 1
    dist[piece[:, None] != piece[None, :]] = np.inf
    graph = csr_array(adjacency)
    return dict(distances=dist, graph=graph, angular=graph * 0.0, concave=graph * 0.0,
                normals=np.tile([0.0, 0, 1], (m, 1)), mean_angular=0.0)


def run(inputs, **options) -> BaseHierarchy:
    return build_hierarchy(inputs["distances"], inputs["graph"], inputs["angular"], inputs["concave"],
                           inputs["normals"], mean_angular=inputs["mean_angular"],
                           options=SplitOptions(**options))


def leaves(h: BaseHierarchy) -> np.ndarray:
    has_child = np.zeros(len(h.parent), dtype=bool)
    has_child[h.parent[h.parent >= 0]] = True
    return np.flatnonzero(~has_child)


def check_tree(h: BaseHierarchy, m: int) -> None:
    """Structural invariants of every hierarchy over m base points."""
    n = len(h.parent)
    assert h.parent[0] == -1 and h.depth[0] == 0
    for node in range(1, n):
        assert 0 <= h.parent[node] < node
        assert h.depth[node] == h.depth[h.parent[node]] + 1
    for array in (h.depth, h.representative, h.weight):
        assert len(array) == n
    assert h.base_node.shape == (m,) and h.fuzzy.shape == (m,) and h.fuzzy.dtype == bool
    # Every base point ends in a leaf, every leaf holds a base point, representatives are members.
    np.testing.assert_array_equal(np.unique(h.base_node), leaves(h))
    for leaf in leaves(h):
        assert h.base_node[h.representative[leaf]] == leaf


def group_partition(h: BaseHierarchy, groups: np.ndarray) -> None:
    """The leaves are exactly the given groups (up to numbering)."""
    pairs = set(zip(h.base_node.tolist(), groups.tolist(), strict=True))
    assert len(pairs) == len(set(h.base_node.tolist())) == len(set(groups.tolist()))


def test_n_parts_three_gives_exactly_three_leaves():
    h = run(line_inputs(GROUPS3), n_parts=3, min_split_size=2)
    check_tree(h, 12)
    assert len(leaves(h)) == 3
    group_partition(h, np.repeat([0, 1, 2], 4))
    assert h.membership is not None and h.membership.shape[0] == 12
    np.testing.assert_allclose(h.membership.sum(axis=1), 1.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("n_parts", [1, 2, 4, 6])
def test_n_parts_is_met_exactly(n_parts):
    x = np.r_[[g * 7 + np.arange(4) * 0.1 for g in range(6)]].ravel()
    h = run(line_inputs(x), n_parts=n_parts, min_split_size=2)
    check_tree(h, len(x))
    assert len(leaves(h)) == n_parts


def test_binary_mode_splits_in_two():
    x = np.r_[[g * 7 + np.arange(4) * 0.1 for g in range(4)]].ravel()
    h = run(line_inputs(x), n_parts=4, mode="binary", min_split_size=2)
    check_tree(h, len(x))
    assert len(leaves(h)) == 4
    internal = np.setdiff1d(np.arange(len(h.parent)), leaves(h))
    for node in internal:
        assert np.count_nonzero(h.parent == node) == 2
    group_partition(h, np.repeat(np.arange(4), 4))


def test_the_most_spread_part_is_split_first():
    # After the first split into {0 .. 3.3} and {100 .. 100.6}, the left part is far more spread
    # (two groups 3 apart) than the right one (two groups 0.5 apart): with n_parts=3 the left one
    # is split and the right one stays whole.
    left = np.r_[np.arange(4) * 0.1, 3 + np.arange(4) * 0.1]
    right = np.r_[100 + np.arange(4) * 0.05, 100.5 + np.arange(4) * 0.05]
    h = run(line_inputs(np.r_[left, right]), n_parts=3, min_split_size=2)
    assert len(leaves(h)) == 3
    assert len(set(h.base_node[8:].tolist())) == 1
    assert len(set(h.base_node[:4].tolist()) | set(h.base_node[4:8].tolist())) == 2


def test_disconnected_graph_gives_one_first_level_part_per_piece():
    inputs = line_inputs(GROUPS3, cuts=(3, 7))
    h = run(inputs)  # automatic: nothing has a crease, so the pieces stay whole
    check_tree(h, 12)
    np.testing.assert_array_equal(h.parent, [-1, 0, 0, 0])
    np.testing.assert_array_equal(h.depth, [0, 1, 1, 1])
    group_partition(h, np.repeat([0, 1, 2], 4))
    # With n_parts, the pieces are still the first level, and are split further below it.
    h5 = run(inputs, n_parts=5, min_split_size=2)
    check_tree(h5, 12)
    assert len(leaves(h5)) == 5
    assert np.count_nonzero(h5.parent == 0) == 3
    first_level = np.flatnonzero(h5.parent == 0)
    for node in leaves(h5):  # every leaf stays inside one piece
        ancestor = node
        while h5.parent[ancestor] != 0:
            ancestor = h5.parent[ancestor]
        assert ancestor in first_level


def test_more_pieces_than_n_parts_warns():
    with pytest.warns(PointpartsWarning, match="3 separate pieces, more than n_parts=2"):
        h = run(line_inputs(GROUPS3, cuts=(3, 7)), n_parts=2, min_split_size=2)
    assert len(leaves(h)) == 3  # a piece is never merged with another one


@pytest.mark.parametrize("max_depth", [0, 1, 2])
def test_max_depth_bounds_the_depth(max_depth):
    x = np.r_[[g * 7 + np.arange(4) * 0.1 for g in range(8)]].ravel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PointpartsWarning)  # 8 parts may not fit in the depth
        h = run(line_inputs(x), n_parts=8, max_depth=max_depth, mode="binary", min_split_size=2)
    check_tree(h, len(x))
    assert h.depth.max() <= max_depth
    assert len(leaves(h)) == min(8, 2**max_depth)  # binary: at most 2^d parts at depth d


def test_warns_when_n_parts_cannot_be_reached():
    # 12 points, parts of fewer than min_split_size=10 points are never split: only 2 parts.
    with pytest.warns(PointpartsWarning, match="found only 2 parts where n_parts=20 were asked for"):
        h = run(line_inputs(GROUPS3), n_parts=20, mode="binary")
    assert len(leaves(h)) == 2
    with pytest.warns(PointpartsWarning, match="found only 1 parts where n_parts=3"):
        run(line_inputs(GROUPS3), n_parts=3, max_depth=0)


def test_automatic_without_creases_keeps_the_object_whole():
    # The groups are far apart, but no edge is a concave crease: nothing to cut along.
    h = run(line_inputs(GROUPS3), min_split_size=2)
    assert len(h.parent) == 1
    np.testing.assert_array_equal(h.base_node, np.zeros(12))
    assert h.membership is None
    assert not h.fuzzy.any()


# ----------------------------------------------------------------------------- on real base sets


def base_set_inputs(name: str):
    shape = datasets.make_shape(name, n_points=4000, random_state=0)
    centred = shape.points - shape.points.mean(axis=0)
    local = centred / np.linalg.norm(centred, axis=1).max()
    base = simplify(local, n_base=600)
    bp, bn = local[base.indices], shape.normals[base.indices]
    graph = delaunay_graph(bp, bn)
    edges = edge_distances(graph, bp, bn)
    inputs = dict(distances=geodesic_distances(edges.weights), graph=symmetrize(graph),
                  angular=symmetrize(edges.angular), concave=symmetrize(edges.concave), normals=bn,
                  mean_angular=edges.mean_angular)
    return inputs, shape.labels[base.indices]


@pytest.fixture(scope="module")
def base_sets():
    return {name: base_set_inputs(name) for name in ("ellipsoid", "dumbbell", "cross")}


def purity(h: BaseHierarchy, truth: np.ndarray) -> float:
    """Smallest share of a leaf's points that belong to the leaf's main ground-truth part."""
    return min(np.bincount(truth[h.base_node == leaf]).max() / np.count_nonzero(h.base_node == leaf)
               for leaf in leaves(h))


def test_convex_ellipsoid_stays_whole(base_sets):
    inputs, _ = base_sets["ellipsoid"]
    h = run(inputs)
    assert len(h.parent) == 1


@pytest.mark.parametrize(("name", "n_found"), [("dumbbell", 3), ("cross", 5)])
def test_automatic_parts_of_shapes(base_sets, name, n_found):
    inputs, truth = base_sets[name]
    h = run(inputs)
    check_tree(h, len(truth))
    assert len(leaves(h)) == n_found
    assert purity(h, truth) > 0.95


def test_n_parts_on_the_ellipsoid_still_splits(base_sets):
    inputs, truth = base_sets["ellipsoid"]
    h = run(inputs, n_parts=3)
    check_tree(h, len(truth))
    assert len(leaves(h)) == 3


@pytest.mark.parametrize(
    ("options", "match"),
    [
        (dict(mode="ternary"), "mode must be one of 'kway', 'binary', got 'ternary'"),
        (dict(priority="size"), "priority must be one of 'sized', 'paper', got 'size'"),
        (dict(boundary="cut"), "boundary must be one of 'mincut', 'argmax', got 'cut'"),
    ],
)
def test_bad_options(options, match):
    with pytest.raises(InvalidInputError, match=match):
        run(line_inputs(GROUPS3), **options)
