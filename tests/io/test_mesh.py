"""Mesh readers (pointparts.io.mesh): OFF by hand, OBJ and STL through trimesh."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import trimesh

from pointparts.errors import FileFormatError
from pointparts.io import PointCloudData
from pointparts.io.mesh import read_off, read_trimesh, write_off

DATA = Path(__file__).parents[1] / "data"


def test_golden_octahedron():
    d = read_off(DATA / "octahedron.off")
    assert d.points.shape == (6, 3) and d.faces.shape == (8, 3)
    assert d.faces[0].tolist() == [0, 2, 4]


def test_off_polygons_and_inline_counts():
    d = read_off(io.BytesIO(b"OFF 4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n"))
    assert d.faces.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_off_round_trip(tmp_path):
    d = PointCloudData(np.random.default_rng(0).normal(size=(4, 3)), faces=np.array([[0, 1, 2], [0, 2, 3]]))
    write_off(tmp_path / "m.off", d)
    r = read_off(tmp_path / "m.off")
    np.testing.assert_array_equal(r.points, d.points)
    np.testing.assert_array_equal(r.faces, d.faces)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"PLY\n", r"line 1: expected an OFF header"),
        (b"OFF\nthree 1 0\n", r"line 2: expected 'vertex_count face_count edge_count'"),
        (b"OFF\n3 1 0\n0 0 0\n1 0 0\n",
         r"the header \(line 2\) declares 3 vertices and 1 faces, but the file ends after 2 vertices"),
        (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n",
         r"line 6: face 0 refers to vertex 5, but there are 3"),
        (b"OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", r"line 4: vertex 1 is not 3 numbers"),
        (b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", r"line 6: face 0 is not 'k i_1 ... i_k' with k >= 3"),
    ],
)
def test_off_errors(tmp_path, content, message):
    p = tmp_path / "bad.off"
    p.write_bytes(content)
    with pytest.raises(FileFormatError, match=r"bad\.off: " + message):
        read_off(p)


@pytest.mark.parametrize("file_type", ["stl", "obj"])
def test_trimesh_formats(tmp_path, file_type):
    box = trimesh.creation.box()
    path = tmp_path / f"box.{file_type}"
    box.export(path)
    d = read_trimesh(path)
    assert d.faces.shape == (12, 3)
    # Same surface, whatever the vertex order: the areas add up to the box's.
    tri = d.points[d.faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    np.testing.assert_allclose(area, box.area, rtol=1e-9)


def test_trimesh_junk(tmp_path):
    p = tmp_path / "junk.stl"
    p.write_bytes(b"\x00\x01garbage" * 5)
    with pytest.raises(FileFormatError, match=r"junk\.stl: "):
        read_trimesh(p)


def test_obj_without_faces_has_no_faces(tmp_path):
    p = tmp_path / "v.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert read_trimesh(p).faces is None
