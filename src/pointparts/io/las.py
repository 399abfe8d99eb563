"""LAS and LAZ LiDAR point clouds through laspy (the optional ``las`` extra).

Reading: scaled ``x y z`` become the points, 16-bit ``red green blue`` the colours (scaled
to 8 bits), extra dimensions ``nx ny nz`` the normals, and every other dimension an
attribute (extra-bytes dimensions always, standard ones unless they are zero everywhere).
Writing: the input's header (point format, scales, offsets, CRS) when the points came
from a LAS file, else LAS 1.4 point format 7 (with colours) or 6; every attribute that is
not a standard dimension of that format (``label``, ``level_<d>``, normals, ...) as an
extra-bytes dimension, which CloudCompare shows as a scalar field.
"""

from __future__ import annotations

import importlib.util
import io
import math
import os
from typing import IO, Any

import numpy as np

from ..errors import FileFormatError, MissingDependencyError
from ._data import PointCloudData, source_name
from ._guard import LAZ_MAX_RATIO, check_declared
from .ply import _read_bytes

__all__ = ["laspy_available", "read_las", "write_las"]

_HINT = "pip install pointparts[las]"
_SKIP = {"X", "Y", "Z", "x", "y", "z", "red", "green", "blue"}
_NORMALS = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_EXTRA_TYPES = {"u1", "i1", "u2", "i2", "u4", "i4", "u8", "i8", "f4", "f8"}


def laspy_available() -> bool:
    """Whether laspy (and so LAS/LAZ support) is installed.

    Examples
    --------
    >>> isinstance(laspy_available(), bool)
    True
    """
    return importlib.util.find_spec("laspy") is not None


def _laspy() -> Any:
    try:
        import laspy
    except ImportError:
        msg = f"LAS/LAZ files need laspy: {_HINT}"
        raise MissingDependencyError(msg) from None
    return laspy


def read_las(file: str | os.PathLike | IO[bytes]) -> PointCloudData:
    """Read a LAS or LAZ file.

    Parameters
    ----------
    file : str, PathLike or binary file
        ``.las`` or ``.laz`` (LAZ needs the lazrs backend, part of the ``las`` extra).

    Returns
    -------
    PointCloudData

    Raises
    ------
    MissingDependencyError
        If laspy (or, for LAZ, lazrs) is not installed.
    FileFormatError
        If laspy cannot parse the file.

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_las(buf, PointCloudData(np.eye(3), attributes={"label": np.array([0, 1, 1])}))
    >>> read_las(io.BytesIO(buf.getvalue())).attributes["label"].tolist()
    [0, 1, 1]
    """
    laspy = _laspy()
    name = source_name(file)
    raw = _read_bytes(file)
    if not raw:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    try:
        with laspy.open(io.BytesIO(raw)) as reader:
            header = reader.header
        count, size = int(header.point_count), int(header.point_format.size)
        what = f"the LAS header's {count} points of {size} bytes"
        present = max(len(raw) - int(header.offset_to_point_data), 0)
        if header.are_points_compressed:
            present *= LAZ_MAX_RATIO
        check_declared(name, what, count * size, present)
        las = laspy.read(io.BytesIO(raw))
    except laspy.errors.LaspyException as exc:
        if "LazBackend" in str(exc) or "lazrs" in str(exc):
            msg = f"{name}: LAZ files need the lazrs backend: {_HINT}"
            raise MissingDependencyError(msg) from None
        msg = f"{name}: not a valid LAS/LAZ file: {exc}"
        raise FileFormatError(msg) from None
    except FileFormatError:
        raise
    except Exception as exc:  # laspy and lazrs raise many types (struct.error, RuntimeError, ...)
        msg = f"{name}: not a valid LAS/LAZ file: {type(exc).__name__}: {exc}"
        raise FileFormatError(msg) from None
    points = np.column_stack([np.asarray(las.x, dtype=np.float64), np.asarray(las.y, dtype=np.float64),
                              np.asarray(las.z, dtype=np.float64)])
    dims = list(las.point_format.dimension_names)
    colors = None
    if all(c in dims for c in ("red", "green", "blue")):
        rgb = np.column_stack([np.asarray(las[c], dtype=np.uint16) for c in ("red", "green", "blue")])
        colors = (rgb >> 8 if rgb.max(initial=0) > 255 else rgb).astype(np.uint8)
    normals = None
    used = set(_SKIP)
    for trio in _NORMALS:
        if all(c in dims for c in trio):
            normals = np.column_stack([np.asarray(las[c], dtype=np.float64) for c in trio])
            used.update(trio)
            break
    # Standard dimensions that are zero everywhere carry nothing (LAS writes zeros for them
    # anyway); extra-bytes dimensions are always kept.
    extra = set(las.point_format.extra_dimension_names)
    attributes = {}
    for d in dims:
        if d in used:
            continue
        v = np.array(las[d])
        if d in extra or v.any():
            attributes[d] = v
    return PointCloudData(points=points, normals=normals, colors=colors, attributes=attributes, source=name,
                          las_header=las.header)


def _extra_type(values: np.ndarray) -> np.dtype:
    dt = np.asarray(values).dtype
    if dt == np.bool_:
        return np.dtype("u1")
    if dt.kind in "iuf" and dt.str[1:] in _EXTRA_TYPES:
        return np.dtype(dt.str[1:])
    msg = f"attribute of dtype {dt} cannot be stored in LAS"
    raise FileFormatError(msg)


def _scale(span: float) -> float:
    """Power-of-ten coordinate scale that keeps ``span`` within int32."""
    if not span > 0:
        return 1e-3
    return max(10.0 ** math.ceil(math.log10(span / 2.0e9)), 1e-9)


def _fits(points: np.ndarray, offsets: np.ndarray, scales: np.ndarray) -> bool:
    if not len(points):
        return True
    ints = np.round((points - offsets) / scales)
    return bool(np.all(np.abs(ints) < 2**31 - 1))


def write_las(file: str | os.PathLike | IO[bytes], data: PointCloudData, *,
              compress: bool | None = None, classification: str | None = None) -> None:
    """Write LAS (or LAZ) with attributes as standard or extra-bytes dimensions.

    A LAS input (``data.las_header``) keeps its version, point format, scales, offsets,
    CRS and other VLRs; colours are written only when its point format has them. Otherwise
    the file is LAS 1.4, point format 7 (with colours) or 6, coordinates stored as int32
    with a power-of-ten scale chosen from the extent (at least 1e-9), so they read back to
    within half that scale.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write; colours are stored as 16-bit (``c * 257``).
    compress : bool or None, default=None
        Write LAZ (compressed by laspy's lazrs backend); None decides by a ``.laz`` file name.
    classification : str or None, default=None
        An attribute (such as ``"label"``, values 0..255) to write as the standard
        ``classification`` dimension too; an input classification then moves to the
        extra dimension ``input_classification``.

    Raises
    ------
    MissingDependencyError
        If laspy (or lazrs for LAZ) is missing.

    Examples
    --------
    >>> buf = io.BytesIO()
    >>> write_las(buf, PointCloudData(np.eye(3)))
    >>> read_las(io.BytesIO(buf.getvalue())).points.round(6).tolist()[0]
    [1.0, 0.0, 0.0]
    """
    laspy = _laspy()
    name = source_name(file)
    if compress is None:
        compress = name.lower().endswith(".laz")
    pts = data.points
    source = data.las_header
    if source is not None:
        fmt = source.point_format.id
        header = laspy.LasHeader(point_format=fmt, version=source.version)
        header.offsets, header.scales = source.offsets, source.scales
        header.global_encoding = source.global_encoding  # the WKT bit of the CRS among them
        header.system_identifier = source.system_identifier
        # Every VLR but the extra-bytes description, which laspy writes anew for our dimensions.
        header.vlrs.extend(v for v in source.vlrs if not (v.user_id == "LASF_Spec" and v.record_id == 4))
        header.evlrs = list(source.evlrs or [])
        if not _fits(pts, header.offsets, header.scales):
            msg = f"{name}: the points do not fit the input's LAS scale and offset"
            raise FileFormatError(msg)
    else:
        fmt = 7 if data.colors is not None else 6
        header = laspy.LasHeader(point_format=fmt, version="1.4")
        if len(pts):
            low, high = pts.min(axis=0), pts.max(axis=0)
            offset = np.floor((low + high) / 2.0)
            span = float(np.max(np.abs(np.concatenate([high - offset, low - offset]))))
        else:
            offset, span = np.zeros(3), 1.0
        header.offsets = offset
        header.scales = np.full(3, _scale(span))
    point_format = laspy.PointFormat(fmt)
    standard = set(point_format.dimension_names)
    extras: dict[str, np.ndarray] = {}
    if data.normals is not None:
        for i, c in enumerate(("nx", "ny", "nz")):
            extras[c] = data.normals[:, i]
    std_values: dict[str, np.ndarray] = {}
    attributes = dict(data.attributes)
    if classification is not None:
        values = np.asarray(attributes[classification])
        if values.size and (values.min() < 0 or values.max() > 255):
            msg = f"{name}: {classification!r} holds values outside 0..255, which classification cannot"
            raise FileFormatError(msg)
        if "classification" in attributes and classification != "classification":
            attributes["input_classification"] = attributes.pop("classification")
        std_values["classification"] = values.astype(np.uint8)
    for key, v in attributes.items():
        if key in std_values:
            continue
        if key in standard and key not in _SKIP:
            v = np.asarray(v)
            dim = point_format.dimension_by_name(key)
            if v.size and (v.min() < dim.min or v.max() > dim.max):
                msg = (f"{name}: {key!r} holds values from {v.min():g} to {v.max():g}, outside the "
                       f"{dim.min:g}..{dim.max:g} of the LAS dimension of that name (rename it)")
                raise FileFormatError(msg)
            std_values[key] = v
        else:
            extras[key] = np.asarray(v)
    header.add_extra_dims([laspy.ExtraBytesParams(name=k, type=_extra_type(v)) for k, v in extras.items()])
    las = laspy.LasData(header)
    las.x, las.y, las.z = pts[:, 0], pts[:, 1], pts[:, 2]
    if data.colors is not None and "red" in standard:
        rgb = data.colors.astype(np.uint16) * 257
        las.red, las.green, las.blue = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    for key, v in std_values.items():
        las[key] = v
    for key, v in extras.items():
        las[key] = v.astype(_extra_type(v))
    try:
        if isinstance(file, (str, os.PathLike)):
            with open(file, "wb") as fh:
                las.write(fh, do_compress=compress)
        else:
            las.write(file, do_compress=compress)
    except laspy.errors.LaspyException as exc:
        if compress:
            msg = f"{name}: writing LAZ failed ({exc}); LAZ needs the lazrs backend: {_HINT}"
            raise MissingDependencyError(msg) from None
        raise


_readers = {".las": read_las, ".laz": read_las}
_writers = {".las": write_las, ".laz": write_las}
_write_options = {".las": {"compress": False}, ".laz": {"compress": True}}
