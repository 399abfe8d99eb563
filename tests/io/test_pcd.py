"""PCD reading and writing (pointparts.io.pcd)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from pointparts.errors import FileFormatError
from pointparts.io import PointCloudData
from pointparts.io.pcd import read_pcd, write_pcd

DATA = Path(__file__).parents[1] / "data"


def test_golden_binary_compressed_from_liblzf():
    with np.load(DATA / "golden_values.npz") as z:
        golden = {k: z[k] for k in z.files}
    d = read_pcd(DATA / "tiny_compressed.pcd")
    np.testing.assert_array_equal(d.points, golden["points"])
    np.testing.assert_array_equal(d.colors, golden["colors"])
    np.testing.assert_array_equal(d.attributes["label"], golden["segment"])
    assert d.attributes["label"].dtype == np.uint32


def _cloud(n=30):
    rng = np.random.default_rng(2)
    f32 = lambda a: a.astype(np.float32).astype(np.float64)  # noqa: E731 - PCD stores float32
    return PointCloudData(points=f32(rng.normal(size=(n, 3))), normals=f32(rng.normal(size=(n, 3))),
                          colors=rng.integers(0, 256, (n, 3)).astype(np.uint8),
                          attributes={"label": np.arange(n), "w": rng.random(n),
                                      "k": np.arange(n, dtype=np.int16)})


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_round_trip(tmp_path, encoding):
    d = _cloud()
    p = tmp_path / "c.pcd"
    write_pcd(p, d, encoding=encoding)
    r = read_pcd(p)
    np.testing.assert_array_equal(r.points, d.points)
    np.testing.assert_array_equal(r.normals, d.normals)
    np.testing.assert_array_equal(r.colors, d.colors)
    np.testing.assert_array_equal(r.attributes["label"], d.attributes["label"])
    np.testing.assert_array_equal(r.attributes["w"], d.attributes["w"])
    assert r.attributes["k"].dtype == np.int16
    assert f"DATA {encoding}".encode() in p.read_bytes()[:400]


def test_count_fields_and_padding(tmp_path):
    p = tmp_path / "h.pcd"
    p.write_bytes(b"FIELDS x y z h _\nSIZE 4 4 4 4 1\nTYPE F F F F U\nCOUNT 1 1 1 2 3\nWIDTH 2\nHEIGHT 1\n"
                  b"POINTS 2\nDATA ascii\n0 0 0 1 2 9 9 9\n1 1 1 3 4 9 9 9\n")
    d = read_pcd(p)
    assert list(d.attributes) == ["h_0", "h_1"]
    assert d.attributes["h_1"].tolist() == [2, 4]


_HEAD = (b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
         b"WIDTH {w}\nHEIGHT 1\nPOINTS {n}\nDATA {d}\n")


def _head(n, data, width=None):
    return _HEAD.replace(b"{w}", str(n if width is None else width).encode()).replace(
        b"{n}", str(n).encode()).replace(b"{d}", data.encode())


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (_head(5, "ascii") + b"0 0 0\n1 1 1\n",
         r"PCD header says POINTS 5 but only 2 data lines follow \(from line 10\)"),
        (_head(1, "ascii") + b"0 0 0\n1 1 1\n", r"PCD header says POINTS 1 but more 2 data lines follow"),
        (_head(4, "binary") + bytes(20),
         r"PCD header says POINTS 4 \(48 bytes of binary data from byte \d+\) but the file ends at byte \d+, "
         r"after 1 points"),
        (_head(4, "binary", width=3), r"PCD header says POINTS 4 but WIDTH x HEIGHT is 3 x 1 = 3"),
        (_head(2, "binary_compressed") + struct.pack("<II", 4, 99) + bytes(4),
         r"PCD header says POINTS 2 \(24 bytes\) but the compressed block at byte \d+ holds 99 bytes"),
        (_head(2, "binary_compressed") + struct.pack("<II", 50, 24) + bytes(4),
         r"binary_compressed PCD block declares 50 bytes from byte \d+ but the file ends at byte \d+"),
        (_head(2, "binary_compressed") + struct.pack("<II", 2, 24) + b"\x05\x00",
         r"corrupt LZF data .*literal run at byte 0 goes past the end"),
        (_head(2, "zip"), r"PCD DATA must be ascii, binary or binary_compressed, got 'zip'"),
        (b"FIELDS x y z\nSIZE 4 4\nTYPE F F F\nDATA ascii\n", r"PCD header SIZE has 2 entries for 3 FIELDS"),
        (b"FIELDS x y z\nWHAT 4\n", r"not a PCD file: unknown header entry 'WHAT' on line 2"),
        (b"FIELDS x y z\n", r"PCD header ends without a DATA line"),
    ],
)
def test_lying_or_broken_headers(tmp_path, content, message):
    p = tmp_path / "bad.pcd"
    p.write_bytes(content)
    with pytest.raises(FileFormatError, match=r"bad\.pcd: " + message):
        read_pcd(p)


def test_viewpoint_is_read_kept_and_checked(tmp_path):
    """The sensor position of the VIEWPOINT line (its translation) is read, written back and checked."""
    head = (b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
            b"VIEWPOINT 1.5 -2 30 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 0\n1 2 3\n")
    p = tmp_path / "scan.pcd"
    p.write_bytes(head)
    d = read_pcd(p)
    assert d.viewpoint.tolist() == [1.5, -2.0, 30.0]
    write_pcd(tmp_path / "again.pcd", d)
    assert read_pcd(tmp_path / "again.pcd").viewpoint.tolist() == [1.5, -2.0, 30.0]
    p.write_bytes(head.replace(b"VIEWPOINT 1.5 -2 30 1 0 0 0", b"VIEWPOINT 1 2"))
    with pytest.raises(FileFormatError, match=r"scan\.pcd: PCD VIEWPOINT must be 7 numbers"):
        read_pcd(p)
    p.write_bytes(head.replace(b"VIEWPOINT 1.5 -2 30 1 0 0 0\n", b""))
    assert read_pcd(p).viewpoint is None
