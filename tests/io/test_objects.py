"""Other libraries' objects as inputs (pointparts.io.objects), with the real libraries."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from pointparts import PartDecomposer, datasets, decompose, read_points
from pointparts.errors import InvalidInputError
from pointparts.io.objects import from_object


@pytest.fixture(scope="module")
def shape():
    return datasets.dumbbell(1500, random_state=2)


@pytest.fixture(scope="module")
def reference(shape):
    return decompose(shape.points, shape.normals, method="fuzzy", n_parts=3).labels


def _same_as_arrays(obj, reference):
    assert np.array_equal(decompose(obj, method="fuzzy", n_parts=3).labels, reference)
    assert np.array_equal(PartDecomposer(method="fuzzy", n_parts=3).fit(obj).labels_, reference)


def test_no_foreign_library_is_imported_for_arrays():
    code = ("import sys, numpy as np, pointparts as pp; d = pp.datasets.dumbbell(300, random_state=0); "
            "pp.read_points(np.column_stack([d.points, d.normals])); "
            "print([m for m in ('open3d', 'pyvista', 'torch', 'vtkmodules') if m in sys.modules])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_array_likes(shape):
    rows = np.column_stack([shape.points, shape.normals]).tolist()
    d = read_points(rows)
    np.testing.assert_array_equal(d.points, shape.points)
    np.testing.assert_array_equal(d.normals, shape.normals)
    with pytest.raises(InvalidInputError, match=r"not a file name, an \(n, 3\) or \(n, 6\) array"):
        read_points(object())
    with pytest.raises(InvalidInputError, match=r"\(n, 3\) or \(n, 6\)"):
        from_object(np.zeros((20, 4)))


@pytest.mark.slow
def test_open3d_legacy_and_tensor(shape, reference):
    o3d = pytest.importorskip("open3d", reason="open3d does not install here")
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(shape.points))
    pc.normals = o3d.utility.Vector3dVector(shape.normals)
    pc.colors = o3d.utility.Vector3dVector(np.tile([1.0, 0.5, 0.0], (len(shape.points), 1)))
    d = read_points(pc)
    np.testing.assert_array_equal(d.normals, shape.normals)
    assert d.colors[0].tolist() == [255, 128, 0]
    _same_as_arrays(pc, reference)
    t = o3d.t.geometry.PointCloud(o3d.core.Tensor(shape.points))
    t.point.normals = o3d.core.Tensor(shape.normals)
    t.point.part = o3d.core.Tensor(shape.labels.astype(np.int32).reshape(-1, 1))
    d = read_points(t)
    assert d.attributes["part"].tolist() == shape.labels.tolist()
    _same_as_arrays(t, reference)
    mesh = o3d.geometry.TriangleMesh.create_box()
    d = read_points(mesh, sample=400)
    assert d.points.shape == (400, 3) and d.faces.shape == (12, 3)
    np.testing.assert_allclose(np.abs(d.normals).sum(axis=1), 1.0)  # face normals of a box
    with pytest.raises(InvalidInputError, match="cannot decompose an Open3D LineSet"):
        read_points(o3d.geometry.LineSet())


def test_trimesh_mesh_is_sampled_like_a_mesh_file(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(1, 2, 3))
    box.export(tmp_path / "box.off")
    from_file = read_points(tmp_path / "box.off", sample=500, random_state=4)
    from_obj = read_points(box, sample=500, random_state=4)
    np.testing.assert_allclose(from_obj.points, from_file.points, atol=1e-12)
    np.testing.assert_array_equal(from_obj.face_index, from_file.face_index)
    cloud = trimesh.PointCloud(from_obj.points, colors=np.tile([10, 20, 30, 255], (500, 1)))
    d = read_points(cloud)
    assert d.colors[0].tolist() == [10, 20, 30] and d.normals is None


def test_array_subclasses_are_arrays(shape, reference):
    """A library's ndarray subclass (trimesh's TrackedArray of ``mesh.vertices``) is an array."""
    trimesh = pytest.importorskip("trimesh")
    points = trimesh.caching.tracked_array(shape.points)
    assert type(points).__module__.startswith("trimesh")
    normals = trimesh.caching.tracked_array(shape.normals)
    assert np.array_equal(decompose(points, normals, method="fuzzy", n_parts=3).labels, reference)
    np.testing.assert_array_equal(read_points(np.column_stack([points, normals]).view(type(points))).normals,
                                  shape.normals)


@pytest.mark.slow
def test_pyvista_polydata(shape, reference):
    pv = pytest.importorskip("pyvista", reason="pyvista does not install here")
    cloud = pv.PolyData(shape.points)
    cloud.point_data["Normals"] = shape.normals
    cloud.point_data["part"] = shape.labels
    d = read_points(cloud)
    assert d.attributes["part"].tolist() == shape.labels.tolist()
    _same_as_arrays(cloud, reference)
    assert np.array_equal(decompose(cloud.points, cloud.point_data["Normals"], method="fuzzy",
                                    n_parts=3).labels, reference)  # pyvista_ndarray: an array
    sphere = read_points(pv.Sphere(), sample=300)
    assert sphere.points.shape == (300, 3) and sphere.faces is not None
    np.testing.assert_allclose(np.linalg.norm(sphere.points, axis=1), 0.5, atol=0.02)


def test_torch_tensor(shape, reference):
    torch = pytest.importorskip("torch", reason="torch is not installed (not a test extra: too large)")
    _same_as_arrays(torch.from_numpy(np.column_stack([shape.points, shape.normals])), reference)
