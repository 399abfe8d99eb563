"""PLY (ASCII, binary little- and big-endian) through plyfile.

Every vertex property is kept: ``x y z`` become the points, ``nx ny nz`` (or
``normal_x ...``) the normals, ``red green blue`` (uint8) the colours, everything else an
attribute. A ``face`` element with ``vertex_indices`` makes the file a mesh (polygons are
split into triangle fans). A binary point cloud's vertices are written here, a block of rows
at a time, after plyfile's header: the bytes plyfile writes, without its whole-cloud record array.
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import IO, Any

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name
from ._guard import check_declared

__all__ = ["read_ply", "write_ply"]

_NORMAL_NAMES = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_COLOR_NAMES = (("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue"))
_FACE_LISTS = ("vertex_indices", "vertex_index")
_PLY_TYPES = {"i1", "u1", "i2", "u2", "i4", "u4", "f4", "f8"}
_TYPE_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
               "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
               "double": 8, "float64": 8}
_HEADER_LIMIT = 1 << 20
_ROWS_AT_ONCE = 65_536
"""Vertices that a binary point cloud's writer fills and writes at a time."""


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


def _short_data(name: str, raw: bytes, binary: bool, elements: list, index: int, rows_before: int,
                row_bytes: int) -> FileFormatError | None:
    """The message for data shorter than element ``index`` needs, with the rows it does hold.

    None when an ASCII file has the lines but they are too short: plyfile then names the row.
    """
    el_name, count, props = elements[index]
    start = _header_end(raw)
    if binary:
        if all(kind == "scalar" for kind, _, _ in props):
            row = (len(raw) - start - rows_before) // max(row_bytes, 1)
            msg = (f"{name}: truncated binary PLY: the header declares {count} {el_name} rows "
                   f"but the data ends at row {row} (file ends at byte {len(raw)}, data starts "
                   f"at byte {start})")
            return FileFormatError(msg)
        msg = (f"{name}: truncated binary PLY: the header's {count} {el_name} rows need at least "
               f"{count * row_bytes} bytes but {len(raw) - start - rows_before} remain (file ends at "
               f"byte {len(raw)})")
        return FileFormatError(msg)
    lines = raw[start:].split(b"\n")
    if lines and not lines[-1].strip():
        lines.pop()
    have = max(len(lines) - rows_before, 0)
    if have >= count:
        return None
    msg = (f"{name}: the PLY header declares {count} {el_name} rows but the data holds only {have} "
           f"(it ends after line {_line_of(raw, start) + rows_before + have - 1})")
    return FileFormatError(msg)


def _check_sizes(name: str, head: bytes, size: int, raw_bytes: Any) -> None:
    """Refuse a header whose element counts need more bytes than the file has (the memory guard).

    ``head`` is the start of the file (up to ``end_header``), ``size`` the file's length. A
    binary row takes at least the bytes of its scalars and list counts, an ASCII row two
    bytes per value (a digit and a separator). Headers plyfile cannot parse are left to it.
    """
    if not head.startswith(b"ply"):
        msg = f"{name}: not a valid PLY file: bad header at line 1: expected 'ply'"
        raise FileFormatError(msg)
    end = _header_end(head)
    if end < 0:
        return
    try:
        head[:end].decode("ascii")
    except UnicodeDecodeError as exc:
        msg = f"{name}: not a valid PLY file: the header is not ASCII text (byte offset {exc.start})"
        raise FileFormatError(msg) from None
    fmt = ""
    elements: list[list] = []  # [name, count, properties: list of (kind, name, size)]
    for line in head[:end].decode("ascii").splitlines():
        tok = line.split()
        if len(tok) >= 2 and tok[0] == "format":
            fmt = tok[1]
        elif len(tok) == 3 and tok[0] == "element":
            try:
                count = int(tok[2])
            except ValueError:
                return
            if count < 0:
                msg = f"{name}: not a valid PLY file: element {tok[1]!r} has a negative count {count}"
                raise FileFormatError(msg)
            elements.append([tok[1], count, []])
        elif tok[:2] == ["property", "list"] and len(tok) == 5 and elements:
            elements[-1][2].append(("list", tok[4], _TYPE_SIZES.get(tok[2], 1)))
        elif len(tok) == 3 and tok[0] == "property" and elements:
            elements[-1][2].append(("scalar", tok[2], _TYPE_SIZES.get(tok[1], 1)))
    for el_name, _, props in elements:
        if el_name == "vertex":
            lists = [p for kind, p, _ in props if kind == "list" and p in ("x", "y", "z")]
            if lists:
                msg = f"{name}: PLY vertex property {lists[0]!r} is a list, expected a number"
                raise FileFormatError(msg)
    binary = fmt.startswith("binary")
    remaining = size - end + (0 if binary else 1)  # the last ASCII row may lack its newline
    before = 0  # bytes (binary) or rows (ASCII) of the elements before
    for index, (el_name, count, props) in enumerate(elements):
        row = sum(s for _, _, s in props) if binary else 2 * len(props)
        needed = count * max(row, 1)
        if needed > remaining and size < 1 << 30:
            error = _short_data(name, raw_bytes(), binary, elements, index, before, row)
            if error is None:  # as many lines as rows, so parsing them allocates no more than the file
                return
            raise error
        check_declared(name, f"the PLY header's {count} {el_name} rows", needed, remaining)
        remaining -= needed
        before += needed if binary else count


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
        size = os.path.getsize(source)
        if size == 0:
            msg = f"{name}: file is empty"
            raise FileFormatError(msg)
        with open(source, "rb") as fh:
            head = fh.read(_HEADER_LIMIT)

        def raw_bytes() -> bytes:
            with open(source, "rb") as fh:
                return fh.read()
    else:
        raw = file.read()
        if not raw:
            msg = f"{name}: file is empty"
            raise FileFormatError(msg)
        source = io.BytesIO(raw)
        head, size = raw[:_HEADER_LIMIT], len(raw)

        def raw_bytes() -> bytes:
            return raw
    _check_sizes(name, head, size, raw_bytes)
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
    except FileFormatError:
        raise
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
    mesh = data.faces is not None and data.face_index is None and len(data.faces)
    if not text and not mesh:
        _write_binary_points(file, fields, n, byte_order)
        return
    vertex = np.empty(n, dtype=[(k, dt) for k, _, dt in fields])
    for k, v, _ in fields:
        vertex[k] = v
    elements = [plyfile.PlyElement.describe(vertex, "vertex")]
    if mesh:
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


def _write_binary_points(file: str | os.PathLike | IO[bytes], fields: list[tuple[str, np.ndarray, np.dtype]],
                         n: int, byte_order: str) -> None:
    """Binary PLY of one vertex element, the bytes plyfile writes, filled and written
    :data:`_ROWS_AT_ONCE` rows at a time: a million points with labels and levels are an 87 MB
    record array, whose fill cost three to four times the writing, and as much memory again."""
    import plyfile

    record = np.dtype([(k, dt.newbyteorder(byte_order)) for k, _, dt in fields])
    empty = plyfile.PlyElement.describe(np.empty(0, dtype=record), "vertex")
    header = plyfile.PlyData([empty], text=False, byte_order=byte_order).header
    header = header.replace("\nelement vertex 0\n", f"\nelement vertex {n}\n", 1) + "\n"
    rows = np.empty(min(n, _ROWS_AT_ONCE), dtype=record)
    opened = open(file, "wb") if isinstance(file, (str, os.PathLike)) else contextlib.nullcontext(file)  # noqa: SIM115
    with opened as fh:
        fh.write(header.encode("ascii"))
        for start in range(0, n, _ROWS_AT_ONCE):
            chunk = rows[:min(n - start, _ROWS_AT_ONCE)]
            for k, v, _ in fields:
                chunk[k] = v[start:start + len(chunk)]
            fh.write(chunk.data)


_readers = {".ply": read_ply}
_writers = {".ply": write_ply}
