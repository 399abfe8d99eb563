"""The inputs of a batch: files, folders searched by a glob pattern, and lists of paths.

Each input keeps a relative name (its path under the folder it was found in, without the
suffix) so that the outputs mirror the input tree under the output folder.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import InvalidInputError

__all__ = ["BatchInput", "find_inputs", "output_paths"]

_LIST_SUFFIXES = (".txt", ".csv", ".lst", ".list")


@dataclass(frozen=True)
class BatchInput:
    """One input file of a batch.

    Attributes
    ----------
    path : Path
        The file, absolute.
    name : Path
        Where its outputs go under the output folder, without suffix (``a/b/chair``).
    """

    path: Path
    name: Path


def _readable() -> set[str]:
    from ..io import available_formats

    return {ext for ext, info in available_formats().items() if info["read"]}


def _list_entries(path: Path) -> list[Path] | None:
    """The paths listed in ``path``, or None if it is not a list of paths but a point cloud.

    A list is a text/CSV file whose first line is a header with an ``input`` column (such as a
    ``pointparts-batch.csv``) or the name of an existing point cloud or mesh file. Relative
    entries are relative to the list's folder.
    """
    if path.suffix.lower() not in _LIST_SUFFIXES:
        return None
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            rows = [row for row in csv.reader(handle) if row and row[0].strip() and
                    not row[0].lstrip().startswith("#")]
    except (UnicodeDecodeError, csv.Error):
        return None
    if not rows:
        return None
    header = [cell.strip().lower() for cell in rows[0]]
    if "input" in header:
        column = header.index("input")
        entries = [row[column].strip() for row in rows[1:] if len(row) > column and row[column].strip()]
    else:
        first = Path(rows[0][0].strip())
        first = first if first.is_absolute() else path.parent / first
        if not first.is_file() or first.suffix.lower() not in _readable():
            return None
        entries = [row[0].strip() for row in rows]
    return [Path(e) if Path(e).is_absolute() else path.parent / e for e in entries]


def _stem(path: Path) -> Path:
    return path.parent / path.stem


def find_inputs(items: list[str | os.PathLike], *, pattern: str = "**/*",
                out_dir: str | os.PathLike | None = None) -> list[BatchInput]:
    """Expand files, folders and lists of paths into the files of a batch, in a stable order.

    Parameters
    ----------
    items : list of path
        Files (a point cloud or mesh, or a list of paths: see the docs), or folders.
    pattern : str, default="**/*"
        Glob pattern of the files of a folder (``**`` recurses); files of an unknown format
        and hidden files are left out.
    out_dir : path, default=None
        The output folder: its files are never inputs, and it may not be an input folder.

    Returns
    -------
    list of BatchInput
        Without duplicates; folders in sorted order.

    Raises
    ------
    InvalidInputError
        If an item does not exist, if two inputs would write the same outputs, or if the
        output folder is an input folder or holds one.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> (root / "a").mkdir()
    >>> for name in ("a/x.ply", "y.xyz", "notes.md"):
    ...     _ = (root / name).write_text("")
    >>> [str(i.name) for i in find_inputs([root])]
    ['a/x', 'y']
    """
    readable = _readable()
    out = None if out_dir is None else Path(out_dir).resolve()
    found: list[BatchInput] = []
    for item in items:
        item = Path(item)
        if item.is_dir():
            root = item.resolve()
            if out is not None and (out == root or root.is_relative_to(out)):
                msg = f"{item}: the output folder {out_dir} must not be an input folder or hold one"
                raise InvalidInputError(msg)
            for path in sorted(root.glob(pattern)):
                relative = path.relative_to(root)
                if (path.is_file() and path.suffix.lower() in readable
                        and not any(part.startswith(".") for part in relative.parts)
                        and not (out is not None and path.is_relative_to(out))):
                    found.append(BatchInput(path, _stem(relative)))
        elif item.is_file():
            entries = _list_entries(item)
            if entries is None:
                found.append(BatchInput(item.resolve(), Path(item.stem)))
                continue
            entries = [e.resolve() for e in entries]
            if entries:
                common = Path(os.path.commonpath([e.parent for e in entries]))
                found.extend(BatchInput(e, _stem(e.relative_to(common))) for e in entries)
        else:
            msg = f"{item}: no such file or folder"
            raise InvalidInputError(msg)
    unique: dict[Path, BatchInput] = {}
    names: dict[Path, Path] = {}
    for entry in found:
        if entry.path in unique:
            continue
        if entry.name in names:
            msg = (f"{names[entry.name]} and {entry.path} would write the same outputs "
                   f"({entry.name}.*); rename one or run them separately")
            raise InvalidInputError(msg)
        unique[entry.path] = entry
        names[entry.name] = entry.path
    return list(unique.values())


def output_paths(entry: BatchInput, out_dir: Path, *, format: str | None, labels: bool, tree: bool,
                 face_labels: bool, png: bool) -> dict[str, Path]:
    """The output files of one input: kind -> path under ``out_dir``.

    Examples
    --------
    >>> e = BatchInput(Path("/data/a/chair.off"), Path("a/chair"))
    >>> out = output_paths(e, Path("/out"), format="ply", labels=True, tree=False, face_labels=False,
    ...                    png=False)
    >>> {k: str(v) for k, v in out.items()}
    {'output': '/out/a/chair.parts.ply', 'labels': '/out/a/chair.labels.txt'}
    """
    base = out_dir / entry.name
    wanted = {"output": f".parts.{format}" if format else None, "labels": ".labels.txt" if labels else None,
              "tree": ".tree.json" if tree else None,
              "face_labels": ".face-labels.txt" if face_labels else None,
              "png": ".png" if png else None}
    return {kind: base.with_name(base.name + suffix) for kind, suffix in wanted.items() if suffix}
