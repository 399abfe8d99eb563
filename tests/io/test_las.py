"""LAS/LAZ (pointparts.io.las)."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.errors import FileFormatError, MissingDependencyError
from pointparts.io import PointCloudData, las
from pointparts.io.las import read_las, write_las

laspy = pytest.importorskip("laspy")


@pytest.mark.parametrize("suffix", [".las", ".laz"])
def test_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(4)
    d = PointCloudData(points=rng.random((25, 3)) * 50 + 1000, normals=rng.normal(size=(25, 3)),
                       colors=rng.integers(0, 256, (25, 3)).astype(np.uint8),
                       attributes={"intensity": np.arange(25, dtype=np.uint16),
                                   "label": np.arange(25, dtype=np.int32), "w": rng.random(25)})
    p = tmp_path / f"c{suffix}"
    write_las(p, d)
    r = read_las(p)
    scale = laspy.read(p).header.scales[0]
    np.testing.assert_allclose(r.points, d.points, rtol=0, atol=scale / 2 + 1e-12)
    np.testing.assert_array_equal(r.normals, d.normals)
    np.testing.assert_array_equal(r.colors, d.colors)
    assert set(r.attributes) == {"intensity", "label", "w"}
    np.testing.assert_array_equal(r.attributes["label"], d.attributes["label"])
    np.testing.assert_array_equal(r.attributes["intensity"], d.attributes["intensity"])
    if suffix == ".laz":
        assert laspy.read(p).header.are_points_compressed


def test_label_is_an_extra_dimension(tmp_path):
    p = tmp_path / "l.las"
    write_las(p, PointCloudData(np.eye(3), attributes={"label": np.array([0, 1, 2], dtype=np.int32)}))
    assert "label" in laspy.read(p).point_format.extra_dimension_names


def test_junk(tmp_path):
    p = tmp_path / "j.las"
    p.write_bytes(b"LASF but not really" + bytes(40))
    with pytest.raises(FileFormatError, match=r"j\.las: not a valid LAS/LAZ file"):
        read_las(p)


def test_missing_laspy_names_the_extra(monkeypatch, tmp_path):
    import builtins

    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "laspy":
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(MissingDependencyError, match=r"pip install pointparts\[las\]"):
        las.read_las(tmp_path / "x.las")
