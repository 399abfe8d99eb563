"""Text point clouds (pointparts.io.text)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pointparts.errors import FileFormatError
from pointparts.io import PointCloudData
from pointparts.io.text import read_text, write_text

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture
def golden():
    with np.load(DATA / "golden_values.npz") as z:
        return {k: z[k] for k in z.files}


def test_golden_xyz_with_comment(golden):
    d = read_text(DATA / "tiny.xyz")
    np.testing.assert_array_equal(d.points, golden["points"])
    np.testing.assert_array_equal(d.normals, golden["normals"])
    assert d.attributes == {}


def test_golden_csv_with_header(golden):
    d = read_text(DATA / "tiny_header.csv")
    np.testing.assert_array_equal(d.points, golden["points"])
    assert d.normals is None
    np.testing.assert_array_equal(d.attributes["intensity"], golden["segment"])
    assert d.attributes["intensity"].dtype == np.int64


def test_golden_pts_count_line_and_colours(golden):
    d = read_text(DATA / "tiny.pts")
    np.testing.assert_array_equal(d.points, golden["points"])
    np.testing.assert_array_equal(d.colors, golden["colors"])
    np.testing.assert_array_equal(d.attributes["intensity"], golden["segment"])


def test_three_columns_and_extra_columns(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("0 0 0\n1 2 3\n")
    d = read_text(p)
    assert d.points.tolist() == [[0, 0, 0], [1, 2, 3]] and d.normals is None
    p.write_text("0 0 0 0 0 1 7 0.5\n1 2 3 0 1 0 8 0.25\n")
    d = read_text(p)
    assert d.normals.tolist() == [[0, 0, 1], [0, 1, 0]]
    assert d.attributes["field_6"].tolist() == [7, 8]
    assert d.attributes["field_7"].tolist() == [0.5, 0.25]


def test_comma_and_tabs(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("0, 0, 0\n1,\t2, 3\n")
    assert read_text(p).points.tolist() == [[0, 0, 0], [1, 2, 3]]
    p = tmp_path / "b.xyz"
    p.write_text("0\t0  0\n  1 2\t3  \n")
    assert read_text(p).points.tolist() == [[0, 0, 0], [1, 2, 3]]


def test_comment_that_is_not_a_header(tmp_path):
    p = tmp_path / "a.xyz"
    p.write_text("# my scan data\n0 0 0\n1 1 1\n")
    assert read_text(p).points.shape == (2, 3)


@pytest.mark.parametrize("suffix", [".xyz", ".csv", ".txt", ".pts"])
def test_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(3)
    d = PointCloudData(points=rng.normal(size=(20, 3)), normals=rng.normal(size=(20, 3)),
                       colors=rng.integers(0, 256, (20, 3)).astype(np.uint8),
                       attributes={"label": np.arange(20), "w": rng.random(20)})
    p = tmp_path / f"c{suffix}"
    write_text(p, d)
    r = read_text(p)
    np.testing.assert_array_equal(r.points, d.points)
    np.testing.assert_array_equal(r.normals, d.normals)
    np.testing.assert_array_equal(r.colors, d.colors)
    np.testing.assert_array_equal(r.attributes["label"], d.attributes["label"])
    np.testing.assert_array_equal(r.attributes["w"], d.attributes["w"])


def test_ragged_columns_name_the_line(tmp_path):
    p = tmp_path / "r.xyz"
    p.write_text("# c\n0 0 0\n1 1 1\n2 2\n")
    with pytest.raises(FileFormatError, match=r"r\.xyz: line 4 has 2 columns, expected 3 \(as on line 2\)"):
        read_text(p)


def test_non_number_names_the_line(tmp_path):
    p = tmp_path / "n.xyz"
    p.write_text("0 0 0\n1 abc 1\n")
    with pytest.raises(FileFormatError, match=r"n\.xyz: line 2: 'abc' is not a number"):
        read_text(p)


def test_nan_names_the_line(tmp_path):
    p = tmp_path / "nan.xyz"
    p.write_text("0 0 0\n1 nan 1\n")
    with pytest.raises(FileFormatError, match=r"nan\.xyz: line 2: point 1 has a NaN or infinite coordinate"):
        read_text(p)


def test_count_line_must_match(tmp_path):
    p = tmp_path / "c.pts"
    p.write_text("3\n0 0 0\n1 1 1\n")
    with pytest.raises(FileFormatError, match=r"c\.pts: line 1 declares 3 points but 2 data lines follow"):
        read_text(p)


def test_binary_junk(tmp_path):
    p = tmp_path / "j.xyz"
    p.write_bytes(b"0 0 0\n\x00\x01\x02")
    msg = r"j\.xyz: not a text point file: binary data \(NUL byte at byte offset 6\)"
    with pytest.raises(FileFormatError, match=msg):
        read_text(p)


def test_header_without_xyz(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text("a,b,c\n0,0,0\n")
    with pytest.raises(FileFormatError, match=r"h\.csv: header has no x, y, z column \(found: a, b, c\)"):
        read_text(p)
