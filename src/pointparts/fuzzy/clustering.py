"""Representatives, automatic k and fuzzy clustering on a distance matrix (docs/ALGORITHM.md §5-§6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import check_int, check_option

__all__ = ["FuzzyPartition", "choose_representatives", "fuzzy_partition", "memberships"]


def choose_representatives(distances: np.ndarray, *, mode: str = "kway", max_k: int = 20,
                           limit: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Initial representatives of a component and the automatic number of parts.

    ``binary``: the two farthest points. ``kway``: the point of smallest total distance
    first, then farthest-point (max-min) picks; G(k) is the distance of the k-th pick to the
    earlier ones, and k* = argmax over 2 <= k < K_max of G(k) - G(k+1) (Katz & Tal 2003).

    Parameters
    ----------
    distances : (s, s) float
        Finite distances within the component.
    mode : {"kway", "binary"}, default="kway"
    max_k : int, default=20
        K_max, the largest number of representatives considered.
    limit : int, optional
        Keep at most this many representatives (the first picks).

    Returns
    -------
    representatives : (k,) int64
        Indices into the component.
    gaps : (K_max + 1,) float64
        G(k) for k = 0..K_max (G(0) = G(1) = inf), for inspection.

    Examples
    --------
    >>> x = np.array([0.0, 0.1, 0.2, 10.0, 10.1, 20.0, 20.1])
    >>> reps, g = choose_representatives(np.abs(x[:, None] - x[None, :]), max_k=6)
    >>> sorted(x[reps].tolist())
    [0.0, 10.0, 20.1]
    """
    check_option(mode, ("kway", "binary"), name="mode")
    s = len(distances)
    if mode == "binary":
        flat = int(np.argmax(distances))
        a, b = divmod(flat, s)
        return np.array([a, b], dtype=np.int64), np.array([np.inf, np.inf, float(distances[a, b])])
    max_k = max(2, min(check_int(max_k, name="max_k", minimum=2), s - 1))
    reps = [int(np.argmin(distances.sum(axis=1, dtype=np.float64)))]
    gaps = [np.inf, np.inf]
    nearest = distances[reps[0]].astype(np.float64)
    for _ in range(2, max_k + 1):
        nxt = int(np.argmax(nearest))
        gaps.append(float(nearest[nxt]))
        reps.append(nxt)
        np.minimum(nearest, distances[nxt], out=nearest)
    g = np.array(gaps)
    if max_k < 3:
        k = 2
    else:
        drops = g[2:max_k] - g[3 : max_k + 1]  # G(k) - G(k+1) for k = 2..K_max-1
        k = 2 + int(np.argmax(drops))
    if limit is not None:
        k = max(2, min(k, limit))
    return np.array(reps[:k], dtype=np.int64), g


def memberships(distances_to_reps: np.ndarray) -> np.ndarray:
    """Fuzzy memberships P_j(f) ∝ 1 / d(f, j), rows summing to 1 (Katz & Tal eq. 2).

    Parameters
    ----------
    distances_to_reps : (s, k) float
        Distance of every point to every cluster (its representative, or mean distance).

    Returns
    -------
    (s, k) float64
        A point at distance 0 from a cluster belongs to it with probability 1.

    Examples
    --------
    >>> memberships(np.array([[1.0, 3.0], [0.0, 2.0]])).tolist()
    [[0.75, 0.25], [1.0, 0.0]]
    """
    d = np.asarray(distances_to_reps, dtype=np.float64)
    zero = d <= 0
    with np.errstate(divide="ignore"):
        inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, d))
    rows = zero.any(axis=1)
    inv[rows] = zero[rows].astype(np.float64)
    return inv / inv.sum(axis=1, keepdims=True)


@dataclass(frozen=True)
class FuzzyPartition:
    """Result of fuzzy clustering of one component.

    Attributes
    ----------
    membership : (s, k) float64
        Probability of every point to belong to every cluster.
    representatives : (k,) int64
        Representative of every cluster (index into the component): with the stabiliser, the
        medoid of its crisp members.
    n_iter : int
        Representative-update iterations run.
    """

    membership: np.ndarray
    representatives: np.ndarray
    n_iter: int

    @property
    def n_clusters(self) -> int:
        """Number of clusters k."""
        return len(self.representatives)


def fuzzy_partition(distances: np.ndarray, representatives: np.ndarray, *, medoid_power: float = 2.0,
                    max_iter: int = 50, average_refine: bool = True) -> FuzzyPartition:
    """Fuzzy c-medoids clustering on a distance matrix (Katz & Tal 2003, §3.3).

    Alternates memberships from the representatives and representative updates
    ``REP_j = argmin_x Σ_f P_j(f)^p · A(x, f)`` until the representatives stop changing, or
    repeat; representatives that coincide merge their clusters, unless only one would be
    left, in which case the last distinct set is kept. Optionally, memberships are
    then recomputed from the mean distance to each cluster's crisp members until those stop
    changing (Katz & Tal's stabiliser).

    Parameters
    ----------
    distances : (s, s) float
        Finite symmetric distances.
    representatives : (k,) int
        Initial representatives (indices into ``distances``).
    medoid_power : float, default=2.0
        Exponent p of the memberships in the medoid update; 1 is Katz & Tal's update, 2 that
        of fuzzy c-medoids with fuzzifier 2 (less prone to pulling representatives together).
    max_iter : int, default=50
        Maximum representative iterations.
    average_refine : bool, default=True
        Apply the average-distance stabiliser.

    Returns
    -------
    FuzzyPartition

    Examples
    --------
    >>> x = np.array([0.0, 1, 2, 10, 11, 12])
    >>> fp = fuzzy_partition(np.abs(x[:, None] - x[None, :]), np.array([0, 5]))
    >>> fp.membership.argmax(axis=1).tolist(), x[fp.representatives].tolist()
    ([0, 0, 0, 1, 1, 1], [1.0, 11.0])
    """
    reps = np.asarray(representatives, dtype=np.int64)
    seen = {tuple(reps.tolist())}
    n_iter = 0
    for n_iter in range(1, max_iter + 1):  # noqa: B007
        prob = memberships(distances[:, reps])
        cost = distances @ (prob**medoid_power).astype(distances.dtype)
        new = np.argmin(cost, axis=0).astype(np.int64)
        _, first = np.unique(new, return_index=True)
        if len(first) < 2:
            break  # all representatives would coincide: keep the last distinct set
        new = new[np.sort(first)]  # coinciding representatives merge their clusters
        key = tuple(new.tolist())
        if np.array_equal(new, reps) or key in seen:
            reps = new
            break
        seen.add(key)
        reps = new
    prob = memberships(distances[:, reps])
    if average_refine and len(reps) > 1:
        crisp = prob.argmax(axis=1)
        for _ in range(10):
            onehot = np.zeros((len(distances), len(reps)), dtype=distances.dtype)
            onehot[np.arange(len(distances)), crisp] = 1
            counts = onehot.sum(axis=0)
            if np.any(counts == 0):
                break
            mean_dist = (distances @ onehot) / counts
            new_prob = memberships(mean_dist)
            new_crisp = new_prob.argmax(axis=1)
            prob = new_prob
            if np.array_equal(new_crisp, crisp):
                break
            crisp = new_crisp
        crisp = prob.argmax(axis=1)
        medoids = []
        for j in range(len(reps)):
            members = np.flatnonzero(crisp == j)
            if members.size == 0:
                medoids.append(int(reps[j]))
                continue
            cost = distances[np.ix_(members, members)].sum(axis=1, dtype=np.float64)
            medoids.append(int(members[np.argmin(cost)]))
        reps = np.array(medoids, dtype=np.int64)
    return FuzzyPartition(membership=prob, representatives=reps, n_iter=n_iter)
