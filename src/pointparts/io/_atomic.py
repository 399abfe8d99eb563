"""Write a file through a temporary sibling and rename it into place.

A writer that fails half-way leaves no partial file behind, and an existing output is
never replaced unless asked.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from ..errors import InvalidInputError

__all__ = ["atomic_output", "check_output_path"]


def check_output_path(path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Return ``path`` as a Path if it may be written, else raise.

    Raises
    ------
    InvalidInputError
        If the file exists and ``overwrite`` is false, if it is a directory, or if its
        folder does not exist.
    """
    path = Path(path)
    if path.is_dir():
        msg = f"{path}: is a directory, expected an output file name"
        raise InvalidInputError(msg)
    if path.exists() and not overwrite:
        msg = f"{path}: output file exists (pass overwrite=True or --overwrite to replace it)"
        raise InvalidInputError(msg)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        msg = f"{path}: output folder {folder} does not exist"
        raise InvalidInputError(msg)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, overwrite: bool = False) -> Iterator[BinaryIO]:
    """Open a temporary binary file next to ``path``; rename it to ``path`` on success.

    Parameters
    ----------
    path : str or PathLike
        Final name of the output.
    overwrite : bool, default=False
        Replace ``path`` if it exists.

    Yields
    ------
    BinaryIO
        The temporary file, opened for writing.

    Raises
    ------
    InvalidInputError
        If ``path`` exists and ``overwrite`` is false (checked before and, without
        ``overwrite``, again at the rename, which never clobbers a file that appeared
        meanwhile).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_output(out) as fh:
    ...     _ = fh.write(b"hello")
    >>> out.read_bytes()
    b'hello'
    """
    path = check_output_path(path, overwrite=overwrite)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_umask())
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)
            except FileExistsError:
                msg = f"{path}: output file exists (pass overwrite=True or --overwrite to replace it)"
                raise InvalidInputError(msg) from None
            except OSError:
                # File systems without hard links: fall back to a plain rename.
                if path.exists():
                    msg = f"{path}: output file exists (pass overwrite=True or --overwrite to replace it)"
                    raise InvalidInputError(msg) from None
                os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
