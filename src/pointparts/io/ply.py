"""PLY (ASCII, binary little- and big-endian) through plyfile.

Every vertex property is kept: ``x y z`` become the points, ``nx ny nz`` (or
``normal_x ...``) the normals, ``red green blue`` (uint8) the colours, everything else an
attribute. A ``face`` element with ``vertex_indices`` makes the file a mesh (polygons are
split into triangle fans).
"""

from __future__ import annotations

import io
import os
from typing import IO, Any

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name

__all__ = ["read_ply", "write_ply"]

_NORMAL_NAMES = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_COLOR_NAMES = (("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue"))
_FACE_LISTS = ("vertex_indices", "vertex_index")
_PLY_TYPES = {"i1", "u1", "i2", "u2", "i4", "u4", "f4", "f8"}


def _read_bytes(file: str | os.PathLike | IO[bytes]) -> bytes:
    if isinstance(file, (str, os.PathLike)):
        with open(file, "rb") as fh:
            return fh.read()
    return file.read()


def _header_end(raw: bytes) -> int:
    """Byte offset of the first data byte (just after ``end_header``), or -1."""
    pos = raw.find(b"end_header")
    if pos < 0:
        return -1
    nl = raw.find(b"\n", pos)
    return len(raw) if nl < 0 else nl + 1


def _element_error(name: str, raw: bytes, exc: Any) -> FileFormatError:
    """Turn plyfile's element parse error into a message with the vertex count and offset."""
    element = getattr(exc, "element", None)
    el_name = getattr(element, "name", "?")
    count = getattr(element, "count", None)
    row = getattr(exc, "row", None)
    start = _header_end(raw)
    what = str(exc).split(": ")[-1]
    text = b"format ascii" in raw[:max(start, 0)]
    if "end-of-file" in what:
        if text:
            msg = (f"{name}: the PLY header declares {count} {el_name} rows but the data holds "
                   f"only {row} (it ends after line {_line_of(raw, start) + (row or 0) - 1})")
        else:
            msg = (f"{name}: truncated binary PLY: the header declares {count} {el_name} rows "
                   f"but the data ends at row {row} (file ends at byte {len(raw)}, data starts "
                   f"at byte {start})")
        return FileFormatError(msg)
    where = f"row {row}"
    if text and row is not None:
        where += f" (line {_line_of(raw, start) + row})"
    msg = f"{name}: malformed PLY {el_name} data at {where}: {what}"
    return FileFormatError(msg)


def _line_of(raw: bytes, offset: int) -> int:
    """1-based line number of the byte at ``offset``."""
    return raw.count(b"\n", 0, max(offset, 0)) + 1


def _triangulate(name: str, faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """(f, 3) int64 triangles from plyfile's per-face index lists (fans for polygons)."""
    if len(faces) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if faces.dtype != object:
        tri = np.asarray(faces, dtype=np.int64).reshape(len(faces), -1)
    else:
        lengths = np.fromiter((len(f) for f in faces), dtype=np.int64, count=len(faces))
        if (lengths == 3).all():
            tri = np.vstack(faces).astype(np.int64)
        else:
            bad = np.flatnonzero(lengths < 3)
            if bad.size:
                msg = (f"{name}: PLY face {int(bad[0])} has {int(lengths[bad[0]])} vertices, "
                       "expected at least 3")
                raise FileFormatError(msg)
            rows = []
            for f in faces:
                f = np.asarray(f, dtype=np.int64)
                rows.append(np.column_stack([np.full(len(f) - 2, f[0]), f[1:-1], f[2:]]))
            tri = np.vstack(rows)
    if tri.ndim != 2 or tri.shape[1] < 3:
        msg = f"{name}: PLY faces must have at least 3 vertices, got shape {tri.shape}"
        raise FileFormatError(msg)
    if tri.shape[1] > 3:
        k = tri.shape[1]
        fans = [np.column_stack([tri[:, 0], tri[:, i], tri[:, i + 1]]) for i in range(1, k - 1)]
        tri = np.concatenate(fans)
    bad = (tri < 0) | (tri >= n_vertices)
    if bad.any():
        face = int(np.flatnonzero(bad.any(axis=1))[0])
        msg = (f"{name}: PLY face {face} refers to vertex {int(tri[face][bad[face]][0])} but the file "
               f"has {n_vertices} vertices")
        raise FileFormatError(msg)
    return tri


def read_ply(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read a PLY point cloud or mesh.

    Parameters
    ----------
    file : str, PathLike or binary file
        PLY file (ASCII or binary, either byte order).

    Returns
    -------
    PointCloudData
        ``faces`` is set when the file holds a non-empty ``face`` element.

    Raises
    ------
    FileFormatError
        If the header is malformed, the data is shorter than the header declares, or the
        vertex element lacks ``x``, ``y`` or ``z``.

    Examples
    --------
    >>> import io
    >>> head = (b"ply\\nformat ascii 1.0\\nelement vertex 1\\nproperty float x\\nproperty float y\\n"
    ...         b"property float z\\nproperty int k\\nend_header\\n")
    >>> d = read_ply(io.BytesIO(head + b"1 2 3 7\\n"))
    >>> d.points.tolist(), d.attributes["k"].tolist()
    ([[1.0, 2.0, 3.0]], [7])
    """
    import plyfile

    name = source_name(file)
    if isinstance(file, (str, os.PathLike)):
        # plyfile memory-maps binary data when given a path (fast); arrays are copied below.
        source: Any = os.fspath(file)
        if os.path.getsize(source) == 0:
            msg = f"{name}: file is empty"
            raise FileFormatError(msg)

        def raw_bytes() -> bytes:
            with open(source, "rb") as fh:
                return fh.read()
    else:
        raw = file.read()
        if not raw:
            msg = f"{name}: file is empty"
            raise FileFormatError(msg)
        source = io.BytesIO(raw)

        def raw_bytes() -> bytes:
            return raw
    try:
        data = plyfile.PlyData.read(source)
        elements = {el.name: el for el in data.elements}
        if "vertex" not in elements:
            msg = f"{name}: PLY file has no 'vertex' element (found: {', '.join(elements) or 'none'})"
            raise FileFormatError(msg)
        vertex = elements["vertex"].data
        face_el = elements.get("face")
        face_data = None
        if face_el is not None and face_el.count > 0:
            field = next((f for f in _FACE_LISTS if f in face_el.data.dtype.names), None)
            if field is None:
                msg = f"{name}: PLY face element has no vertex_indices list"
                raise FileFormatError(msg)
            face_data = face_el.data[field]
    except plyfile.PlyHeaderParseError as exc:
        line = getattr(exc, "line", None)
        what = str(exc).split(": ", 1)[-1]
        where = f" at line {line}" if line else ""
        msg = f"{name}: not a valid PLY file: bad header{where}: {what}"
        raise FileFormatError(msg) from None
    except plyfile.PlyElementParseError as exc:
        raise _element_error(name, raw_bytes(), exc) from None
    except (plyfile.PlyParseError, ValueError, UnicodeDecodeError) as exc:
        msg = f"{name}: not a valid PLY file: {exc}"
        raise FileFormatError(msg) from None

    names = list(vertex.dtype.names or ())
    missing = [c for c in "xyz" if c not in names]
    if missing:
        msg = f"{name}: PLY vertex element has no {', '.join(missing)} property (found: {', '.join(names)})"
        raise FileFormatError(msg)
    used = {"x", "y", "z"}
    points = np.column_stack([vertex[c].astype(np.float64) for c in "xyz"])
    normals = None
    for trio in _NORMAL_NAMES:
        if all(c in names for c in trio):
            normals = np.column_stack([vertex[c].astype(np.float64) for c in trio])
            used.update(trio)
            break
    colors = None
    for trio in _COLOR_NAMES:
        if all(c in names and vertex.dtype[c] == np.uint8 for c in trio):
            colors = np.column_stack([vertex[c] for c in trio]).astype(np.uint8)
            used.update(trio)
            break
    attributes = {}
    for c in names:
        if c in used or vertex.dtype[c].kind == "O":
            continue
        attributes[c] = np.ascontiguousarray(vertex[c]).astype(vertex.dtype[c].newbyteorder("="))
    faces = None if face_data is None else _triangulate(name, face_data, len(points))
    del data, vertex, face_data  # release the memory map
    return PointCloudData(points=points, normals=normals, colors=colors, attributes=attributes,
                          faces=faces, source=name)


def _ply_dtype(values: np.ndarray) -> np.dtype:
    """The closest PLY scalar type for an attribute array."""
    dt = np.asarray(values).dtype
    if dt == np.bool_:
        return np.dtype("u1")
    if dt.kind in "iu" and dt.str[1:] not in _PLY_TYPES:
        v = np.asarray(values)
        if v.size == 0 or (v.min() >= np.iinfo(np.int32).min and v.max() <= np.iinfo(np.int32).max):
            return np.dtype("i4")
        return np.dtype("f8")
    if dt.kind == "f" and dt.str[1:] not in _PLY_TYPES:
        return np.dtype("f8")
    if dt.kind not in "iuf":
        msg = f"attribute of dtype {dt} cannot be stored in PLY"
        raise FileFormatError(msg)
    return np.dtype(dt.str[1:])


def write_ply(file: str | os.PathLike | IO[bytes], data: PointCloudData, *, text: bool = False,
              byte_order: str = "<", face_colors: np.ndarray | None = None,
              face_attributes: dict[str, np.ndarray] | None = None) -> None:
    """Write points, normals, colours and attributes as PLY (a mesh when it is one).

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination (written directly; use :func:`pointparts.io.write_points` for the
        atomic, no-clobber version).
    data : PointCloudData
        What to write. ``faces`` are written when the points are the mesh vertices
        (``face_index`` is None).
    text : bool, default=False
        ASCII instead of binary.
    byte_order : {'<', '>'}, default='<'
        Byte order of binary files.
    face_colors : (f, 3) uint8, optional
        A colour per face (``red green blue`` of the face element), for a mesh.
    face_attributes : dict of str to (f,) array, optional
        Other per-face properties, for a mesh.

    Examples
    --------
    >>> import io
    >>> buf = io.BytesIO()
    >>> write_ply(buf, PointCloudData(np.ones((2, 3)), attributes={"k": np.arange(2)}))
    >>> read_ply(io.BytesIO(buf.getvalue())).attributes["k"].tolist()
    [0, 1]
    """
    import plyfile

    n = data.n_points
    fields: list[tuple[str, np.ndarray, np.dtype]] = []
    for i, c in enumerate("xyz"):
        fields.append((c, data.points[:, i], np.dtype("f8")))
    if data.normals is not None:
        for i, c in enumerate(("nx", "ny", "nz")):
            fields.append((c, data.normals[:, i], np.dtype("f8")))
    if data.colors is not None:
        for i, c in enumerate(("red", "green", "blue")):
            fields.append((c, data.colors[:, i], np.dtype("u1")))
    for key, values in data.attributes.items():
        fields.append((key, np.asarray(values), _ply_dtype(values)))
    vertex = np.empty(n, dtype=[(k, dt) for k, _, dt in fields])
    for k, v, _ in fields:
        vertex[k] = v
    elements = [plyfile.PlyElement.describe(vertex, "vertex")]
    if data.faces is not None and data.face_index is None and len(data.faces):
        face_fields = [("vertex_indices", np.asarray(data.faces), np.dtype("i4"))]
        if face_colors is not None:
            face_fields += [(c, np.asarray(face_colors)[:, i], np.dtype("u1"))
                            for i, c in enumerate(("red", "green", "blue"))]
        face_fields += [(k, np.asarray(v), _ply_dtype(v)) for k, v in (face_attributes or {}).items()]
        faces = np.empty(len(data.faces), dtype=[(k, dt, (3,)) if k == "vertex_indices" else (k, dt)
                                                 for k, _, dt in face_fields])
        for k, v, _ in face_fields:
            faces[k] = v
        elements.append(plyfile.PlyElement.describe(faces, "face", len_types={"vertex_indices": "u1"}))
    ply = plyfile.PlyData(elements, text=text, byte_order=byte_order)
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            ply.write(fh)
    else:
        ply.write(file)


_readers = {".ply": read_ply}
_writers = {".ply": write_ply}
