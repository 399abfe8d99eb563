"""PCL's PCD format: ``DATA ascii``, ``binary`` and ``binary_compressed`` (LZF).

``x y z`` become the points, ``normal_x normal_y normal_z`` the normals, a packed ``rgb``
or ``rgba`` field the colours; every other field is an attribute (a field with COUNT k > 1
becomes ``<name>_0`` ... ``<name>_<k-1>``; padding fields ``_`` are skipped). The writer
uses PCL's own conventions (F4 coordinates and normals, packed F4 ``rgb``, U4 ``label``),
so PCL, Open3D and CloudCompare read the files.
"""

from __future__ import annotations

import os
import struct
from typing import IO

import numpy as np

from ..errors import FileFormatError
from . import _lzf
from ._data import PointCloudData, source_name
from ._guard import LZF_MAX_RATIO
from .ply import _read_bytes

__all__ = ["read_pcd", "write_pcd"]

_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_NORMALS = ("normal_x", "normal_y", "normal_z")
_ENCODINGS = ("ascii", "binary", "binary_compressed")


def _parse_header(name: str, raw: bytes) -> tuple[dict[str, list[str]], int, int]:
    """Header fields, the byte offset of the data and the line number after the header."""
    header: dict[str, list[str]] = {}
    pos = 0
    line_no = 0
    while True:
        nl = raw.find(b"\n", pos)
        if nl < 0:
            msg = f"{name}: PCD header ends without a DATA line (line {line_no + 1})"
            raise FileFormatError(msg)
        line_no += 1
        try:
            line = raw[pos:nl].decode("ascii").strip()
        except UnicodeDecodeError:
            msg = f"{name}: not a PCD file: header line {line_no} (byte offset {pos}) is not ASCII text"
            raise FileFormatError(msg) from None
        pos = nl + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        key = key.upper()
        if key not in _KEYS:
            msg = f"{name}: not a PCD file: unknown header entry {key!r} on line {line_no}"
            raise FileFormatError(msg)
        header[key] = values
        if key == "DATA":
            return header, pos, line_no + 1


def read_pcd(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read a PCD point cloud.

    Parameters
    ----------
    file : str, PathLike or binary file
        PCD file, ``DATA ascii``, ``binary`` or ``binary_compressed``.

    Returns
    -------
    PointCloudData

    Raises
    ------
    FileFormatError
        If the header is inconsistent (field lists of different lengths, POINTS not
        WIDTH x HEIGHT) or the data does not hold the POINTS it declares (the message gives
        the byte offset or line).

    Examples
    --------
    >>> import io
    >>> head = (b"FIELDS x y z\\nSIZE 4 4 4\\nTYPE F F F\\nCOUNT 1 1 1\\n"
    ...         b"WIDTH 2\\nHEIGHT 1\\nPOINTS 2\\nDATA ascii\\n")
    >>> read_pcd(io.BytesIO(head + b"0 0 0\\n1 2 3\\n")).points[1].tolist()
    [1.0, 2.0, 3.0]
    """
    name = source_name(file)
    raw = _read_bytes(file)
    if not raw:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    header, start, first_line = _parse_header(name, raw)
    fields = header.get("FIELDS")
    if not fields:
        msg = f"{name}: PCD header has no FIELDS line"
        raise FileFormatError(msg)
    nf = len(fields)
    sizes = header.get("SIZE")
    types = header.get("TYPE")
    counts = header.get("COUNT", ["1"] * nf)
    for key, vals in (("SIZE", sizes), ("TYPE", types), ("COUNT", counts)):
        if vals is None or len(vals) != nf:
            msg = f"{name}: PCD header {key} has {0 if vals is None else len(vals)} entries for {nf} FIELDS"
            raise FileFormatError(msg)
    try:
        sizes_i = [int(v) for v in sizes]
        counts_i = [int(v) for v in counts]
        width = int(header.get("WIDTH", ["-1"])[0])
        height = int(header.get("HEIGHT", ["1"])[0])
        n = int(header.get("POINTS", [str(width * height)])[0])
    except ValueError as exc:
        msg = f"{name}: PCD header has a non-integer SIZE, COUNT, WIDTH, HEIGHT or POINTS: {exc}"
        raise FileFormatError(msg) from None
    for key, value in (("POINTS", n), ("WIDTH", width if "WIDTH" in header else 0), ("HEIGHT", height)):
        if value < 0:
            msg = f"{name}: PCD header has a negative {key} {value}"
            raise FileFormatError(msg)
    if width >= 0 and width * height != n:
        msg = (f"{name}: PCD header says POINTS {n} but WIDTH x HEIGHT is "
               f"{width} x {height} = {width * height}")
        raise FileFormatError(msg)
    dtypes = []
    for f, s, t, c in zip(fields, sizes_i, types, counts_i, strict=True):
        kind = {"F": "f", "I": "i", "U": "u"}.get(t.upper())
        if kind is None or s not in (1, 2, 4, 8) or (kind == "f" and s not in (4, 8)) or c < 1:
            msg = f"{name}: PCD field {f!r} has unsupported TYPE {t} SIZE {s} COUNT {c}"
            raise FileFormatError(msg)
        dtypes.append((f, np.dtype(f"<{kind}{s}"), c))
    encoding = header["DATA"][0].lower() if header["DATA"] else ""
    if encoding not in _ENCODINGS:
        msg = f"{name}: PCD DATA must be ascii, binary or binary_compressed, got {encoding!r}"
        raise FileFormatError(msg)
    columns = _read_columns(name, raw, start, first_line, encoding, dtypes, n)
    data = _to_data(name, columns, n)
    data.viewpoint = _viewpoint(name, header.get("VIEWPOINT"))
    return data


def _viewpoint(name: str, values: list[str] | None) -> np.ndarray | None:
    """The sensor position of a ``VIEWPOINT tx ty tz qw qx qy qz`` line, or None without one."""
    if values is None:
        return None
    try:
        pose = np.array([float(v) for v in values])
    except ValueError:
        pose = np.zeros(0)
    if pose.shape != (7,) or not np.isfinite(pose).all():
        msg = f"{name}: PCD VIEWPOINT must be 7 numbers (tx ty tz qw qx qy qz), got {' '.join(values)!r}"
        raise FileFormatError(msg)
    return pose[:3]


def _read_columns(name: str, raw: bytes, start: int, first_line: int, encoding: str,
                  dtypes: list[tuple[str, np.dtype, int]], n: int) -> list[tuple[str, np.ndarray]]:
    """(field name, (n, count) array) per field."""
    point_size = sum(dt.itemsize * c for _, dt, c in dtypes)
    if encoding == "ascii":  # rows come from the data, so the count cannot make it allocate more
        width = sum(c for _, _, c in dtypes)
        text = raw[start:].decode("ascii", errors="replace").split("\n")
        rows = [s for s in (t.strip() for t in text) if s and not s.startswith("#")]
        if len(rows) != n:
            more = "more" if len(rows) > n else "only"
            msg = (f"{name}: PCD header says POINTS {n} but {more} {len(rows)} data lines follow "
                   f"(from line {first_line})")
            raise FileFormatError(msg)
        try:
            table = np.loadtxt(rows, dtype=np.float64, ndmin=2, comments=None) if n else np.zeros((0, width))
        except ValueError as exc:
            ragged = next((i for i, r in enumerate(rows) if len(r.split()) != width), None)
            if ragged is not None:
                msg = (f"{name}: PCD data row {ragged + 1} has {len(rows[ragged].split())} values, "
                       f"the header declares {width}")
            else:
                msg = f"{name}: malformed PCD ascii data: {str(exc).splitlines()[0]}"
            raise FileFormatError(msg) from None
        if table.shape[1] != width:
            msg = f"{name}: PCD data lines have {table.shape[1]} values, the header declares {width}"
            raise FileFormatError(msg)
        out, col = [], 0
        for f, dt, c in dtypes:
            block = table[:, col:col + c]
            out.append((f, block.astype(dt)))
            col += c
        return out
    if encoding == "binary":
        need = n * point_size
        have = len(raw) - start
        if have < need:
            msg = (f"{name}: PCD header says POINTS {n} ({need} bytes of binary data from byte {start}) "
                   f"but the file ends at byte {len(raw)}, after {have // max(point_size, 1)} points")
            raise FileFormatError(msg)
        rec = np.dtype([(f"f{i}", dt, (c,)) for i, (_, dt, c) in enumerate(dtypes)])
        table = np.frombuffer(raw, dtype=rec, count=n, offset=start)
        return [(f, table[f"f{i}"].reshape(n, c).copy()) for i, (f, _, c) in enumerate(dtypes)]
    if len(raw) - start < 8:
        msg = f"{name}: binary_compressed PCD ends at byte {len(raw)}, before its 8-byte size header"
        raise FileFormatError(msg)
    csize, usize = struct.unpack_from("<II", raw, start)
    if usize != n * point_size:
        msg = (f"{name}: PCD header says POINTS {n} ({n * point_size} bytes) but the compressed block "
               f"at byte {start} holds {usize} bytes")
        raise FileFormatError(msg)
    if usize > LZF_MAX_RATIO * csize + 64:
        msg = (f"{name}: corrupt binary_compressed PCD: its {csize} compressed bytes cannot hold the "
               f"{usize} bytes it declares (LZF expands at most {LZF_MAX_RATIO} times)")
        raise FileFormatError(msg)
    if len(raw) - start - 8 < csize:
        msg = (f"{name}: binary_compressed PCD block declares {csize} bytes from byte {start + 8} "
               f"but the file ends at byte {len(raw)}")
        raise FileFormatError(msg)
    try:
        plain = _lzf.decompress(raw[start + 8:start + 8 + csize], usize)
    except ValueError as exc:
        msg = f"{name}: corrupt LZF data in binary_compressed PCD (block at byte {start + 8}): {exc}"
        raise FileFormatError(msg) from None
    out, off = [], 0
    for f, dt, c in dtypes:
        nbytes = n * dt.itemsize * c
        out.append((f, np.frombuffer(plain, dtype=dt, count=n * c, offset=off).reshape(n, c).copy()))
        off += nbytes
    return out


def _to_data(name: str, columns: list[tuple[str, np.ndarray]], n: int) -> PointCloudData:
    cols = dict(columns)
    missing = [c for c in "xyz" if c not in cols]
    if missing:
        msg = f"{name}: PCD has no {', '.join(missing)} field (fields: {', '.join(cols)})"
        raise FileFormatError(msg)
    points = np.column_stack([cols[c][:, 0].astype(np.float64) for c in "xyz"])
    used = {"x", "y", "z", "_"}
    normals = None
    if all(c in cols for c in _NORMALS):
        normals = np.column_stack([cols[c][:, 0].astype(np.float64) for c in _NORMALS])
        used.update(_NORMALS)
    colors = None
    for key in ("rgb", "rgba"):
        if key in cols and cols[key].dtype.itemsize == 4:
            packed = np.ascontiguousarray(cols[key][:, 0]).view(np.uint32)
            rgb = [(packed >> 16) & 255, (packed >> 8) & 255, packed & 255]
            colors = np.column_stack(rgb).astype(np.uint8)
            used.add(key)
            break
    attributes = {}
    for f, block in columns:
        if f in used:
            continue
        if block.shape[1] == 1:
            attributes[f] = block[:, 0].copy()
        else:
            for i in range(block.shape[1]):
                attributes[f"{f}_{i}"] = block[:, i].copy()
    return PointCloudData(points=points, normals=normals, colors=colors, attributes=attributes, source=name)


def _pcd_type(name: str, values: np.ndarray) -> tuple[str, int, np.dtype]:
    dt = np.asarray(values).dtype
    if name == "label" and dt.kind in "iu":
        return "U", 4, np.dtype("<u4")
    if dt == np.bool_:
        return "U", 1, np.dtype("u1")
    if dt.kind in "iuf":
        return {"i": "I", "u": "U", "f": "F"}[dt.kind], dt.itemsize, dt.newbyteorder("<")
    msg = f"attribute {name!r} of dtype {dt} cannot be stored in PCD"
    raise FileFormatError(msg)


def write_pcd(file: str | os.PathLike | IO[bytes], data: PointCloudData, *, encoding: str = "binary") -> None:
    """Write a PCD file (PCL 0.7 header).

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write. Coordinates and normals are stored as float32 (PCL's types); integer
        ``label`` as U4.
    encoding : {'binary', 'ascii', 'binary_compressed'}, default='binary'
        Data section encoding.

    Examples
    --------
    >>> import io
    >>> buf = io.BytesIO()
    >>> d = PointCloudData(np.ones((2, 3)), attributes={"label": np.array([0, 5])})
    >>> write_pcd(buf, d, encoding="ascii")
    >>> read_pcd(io.BytesIO(buf.getvalue())).attributes["label"].tolist()
    [0, 5]
    """
    if encoding not in _ENCODINGS:
        msg = f"encoding must be one of {', '.join(_ENCODINGS)}, got {encoding!r}"
        raise FileFormatError(msg)
    n = data.n_points
    fields: list[tuple[str, str, int, np.ndarray]] = []
    for i, c in enumerate("xyz"):
        fields.append((c, "F", 4, data.points[:, i].astype("<f4")))
    if data.normals is not None:
        for i, c in enumerate(_NORMALS):
            fields.append((c, "F", 4, data.normals[:, i].astype("<f4")))
    if data.colors is not None:
        rgb = data.colors.astype(np.uint32)
        packed = (rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]
        fields.append(("rgb", "F", 4, packed.astype("<u4").view("<f4")))
    for key, v in data.attributes.items():
        t, s, dt = _pcd_type(key, v)
        fields.append((key, t, s, np.asarray(v).astype(dt)))
    view = "0 0 0" if data.viewpoint is None else " ".join(repr(float(v)) for v in data.viewpoint)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(f[0] for f in fields)}\nSIZE {' '.join(str(f[2]) for f in fields)}\n"
        f"TYPE {' '.join(f[1] for f in fields)}\nCOUNT {' '.join('1' for _ in fields)}\n"
        f"WIDTH {n}\nHEIGHT 1\nVIEWPOINT {view} 1 0 0 0\nPOINTS {n}\nDATA {encoding}\n"
    ).encode()
    if encoding == "ascii":
        fmts = [("%.9g" if size == 4 else "%.17g") if t == "F" else "%d" for _, t, size, _ in fields]
        lines = []
        cols = [v.astype(np.float64) if t == "F" else v.astype(np.int64) for _, t, _, v in fields]
        for row in zip(*cols, strict=True):
            lines.append(" ".join(f % x for f, x in zip(fmts, row, strict=True)))
        body = ("\n".join(lines) + ("\n" if lines else "")).encode()
    elif encoding == "binary":
        rec = np.empty(n, dtype=[(f"f{i}", f[3].dtype) for i, f in enumerate(fields)])
        for i, f in enumerate(fields):
            rec[f"f{i}"] = f[3]
        body = rec.tobytes()
    else:
        plain = b"".join(np.ascontiguousarray(f[3]).tobytes() for f in fields)
        packed = _lzf.compress(plain)
        body = struct.pack("<II", len(packed), len(plain)) + packed
    out = header + body
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            fh.write(out)
    else:
        file.write(out)


_readers = {".pcd": read_pcd}
_writers = {".pcd": write_pcd}
