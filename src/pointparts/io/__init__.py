"""Reading and writing point clouds, meshes, labels and part trees.

Every format module exports ``read_<fmt>``/``write_<fmt>`` and a small ``{extension:
function}`` table; this package merges the tables. :func:`read_points` reads any
registered format (meshes are sampled or used by their vertices), validates what it read
and returns a :class:`PointCloudData`; the writers go through a temporary file renamed into
place and refuse to replace an existing file unless ``overwrite=True``.
"""

from __future__ import annotations

import logging
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import _row_lengths, check_int
from ..errors import FileFormatError, InvalidInputError
from ..sampling import face_normals, sample_surface
from . import las, mesh, npy, pcd, ply, text, vtk
from ._atomic import atomic_output, check_output_path
from ._data import PointCloudData
from .objects import from_object
from .results import (
    MESH_OUTPUTS,
    face_labels,
    load_result,
    result_data,
    write_face_labels,
    write_labels,
    write_result_mesh,
    write_result_points,
    write_tree,
)

__all__ = [
    "MESH_OUTPUTS",
    "MIN_POINTS",
    "PointCloudData",
    "available_formats",
    "check_output_path",
    "face_labels",
    "load_result",
    "result_data",
    "read_points",
    "write_face_labels",
    "write_labels",
    "write_points",
    "write_result_mesh",
    "write_result_points",
    "write_tree",
]

log = logging.getLogger(__name__)

MIN_POINTS = 10
"""Fewest points the decomposition can work with; :func:`read_points` refuses fewer."""

MAX_SAMPLE = 100_000_000
"""Most points :func:`read_points` samples on a mesh (5.6 GB of samples and normals)."""

_MODULES = (ply, text, mesh, pcd, las, npy, vtk)
_READERS: dict[str, Any] = {}
_WRITERS: dict[str, Any] = {}
_WRITE_OPTIONS: dict[str, dict[str, Any]] = {}  # keywords a writer needs for an extension
for _mod in _MODULES:
    _READERS.update(_mod._readers)
    _WRITERS.update(_mod._writers)
    _WRITE_OPTIONS.update(getattr(_mod, "_write_options", {}))

_MESH_EXTENSIONS = {".off", ".obj", ".stl"}
_DESCRIPTIONS = {
    ".ply": ("PLY point cloud or mesh (ASCII, binary LE/BE), every vertex property kept", None),
    ".xyz": ("text, whitespace or comma separated: x y z [nx ny nz] [more columns]", None),
    ".pts": ("text, like .xyz; Leica 'x y z intensity [r g b]' with a count line", None),
    ".txt": ("text, like .xyz", None),
    ".csv": ("text, comma separated, with a header line of column names", None),
    ".off": ("OFF triangle mesh (sampled, or its vertices with --vertices)", None),
    ".obj": ("Wavefront OBJ mesh (sampled, or its vertices with --vertices)", None),
    ".stl": ("STL mesh, ASCII or binary (sampled, or its vertices with --vertices)", None),
    ".pcd": ("PCL point cloud: ASCII, binary, binary_compressed", None),
    ".las": ("LAS LiDAR points; labels in an extra dimension", "las"),
    ".laz": ("LAZ (compressed LAS) LiDAR points", "las"),
    ".npy": ("NumPy array (n, 3)/(n, 6) or structured array with named fields", None),
    ".npz": ("NumPy archive: points, normals, colors, faces and per-point arrays", None),
    ".vtp": ("VTK XML polygonal data (ParaView, PyVista): every property a point-data array", "vtk"),
    ".vtk": ("legacy VTK polygonal data (ParaView, CloudCompare)", "vtk"),
}


def available_formats() -> dict[str, dict[str, Any]]:
    """The file formats known to :func:`read_points` and :func:`write_points`.

    Returns
    -------
    dict
        Extension (with its dot) -> ``{"description": str, "read": bool, "write": bool,
        "extra": str or None, "installed": bool}``; ``extra`` names the pip extra a
        format needs (``pip install pointparts[<extra>]``), ``installed`` whether it is there.

    Examples
    --------
    >>> f = available_formats()
    >>> f[".ply"]["read"], f[".ply"]["write"]
    (True, True)
    """
    out = {}
    for ext, (desc, extra) in _DESCRIPTIONS.items():
        if ext not in _READERS and ext not in _WRITERS:
            continue
        installed = True
        if extra == "las":
            installed = las.laspy_available()
        elif extra == "vtk":
            installed = vtk.vtk_available()
        out[ext] = {"description": desc, "read": ext in _READERS, "write": ext in _WRITERS,
                    "extra": extra, "installed": installed}
    return out


def _extension(path: Path) -> str:
    return path.suffix.lower()


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (zero rows for vertices on no face)."""
    normals, areas = face_normals(vertices, faces)
    weighted = normals * areas[:, None]
    out = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(out, faces[:, k], weighted)
    length = np.linalg.norm(out, axis=1)
    return np.divide(out, length[:, None], out=np.zeros_like(out), where=length[:, None] > 0)


def _check_regular_file(name: str, path: Path) -> None:
    """Refuse a path that is missing, a dangling or looping link, a directory, a FIFO or a device."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        what = "is a broken symbolic link" if path.is_symlink() else "no such file"
        msg = f"{name}: {what}"
        raise InvalidInputError(msg) from None
    except OSError as exc:  # ELOOP (a symbolic link loop), EACCES on a folder, ENAMETOOLONG, ...
        msg = f"{name}: {exc.strerror or exc}"
        raise InvalidInputError(msg) from None
    if stat.S_ISDIR(mode):
        msg = f"{name}: is a directory, expected a point cloud or mesh file"
        raise InvalidInputError(msg)
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a device")
        msg = f"{name}: is {kind}, not a regular file; save the data to a file first"
        raise InvalidInputError(msg)


_COMPRESSED = ((b"\x1f\x8b", "gzip", "gunzip"), (b"BZh", "bzip2", "bunzip2"), (b"\xfd7zXZ\x00", "xz", "unxz"),
               (b"\x28\xb5\x2f\xfd", "zstd", "unzstd"), (b"PK\x03\x04", "zip", "unzip"))


def _check_not_compressed(name: str, path: Path, ext: str) -> None:
    """Refuse a file compressed as a whole (but not the zip that an .npz is: read_npy names it)."""
    try:
        with open(path, "rb") as fh:
            magic = fh.read(6)
    except OSError as exc:
        msg = f"{name}: cannot read: {exc.strerror or exc}"
        raise InvalidInputError(msg) from None
    for prefix, kind, tool in _COMPRESSED:
        if magic.startswith(prefix) and not (kind == "zip" and ext in (".npz", ".npy")):
            msg = f"{name}: is a {kind}-compressed file, not {ext} data; decompress it first ({tool})"
            raise FileFormatError(msg)


def _check_read(name: str, data: PointCloudData) -> None:
    """Validate what a reader returned; raise with the file name."""
    n = data.n_points
    if n < MIN_POINTS:
        msg = f"{name}: has {n} points, but the decomposition needs at least {MIN_POINTS}"
        raise InvalidInputError(msg)
    if not np.isfinite(data.points).all():  # by rows only to say which: the test by rows is slower
        bad = ~np.isfinite(data.points).all(axis=1)
        msg = (f"{name}: {int(bad.sum())} points have a NaN or infinite coordinate "
               f"(first: point {int(np.flatnonzero(bad)[0])})")
        raise FileFormatError(msg)
    if data.normals is not None:
        if not np.isfinite(data.normals).all():
            bad = ~np.isfinite(data.normals).all(axis=1)
            msg = (f"{name}: {int(bad.sum())} normals are NaN or infinite "
                   f"(first: point {int(np.flatnonzero(bad)[0])})")
            raise FileFormatError(msg)
        zero = _row_lengths(data.normals) < 1e-12
        if zero.any():
            msg = (f"{name}: {int(zero.sum())} normals have zero length "
                   f"(first: point {int(np.flatnonzero(zero)[0])})")
            raise FileFormatError(msg)
    for key, values in data.attributes.items():
        if len(values) != n:
            msg = f"{name}: property {key!r} has {len(values)} values for {n} points"
            raise FileFormatError(msg)


def _mesh_to_points(name: str, data: PointCloudData, *, sample: int, vertices: bool,
                    random_state: Any) -> PointCloudData:
    faces = data.faces
    if faces is None or len(faces) == 0:
        msg = f"{name}: mesh has no faces (a point cloud belongs in .ply, .xyz, .pcd or .npy)"
        raise FileFormatError(msg)
    verts = data.points
    bad = ~np.isfinite(verts).all(axis=1)
    if bad.any():
        msg = (f"{name}: {int(bad.sum())} mesh vertices have a NaN or infinite coordinate "
               f"(first: vertex {int(np.flatnonzero(bad)[0])})")
        raise FileFormatError(msg)
    if vertices:
        normals = _vertex_normals(verts, faces)
        lonely = ~normals.any(axis=1)
        if lonely.any():
            msg = (f"{name}: {int(lonely.sum())} vertices lie on no face of positive area, so they have "
                   f"no normal (first: vertex {int(np.flatnonzero(lonely)[0])}); sample the surface instead")
            raise FileFormatError(msg)
        return PointCloudData(points=verts, normals=normals, colors=data.colors,
                              attributes=data.attributes, faces=faces, face_index=None, source=name)
    _, areas = face_normals(verts, faces)
    if not areas.sum() > 0:
        msg = f"{name}: mesh has zero surface area"
        raise FileFormatError(msg)
    s = sample_surface(verts, faces, sample, random_state=random_state)
    return PointCloudData(points=s.points, normals=s.normals, faces=faces, face_index=s.face_index,
                          vertices=verts, source=name)


def read_points(path: Any, *, sample: int = 50000, vertices: bool = False,
                random_state: int | np.random.Generator | None = 0) -> PointCloudData:
    """Read a point cloud or mesh file, chosen by its extension, or another library's object.

    Parameters
    ----------
    path : str, PathLike or object
        Input file; see :func:`available_formats` for the extensions. Or an Open3D,
        trimesh or PyVista point cloud or mesh, or a torch tensor (see
        :func:`pointparts.io.objects.from_object`); a mesh object is sampled like a file.
    sample : int, default=50000
        Points sampled (area-weighted) on the surface of a mesh input.
    vertices : bool, default=False
        For a mesh, use its vertices with area-weighted normals instead of sampling.
    random_state : int, Generator or None, default=0
        Seed of the mesh sampling.

    Returns
    -------
    PointCloudData
        For a sampled mesh: samples, face normals, ``faces``, ``vertices`` and
        ``face_index``. For ``vertices=True``: the vertices, their normals and attributes,
        and ``faces`` (``face_index`` None).

    Raises
    ------
    InvalidInputError
        If the file does not exist, is a directory, or holds fewer than ``MIN_POINTS``
        points.
    FileFormatError
        If the extension is unknown or the file is malformed (the message names the file
        and, where known, the line or byte offset).
    MissingDependencyError
        For LAS/LAZ without laspy.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "grid.xyz"
    >>> _ = p.write_text("\\n".join(f"{i} {j} 0" for i in range(4) for j in range(3)))
    >>> read_points(p).points.shape
    (12, 3)
    """
    sample = check_int(sample, name="sample", minimum=MIN_POINTS, maximum=MAX_SAMPLE)
    if not isinstance(path, (str, os.PathLike)):
        data = from_object(path)
        if data.faces is not None:
            data = _mesh_to_points(data.source, data, sample=sample, vertices=vertices,
                                   random_state=random_state)
        _check_read(data.source, data)
        return data
    path = Path(path)
    name = os.fspath(path)
    _check_regular_file(name, path)
    ext = _extension(path)
    reader = _READERS.get(ext)
    if reader is None:
        known = ", ".join(sorted(_READERS))
        what = f"unknown extension {ext!r}" if ext else "no file extension"
        msg = f"{name}: {what} (readable: {known})"
        raise FileFormatError(msg)
    if path.stat().st_size == 0:
        msg = f"{name}: file is empty"
        raise FileFormatError(msg)
    _check_not_compressed(name, path, ext)
    log.debug("reading %s", name)
    try:
        data = reader(path)
    except OSError as exc:
        msg = f"{name}: cannot read: {exc.strerror or exc}"
        raise InvalidInputError(msg) from None
    except (MemoryError, RecursionError) as exc:
        msg = f"{name}: too large or too deeply nested to read ({type(exc).__name__})"
        raise FileFormatError(msg) from None
    data.source = name
    if ext in _MESH_EXTENSIONS or data.faces is not None:
        data = _mesh_to_points(name, data, sample=sample, vertices=vertices, random_state=random_state)
    _check_read(name, data)
    log.debug("read %s: %d points, normals: %s", name, data.n_points, data.normals is not None)
    return data


def write_points(path: str | os.PathLike, data: PointCloudData, *, overwrite: bool = False,
                 **options: Any) -> None:
    """Write a point cloud in the format named by the extension of ``path``.

    The file is written to a temporary sibling and renamed into place, so a failure leaves
    no partial output.

    Parameters
    ----------
    path : str or PathLike
        Output file; see :func:`available_formats` for the writable extensions.
    data : PointCloudData
        Points and every property to write.
    overwrite : bool, default=False
        Replace an existing file.
    **options
        Keywords of the format's writer (``classification="label"`` for LAS,
        ``keys="open3d"`` for NPZ, ...); the extension sets the rest (``.laz``: compressed,
        ``.csv``: commas and a row of names).

    Raises
    ------
    FileFormatError
        If the extension cannot be written.
    InvalidInputError
        If the file exists and ``overwrite`` is false.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "p.ply"
    >>> write_points(p, PointCloudData(np.arange(30.0).reshape(10, 3)))
    >>> read_points(p).points[1].tolist()
    [3.0, 4.0, 5.0]
    """
    path = Path(path)
    writer = writer_for(path)
    options = {**_WRITE_OPTIONS.get(_extension(path), {}), **options}
    with atomic_output(path, overwrite=overwrite) as fh:
        writer(fh, data, **options)


def writer_for(path: str | os.PathLike) -> Any:
    """The writer function for the extension of ``path``, or raise FileFormatError.

    Examples
    --------
    >>> writer_for("a.ply").__name__
    'write_ply'
    """
    path = Path(path)
    ext = _extension(path)
    writer = _WRITERS.get(ext)
    if writer is None:
        known = ", ".join(sorted(_WRITERS))
        what = f"cannot write {ext!r} files" if ext else "no file extension"
        msg = f"{path}: {what} (writable: {known})"
        raise FileFormatError(msg)
    return writer
















__all__ += ["check_output_path", "face_labels", "result_data", "writer_for"]
