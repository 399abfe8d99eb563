"""PLY reading and writing (pointparts.io.ply)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import plyfile
import pytest

from pointparts.errors import FileFormatError
from pointparts.io import PointCloudData
from pointparts.io.ply import read_ply, write_ply

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture
def golden():
    with np.load(DATA / "golden_values.npz") as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("name", ["tiny_ascii.ply", "tiny_binary_be.ply"])
def test_golden_files(name, golden):
    d = read_ply(DATA / name)
    np.testing.assert_array_equal(d.points, golden["points"])
    np.testing.assert_array_equal(d.normals, golden["normals"])
    np.testing.assert_array_equal(d.colors, golden["colors"])
    assert list(d.attributes) == ["segment", "quality"]
    np.testing.assert_array_equal(d.attributes["segment"], golden["segment"])
    np.testing.assert_array_equal(d.attributes["quality"], golden["quality"])
    assert d.attributes["segment"].dtype == np.int32
    assert d.faces is None


def _cloud(rng, n=40):
    return PointCloudData(
        points=rng.normal(size=(n, 3)),
        normals=rng.normal(size=(n, 3)),
        colors=rng.integers(0, 256, size=(n, 3)).astype(np.uint8),
        attributes={"intensity": rng.random(n).astype(np.float32), "label": np.arange(n, dtype=np.int64),
                    "flag": rng.random(n) > 0.5, "class": rng.integers(0, 9, n).astype(np.uint8)},
    )


@pytest.mark.parametrize(("text", "order"), [(False, "<"), (False, ">"), (True, "<")])
def test_round_trip(tmp_path, text, order):
    rng = np.random.default_rng(0)
    d = _cloud(rng)
    path = tmp_path / "c.ply"
    write_ply(path, d, text=text, byte_order=order)
    r = read_ply(path)
    if text:
        np.testing.assert_allclose(r.points, d.points, rtol=1e-15, atol=0)
    else:
        np.testing.assert_array_equal(r.points, d.points)
        np.testing.assert_array_equal(r.normals, d.normals)
    np.testing.assert_array_equal(r.colors, d.colors)
    assert list(r.attributes) == ["intensity", "label", "flag", "class"]
    np.testing.assert_array_equal(r.attributes["intensity"], d.attributes["intensity"])
    np.testing.assert_array_equal(r.attributes["label"], d.attributes["label"])
    np.testing.assert_array_equal(r.attributes["flag"], d.attributes["flag"].astype(np.uint8))
    np.testing.assert_array_equal(r.attributes["class"], d.attributes["class"])


@pytest.mark.parametrize("order", ["<", ">"])
def test_binary_points_written_in_chunks_are_the_bytes_plyfile_writes(tmp_path, monkeypatch, order):
    import pointparts.io.ply as ply

    d = _cloud(np.random.default_rng(1), n=23)
    monkeypatch.setattr(ply, "_ROWS_AT_ONCE", 5)  # five chunks, the last of three rows
    write_ply(tmp_path / "ours.ply", d, byte_order=order)
    read = read_ply(tmp_path / "ours.ply").attributes  # the PLY types write_ply chose
    columns = [*d.points.T, *d.normals.T, *d.colors.T, *d.attributes.values()]
    types = [("x", "f8"), ("y", "f8"), ("z", "f8"), ("nx", "f8"), ("ny", "f8"), ("nz", "f8"),
             ("red", "u1"), ("green", "u1"), ("blue", "u1"), *((k, read[k].dtype) for k in d.attributes)]
    vertex = np.empty(23, dtype=types)
    for (name, _), column in zip(types, columns, strict=True):
        vertex[name] = column
    theirs = tmp_path / "theirs.ply"
    plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")],
                    byte_order=order).write(str(theirs))
    assert (tmp_path / "ours.ply").read_bytes() == theirs.read_bytes()


def test_points_only_without_normals(tmp_path):
    path = tmp_path / "p.ply"
    write_ply(path, PointCloudData(np.arange(36.0).reshape(12, 3)))
    r = read_ply(path)
    assert r.normals is None and r.colors is None and r.attributes == {}
    assert plyfile.PlyData.read(str(path))["vertex"].count == 12


def test_mesh_faces_and_polygon_fans(tmp_path):
    v = np.zeros(5, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    v["x"] = [0, 1, 1, 0, 2]
    v["y"] = [0, 0, 1, 1, 0]
    faces = np.empty(2, dtype=[("vertex_indices", "O")])
    faces["vertex_indices"] = [np.array([0, 1, 2, 3]), np.array([1, 4, 2])]
    path = tmp_path / "m.ply"
    elements = [plyfile.PlyElement.describe(v, "vertex"), plyfile.PlyElement.describe(faces, "face")]
    plyfile.PlyData(elements).write(str(path))
    r = read_ply(path)
    # The quad becomes the fan (0,1,2), (0,2,3); the triangle stays.
    assert r.faces.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 2]]


def test_mesh_written_back_with_faces(tmp_path):
    d = PointCloudData(np.eye(3), faces=np.array([[0, 1, 2]]))
    write_ply(tmp_path / "m.ply", d)
    assert read_ply(tmp_path / "m.ply").faces.tolist() == [[0, 1, 2]]


def _head(count, fmt="ascii"):
    return (f"ply\nformat {fmt} 1.0\nelement vertex {count}\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n").encode()


def test_vertex_count_exceeds_ascii_data(tmp_path):
    p = tmp_path / "short.ply"
    p.write_bytes(_head(5) + b"0 0 0\n1 1 1\n")
    msg = (r"short\.ply: the PLY header declares 5 vertex rows but the data holds only 2 "
           r"\(it ends after line 9\)")
    with pytest.raises(FileFormatError, match=msg):
        read_ply(p)


def test_truncated_binary_gives_byte_offsets(tmp_path):
    p = tmp_path / "cut.ply"
    head = _head(4, "binary_little_endian")
    p.write_bytes(head + np.zeros(4 * 3, "<f4").tobytes()[:30])
    with pytest.raises(FileFormatError, match=rf"cut\.ply: truncated binary PLY: .* 4 vertex rows .* row 2 "
                                              rf"\(file ends at byte {len(head) + 30}, data starts at byte "
                                              rf"{len(head)}\)"):
        read_ply(p)


def test_bad_header_line(tmp_path):
    p = tmp_path / "h.ply"
    p.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty floaty x\nend_header\n0\n")
    with pytest.raises(FileFormatError, match=r"h\.ply: not a valid PLY file: bad header at line 4"):
        read_ply(p)


def test_missing_coordinates(tmp_path):
    p = tmp_path / "noz.ply"
    p.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  b"end_header\n0 0\n")
    msg = r"noz\.ply: PLY vertex element has no z property \(found: x, y\)"
    with pytest.raises(FileFormatError, match=msg):
        read_ply(p)


def test_face_index_out_of_range(tmp_path):
    p = tmp_path / "f.ply"
    p.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                  b"0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    msg = r"f\.ply: PLY face 0 refers to vertex 7 but the file has 3 vertices"
    with pytest.raises(FileFormatError, match=msg):
        read_ply(p)
