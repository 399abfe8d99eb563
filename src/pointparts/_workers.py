"""Forked worker processes that die with their parent (Linux): the fuzzy method's shortest paths, the
convexity method's samples built beside its grid.

The standard library forks them; what it does not do is tie a worker's life to its parent's: a
parent killed by SIGKILL (or the OOM killer) leaves its workers running, which this module
prevents with Linux's ``prctl(PR_SET_PDEATHSIG)``.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # concurrent.futures.process takes 11 ms to import; a process's start pays it
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing.connection import Connection

__all__ = ["Forked", "can_fork", "die_with_parent", "kill_workers"]

_PR_SET_PDEATHSIG = 1


def can_fork() -> bool:
    """Whether this process may fork workers: on Linux, not itself a daemonic worker (a Dask or
    ``multiprocessing.Pool`` worker may not have children), and with no other thread of work.

    A fork copies the calling thread alone, so a lock another thread holds stays locked in the
    child. The workers run numpy and scipy, whose locks (the interpreter's, the allocator's,
    logging's, OpenBLAS's thread pool) are remade after a fork; so a daemon thread (a progress
    bar's refresh, a queue's feeder) may run beside, but not a thread of the caller's own work,
    which may be inside any library, nor a call from a thread other than the main one.
    """
    others = [t for t in threading.enumerate() if t is not threading.current_thread()]
    return (sys.platform == "linux" and "fork" in multiprocessing.get_all_start_methods()
            and not multiprocessing.current_process().daemon and all(t.daemon for t in others))


def die_with_parent(parent: int) -> None:
    """Worker set-up: be killed when the parent dies (even by SIGKILL), and die at once on SIGTERM/SIGINT.

    Linux's ``prctl(PR_SET_PDEATHSIG, SIGKILL)``; a parent already gone by then ends the worker.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)


def kill_workers(pool: ProcessPoolExecutor) -> None:
    """``pool.kill_workers()`` (Python >= 3.14), or the same on the pool's process table."""
    kill = getattr(pool, "kill_workers", None)
    if kill is not None:
        kill()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, ValueError):
            process.kill()


class Forked:
    """``function(*args)`` in a forked process that dies with this one, started at once.

    :meth:`result` waits for its value, or gives None when the process failed in any way (an
    exception, a value that does not pickle, killed): the caller then does the work itself and
    meets the error, if there is one, where it can report it. Leaving the ``with`` block kills the
    process if it still runs (Ctrl-C, SIGTERM or an error here). A pipe, not a process pool: a
    pool's start, one task and its shutdown took 50-70 ms, a fork and a pipe 30 ms, of which 8 ms in
    this process (docs/PERFORMANCE.md, "Thirty-first session"). Call only where :func:`can_fork`.

    Examples
    --------
    >>> with Forked(os.getpid) as child:
    ...     child.result() != os.getpid()
    True
    """

    def __init__(self, function: Callable[..., Any], *args: Any) -> None:
        context = multiprocessing.get_context("fork")
        self._receive = self._process = None
        try:  # no pipe or no fork (file descriptors, memory, processes exhausted): no process
            self._receive, send = context.Pipe(duplex=False)
            process = context.Process(target=_send_result, args=(send, os.getpid(), function, args),
                                      daemon=True)
            try:
                with warnings.catch_warnings():  # Python >= 3.12 warns of any thread: see can_fork
                    warnings.filterwarnings("ignore", "This process .* is multi-threaded, use of fork",
                                            DeprecationWarning)
                    process.start()
            finally:
                send.close()
            self._process = process
        except OSError:
            pass

    def result(self) -> Any:
        """The function's value, or None if the process ended without one (or never started)."""
        if self._process is None:
            return None
        try:
            ok, value = self._receive.recv()
        except (EOFError, OSError):
            return None
        return value if ok else None

    def __enter__(self) -> Forked:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._receive is not None:
            self._receive.close()
        if self._process is not None:
            if self._process.is_alive():
                self._process.kill()
            self._process.join()


def _send_result(send: Connection, parent: int, function: Callable[..., Any], args: tuple[Any, ...]) -> None:
    """The forked process: ``function(*args)`` sent as (True, value), or (False, None) if it raised.

    It writes to no stream, logs and warns nothing, and ends by ``os._exit``, without the interpreter's exit
    (which flushes ``sys.stderr``): a progress bar's thread in the parent may hold the lock of what
    ``sys.stderr`` writes to at the fork, and that copy of the lock is never released here.
    """
    die_with_parent(parent)
    logging.disable(logging.CRITICAL)
    warnings.simplefilter("ignore")
    try:
        value = function(*args)
    except Exception:
        send.send((False, None))
    else:
        try:
            send.send((True, value))
        except Exception:  # a value that does not pickle: the parent does the work itself
            send.send((False, None))
    finally:
        send.close()
        os._exit(0)
