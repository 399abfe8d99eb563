"""Tests of fuzzy: representatives and G(k), memberships, fuzzy c-medoids clustering."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import datasets
from pointparts.errors import InvalidInputError
from pointparts.fuzzy.clustering import choose_representatives, fuzzy_partition, memberships
from pointparts.fuzzy.simplify import simplify
from pointparts.graph.distance import edge_distances
from pointparts.graph.geodesic import geodesic_distances
from pointparts.graph.neighborhood import delaunay_graph


def line_distances(x) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.abs(x[:, None] - x[None, :])


def blobs(rng, centres, per_blob=20, scale=0.3) -> tuple[np.ndarray, np.ndarray]:
    """Euclidean distance matrix of Gaussian blobs in the plane, and the blob of every point."""
    centres = np.asarray(centres, dtype=float)
    points = np.vstack([c + rng.normal(scale=scale, size=(per_blob, 2)) for c in centres])
    dist = np.linalg.norm(points[:, None] - points[None], axis=2)
    return dist, np.repeat(np.arange(len(centres)), per_blob)


# ----------------------------------------------------------------------------- G(k) on the cross


def cross_distances(random_state: int):
    """The base-set distance matrix of ``datasets.cross()`` built the way ``decompose`` builds it."""
    shape = datasets.cross(random_state=random_state)  # default 8000 points, random motion
    centred = shape.points - shape.points.mean(axis=0)
    local = centred / np.linalg.norm(centred, axis=1).max()
    base = simplify(local, n_base=3000)
    bp, bn = local[base.indices], shape.normals[base.indices]
    edges = edge_distances(delaunay_graph(bp, bn, n_neighbors=22), bp, bn)
    return geodesic_distances(edges.weights), shape.labels[base.indices]


@pytest.mark.parametrize("random_state", [
    0,
    pytest.param(1, marks=pytest.mark.xfail(strict=True, reason=(
        "cross seed 1: G(k) picks 4. One Delaunay edge across the centre/arm_-y crease runs along the "
        "crease with both one-sided tests slightly negative (-0.002, -0.0018) although the normals differ "
        "by 70 degrees, so it is judged convex (eta 0.1): that arm's tip is 6.5 from the centre instead "
        "of ~28 and the 5th pick is lost"))),
])
@pytest.mark.slow
def test_gk_picks_five_on_the_cross(random_state):
    dist, truth = cross_distances(random_state)
    assert np.isfinite(dist).all()
    reps, gaps = choose_representatives(dist, mode="kway")
    assert len(reps) == 5
    # The picks are the centre (smallest total distance) and one point on every arm.
    assert truth[reps[0]] == 0
    assert sorted(truth[reps].tolist()) == [0, 1, 2, 3, 4]
    # G(5) is the clear knee: the four arm tips are far, the 6th pick is close.
    assert gaps[5] > 5 * gaps[6]


# ----------------------------------------------------------------------------- representatives


def test_three_clusters_on_a_line():
    # Clusters {0, 0.1, 0.2}, {10, 10.1}, {20, 20.1}: the medoid is 10 (smallest total
    # distance), then the farthest point 20.1, then 0.0 (10 from the medoid, 20.1 from 20.1);
    # the 4th pick is 0.2, 0.2 from 0.0, the farthest from all three. Largest drop G(3) - G(4):
    # G = [inf, inf, 10.1, 10.0, 0.2, ...], so k = 3.
    x = np.array([0.0, 0.1, 0.2, 10.0, 10.1, 20.0, 20.1])
    reps, gaps = choose_representatives(line_distances(x), max_k=6)
    assert x[reps].tolist() == [10.0, 20.1, 0.0]
    assert gaps[:2].tolist() == [np.inf, np.inf]
    np.testing.assert_allclose(gaps[2:5], [10.1, 10.0, 0.2], rtol=1e-12)


def test_five_blobs_give_five(rng):
    dist, blob = blobs(rng, [[0, 0], [10, 0], [0, 10], [-10, 0], [0, -10]])
    reps, _ = choose_representatives(dist)
    assert len(reps) == 5
    assert sorted(blob[reps].tolist()) == [0, 1, 2, 3, 4]
    assert blob[reps[0]] == 0  # the central blob holds the medoid


def test_limit_caps_the_number_of_representatives(rng):
    dist, blob = blobs(rng, [[0, 0], [10, 0], [0, 10], [-10, 0], [0, -10]])
    reps, _ = choose_representatives(dist, limit=3)
    assert len(reps) == 3
    np.testing.assert_array_equal(reps, choose_representatives(dist)[0][:3])  # the first picks


def test_small_component_gives_two():
    # s = 4: K_max is capped at s - 1 = 3, and only k = 2 can be chosen.
    reps, gaps = choose_representatives(line_distances([0.0, 1.0, 2.0, 7.0]))
    assert len(reps) == 2
    assert len(gaps) == 4


def test_binary_mode_picks_the_farthest_pair(rng):
    points = rng.normal(size=(40, 3))
    dist = np.linalg.norm(points[:, None] - points[None], axis=2)
    reps, gaps = choose_representatives(dist, mode="binary")
    a, b = np.unravel_index(np.argmax(dist), dist.shape)
    assert sorted(reps.tolist()) == sorted([int(a), int(b)])
    assert gaps[-1] == dist.max()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(mode="ternary"), "mode must be one of 'kway', 'binary', got 'ternary'"),
        (dict(max_k=1), "max_k must be at least 2, got 1"),
        (dict(max_k=3.0), "max_k must be an integer, got 3.0"),
    ],
)
def test_choose_representatives_errors(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        choose_representatives(line_distances([0.0, 1.0, 5.0, 6.0]), **kwargs)


# ----------------------------------------------------------------------------- memberships


def test_memberships_inverse_distance_rows_sum_to_one(rng):
    d = rng.uniform(0.1, 10.0, size=(50, 4))
    prob = memberships(d)
    np.testing.assert_allclose(prob.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    # P_j ∝ 1 / d_j: P_j * d_j is the same for every j in a row.
    np.testing.assert_allclose(prob * d, np.repeat((prob * d)[:, :1], 4, axis=1), rtol=1e-12)
    np.testing.assert_allclose(memberships(np.array([[1.0, 3.0]])), [[0.75, 0.25]], rtol=1e-12)


def test_memberships_zero_and_infinite_distance():
    prob = memberships(np.array([
        [0.0, 2.0, 5.0],      # on a representative: probability 1
        [0.0, 0.0, 1.0],      # on two (coincident) representatives: shared equally (pinned)
        [1.0, np.inf, 1.0],   # another piece: probability 0
    ]))
    np.testing.assert_allclose(prob, [[1, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5]], rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- fuzzy clustering


@pytest.mark.parametrize("start", [[0, 9], [4, 5], [1, 2]])
def test_fuzzy_partition_recovers_two_separated_clusters(start):
    x = np.r_[np.arange(5.0), 100.0 + np.arange(5.0)]
    fp = fuzzy_partition(line_distances(x), np.array(start))
    assert fp.n_clusters == 2
    crisp = fp.membership.argmax(axis=1)
    np.testing.assert_array_equal(crisp, np.repeat([0, 1], 5) if crisp[0] == 0 else np.repeat([1, 0], 5))
    np.testing.assert_allclose(fp.membership.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.all(fp.membership.max(axis=1) > 0.9)  # far apart: confident memberships
    assert 1 <= fp.n_iter <= 50


def test_fuzzy_partition_medoids_of_two_clusters():
    # From one representative in each cluster, they move to the cluster middles (x = 2, 102).
    x = np.r_[np.arange(5.0), 100.0 + np.arange(5.0)]
    fp = fuzzy_partition(line_distances(x), np.array([0, 9]))
    assert x[fp.representatives].tolist() == [2.0, 102.0]


def test_fuzzy_partition_representatives_lie_in_their_clusters():
    x = np.r_[np.arange(5.0), 100.0 + np.arange(5.0)]
    fp = fuzzy_partition(line_distances(x), np.array([0, 4]))
    crisp = fp.membership.argmax(axis=1)
    np.testing.assert_array_equal(crisp[fp.representatives], np.arange(fp.n_clusters))


@pytest.mark.parametrize("start", [[0, 1, 2], [0, 4, 9], [5, 6, 7, 8]])
def test_fuzzy_partition_representatives_stay_distinct(start):
    # Two clusters, more starting representatives than clusters: whatever happens to the extra
    # ones, the result never has two equal representatives nor more clusters than it started with.
    x = np.r_[np.arange(5.0), 100.0 + np.arange(5.0)]
    fp = fuzzy_partition(line_distances(x), np.array(start))
    assert len(np.unique(fp.representatives)) == fp.n_clusters <= len(start)
    assert fp.membership.shape == (10, fp.n_clusters)
    np.testing.assert_allclose(fp.membership.sum(axis=1), 1.0, rtol=0, atol=1e-12)


def test_fuzzy_partition_three_blobs_without_refinement(rng):
    dist, blob = blobs(rng, [[0, 0], [20, 0], [0, 20]], per_blob=15)
    fp = fuzzy_partition(dist, np.array([0, 15, 30]), average_refine=False, medoid_power=1.0)
    np.testing.assert_array_equal(fp.membership.argmax(axis=1), blob)
    np.testing.assert_array_equal(blob[fp.representatives], [0, 1, 2])
