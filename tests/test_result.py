"""Tests of result: relabel_sequential, PartTree on a hand-built tree, (de)serialisation, colours."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pointparts.errors import InvalidInputError
from pointparts.result import Decomposition, PartTree, relabel_sequential

#        0 (root, 8 points)
#       / \
#      1   2            depth 1
#         / \
#        3   4          depth 2
#           / \
#          5   6        depth 3
# Points 0..7 end in the leaves [1, 1, 3, 5, 6, 6, 3, 1].
PARENT = [-1, 0, 0, 2, 2, 4, 4]
DEPTH = [0, 1, 1, 2, 2, 3, 3]
POINT_NODE = [1, 1, 3, 5, 6, 6, 3, 1]


def make_tree(**overrides) -> PartTree:
    fields = dict(
        parent=np.array(PARENT),
        depth=np.array(DEPTH),
        size=np.array([8, 3, 5, 2, 3, 1, 2]),
        representative=np.array([0, 0, 2, 2, 3, 3, 4]),
        weight=np.array([np.inf, 1.0, 2.5, 0.25, 4.0, 0.5, 6.0]),
        point_node=np.array(POINT_NODE),
    )
    fields.update(overrides)
    return PartTree(**fields)


# ----------------------------------------------------------------------------- relabel_sequential


def test_relabel_sequential_first_appearance_order():
    out = relabel_sequential(np.array([7, 7, 3, 9, 3]))
    assert out.dtype == np.int64
    assert out.tolist() == [0, 0, 1, 2, 1]


def test_relabel_sequential_edge_cases():
    assert relabel_sequential(np.array([], dtype=np.int64)).shape == (0,)
    assert relabel_sequential(np.array([5])).tolist() == [0]
    # -1 is renumbered like any other label (pinned: decompose never produces -1).
    assert relabel_sequential(np.array([-1, 5, -1, 2])).tolist() == [0, 1, 0, 2]
    assert relabel_sequential([4, 4, 0]).tolist() == [0, 0, 1]  # array-like input


def test_relabel_sequential_keeps_the_partition(rng):
    labels = rng.integers(-3, 1000, size=500)
    out = relabel_sequential(labels)
    assert set(out.tolist()) == set(range(len(np.unique(labels))))
    # Same partition: equal inputs <=> equal outputs, checked on every pair.
    np.testing.assert_array_equal(labels[:, None] == labels[None, :], out[:, None] == out[None, :])
    # Numbered by first appearance: the first occurrence of label k comes before that of k + 1.
    first = [int(np.flatnonzero(out == k)[0]) for k in range(out.max() + 1)]
    assert first == sorted(first)


@pytest.mark.parametrize("labels", [
    np.array([2, 0, 2, 5, 0, 1], dtype=np.int32),  # node ids: counted in one pass, no sort
    np.array([9, 9, 1, 0], dtype=np.uint8),
    np.array([10**9, 3, 10**9, 7]),  # values far above the count: sorted by np.unique
    np.array([-4, 2, -4, 0]),
], ids=["int32", "uint8", "sparse", "negative"])
def test_relabel_sequential_is_first_appearance_order_on_both_paths(labels):
    first_seen: dict[int, int] = {}
    expected = [first_seen.setdefault(int(v), len(first_seen)) for v in labels]
    out = relabel_sequential(labels)
    assert out.dtype == np.int64 and out.tolist() == expected


# ----------------------------------------------------------------------------- PartTree


def test_tree_navigation():
    tree = make_tree()
    assert (tree.n_nodes, tree.n_points, tree.max_depth) == (7, 8, 3)
    assert tree.children(0).tolist() == [1, 2]
    assert tree.children(2).tolist() == [3, 4]
    assert tree.children(4).tolist() == [5, 6]
    assert tree.children(1).tolist() == [] and tree.children(6).tolist() == []
    assert tree.leaves().tolist() == [1, 3, 5, 6]


@pytest.mark.parametrize(
    ("depth", "nodes", "labels"),
    [
        (0, [0, 0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0, 0]),
        (1, [1, 1, 2, 2, 2, 2, 2, 1], [0, 0, 1, 1, 1, 1, 1, 0]),
        (2, [1, 1, 3, 4, 4, 4, 3, 1], [0, 0, 1, 2, 2, 2, 1, 0]),
        (3, [1, 1, 3, 5, 6, 6, 3, 1], [0, 0, 1, 2, 3, 3, 1, 0]),
        (9, [1, 1, 3, 5, 6, 6, 3, 1], [0, 0, 1, 2, 3, 3, 1, 0]),  # below the deepest level: the leaves
    ],
)
def test_nodes_and_labels_at_depth(depth, nodes, labels):
    tree = make_tree()
    assert tree.nodes_at_depth(depth).tolist() == nodes
    out = tree.labels_at_depth(depth)
    assert out.dtype == np.int64
    assert out.tolist() == labels


def test_labels_at_depth_number_parts_by_their_first_point():
    # Points may end in inner nodes (point 5 in the root), and node 5 holds none.
    tree = PartTree(parent=np.array([-1, 0, 0, 2, 2, 1]), depth=np.array([0, 1, 1, 2, 2, 2]),
                    size=np.array([6, 0, 5, 1, 2, 0]), representative=np.zeros(6, dtype=np.int64),
                    weight=np.ones(6), point_node=np.array([4, 2, 4, 3, 2, 0]))
    assert tree.labels_at_depth(0).tolist() == [0, 0, 0, 0, 0, 0]
    assert tree.labels_at_depth(1).tolist() == [0, 0, 0, 0, 0, 1]
    assert tree.labels_at_depth(2).tolist() == [0, 1, 0, 2, 1, 3]
    assert tree.labels_at_depth(1).tolist() == [0, 0, 0, 0, 0, 1]  # again, from the first points found once


def test_nodes_at_depth_does_not_change_the_tree():
    tree = make_tree()
    tree.nodes_at_depth(0)
    assert tree.point_node.tolist() == POINT_NODE


def test_to_dict_round_trip_through_json():
    tree = make_tree()
    data = json.loads(json.dumps(tree.to_dict()))  # plain JSON types only, or dumps would fail
    assert data["format"] == "pointparts-tree" and data["version"] == 1
    assert data["n_points"] == 8 and data["max_depth"] == 3
    assert [p["children"] for p in data["parts"]] == [[1, 2], [], [3, 4], [], [5, 6], [], []]
    assert data["labels_by_depth"]["2"] == [0, 0, 1, 2, 2, 2, 1, 0]
    assert sorted(data["labels_by_depth"]) == ["0", "1", "2", "3"]
    assert data["parts"][0]["weight"] is None  # the root's infinite weight is not JSON
    back = PartTree.from_dict(data)
    for name in ("parent", "depth", "size", "representative", "point_node"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tree, name))
        assert getattr(back, name).dtype == np.int64
    # A non-finite weight comes back as NaN (documented in FORMATS.md: null when not finite).
    assert np.isnan(back.weight[0])
    np.testing.assert_array_equal(back.weight[1:], tree.weight[1:])
    for d in range(4):
        np.testing.assert_array_equal(back.labels_at_depth(d), tree.labels_at_depth(d))


def test_from_dict_accepts_parts_in_any_order():
    data = make_tree().to_dict()
    data["parts"] = data["parts"][::-1]
    np.testing.assert_array_equal(PartTree.from_dict(data).parent, PARENT)


def broken(change):
    data = json.loads(json.dumps(make_tree().to_dict()))
    change(data)
    return data


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ([1, 2, 3], "not a pointparts part tree"),
        ({"parts": []}, "not a pointparts part tree \\(expected format 'pointparts-tree'\\)"),
        (broken(lambda d: d.update(format="other")), "not a pointparts part tree"),
        (broken(lambda d: d.update(version=2)), "unsupported part tree version 2, expected 1"),
        (broken(lambda d: d.pop("version")), "unsupported part tree version None"),
        (broken(lambda d: d.pop("parts")), "malformed part tree: KeyError\\('parts'\\)"),
        (broken(lambda d: d.pop("point_node")), "malformed part tree: KeyError\\('point_node'\\)"),
        (broken(lambda d: d["parts"][2].pop("depth")), "malformed part tree: KeyError\\('depth'\\)"),
        (broken(lambda d: d["parts"][1].update(size="many")), "malformed part tree"),
        (broken(lambda d: d.update(parts=None)), "malformed part tree"),
        (broken(lambda d: d["parts"][0].update(parent=0)), "node 0 must be the root"),
        (broken(lambda d: d.update(parts=[])), "node 0 must be the root"),
    ],
)
def test_from_dict_errors(data, match):
    with pytest.raises(InvalidInputError, match=match):
        PartTree.from_dict(data)


@pytest.mark.parametrize("change", [
    lambda d: d["point_node"].__setitem__(0, 99),
    lambda d: d["parts"][3].update(parent=9),
], ids=["point_node", "parent"])
def test_from_dict_rejects_dangling_node_references(change):
    with pytest.raises(InvalidInputError, match="malformed part tree"):
        PartTree.from_dict(broken(change))


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (dict(depth=np.array([0, 1])), "PartTree.depth must have 7 entries, got 2"),
        (dict(weight=np.ones(8)), "PartTree.weight must have 7 entries, got 8"),
        (dict(parent=np.array([0, 0, 0, 2, 2, 4, 4])), "node 0 must be the root"),
    ],
)
def test_part_tree_errors(overrides, match):
    with pytest.raises(InvalidInputError, match=match):
        make_tree(**overrides)


def test_empty_part_tree_is_rejected():
    empty = np.array([], dtype=np.int64)
    with pytest.raises(InvalidInputError, match="node 0 must be the root"):
        PartTree(parent=empty, depth=empty, size=empty, representative=empty, weight=empty.astype(float),
                 point_node=empty)


# ----------------------------------------------------------------------------- colours


def wide_tree() -> PartTree:
    """Root with 3 children; child 1 has 4 children; its first child has 3 children."""
    parent = [-1, 0, 0, 0, 1, 1, 1, 1, 4, 4, 4]
    depth = [0, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3]
    n = len(parent)
    leaves = [2, 3, 5, 6, 7, 8, 9, 10]
    return PartTree(parent=np.array(parent), depth=np.array(depth), size=np.ones(n, dtype=np.int64),
                    representative=np.zeros(n, dtype=np.int64), weight=np.ones(n),
                    point_node=np.array(leaves))


@pytest.mark.parametrize("tree", [make_tree(), wide_tree()], ids=["chain", "wide"])
def test_colors_shape_dtype_and_derivation(tree):
    colors = tree.colors()
    assert colors.shape == (tree.n_nodes, 3) and colors.dtype == np.uint8
    np.testing.assert_array_equal(colors, tree.colors())  # deterministic
    for node in range(tree.n_nodes):
        kids = tree.children(node)
        if len(kids):
            # The largest child (the first on ties) keeps its parent's colour exactly.
            largest = kids[np.argsort(-tree.size[kids], kind="stable")][0]
            np.testing.assert_array_equal(colors[largest], colors[node])
    for d in range(tree.max_depth + 1):
        # Every part of a level has a colour of its own (siblings and cousins alike).
        shown = np.unique(tree.nodes_at_depth(d))
        assert len({tuple(colors[k]) for k in shown}) == len(shown)


def test_colors_stay_apart_at_deep_levels():
    # A chain of binary splits 12 levels deep: the old hue-offset scheme made the deep siblings
    # nearly the same colour; now every two parts of a level have two different palette colours.
    parent, depth = [-1], [0]
    tip = 0
    for d in range(1, 13):
        parent += [tip, tip]
        depth += [d, d]
        tip = len(parent) - 2
    n = len(parent)
    leaves = [k for k in range(n) if k not in parent]
    size = np.zeros(n, dtype=np.int64)
    size[leaves] = 1
    for k in range(n - 1, 0, -1):  # children come after their parents
        size[parent[k]] += size[k]
    tree = PartTree(parent=np.array(parent), depth=np.array(depth), size=size,
                    representative=np.zeros(n, dtype=np.int64), weight=np.ones(n),
                    point_node=np.array(leaves))
    colors = tree.colors().astype(float)
    for d in range(1, 13):
        shown = np.unique(tree.nodes_at_depth(d))
        gaps = [np.abs(colors[a] - colors[b]).max() for i, a in enumerate(shown) for b in shown[i + 1:]]
        assert min(gaps) >= 20, d  # the closest two palette colours differ by 23 in a channel


def test_colors_of_a_single_node_tree():
    one = np.array([0])
    tree = PartTree(parent=np.array([-1]), depth=one, size=np.array([3]), representative=one,
                    weight=np.ones(1), point_node=np.zeros(3, dtype=np.int64))
    assert tree.colors().shape == (1, 3)
    assert tree.leaves().tolist() == [0]
    assert tree.labels_at_depth(0).tolist() == [0, 0, 0]


# ----------------------------------------------------------------------------- Decomposition


def test_decomposition_levels():
    tree = make_tree()
    result = Decomposition(labels=tree.labels_at_depth(3), tree=tree, membership=None,
                           boundary_mask=np.zeros(8, dtype=bool), base_indices=np.arange(8),
                           patch=np.arange(8), normals=np.tile([0.0, 0, 1], (8, 1)))
    assert result.n_parts == 4
    assert result.max_depth == 3
    assert result.params == {}
    levels = result.level_labels()
    assert levels.shape == (4, 8) and levels.dtype == np.int64
    np.testing.assert_array_equal(levels[2], [0, 0, 1, 2, 2, 2, 1, 0])
    np.testing.assert_array_equal(result.labels_at_depth(1), tree.labels_at_depth(1))
