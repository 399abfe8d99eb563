"""NumPy files: ``.npy`` (plain or structured array) and ``.npz`` (named arrays).

``.npy``: an (n, 3) array is points, (n, 6) points and normals, wider arrays add columns
``field_<i>``; a structured array uses its field names like PLY properties. ``.npz``:
``points`` (required), optional ``normals``, ``colors``, ``faces``, and any (n,) array as
an attribute. Pickled objects are never loaded.
"""

from __future__ import annotations

import io
import math
import os
import zipfile
import zlib
from typing import IO

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name
from ._guard import DEFLATE_MAX_RATIO, check_budget, check_declared
from .ply import _read_bytes

__all__ = ["read_npy", "read_npz", "write_npy", "write_npz"]

_NORMALS = ("nx", "ny", "nz")
_COLORS = ("red", "green", "blue")


def _header(name: str, fp: IO[bytes], what: str) -> tuple[tuple[int, ...], np.dtype, bool]:
    """Shape, dtype and Fortran order from an NPY header at the position of ``fp``."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = fmt.read_array_header_1_0(fp)
        elif version == (2, 0):
            shape, fortran, dtype = fmt.read_array_header_2_0(fp)
        else:
            shape, fortran, dtype = fmt._read_array_header(fp, version)
    except Exception as exc:  # numpy's header parser raises ValueError, TokenError, KeyError, ...
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        msg = f"{name}: not a valid {what}: {text}"
        raise FileFormatError(msg) from None
    if dtype.hasobject:
        msg = f"{name}: not a valid {what}: it holds Python objects (pickled data is never loaded)"
        raise FileFormatError(msg)
    return tuple(shape), dtype, fortran


def _real(name: str, what: str, dtype: np.dtype, kinds: str = "iufb") -> None:
    """Refuse a dtype whose kind is not in ``kinds`` (complex, strings, dates, ...)."""
    if dtype.kind not in kinds:
        plain = {"c": "complex numbers", "U": "text", "S": "bytes", "M": "dates", "m": "time spans"}
        got = plain.get(dtype.kind, f"dtype {dtype}")
        need = "integers" if kinds == "iu" else "real numbers"
        msg = f"{name}: {what} holds {got} ({dtype}), expected {need}"
        raise FileFormatError(msg)


def _read_array(name: str, fp: IO[bytes], what: str, shape: tuple[int, ...], dtype: np.dtype,
                fortran: bool) -> np.ndarray:
    """The data after a header already read from ``fp``."""
    count = math.prod(shape)
    data = bytearray(count * dtype.itemsize)
    got = 0
    try:
        while got < len(data):
            step = fp.readinto(memoryview(data)[got:])
            if not step:
                break
            got += step
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        msg = f"{name}: {what} is corrupt: {exc}"
        raise FileFormatError(msg) from None
    if got < len(data):
        msg = (f"{name}: {what} is truncated: its header declares shape {shape} of {dtype} "
               f"({len(data)} bytes), the data holds {got}")
        raise FileFormatError(msg)
    arr = np.frombuffer(data, dtype=dtype, count=count)
    return arr.reshape(shape[::-1]).transpose() if fortran else arr.reshape(shape)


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
    raw = _read_bytes(file)
    if not raw:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    if raw[:4] == b"PK\x03\x04":
        msg = f"{name}: is an NPZ archive (zip), not a single NPY array; name it .npz"
        raise FileFormatError(msg)
    fp = io.BytesIO(raw)
    shape, dtype, fortran = _header(name, fp, "NPY file")
    check_declared(name, f"the NPY header's shape {shape} of {dtype}", math.prod(shape) * dtype.itemsize,
                   len(raw) - fp.tell())
    arr = _read_array(name, fp, "the NPY data", shape, dtype, fortran)
    if arr.dtype.names:
        fields = list(arr.dtype.names)
        missing = [c for c in "xyz" if c not in fields]
        if missing or arr.ndim != 1:
            msg = (f"{name}: structured array needs fields x, y, z and one dimension "
                   f"(fields: {', '.join(fields)})")
            raise FileFormatError(msg)
        for c in fields:
            _real(name, f"field {c!r}", arr.dtype[c])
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
    _real(name, "the array", arr.dtype)
    if arr.ndim != 2 or arr.shape[1] < 3:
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
    raw = _read_bytes(file)
    if not raw:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    if raw[:6] == b"\x93NUMPY":
        msg = f"{name}: expected an .npz archive, got a single array"
        raise FileFormatError(msg)
    try:
        archive = zipfile.ZipFile(io.BytesIO(raw))
        members = [i for i in archive.infolist() if not i.is_dir()]
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        msg = f"{name}: not a valid NPZ file: {exc}"
        raise FileFormatError(msg) from None
    with archive:
        arrays = _npz_arrays(name, archive, members)
    points = arrays.pop("points")
    n = len(points)
    out = {}
    for key in ("normals", "colors"):
        if key in arrays:
            v = arrays.pop(key)
            if key == "colors" and v.dtype.kind == "f":  # Open3D's colours: floats in [0, 1]
                v = np.round(np.clip(v, 0.0, 1.0) * 255.0)
            out[key] = v.astype(np.uint8) if key == "colors" else v.astype(np.float64)
    faces = arrays.pop("faces", None)
    if faces is not None and faces.size:
        bad = (faces < 0) | (faces >= n)
        if bad.any():
            f = int(np.flatnonzero(bad.any(axis=1))[0])
            msg = (f"{name}: 'faces' row {f} refers to vertex {int(faces[f][bad[f]][0])}, but there are "
                   f"{n} points (indices run from 0 to {n - 1})")
            raise FileFormatError(msg)
    attributes = dict(arrays)
    return PointCloudData(points=points.astype(np.float64), normals=out.get("normals"),
                          colors=out.get("colors"),
                          attributes=attributes, faces=None if faces is None else faces.astype(np.int64),
                          source=name)


def _npz_arrays(name: str, archive: zipfile.ZipFile, members: list[zipfile.ZipInfo]) -> dict[str, np.ndarray]:
    """Every member of an NPZ archive, each header checked against the points before any data is read."""
    headers = {}
    for info in members:
        key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
        what = f"NPZ member {info.filename!r}"
        try:
            with archive.open(info) as fp:
                headers[key] = (info, *_header(name, fp, what))
        except (zipfile.BadZipFile, NotImplementedError, RuntimeError) as exc:
            msg = f"{name}: {what} cannot be read: {exc}"
            raise FileFormatError(msg) from None
    if "points" not in headers and "positions" in headers:  # Open3D's tensor point cloud keys
        headers["points"] = headers.pop("positions")
    if "points" not in headers:
        msg = f"{name}: NPZ archive has no 'points' array (found: {', '.join(headers) or 'none'})"
        raise FileFormatError(msg)
    shape = headers["points"][1]
    if len(shape) != 2 or shape[1] != 3:
        msg = f"{name}: 'points' must have shape (n, 3), got {shape}"
        raise FileFormatError(msg)
    n = shape[0]
    total = 0
    for key, (info, shape, dtype, _) in headers.items():
        if key in ("points", "normals", "colors"):
            want = (n, 3)
        elif key == "faces":
            want = (shape[0] if shape else -1, 3)
        else:
            want = (n,)
        if shape != want:
            rows = "f" if key == "faces" else n
            like = "" if key in ("points", "faces") else " like the points"
            dims = f"({rows}, 3)" if len(want) == 2 else f"({n},)"
            label = f"{key!r}" if key in ("normals", "colors", "faces") else f"array {key!r}"
            msg = f"{name}: {label} must have shape {dims}{like}, got {shape}"
            raise FileFormatError(msg)
        _real(name, f"{key!r}", dtype, "iu" if key == "faces" else "iufb")
        nbytes = math.prod(shape) * dtype.itemsize
        most = info.file_size if info.compress_type == zipfile.ZIP_STORED else (
            min(info.file_size, info.compress_size * DEFLATE_MAX_RATIO))
        check_declared(name, f"NPZ member {info.filename!r} of shape {shape}", nbytes, most)
        total += nbytes
    check_budget(name, "the NPZ arrays", total)
    arrays = {}
    for key, (info, shape, dtype, fortran) in headers.items():
        what = f"NPZ member {info.filename!r}"
        try:
            with archive.open(info) as fp:
                _header(name, fp, what)
                arrays[key] = _read_array(name, fp, what, shape, dtype, fortran)
        except (zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
            msg = f"{name}: {what} is corrupt: {exc}"
            raise FileFormatError(msg) from None
    return arrays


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
