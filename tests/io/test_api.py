"""The io package API: read_points, write_points, labels, trees, results, face labels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import plyfile
import pytest

from pointparts.errors import FileFormatError, InvalidInputError
from pointparts.io import (
    MIN_POINTS,
    PointCloudData,
    available_formats,
    face_labels,
    read_points,
    write_face_labels,
    write_labels,
    write_points,
    write_result_points,
    write_tree,
)
from pointparts.result import Decomposition, PartTree

DATA = Path(__file__).parents[1] / "data"


def make_result(n=12):
    """A hand-made two-level decomposition of ``n`` points (n divisible by 3)."""
    k = n // 3
    point_node = np.repeat([1, 3, 4], k)
    tree = PartTree(parent=np.array([-1, 0, 0, 2, 2]), depth=np.array([0, 1, 1, 2, 2]),
                    size=np.array([n, k, 2 * k, k, k]), representative=np.array([0, 0, k, k, 2 * k]),
                    weight=np.array([1.0, 0.5, 0.7, 0.1, 0.2]), point_node=point_node)
    return Decomposition(labels=np.repeat([0, 1, 2], k), tree=tree, membership=None,
                         boundary_mask=np.zeros(n, bool), base_indices=np.arange(n), patch=np.arange(n),
                         normals=np.tile([0.0, 0.0, 1.0], (n, 1)))


def test_available_formats_lists_every_extension():
    f = available_formats()
    for ext in (".ply", ".xyz", ".pts", ".txt", ".csv", ".off", ".obj", ".stl", ".pcd", ".las", ".laz",
                ".npy", ".npz"):
        assert f[ext]["read"], ext
    assert not f[".stl"]["write"] and f[".pcd"]["write"]
    assert f[".las"]["extra"] == "las"


@pytest.mark.parametrize("suffix", [".ply", ".xyz", ".csv", ".pcd", ".npy", ".npz", ".las", ".laz"])
def test_write_then_read_every_point_format(tmp_path, suffix):
    if suffix in (".las", ".laz"):
        pytest.importorskip("laspy")
    rng = np.random.default_rng(9)
    pts = rng.normal(size=(30, 3)).astype(np.float32).astype(np.float64)
    nrm = rng.normal(size=(30, 3)).astype(np.float32).astype(np.float64)
    d = PointCloudData(pts, normals=nrm, attributes={"label": np.arange(30, dtype=np.int32)})
    p = tmp_path / f"c{suffix}"
    write_points(p, d)
    r = read_points(p)
    atol = 1e-6 if suffix in (".las", ".laz") else 0
    np.testing.assert_allclose(r.points, d.points, rtol=0, atol=atol)
    np.testing.assert_array_equal(r.normals, d.normals)
    # .xyz has no header (Open3D's reader refuses one): the label is the seventh column.
    name = "field_6" if suffix == ".xyz" else "label"
    np.testing.assert_array_equal(r.attributes[name], d.attributes["label"])


def test_mesh_is_sampled_with_face_index():
    d = read_points(DATA / "octahedron.off", sample=200, random_state=1)
    assert d.points.shape == (200, 3) and d.faces.shape == (8, 3) and d.vertices.shape == (6, 3)
    # Every sample lies on the face it names: |x| + |y| + |z| = 1 on the octahedron, and the
    # normal is that face's outward normal (the signs of the sample's coordinates).
    np.testing.assert_allclose(np.abs(d.points).sum(axis=1), 1.0, atol=1e-12)
    centroid = d.vertices[d.faces[d.face_index]].mean(axis=1)
    np.testing.assert_allclose(d.normals, centroid / np.linalg.norm(centroid, axis=1)[:, None], atol=1e-12)
    again = read_points(DATA / "octahedron.off", sample=200, random_state=1)
    np.testing.assert_array_equal(again.points, d.points)


def test_too_few_mesh_vertices():
    with pytest.raises(InvalidInputError, match=r"has 6 points, but the decomposition needs at least 10"):
        read_points(DATA / "octahedron.off", vertices=True)


def test_vertices_mode_on_a_larger_mesh(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    path = tmp_path / "s.stl"
    sphere.export(path)
    d = read_points(path, vertices=True)
    assert d.face_index is None and d.faces is not None
    assert len(d.points) == len(sphere.vertices)  # STL's per-triangle vertices are welded
    # On a sphere the area-weighted vertex normal points along the position vector.
    radial = d.points / np.linalg.norm(d.points, axis=1)[:, None]
    assert np.min(np.sum(d.normals * radial, axis=1)) > 0.99


def test_result_ply_has_labels_levels_and_colours(tmp_path):
    rgb = np.full((12, 3), 7, np.uint8)
    d = PointCloudData(np.arange(36.0).reshape(12, 3), colors=rgb, attributes={"label": np.arange(12)})
    res = make_result()
    p = tmp_path / "out.ply"
    write_result_points(p, d, res)
    v = plyfile.PlyData.read(str(p))["vertex"]
    names = [prop.name for prop in v.properties]
    assert names == ["x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "input_red", "input_green",
                     "input_blue", "input_label", "scalar_label", "scalar_level_0", "scalar_level_1",
                     "scalar_level_2", "quality"]
    assert v["scalar_label"].tolist() == res.labels.tolist()
    assert v["quality"].dtype == np.float32 and v["quality"].tolist() == res.labels.tolist()
    assert v["scalar_level_1"].tolist() == [0] * 4 + [1] * 8
    assert v["scalar_level_0"].tolist() == [0] * 12
    assert v["input_label"].tolist() == list(range(12))
    colors = res.tree.colors()
    assert [v["red"][0], v["green"][0], v["blue"][0]] == colors[1].tolist()
    assert [v["red"][-1], v["green"][-1], v["blue"][-1]] == colors[4].tolist()
    # No input normals: the decomposition's normals are written.
    assert v["nz"].tolist() == [1.0] * 12


def test_result_needs_matching_points(tmp_path):
    with pytest.raises(InvalidInputError, match="result has 12 labels for 9 points"):
        write_result_points(tmp_path / "o.ply", PointCloudData(np.zeros((9, 3))), make_result())
    assert not (tmp_path / "o.ply").exists()


@pytest.mark.parametrize("suffix", [".txt", ".npy"])
def test_labels_round_trip(tmp_path, suffix):
    p = tmp_path / f"l{suffix}"
    write_labels(p, np.array([3, 0, 2]))
    got = np.load(p) if suffix == ".npy" else np.loadtxt(p, dtype=np.int64)
    assert got.tolist() == [3, 0, 2]
    if suffix == ".txt":
        assert p.read_text() == "3\n0\n2\n"


def test_labels_text_of_any_integers(tmp_path):
    """Part labels (small, non-negative) and any other integers: one decimal per line."""
    for labels in (np.array([0, 65535, 7]), np.array([65536, -3, 0]), np.zeros(0, dtype=np.int64)):
        p = tmp_path / "l.txt"
        write_labels(p, labels, overwrite=True)
        assert p.read_text() == "".join(f"{v}\n" for v in labels.tolist())


def test_tree_json_round_trip(tmp_path):
    res = make_result()
    p = tmp_path / "t.json"
    write_tree(p, res.tree)
    doc = json.loads(p.read_text())
    assert doc["format"] == "pointparts-tree" and doc["version"] == 1
    assert [part["parent"] for part in doc["parts"]] == [-1, 0, 0, 2, 2]
    assert doc["labels_by_depth"]["2"] == res.labels.tolist()
    back = PartTree.from_dict(doc)
    np.testing.assert_array_equal(back.parent, res.tree.parent)
    np.testing.assert_array_equal(back.weight, res.tree.weight)


def test_face_labels_majority_and_nearest():
    verts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 0, 0], [11, 0, 0], [10, 1, 0]])
    faces = np.array([[0, 1, 2], [3, 4, 5], [0, 2, 1]])
    # Face 0 has samples labelled 5, 5, 2: majority 5. Face 1 has labels 1 and 4, a tie: the
    # smaller label, 1, wins (pinned). Face 2 has no sample: it takes the label of the sample
    # nearest its centroid (1/3, 1/3, 0), which is the first sample (label 5).
    points = np.array([[0.3, 0.3, 0], [0.2, 0.1, 0], [0.9, 0.05, 0], [10.2, 0.2, 0], [10.5, 0.1, 0]])
    d = PointCloudData(points, faces=faces, face_index=np.array([0, 0, 0, 1, 1]), vertices=verts)
    assert face_labels(d, [5, 5, 2, 4, 1]).tolist() == [5, 1, 5]


def test_face_labels_from_vertices():
    d = PointCloudData(np.zeros((4, 3)), faces=np.array([[0, 1, 2], [1, 2, 3]]))
    assert face_labels(d, [0, 1, 1, 2]).tolist() == [1, 1]


def test_write_face_labels_of_a_sampled_mesh(tmp_path):
    d = read_points(DATA / "octahedron.off", sample=300)
    labels = (d.points[:, 2] > 0).astype(int)
    p = tmp_path / "f.seg"
    write_face_labels(p, d, labels)
    assert p.read_text().split() == ["1"] * 4 + ["0"] * 4


def test_face_labels_need_a_mesh():
    with pytest.raises(InvalidInputError, match="not a mesh"):
        face_labels(PointCloudData(np.zeros((3, 3)), source="a.xyz"), [0, 0, 0])


def test_min_points_constant():
    assert MIN_POINTS == 10


def test_unwritable_extension(tmp_path):
    with pytest.raises(FileFormatError, match=r"o\.stl: cannot write '\.stl' files \(writable: "):
        write_points(tmp_path / "o.stl", PointCloudData(np.zeros((10, 3))))
    assert list(tmp_path.iterdir()) == []
