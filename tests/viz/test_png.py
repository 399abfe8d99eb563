"""Tests of pointparts.viz.png: PNG pictures of the levels, view frames, rebuilding a tree."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from pointparts import load_result, tree_from_levels
from pointparts.cli import main
from pointparts.errors import InvalidInputError, MissingDependencyError
from pointparts.io import PointCloudData, write_points, write_tree
from pointparts.result import PartTree
from pointparts.viz import VIEWS, render_levels, save_png, view_basis

Image = pytest.importorskip("PIL.Image", reason="PNGs are read with Pillow (a matplotlib need)")
pytest.importorskip("matplotlib", reason="pictures need the render extra (matplotlib)")


def _table(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A table: a top slab and four legs; levels (top | legs) then (top | each leg)."""
    top = rng.uniform([-2.0, -1.0, 0.0], [2.0, 1.0, 0.3], size=(1500, 3))
    legs, which = [], []
    for i, (x, y) in enumerate([(-1.7, -0.7), (1.7, -0.7), (-1.7, 0.7), (1.7, 0.7)]):
        legs.append(rng.uniform([x - 0.15, y - 0.15, -2.0], [x + 0.15, y + 0.15, 0.0], size=(400, 3)))
        which.append(np.full(400, i + 1))
    points = np.vstack([top, *legs])
    fine = np.concatenate([np.zeros(1500, dtype=int), *which])
    levels = np.stack([np.zeros(len(points), dtype=int), (fine > 0).astype(int), fine])
    return points, levels


@pytest.fixture
def table() -> tuple[np.ndarray, PartTree]:
    points, levels = _table(np.random.default_rng(7))
    return points, tree_from_levels(levels)


def _pixels(path) -> np.ndarray:
    with Image.open(path) as img:
        return np.asarray(img.convert("RGB")).astype(np.float64)


def _count_like(pixels: np.ndarray, colour: np.ndarray) -> int:
    """Pixels whose colour is a shade (a multiple) of ``colour``: the drawn points of a part."""
    flat = pixels.reshape(-1, 3)
    flat = flat[(flat.max(axis=1) < 250) & (np.ptp(flat, axis=1) > 30)]  # not white, not grey
    c = colour / np.linalg.norm(colour)
    cos = flat @ c / np.linalg.norm(flat, axis=1)
    return int((cos > 0.998).sum())


# --- tree_from_levels ----------------------------------------------------------------------


def test_tree_from_levels_reproduces_every_level():
    levels = np.array([[0, 0, 0, 0, 0, 0], [0, 0, 1, 1, 1, 2], [0, 0, 1, 3, 3, 2]])
    tree = tree_from_levels(levels)
    for d in range(3):
        # Same partition as the input row: every (input, rebuilt) pair is one-to-one.
        pairs = np.unique(np.stack([levels[d], tree.labels_at_depth(d)], axis=1), axis=0)
        assert len(pairs) == len(np.unique(levels[d])) == len(np.unique(tree.labels_at_depth(d)))
    assert tree.labels_at_depth(2).tolist() == [0, 0, 1, 2, 2, 3]
    # Parts 0 and 2 of level 1 are not split again: they stay leaves at depth 1.
    assert tree.parent.tolist() == [-1, 0, 0, 0, 2, 2]
    assert tree.depth.tolist() == [0, 1, 1, 1, 2, 2]
    assert tree.size.tolist() == [6, 2, 3, 1, 1, 2]
    assert set(tree.leaves().tolist()) == {1, 3, 4, 5}


def test_tree_from_levels_round_trip_of_a_part_tree():
    tree = PartTree(parent=np.array([-1, 0, 0, 2, 2]), depth=np.array([0, 1, 1, 2, 2]),
                    size=np.array([5, 2, 3, 1, 2]), representative=np.array([0, 0, 2, 2, 3]),
                    weight=np.ones(5), point_node=np.array([1, 1, 3, 4, 4]))
    rebuilt = tree_from_levels(np.stack([tree.labels_at_depth(d) for d in range(3)]))
    assert rebuilt.parent.tolist() == tree.parent.tolist()
    assert rebuilt.size.tolist() == tree.size.tolist()
    assert rebuilt.point_node.tolist() == tree.point_node.tolist()


def test_tree_from_levels_without_level_zero_and_single_row():
    tree = tree_from_levels([[5, 5, 9]])
    assert tree.n_nodes == 3 and tree.max_depth == 1
    assert tree.labels_at_depth(1).tolist() == [0, 0, 1]
    assert tree_from_levels([[0, 0, 0]]).n_nodes == 1


def test_tree_from_levels_rejects_levels_that_do_not_nest():
    with pytest.raises(InvalidInputError, match="do not nest: label 7 of level 2"):
        tree_from_levels([[0, 0, 1, 1], [0, 7, 7, 1]])
    with pytest.raises(InvalidInputError, match=r"shape \(n_levels, n\)"):
        tree_from_levels([0, 1, 2])
    with pytest.raises(InvalidInputError, match="must hold integers"):
        tree_from_levels([[0.5, 1.0]])


# --- views ---------------------------------------------------------------------------------


@pytest.mark.parametrize("frame", ["box", "principal", "world"])
@pytest.mark.parametrize("view", VIEWS)
def test_view_basis_is_right_handed_and_orthonormal(table, frame, view):
    basis = view_basis(table[0], view, frame=frame)
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(np.cross(basis[0], basis[1]), basis[2], atol=1e-9)


def test_front_and_back_look_from_opposite_sides(table):
    front = view_basis(table[0], "front")
    back = view_basis(table[0], "back")
    np.testing.assert_allclose(front[2], -back[2], atol=1e-12)
    np.testing.assert_allclose(front[1], back[1], atol=1e-12)


def test_box_frame_shows_the_table_upright_and_is_pose_invariant(table):
    points = table[0]
    # The table's longest side (x) runs left-right and its legs point down in the front view.
    front = view_basis(points, "front")
    np.testing.assert_allclose(np.abs(front[0]), [1, 0, 0], atol=0.05)
    np.testing.assert_allclose(front[1], [0, 0, 1], atol=0.05)
    # A rotated, shuffled copy gives the same picture coordinates.
    angle = 0.7
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    rot = rot @ np.array([[1, 0, 0], [0, np.cos(1.1), -np.sin(1.1)], [0, np.sin(1.1), np.cos(1.1)]])
    perm = np.random.default_rng(3).permutation(len(points))
    moved = points[perm] @ rot.T
    for view in ("front", "left", "top"):
        a = (points - points.mean(0)) @ view_basis(points, view).T
        b = (moved - moved.mean(0)) @ view_basis(moved, view).T
        np.testing.assert_allclose(b, a[perm], atol=0.05 * np.ptp(points))


def test_view_basis_rejects_unknown_names(table):
    with pytest.raises(InvalidInputError, match="view must be one of"):
        view_basis(table[0], "diagonal")
    with pytest.raises(InvalidInputError, match="frame must be one of"):
        view_basis(table[0], "front", frame="camera")


# --- pictures ------------------------------------------------------------------------------


def test_png_has_the_requested_size_and_shows_every_part(table, tmp_path):
    points, tree = table
    out = save_png(tmp_path / "levels.png", points, tree, size=(900, 700))
    pixels = _pixels(out)
    assert pixels.shape == (700, 900, 3)
    assert (pixels < 250).any(axis=2).mean() > 0.05  # not blank
    colours = tree.colors().astype(float)
    for node in range(1, tree.n_nodes):  # every part of every level is visible
        assert _count_like(pixels, colours[node]) > 100, f"part {node} not visible"
    distinct = np.unique((pixels.reshape(-1, 3) // 16).astype(int), axis=0)
    assert len(distinct) >= 6


def test_level_rows_and_probability_row(table):
    points, tree = table
    rng = np.random.default_rng(0)
    membership = rng.dirichlet([1, 1], size=len(points))
    fig = render_levels(points, tree, membership=membership, views=("front", "back", "top"), size=(600, 500))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles[:3] == ["level 1: 2 parts (front)", "level 1: 2 parts (back)", "level 1: 2 parts (top)"]
    assert "level 2: 5 parts (front)" in titles
    assert "first split: P(most likely part) (top)" in titles
    assert len(fig.axes) == 3 * 3 + 1  # 3 rows of 3 views, plus the colour bar
    colourbar = fig.axes[-1]
    assert colourbar.get_ylim() == pytest.approx((0.5, 1.0))  # 1/k .. 1 for k = 2
    one = render_levels(points, tree, levels=2, views="left", size=(300, 200))
    assert [ax.get_title() for ax in one.axes] == ["level 2: 5 parts (left)"]
    assert one.canvas.get_width_height() == (300, 200)


def test_every_level_has_a_legend_of_labels_sizes_and_colours(table):
    points, tree = table
    fig = render_levels(points, tree, views=("front", "back"), size=(800, 600))
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == tree.max_depth  # one per level row, beside its last view
    for d, legend in zip(range(1, tree.max_depth + 1), legends, strict=True):
        labels, nodes = tree.labels_at_depth(d), tree.nodes_at_depth(d)
        texts = [t.get_text() for t in legend.get_texts()]
        expected = []
        for label in np.unique(labels):
            node = nodes[np.flatnonzero(labels == label)[0]]
            expected.append((f"{label}: {tree.size[node]:,}", tree.colors()[node]))
        assert texts == [text for text, _ in expected]
        for patch, (_, rgb) in zip(legend.get_patches(), expected, strict=True):
            np.testing.assert_allclose(np.array(patch.get_facecolor()[:3]) * 255, rgb, atol=0.5)


def test_default_size_follows_rows_and_views(table):
    points, tree = table
    fig = render_levels(points, tree, views=("front", "back", "left"))
    width, height = fig.canvas.get_width_height()
    assert width == 3 * 420
    single = render_levels(points, tree, levels=[1], views=("front", "back", "left"))
    assert single.canvas.get_width_height()[1] < height / 1.5


def test_drawing_subsample_is_seeded(table, tmp_path):
    points, tree = table
    a = save_png(tmp_path / "a.png", points, tree, max_points=500, size=(400, 300), random_state=1)
    b = save_png(tmp_path / "b.png", points, tree, max_points=500, size=(400, 300), random_state=1)
    c = save_png(tmp_path / "c.png", points, tree, max_points=500, size=(400, 300), random_state=2)
    np.testing.assert_array_equal(_pixels(a), _pixels(b))
    assert not np.array_equal(_pixels(a), _pixels(c))
    fig = render_levels(points, tree, max_points=500, size=(400, 300))
    assert any("drawn: 500 of 3,100 points" in t.get_text() for t in fig.texts)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(levels=3), "at most the tree's max depth 2"),
        (dict(levels="some"), "levels must be one of"),
        (dict(levels=[]), "at least one level"),
        (dict(views=("front", "side")), "views must be one of"),
        (dict(views=()), "at least one view"),
        (dict(size=(10, 10)), "at least 64 x 64"),
        (dict(size="big"), "pair of pixel counts"),
        (dict(max_points=0), "max_points must be at least 1"),
        (dict(membership=np.ones((5, 2))), r"membership must have shape \(3100, k\)"),
        (dict(frame="camera"), "frame must be one of"),
    ],
)
def test_bad_options_raise(table, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        render_levels(*table, **kwargs)


def test_tree_must_match_points(table):
    points, tree = table
    with pytest.raises(InvalidInputError, match="tree describes 3100 points but points has 10"):
        render_levels(points[:10], tree)
    with pytest.raises(InvalidInputError, match="tree must be a PartTree or a Decomposition"):
        render_levels(points, {"parts": []})


def test_existing_file_is_kept_without_overwrite(table, tmp_path):
    out = tmp_path / "p.png"
    out.write_bytes(b"keep")
    with pytest.raises(InvalidInputError, match="output file exists"):
        save_png(out, *table, size=(200, 200))
    assert out.read_bytes() == b"keep"
    save_png(out, *table, size=(200, 200), overwrite=True)
    assert _pixels(out).shape == (200, 200, 3)


def test_missing_matplotlib_names_the_extra(table, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(MissingDependencyError, match=r"pip install pointparts\[render\]"):
        render_levels(*table)


# --- results on disk and the command line --------------------------------------------------


def _write_result(tmp_path, points, levels, name="result.ply"):
    attrs = {f"level_{d}": row.astype(np.int32) for d, row in enumerate(levels)}
    attrs["label"] = levels[-1].astype(np.int32)
    path = tmp_path / name
    write_points(path, PointCloudData(points, attributes=attrs))
    return path


def test_load_result_from_levels_labels_or_tree(tmp_path):
    points, levels = _table(np.random.default_rng(1))
    loaded_points, tree = load_result(_write_result(tmp_path, points, levels))
    np.testing.assert_allclose(loaded_points, points, rtol=1e-6, atol=1e-6)
    assert tree.max_depth == 2
    assert len(np.unique(tree.labels_at_depth(2))) == 5
    only_labels = tmp_path / "labels.ply"
    write_points(only_labels, PointCloudData(points, attributes={"label": levels[2].astype(np.int32)}))
    assert load_result(only_labels)[1].max_depth == 1
    original = tree_from_levels(levels)
    write_tree(tmp_path / "tree.json", original)
    plain = tmp_path / "plain.ply"
    write_points(plain, PointCloudData(points))
    _, from_json = load_result(plain, tree=tmp_path / "tree.json")
    assert from_json.parent.tolist() == original.parent.tolist()


def test_load_result_errors_name_the_file(tmp_path):
    points, levels = _table(np.random.default_rng(1))
    plain = tmp_path / "plain.ply"
    write_points(plain, PointCloudData(points))
    with pytest.raises(InvalidInputError, match=r"plain.ply: no 'level_<d>' or 'label' property"):
        load_result(plain)
    small = tree_from_levels(levels[:, :100])
    write_tree(tmp_path / "small.json", small)
    with pytest.raises(InvalidInputError, match="small.json: the tree describes 100 points but"):
        load_result(plain, tree=tmp_path / "small.json")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(Exception, match="bad.json: not valid JSON"):
        load_result(plain, tree=tmp_path / "bad.json")
    (tmp_path / "other.json").write_text(json.dumps({"format": "something"}))
    with pytest.raises(InvalidInputError, match="other.json: not a pointparts part tree"):
        load_result(plain, tree=tmp_path / "other.json")
    broken = _write_result(tmp_path, points, np.stack([levels[0], levels[2], levels[1]]), "broken.ply")
    with pytest.raises(InvalidInputError, match="broken.ply: levels do not nest"):
        load_result(broken)


def test_cli_render(tmp_path, capsys):
    points, levels = _table(np.random.default_rng(2))
    result = _write_result(tmp_path, points, levels)
    out = tmp_path / "out.png"
    args = ["-q", "render", str(result), "-o", str(out), "--views", "front,left,top", "--size", "600x400"]
    assert main(args) == 0
    assert _pixels(out).shape == (400, 600, 3)
    assert main(["-q", "render", str(result), "-o", str(out), "--level", "1"]) == 1
    assert "output file exists" in capsys.readouterr().err
    assert main(["-q", "render", str(result), "-o", str(out), "--level", "1", "--overwrite"]) == 0
    assert _pixels(out).shape[1] == 2 * 420
    for bad, message in [(["--size", "600"], "--size must be WIDTHxHEIGHT"),
                         (["--level", "x"], "--level must be a level number"),
                         (["--level", "5"], "at most the tree's max depth 2"),
                         (["--views", "front,side"], "views must be one of")]:
        assert main(["-q", "render", str(result), "-o", str(tmp_path / "x.png"), *bad]) == 1
        err = capsys.readouterr().err
        assert err.startswith("pointparts: error:") and message in err and err.count("\n") == 1
    assert not (tmp_path / "x.png").exists()
