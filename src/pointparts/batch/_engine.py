"""The engine of batch runs and of the benchmark: a Dask (``dask.distributed``) client.

By default a ``LocalCluster`` of one single-threaded worker process per core, each with a
memory limit; or a running cluster by its scheduler's address; or the caller's own client.
Dask is an optional extra (``pointparts[batch]``).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from ..errors import InvalidInputError, MissingDependencyError

__all__ = ["dask_client", "require_distributed", "worker_environment", "worker_name"]

log = logging.getLogger("pointparts")


def require_distributed() -> Any:
    """Import ``dask.distributed``, or raise MissingDependencyError naming the extra."""
    try:
        import distributed
    except ImportError as exc:
        msg = 'batch runs need Dask (dask.distributed): pip install "pointparts[batch]"'
        raise MissingDependencyError(msg) from exc
    return distributed


def worker_environment() -> dict[str, str]:
    """What the local cluster's workers get in their environment before they start (one BLAS thread).

    Dask's default (``distributed.nanny.pre-spawn-environ``) less ``MALLOC_TRIM_THRESHOLD_``: that
    setting hands freed memory back to the system at once, but it also fixes glibc's mmap threshold
    at 128 KiB, so that each of the method's arrays is a fresh mapping whose pages fault in again
    (2.5 times the page faults, decompositions a third slower; docs/BATCH.md).
    """
    require_distributed()
    import dask

    environ = dask.config.get("distributed.nanny.pre-spawn-environ")
    return {key: str(value) for key, value in environ.items() if key != "MALLOC_TRIM_THRESHOLD_"}


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def dask_client(*, client: Any = None, scheduler: str | None = None, workers: int | None = None,
                memory_limit: str | int = "auto", dashboard: bool = False) -> Iterator[Any]:
    """Yield a ``distributed.Client``: ``client`` itself, one to ``scheduler``, or a new local cluster.

    Parameters
    ----------
    client : distributed.Client, default=None
        Used as it is (and left open).
    scheduler : str, default=None
        Address of a running scheduler (``tcp://host:8786``).
    workers : int, default=None
        Worker processes of the local cluster (default: one per core).
    memory_limit : str or int, default="auto"
        Memory of each local worker (``"4GiB"``; "auto": the machine's memory shared equally);
        a worker past it is restarted and its task fails.
    dashboard : bool, default=False
        Start the local cluster's dashboard (on a free port) and log its address.

    Raises
    ------
    MissingDependencyError
        Without Dask.
    InvalidInputError
        If ``workers`` is not positive.
    """
    if client is not None:
        yield client
        return
    distributed = require_distributed()
    import dask

    if scheduler:
        with distributed.Client(scheduler) as remote:
            if dashboard:
                log.info("dask dashboard: %s", remote.dashboard_link)
            yield remote
        return
    n = _cores() if workers is None else workers
    if n < 1:
        msg = f"workers must be a positive number, got {workers}"
        raise InvalidInputError(msg)
    # A worker that dies (out of memory) fails its task at once instead of killing other workers
    # with it in turn; a worker is given no more tasks than its one thread runs; its statistical
    # profiler (a stack sample every 10 ms, for the dashboard) is off unless the dashboard is asked for.
    config = {"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0,
              "distributed.worker.profile.enabled": bool(dashboard),
              "distributed.nanny.pre-spawn-environ": worker_environment()}
    with _quiet_dask(), dask.config.set(config), _environment_kept():
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           memory_limit=memory_limit, silence_logs=logging.ERROR,
                                           dashboard_address=":0", scheduler_kwargs={"dashboard": dashboard})
        with cluster, distributed.Client(cluster) as local:
            if dashboard:
                log.info("dask dashboard: %s", local.dashboard_link)
            yield local


@contextlib.contextmanager
def _environment_kept() -> Iterator[None]:
    """Undo what starting a local cluster writes into this process's environment (its workers'
    ``OMP_NUM_THREADS=1``, ``PYTHONHASHSEED``, ...), so that a notebook is left as it was."""
    saved = dict(os.environ)
    try:
        yield
    finally:
        for key in set(os.environ) - set(saved):
            del os.environ[key]
        os.environ.update(saved)


@contextlib.contextmanager
def _quiet_dask() -> Iterator[None]:
    """Keep the in-process scheduler's log lines (cluster start, workers coming and going) off stderr."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def worker_name() -> str:
    """Address of the Dask worker running the caller, or host:pid outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        import socket

        return f"{socket.gethostname()}:{os.getpid()}"
