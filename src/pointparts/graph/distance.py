"""Edge distances: the paper's geodesic and angular terms with the concavity test (docs/ALGORITHM.md §4).

Also the kinks that a sparse graph's edges step over (:func:`_chord_kinks`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_array
from scipy.spatial import cKDTree

from .._validation import check_float, check_normals, check_option, check_points, query_threads
from ..errors import InvalidInputError
from ..sampling import random_subset

__all__ = ["EdgeDistances", "edge_distances", "is_concave"]


def is_concave(points_i: np.ndarray, normals_i: np.ndarray, points_j: np.ndarray, normals_j: np.ndarray,
               *, tol: float | np.ndarray = 0.0, rule: str = "either") -> np.ndarray:
    """Symmetric concavity test of point pairs.

    With outward normals the surface bends away from a convex pair (each point lies below
    the other's tangent plane) and towards a concave one. ``rule="sum"`` is the test of
    docs/ALGORITHM.md §4, ``(p_j - p_i) . (N_i - N_j) > tol``, the sum of the two one-sided tests;
    ``rule="either"`` (default) calls the pair concave when either point lies above the
    other's tangent plane, ``max((p_j - p_i) . N_i, (p_i - p_j) . N_j) > tol``. Across a
    crease the two one-sided tests can disagree and their sum can come out convex, letting a
    shortest path slip through the crease; "either" closes those leaks. Both are symmetric
    in i and j and agree on spheres.

    Parameters
    ----------
    points_i, points_j : (e, 3) float64
    normals_i, normals_j : (e, 3) float64
        Unit outward normals.
    tol : float or (e,) float64, default=0
        Tolerance τ_c, one for all pairs or one per pair; flat pairs count as convex.
    rule : {"either", "sum"}, default="either"

    Returns
    -------
    (e,) bool

    Examples
    --------
    >>> p = np.array([[1.0, 0, 0]]); q = np.array([[0.0, 1, 0]])
    >>> bool(is_concave(p, p, q, q)[0]), bool(is_concave(p, -p, q, -q)[0])
    (False, True)
    """
    check_option(rule, ("either", "sum"), name="concavity")
    d = points_j - points_i
    above_i = np.einsum("ij,ij->i", d, normals_i)
    above_j = -np.einsum("ij,ij->i", d, normals_j)
    if rule == "sum":
        return above_i + above_j > tol
    return np.maximum(above_i, above_j) > tol


@dataclass(frozen=True)
class EdgeDistances:
    """Distances along the edges of a neighbourhood graph.

    Attributes
    ----------
    weights : (m, m) csr_array
        Edge distance w(i, j) of the paper's eq. (1), on the graph's edges.
    angular : (m, m) csr_array
        Angular term η · (1 - N_i · N_j) of eq. (3) on the same edges.
    concave : (m, m) csr_array of bool
        True on concave edges.
    mean_geodesic, mean_angular : float
        Averages over all edges used to normalise the two terms.
    """

    weights: csr_array
    angular: csr_array
    concave: csr_array
    mean_geodesic: float
    mean_angular: float


def edge_distances(graph: csr_array, points: np.ndarray, normals: np.ndarray, *, delta: float = 0.02,
                   eta_convex: float = 0.1, eta_concave: float = 1.0, tol: float = 0.0,
                   concavity: str = "either", variation: np.ndarray | None = None,
                   variation_weight: float = 0.0, colors: np.ndarray | None = None,
                   color_weight: float = 0.0) -> EdgeDistances:
    """Weight the edges of ``graph`` by the paper's eq. (1)-(3), with its surface-variation and colour terms.

    ``w(i, j) = δ · geod(i, j) / mean(geod) + (1 - δ) · ang'(i, j) / mean(ang')
    + ε · col(i, j) / mean(col)``, with ``geod = ||p_i - p_j||``, ``ang = η · (1 - N_i · N_j)``
    (η = ``eta_concave`` on concave pairs and ``eta_convex`` on convex ones),
    ``ang' = ang · (1 + γ · (σ_i + σ_j) / 2)`` with σ the surface variation (the term the
    paper's abstract names; docs/ALGORITHM.md A4) and ``col = ||c_i - c_j||`` (the colour the
    paper's future work names). γ = ``variation_weight`` and ε = ``color_weight`` are 0 by
    default: the paper's distance.

    Parameters
    ----------
    graph : (m, m) csr_array
        Neighbourhood graph; its stored entries are the edges (values are ignored).
    points : (m, 3) float64
    normals : (m, 3) float64
        Unit outward normals.
    delta : float, default=0.02
        Weight δ of the geodesic term.
    eta_convex, eta_concave : float, default=0.1, 1.0
        Angular scale η for convex and concave pairs.
    tol : float, default=0
        Concavity tolerance τ_c of :func:`is_concave`.
    concavity : {"either", "sum"}, default="either"
        Rule of :func:`is_concave`.
    variation : (m,) float64, optional
        Surface variation of every point (:func:`pointparts.normals.surface_variation`);
        needed when ``variation_weight > 0``.
    variation_weight : float, default=0
        γ: how much a rough neighbourhood (a feature line) lengthens the angular term.
    colors : (m, 3) float64, optional
        Colours in [0, 1]; needed when ``color_weight > 0``.
    color_weight : float, default=0
        ε: weight of the colour term.

    Returns
    -------
    EdgeDistances

    References
    ----------
    .. [1] S. Katz and A. Tal, "Hierarchical mesh decomposition using fuzzy clustering and
       cuts", ACM Transactions on Graphics 22(3), 2003.
    .. [2] H. Laga, H. Takahashi, S. Saito, M. Nakajima, "A multiscale decomposition of
       point-sampled 3D objects", IPSJ SIG Technical Report 2005-CG-119, 2005.

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [1, 0, 0]])
    >>> nrm = np.array([[0.0, 0, 1], [0, 0, 1]])
    >>> g = csr_array(np.array([[0.0, 1], [1, 0]]))
    >>> edge_distances(g, pts, nrm, delta=0.5).weights.toarray().tolist()
    [[0.0, 0.5], [0.5, 0.0]]
    """
    points = check_points(points)
    normals = check_normals(normals, len(points))
    delta = check_float(delta, name="delta", low=0.0, high=1.0)
    eta_convex = check_float(eta_convex, name="eta_convex", low=0.0)
    eta_concave = check_float(eta_concave, name="eta_concave", low=0.0)
    variation_weight = check_float(variation_weight, name="variation_weight", low=0.0)
    color_weight = check_float(color_weight, name="color_weight", low=0.0)
    if variation_weight > 0 and (variation is None or np.shape(variation) != (len(points),)):
        msg = f"variation_weight > 0 needs a surface variation per point, shape ({len(points)},)"
        raise InvalidInputError(msg)
    if color_weight > 0 and (colors is None or np.shape(colors) != (len(points), 3)):
        msg = f"color_weight > 0 needs a colour per point, shape ({len(points)}, 3)"
        raise InvalidInputError(msg)
    return _edge_distances(graph, points, normals, delta=delta, eta_convex=eta_convex,
                           eta_concave=eta_concave, tol=tol, concavity=concavity, variation=variation,
                           variation_weight=variation_weight, colors=colors, color_weight=color_weight)


_KINK_TILT = 0.05
"""A kink's pair is concave when its "sum" term exceeds this fraction of its distance: two points of one
plane whose normals disagree in sign (a mesh's flipped faces, a sheet of no thickness) are no crease."""


def _chord_kinks(graph: csr_array, index: np.ndarray, points: np.ndarray, normals: np.ndarray, *,
                floor: float = 0.3, points_per_sample: int | None = 20) -> csr_array:
    """The sharpest concave kink of the surface along every edge of a graph of samples.

    Each edge's chord, from ``points[index[a]]`` to ``points[index[b]]``, is walked in steps
    of about half the points' spacing; every step is snapped to its nearest point (of at most
    ``points_per_sample`` points a sample, so that a denser cloud is read at the same scale), and the
    kink between consecutive points is their angular distance ``1 - N · N'`` where the pair is
    concave by the "sum" rule of :func:`is_concave` by more than ``_KINK_TILT`` of their
    distance (two points of one plane whose normals disagree in sign, a mesh's flipped faces,
    are no crease), 0 where it is convex (the "either" rule,
    which one noisy point above the other's tangent plane satisfies, turns a sharp convex edge
    of a noisy scan into a kink). A step narrower than the samples' spacing (a shaft's
    shoulder) turns a concave and a convex corner between two samples whose own normals are
    parallel; the kinks still see its concave corner. Kinks below ``floor`` count as 0, so that
    a bend spread over many points adds nothing (sharp facets of a noisy mesh still count: a
    sixth of the edges of psb's bust 302).

    Parameters
    ----------
    graph : (s, s) csr_array
        Graph of the samples; its stored entries are the edges.
    index : (s,) int64
        Point of every sample.
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit outward normals of the points.
    floor : float, default=0.3
        Smallest kink counted (0.3: a corner of about 45 degrees).
    points_per_sample : int or None, default=20
        The chords are snapped to at most this many points per sample (a fixed random subset
        of the points, with every sample's own point), so that the kinks see the surface at
        the same scale whatever the cloud's density; None: every point.

    Returns
    -------
    (s, s) csr_array
        The largest kink along every edge of ``graph`` (explicit zeros where there is none).

    Examples
    --------
    >>> x = np.linspace(0.0, 1.0, 11)
    >>> floor_pts = np.column_stack([x, np.zeros(11), np.zeros(11)])  # the floor z = 0 ...
    >>> wall_pts = np.column_stack([np.ones(10), np.zeros(10), x[1:]])  # ... and a wall x = 1
    >>> pts = np.vstack([floor_pts, wall_pts])
    >>> nrm = np.vstack([np.tile([0.0, 0, 1], (11, 1)), np.tile([-1.0, 0, 0], (10, 1))])
    >>> g = csr_array(([1.0, 1.0], ([0, 1], [1, 0])), shape=(2, 2))
    >>> _chord_kinks(g, np.array([5, 15]), pts, nrm).toarray().tolist()  # across the concave corner
    [[0.0, 1.0], [1.0, 0.0]]
    """
    coo = csr_array(graph).tocoo()
    # A chord and its reverse meet the same points: walk each unordered pair once.
    low = np.minimum(coo.row, coo.col).astype(np.int64)
    high = np.maximum(coo.row, coo.col).astype(np.int64)
    pair, edge_pair = np.unique(low * graph.shape[0] + high, return_inverse=True)
    start, end = index[pair // graph.shape[0]], index[pair % graph.shape[0]]
    read = np.arange(len(points))
    if points_per_sample is not None and len(points) > points_per_sample * len(index):
        drawn = random_subset(points, points_per_sample * len(index), np.random.default_rng(0))
        read = np.union1d(drawn, index)
    steps = max(2, int(2.0 * np.sqrt(len(read) / max(len(index), 1))))
    t = np.linspace(0.0, 1.0, steps + 1)
    chord = points[start][:, None, :] + t[None, :, None] * (points[end] - points[start])[:, None, :]
    near = cKDTree(points[read]).query(chord.reshape(-1, 3), workers=query_threads())[1]
    near = read[near.reshape(len(start), steps + 1)]
    near[:, 0], near[:, -1] = start, end
    a, b = near[:, :-1].ravel(), near[:, 1:].ravel()
    tilt = _KINK_TILT * np.linalg.norm(points[b] - points[a], axis=1)
    kink, _ = _angular_distances(points, normals, a, b, eta_convex=0.0, tol=tilt, concavity="sum")
    kink = np.where(kink >= floor, kink, 0.0).reshape(len(start), steps).max(axis=1)
    return csr_array((kink[edge_pair], (coo.row, coo.col)), shape=graph.shape)


_STEP_PARALLEL = 0.9
"""The normals of a step's two ends agree to this cosine (about 25 degrees): the two sides of a thin
wall, whose normals are opposite, are crossed along their normal too and are no step."""


def _chord_steps(graph: csr_array, points: np.ndarray, normals: np.ndarray, centres: np.ndarray, *,
                 floor: float = 0.5) -> csr_array:
    """How far every edge of a graph of samples leaves the tangent plane of its two ends, where it is a step.

    The step of edge (a, b) is ``|(c_b - c_a) · n| / |p_b - p_a|``: the offset between the two
    samples' centres ``c`` along ``n``, the mean of their unit normals, over the length of the
    chord between the samples ``p``. It counts where the normals agree (``n_a · n_b`` at least
    :data:`_STEP_PARALLEL`) and the step is at least ``floor``, else 0. On a smooth surface the
    chord between neighbouring samples lies nearly in their tangent plane. Across a shoulder seen
    from its larger side (a shaft's step seen from above) the riser is hidden: the two surfaces it
    joins have parallel normals and no crease between them, and the chord runs along the normals
    instead. The centres (the pipeline's: each sample's mean of its nearest points, 64 at 20
    points a sample) keep depth noise, which moves every point along its own ray, out of the offset.

    Parameters
    ----------
    graph : (s, s) csr_array
        Graph of the samples; its stored entries are the edges.
    points : (s, 3) float64
        The samples.
    normals : (s, 3) float64
        Unit normals of the samples, oriented alike (two that point apart make no step).
    centres : (s, 3) float64
        A point of each sample's tangent plane less noisy than the sample (the sample itself will do).
    floor : float, default=0.5
        Smallest step counted (0.5: a chord tilted 30 degrees out of the tangent plane).

    Returns
    -------
    (s, s) csr_array
        The step of every edge of ``graph`` (explicit zeros where there is none).

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, -1.0]])  # a flat run, then a drop
    >>> nrm = np.tile([0.0, 0, 1], (3, 1))
    >>> g = csr_array(([1.0, 1.0], ([0, 1], [1, 2])), shape=(3, 3))
    >>> np.round(_chord_steps(g, pts, nrm, pts).toarray(), 3).tolist()
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.707], [0.0, 0.0, 0.0]]
    """
    coo = csr_array(graph).tocoo()
    first, second = normals[coo.row], normals[coo.col]
    mean = first + second
    mean /= np.maximum(np.linalg.norm(mean, axis=1), 1e-12)[:, None]
    offset = np.abs(np.einsum("ij,ij->i", centres[coo.col] - centres[coo.row], mean))
    step = offset / np.maximum(np.linalg.norm(points[coo.col] - points[coo.row], axis=1), 1e-12)
    counted = (step >= floor) & (np.einsum("ij,ij->i", first, second) >= _STEP_PARALLEL)
    return csr_array((np.where(counted, step, 0.0), (coo.row, coo.col)), shape=graph.shape)


def _angular_distances(points: np.ndarray, normals: np.ndarray, i: np.ndarray, j: np.ndarray, *,
                       eta_convex: float = 0.1, eta_concave: float = 1.0, tol: float | np.ndarray = 0.0,
                       concavity: str = "either") -> tuple[np.ndarray, np.ndarray]:
    """Angular term (e,) of :func:`edge_distances` on the edges i[e] -> j[e]; also which are concave (e,)."""
    concave = is_concave(points[i], normals[i], points[j], normals[j], tol=tol, rule=concavity)
    cos = np.clip(np.einsum("ij,ij->i", normals[i], normals[j]), -1.0, 1.0)
    return np.where(concave, eta_concave, eta_convex) * (1.0 - cos), concave


def _edge_distances(graph: csr_array, points: np.ndarray, normals: np.ndarray, *, delta: float = 0.02,
                    eta_convex: float = 0.1, eta_concave: float = 1.0, tol: float = 0.0,
                    concavity: str = "either", variation: np.ndarray | None = None,
                    variation_weight: float = 0.0, colors: np.ndarray | None = None,
                    color_weight: float = 0.0, kinks: csr_array | None = None) -> EdgeDistances:
    """:func:`edge_distances` of valid arrays (the pipelines' entry: no checks, no copies).

    ``kinks`` (on the graph's edges, :func:`_chord_kinks`): an edge whose kink is larger than
    its angular term takes the kink as its angular term and counts as concave.
    """
    coo = csr_array(graph).tocoo()
    i, j = coo.row, coo.col
    geod = np.linalg.norm(points[j] - points[i], axis=1)
    ang, concave = _angular_distances(points, normals, i, j, eta_convex=eta_convex, eta_concave=eta_concave,
                                      tol=tol, concavity=concavity)
    if kinks is not None:
        kink = np.asarray(csr_array(kinks)[i, j]).ravel()
        concave = concave | (kink > ang)
        ang = np.maximum(ang, kink)
    mean_geod = float(geod.mean()) if geod.size else 1.0
    mean_ang = float(ang.mean()) if ang.size else 0.0
    weight = delta * geod / max(mean_geod, 1e-300)
    rough = ang
    if variation_weight > 0:
        rough = ang * (1.0 + variation_weight * 0.5 * (variation[i] + variation[j]))
    mean_rough = float(rough.mean()) if rough.size else 0.0
    if mean_rough > 0:
        weight = weight + (1.0 - delta) * rough / mean_rough
    if color_weight > 0:
        col = np.linalg.norm(np.asarray(colors, dtype=np.float64)[j] - colors[i], axis=1)
        mean_col = float(col.mean()) if col.size else 0.0
        if mean_col > 0:
            weight = weight + color_weight * col / mean_col
    # Shortest-path routines drop zero entries: keep every edge strictly positive.
    weight = np.maximum(weight, 1e-9 * max(float(weight.mean()) if weight.size else 1.0, 1e-300))
    shape = graph.shape

    def on_edges(values: np.ndarray) -> csr_array:
        return csr_array((values, (i, j)), shape=shape)

    return EdgeDistances(weights=on_edges(weight), angular=on_edges(ang), concave=on_edges(concave),
                         mean_geodesic=mean_geod, mean_angular=mean_ang)
