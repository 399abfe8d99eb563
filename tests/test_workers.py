"""Tests of _workers.Forked: a value from another process, None on every failure, no process left."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from pointparts._workers import Forked, can_fork

pytestmark = pytest.mark.skipif(not can_fork(), reason="forked workers are Linux-only")


def _raise() -> None:
    raise ValueError("in the child")


def _unpicklable() -> object:
    return lambda: None


def _killed() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def test_the_value_comes_from_another_process():
    with Forked(os.getpid) as child:
        assert child.result() not in (None, os.getpid())
    with Forked(np.arange, 5) as child:
        assert child.result().tolist() == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("function", [_raise, _unpicklable, _killed, lambda: os._exit(3)])
def test_a_child_that_fails_gives_none(function):
    with Forked(function) as child:
        assert child.result() is None
        process = child._process
    assert not process.is_alive()


def test_leaving_the_block_kills_a_child_still_running():
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt), Forked(time.sleep, 60) as child:
        process = child._process
        assert process.is_alive()
        raise KeyboardInterrupt
    assert not process.is_alive() and process.exitcode == -signal.SIGKILL
    assert time.monotonic() - start < 10


def test_no_fork_gives_none_and_no_error(monkeypatch):
    """A fork that fails (no memory or no process left: EAGAIN) leaves the work to the caller."""
    import multiprocessing.context

    def refused(self):
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(multiprocessing.context.ForkProcess, "start", refused)
    with Forked(os.getpid) as child:
        assert child.result() is None


@pytest.mark.parametrize("daemon", [False, True])
def test_no_fork_while_another_thread_works(daemon):
    """A fork copies the calling thread alone: beside another thread of work, or from a thread other
    than the main one, the work stays here; a daemon thread (a progress bar's) does not stop it."""
    import threading

    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=daemon)
    other.start()
    try:
        assert can_fork() == daemon
        seen = []
        caller = threading.Thread(target=lambda: seen.append(can_fork()))
        caller.start()
        caller.join()
        assert seen == [False]
    finally:
        stop.set()
        other.join()
    assert can_fork()
