"""Tests of pointparts.convexity.merge and the convexity pipeline: pieces, merges, the part tree, parts."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy.cluster.vq import kmeans2
from scipy.sparse import csr_array

import pointparts.normals as normals_module
from pointparts import ConvexityOptions, PartDecomposer, datasets, decompose
from pointparts._validation import thread_count
from pointparts._workers import can_fork
from pointparts.convexity import MergeRule, convexity_decomposition, merge_pieces, over_segment
from pointparts.convexity._pipeline import _medoid, _Neighbours
from pointparts.convexity.merge import (
    MergeTree,
    _plus_plus_start,
    _smallest_splits_first,
    piece_leaves,
    reassign_by_sight,
    tree_from_merges,
)
from pointparts.errors import InvalidInputError, NotClosedError, PointpartsWarning
from pointparts.evaluation import rand_index_error
from pointparts.result import relabel_sequential

FAST = dict(n_samples=500, resolution=64)


def _chain(n: int) -> csr_array:
    g = csr_array((np.ones(n - 1), (np.arange(n - 1), np.arange(1, n))), shape=(n, n))
    return csr_array(g + g.T)


def _halves_joined() -> tuple[csr_array, csr_array, csr_array]:
    """Two halves of nine samples on a chain (0–8 and 9–17): the chain, which joins them by the one
    edge 8–9; a 3 × 3 band of edges from 6–8 to 9–11 (one direction; 8–9 among them); and the chain
    with the band, which joins them by nine edges."""
    narrow = _chain(18)
    rows, cols = np.meshgrid([6, 7, 8], [9, 10, 11], indexing="ij")
    band = csr_array((np.ones(9), (rows.ravel(), cols.ravel())), shape=(18, 18))
    return narrow, band, csr_array(((narrow + band + band.T) > 0).astype(float))


def test_over_segment_follows_visibility_blocks():
    vis = np.kron(np.eye(3, dtype=bool), np.ones((6, 6), bool))
    dist = np.abs(np.subtract.outer(np.arange(18.0), np.arange(18.0)))
    pieces = over_segment(vis, dist, _chain(18), n_pieces=3)
    assert rand_index_error(pieces, np.repeat([0, 1, 2], 6)) == 0.0


@pytest.mark.parametrize("s, k", [(40, 3), (700, 12), (2500, 24)])
def test_plus_plus_start_draws_scipys_centres(s, k):
    rng = np.random.default_rng(s)
    vectors = rng.normal(size=(s, k))
    vectors /= np.linalg.norm(vectors, axis=1, keepdims=True)
    for seed in rng.integers(2**31 - 1, size=5):
        ours = kmeans2(vectors, _plus_plus_start(vectors, k, int(seed)), minit="matrix")
        theirs = kmeans2(vectors, k, minit="++", seed=int(seed))
        assert np.array_equal(ours[0], theirs[0]) and np.array_equal(ours[1], theirs[1])


def test_piece_leaves_undo_the_last_merges():
    pieces = np.array([0, 0, 1, 2, 3])
    merges = np.array([[1, 2], [0, 4], [3, 5]])  # clusters 4 = {1, 2}, 5 = {0, 1, 2}, 6 = all
    tree = MergeTree(merges=merges, convexity=np.ones(7), crease=np.zeros(3), n_auto=1)

    def parts(k):
        parent, _, cluster = tree_from_merges(tree, 4, k)
        return relabel_sequential(piece_leaves(merges, 4, parent, cluster)[pieces]).tolist()

    assert parts(4) == [0, 0, 1, 2, 3]
    assert parts(3) == [0, 0, 1, 1, 2]
    assert parts(2) == [0, 0, 0, 0, 1]
    assert parts(1) == [0, 0, 0, 0, 0]


def test_size_order_splits_off_the_smallest_cluster_first():
    """Pieces of 10, 10, 1 and 10 samples; merged {0, 1} after {2, 3}, then everything (all allowed).

    With three parts the score order undoes the last merge made, {0, 1}, cutting 100 pairs of
    samples apart; the size order undoes {2, 3} (10 pairs). Coarser levels are the same.
    """
    pieces = np.repeat([0, 1, 2, 3], [10, 10, 1, 10])
    merges = np.array([[2, 3], [0, 1], [4, 5]])  # clusters 4 = {2, 3}, 5 = {0, 1}, 6 = all
    tree = MergeTree(merges=merges, convexity=np.array([1, 1, 1, 1, 0.95, 0.98, 0.93]),
                     crease=np.array([0.01, 0.02, 0.03]), n_auto=1)
    by_size = _smallest_splits_first(tree, np.array([10.0, 10, 1, 10, 11, 20, 31]))

    def parts(t, k):
        parent, _, cluster = tree_from_merges(t, 4, k)
        return relabel_sequential(piece_leaves(t.merges, 4, parent, cluster)[pieces])

    assert rand_index_error(parts(tree, 3), np.repeat([0, 1, 2], [10, 10, 11])) == 0.0
    assert rand_index_error(parts(by_size, 3), np.repeat([0, 1, 2], [20, 1, 10])) == 0.0
    for k in (1, 2, 4):
        assert rand_index_error(parts(by_size, k), parts(tree, k)) == 0.0
    # Every cluster keeps its convexity and every merge its crease under the new numbering.
    assert by_size.merges.tolist() == [[0, 1], [2, 3], [5, 4]]
    assert by_size.convexity.tolist() == [1, 1, 1, 1, 0.98, 0.95, 0.93]
    assert by_size.crease.tolist() == [0.02, 0.01, 0.03]


def test_size_order_merges_a_small_piece_first_below_the_automatic_count():
    """Pieces A, B of 20 samples and C of 2 in a chain A - B - C; 75 % of the A-B pairs see each
    other, 65 % of the B-C pairs; τ = 1 allows no merge, so three parts are automatic.

    For two parts the score order joins A and B (0.75 > 0.65), 400 pairs; the size order weighs
    the doubt by the pairs joined: (1 - 0.75) · 400^0.25 = 1.118 against (1 - 0.65) · 40^0.25 =
    0.880, and joins C to B (40 pairs).
    """
    sizes = [20, 20, 2]
    pieces = np.repeat([0, 1, 2], sizes)
    start = np.cumsum([0, *sizes])
    vis = np.zeros((42, 42), dtype=bool)
    for a in range(3):
        vis[start[a]:start[a + 1], start[a]:start[a + 1]] = True
    rng = np.random.default_rng(0)
    for (a, b), seen in (((0, 1), 300), ((1, 2), 26)):
        block = np.zeros(sizes[a] * sizes[b], dtype=bool)
        block[rng.permutation(block.size)[:seen]] = True
        vis[start[a]:start[a + 1], start[b]:start[b + 1]] = block.reshape(sizes[a], sizes[b])
    vis |= vis.T
    graph = _chain(42)
    rule = dict(tau=1.0, crease_free=0.0, crease_free_ratio=None)
    trees = {order: merge_pieces(pieces, vis, graph, 0.0 * graph, MergeRule(**rule, split_order=order))
             for order in ("score", "size")}
    assert trees["score"].n_auto == trees["size"].n_auto == 3
    assert trees["score"].merges[0].tolist() == [0, 1]
    assert trees["size"].merges[0].tolist() == [1, 2]
    assert trees["size"].merges[1].tolist() == [0, 3]


def test_a_carved_scan_orders_its_forced_merges_by_score(dumbbell, flat_plane, monkeypatch):
    """The merges past the automatic count weigh the sizes on a closed cloud, not on a carved one,
    only a carved one with its normals given skips the thickness test across a wide boundary, and
    only a closed one asks a crease-free merge for a wide boundary."""
    from pointparts.convexity import _pipeline

    powers = []

    def recording(*args, **kwargs):
        powers.append((args[4].size_power, args[4].wide_neck, args[4].crease_free_width))
        return merge_pieces(*args, **kwargs)

    monkeypatch.setattr(_pipeline, "merge_pieces", recording)
    convexity_decomposition(dumbbell.points, dumbbell.normals, **FAST, n_runs=1)
    dome = flat_plane.points.copy()
    dome[:, 2] = -0.4 * (dome[:, :2] ** 2).sum(axis=1)
    carved = convexity_decomposition(dome, flat_plane.normals, **FAST, n_runs=1)
    assert carved.params["occupancy"].startswith("carved from")
    unoriented = decompose(dome, method=ConvexityOptions(**FAST, n_runs=1))  # estimated normals: no wide neck
    assert unoriented.params["occupancy"].startswith("carved from")
    width = ConvexityOptions().crease_free_width
    assert powers == [(MergeRule().size_power, None, width), (0.0, ConvexityOptions().wide_neck, None),
                      (0.0, None, None)]
    assert MergeRule().size_power > 0 and ConvexityOptions().wide_neck is not None and width is not None


def test_size_order_leaves_the_automatic_parts_alone(dumbbell):
    """The split order changes only the levels finer than the automatic count."""
    options = {order: ConvexityOptions(**FAST, split_order=order) for order in ("score", "size")}
    runs = {order: convexity_decomposition(dumbbell.points, dumbbell.normals, options[order], random_state=0)
            for order in options}
    assert np.array_equal(runs["score"].labels, runs["size"].labels)
    assert runs["size"].n_parts == 3


def test_medoid_is_the_labelling_nearest_the_others_in_rand_index():
    # Two labellings agree, one splits across them: the medoid is one of the two.
    runs = [np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1]), np.array([1, 1, 0, 0])]
    assert _medoid(runs) in (0, 2)
    rng = np.random.default_rng(4)
    for _ in range(5):
        runs = [rng.integers(0, int(rng.integers(2, 6)), 200) for _ in range(7)]
        spread = [sum(rand_index_error(a, b) for b in runs) for a in runs]
        assert _medoid(runs) == int(np.argmin(spread))


def test_merge_stops_at_a_concave_crease_even_when_convex():
    """Everything sees everything, but a crease separates pieces {0,1} from {2,3}."""
    vis = np.ones((8, 8), bool)
    graph = _chain(8)
    crease = csr_array((np.array([0.9, 0.9]), (np.array([3, 4]), np.array([4, 3]))), shape=(8, 8))
    tree = merge_pieces(np.repeat([0, 1, 2, 3], 2), vis, graph, crease, MergeRule(kappa=0.1, measure="union"))
    assert tree.n_auto == 2
    # The merge across the crease comes last.
    assert sorted(tree.merges[-1].tolist()) == [4, 5]
    assert tree.crease[-1] == pytest.approx(0.9)
    # Without the crease cue the whole thing is one convex part.
    assert merge_pieces(np.repeat([0, 1, 2, 3], 2), vis, graph, crease, MergeRule(kappa=1.0)).n_auto == 1


def test_a_crease_between_crumpled_pieces_that_all_see_each_other_is_a_wrinkle():
    """A crease of 0.9 between {0,1,2,3} and {4,5,6,7}, every pair visible, every other edge creased 0.1.

    The surface creases everywhere (a chin, the folds of a neck) and the union is convex: one
    part. The same crease between smooth sides is a step (a shaft's shoulder), and with one
    blind pair of 16 between the halves (0.9375 visible, under ``wrinkle_visibility`` = 0.98)
    the crease counts again.
    """
    pieces = np.repeat([0, 1, 2, 3], 2)
    rows = np.arange(7)
    crumpled = csr_array((np.where(rows == 3, 0.9, 0.1), (rows, rows + 1)), shape=(8, 8))
    crumpled = csr_array(crumpled + crumpled.T)
    step = csr_array((np.array([0.9, 0.9]), (np.array([3, 4]), np.array([4, 3]))), shape=(8, 8))
    rule = MergeRule(kappa=0.1)
    vis = np.ones((8, 8), bool)
    assert merge_pieces(pieces, vis, _chain(8), crumpled, rule).n_auto == 1
    assert merge_pieces(pieces, vis, _chain(8), step, rule).n_auto == 2
    blind = MergeRule(kappa=0.1, wrinkle_visibility=None)
    assert merge_pieces(pieces, vis, _chain(8), crumpled, blind).n_auto == 2
    vis[0, 7] = vis[7, 0] = False
    assert merge_pieces(pieces, vis, _chain(8), crumpled, rule).n_auto == 2
    lower = MergeRule(kappa=0.1, wrinkle_visibility=0.9)
    assert merge_pieces(pieces, vis, _chain(8), crumpled, lower).n_auto == 1
    with pytest.raises(InvalidInputError, match="wrinkle_visibility"):
        MergeRule(wrinkle_visibility=1.5)


def test_a_boundary_as_creased_as_its_faceted_sides_is_crease_free():
    """Two sides of a wall in sight only over its rim (one pair of 16), every edge inside each creased 0.03.

    Their boundary's crease, 0.05, is above ``crease_free`` (0.02) but below three times the
    crease inside them, or than three times ``crease_free`` where that is less (0.06): with
    ``crease_free_ratio=3`` they are one part. Smooth sides with the same boundary crease (a
    real, if faint, crease between two smooth parts) stay apart.
    """
    blind = np.kron(np.eye(2, dtype=bool), np.ones((4, 4), bool))
    blind[3, 4] = blind[4, 3] = True
    two = np.repeat([0, 1], 4)
    rows = np.array([0, 1, 2, 4, 5, 6, 3])
    values = np.array([0.03] * 6 + [0.05])
    faceted = csr_array((values, (rows, rows + 1)), shape=(8, 8))
    faceted = csr_array(faceted + faceted.T)
    smooth = csr_array((np.array([0.05, 0.05]), (np.array([3, 4]), np.array([4, 3]))), shape=(8, 8))
    assert merge_pieces(two, blind, _chain(8), faceted, MergeRule(crease_free_ratio=None)).n_auto == 2
    assert merge_pieces(two, blind, _chain(8), faceted, MergeRule(crease_free_ratio=1.5)).n_auto == 2
    tree = merge_pieces(two, blind, _chain(8), faceted, MergeRule(crease_free_ratio=3.0))
    assert tree.n_auto == 1 and tree.crease[0] == pytest.approx(0.05)
    assert merge_pieces(two, blind, _chain(8), smooth, MergeRule(crease_free_ratio=3.0)).n_auto == 2
    # Noise creases every edge (0.1 inside, 0.08 on the boundary): the threshold stops at 3 x 0.02.
    noisy = csr_array((np.array([0.1] * 6 + [0.08]), (rows, rows + 1)), shape=(8, 8))
    noisy = csr_array(noisy + noisy.T)
    assert merge_pieces(two, blind, _chain(8), noisy, MergeRule(crease_free_ratio=3.0)).n_auto == 2


def test_a_crease_free_merge_needs_its_two_sides_to_see_each_other():
    """Two halves of four samples joined along an uncreased edge, each convex.

    Blind to each other (a hinge between a temple and a frame), they are crease free and merge
    without a floor, and stay apart with ``crease_free_visibility=0.1`` (the default is 0.05).
    With 2 of their 16 pairs in sight (0.125, two sides of a wall over its rim) they merge
    again; at a floor of 0.2 they do not.
    """
    blind = np.kron(np.eye(2, dtype=bool), np.ones((4, 4), bool))
    two = np.repeat([0, 1], 4)
    smooth = csr_array((8, 8))
    assert merge_pieces(two, blind, _chain(8), smooth, MergeRule(crease_free_visibility=None)).n_auto == 1
    floor = MergeRule(crease_free_visibility=0.1)
    assert merge_pieces(two, blind, _chain(8), smooth, floor).n_auto == 2
    rim = blind.copy()
    rim[[3, 2], [4, 5]] = rim[[4, 5], [3, 2]] = True
    assert merge_pieces(two, rim, _chain(8), smooth, floor).n_auto == 1
    assert merge_pieces(two, rim, _chain(8), smooth, MergeRule(crease_free_visibility=0.2)).n_auto == 2
    with pytest.raises(InvalidInputError, match="crease_free_visibility"):
        MergeRule(crease_free_visibility=-0.1)


def test_a_wide_boundary_skips_the_thickness_test():
    """Two halves of nine samples, blind to each other, uncreased between them, radii 3 and 1.

    Joined by one edge of the graph they stay apart by thickness, with ``wide_neck`` or without.
    Joined by nine (the last three samples of one half to the first three of the other) they
    merge once ``wide_neck`` is at most 9 / √9 = 3 edges per square root of a half's samples,
    and not at 3.5. A creased wide boundary stays a boundary, and so does one creased 0.03 on a
    surface creased as much (crease free by ``crease_free_ratio``, as depth noise makes it). The
    width is counted against both sides: four samples hung on sixteen by four edges (a finger on
    a palm) cross 4 / √8 = 1.41 edges per square root of the sides' geometric mean of samples,
    so they merge at 1.4 and stay apart at 1.5, though that is 2 edges per √4 of the smaller side.
    """
    blind = np.kron(np.eye(2, dtype=bool), np.ones((9, 9), bool))
    two = np.repeat([0, 1], 9)
    radius = np.repeat([3.0, 1.0], 9)
    narrow, band, wide = _halves_joined()
    smooth = csr_array((18, 18))
    rule = MergeRule(crease_free=0.02, thickness_ratio=2.0, crease_free_thickness_ratio=1.5,
                     crease_free_visibility=None)
    assert merge_pieces(two, blind, wide, smooth, rule, radius=radius).n_auto == 2
    neck = replace(rule, wide_neck=3.0)
    assert merge_pieces(two, blind, narrow, smooth, neck, radius=radius).n_auto == 2
    assert merge_pieces(two, blind, wide, smooth, neck, radius=radius).n_auto == 1
    assert merge_pieces(two, blind, wide, smooth, replace(rule, wide_neck=3.5), radius=radius).n_auto == 2
    creased = csr_array(0.5 * (band + band.T).toarray())
    assert merge_pieces(two, blind, wide, creased, neck, radius=radius).n_auto == 2
    noisy = csr_array(0.03 * wide.toarray())
    unthick = replace(neck, thickness_ratio=None)
    assert merge_pieces(two, blind, wide, noisy, unthick).n_auto == 1  # crease free by the ratio
    assert merge_pieces(two, blind, wide, noisy, neck, radius=radius).n_auto == 2
    finger = np.repeat([0, 1], [16, 4])
    blind_across = finger[:, None] == finger[None, :]
    rows, cols = np.meshgrid([14, 15], [16, 17], indexing="ij")
    foot = csr_array((np.ones(4), (rows.ravel(), cols.ravel())), shape=(20, 20))
    hung = csr_array(((_chain(20) + foot + foot.T) > 0).astype(float))
    thick_palm = np.repeat([3.0, 1.0], [16, 4])
    for wide_neck, n_auto in ((1.5, 2), (1.4, 1)):
        tree = merge_pieces(finger, blind_across, hung, csr_array((20, 20)),
                            replace(rule, wide_neck=wide_neck), radius=thick_palm)
        assert tree.n_auto == n_auto
    with pytest.raises(InvalidInputError, match="wide_neck"):
        MergeRule(wide_neck=-1.0)


def test_a_crease_free_merge_needs_a_boundary_as_wide_as_a_rim():
    """Two halves of nine samples, blind to each other, uncreased between them (crease free).

    Joined by the one edge 8–9 they cross 2 / (2 · √9) = 1/3 edge per square root of a half's
    samples (``n_edges`` counts the edge from both ends): they merge with no ``crease_free_width``
    and at 0.3, not at 0.5 (a part grown smoothly from another along a narrow neck). Joined by
    the nine edges of a 3 × 3 band (the two sides of a wall along its rim) they cross 3: they
    merge at 3, not at 3.5. A weakly convex union is not tested: the narrow halves merge when they
    see each other.
    """
    blind = np.kron(np.eye(2, dtype=bool), np.ones((9, 9), bool))
    two = np.repeat([0, 1], 9)
    narrow, _, wide = _halves_joined()
    smooth = csr_array((18, 18))
    rule = MergeRule(crease_free_visibility=None)
    for graph, width, n_auto in ((narrow, None, 1), (narrow, 0.3, 1), (narrow, 0.5, 2),
                                 (wide, 3.0, 1), (wide, 3.5, 2)):
        tree = merge_pieces(two, blind, graph, smooth, replace(rule, crease_free_width=width))
        assert tree.n_auto == n_auto, (graph is wide, width)
    sighted = np.ones((18, 18), dtype=bool)
    assert merge_pieces(two, sighted, narrow, smooth, replace(rule, crease_free_width=3.5)).n_auto == 1
    with pytest.raises(InvalidInputError, match="crease_free_width"):
        MergeRule(crease_free_width=-1.0)


def test_a_cut_round_the_whole_girth_merges_below_tau():
    """Two halves of nine samples that see 70 of their 81 pairs across (0.864, below τ 0.9),
    gently creased (0.05, between ``crease_free`` and κ) along the nine edges of a 3 × 3 band
    (the chain's edge 8–9 among them): 9 / √9 = 3 edges per square root of a half's samples.

    Equally thick, they merge from ``girth_visibility`` 0.85 when ``girth_width`` is 3, not at
    3.5, nor at 0.87 visible pairs, nor without the rule; one half 1.5 times as thick as the
    other stays apart (``girth_ratio`` 1.25, a part thinner than what it grows from), and so
    does a boundary creased past κ.
    """
    two = np.repeat([0, 1], 9)
    vis = two[:, None] == two[None, :]
    across = np.zeros((9, 9), bool)
    across.flat[:70] = True
    vis[:9, 9:], vis[9:, :9] = across, across.T
    _, band, graph = _halves_joined()
    cut = (band + band.T).toarray()
    gentle, sharp = csr_array(0.05 * cut), csr_array(0.5 * cut)
    even, uneven = np.ones(18), np.repeat([1.5, 1.0], 9)
    rule = MergeRule(thickness_ratio=2.0, crease_free_ratio=None, girth_visibility=0.85, girth_width=3.0)
    assert merge_pieces(two, vis, graph, gentle, rule, radius=even).n_auto == 1
    for other in (replace(rule, girth_width=3.5), replace(rule, girth_visibility=0.87),
                  replace(rule, girth_visibility=None)):
        assert merge_pieces(two, vis, graph, gentle, other, radius=even).n_auto == 2
    assert merge_pieces(two, vis, graph, gentle, rule, radius=uneven).n_auto == 2
    assert merge_pieces(two, vis, graph, sharp, rule, radius=even).n_auto == 2
    with pytest.raises(InvalidInputError, match="girth_ratio"):
        MergeRule(girth_ratio=0.5)


def _waisted_body(waist: float, n: int = 8000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A prolate spheroid (half-axes 2, 0.7, 0.7) whose radius narrows by ``waist`` round its middle
    (a Gaussian of width 0.4): points drawn by area, and their exact normals."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-2.0, 2.0, 20001)
    r = 0.7 * np.sqrt(np.clip(1 - (x / 2.0) ** 2, 0, None)) * (1 - waist * np.exp(-((x / 0.4) ** 2)))
    dr = np.gradient(r, x)
    cdf = np.cumsum(r * np.hypot(1.0, dr))
    xi = np.interp(rng.random(n) * cdf[-1], cdf, x)
    ri, dri, t = np.interp(xi, x, r), np.interp(xi, x, dr), rng.uniform(0, 2 * np.pi, n)
    normals = np.stack([-dri, np.cos(t), np.sin(t)], axis=1)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    return np.stack([xi, ri * np.cos(t), ri * np.sin(t)], axis=1), normals


@pytest.mark.parametrize("seed", [0, 1])
def test_a_shallow_waist_round_a_body_is_not_a_cut_and_a_deep_one_is(seed):
    """A body narrowed by 28.5 % round its middle: its halves are equally thick, meet along the
    whole waist and see each other less than τ; one part with ``girth_visibility``, two halves
    without it. Narrowed by 40 %, its halves see each other less than ``girth_visibility``: two."""
    fast = dict(n_samples=500, resolution=64)
    points, normals = _waisted_body(0.285, seed=seed)
    parts = [decompose(points, normals, random_state=seed,
                       method=ConvexityOptions(**fast, girth_visibility=g))
             for g in (ConvexityOptions().girth_visibility, None)]
    assert [p.n_parts for p in parts] == [1, 2]
    halves = parts[1].labels
    assert (halves[points[:, 0] < -0.5] == halves[points[:, 0] < -0.5][0]).all()
    assert (halves[points[:, 0] > 0.5] != halves[points[:, 0] < -0.5][0]).all()
    points, normals = _waisted_body(0.4, seed=seed)
    assert decompose(points, normals, random_state=seed, method=ConvexityOptions(**fast)).n_parts == 2


def test_merge_stops_at_weak_convexity():
    vis = np.kron(np.eye(2, dtype=bool), np.ones((4, 4), bool))
    tree = merge_pieces(np.repeat([0, 1, 2, 3], 2), vis, _chain(8), csr_array((8, 8)),
                        MergeRule(tau=0.8, measure="union", crease_free=0.0))
    assert tree.n_auto == 2
    np.testing.assert_allclose(tree.convexity[-1], 0.5)


def test_merge_stops_between_thin_and_thick_pieces():
    """Weakly convex (one pair blind of 64) and nothing creased, but pieces {0,1} are three times thicker."""
    vis = np.ones((8, 8), bool)
    vis[3, 4] = vis[4, 3] = False
    radius = np.repeat([3.0, 3.0, 1.0, 1.0], 2)
    pieces = np.repeat([0, 1, 2, 3], 2)
    tree = merge_pieces(pieces, vis, _chain(8), csr_array((8, 8)), MergeRule(thickness_ratio=2.0),
                        radius=radius)
    assert tree.n_auto == 2
    assert sorted(tree.merges[-1].tolist()) == [4, 5]
    assert merge_pieces(pieces, vis, _chain(8), csr_array((8, 8)), MergeRule(thickness_ratio=3.5),
                        radius=radius).n_auto == 1
    assert merge_pieces(pieces, vis, _chain(8), csr_array((8, 8))).n_auto == 1
    # A union in which every pair sees each other is one convex solid: no thickness splits it
    # (a cone's tip, a cube's corners).
    assert merge_pieces(pieces, np.ones((8, 8), bool), _chain(8), csr_array((8, 8)),
                        MergeRule(thickness_ratio=2.0), radius=radius).n_auto == 1
    # Crease-free merges (the two sides of one wall, in sight over its rim) need closer
    # thickness than convex ones.
    blind = np.kron(np.eye(2, dtype=bool), np.ones((4, 4), bool))
    blind[3, 4] = blind[4, 3] = True
    two = np.repeat([0, 1], 4)
    thicker = np.repeat([1.8, 1.0], 4)
    wall = MergeRule(crease_free=0.02, thickness_ratio=2.0)
    assert merge_pieces(two, blind, _chain(8), csr_array((8, 8)), wall, radius=thicker).n_auto == 1
    narrow = MergeRule(crease_free=0.02, thickness_ratio=2.0, crease_free_thickness_ratio=1.5)
    assert merge_pieces(two, blind, _chain(8), csr_array((8, 8)), narrow, radius=thicker).n_auto == 2
    with pytest.raises(InvalidInputError, match="thickness needs a radius"):
        merge_pieces(pieces, vis, _chain(8), csr_array((8, 8)), MergeRule(thickness_ratio=2.0))


def test_boundary_cut_does_not_swallow_a_small_part():
    """A 7 x 7 patch of a 40 x 40 grid, every point of it on the band: the cut must not shrink it away."""
    from scipy.spatial import cKDTree

    from pointparts.convexity._pipeline import _GRAPH_NEIGHBOURS, _cut_boundaries
    from pointparts.graph.neighborhood import _knn_graph, symmetrize

    g = np.arange(40) * 0.025
    xx, yy = np.meshgrid(g, g)
    pts = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    nrm = np.tile([0.0, 0.0, 1.0], (len(pts), 1))
    inner = (np.abs(pts[:, 0] - 0.5) < 0.1) & (np.abs(pts[:, 1] - 0.5) < 0.1)
    node = np.where(inner, 2, 1)
    other = np.where(inner, 1, 2)
    tree = cKDTree(pts)
    band = inner | np.array([inner[j].any() for j in tree.query_ball_point(pts, 0.1)])  # 4 spacings
    graph = symmetrize(_knn_graph(pts, _GRAPH_NEIGHBOURS))
    labels, _ = _cut_boundaries(pts, nrm, graph, node, band, other, np.array([1, 2]))
    assert np.array_equal(labels[inner], node[inner])
    assert set(np.unique(labels)) == {1, 2}


def test_the_band_is_the_points_a_sample_of_another_part_is_little_farther_from():
    """Samples 0..9 on a line, a unit apart (the graph a chain), parts 0 below 5 and 1 from 5 on;
    points every 0.1 from 0.05. The samples of the other part within two steps are 5 for samples 3
    and 4, and 4 for samples 5 and 6. A point of sample 4's cell is at most one unit farther from
    sample 5 than from its own, one of sample 3's cell at x is 8 - 2x farther (under 1.25 for
    x > 3.375: the point 3.45); by symmetry the band ends at 5.55. Each faces the other part."""
    from pointparts.convexity._pipeline import _BAND_WIDTH, _boundary_band

    assert _BAND_WIDTH == 1.25
    samples = np.column_stack([np.arange(10.0), np.zeros(10), np.zeros(10)])
    points = np.column_stack([np.arange(100) * 0.1 + 0.05, np.zeros(100), np.zeros(100)])
    patch = np.floor(points[:, 0] + 0.5).astype(np.int64).clip(0, 9)
    part = (np.arange(10) >= 5).astype(np.int64)
    band, other = _boundary_band(points, samples, _chain(10), patch, part)
    assert np.flatnonzero(band).tolist() == list(range(34, 56))  # 3.45 to 5.55
    assert np.array_equal(other[34:45], [1] * 11) and np.array_equal(other[45:56], [0] * 11)
    assert np.array_equal(other[~band], part[patch][~band])  # off the band: its own part
    apart = _chain(10).tolil()
    apart[4, 5] = apart[5, 4] = 0  # parts that never meet: no band
    band, other = _boundary_band(points, samples, csr_array(apart.tocsr()), patch, part)
    assert not band.any() and np.array_equal(other, part[patch])


@pytest.mark.parametrize(("width", "on_the_crease"), [(1.25, True), (0.3, False)])
def test_the_band_reaches_a_crease_the_samples_miss_by_a_cell(monkeypatch, width, on_the_crease):
    """A floor meets a wall at a concave 90° crease (grids of spacing h, samples every 5 h); one
    column of floor samples next to the wall is given the wall's part, so the samples' boundary
    lies five rows of points before the crease. With the band's width the min cut moves the
    boundary onto the crease; with 0.3 sample spacings it cannot reach it."""
    from scipy.spatial import cKDTree

    from pointparts.convexity import _pipeline
    from pointparts.graph.neighborhood import _knn_graph, symmetrize

    h = 0.025
    g = np.arange(40) * h
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    floor = np.column_stack([u, v, np.zeros(u.size)])  # x from 0 to 39 h
    wall = np.column_stack([np.full(u.size, 40 * h), v, u + h])  # x = 40 h, z from h up
    pts = np.vstack([floor, wall])
    nrm = np.vstack([np.tile([0.0, 0.0, 1.0], (u.size, 1)), np.tile([-1.0, 0.0, 0.0], (u.size, 1))])
    on_wall = np.arange(len(pts)) >= u.size
    every = (np.rint(u / h).astype(int) % 5 == 2) & (np.rint(v / h).astype(int) % 5 == 2)
    index = np.flatnonzero(np.concatenate([every, every]))
    samples = pts[index]
    part = np.where(on_wall[index] | (samples[:, 0] > 36 * h), 1, 0)  # floor column x = 37 h: the wall's
    patch = cKDTree(samples).query(pts)[1]
    assert np.array_equal(part[patch] == 1, on_wall | (pts[:, 0] > 34.5 * h))  # rows 35 h to 39 h wrong
    monkeypatch.setattr(_pipeline, "_BAND_WIDTH", width)
    sample_graph = symmetrize(_knn_graph(samples, _pipeline._GRAPH_NEIGHBOURS))
    band, other = _pipeline._boundary_band(pts, samples, sample_graph, patch, part)
    graph = symmetrize(_knn_graph(pts, _pipeline._GRAPH_NEIGHBOURS))
    leaves = np.array([1, 2])
    labels, _ = _pipeline._cut_boundaries(pts, nrm, graph, leaves[part[patch]], band, leaves[other], leaves)
    assert np.array_equal(labels == 2, on_wall) == on_the_crease


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dumbbell", "snowman", "cross", "ellipsoid"])
def test_recovers_parts_of_synthetic_shapes(name):
    shape = datasets.make_shape(name, n_points=4000, random_state=0)
    result = convexity_decomposition(shape.points, shape.normals, **FAST)
    assert result.n_parts == shape.n_parts
    assert rand_index_error(result.labels, shape.labels) < 0.05


def _stepped_shaft(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two coaxial cylinders, radii 0.2 and 0.17, each 0.6 long, capped: points, normals, cylinder."""
    r1, r2, h = 0.2, 0.17, 0.6
    # Each cylinder's side (radius, z from, z to), the shoulder at z = h and the two end caps
    # ((inner, outer) radius, z, the normal's z); the last field is the cylinder it belongs to.
    surfaces = [("side", r1, 0.0, h, 0), ("side", r2, h, 2 * h, 1), ("disk", (r2, r1), h, 1.0, 0),
                ("disk", (0.0, r1), 0.0, -1.0, 0), ("disk", (0.0, r2), 2 * h, 1.0, 1)]
    area = [2 * np.pi * r1 * h, 2 * np.pi * r2 * h, np.pi * (r1**2 - r2**2), np.pi * r1**2, np.pi * r2**2]
    points, normals, labels = [], [], []
    counts = rng.multinomial(n, np.array(area) / sum(area))
    for (kind, radius, a, b, label), m in zip(surfaces, counts, strict=True):
        angle = rng.uniform(0.0, 2.0 * np.pi, m)
        ring = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(m)])
        if kind == "side":
            points.append(radius * ring + np.outer(rng.uniform(a, b, m), [0, 0, 1]))
            normals.append(ring)
        else:
            r = np.sqrt(rng.uniform(radius[0] ** 2, radius[1] ** 2, m))
            points.append(r[:, None] * ring + [0.0, 0.0, a])
            normals.append(np.tile([0.0, 0.0, b], (m, 1)))
        labels.append(np.full(m, label))
    return np.vstack(points), np.vstack(normals), np.concatenate(labels)


def test_a_shoulder_narrower_than_the_samples_splits_a_shaft():
    """The shoulder (0.03 wide) is narrower than the samples' spacing (about 0.05), so their normals
    are parallel across it; the kinks between the points see its concave corner (psb's bearings)."""
    points, normals, cylinder = _stepped_shaft(6000, np.random.default_rng(0))
    result = convexity_decomposition(points, normals, **FAST)
    assert result.n_parts == 2
    assert rand_index_error(result.labels, cylinder) < 0.01
    assert convexity_decomposition(points, normals, min_kink=None, **FAST).n_parts == 1


@pytest.mark.slow
def test_exact_part_count_and_tree_contract(dumbbell):
    result = convexity_decomposition(dumbbell.points, dumbbell.normals, n_parts=2, **FAST)
    tree = result.tree
    assert result.n_parts == 2
    assert tree.size[0] == len(dumbbell.points)
    for node in range(1, tree.n_nodes):
        assert tree.depth[node] == tree.depth[tree.parent[node]] + 1
    for node in np.flatnonzero(np.isin(np.arange(tree.n_nodes), tree.parent)):
        assert tree.size[tree.children(node)].sum() == tree.size[node]
    assert (0 <= tree.weight).all() and (tree.weight <= 1).all()
    assert result.labels_at_depth(0).max() == 0
    assert result.level_labels().shape == (tree.max_depth + 1, len(dumbbell.points))
    assert tree.representative.max() < len(dumbbell.points)
    # The merge order is the tree: three parts refine two.
    finer = convexity_decomposition(dumbbell.points, dumbbell.normals, n_parts=3, **FAST)
    table = np.zeros((2, 3), int)
    np.add.at(table, (result.labels, finer.labels), 1)
    assert ((table > 20).sum(axis=0) == 1).all()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["quadruped", "table"])
def test_parts_barely_move_with_the_seed(name):
    # One k-means start decided the pieces: the quadruped's parts moved by 0.041 and the
    # table's by 0.133 (Rand Index error against seed 0); the medoid of nine runs, 0.005 / 0.058.
    shape = datasets.make_shape(name, n_points=8000, random_state=0)
    runs = [convexity_decomposition(shape.points, shape.normals, random_state=seed, **FAST).labels
            for seed in range(5)]
    moved = np.mean([rand_index_error(runs[0], other) for other in runs[1:]])
    assert moved < (0.02 if name == "quadruped" else 0.08)


@pytest.mark.slow
def test_deterministic_and_invariant(l_shape):
    a = convexity_decomposition(l_shape.points, l_shape.normals, **FAST)
    b = convexity_decomposition(l_shape.points, l_shape.normals, **FAST)
    assert (a.labels == b.labels).all()
    moved = convexity_decomposition(l_shape.points * 2.5 + 3.0, l_shape.normals, **FAST)
    assert rand_index_error(moved.labels, a.labels) < 0.02
    perm = np.random.default_rng(3).permutation(len(l_shape.points))
    shuffled = convexity_decomposition(l_shape.points[perm], l_shape.normals[perm], **FAST)
    assert rand_index_error(shuffled.labels, a.labels[perm]) < 0.05


@pytest.mark.slow
def test_large_cloud_is_decomposed_on_a_subset_and_every_point_labelled():
    shape = datasets.dumbbell(6000, random_state=1)
    full = convexity_decomposition(shape.points, shape.normals, **FAST)
    sub = convexity_decomposition(shape.points, shape.normals, max_points=2000, **FAST)
    assert sub.params["max_points"] == 2000 and sub.labels.shape == (6000,)
    assert sub.n_parts == full.n_parts == shape.n_parts
    assert rand_index_error(sub.labels, shape.labels) < 0.05
    tree = sub.tree
    assert tree.size[0] == 6000 and np.array_equal(np.bincount(tree.point_node, minlength=tree.n_nodes)[
        tree.leaves()], tree.size[tree.leaves()])
    # Representatives and samples index the full cloud, and lie in their own parts.
    assert np.array_equal(tree.point_node[tree.representative[tree.leaves()]], tree.leaves())
    assert sub.base_indices.max() < 6000 and sub.membership.shape[0] == 6000
    perm = np.random.default_rng(4).permutation(6000)
    shuffled = convexity_decomposition(shape.points[perm], shape.normals[perm], max_points=2000, **FAST)
    assert rand_index_error(shuffled.labels, sub.labels[perm]) < 0.01


@pytest.fixture
def pca_centres(monkeypatch):
    """The number of points whose PCA normals each call of ``normals._local_pca`` estimates."""
    original, centres = normals_module._local_pca, []

    def counting(points, n_neighbors, at=None, neighbours=None):
        centres.append(len(points) if at is None else len(at))
        return original(points, n_neighbors, at, neighbours)

    monkeypatch.setattr(normals_module, "_local_pca", counting)
    return centres


def test_a_closed_cloud_is_read_on_max_closed_points_else_on_max_points(pca_centres):
    """A subset of ``max_closed_points`` that closes the cloud is what the method reads (normals
    estimated there only); a cloud that such a subset does not close without a leak (half the
    dumbbell, cut along its axis) is read on ``max_points`` with the draws it had without the
    trial, so its labels are those of a run that makes none."""
    shape = datasets.dumbbell(6000, random_state=1)
    closed = decompose(shape.points, method=ConvexityOptions(max_closed_points=1500, max_points=3000, **FAST))
    assert pca_centres == [1500] and closed.params["read_points"] == 1500 and closed.labels.shape == (6000,)
    assert closed.params["occupancy"] == "winding number"
    assert closed.n_parts == shape.n_parts and rand_index_error(closed.labels, shape.labels) < 0.05
    half = shape.points[:, 1] > shape.points[:, 1].mean()  # the dumbbell cut along its axis: open
    options = dict(max_points=3000, **FAST)
    p, n = shape.points[half], shape.normals[half]
    opened = convexity_decomposition(p, n, max_closed_points=1500, **options)
    untried = convexity_decomposition(p, n, max_closed_points=3000, **options)
    assert opened.params["read_points"] == untried.params["read_points"] > 2900  # 3000, some isolated
    assert np.array_equal(opened.labels, untried.labels)


@pytest.mark.skipif(not can_fork() or thread_count() < 2, reason="the graph is forked on Linux, on 2+ cores")
def test_the_samples_graph_built_beside_the_grid_gives_the_same_labels(dumbbell, monkeypatch):
    """With n_jobs -1 the samples' graph comes from a forked process, built while the grid is made:
    the labels and tree of n_jobs=1, and the same again when that process fails (built here then);
    one core (OMP_NUM_THREADS=1) or n_jobs=1 forks nothing."""
    import pointparts.convexity._pipeline as pipeline

    results = []

    class Recorded(pipeline.Forked):
        def result(self):
            results.append(super().result())
            return results[-1]

    class Failed(Recorded):
        def result(self):
            super().result()
            return None

    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setattr(pipeline, "Forked", Recorded)
    serial = convexity_decomposition(dumbbell.points, dumbbell.normals, n_jobs=1, **FAST)
    assert results == []
    beside = convexity_decomposition(dumbbell.points, dumbbell.normals, **FAST)
    assert len(results) == 1 and isinstance(results[0], pipeline._SampleGraph)
    monkeypatch.setattr(pipeline, "Forked", Failed)
    fallback = convexity_decomposition(dumbbell.points, dumbbell.normals, **FAST)
    assert len(results) == 2
    for other in (beside, fallback):
        assert np.array_equal(other.labels, serial.labels)
        assert np.array_equal(other.tree.parent, serial.tree.parent)
        assert np.array_equal(other.membership, serial.membership)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    convexity_decomposition(dumbbell.points, dumbbell.normals, **FAST)
    assert len(results) == 2


def test_every_left_out_point_finds_its_nearest_kept_point_near_or_far():
    """The expansion's query looks a few spacings far first, then without a bound: a point left
    out 50 spacings from every kept point (a stray) gets its nearest all the same."""
    rng = np.random.default_rng(2)
    points = rng.uniform(size=(3000, 3))
    points[-3:] = [[60.0, 0.5, 0.5], [-40.0, 0.2, 0.9], [0.5, 0.5, 0.5]]
    keep = np.sort(rng.choice(2997, 1000, replace=False))
    near = _Neighbours.of(points[keep])
    brute = np.argmin(((points[:, None, :] - points[keep][None, :, :]) ** 2).sum(axis=2), axis=1)
    found = near.nearest(points, keep)
    assert np.array_equal(found, brute) and np.array_equal(found[keep], np.arange(1000))


def test_neighbours_without_dropped_points_are_those_of_the_rest():
    """Dropping strays keeps the rows their nearest points do not reach and queries the others
    again: the same distances and neighbours as a new query of the points left."""
    rng = np.random.default_rng(5)
    points = rng.uniform(size=(2000, 3))
    points[[3, 700, 1500]] = [[4.0, 0.5, 0.5], [0.5, 0.52, 0.5], [0.1, 0.9, 0.3]]  # one far, two inside
    drop = np.zeros(2000, dtype=bool)
    drop[[3, 700, 1500]] = True
    first = _Neighbours.of(points)
    reached = np.isin(first.indices[~drop], np.flatnonzero(drop)).any(axis=1)
    assert 0 < reached.sum() < 500  # some rows need a new query, most do not
    fresh, kept = _Neighbours.of(points[~drop]), first.without(points, drop)
    assert np.array_equal(kept.distances, fresh.distances) and np.array_equal(kept.indices, fresh.indices)
    assert np.array_equal(kept.tree.data, points[~drop])
    few = _Neighbours.of(points[:40]).without(points[:40], np.arange(40) < 30)  # fewer than 65 left
    assert few.indices.shape == (10, 10)
    assert np.array_equal(few.indices, _Neighbours.of(points[30:40]).indices)


def test_normals_are_estimated_only_where_a_large_cloud_is_read(pca_centres):
    """No normals given: PCA of the subset the method works on; the others carry their nearest's."""
    shape = datasets.dumbbell(6000, random_state=1)
    result = decompose(shape.points, method=ConvexityOptions(max_points=2000, **FAST))
    assert pca_centres == [2000] and result.params["normals_used"] == "estimated"
    assert result.n_parts == shape.n_parts and rand_index_error(result.labels, shape.labels) < 0.05
    assert result.normals.shape == (6000, 3) and np.allclose(np.linalg.norm(result.normals, axis=1), 1.0)
    assert np.mean(np.einsum("ij,ij->i", result.normals, shape.normals) > 0.5) > 0.97
    assert len(np.unique(result.normals, axis=0)) <= 2000  # 4000 points carry a kept point's normal
    pca_centres.clear()
    decompose(shape.points[:1500], method=ConvexityOptions(max_points=2000, **FAST))
    assert pca_centres == [1500]  # a cloud read whole: every point's normal, as before


@pytest.mark.slow
def test_open_cloud_is_carved_or_raises_and_decompose_falls_back(flat_plane):
    """A dome is one view (carved from an estimated viewpoint), a flat square a plate; two
    crossing sheets are neither closed nor one view: the method raises and decompose falls
    back, saying why."""
    flat = convexity_decomposition(flat_plane.points, flat_plane.normals, **FAST)
    assert flat.params["occupancy"] == "a plate (points on a plane)"
    assert flat.labels.shape == (len(flat_plane.points),) and flat.n_parts == 1
    dome = flat_plane.points.copy()
    dome[:, 2] = -0.4 * (dome[:, :2] ** 2).sum(axis=1)
    carved = convexity_decomposition(dome, flat_plane.normals, **FAST)
    assert carved.params["occupancy"] == "carved from an estimated viewpoint"
    g = np.stack(np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40)), -1).reshape(-1, 2)
    zeros = np.zeros(len(g))
    sheets = np.vstack([np.column_stack([g[:, 0], zeros, g[:, 1]]),
                        np.column_stack([zeros, g[:, 0], g[:, 1]])])
    normals = np.vstack([np.tile([0.0, 1, 0], (len(g), 1)), np.tile([1.0, 0, 0], (len(g), 1))])
    with pytest.raises(NotClosedError, match="does not enclose a volume .* and is not a single view"):
        convexity_decomposition(sheets, normals, **FAST)
    with pytest.raises(NotClosedError):
        decompose(sheets, normals, fallback=None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = decompose(sheets, normals, method="convexity")
    assert any(issubclass(w.category, PointpartsWarning) and "not enclose" in str(w.message) for w in caught)
    assert result.params["method"] == "fuzzy" and result.params["fell_back_from"] == "convexity"
    assert result.labels.shape == (len(sheets),)


@pytest.mark.slow
def test_decompose_dispatch_and_estimator(dumbbell):
    result = decompose(dumbbell.points, dumbbell.normals, method="convexity")
    assert result.params["method"] == "convexity"
    assert rand_index_error(result.labels, dumbbell.labels) < 0.05
    labels = PartDecomposer(n_parts=2, method="convexity").fit_predict(dumbbell.points, dumbbell.normals)
    assert labels.max() == 1
    without = decompose(dumbbell.points, method="convexity")  # normals estimated
    assert rand_index_error(without.labels, dumbbell.labels) < 0.1


def test_convexity_options_reach_the_method(dumbbell):
    options = ConvexityOptions(thickness_ratio=None, tau=0.8, n_samples=400)
    result = decompose(dumbbell.points, dumbbell.normals, method=options)
    assert result.options == options
    assert [result.params[k] for k in ("thickness_ratio", "tau", "n_samples")] == [None, 0.8, 400]
    direct = convexity_decomposition(dumbbell.points, dumbbell.normals, thickness_ratio=None, tau=0.8,
                                     n_samples=400)
    assert np.array_equal(result.labels, direct.labels)
    estimator = PartDecomposer(method=ConvexityOptions(n_samples=400))
    assert estimator.get_params()["method__n_samples"] == 400
    assert estimator.fit(dumbbell.points, dumbbell.normals).result_.params["n_samples"] == 400
    with pytest.raises(InvalidInputError, match="convexity has no option 'taus'"):
        ConvexityOptions().replace(taus=0.8)
    with pytest.raises(InvalidInputError, match=r"convexity.tau must be a number in \[0, 1\], got 1.5"):
        ConvexityOptions(tau=1.5)


def test_old_keywords_still_work_with_a_warning(dumbbell):
    """pointparts < 0.2: convexity_options and the old names of the convexity options."""
    options = ConvexityOptions(thickness_ratio=None, n_samples=400)
    new = decompose(dumbbell.points, dumbbell.normals, method=options)
    with pytest.warns(DeprecationWarning):
        old = decompose(dumbbell.points, dumbbell.normals,
                        convexity_options={"thickness": None, "n_samples": 400})
    assert np.array_equal(old.labels, new.labels)
    with pytest.warns(DeprecationWarning, match="'smooth' is now 'crease_free'"):
        assert ConvexityOptions().replace(smooth=0.05).crease_free == 0.05
    with pytest.raises(InvalidInputError, match="must be a dict"), pytest.warns(DeprecationWarning):
        decompose(dumbbell.points, dumbbell.normals, convexity_options=[("tau", 0.8)])


def test_errors(dumbbell):
    with pytest.raises(InvalidInputError, match="method"):
        decompose(dumbbell.points, dumbbell.normals, method="convex")
    with pytest.raises(InvalidInputError, match="normals"):
        convexity_decomposition(dumbbell.points, dumbbell.normals[:5])
    with pytest.raises(InvalidInputError, match="boundary"):
        convexity_decomposition(dumbbell.points, dumbbell.normals, boundary="none")


@pytest.mark.slow
def test_max_depth_flattens_the_tree_and_membership_is_first_split():
    shape = datasets.cross(4000, random_state=0)
    deep = convexity_decomposition(shape.points, shape.normals, n_parts=5, **FAST)
    flat = convexity_decomposition(shape.points, shape.normals, n_parts=5, max_depth=1, **FAST)
    assert deep.max_depth > 1 and flat.max_depth == 1
    assert flat.n_parts == 5 and rand_index_error(flat.labels, deep.labels) == 0.0
    assert len(flat.tree.children(0)) == 5
    assert flat.membership.shape == (4000, 5)
    np.testing.assert_allclose(flat.membership.sum(axis=1), 1.0)
    # The paper's membership (1 / distance to each child's representative): soft, and mostly
    # agreeing with the first level's labels; each representative belongs to its own part.
    level = flat.labels_at_depth(1)
    assert rand_index_error(flat.membership.argmax(axis=1), level) < 0.1
    assert ((flat.membership > 0.05) & (flat.membership < 0.95)).any()
    reps = flat.tree.representative[flat.tree.children(0)]
    np.testing.assert_allclose(flat.membership[reps].max(axis=1), 1.0, atol=1e-6)
    assert np.array_equal(flat.membership[reps].argmax(axis=1), np.arange(5))


def test_a_boundary_sample_joins_the_part_it_sees_most_of():
    """Two convex blocks of 4 on a chain; pieces put the first sample of the second block in the first
    part. It sees 1 of the first part's 5 samples (itself) and all 3 of the second's: it moves; the
    second block's other samples see 1 of 5 of the first part, 3 of 3 of their own, and stay."""
    vis = np.kron(np.eye(2, dtype=bool), np.ones((4, 4), bool))
    labels = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    assert reassign_by_sight(vis, _chain(8), labels).tolist() == [0, 0, 0, 0, 1, 1, 1, 1]
    # Shares 1/5 against 3/3: a margin of 5 is not reached (3/3 = 1.0 is not above 5 x 0.2).
    assert reassign_by_sight(vis, _chain(8), labels, margin=5.0).tolist() == labels.tolist()
    with pytest.raises(InvalidInputError, match="margin"):
        reassign_by_sight(vis, _chain(8), labels, margin=0.9)


def test_only_samples_beside_another_part_move_and_no_part_is_emptied():
    """Sample 0 sees all of part 1 and none of its own part but itself, yet no edge joins it to part 1:
    it stays. Part 1's two samples (3, 4) do not see each other, see all of part 0 and both touch it
    (shares 3/3 against 1/2): both would move and part 1 would be gone, so both stay."""
    vis = np.eye(6, dtype=bool)
    vis[0, 3:] = vis[3:, 0] = True
    labels = np.array([0, 0, 0, 1, 1, 1])
    assert reassign_by_sight(vis, _chain(6), labels).tolist() == labels.tolist()
    vis = np.ones((5, 5), bool)
    vis[3, 4] = vis[4, 3] = False
    graph = _chain(5).tolil()
    graph[2, 4] = graph[4, 2] = 1.0
    labels = np.array([0, 0, 0, 1, 1])
    assert reassign_by_sight(vis, csr_array(graph), labels).tolist() == labels.tolist()
    vis[:, 4] = vis[4, :] = False  # now sample 4 sees only itself (1/2 of its part): 3 alone moves
    vis[4, 4] = True
    assert reassign_by_sight(vis, csr_array(graph), labels).tolist() == [0, 0, 0, 0, 1]


def test_reassigned_samples_bring_a_tables_parts_closer_to_its_true_parts():
    """The synthetic table at 4000 points: the samples the reassignment moves (their patches, 0.2 % of
    the points) take the Rand Index error to the true parts from 0.0228 to 0.0195; without it
    (``reassign_margin=None``) the parts are those of the pieces."""
    shape = datasets.table(4000, random_state=0)
    plain = decompose(shape.points, shape.normals, method=ConvexityOptions(**FAST, reassign_margin=None),
                      boundary="argmax")
    moved = decompose(shape.points, shape.normals, method=ConvexityOptions(**FAST), boundary="argmax")
    assert plain.n_parts == moved.n_parts == 5
    assert 0 < (plain.labels != moved.labels).mean() < 0.01
    assert rand_index_error(moved.labels, shape.labels) < rand_index_error(plain.labels, shape.labels) - 0.002
    with pytest.raises(InvalidInputError, match="reassign_margin"):
        ConvexityOptions(reassign_margin=0.5)
