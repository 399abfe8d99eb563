"""Point clouds and meshes of other libraries as :class:`PointCloudData`.

Open3D (legacy and tensor point clouds and triangle meshes), trimesh (``Trimesh``,
``PointCloud``), PyVista (``PolyData``) and torch tensors are recognised by the module of
their type, so none of those libraries is imported unless the object comes from it.
Normals and colours come along; a mesh comes back as its vertices and triangles, which
:func:`pointparts.io.read_points` samples as it samples a mesh file. Each library's own
accessors do the conversion; only the dispatch is written here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ._data import PointCloudData

__all__ = ["from_object", "is_foreign_object"]

_LIBRARIES = ("open3d", "trimesh", "pyvista", "torch")


def _library(obj: Any) -> str | None:
    if isinstance(obj, np.ndarray):  # an array subclass (trimesh's TrackedArray, pyvista_ndarray) is an array
        return None
    root = type(obj).__module__.split(".", 1)[0]
    return root if root in _LIBRARIES else None


def is_foreign_object(obj: Any) -> bool:
    """Whether ``obj`` is an object of a library that :func:`from_object` converts.

    Examples
    --------
    >>> is_foreign_object(np.zeros((3, 3))), is_foreign_object([[0, 0, 0]])
    (False, False)
    """
    return _library(obj) is not None


def _colors_u8(values: Any) -> np.ndarray | None:
    """(n, 3) uint8 from float colours in [0, 1] or integer colours (RGBA is cut to RGB)."""
    if values is None:
        return None
    c = np.asarray(values)
    if c.ndim != 2 or c.shape[1] < 3 or len(c) == 0:
        return None
    c = c[:, :3]
    if c.dtype.kind == "f":
        return np.round(np.clip(c, 0.0, 1.0) * 255.0).astype(np.uint8)
    return np.clip(c, 0, 255).astype(np.uint8)


def _open3d(obj: Any, name: str) -> PointCloudData:
    kind = type(obj).__name__
    if ".t.geometry" in type(obj).__module__:  # the tensor API: named attribute maps
        fields = obj.point if kind == "PointCloud" else obj.vertex
        arrays = {k: fields[k].numpy() for k in fields}
        if "positions" not in arrays:
            msg = f"{name}: the Open3D {kind} has no positions"
            raise InvalidInputError(msg)
        points = arrays.pop("positions")
        normals = arrays.pop("normals", None)
        colors = _colors_u8(arrays.pop("colors", None))
        attributes = {k: v.reshape(len(points)) for k, v in arrays.items()
                      if v.ndim == 1 or (v.ndim == 2 and v.shape[1] == 1)}
        faces = None
        if kind == "TriangleMesh":
            faces = obj.triangle.indices.numpy().astype(np.int64)
        return PointCloudData(points=points.astype(np.float64), normals=_float(normals), colors=colors,
                              attributes=attributes, faces=faces, source=name)
    if kind == "PointCloud":
        normals = np.asarray(obj.normals, dtype=np.float64) if obj.has_normals() else None
        return PointCloudData(points=np.asarray(obj.points, dtype=np.float64), normals=normals,
                              colors=_colors_u8(np.asarray(obj.colors)) if obj.has_colors() else None,
                              source=name)
    if kind == "TriangleMesh":
        return PointCloudData(points=np.asarray(obj.vertices, dtype=np.float64),
                              faces=np.asarray(obj.triangles, dtype=np.int64), source=name)
    msg = f"{name}: cannot decompose an Open3D {kind}; pass a PointCloud or a TriangleMesh"
    raise InvalidInputError(msg)


def _float(values: Any) -> np.ndarray | None:
    return None if values is None else np.asarray(values, dtype=np.float64)


def _trimesh(obj: Any, name: str) -> PointCloudData:
    kind = type(obj).__name__
    if kind == "Trimesh":
        return PointCloudData(points=np.asarray(obj.vertices, dtype=np.float64),
                              faces=np.asarray(obj.faces, dtype=np.int64), source=name)
    if kind == "PointCloud":
        colors = obj.colors if len(getattr(obj, "colors", ())) else None
        return PointCloudData(points=np.asarray(obj.vertices, dtype=np.float64), colors=_colors_u8(colors),
                              source=name)
    msg = (f"{name}: cannot decompose a trimesh {kind}; pass a Trimesh or a PointCloud "
           "(a Scene: .dump(concatenate=True))")
    raise InvalidInputError(msg)


def _pyvista(obj: Any, name: str) -> PointCloudData:
    kind = type(obj).__name__
    if kind != "PolyData":
        msg = f"{name}: cannot decompose a PyVista {kind}; pass a PolyData (.extract_surface())"
        raise InvalidInputError(msg)
    faces = None
    if obj.GetNumberOfPolys() + obj.GetNumberOfStrips():
        tri = obj if obj.is_all_triangles else obj.triangulate()
        faces = np.asarray(tri.regular_faces, dtype=np.int64)
        obj = tri
    n = obj.n_points
    data = obj.point_data
    normals = colors = None
    attributes = {}
    for key in data.keys():
        v = np.asarray(data[key])
        if len(v) != n:
            continue
        if key.lower() == "normals" and v.shape == (n, 3):
            normals = v.astype(np.float64)
        elif key.lower() in ("rgb", "rgba", "colors") and v.ndim == 2 and v.shape[1] in (3, 4):
            colors = _colors_u8(v)
        elif v.ndim == 1 and v.dtype.kind in "iufb":
            attributes[key] = v.copy()
    return PointCloudData(points=np.asarray(obj.points, dtype=np.float64), normals=normals, colors=colors,
                          attributes=attributes, faces=faces, source=name)


def _torch(obj: Any, name: str) -> PointCloudData:
    if type(obj).__name__ != "Tensor":
        msg = f"{name}: cannot decompose a torch {type(obj).__name__}; pass a (n, 3) or (n, 6) tensor"
        raise InvalidInputError(msg)
    arr = obj.detach().cpu().numpy().astype(np.float64)
    if arr.ndim == 2 and arr.shape[1] == 6:
        return PointCloudData(points=arr[:, :3].copy(), normals=arr[:, 3:].copy(), source=name)
    return PointCloudData(points=arr, source=name)


def _array_like(obj: Any, name: str) -> PointCloudData:
    try:
        arr = np.array(obj, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 2 or arr.shape[1] not in (3, 6):
        msg = (f"{name}: not a file name, an (n, 3) or (n, 6) array, or a point cloud or mesh of "
               "Open3D, trimesh, PyVista or torch")
        raise InvalidInputError(msg)
    return PointCloudData(points=arr[:, :3].copy(), normals=arr[:, 3:].copy() if arr.shape[1] == 6 else None,
                          source=name)


def from_object(obj: Any, *, name: str | None = None) -> PointCloudData:
    """Convert a point cloud or mesh of Open3D, trimesh, PyVista, or a torch tensor.

    Parameters
    ----------
    obj : object
        ``open3d.geometry.PointCloud``/``TriangleMesh``, ``open3d.t.geometry.PointCloud``/
        ``TriangleMesh``, ``trimesh.Trimesh``/``PointCloud``, ``pyvista.PolyData``, or an
        array-like or torch tensor (n, 3), or (n, 6) with normals.
    name : str, optional
        Name used in messages (default: the type's name).

    Returns
    -------
    PointCloudData
        Points, normals, colours (uint8) and per-point arrays; for a mesh its vertices as
        ``points`` and its triangles as ``faces``.

    Raises
    ------
    InvalidInputError
        If the object is none of these.

    Examples
    --------
    >>> import trimesh
    >>> d = from_object(trimesh.creation.box())
    >>> d.points.shape, d.faces.shape
    ((8, 3), (12, 3))
    """
    library = _library(obj)
    name = name or f"<{type(obj).__module__}.{type(obj).__name__}>"
    if library is None:
        data = _array_like(obj, name)
    else:
        convert = {"open3d": _open3d, "trimesh": _trimesh, "pyvista": _pyvista, "torch": _torch}[library]
        data = convert(obj, name)
    if data.points.ndim != 2 or data.points.shape[1] != 3:
        msg = f"{name}: points must have shape (n, 3), got {data.points.shape}"
        raise InvalidInputError(msg)
    return data
