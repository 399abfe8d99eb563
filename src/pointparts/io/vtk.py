"""VTK polygonal data, XML ``.vtp`` and legacy ``.vtk``, through VTK's own writers (the ``vtk`` extra).

ParaView and PyVista show every point-data array of these files (VTK's PLY reader keeps
only colours and normals, so a PLY's labels never reach them); CloudCompare reads the
legacy ``.vtk`` file. The points are written as vertex cells (so that they are drawn), a
mesh whose points are its vertices as triangles; ``label``, ``level_<d>`` and every other
attribute become point-data arrays, the normals ``Normals`` and the colours ``RGB``.
"""

from __future__ import annotations

import importlib.util
import os
from typing import IO, Any

import numpy as np

from ..errors import FileFormatError, MissingDependencyError
from ._data import PointCloudData, source_name

__all__ = ["vtk_available", "write_vtk"]

_HINT = 'pip install "pointparts[vtk]"'


def vtk_available() -> bool:
    """Whether VTK (and so ``.vtp``/``.vtk`` output) is installed.

    Examples
    --------
    >>> isinstance(vtk_available(), bool)
    True
    """
    return importlib.util.find_spec("vtkmodules") is not None


def _cells(ids: np.ndarray) -> Any:
    """A vtkCellArray of equal-sized cells from an (m, k) index array."""
    from vtkmodules.util.numpy_support import numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonDataModel import vtkCellArray

    m, k = ids.shape
    offsets = np.arange(0, (m + 1) * k, k, dtype=np.int64)
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True),
                  numpy_to_vtkIdTypeArray(np.ascontiguousarray(ids, dtype=np.int64).ravel(), deep=True))
    return cells


def _array(name: str, values: np.ndarray) -> Any:
    from vtkmodules.util.numpy_support import numpy_to_vtk

    values = np.asarray(values)
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    if values.dtype.kind not in "iuf":
        msg = f"attribute {name!r} of dtype {values.dtype} cannot be stored in VTK"
        raise FileFormatError(msg)
    arr = numpy_to_vtk(np.ascontiguousarray(values), deep=True)
    arr.SetName(name)
    return arr


def write_vtk(file: str | os.PathLike | IO[bytes], data: PointCloudData, *, legacy: bool = False) -> None:
    """Write points (or a mesh) and their attributes as VTK polygonal data.

    Parameters
    ----------
    file : str, PathLike or binary file
        Destination.
    data : PointCloudData
        What to write; ``faces`` are written when the points are the mesh vertices.
    legacy : bool, default=False
        The legacy ``.vtk`` format (ASCII) instead of XML ``.vtp`` (binary, zlib-compressed).

    Raises
    ------
    MissingDependencyError
        If VTK is not installed.

    Examples
    --------
    >>> import io, pytest
    >>> _ = pytest.importorskip("vtkmodules")
    >>> buf = io.BytesIO()
    >>> write_vtk(buf, PointCloudData(np.eye(3), attributes={"label": np.array([0, 1, 1])}))
    >>> buf.getvalue()[:21]
    b'<?xml version="1.0"?>'
    """
    if not vtk_available():
        msg = f"{source_name(file)}: VTK output needs VTK: {_HINT}"
        raise MissingDependencyError(msg)
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkIOLegacy import vtkPolyDataWriter
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    n = data.n_points
    poly = vtkPolyData()
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(data.points, dtype=np.float64), deep=True))
    poly.SetPoints(points)
    if data.faces is not None and data.face_index is None and len(data.faces):
        poly.SetPolys(_cells(np.asarray(data.faces)))
    else:
        poly.SetVerts(_cells(np.arange(n).reshape(-1, 1)))
    point_data = poly.GetPointData()
    if data.normals is not None:
        point_data.SetNormals(_array("Normals", np.asarray(data.normals, dtype=np.float32)))
    if data.colors is not None:
        point_data.AddArray(_array("RGB", np.asarray(data.colors, dtype=np.uint8)))
    for key, values in data.attributes.items():
        point_data.AddArray(_array(key, values))
    if "label" in data.attributes:
        point_data.SetActiveScalars("label")  # what ParaView colours by when the file opens
    writer = vtkPolyDataWriter() if legacy else vtkXMLPolyDataWriter()
    writer.SetInputData(poly)
    writer.WriteToOutputStringOn()
    if legacy:
        writer.SetFileTypeToASCII()  # VTK hands a legacy binary string to Python cut at its first NUL
    else:
        writer.SetDataModeToBinary()  # base64 inside the XML, zlib-compressed
        writer.SetCompressorTypeToZLib()
    if writer.Write() != 1:
        msg = f"{source_name(file)}: VTK could not write the data"
        raise FileFormatError(msg)
    body = (writer.GetOutputStdString() if legacy else writer.GetOutputString()).encode("ascii")
    if isinstance(file, (str, os.PathLike)):
        with open(file, "wb") as fh:
            fh.write(body)
    else:
        file.write(body)


_readers: dict[str, Any] = {}
_writers = {".vtp": write_vtk, ".vtk": write_vtk}
_write_options = {".vtk": {"legacy": True}}
