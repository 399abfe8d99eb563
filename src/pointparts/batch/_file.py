"""One file: read it, decompose it, write the requested outputs (``pointparts decompose`` and batch)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..errors import InvalidInputError

__all__ = ["decompose_file"]

def decompose_file(source: str | Path, outputs: dict[str, Path | None], *, sample: int = 50000,
                   vertices: bool = False, overwrite: bool = False, progress: bool = False,
                   **options: Any) -> tuple:
    """Read ``source``, decompose it and write the outputs asked for.

    Parameters
    ----------
    source : path
        Point cloud or mesh (any format :func:`pointparts.io.read_points` reads).
    outputs : dict
        ``{"output", "labels", "tree", "face_labels"} -> path or None``; other keys are ignored.
        Every path is checked (folder exists, not there unless ``overwrite``, writable format)
        before the work.
    sample, vertices : int, bool
        How a mesh input becomes points (see :func:`pointparts.io.read_points`).
    overwrite : bool, default=False
        Replace existing outputs.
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
    from ..io import (
        check_output_path,
        read_points,
        write_face_labels,
        write_labels,
        write_result_points,
        write_tree,
        writer_for,
    )

    # Refuse unwritable outputs before the work, not after it.
    for key, path in outputs.items():
        if path is not None:
            check_output_path(path, overwrite=overwrite)
            if key == "output":
                writer_for(path)
    start = time.perf_counter()
    data = read_points(source, sample=sample, vertices=vertices, random_state=options.get("random_state", 0))
    if outputs.get("face_labels") is not None and data.faces is None:
        msg = f"{source}: --face-labels needs a mesh input (.off, .obj, .stl or a PLY with faces)"
        raise InvalidInputError(msg)
    from .._decompose import decompose

    result = decompose(data.points, data.normals, progress=progress, **options)
    seconds = time.perf_counter() - start
    if outputs.get("output") is not None:
        write_result_points(outputs["output"], data, result, overwrite=overwrite)
    if outputs.get("labels") is not None:
        write_labels(outputs["labels"], result.labels, overwrite=overwrite)
    if outputs.get("tree") is not None:
        write_tree(outputs["tree"], result.tree, overwrite=overwrite)
    if outputs.get("face_labels") is not None:
        write_face_labels(outputs["face_labels"], data, result.labels, overwrite=overwrite)
    return data, result, seconds
