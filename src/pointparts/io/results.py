"""What ``decompose`` writes and ``render``/``view`` read: labelled points, labels, trees, face labels."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import check_labels
from ..errors import FileFormatError, InvalidInputError, PointpartsWarning
from ..result import Decomposition, PartTree, tree_from_levels
from ._atomic import atomic_output
from ._data import PointCloudData

__all__ = ["MESH_OUTPUTS", "face_labels", "load_result", "ply_result_names", "portable_names", "result_data",
           "writable_result", "write_face_labels", "write_labels", "write_result_mesh", "write_result_points",
           "write_tree"]


def load_result(
    path: str | os.PathLike[str], *, tree: str | os.PathLike[str] | None = None
) -> tuple[np.ndarray, PartTree]:
    """Read the points and part tree of a saved decomposition.

    Parameters
    ----------
    path : str or PathLike
        A point file written by ``pointparts decompose -o`` (its ``level_<d>`` properties,
        or failing that its ``label`` property, give the hierarchy), or with ``tree`` any
        point cloud that :func:`pointparts.io.read_points` reads.
    tree : str or PathLike, default=None
        Part-tree JSON written by ``pointparts decompose --tree``; it is used instead of
        the label properties (and keeps the tree's own node ids and colours).

    Returns
    -------
    points : (n, 3) float64
    tree : PartTree

    Raises
    ------
    InvalidInputError
        If the file has no hierarchy and no ``tree`` is given, the levels do not nest, or
        the tree does not have one entry per point.
    FileFormatError
        If a file is malformed (as :func:`pointparts.io.read_points`).

    Examples
    --------
    >>> import tempfile
    >>> from pointparts.io import PointCloudData, write_points
    >>> pts = np.arange(36.0).reshape(12, 3)
    >>> lv = {"level_0": np.zeros(12, np.int32), "level_1": (np.arange(12) > 5).astype(np.int32)}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_points(Path(tmp) / "r.ply", PointCloudData(pts, attributes=lv))
    ...     points, tree = load_result(Path(tmp) / "r.ply")
    >>> points.shape, tree.labels_at_depth(1).tolist()
    ((12, 3), [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1])
    """
    from . import read_points

    # A labelled mesh (write_result_mesh) carries the levels on its vertices; a tree
    # describes the points that decompose read, the samples of a mesh.
    data = read_points(path, vertices=tree is None)
    name = os.fspath(path)
    if tree is not None:
        tree_name = os.fspath(tree)
        try:
            with open(tree, encoding="utf-8") as fh:
                content = json.load(fh)
        except json.JSONDecodeError as exc:
            msg = f"{tree_name}: not valid JSON ({exc})"
            raise FileFormatError(msg) from None
        try:
            part_tree = PartTree.from_dict(content)
        except InvalidInputError as exc:
            msg = f"{tree_name}: {exc}"
            raise InvalidInputError(msg) from None
        if part_tree.n_points != data.n_points:
            msg = (f"{tree_name}: the tree describes {part_tree.n_points} points "
                   f"but {name} has {data.n_points}")
            raise InvalidInputError(msg)
        return data.points, part_tree
    attrs = _unprefixed(data.attributes)
    depths = sorted(int(k[6:]) for k in attrs if k.startswith("level_") and k[6:].isdigit())
    if depths:
        if depths != list(range(depths[0], depths[0] + len(depths))) or depths[0] > 1:
            msg = f"{name}: level properties must be consecutive from level_0 or level_1, got {depths}"
            raise InvalidInputError(msg)
        rows = np.stack([attrs[f"level_{d}"] for d in depths])
    elif "label" in attrs:
        rows = np.asarray(attrs["label"])[None, :]
    else:
        msg = (f"{name}: no 'level_<d>' or 'label' property, so no parts to show; "
               "pass the part tree JSON (--tree) or a file written by 'pointparts decompose -o'")
        raise InvalidInputError(msg)
    try:
        return data.points, tree_from_levels(rows)
    except InvalidInputError as exc:
        msg = f"{name}: {exc}"
        raise InvalidInputError(msg) from None


_PLY_PREFIX = "scalar_"
"""CloudCompare loads a PLY vertex property as a scalar field when its name starts so."""


def _unprefixed(attributes: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``scalar_label``/``scalar_level_<d>`` of our PLY files under their plain names."""
    out = dict(attributes)
    for key, values in attributes.items():
        plain = key[len(_PLY_PREFIX):]
        if key.startswith(_PLY_PREFIX) and (plain == "label" or plain.startswith("level_")):
            out.setdefault(plain, values)
    return out


def ply_result_names(data: PointCloudData) -> PointCloudData:
    """The result properties under the names that CloudCompare and MeshLab show.

    ``label`` and ``level_<d>`` become ``scalar_label`` and ``scalar_level_<d>``
    (CloudCompare loads a property as a scalar field only under a ``scalar_`` name), and a
    float ``quality`` holds the label too (the one vertex scalar MeshLab loads). The part
    colours are the vertex colours, which every viewer shows.

    Parameters
    ----------
    data : PointCloudData
        As made by :func:`result_data`.

    Returns
    -------
    PointCloudData
        A shallow copy with renamed attributes.

    Examples
    --------
    >>> d = PointCloudData(np.zeros((2, 3)), attributes={"label": np.array([0, 1]),
    ...                                                  "level_0": np.array([0, 0])})
    >>> sorted(ply_result_names(d).attributes)
    ['quality', 'scalar_label', 'scalar_level_0']
    """
    attributes: dict[str, np.ndarray] = {}
    for key, values in data.attributes.items():
        ours = key == "label" or (key.startswith("level_") and key[6:].isdigit())
        attributes[_PLY_PREFIX + key if ours else key] = values
    if "label" in data.attributes and "quality" not in attributes:
        attributes["quality"] = np.asarray(data.attributes["label"], dtype=np.float32)
    return dataclasses.replace(data, attributes=attributes)


def _labels_bytes(path: Path, labels: np.ndarray) -> bytes:
    if path.suffix.lower() == ".npy":
        import io

        buf = io.BytesIO()
        np.save(buf, labels.astype(np.int64), allow_pickle=False)
        return buf.getvalue()
    if not labels.size:
        return b""
    if labels.min() >= 0 and labels.max() < 65536:  # part labels: each value's line made once, as bytes
        lines = [f"{v}\n".encode() for v in range(int(labels.max()) + 1)]
        width = len(lines[-1])
        table = np.zeros((len(lines), width), dtype=np.uint8)  # line v, padded to the longest
        for v, line in enumerate(lines):
            table[v, :len(line)] = np.frombuffer(line, dtype=np.uint8)
        rows = table[labels]
        if len(lines[0]) == width:  # every line as long
            return rows.tobytes()
        lengths = np.array([len(line) for line in lines])
        return rows[np.arange(width) < lengths[labels][:, None]].tobytes()
    return ("\n".join(map(str, labels.tolist())) + "\n").encode()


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
                          source=data.source, las_header=data.las_header, viewpoint=data.viewpoint)


_ASCII_NAMES = {".ply", ".pcd", ".vtp", ".vtk", ".las", ".laz"}
"""Formats whose property names are ASCII words (PLY and PCD headers, VTK XML, LAS extra bytes)."""

_NAME_LENGTH = {".las": 32, ".laz": 32}
"""Longest property name, in bytes, of formats that have one (LAS extra bytes)."""


def portable_names(names: list[str], suffix: str) -> dict[str, str]:
    """The property names a format cannot hold, each with the name it gets there.

    Every format but ``.npz`` takes names as words (its header or our text reader splits at
    blanks and commas): runs of anything but letters, digits and ``_`` become ``_``. PLY, PCD,
    VTK and LAS take ASCII words only (accents are dropped: ``température`` → ``temperature``),
    LAS at most 32 bytes. A name left empty becomes ``property``; one already taken gets a number.

    Examples
    --------
    >>> portable_names(["return number", "température", "label"], ".ply")
    {'return number': 'return_number', 'température': 'temperature'}
    >>> portable_names(["température"], ".csv"), portable_names(["a b"], ".npz")
    ({}, {})
    >>> portable_names(["a" * 40, "a" * 41], ".las")
    {'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa': 'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa', \
'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa': 'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaa_2'}
    """
    import re
    import unicodedata

    suffix = suffix.lower()
    if suffix == ".npz":
        return {}
    limit = _NAME_LENGTH.get(suffix)
    renamed: dict[str, str] = {}
    taken = set(names)
    for name in names:
        new = name
        if suffix in _ASCII_NAMES:
            new = unicodedata.normalize("NFKD", new).encode("ascii", "ignore").decode()
        new = re.sub(r"[^\w]+", "_", new).strip("_") or "property"
        if limit is not None:
            new = new[:limit]
        if new == name:
            continue
        number = 1
        while new in taken:
            number += 1
            tail = f"_{number}"
            new = (new if limit is None else new[:limit - len(tail)]) + tail
        taken.add(new)
        renamed[name] = new
    return renamed


def write_result_points(path: str | os.PathLike, data: PointCloudData, result: Decomposition, *,
                        overwrite: bool = False, **options: Any) -> None:
    """Write every input point and property with the decomposition's labels and colours.

    Parameters
    ----------
    path : str or PathLike
        Output file, format by extension; a PLY file names the labels as
        :func:`ply_result_names` says, so that CloudCompare and MeshLab show them
        (docs/FORMATS.md lists what each tool shows of each format). For a mesh input,
        ``.ply``, ``.obj`` and ``.off`` get the labelled mesh (:func:`write_result_mesh`).
    data : PointCloudData
        The input as read.
    result : Decomposition
        Its decomposition; see :func:`result_data` for the fields added.
    overwrite : bool, default=False
        Replace an existing file.
    **options
        Keywords of the format's writer (see :func:`pointparts.io.write_points`).

    Raises
    ------
    InvalidInputError
        If the result does not match the points, or the file exists.
    FileFormatError
        If the extension cannot be written.
    """
    from . import write_points

    if data.faces is not None and Path(path).suffix.lower() in MESH_OUTPUTS:
        write_result_mesh(path, data, result, overwrite=overwrite)
        return
    out = writable_result(Path(path), data, result)
    write_points(path, out, overwrite=overwrite, **options)


def writable_result(path: Path, data: PointCloudData, result: Decomposition) -> PointCloudData:
    """:func:`result_data` under the names ``path``'s format holds, saying what was renamed (a warning)."""
    import warnings

    out = result_data(data, result)
    if path.suffix.lower() == ".ply":
        out = ply_result_names(out)
    renamed = portable_names(list(out.attributes), path.suffix)
    if renamed:
        suffix = path.suffix.lower()
        rule = "words" if suffix not in _ASCII_NAMES else "ASCII words" + (
            f" of at most {_NAME_LENGTH[suffix]} bytes" if suffix in _NAME_LENGTH else "")
        pairs = ", ".join(f"{old!r} -> {new!r}" for old, new in renamed.items())
        warnings.warn(f"{path}: {suffix} property names are {rule}: renamed {pairs}", PointpartsWarning,
                      stacklevel=3)
        out = dataclasses.replace(out, attributes={renamed.get(k, k): v for k, v in out.attributes.items()})
    return out


MESH_OUTPUTS = (".ply", ".obj", ".off")
"""Extensions that :func:`write_result_points` writes as a labelled mesh for a mesh input."""


def write_result_mesh(path: str | os.PathLike, data: PointCloudData, result: Decomposition, *,
                      overwrite: bool = False) -> None:
    """Write the input mesh with a label and a colour on every face.

    The faces take their labels as :func:`face_labels` says; the vertices take the labels
    of their nearest points at every level (for a sampled mesh; the vertices themselves
    when they were the points).

    - ``.ply``: vertices with ``scalar_label``, ``scalar_level_<d>``, ``quality`` and the part
      colours; faces with ``red green blue``, ``label`` and a float ``quality``.
    - ``.obj``: one group ``g part_<k>`` per part, its faces, and a material ``part_<k>`` of
      the part's colour in ``<name>.mtl`` beside it.
    - ``.off``: an RGB colour on every face.

    Parameters
    ----------
    path : str or PathLike
        ``.ply``, ``.obj`` or ``.off``.
    data : PointCloudData
        A mesh read by :func:`pointparts.io.read_points` (``faces`` set).
    result : Decomposition
        Its decomposition.
    overwrite : bool, default=False
        Replace existing files.

    Raises
    ------
    InvalidInputError
        If ``data`` is not a mesh, the result does not match it, or a file exists.
    FileFormatError
        If the extension is not a mesh format.
    """
    from scipy.spatial import cKDTree

    from . import mesh as mesh_io
    from .ply import write_ply

    path = Path(path)
    ext = path.suffix.lower()
    if ext not in MESH_OUTPUTS:
        msg = f"{path}: a labelled mesh is written as {', '.join(MESH_OUTPUTS)}, not {ext!r}"
        raise FileFormatError(msg)
    per_face = face_labels(data, result.labels)
    points = result_data(data, result)
    label_colors = np.zeros((int(result.labels.max()) + 1, 3), dtype=np.uint8)
    label_colors[result.labels] = points.colors
    face_colors = label_colors[per_face]
    if data.face_index is None:
        vertices, nearest = data.points, np.arange(data.n_points)
    else:
        vertices = np.asarray(data.vertices)
        nearest = cKDTree(data.points).query(vertices)[1]
    if ext == ".obj":
        mtl = path.with_suffix(".mtl")
        with atomic_output(mtl, overwrite=overwrite) as fh:
            fh.write(mesh_io.parts_mtl({int(k): label_colors[k] for k in np.unique(per_face)}))
        with atomic_output(path, overwrite=overwrite) as fh:
            mesh_io.write_parts_obj(fh, vertices, data.faces, per_face, mtl_name=mtl.name)
        return
    if ext == ".off":
        with atomic_output(path, overwrite=overwrite) as fh:
            mesh_io.write_parts_off(fh, vertices, data.faces, face_colors)
        return
    # The vertices as points (--vertices) keep their normals and properties; samples have none.
    vertex_data = ply_result_names(PointCloudData(
        points=vertices, normals=points.normals if data.face_index is None else None,
        colors=points.colors[nearest], faces=data.faces,
        attributes={k: np.asarray(v)[nearest] for k, v in points.attributes.items()}))
    with atomic_output(path, overwrite=overwrite) as fh:
        write_ply(fh, vertex_data, face_colors=face_colors,
                  face_attributes={"label": per_face.astype(np.int32),
                                   "quality": per_face.astype(np.float32)})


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
