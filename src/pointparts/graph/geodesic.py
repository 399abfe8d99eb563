"""All-pairs shortest-path distances on the weighted neighbourhood graph (docs/ALGORITHM.md §4)."""

from __future__ import annotations

import multiprocessing
import os

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from .._workers import can_fork, die_with_parent, kill_workers
from ..errors import InvalidInputError
from .neighborhood import connected_parts, symmetrize

__all__ = ["geodesic_distances"]

_ROWS_PER_CHUNK = 512
_MIN_ROWS_PER_JOB = 1000


def _shortest_paths(graph: csr_array, sources: np.ndarray, dtype: type) -> np.ndarray:
    out = np.empty((len(sources), graph.shape[0]), dtype=dtype)
    for start in range(0, len(sources), _ROWS_PER_CHUNK):
        chunk = sources[start : start + _ROWS_PER_CHUNK]
        out[start : start + len(chunk)] = dijkstra(graph, directed=True, indices=chunk)
    return out


def _n_workers(n_jobs: int | None, n_rows: int) -> int:
    """Worker processes to use: forked processes on Linux only, and only for big enough jobs.

    A daemonic process (a Dask or ``multiprocessing.Pool`` worker) may not have children: serial.
    """
    if n_jobs is None or n_jobs == 1 or not can_fork():
        return 1
    wanted = (os.cpu_count() or 1) if n_jobs < 0 else n_jobs
    return max(1, min(wanted, n_rows // _MIN_ROWS_PER_JOB))


def _all_rows(graph: csr_array, sources: np.ndarray, dtype: type, n_jobs: int | None) -> np.ndarray:
    workers = _n_workers(n_jobs, len(sources))
    if workers == 1:
        return _shortest_paths(graph, sources, dtype)
    from concurrent.futures import ProcessPoolExecutor  # 11 ms to import: only for the pool

    parts = np.array_split(sources, workers)
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=die_with_parent, initargs=(os.getpid(),))
    try:
        rows = list(pool.map(_shortest_paths, [graph] * workers, parts, [dtype] * workers))
    except BaseException:
        # Ctrl-C, SIGTERM or an error: the workers stop now, not after their rows (a worker that
        # dies, e.g. of the OOM killer, makes map raise BrokenProcessPool instead of hanging).
        kill_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return np.vstack(rows)


def geodesic_distances(graph: csr_array, *, dtype: type = np.float32, n_jobs: int | None = 1) -> np.ndarray:
    """Shortest-path distances between all nodes, symmetrised by the minimum.

    ``A[i, j] = min(d(i -> j), d(j -> i))`` over the directed graph (the paper's A). Where
    neither direction has a path although i and j are in the same connected piece of the
    undirected graph, the undirected distance is used; pairs in different pieces are +inf.

    Parameters
    ----------
    graph : (m, m) csr_array
        Directed graph with positive edge weights.
    dtype : numpy dtype, default=float32
        Precision of the result (float32 halves the memory of the m x m matrix).
    n_jobs : int or None, default=1
        Processes sharing the Dijkstra runs (-1: one per core). Forked worker processes are
        used on Linux only; elsewhere, in a daemonic process (a Dask or pool worker) and for
        fewer than 2000 nodes, the work stays serial.
        The result does not depend on it.

    Returns
    -------
    (m, m) ndarray
        Symmetric, zero on the diagonal.

    Raises
    ------
    InvalidInputError
        If the graph is not square or an edge weight is negative.

    Examples
    --------
    >>> g = csr_array(np.array([[0, 1.0, 0], [0, 0, 2.0], [0, 0, 0]]))
    >>> geodesic_distances(g, dtype=np.float64).tolist()
    [[0.0, 1.0, 3.0], [1.0, 0.0, 2.0], [3.0, 2.0, 0.0]]
    """
    graph = csr_array(graph)
    if graph.ndim != 2 or graph.shape[0] != graph.shape[1]:
        msg = f"graph must be a square matrix, got shape {graph.shape}"
        raise InvalidInputError(msg)
    if graph.nnz and (graph.data < 0).any():
        msg = "graph edge weights must be non-negative"
        raise InvalidInputError(msg)
    m = graph.shape[0]
    dist = _all_rows(graph, np.arange(m), dtype, n_jobs)
    np.minimum(dist, dist.T, out=dist)
    _, part = connected_parts(graph)
    missing = ~np.isfinite(dist)
    missing &= part[:, None] == part[None, :]
    if missing.any():
        rows = np.flatnonzero(missing.any(axis=1))
        undirected = _shortest_paths(symmetrize(graph), rows, dtype)
        dist[rows] = np.where(missing[rows], undirected, dist[rows])
        np.minimum(dist, dist.T, out=dist)
    return dist
