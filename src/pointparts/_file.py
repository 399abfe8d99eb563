"""One file: read it, decompose it, write the requested outputs (``pointparts decompose`` and batch).

Every output is checked before the reading and the work: its folder, that it is not there
(unless ``overwrite``), not given twice, not the input, and that its format can hold the
input's properties; run inside :func:`pointparts.io._atomic.output_transaction`, the outputs of
a run appear together at its end or not at all.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from .errors import InvalidInputError

__all__ = ["decompose_file"]


def decompose_file(source: str | Path, outputs: dict[str, Path | None], *, sample: int = 50000,
                   vertices: bool = False, overwrite: bool = False, use_normals: bool = True,
                   viewpoints: list | None = None, progress: bool = False, **options: Any) -> tuple:
    """Read ``source``, decompose it and write the outputs asked for.

    Parameters
    ----------
    source : path
        Point cloud or mesh (any format :func:`pointparts.io.read_points` reads).
    outputs : dict
        ``{"output", "labels", "tree", "face_labels"} -> path or None``; other keys are
        checked but not written here (pictures). ``output`` on a mesh input with a mesh suffix
        (.ply, .obj, .off) is the labelled mesh.
    sample, vertices : int, bool
        How a mesh input becomes points (see :func:`pointparts.io.read_points`).
    overwrite : bool, default=False
        Replace existing outputs.
    use_normals : bool, default=True
        Give the method the file's normals (False: it estimates them, ``--no-normals``).
    viewpoints : list of (3,) arrays, optional
        Sensor positions (``--viewpoint``), each point assigned to one; by default the file's
        own (a PCD ``VIEWPOINT``), if any.
    progress : bool, default=False
        Show the stages on stderr.
    **options
        Keywords of :func:`pointparts.decompose`; ``random_state`` also seeds a mesh's sampling.

    Returns
    -------
    (PointCloudData, Decomposition, float)
        What was read, the decomposition and the seconds spent reading and decomposing.

    Raises
    ------
    InvalidInputError, FileFormatError
        For an unusable input or output (the message names the file).

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from pointparts.datasets import dumbbell
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> shape = dumbbell(500, random_state=0)
    >>> np.savetxt(folder / "d.xyz", np.column_stack([shape.points, shape.normals]))
    >>> data, result, _ = decompose_file(folder / "d.xyz", {"labels": folder / "d.txt"})
    >>> len(np.loadtxt(folder / "d.txt")) == len(data.points) == 500
    True
    """
    from .io import (
        MESH_OUTPUTS,
        check_output_path,
        read_points,
        write_face_labels,
        write_labels,
        write_result_points,
        write_tree,
    )

    source = Path(source)
    _check_outputs(source, outputs, overwrite=overwrite)
    start = time.perf_counter()
    data = read_points(source, sample=sample, vertices=vertices, random_state=options.get("random_state", 0))
    output = outputs.get("output")
    mesh_out = output is not None and data.faces is not None and output.suffix.lower() in MESH_OUTPUTS
    if mesh_out and output.suffix.lower() == ".obj":
        check_output_path(output.with_suffix(".mtl"), overwrite=overwrite)
    if outputs.get("face_labels") is not None and data.faces is None:
        msg = f"{source}: --face-labels needs a mesh input (.off, .obj, .stl or a PLY with faces)"
        raise InvalidInputError(msg)
    n_parts = options.get("n_parts")
    if n_parts is not None and n_parts > data.n_points:
        msg = f"{source}: --parts {n_parts} asks for more parts than the {data.n_points} points it has"
        raise InvalidInputError(msg)
    if output is not None and not mesh_out:
        _check_can_hold(output, data)
    from ._decompose import decompose
    from .convexity.carving import assign_viewpoints

    normals = data.normals if use_normals else None
    viewpoint = data.viewpoint if viewpoints is None else assign_viewpoints(data.points, viewpoints)
    result = decompose(data.points, normals, viewpoint, colors=data.colors, progress=progress, **options)
    seconds = time.perf_counter() - start
    if output is not None:
        write_result_points(output, data, result, overwrite=overwrite)
    if outputs.get("labels") is not None:
        write_labels(outputs["labels"], result.labels, overwrite=overwrite)
    if outputs.get("tree") is not None:
        write_tree(outputs["tree"], result.tree, overwrite=overwrite)
    if outputs.get("face_labels") is not None:
        write_face_labels(outputs["face_labels"], data, result.labels, overwrite=overwrite)
    return data, result, seconds


def _check_outputs(source: Path, outputs: dict[str, Path | None], *, overwrite: bool) -> None:
    """Refuse, before any work, an output that cannot be written, is given twice or is the input."""
    from .io import check_output_path, writer_for
    from .io._atomic import check_folder_writable

    seen: dict[str, str] = {}
    for key, path in outputs.items():
        if path is None:
            continue
        flag = "-o" if key == "output" else "--" + key.replace("_", "-")
        check_output_path(path, overwrite=overwrite)
        if key == "output":
            writer_for(path)
        real = os.path.realpath(path)
        if real in seen:
            msg = f"{path}: given as both {seen[real]} and {flag}; each output needs its own file"
            raise InvalidInputError(msg)
        seen[real] = flag
        if real == os.path.realpath(source) or (path.exists() and source.exists() and path.samefile(source)):
            msg = f"{path}: is the input file; {flag} must name another file"
            raise InvalidInputError(msg)
        check_folder_writable(path)


def _check_can_hold(path: Path, data) -> None:
    """Write the first points of the result's fields, and those where each property is least and
    greatest, to memory and read them back: an output format that cannot hold the input's
    properties (their types, names or values) is refused before the work, not after it."""
    import io as _io
    import warnings

    import numpy as np

    from ._degenerate import single_part
    from .io import _READERS, writer_for
    from .io._data import PointCloudData
    from .io.results import writable_result

    rows = [np.arange(min(data.n_points, 16))]  # the first rows, and the extremes of every property
    rows += [np.array([np.argmin(v), np.argmax(v)]) for v in data.attributes.values()
             if v.size and v.dtype.kind in "iuf"]
    rows = np.unique(np.concatenate(rows))
    k = len(rows)
    head = PointCloudData(points=data.points[rows],
                          normals=None if data.normals is None else data.normals[rows],
                          colors=None if data.colors is None else data.colors[rows],
                          attributes={key: v[rows] for key, v in data.attributes.items()}, source=data.source)
    result = single_part(np.tile([0.0, 0.0, 1.0], (k, 1)), {})
    buffer = _io.BytesIO()
    buffer.name = os.fspath(path)
    with warnings.catch_warnings():  # the renaming is said when the output is written
        warnings.simplefilter("ignore")
        written = writable_result(path, head, result)
    reader = _READERS.get(path.suffix.lower())
    try:
        writer_for(path)(buffer, written)
        if reader is None:  # a format we only write (VTK): writing it is the test
            return
        back = _io.BytesIO(buffer.getvalue())
        back.name = buffer.name
        names = {k.lower() for k in reader(back).attributes}
    except Exception as exc:  # a writer refusing a property name or type
        text = str(exc)
        if text.startswith(f"{path}: "):
            text = text[len(f"{path}: "):]
        msg = f"{path}: cannot hold the input's properties: {text}"
        raise InvalidInputError(msg) from None
    lost = [k for k in written.attributes if k.lower() not in names]
    # name the input's own properties (ours, label and level_<d>, are lost only along with them)
    lost = [k for k in lost if k in head.attributes or k.startswith("input_")] or lost
    if lost:
        msg = (f"{path}: cannot hold the input's properties: {', '.join(map(repr, lost))} would not read "
               f"back from {path.suffix} (rename them, or choose .ply, .npz or .las)")
        raise InvalidInputError(msg)
