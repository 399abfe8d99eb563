"""Delimited text point clouds: ``.xyz``, ``.pts``, ``.txt``, ``.csv``.

One point per line, columns separated by whitespace or commas. Without a header the
columns are ``x y z`` (3), ``x y z nx ny nz`` (6) and further columns become attributes
``field_<i>`` (``.pts`` files with 4 or 7 columns follow the Leica layout ``x y z
intensity [r g b]``). A header line of column names (plain, or after ``#`` or ``//``) names
the columns (a comment line counts as the header only if it names ``x``, ``y`` and ``z``
and has as many names as the data has columns); other lines starting with ``#`` or ``//``
are comments. A first line
holding a single integer is a point count (``.pts``) and must match the data.
"""

from __future__ import annotations

import os
import re
from typing import IO

import numpy as np

from ..errors import FileFormatError
from ._data import PointCloudData, source_name
from .ply import _read_bytes

__all__ = ["read_text", "write_text"]

_NORMALS = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_COLORS = (("red", "green", "blue"), ("r", "g", "b"))
_SPLIT_WS = re.compile(r"\s+")


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _decode(name: str, raw: bytes) -> str:
    nul = raw.find(b"\x00")
    if nul >= 0:
        msg = f"{name}: not a text point file: binary data (NUL byte at byte offset {nul})"
        raise FileFormatError(msg)
    try:
        return raw.decode("utf-8-sig")  # a byte order mark (as spreadsheets write) is not data
    except UnicodeDecodeError as exc:
        msg = f"{name}: not a text point file: byte offset {exc.start} is not UTF-8 text"
        raise FileFormatError(msg) from None


def read_text(file: str | os.PathLike | IO[bytes], *, pts: bool | None = None) -> PointCloudData:
    """Read a delimited text point cloud.

    Parameters
    ----------
    file : str, PathLike or binary file
        Text file, whitespace or comma separated.
    pts : bool or None, default=None
        Use the Leica ``.pts`` column layout for 4 or 7 unnamed columns; None decides by
        the file extension.

    Returns
    -------
    PointCloudData

    Raises
    ------
    FileFormatError
        On binary data, a ragged column count, a non-numeric value or a point count line
        that does not match the data; the message gives the line number.

    Examples
    --------
    >>> import io
    >>> d = read_text(io.BytesIO(b"# two points\\n0 0 0 0 0 1\\n1 0 0 0 0 1\\n"))
    >>> d.points.shape, d.normals[:, 2].tolist()
    ((2, 3), [1.0, 1.0])
    """
    name = source_name(file)
    raw = _read_bytes(file)
    if not raw.strip():
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    if pts is None:
        pts = name.lower().endswith(".pts")
    text = _decode(name, raw)
    lines = text.splitlines()
    header: list[str] | None = None
    comment_header: list[str] | None = None
    count: int | None = None
    count_line = 0
    delim: str | None = None
    data_lines: list[str] = []
    line_nos: list[int] = []
    for no, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#") or s.startswith("//"):
            if not data_lines and header is None:
                body = s.lstrip("#/").strip()
                toks = [t for t in re.split(r"[\s,;]+", body) if t]
                names = {t.lower() for t in toks}
                # A comment is taken for a header only if it names the x, y, z columns.
                comment_header = toks if {"x", "y", "z"} <= names else None
            continue
        if not data_lines:
            delim = "," if "," in s else (";" if ";" in s else None)
            tokens = _tokens(s, delim)
            if count is None and not data_lines and len(tokens) == 1 and re.fullmatch(r"\d+", tokens[0]):
                count, count_line = int(tokens[0]), no
                continue
            if header is None and not all(_is_number(t) for t in tokens):
                header = [t.strip().strip('"').lower() for t in tokens]
                continue
            if comment_header is not None and len(comment_header) == len(tokens):
                header = [t.strip().strip('"').lower() for t in comment_header]
        first = no - 1
        break
    else:
        msg = f"{name}: no data lines (only comments or a header)"
        raise FileFormatError(msg)
    table = _fast_table(lines[first:], delim, len(header) if header is not None else None, count)
    if table is not None:
        return _columns(name, table, header, pts, None)
    # Slow path, only for files that fail: find the line to blame.
    for no, line in enumerate(lines[first:], start=first + 1):
        s = line.strip()
        if s and not (s.startswith("#") or s.startswith("//")):
            data_lines.append(s)
            line_nos.append(no)
    ncols = np.fromiter((len(_tokens(s, delim)) for s in data_lines), dtype=np.int64, count=len(data_lines))
    expected = len(header) if header is not None else int(ncols[0])
    bad = np.flatnonzero(ncols != expected)
    if bad.size:
        i = int(bad[0])
        where = "in the header" if header is not None else f"on line {line_nos[0]}"
        msg = f"{name}: line {line_nos[i]} has {int(ncols[i])} columns, expected {expected} (as {where})"
        raise FileFormatError(msg)
    if expected < 3:
        msg = f"{name}: line {line_nos[0]} has {expected} columns, expected at least 3 (x y z)"
        raise FileFormatError(msg)
    if count is not None and count != len(data_lines):
        msg = f"{name}: line {count_line} declares {count} points but {len(data_lines)} data lines follow"
        raise FileFormatError(msg)
    try:
        table = np.loadtxt(data_lines, delimiter=delim, ndmin=2, dtype=np.float64, comments=None)
    except ValueError:
        for no, s in zip(line_nos, data_lines, strict=True):
            for t in _tokens(s, delim):
                if not _is_number(t):
                    msg = f"{name}: line {no}: {t!r} is not a number"
                    raise FileFormatError(msg) from None
        raise
    return _columns(name, table, header, pts, line_nos)


def _fast_table(lines: list[str], delim: str | None, n_header: int | None,
                count: int | None) -> np.ndarray | None:
    """numpy's C parser on the data lines; None when anything is off (the slow path explains)."""
    try:
        table = np.loadtxt(lines, delimiter=delim, ndmin=2, dtype=np.float64, comments=("#", "//"))
    except ValueError:
        return None
    if table.shape[1] < 3 or (n_header is not None and table.shape[1] != n_header):
        return None
    if (count is not None and count != len(table)) or not np.isfinite(table[:, :3]).all():
        return None
    return table


def _tokens(line: str, delim: str | None) -> list[str]:
    if delim is None:
        return _SPLIT_WS.split(line.strip())
    return [t.strip() for t in line.split(delim)]


def _columns(name: str, table: np.ndarray, header: list[str] | None, pts: bool,
             line_nos: list[int] | None) -> PointCloudData:
    ncol = table.shape[1]
    if header is None:
        if pts and ncol in (4, 7):
            header = ["x", "y", "z", "intensity"] + (["red", "green", "blue"] if ncol == 7 else [])
        else:
            header = ["x", "y", "z"] + (["nx", "ny", "nz"] if ncol >= 6 else [])
            header += [f"field_{i}" for i in range(len(header), ncol)]
    col = {h: i for i, h in enumerate(header)}
    if len(col) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        msg = f"{name}: header names column {dup!r} twice"
        raise FileFormatError(msg)
    missing = [c for c in "xyz" if c not in col]
    if missing:
        msg = f"{name}: header has no {', '.join(missing)} column (found: {', '.join(header)})"
        raise FileFormatError(msg)
    points = table[:, [col["x"], col["y"], col["z"]]]
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        where = f"line {line_nos[i]}: " if line_nos is not None else ""
        msg = f"{name}: {where}point {i} has a NaN or infinite coordinate"
        raise FileFormatError(msg)
    used = {"x", "y", "z"}
    normals = None
    for trio in _NORMALS:
        if all(c in col for c in trio):
            normals = table[:, [col[c] for c in trio]]
            used.update(trio)
            break
    colors = None
    for trio in _COLORS:
        if all(c in col for c in trio):
            rgb = table[:, [col[c] for c in trio]]
            if np.all((rgb >= 0) & (rgb <= 255) & (rgb == np.round(rgb))):
                colors = rgb.astype(np.uint8)
                used.update(trio)
            break
    attributes = {}
    for h in header:
        if h in used:
            continue
        v = table[:, col[h]]
        integral = np.all(np.isfinite(v)) and np.all(v == np.round(v)) and np.all(np.abs(v) < 2**53)
        attributes[h] = v.astype(np.int64) if integral else v.copy()
    return PointCloudData(points=np.ascontiguousarray(points), normals=normals, colors=colors,
                          attributes=attributes, source=name)


_STYLES = ("csv", "txt", "xyz", "pts")


def _text_columns(data: PointCloudData) -> tuple[list[str], list[np.ndarray]]:
    names = ["x", "y", "z"]
    cols: list[np.ndarray] = [data.points[:, i] for i in range(3)]
    if data.normals is not None:
        names += ["nx", "ny", "nz"]
        cols += [data.normals[:, i] for i in range(3)]
    if data.colors is not None:
        names += ["red", "green", "blue"]
        cols += [data.colors[:, i] for i in range(3)]
    for key, v in data.attributes.items():
        names.append(key)
        cols.append(np.asarray(v))
    return names, cols


def _pts_columns(data: PointCloudData) -> tuple[list[str], list[np.ndarray]]:
    """Leica's ``x y z intensity [r g b]``: the label as intensity, the colours if any."""
    n = data.n_points
    intensity = next((np.asarray(data.attributes[k]) for k in ("label", "intensity") if k in data.attributes),
                     np.zeros(n, dtype=np.int64))
    names = ["x", "y", "z", "intensity"]
    cols = [data.points[:, 0], data.points[:, 1], data.points[:, 2], intensity]
    if data.colors is not None:
        names += ["red", "green", "blue"]
        cols += [data.colors[:, i] for i in range(3)]
    return names, cols


def write_text(file: str | os.PathLike | IO[bytes], data: PointCloudData, *, style: str = "txt") -> None:
    """Write a text point cloud in the layout the readers of its extension expect.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write; floats are written with 17 significant digits, so they read back
        exactly.
    style : {'txt', 'csv', 'xyz', 'pts'}, default='txt'
        ``csv``: comma separated, a first row of column names (RFC 4180, as spreadsheets and
        pandas read it). ``txt``: space separated, a plain first line of names (our reader
        and CloudCompare's ASCII import take it as the header). ``xyz``: space separated,
        no header, the columns in the order ``x y z [nx ny nz] [red green blue]`` then the
        attributes (Open3D's ``.xyz`` reader refuses any header line). ``pts``: Leica's
        layout, a first line with the point count, then ``x y z intensity [r g b]`` with the
        ``label`` attribute as the intensity (Open3D's reader takes 4, 6 or 7 columns only).
        :func:`pointparts.io.write_points` picks the style from the extension.

    Examples
    --------
    >>> import io
    >>> d = PointCloudData(np.array([[0.5, 1, 2]]), attributes={"label": np.array([3])})
    >>> buf = io.BytesIO()
    >>> write_text(buf, d, style="csv")
    >>> buf.getvalue().decode()
    'x,y,z,label\\n0.5,1,2,3\\n'
    >>> buf = io.BytesIO()
    >>> write_text(buf, d, style="pts")
    >>> buf.getvalue().decode()
    '1\\n0.5 1 2 3\\n'
    """
    if style not in _STYLES:
        msg = f"style must be one of {', '.join(_STYLES)}, got {style!r}"
        raise FileFormatError(msg)
    names, cols = _pts_columns(data) if style == "pts" else _text_columns(data)
    delimiter = "," if style == "csv" else " "
    head = {"csv": delimiter.join(names), "txt": delimiter.join(names), "xyz": "",
            "pts": str(data.n_points)}[style]
    formats = ["%d" if np.asarray(c).dtype.kind in "iub" else "%.17g" for c in cols]
    table = np.column_stack([np.asarray(c, dtype=np.float64) for c in cols])
    options = dict(fmt=formats, delimiter=delimiter, header=head, comments="", encoding="utf-8")
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            np.savetxt(fh, table, **options)
    else:
        np.savetxt(file, table, **options)


_readers = {".xyz": read_text, ".pts": read_text, ".txt": read_text, ".csv": read_text}
_writers = {".xyz": write_text, ".pts": write_text, ".txt": write_text, ".csv": write_text}
_write_options = {".xyz": {"style": "xyz"}, ".pts": {"style": "pts"}, ".txt": {"style": "txt"},
                  ".csv": {"style": "csv"}}
