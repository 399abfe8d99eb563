"""NumPy files: ``.npy`` (plain or structured array) and ``.npz`` (named arrays).

``.npy``: an (n, 3) array is points, (n, 6) points and normals, wider arrays add columns
``field_<i>``; a structured array uses its field names like PLY properties. ``.npz``:
``points`` (required), optional ``normals``, ``colors``, ``faces``, and any (n,) array as
an attribute. Pickled objects are never loaded.
"""

from __future__ import annotations

import io
import os
import zipfile
from typing import IO

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name
from .ply import _read_bytes

__all__ = ["read_npy", "read_npz", "write_npy", "write_npz"]

_NORMALS = ("nx", "ny", "nz")
_COLORS = ("red", "green", "blue")


def _load(name: str, raw: bytes, kind: str):
    if not raw:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    try:
        return np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        msg = f"{name}: not a valid {kind} file: {exc}"
        raise FileFormatError(msg) from None


def read_npy(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read points from a ``.npy`` array.

    Parameters
    ----------
    file : str, PathLike or binary file
        ``.npy`` file holding an (n, c >= 3) numeric array or a structured array with
        fields ``x``, ``y``, ``z`` (and optionally ``nx ny nz``, ``red green blue``, others).

    Returns
    -------
    PointCloudData

    Raises
    ------
    FileFormatError
        If the file is not an array of a usable shape.

    Examples
    --------
    >>> buf = io.BytesIO(); np.save(buf, np.zeros((4, 6)))
    >>> read_npy(io.BytesIO(buf.getvalue())).normals.shape
    (4, 3)
    """
    name = source_name(file)
    arr = _load(name, _read_bytes(file), "NPY")
    if arr.dtype.names:
        fields = list(arr.dtype.names)
        missing = [c for c in "xyz" if c not in fields]
        if missing or arr.ndim != 1:
            msg = (f"{name}: structured array needs fields x, y, z and one dimension "
                   f"(fields: {', '.join(fields)})")
            raise FileFormatError(msg)
        points = np.column_stack([arr[c].astype(np.float64) for c in "xyz"])
        used = {"x", "y", "z"}
        normals = colors = None
        if all(c in fields for c in _NORMALS):
            normals = np.column_stack([arr[c].astype(np.float64) for c in _NORMALS])
            used.update(_NORMALS)
        if all(c in fields and arr.dtype[c] == np.uint8 for c in _COLORS):
            colors = np.column_stack([arr[c] for c in _COLORS])
            used.update(_COLORS)
        attributes = {c: np.ascontiguousarray(arr[c]) for c in fields if c not in used and arr[c].ndim == 1}
        return PointCloudData(points=points, normals=normals, colors=colors, attributes=attributes,
                              source=name)
    if arr.ndim != 2 or arr.shape[1] < 3 or arr.dtype.kind not in "iuf":
        msg = f"{name}: expected an (n, 3) or (n, 6) numeric array, got shape {arr.shape} of {arr.dtype}"
        raise FileFormatError(msg)
    arr = arr.astype(np.float64)
    normals = arr[:, 3:6].copy() if arr.shape[1] >= 6 else None
    first_extra = 6 if arr.shape[1] >= 6 else 3
    attributes = {f"field_{i}": arr[:, i].copy() for i in range(first_extra, arr.shape[1])}
    return PointCloudData(points=arr[:, :3].copy(), normals=normals, attributes=attributes, source=name)


def read_npz(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read a ``.npz`` archive written by :func:`write_npz` (or by hand).

    Parameters
    ----------
    file : str, PathLike or binary file
        Archive with ``points`` (n, 3) and optional ``normals`` (n, 3), ``colors`` (n, 3)
        uint8, ``faces`` (f, 3) int, and any other (n,) arrays as attributes.

    Returns
    -------
    PointCloudData

    Raises
    ------
    FileFormatError
        If ``points`` is missing or an array has the wrong shape.

    Examples
    --------
    >>> buf = io.BytesIO(); np.savez(buf, points=np.zeros((3, 3)), k=np.arange(3))
    >>> read_npz(io.BytesIO(buf.getvalue())).attributes["k"].tolist()
    [0, 1, 2]
    """
    name = source_name(file)
    archive = _load(name, _read_bytes(file), "NPZ")
    if not isinstance(archive, np.lib.npyio.NpzFile):
        msg = f"{name}: expected an .npz archive, got a single array"
        raise FileFormatError(msg)
    with archive:
        try:
            arrays = {k: archive[k] for k in archive.files}
        except (ValueError, OSError, zipfile.BadZipFile) as exc:
            msg = f"{name}: not a valid NPZ file: {exc}"
            raise FileFormatError(msg) from None
    if "points" not in arrays and "positions" in arrays:  # Open3D's tensor point cloud keys
        arrays["points"] = arrays.pop("positions")
    if "points" not in arrays:
        msg = f"{name}: NPZ archive has no 'points' array (found: {', '.join(arrays) or 'none'})"
        raise FileFormatError(msg)
    points = arrays.pop("points")
    if points.ndim != 2 or points.shape[1] != 3:
        msg = f"{name}: 'points' must have shape (n, 3), got {points.shape}"
        raise FileFormatError(msg)
    n = len(points)
    out = {}
    for key, shape in (("normals", (n, 3)), ("colors", (n, 3))):
        if key in arrays:
            v = arrays.pop(key)
            if v.shape != shape:
                msg = f"{name}: {key!r} must have shape {shape}, got {v.shape}"
                raise FileFormatError(msg)
            if key == "colors" and v.dtype.kind == "f":  # Open3D's colours: floats in [0, 1]
                v = np.round(np.clip(v, 0.0, 1.0) * 255.0)
            out[key] = v.astype(np.uint8) if key == "colors" else v.astype(np.float64)
    faces = arrays.pop("faces", None)
    if faces is not None and (faces.ndim != 2 or faces.shape[1] != 3):
        msg = f"{name}: 'faces' must have shape (f, 3), got {faces.shape}"
        raise FileFormatError(msg)
    attributes = {}
    for key, v in arrays.items():
        if v.shape != (n,):
            msg = f"{name}: array {key!r} must have shape ({n},) like the points, got {v.shape}"
            raise FileFormatError(msg)
        attributes[key] = v
    return PointCloudData(points=points.astype(np.float64), normals=out.get("normals"),
                          colors=out.get("colors"),
                          attributes=attributes, faces=None if faces is None else faces.astype(np.int64),
                          source=name)


def _save(file: str | os.PathLike | IO[bytes], fn, *args, **kwargs) -> None:
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            fn(fh, *args, **kwargs)
    else:
        fn(file, *args, **kwargs)


def write_npy(file: str | os.PathLike | IO[bytes], data: PointCloudData) -> None:
    """Write a structured ``.npy`` array: ``x y z [nx ny nz] [red green blue]`` and attributes.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write (faces are not stored; use ``.npz`` for them).

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_npy(buf, PointCloudData(np.ones((2, 3)), attributes={"label": np.array([0, 1])}))
    >>> np.load(io.BytesIO(buf.getvalue())).dtype.names
    ('x', 'y', 'z', 'label')
    """
    cols: list[tuple[str, np.ndarray]] = [(c, data.points[:, i]) for i, c in enumerate("xyz")]
    if data.normals is not None:
        cols += [(c, data.normals[:, i]) for i, c in enumerate(_NORMALS)]
    if data.colors is not None:
        cols += [(c, data.colors[:, i]) for i, c in enumerate(_COLORS)]
    cols += [(k, np.asarray(v)) for k, v in data.attributes.items()]
    table = np.empty(data.n_points, dtype=[(k, v.dtype) for k, v in cols])
    for k, v in cols:
        table[k] = v
    _save(file, np.save, table, allow_pickle=False)


def write_npz(file: str | os.PathLike | IO[bytes], data: PointCloudData, *, keys: str = "pointparts") -> None:
    """Write a compressed ``.npz`` archive (``points``, ``normals``, ``colors``, ``faces``, attributes).

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write; faces are stored only when the points are the mesh vertices.
    keys : {'pointparts', 'open3d'}, default='pointparts'
        ``open3d``: the keys of Open3D's tensor point cloud (``o3d.t.io.read_point_cloud``):
        ``positions``, ``normals`` and ``colors`` as float32 in [0, 1], the attributes
        under their names, uncompressed (Open3D cannot read a compressed archive).
        :func:`read_npz` reads both.

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_npz(buf, PointCloudData(np.ones((2, 3)), colors=np.zeros((2, 3), np.uint8)))
    >>> read_npz(io.BytesIO(buf.getvalue())).colors.dtype
    dtype('uint8')
    """
    if keys not in ("pointparts", "open3d"):
        msg = f"keys must be 'pointparts' or 'open3d', got {keys!r}"
        raise FileFormatError(msg)
    o3d = keys == "open3d"
    arrays: dict[str, np.ndarray] = {"positions" if o3d else "points": data.points}
    if data.normals is not None:
        arrays["normals"] = data.normals
    if data.colors is not None:
        arrays["colors"] = (data.colors / np.float32(255)).astype(np.float32) if o3d else data.colors
    if data.faces is not None and data.face_index is None:
        arrays["faces"] = data.faces
    for key, v in data.attributes.items():
        if key in arrays:
            msg = f"attribute name {key!r} clashes with an NPZ array of the same name"
            raise FileFormatError(msg)
        arrays[key] = np.asarray(v)
    _save(file, np.savez if o3d else np.savez_compressed, **arrays)  # Open3D reads no compressed archive


_readers = {".npy": read_npy, ".npz": read_npz}
_writers = {".npy": write_npy, ".npz": write_npz}
