"""Reading and writing point clouds, meshes, labels and part trees.

Every format module exports ``read_<fmt>``/``write_<fmt>`` and a small ``{extension:
function}`` table; this package merges the tables. :func:`read_points` reads any
registered format (meshes are sampled or used by their vertices), validates what it read
and returns a :class:`PointCloudData`; the writers go through a temporary file renamed into
place and refuse to replace an existing file unless ``overwrite=True``.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_int, check_labels
from ..errors import FileFormatError, InvalidInputError
from ..result import Decomposition, PartTree
from ..sampling import face_normals, sample_surface
from . import las, mesh, npy, pcd, ply, text
from ._atomic import atomic_output, check_output_path
from ._data import PointCloudData

__all__ = [
    "MIN_POINTS",
    "PointCloudData",
    "available_formats",
    "read_points",
    "write_face_labels",
    "write_labels",
    "write_points",
    "write_result_points",
    "write_tree",
]

log = logging.getLogger(__name__)

MIN_POINTS = 10
"""Fewest points the decomposition can work with; :func:`read_points` refuses fewer."""

_MODULES = (ply, text, mesh, pcd, las, npy)
_READERS: dict[str, Any] = {}
_WRITERS: dict[str, Any] = {}
for _mod in _MODULES:
    _READERS.update(_mod._readers)
    _WRITERS.update(_mod._writers)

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


def _check_read(name: str, data: PointCloudData) -> None:
    """Validate what a reader returned; raise with the file name."""
    n = data.n_points
    if n < MIN_POINTS:
        msg = f"{name}: has {n} points, but the decomposition needs at least {MIN_POINTS}"
        raise InvalidInputError(msg)
    bad = ~np.isfinite(data.points).all(axis=1)
    if bad.any():
        msg = (f"{name}: {int(bad.sum())} points have a NaN or infinite coordinate "
               f"(first: point {int(np.flatnonzero(bad)[0])})")
        raise FileFormatError(msg)
    if data.normals is not None:
        bad = ~np.isfinite(data.normals).all(axis=1)
        if bad.any():
            msg = (f"{name}: {int(bad.sum())} normals are NaN or infinite "
                   f"(first: point {int(np.flatnonzero(bad)[0])})")
            raise FileFormatError(msg)
        zero = np.linalg.norm(data.normals, axis=1) < 1e-12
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


def read_points(path: str | os.PathLike, *, sample: int = 50000, vertices: bool = False,
                random_state: int | np.random.Generator | None = 0) -> PointCloudData:
    """Read a point cloud or mesh file, chosen by its extension.

    Parameters
    ----------
    path : str or PathLike
        Input file; see :func:`available_formats` for the extensions.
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
    sample = check_int(sample, name="sample", minimum=MIN_POINTS)
    path = Path(path)
    name = os.fspath(path)
    if not path.exists():
        msg = f"{name}: no such file"
        raise InvalidInputError(msg)
    if path.is_dir():
        msg = f"{name}: is a directory, expected a point cloud or mesh file"
        raise InvalidInputError(msg)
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
    data = reader(path)
    data.source = name
    if ext in _MESH_EXTENSIONS or data.faces is not None:
        data = _mesh_to_points(name, data, sample=sample, vertices=vertices, random_state=random_state)
    _check_read(name, data)
    log.debug("read %s: %d points, normals: %s", name, data.n_points, data.normals is not None)
    return data


def write_points(path: str | os.PathLike, data: PointCloudData, *, overwrite: bool = False) -> None:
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
    with atomic_output(path, overwrite=overwrite) as fh:
        writer(fh, data)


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


def _labels_bytes(path: Path, labels: np.ndarray) -> bytes:
    if _extension(path) == ".npy":
        import io

        buf = io.BytesIO()
        np.save(buf, labels.astype(np.int64), allow_pickle=False)
        return buf.getvalue()
    return "".join(f"{v}\n" for v in labels.tolist()).encode()


def write_labels(path: str | os.PathLike, labels: Any, *, overwrite: bool = False) -> None:
    """Write one integer label per point: ``.npy`` (int64) or text, one per line.

    Parameters
    ----------
    path : str or PathLike
        ``.npy`` for a NumPy array; any other name gets text.
    labels : (n,) int
        Labels in input order.
    overwrite : bool, default=False
        Replace an existing file.

    Raises
    ------
    InvalidInputError
        If the labels are not one-dimensional integers or the file exists.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "l.txt"
    >>> write_labels(p, [0, 2, 1])
    >>> p.read_text().split()
    ['0', '2', '1']
    """
    path = Path(path)
    labels = check_labels(labels)
    with atomic_output(path, overwrite=overwrite) as fh:
        fh.write(_labels_bytes(path, labels))


def write_tree(path: str | os.PathLike, tree: PartTree, *, overwrite: bool = False) -> None:
    """Write the part tree as JSON (``PartTree.to_dict()``, schema in docs/FORMATS.md).

    Parameters
    ----------
    path : str or PathLike
        Output ``.json`` file.
    tree : PartTree
        The hierarchy.
    overwrite : bool, default=False
        Replace an existing file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> tree = PartTree(parent=np.array([-1]), depth=np.array([0]), size=np.array([2]),
    ...                 representative=np.array([0]), weight=np.array([0.0]), point_node=np.zeros(2, int))
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.json"
    >>> write_tree(p, tree)
    >>> PartTree.from_dict(json.loads(p.read_text())).n_nodes
    1
    """
    if not isinstance(tree, PartTree):
        msg = f"tree must be a PartTree, got {type(tree).__name__}"
        raise InvalidInputError(msg)
    body = json.dumps(tree.to_dict(), separators=(",", ":")).encode()
    with atomic_output(path, overwrite=overwrite) as fh:
        fh.write(body)


def result_data(data: PointCloudData, result: Decomposition) -> PointCloudData:
    """The input points and properties plus the decomposition, ready to write.

    Adds ``label`` (int32), ``level_<d>`` (int32) for every depth and part colours; input
    colours move to ``input_red``/``input_green``/``input_blue`` and an input property whose
    name is taken gets an ``input_`` prefix. Points without input normals get the normals
    the decomposition used.

    Parameters
    ----------
    data : PointCloudData
        What was read.
    result : Decomposition
        Its decomposition.

    Returns
    -------
    PointCloudData
    """
    n = data.n_points
    if len(result.labels) != n:
        msg = f"result has {len(result.labels)} labels for {n} points of {data.source or 'the input'}"
        raise InvalidInputError(msg)
    tree = result.tree
    added: dict[str, np.ndarray] = {"label": np.asarray(result.labels, dtype=np.int32)}
    for d in range(result.max_depth + 1):
        added[f"level_{d}"] = np.asarray(result.labels_at_depth(d), dtype=np.int32)
    attributes: dict[str, np.ndarray] = {}
    if data.colors is not None:
        for i, c in enumerate(("red", "green", "blue")):
            attributes[f"input_{c}"] = data.colors[:, i]
    taken = set(added) | {"red", "green", "blue", "x", "y", "z", "nx", "ny", "nz"}
    for key, values in data.attributes.items():
        new = key
        while new in taken or new in attributes:
            new = f"input_{new}"
        attributes[new] = values
    attributes.update(added)
    colors = tree.colors()[tree.nodes_at_depth(result.max_depth)]
    normals = data.normals if data.normals is not None else np.asarray(result.normals, dtype=np.float64)
    return PointCloudData(points=data.points, normals=normals, colors=colors, attributes=attributes,
                          faces=data.faces, face_index=data.face_index, vertices=data.vertices,
                          source=data.source)


def write_result_points(path: str | os.PathLike, data: PointCloudData, result: Decomposition, *,
                        overwrite: bool = False) -> None:
    """Write every input point and property with the decomposition's labels and colours.

    Parameters
    ----------
    path : str or PathLike
        Output file, format by extension (PLY shows ``label`` and ``level_<d>`` as scalar
        fields in CloudCompare and MeshLab).
    data : PointCloudData
        The input as read.
    result : Decomposition
        Its decomposition; see :func:`result_data` for the fields added.
    overwrite : bool, default=False
        Replace an existing file.

    Raises
    ------
    InvalidInputError
        If the result does not match the points, or the file exists.
    FileFormatError
        If the extension cannot be written.
    """
    write_points(path, result_data(data, result), overwrite=overwrite)


def face_labels(data: PointCloudData, labels: Any) -> np.ndarray:
    """One label per mesh face from labels of the points read from the mesh.

    A face takes the most frequent label of the samples on it (the smallest label on a
    tie); a face without samples takes the label of the sample nearest its centroid. When
    the points are the mesh vertices, a face takes the majority of its three vertices.

    Parameters
    ----------
    data : PointCloudData
        A mesh read by :func:`read_points` (``faces`` set).
    labels : (n,) int
        A label per point.

    Returns
    -------
    (f,) int64

    Raises
    ------
    InvalidInputError
        If ``data`` is not a mesh or the label count is wrong.

    Examples
    --------
    >>> d = PointCloudData(np.zeros((3, 3)), faces=np.array([[0, 1, 2], [0, 1, 2]]),
    ...                    face_index=np.array([0, 0, 0]), vertices=np.eye(3))
    >>> face_labels(d, [4, 4, 2]).tolist()
    [4, 4]
    """
    if data.faces is None:
        msg = f"{data.source or 'input'}: not a mesh, so there are no faces to label"
        raise InvalidInputError(msg)
    labels = check_labels(labels, data.n_points)
    faces = np.asarray(data.faces, dtype=np.int64)
    n_faces = len(faces)
    if data.face_index is None:
        face_of = np.repeat(np.arange(n_faces), 3)
        lab = labels[faces.ravel()]
        vertices = data.points
    else:
        face_of = np.asarray(data.face_index, dtype=np.int64)
        lab = labels
        vertices = data.vertices
    out = np.full(n_faces, -1, dtype=np.int64)
    if len(lab):
        pairs, counts = np.unique(np.column_stack([face_of, lab]), axis=0, return_counts=True)
        # Sort by face, then count descending, then label ascending; the first row per face wins.
        order = np.lexsort((pairs[:, 1], -counts, pairs[:, 0]))
        pairs = pairs[order]
        first = np.ones(len(pairs), dtype=bool)
        first[1:] = pairs[1:, 0] != pairs[:-1, 0]
        out[pairs[first, 0]] = pairs[first, 1]
    empty = np.flatnonzero(out < 0)
    if empty.size:
        if vertices is None:
            msg = "faces without samples need the mesh vertices (data.vertices)"
            raise InvalidInputError(msg)
        from scipy.spatial import cKDTree

        centroids = np.asarray(vertices)[faces[empty]].mean(axis=1)
        _, nearest = cKDTree(data.points).query(centroids)
        out[empty] = labels[nearest]
    return out


def write_face_labels(path: str | os.PathLike, data: PointCloudData, labels: Any, *,
                      overwrite: bool = False) -> None:
    """Write one label per mesh face (text, one per line, or ``.npy``), see :func:`face_labels`.

    Parameters
    ----------
    path : str or PathLike
        Output file (PSB ``.seg`` style text, or ``.npy``).
    data : PointCloudData
        A mesh read by :func:`read_points`.
    labels : (n,) int
        A label per point of ``data``.
    overwrite : bool, default=False
        Replace an existing file.

    Raises
    ------
    InvalidInputError
        If ``data`` is not a mesh, the label count is wrong, or the file exists.
    """
    write_labels(path, face_labels(data, labels), overwrite=overwrite)


__all__ += ["check_output_path", "face_labels", "result_data", "writer_for"]
