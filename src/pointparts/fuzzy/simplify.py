"""Progressive simplification into a base set with its patch map (docs/ALGORITHM.md §2)."""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from .._validation import check_int, check_points

__all__ = ["BaseSet", "simplify"]


@dataclass(frozen=True)
class BaseSet:
    """A simplified point set.

    Attributes
    ----------
    indices : (m,) int64
        Input indices of the base points (each base point is an input point, so it keeps
        its original position and normal).
    patch : (n,) int64
        For every input point, the base point (index into ``indices``) it was collapsed into.
    """

    indices: np.ndarray
    patch: np.ndarray

    @property
    def size(self) -> int:
        """Number of base points m."""
        return len(self.indices)


def _cluster_stats(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centroid, direction of largest spread and surface variation of a cluster."""
    centroid = pts.mean(axis=0)
    centred = pts - centroid
    evals, evecs = np.linalg.eigh(centred.T @ centred)
    total = evals.sum()
    variation = float(evals[0] / total) if total > 0 else 0.0
    return centroid, evecs[:, 2], variation


def simplify(points: np.ndarray, *, n_base: int = 3000, variation_weight: float = 3.0) -> BaseSet:
    """Simplify a cloud to ``n_base`` points by hierarchical clustering (Pauly et al. 2002).

    The cluster of highest priority — its point count times ``1 + variation_weight · σ``,
    σ being its surface variation, so curved regions keep more points — is split by the
    plane through its centroid orthogonal to its direction of largest spread, until there
    are ``n_base`` clusters. Each cluster is represented by its member nearest to its
    centroid; every member's patch is that representative.

    Parameters
    ----------
    points : (n, 3) float64
    n_base : int, default=3000
        Size of the base set; nothing is simplified when n <= n_base.
    variation_weight : float, default=3.0
        How much surface variation raises a cluster's priority (0: by size alone).

    Returns
    -------
    BaseSet

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> base = simplify(rng.random((1000, 3)), n_base=50)
    >>> base.size, base.patch.shape, bool(np.all(base.patch[base.indices] == np.arange(50)))
    (50, (1000,), True)
    """
    points = check_points(points)
    n_base = check_int(n_base, name="n_base", minimum=1)
    return _simplify(points, n_base, variation_weight)


def _simplify(points: np.ndarray, n_base: int, variation_weight: float = 3.0) -> BaseSet:
    """:func:`simplify` of valid points (the pipeline's entry: no checks, no copies)."""
    n = len(points)
    if n <= n_base:
        return BaseSet(indices=np.arange(n, dtype=np.int64), patch=np.arange(n, dtype=np.int64))

    heap: list[tuple[float, int, np.ndarray, np.ndarray, np.ndarray]] = []
    counter = 0

    def push(members: np.ndarray) -> None:
        nonlocal counter
        pts = points[members]
        centroid, axis, variation = _cluster_stats(pts)
        priority = len(members) * (1.0 + variation_weight * variation) if len(members) > 1 else 0.0
        heapq.heappush(heap, (-priority, counter, members, centroid, axis))
        counter += 1

    push(np.arange(n))
    while len(heap) < n_base:
        neg_priority, _, members, centroid, axis = heapq.heappop(heap)
        side = (points[members] - centroid) @ axis > 0
        if side.all() or not side.any():
            # All members project on one side (coincident points): split by order instead.
            side = np.zeros(len(members), dtype=bool)
            side[len(members) // 2 :] = True
        push(members[side])
        push(members[~side])

    indices = np.empty(len(heap), dtype=np.int64)
    patch = np.empty(n, dtype=np.int64)
    # Order base points by their smallest member so the result does not depend on heap order.
    clusters = sorted((item[2] for item in heap), key=lambda m: int(m.min()))
    for b, members in enumerate(clusters):
        pts = points[members]
        nearest = np.argmin(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))
        indices[b] = members[nearest]
        patch[members] = b
    return BaseSet(indices=indices, patch=patch)
