"""Write a file through a temporary sibling and rename it into place.

A writer that fails half-way leaves no partial file behind, and an existing output is
never replaced unless asked.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from ..errors import InvalidInputError

__all__ = ["atomic_output", "check_folder_writable", "check_output_path", "output_transaction"]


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


def check_folder_writable(path: str | os.PathLike) -> None:
    """Raise unless a file can be created in the folder of ``path`` (tried with a temporary file).

    Raises
    ------
    InvalidInputError
        If the folder is read-only, full or not ours.
    """
    path = Path(path)
    try:
        _Pending(path, False).discard()
    except OSError as exc:
        folder = path.parent if str(path.parent) else Path(".")
        msg = f"{path}: cannot write in folder {folder}: {exc.strerror or exc}"
        raise InvalidInputError(msg) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_EXISTS = "{}: output file exists (pass overwrite=True or --overwrite to replace it)"


class _Pending:
    """A written temporary file waiting to be given its final name.

    On Linux the temporary has no name at all (``O_TMPFILE``), so nothing is left on disk
    even when the process is killed with SIGKILL; elsewhere it is a hidden sibling.
    """

    def __init__(self, path: Path, overwrite: bool) -> None:
        self.path, self.overwrite = path, overwrite
        self.tmp: Path | None = None
        flag = getattr(os, "O_TMPFILE", 0)
        self.fd = -1
        if flag and sys.platform == "linux":
            with contextlib.suppress(OSError):  # a file system without O_TMPFILE
                self.fd = os.open(path.parent, flag | os.O_WRONLY, 0o666)
        if self.fd < 0:
            self.fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}",
                                             dir=path.parent)
            self.tmp = Path(name)
            os.chmod(self.tmp, 0o666 & ~_umask())

    def publish(self) -> None:
        """Give the file its final name (never replacing a file that appeared meanwhile without overwrite)."""
        path = self.path
        if self.tmp is None:
            if self.overwrite:
                name = Path(tempfile.mktemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}",
                                            dir=path.parent))
                self._link(name)
                os.replace(name, path)
            else:
                try:
                    self._link(path)
                except FileExistsError:
                    raise InvalidInputError(_EXISTS.format(path)) from None
            return
        if self.overwrite:
            os.replace(self.tmp, path)
            return
        try:
            os.link(self.tmp, path)
        except FileExistsError:
            raise InvalidInputError(_EXISTS.format(path)) from None
        except OSError:
            # File systems without hard links: fall back to a plain rename.
            if path.exists():
                raise InvalidInputError(_EXISTS.format(path)) from None
            os.replace(self.tmp, path)

    def _link(self, name: Path) -> None:
        """Give the nameless file a name: linkat(2) of /proc/self/fd/N with AT_SYMLINK_FOLLOW.

        (``os.link`` uses plain link(2), which does not follow the /proc link, unless a
        directory descriptor is given.)
        """
        folder = os.open(name.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.link(f"/proc/self/fd/{self.fd}", name.name, dst_dir_fd=folder, follow_symlinks=True)
        finally:
            os.close(folder)

    def discard(self) -> None:
        """Close the temporary file and remove it if it has a name."""
        with contextlib.suppress(OSError):
            os.close(self.fd)
        if self.tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                self.tmp.unlink()


_transaction: list[list[_Pending]] = []


@contextlib.contextmanager
def output_transaction() -> Iterator[list[Path]]:
    """Hold back every :func:`atomic_output` inside the block and publish them all at its end.

    Either every output of the block appears (when it ends without an exception) or none
    does (an exception, ``KeyboardInterrupt`` or ``SystemExit`` discards them all; an
    existing file given with ``overwrite`` keeps its old content). The same path given
    twice is refused.

    Yields
    ------
    list of Path
        The outputs, filled in as they are published.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with output_transaction() as done:
    ...     with atomic_output(folder / "a.txt") as fh:
    ...         _ = fh.write(b"a")
    ...     (folder / "a.txt").exists()
    False
    >>> [p.name for p in done], (folder / "a.txt").read_bytes()
    (['a.txt'], b'a')
    """
    pending: list[_Pending] = []
    done: list[Path] = []
    _transaction.append(pending)
    try:
        yield done
    except BaseException:
        _transaction.remove(pending)
        for item in pending:
            item.discard()
        raise
    _transaction.remove(pending)
    try:
        for item in pending:
            item.publish()
            done.append(item.path)
    except BaseException:
        for path in done:
            with contextlib.suppress(OSError):
                path.unlink()
        done.clear()
        raise
    finally:
        for item in pending:
            item.discard()


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, overwrite: bool = False) -> Iterator[BinaryIO]:
    """Open a temporary binary file next to ``path``; give it that name on success.

    Inside :func:`output_transaction`, the name is given when the transaction ends.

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
        meanwhile), or if a transaction already writes ``path``.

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
    pending = _transaction[-1] if _transaction else None
    if pending is not None and any(os.path.abspath(p.path) == os.path.abspath(path) for p in pending):
        msg = f"{path}: written twice in one run (give each output its own file name)"
        raise InvalidInputError(msg)
    item = _Pending(path, overwrite)
    kept = False
    try:
        with os.fdopen(item.fd, "wb", closefd=False) as fh:
            yield fh
        if pending is not None:
            pending.append(item)
            kept = True
        else:
            item.publish()
    finally:
        if not kept:
            item.discard()
