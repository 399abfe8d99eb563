"""The in-memory point cloud that every reader returns and every writer takes."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np

__all__ = ["PointCloudData", "source_name"]


@dataclass(eq=False)
class PointCloudData:
    """Points with their optional normals, colours, other properties and mesh faces.

    Attributes
    ----------
    points : (n, 3) float64
        Coordinates.
    normals : (n, 3) float64 or None
        Normals as stored in the file (not renormalised), or None.
    colors : (n, 3) uint8 or None
        RGB colours, or None.
    attributes : dict of str to (n,) ndarray
        Every other per-point property, in file order, with its stored dtype.
    faces : (f, 3) int64 or None
        Triangles of a mesh input (indices into the mesh vertices), or None.
    face_index : (n,) int64 or None
        For points sampled on a mesh, the face each point lies on; None otherwise (in
        particular when the mesh vertices themselves are the points).
    vertices : (v, 3) float64 or None
        The mesh vertices that ``faces`` index when the points are samples of a mesh
        surface; None otherwise (when the points are the vertices, ``faces`` index them).
    viewpoint : (3,) float64 or None
        Where the sensor stood (the PCD ``VIEWPOINT``'s translation), or None.
    source : str
        Where the data came from (a file name), used in messages.
    las_header : laspy.LasHeader or None
        The header of a LAS/LAZ input (point format, scales, offsets, CRS and other VLRs),
        which :func:`pointparts.io.las.write_las` keeps; None for other inputs.

    Examples
    --------
    >>> d = PointCloudData(np.zeros((4, 3)))
    >>> d.n_points, d.normals is None, d.attributes
    (4, True, {})
    """

    points: np.ndarray
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    attributes: dict[str, np.ndarray] = field(default_factory=dict)
    faces: np.ndarray | None = None
    face_index: np.ndarray | None = None
    vertices: np.ndarray | None = None
    source: str = ""
    las_header: Any = None
    viewpoint: np.ndarray | None = None

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(len(self.points))


def source_name(file: str | os.PathLike | IO[Any]) -> str:
    """A printable name for a path or an open file (for error messages).

    Examples
    --------
    >>> source_name("a/b.ply")
    'a/b.ply'
    """
    if isinstance(file, (str, os.PathLike)):
        return os.fspath(file)
    name = getattr(file, "name", None)
    return str(name) if isinstance(name, (str, bytes, os.PathLike)) else "<stream>"
