"""The readers' memory guard: a declared size is checked against the bytes present before allocating.

A file header can declare any count or shape; a reader that allocates what the header says
before looking at the data can be made to ask for terabytes by a file of a few hundred
bytes. Every reader therefore calls :func:`check_declared` with the least number of bytes the
declared contents need (for compressed data: the most the bytes present can expand to,
from the compression format's maximum ratio) before allocating, and :func:`check_budget` for
what it will hold in memory in the end, which must fit the machine.
"""

from __future__ import annotations

import os

from ..errors import FileFormatError

__all__ = ["DEFLATE_MAX_RATIO", "LAZ_MAX_RATIO", "LZF_MAX_RATIO", "check_budget", "check_declared",
           "memory_budget"]

DEFLATE_MAX_RATIO = 1032
"""Most bytes that one byte of a deflate stream (zip, NPZ) expands to (RFC 1951: 258 bytes per
two-bit code at best)."""

LZF_MAX_RATIO = 132
"""Most bytes that one byte of an LZF stream expands to (a 2-byte back reference copies at most
264 bytes)."""


LAZ_MAX_RATIO = 1000
"""Most bytes of points that one byte of LAZ data is taken to expand to: far beyond what LASzip
reaches on real scans (5 to 15 times), so only a lying point count is refused."""


def memory_budget() -> int:
    """Bytes a reader may allocate for one file: the machine's physical memory.

    ``POINTPARTS_MAX_READ_BYTES`` lowers it (used by the tests and benchmarks).

    Examples
    --------
    >>> memory_budget() > 0
    True
    """
    env = os.environ.get("POINTPARTS_MAX_READ_BYTES", "").strip()
    if env.isdigit():
        return int(env)
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # not a POSIX system
        return 1 << 34


def _size(n: int) -> str:
    for unit, scale in (("TB", 1 << 40), ("GB", 1 << 30), ("MB", 1 << 20), ("KB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


def check_declared(name: str, what: str, needed: int, present: int) -> None:
    """Raise unless ``present`` bytes can hold the ``needed`` bytes that ``what`` declares.

    Parameters
    ----------
    name : str
        File name for the message.
    what : str
        What declares the size, e.g. ``"the PLY header's 1000000000000 vertex rows"``.
    needed : int
        Least number of bytes the declared contents take.
    present : int
        Bytes of data actually there (for compressed data: the most they expand to).

    Examples
    --------
    >>> check_declared("a.ply", "the header's 10 rows", 120, 120)
    >>> check_declared("a", "n rows", 10**13, 120)
    Traceback (most recent call last):
    ...
    pointparts.errors.FileFormatError: a: n rows need at least 9.09 TB but the file holds 120 bytes of data
    """
    if needed > present:
        msg = f"{name}: {what} need at least {_size(needed)} but the file holds {_size(present)} of data"
        raise FileFormatError(msg)
    check_budget(name, what, needed)


def check_budget(name: str, what: str, needed: int) -> None:
    """Raise if ``needed`` bytes exceed :func:`memory_budget`.

    Examples
    --------
    >>> check_budget("a.npz", "'points'", 24)
    """
    budget = memory_budget()
    if needed > budget:
        msg = (f"{name}: {what} would take {_size(needed)} of memory, more than this machine's "
               f"{_size(budget)}")
        raise FileFormatError(msg)
