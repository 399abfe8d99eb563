"""Tests of distance: the concavity test and the edge distances of eq. (1)-(3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_array

from pointparts.errors import InvalidInputError
from pointparts.graph.distance import _chord_kinks, _chord_steps, _edge_distances, edge_distances, is_concave
from pointparts.graph.neighborhood import knn_graph

RULES = ("either", "sum")
S60, C60 = np.sin(np.pi / 3), 0.5  # a normal tilted by 60 degrees: 1 - cos = 0.5


def edge_graph(n: int, edges: list[tuple[int, int]]) -> csr_array:
    rows, cols = np.array(edges).T
    return csr_array((np.ones(len(edges)), (rows, cols)), shape=(n, n))


def sphere_edges(sphere):
    points, normals = sphere
    coo = knn_graph(points, n_neighbors=10).tocoo()
    return points, normals, coo.row, coo.col


@pytest.mark.parametrize("rule", RULES)
def test_sphere_outward_normals_every_pair_convex(sphere, rule):
    points, normals, i, j = sphere_edges(sphere)
    assert not is_concave(points[i], normals[i], points[j], normals[j], rule=rule).any()
    edges = edge_distances(knn_graph(points, n_neighbors=10), points, normals, concavity=rule)
    assert edges.concave.nnz == len(i)  # every edge is stored ...
    assert not edges.concave.data.any()  # ... and none is concave


@pytest.mark.parametrize("rule", RULES)
def test_sphere_inward_normals_every_pair_concave(sphere, rule):
    points, normals, i, j = sphere_edges(sphere)
    inward = -normals
    assert is_concave(points[i], inward[i], points[j], inward[j], rule=rule).all()
    edges = edge_distances(knn_graph(points, n_neighbors=10), points, inward, concavity=rule,
                           eta_concave=1.0, eta_convex=0.1)
    assert edges.concave.data.all()
    # Every edge is concave, so its angular term uses eta_concave = 1: exactly 1 - N_i . N_j.
    coo = edges.angular.tocoo()
    cos = np.einsum("ij,ij->i", inward[coo.row], inward[coo.col])
    np.testing.assert_allclose(coo.data, 1.0 - cos, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("rule", RULES)
def test_concavity_is_symmetric(rng, rule):
    pi, pj = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    ni, nj = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    forward = is_concave(pi, ni, pj, nj, rule=rule)
    np.testing.assert_array_equal(forward, is_concave(pj, nj, pi, ni, rule=rule))
    assert 0 < forward.sum() < len(forward)  # random pairs: both outcomes occur


def test_rules_differ_across_a_crease_and_ties_are_convex():
    # p_j lies 0.05 above p_i's tangent plane (above_i = +0.05) while p_i lies 0.05 below
    # p_j's (above_j = -0.05): "either" calls the pair concave, "sum" gets 0, not > 0: convex.
    pi, ni = np.array([[0.0, 0, 0]]), np.array([[0.0, 0, 1]])
    pj, nj = np.array([[1.0, 0, 0.05]]), np.array([[0.0, 0, 1]])
    assert bool(is_concave(pi, ni, pj, nj, rule="either")[0]) is True
    assert bool(is_concave(pi, ni, pj, nj, rule="sum")[0]) is False
    # A tolerance above the offset makes the pair convex for "either" too.
    assert bool(is_concave(pi, ni, pj, nj, rule="either", tol=0.06)[0]) is False
    # Coplanar pair with equal normals: both tests are 0, a tie: convex under both rules.
    flat = np.array([[1.0, 0, 0]])
    for rule in RULES:
        assert bool(is_concave(pi, ni, flat, ni, rule=rule)[0]) is False


def test_edge_weight_of_eq1_on_a_two_edge_graph():
    # Edge 0 -> 1: flat, length 1 (ang = 0). Edge 1 -> 2: length 2, normal of 2 tilted 60
    # degrees away from 1 (a convex ridge): ang = eta_convex (1 - cos 60) = 0.1 * 0.5 = 0.05.
    # mean geod = 1.5, mean ang = 0.025, delta = 0.02:
    #   w(0, 1) = 0.02 * 1 / 1.5 + 0.98 * 0 / 0.025    = 0.0133333...
    #   w(1, 2) = 0.02 * 2 / 1.5 + 0.98 * 0.05 / 0.025 = 0.0266666... + 1.96
    points = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0]])
    normals = np.array([[0.0, 0, 1], [0, 0, 1], [S60, 0, C60]])
    edges = edge_distances(edge_graph(3, [(0, 1), (1, 2)]), points, normals)
    assert edges.weights.nnz == 2
    np.testing.assert_allclose(edges.weights[0, 1], 0.02 / 1.5, rtol=1e-12)
    np.testing.assert_allclose(edges.weights[1, 2], 0.04 / 1.5 + 1.96, rtol=1e-12)
    np.testing.assert_allclose(edges.angular[1, 2], 0.05, rtol=1e-12)
    np.testing.assert_allclose([edges.mean_geodesic, edges.mean_angular], [1.5, 0.025], rtol=1e-12)
    assert edges.concave.toarray().sum() == 0


def ridge_and_valley():
    """Two unit edges bending by 60 degrees: 0 -> 1 convex (a ridge), 2 -> 3 concave (a valley)."""
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 5, 0], [1, 5, 0]])
    normals = np.array([[0.0, 0, 1], [S60, 0, C60], [0, 0, 1], [-S60, 0, C60]])
    return edge_graph(4, [(0, 1), (2, 3)]), points, normals


def test_eta_concave_and_eta_convex_scale_the_angular_term():
    graph, points, normals = ridge_and_valley()
    # Defaults: ang = [0.1 * 0.5, 1.0 * 0.5] = [0.05, 0.5], mean 0.275, mean geod 1:
    #   w(0, 1) = 0.02 + 0.98 * 0.05 / 0.275,  w(2, 3) = 0.02 + 0.98 * 0.5 / 0.275.
    edges = edge_distances(graph, points, normals)
    np.testing.assert_array_equal(edges.concave.toarray()[[0, 2], [1, 3]], [False, True])
    np.testing.assert_allclose([edges.angular[0, 1], edges.angular[2, 3]], [0.05, 0.5], rtol=1e-12)
    np.testing.assert_allclose([edges.weights[0, 1], edges.weights[2, 3]],
                               [0.02 + 0.98 * 0.05 / 0.275, 0.02 + 0.98 * 0.5 / 0.275], rtol=1e-12)
    # Equal etas: the ridge and the valley cost the same.
    same = edge_distances(graph, points, normals, eta_convex=1.0, eta_concave=1.0)
    np.testing.assert_allclose(same.weights[0, 1], same.weights[2, 3], rtol=1e-12)
    np.testing.assert_allclose(same.weights[0, 1], 1.0, rtol=1e-12)  # 0.02 + 0.98 * 0.5 / 0.5
    # eta_convex = 0: the ridge costs only its geodesic term.
    free = edge_distances(graph, points, normals, eta_convex=0.0)
    np.testing.assert_allclose([free.weights[0, 1], free.weights[2, 3]], [0.02, 0.02 + 0.98 * 2.0],
                               rtol=1e-12)
    # Doubling eta_concave doubles the valley's angular term and leaves the ridge's alone.
    steep = edge_distances(graph, points, normals, eta_concave=2.0)
    np.testing.assert_allclose([steep.angular[0, 1], steep.angular[2, 3]], [0.05, 1.0], rtol=1e-12)
    assert steep.weights[2, 3] / steep.weights[0, 1] > edges.weights[2, 3] / edges.weights[0, 1]


def test_delta_one_is_pure_euclidean_length():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [3, 0, 0]])
    normals = np.array([[0.0, 0, 1], [0, 0, 1], [-S60, 0, C60]])
    edges = edge_distances(edge_graph(3, [(0, 1), (1, 2)]), points, normals, delta=1.0)
    np.testing.assert_allclose([edges.weights[0, 1], edges.weights[1, 2]], [1 / 1.5, 2 / 1.5], rtol=1e-12)


def test_all_weights_strictly_positive(sphere, flat_plane):
    points, normals = sphere
    graph = knn_graph(points, n_neighbors=8)
    assert np.all(edge_distances(graph, points, normals).weights.data > 0)
    # A flat plane with delta = 0: every term is zero, the floor keeps every edge.
    p, n = flat_plane.points, flat_plane.normals
    flat = edge_distances(knn_graph(p, n_neighbors=6), p, n, delta=0.0)
    assert flat.weights.nnz == len(p) * 6
    assert np.all(flat.weights.data > 0)
    # Coincident points with equal normals: zero length and zero angle, still positive.
    twin = edge_distances(edge_graph(2, [(0, 1), (1, 0)]), np.zeros((2, 3)), np.tile([0.0, 0, 1], (2, 1)))
    assert twin.weights.nnz == 2 and np.all(twin.weights.data > 0)


def test_inputs_not_modified(sphere):
    points, normals = sphere  # read-only arrays: any write would raise
    edge_distances(knn_graph(points, n_neighbors=5), points, normals)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(delta=1.5), r"delta must be a finite number in \[0.0, 1.0\], got 1.5"),
        (dict(delta=-0.1), "delta must be"),
        (dict(delta="big"), "delta must be a number"),
        (dict(eta_convex=-1.0), "eta_convex must be"),
        (dict(eta_concave=float("nan")), "eta_concave must be"),
        (dict(concavity="both"), r"concavity must be one of 'either', 'sum', got 'both'"),
    ],
)
def test_bad_options(kwargs, match):
    graph, points, normals = ridge_and_valley()
    with pytest.raises(InvalidInputError, match=match):
        edge_distances(graph, points, normals, **kwargs)


def test_bad_arrays():
    graph, points, normals = ridge_and_valley()
    with pytest.raises(InvalidInputError, match=r"normals must have one row per point \(4\), got 3"):
        edge_distances(graph, points, normals[:3])
    zero = normals.copy()
    zero[2] = 0.0
    with pytest.raises(InvalidInputError, match="normals has 1 zero-length rows, first at index 2"):
        edge_distances(graph, points, zero)
    with pytest.raises(InvalidInputError, match=r"points must have shape \(n, 3\), got \(4, 2\)"):
        edge_distances(graph, points[:, :2], normals)


def test_is_concave_bad_rule():
    p = np.zeros((1, 3))
    with pytest.raises(InvalidInputError, match="concavity must be one of 'either', 'sum', got 'max'"):
        is_concave(p, p, p, p, rule="max")


def test_surface_variation_lengthens_the_angular_term_of_rough_pairs():
    # ridge_and_valley: ang = 0.05 (convex ridge) and 0.5 (concave valley). sigma = 0.1, 0.3 on
    # the ridge's ends and 0 on the valley's, gamma = 2: the ridge's term becomes
    # 0.05 * (1 + 2 * (0.1 + 0.3) / 2) = 0.07, the valley's stays 0.5; their mean is 0.285.
    graph, points, normals = ridge_and_valley()
    edges = edge_distances(graph, points, normals, variation=np.array([0.1, 0.3, 0.0, 0.0]),
                           variation_weight=2.0)
    np.testing.assert_allclose(edges.weights[0, 1], 0.02 + 0.98 * 0.07 / 0.285, rtol=1e-12)
    np.testing.assert_allclose(edges.weights[2, 3], 0.02 + 0.98 * 0.5 / 0.285, rtol=1e-12)
    np.testing.assert_allclose([edges.angular[0, 1], edges.angular[2, 3]], [0.05, 0.5], rtol=1e-12)
    plain = edge_distances(graph, points, normals, variation=np.zeros(4), variation_weight=2.0)
    default = edge_distances(graph, points, normals)
    np.testing.assert_array_equal(plain.weights.toarray(), default.weights.toarray())


def test_colour_term_adds_the_colour_difference():
    # A flat line of unit edges (no angular term); colours black, black, red: col = 0 and 1,
    # mean 0.5, epsilon = 0.5: w(0, 1) = 0.02 * 1 / 1 = 0.02, w(1, 2) = 0.02 + 0.5 * 1 / 0.5 = 1.02.
    points = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    normals = np.tile([0.0, 0, 1], (3, 1))
    colors = np.array([[0.0, 0, 0], [0, 0, 0], [1, 0, 0]])
    edges = edge_distances(edge_graph(3, [(0, 1), (1, 2)]), points, normals, colors=colors, color_weight=0.5)
    np.testing.assert_allclose([edges.weights[0, 1], edges.weights[1, 2]], [0.02, 1.02], rtol=1e-12)
    with pytest.raises(InvalidInputError, match="color_weight > 0 needs a colour per point"):
        edge_distances(edge_graph(3, [(0, 1)]), points, normals, color_weight=0.5)
    with pytest.raises(InvalidInputError, match="variation_weight > 0 needs a surface variation"):
        edge_distances(edge_graph(3, [(0, 1)]), points, normals, variation_weight=1.0)


def _profile(segments: list[tuple[tuple[float, float], tuple[float, float], tuple[float, float]]],
             spacing: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``spacing`` along a polyline in the x-z plane, two rows deep in y.

    Every segment is (start, end, outward normal), each an (x, z) pair.
    """
    points, normals = [], []
    for start, end, normal in segments:
        a, b = np.array(start), np.array(end)
        count = max(int(round(np.linalg.norm(b - a) / spacing)), 1)
        for t in np.arange(count) / count:
            x, z = a + t * (b - a)
            for y in (0.0, spacing):
                points.append((x, y, z))
                normals.append((normal[0], 0.0, normal[1]))
    return np.array(points), np.array(normals)


def _kink(points, normals, a, b, **kwargs) -> float:
    """The kink between the points nearest a and b, read on every point unless told."""
    index = np.array([int(np.argmin(np.linalg.norm(points - p, axis=1))) for p in (a, b)])
    kwargs.setdefault("points_per_sample", None)
    return float(_chord_kinks(edge_graph(2, [(0, 1), (1, 0)]), index, points, normals, **kwargs)[0, 1])


def test_chord_kinks_see_a_step_narrower_than_the_samples():
    """Floor, a riser 0.02 high, a raised floor: the two samples' normals are parallel, the step is not."""
    points, normals = _profile([((0.0, 0.0), (0.5, 0.0), (0.0, 1.0)), ((0.5, 0.0), (0.5, 0.02), (-1.0, 0.0)),
                                ((0.5, 0.02), (1.0, 0.02), (0.0, 1.0))])
    assert _kink(points, normals, (0.45, 0, 0), (0.55, 0, 0.02)) == pytest.approx(1.0)  # the concave corner
    assert _kink(points, normals, (0.1, 0, 0), (0.2, 0, 0)) == 0.0  # flat floor
    # Seen from below (normals flipped) the top corner of the riser is the concave one.
    assert _kink(points, -normals, (0.45, 0, 0), (0.55, 0, 0.02)) == pytest.approx(1.0)
    down, down_n = _profile([((0.0, 0.02), (0.5, 0.02), (0.0, 1.0)), ((0.5, 0.02), (0.5, 0.0), (1.0, 0.0)),
                             ((0.5, 0.0), (1.0, 0.0), (0.0, 1.0))])
    assert _kink(down, down_n, (0.45, 0, 0.02), (0.55, 0, 0)) == pytest.approx(1.0)  # its foot is concave
    ridge, ridge_n = _profile([((0.0, 0.0), (0.5, 0.0), (0.0, 1.0)), ((0.5, 0.0), (0.5, -0.3), (1.0, 0.0))])
    assert _kink(ridge, ridge_n, (0.45, 0, 0), (0.5, 0, -0.05)) == 0.0  # a convex edge: no kink


def test_chord_kinks_below_the_floor_count_zero():
    """A 30-degree concave bend: 1 - cos 30 = 0.134, counted by a floor of 0.1, not by 0.3."""
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    points, normals = _profile([((0.0, 0.0), (0.5, 0.0), (0.0, 1.0)),
                                ((0.5, 0.0), (0.5 + 0.5 * c, 0.5 * s), (-s, c))])
    a, b = (0.45, 0, 0), (0.5 + 0.05 * c, 0, 0.05 * s)
    assert _kink(points, normals, a, b, floor=0.1) == pytest.approx(1.0 - c)
    assert _kink(points, normals, a, b, floor=0.3) == 0.0


def test_a_kink_makes_the_edge_concave_and_lengthens_it():
    """Two samples with parallel normals: angular term 0, convex; with a kink of 1 it is concave and 1."""
    points = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    normals = np.array([[0.0, 0, 1], [0.0, 0, 1]])
    graph = edge_graph(2, [(0, 1), (1, 0)])
    plain = _edge_distances(graph, points, normals, delta=0.5)
    kinked = _edge_distances(graph, points, normals, delta=0.5, kinks=graph.copy())
    assert plain.angular[0, 1] == 0.0 and not plain.concave[0, 1]
    assert kinked.angular[0, 1] == 1.0 and kinked.concave[0, 1]
    assert kinked.weights[0, 1] == pytest.approx(0.5 + 0.5)  # both terms at their mean


def test_chord_steps_are_the_sine_of_a_chords_tilt_out_of_its_ends_tangent_plane():
    """A shoulder whose riser was not seen: parallel normals, the chord dropping 0.3 over 0.4 (sine 0.6).

    Flat edges and chords tilted less than the floor count 0, and so does a chord across a thin
    wall, whose two normals are opposite (the two sides of one wall are no step).
    """
    points = np.array([[0.0, 0, 0], [0.4, 0, 0], [0.8, 0, -0.3], [0.8, 0, -0.31], [1.2, 0, -0.4]])
    up = [0.0, 0, 1]
    normals = np.array([up, up, up, [0.0, 0, -1], up])
    graph = edge_graph(5, [(0, 1), (1, 2), (2, 3), (2, 4), (1, 0), (2, 1)])
    steps = _chord_steps(graph, points, normals, points, floor=0.5).toarray()
    assert steps[1, 2] == pytest.approx(0.6) and steps[2, 1] == pytest.approx(0.6)
    assert steps[0, 1] == 0.0  # along the flat run
    assert steps[2, 3] == 0.0  # through a wall 0.01 thick: opposite normals
    tilt = 0.1 / np.hypot(0.4, 0.1)  # 0.243
    assert steps[2, 4] == 0.0
    assert _chord_steps(graph, points, normals, points, floor=0.2)[2, 4] == pytest.approx(tilt)


def test_chord_steps_read_the_offset_between_the_samples_centres():
    """A sample lifted 0.3 off a plane by depth noise, its centre (the mean of its neighbours) on it.

    Read between the samples, the chord of 0.5 leaves the plane by a sine of 0.6; between the
    centres there is no offset, so no step. A true step keeps its offset between the centres.
    """
    samples = np.array([[0.0, 0, 0], [0.4, 0, 0.3]])
    normals = np.tile([0.0, 0, 1], (2, 1))
    graph = edge_graph(2, [(0, 1), (1, 0)])
    assert _chord_steps(graph, samples, normals, samples)[0, 1] == pytest.approx(0.6)
    on_plane = samples * [1.0, 1.0, 0.0]
    assert _chord_steps(graph, samples, normals, on_plane)[0, 1] == 0.0
    assert _chord_steps(graph, on_plane, normals, samples)[0, 1] == pytest.approx(0.3 / 0.4)


def test_a_step_makes_its_edge_a_concave_kink_of_that_size():
    """The pipeline hands the steps to the edge distances as kinks: angular term 0.6, concave."""
    points = np.array([[0.0, 0, 0], [0.4, 0, -0.3]])
    normals = np.array([[0.0, 0, 1], [0.0, 0, 1]])
    graph = edge_graph(2, [(0, 1), (1, 0)])
    edges = _edge_distances(graph, points, normals, kinks=_chord_steps(graph, points, normals, points))
    assert edges.angular[0, 1] == pytest.approx(0.6) and edges.concave[0, 1]


def test_chord_kinks_ignore_a_convex_edge_under_depth_noise():
    """Across a convex 90-degree edge, noise lifts the side's point 0.001 above the top's plane.

    The "either" test calls the pair concave (1 - N . N' = 1); the "sum" test, which the kinks
    use, weighs that against the 0.01 the top's point lies outside the side's plane: convex.
    """
    points = np.array([[0.49, 0.0, 0.0], [0.5, 0.0, 0.001]])  # on the top, on the side
    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    assert is_concave(points[:1], normals[:1], points[1:], normals[1:], rule="either")[0]
    assert _kink(points, normals, points[0], points[1]) == 0.0


def test_chord_kinks_of_a_dense_cloud_read_twenty_points_per_sample():
    """A step 0.02 high under 40 samples 0.025 apart, sampled every 0.001 (2,040 points, 51 a sample).

    The chords are snapped to a random 800 of the points (with the samples'): the edge over the
    step still sees its concave corner, and the flat edges see none.
    """
    points, normals = _profile([((0.0, 0.0), (0.5, 0.0), (0.0, 1.0)), ((0.5, 0.0), (0.5, 0.02), (-1.0, 0.0)),
                                ((0.5, 0.02), (1.0, 0.02), (0.0, 1.0))], spacing=0.001)
    at = 0.0125 + 0.025 * np.arange(40)
    on_floor = np.column_stack([at, np.zeros(40), 0.02 * (at > 0.5)])
    index = np.array([int(np.argmin(np.linalg.norm(points - p, axis=1))) for p in on_floor])
    chain = edge_graph(40, [(i, i + 1) for i in range(39)] + [(i + 1, i) for i in range(39)])
    kinks = _chord_kinks(chain, index, points, normals).toarray()
    assert len(points) > 20 * 40
    assert kinks[19, 20] == pytest.approx(1.0)  # from x = 0.4875 to 0.5125, over the step
    assert np.count_nonzero(kinks) == 2  # that edge, both ways


def test_chord_kinks_ignore_normals_that_flip_sign_on_one_plane():
    """Two points of the plane z = 0 (one lifted 0.0002 by noise) whose normals disagree in sign.

    A mesh's flipped faces or a sheet of no thickness give such pairs; the "sum" term (0.0004)
    is 4 % of their distance, so they are no crease (a kink of 2 before). Two faces of a slot
    0.01 wide that face each other are one.
    """
    sheet = np.array([[0.49, 0.0, 0.0], [0.5, 0.0, 0.0002]])
    flipped = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    assert is_concave(sheet[:1], flipped[:1], sheet[1:], flipped[1:], rule="sum")[0]
    assert _kink(sheet, flipped, sheet[0], sheet[1]) == 0.0
    slot = np.array([[0.49, 0.0, 0.0], [0.5, 0.0, 0.01]])  # the floor and the ceiling of a slot
    assert _kink(slot, flipped, slot[0], slot[1]) == pytest.approx(2.0)
