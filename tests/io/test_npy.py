"""NumPy formats (pointparts.io.npy)."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.errors import FileFormatError
from pointparts.io import PointCloudData
from pointparts.io.npy import read_npy, read_npz, write_npy, write_npz


def _cloud():
    rng = np.random.default_rng(5)
    return PointCloudData(points=rng.normal(size=(15, 3)), normals=rng.normal(size=(15, 3)),
                          colors=rng.integers(0, 256, (15, 3)).astype(np.uint8),
                          attributes={"label": np.arange(15, dtype=np.int32), "w": rng.random(15)})


@pytest.mark.parametrize(("writer", "reader", "suffix"),
                         [(write_npy, read_npy, ".npy"), (write_npz, read_npz, ".npz")])
def test_round_trip(tmp_path, writer, reader, suffix):
    d = _cloud()
    p = tmp_path / f"c{suffix}"
    writer(p, d)
    r = reader(p)
    np.testing.assert_array_equal(r.points, d.points)
    np.testing.assert_array_equal(r.normals, d.normals)
    np.testing.assert_array_equal(r.colors, d.colors)
    assert list(r.attributes) == ["label", "w"]
    np.testing.assert_array_equal(r.attributes["label"], d.attributes["label"])
    assert r.attributes["label"].dtype == np.int32


def test_plain_arrays(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, np.arange(18.0).reshape(3, 6))
    d = read_npy(p)
    assert d.points.tolist()[1] == [6, 7, 8] and d.normals.tolist()[1] == [9, 10, 11]
    np.save(p, np.zeros((3, 2)))
    msg = r"a\.npy: expected an \(n, 3\) or \(n, 6\) numeric array, got shape"
    with pytest.raises(FileFormatError, match=msg):
        read_npy(p)


def test_npz_faces_kept(tmp_path):
    d = PointCloudData(np.eye(3), faces=np.array([[0, 1, 2]]))
    write_npz(tmp_path / "m.npz", d)
    assert read_npz(tmp_path / "m.npz").faces.tolist() == [[0, 1, 2]]


def test_npz_errors(tmp_path):
    p = tmp_path / "z.npz"
    np.savez(p, pts=np.zeros((3, 3)))
    with pytest.raises(FileFormatError, match=r"z\.npz: NPZ archive has no 'points' array \(found: pts\)"):
        read_npz(p)
    np.savez(p, points=np.zeros((3, 3)), w=np.zeros(4))
    with pytest.raises(FileFormatError, match=r"array 'w' must have shape \(3,\) like the points"):
        read_npz(p)
    p.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(FileFormatError, match=r"z\.npz: not a valid NPZ file"):
        read_npz(p)


def test_pickles_are_refused(tmp_path):
    p = tmp_path / "o.npy"
    np.save(p, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(FileFormatError, match=r"o\.npy: not a valid NPY file"):
        read_npy(p)
