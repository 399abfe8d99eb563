"""Tests of pointparts.evaluation: every metric against hand-worked values, plus its properties."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.errors import InvalidInputError
from pointparts.evaluation import (
    CutDiscrepancy,
    consistency_error,
    contingency_table,
    cut_discrepancy,
    cut_discrepancy_points,
    hamming_distance,
    rand_index_error,
    segmentation_scores,
)

ATOL = 1e-12

# The running example: a = [0, 0, 1, 1], b = [0, 0, 0, 1].
# Contingency table n = [[2, 0], [1, 1]], row sums a_i = [2, 2], column sums b_j = [3, 1], W = 4.
A = [0, 0, 1, 1]
B = [0, 0, 0, 1]


def test_contingency_table_counts_and_weights():
    np.testing.assert_array_equal(contingency_table(A, B).toarray(), [[2, 0], [1, 1]])
    # weights 1, 2, 3, 4: cell (0, 0) holds elements 0 and 1 (1 + 2), (1, 0) element 2, (1, 1) element 3
    table = contingency_table(A, B, weights=[1, 2, 3, 4]).toarray()
    np.testing.assert_array_equal(table, [[3, 0], [3, 4]])


def test_contingency_table_any_integer_values():
    # rows follow sorted labels of a (-1 < 7), columns sorted labels of b (2 < 9)
    table = contingency_table([7, -1, 7], [9, 9, 2]).toarray()
    np.testing.assert_array_equal(table, [[0, 1], [1, 1]])


def test_rand_index_error_by_hand():
    # pairs: (0,1) same/same agree; (0,2) diff/same disagree; (0,3) diff/diff agree;
    # (1,2) diff/same disagree; (1,3) agree; (2,3) same/diff disagree -> 3 of 6 disagree
    assert rand_index_error(A, B) == pytest.approx(0.5, abs=ATOL)


def test_rand_index_error_weighted_by_hand():
    # a = [0, 0, 1], b = [0, 1, 1], w = [1, 2, 3]; pair weights w_f * w_g:
    # (0,1) 2: same in a, different in b -> disagree; (0,2) 3: different in both -> agree;
    # (1,2) 6: different in a, same in b -> disagree. Error = (2 + 6) / (2 + 3 + 6) = 8/11.
    assert rand_index_error([0, 0, 1], [0, 1, 1], weights=[1, 2, 3]) == pytest.approx(8 / 11, abs=ATOL)


def test_rand_index_error_unit_weights_equal_counts():
    # weights 1 everywhere give the count-based value
    assert rand_index_error(A, B, weights=np.ones(4)) == pytest.approx(rand_index_error(A, B), abs=ATOL)


def test_rand_index_error_properties():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 4, 200)
    b = rng.integers(0, 3, 200)
    renamed = np.array([10, -1, 3, 7])[a]
    assert rand_index_error(a, renamed) == 0.0
    assert rand_index_error(a, b) == pytest.approx(rand_index_error(b, a), abs=ATOL)
    perm = rng.permutation(200)
    assert rand_index_error(a[perm], b[perm]) == pytest.approx(rand_index_error(a, b), abs=ATOL)
    w = rng.random(200)
    scaled = rand_index_error(a, b, weights=5 * w)
    assert scaled == pytest.approx(rand_index_error(a, b, weights=w), abs=1e-12)
    assert 0.0 < rand_index_error(a, b) < 1.0
    # everything in one region against everything apart: every pair disagrees
    assert rand_index_error(np.zeros(5), np.arange(5)) == 1.0
    # a single element has no pair: pinned to 0
    assert rand_index_error([3], [4]) == 0.0


def test_hamming_distance_by_hand():
    # Rm = 1 - sum_j max_i n_ij / W = 1 - (2 + 1) / 4; Rf = 1 - sum_i max_j n_ij / W = 1 - (2 + 1) / 4
    rm, rf, hd = hamming_distance(A, B)
    assert (rm, rf, hd) == pytest.approx((0.25, 0.25, 0.25), abs=ATOL)
    # a coarser than b: n = [[2, 2]]; Rm = 1 - (2 + 2)/4 = 0, Rf = 1 - 2/4 = 0.5
    assert tuple(hamming_distance([0, 0, 0, 0], [0, 0, 1, 1])) == pytest.approx((0.0, 0.5, 0.25))
    # weighted: a = [0, 0, 1], b = [0, 1, 1], w = [1, 2, 3]: n = [[1, 2], [0, 3]], W = 6
    # Rm = 1 - (max(1, 0) + max(2, 3)) / 6 = 2/6; Rf = 1 - (max(1, 2) + max(0, 3)) / 6 = 1/6
    result = hamming_distance([0, 0, 1], [0, 1, 1], weights=[1, 2, 3])
    assert tuple(result) == pytest.approx((2 / 6, 1 / 6, 1.5 / 6), abs=ATOL)
    assert result.rm == result[0]


def test_hamming_distance_properties():
    rng = np.random.default_rng(1)
    a = rng.integers(0, 5, 300)
    b = rng.integers(0, 3, 300)
    ab, ba = hamming_distance(a, b), hamming_distance(b, a)
    assert ab.rm == pytest.approx(ba.rf, abs=ATOL) and ab.rf == pytest.approx(ba.rm, abs=ATOL)
    assert tuple(hamming_distance(a, np.array([5, 4, 3, 2, 1])[a])) == (0.0, 0.0, 0.0)
    # a finer than the reference (a // 2 merges pairs of a's labels): every region of a lies in
    # one reference region, no false alarm; a coarser segmentation misses nothing
    assert hamming_distance(a, a // 2).rf == 0.0 and hamming_distance(a, a // 2).rm > 0.0
    assert hamming_distance(a // 2, a).rm == 0.0


def test_consistency_error_by_hand():
    # cells (i, j, n_ij): (0,0,2): E12 = (2-2)/2 = 0, E21 = (3-2)/3 = 1/3
    #                     (1,0,1): E12 = (2-1)/2 = 1/2, E21 = (3-1)/3 = 2/3
    #                     (1,1,1): E12 = (2-1)/2 = 1/2, E21 = (1-1)/1 = 0
    # GCE = min(2*0 + 1/2 + 1/2, 2/3 + 2/3 + 0) / 4 = 1/4; LCE = (0 + 1/2 + 0) / 4 = 1/8
    gce, lce = consistency_error(A, B)
    assert (gce, lce) == pytest.approx((0.25, 0.125), abs=ATOL)
    # weighted a = [0, 0, 1], b = [0, 1, 1], w = [1, 2, 3]: a_i = [3, 3], b_j = [1, 5]
    # (0,0,1): E12 = 2/3, E21 = 0; (0,1,2): E12 = 1/3, E21 = 3/5; (1,1,3): E12 = 0, E21 = 2/5
    # sum n E12 = 2/3 + 2/3 + 0 = 4/3; sum n E21 = 0 + 6/5 + 6/5 = 12/5 -> GCE = (4/3) / 6 = 2/9
    # LCE = (1*0 + 2*(1/3) + 3*0) / 6 = 1/9
    gce, lce = consistency_error([0, 0, 1], [0, 1, 1], weights=[1, 2, 3])
    assert (gce, lce) == pytest.approx((2 / 9, 1 / 9), abs=ATOL)


def test_consistency_error_zero_for_refinement():
    rng = np.random.default_rng(2)
    fine = rng.integers(0, 12, 400)
    coarse = np.array([0, 0, 1, 1, 1, 2, 3, 3, 4, 4, 4, 4])[fine]
    w = rng.random(400)
    for x, y in ((fine, coarse), (coarse, fine)):
        assert tuple(consistency_error(x, y)) == (0.0, 0.0)
        assert tuple(consistency_error(x, y, weights=w)) == pytest.approx((0.0, 0.0), abs=ATOL)
    # but the Rand Index error does punish the difference of granularity
    assert rand_index_error(fine, coarse) > 0.1
    a, b = rng.integers(0, 4, 400), rng.integers(0, 4, 400)
    gce, lce = consistency_error(a, b)
    assert 0.0 < lce <= gce < 1.0
    assert tuple(consistency_error(b, a)) == pytest.approx((gce, lce), abs=ATOL)


def test_segmentation_scores_share_one_table():
    w = [1.0, 2.0, 3.0]
    scores = segmentation_scores([0, 0, 1], [0, 1, 1], weights=w)
    assert scores["ri"] == pytest.approx(8 / 11)
    assert (scores["rm"], scores["rf"]) == pytest.approx((2 / 6, 1 / 6))
    assert (scores["gce"], scores["lce"]) == pytest.approx((2 / 9, 1 / 9))


def test_given_table_must_match():
    table = contingency_table(A, B)
    assert rand_index_error(A, B, table=table) == 0.5
    with pytest.raises(InvalidInputError, match="table does not match"):
        rand_index_error(A, B, weights=[1, 1, 1, 5], table=table)


@pytest.mark.parametrize(
    ("a", "b", "kwargs", "match"),
    [
        ([0, 1, 1], [0, 1], {}, "b must have 3 entries"),
        ([[0, 1]], [[0, 1]], {}, "a must be one-dimensional"),
        ([0.5, 1], [0, 1], {}, "a must hold integers"),
        ([], [], {}, "at least one label"),
        ([0, 1], [0, 1], {"weights": [1.0]}, "weights must have shape"),
        ([0, 1], [0, 1], {"weights": [1.0, -1.0]}, "non-negative"),
        ([0, 1], [0, 1], {"weights": [0.0, 0.0]}, "not all zero"),
    ],
)
def test_bad_labels(a, b, kwargs, match):
    for metric in (rand_index_error, hamming_distance, consistency_error, segmentation_scores):
        with pytest.raises(InvalidInputError, match=match):
            metric(a, b, **kwargs)


def strip(n_columns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat unit-width strip of n_columns unit squares, two triangles each.

    Vertex 2x + y sits at (x, y); faces 0..n-1 are the lower triangles of columns 0..n-1 and
    faces n..2n-1 the upper ones; returns vertices, faces and each face's column.
    """
    v = np.array([[x, y, 0.0] for x in range(n_columns + 1) for y in range(2)])
    lower = [[2 * x, 2 * x + 2, 2 * x + 3] for x in range(n_columns)]
    upper = [[2 * x, 2 * x + 3, 2 * x + 1] for x in range(n_columns)]
    column = np.r_[np.arange(n_columns), np.arange(n_columns)]
    return v, np.array(lower + upper), column


def strip_radius(n_columns: int) -> float:
    # all faces have area 1/2, so avgRadius is the plain mean distance of the face centroids,
    # (x + 2/3, 1/3) and (x + 1/3, 2/3), to the strip's centre (n/2, 1/2)
    lower = [[x + 2 / 3, 1 / 3] for x in range(n_columns)]
    c = np.array(lower + [[x + 1 / 3, 2 / 3] for x in range(n_columns)])
    return float(np.linalg.norm(c - [n_columns / 2, 0.5], axis=1).mean())


def test_cut_discrepancy_by_hand():
    v, f, col = strip(5)
    cd = CutDiscrepancy.from_mesh(v, f)
    assert cd.avg_radius == pytest.approx(strip_radius(5), abs=ATOL)
    one_cut = (col >= 1).astype(int)  # cut vertices (1, 0), (1, 1)
    other = (col >= 3).astype(int)  # cut vertices (3, 0), (3, 1)
    # every cut vertex is two horizontal unit edges away from the other cut: pooled mean 2
    assert cd(one_cut, other) == pytest.approx(2 / strip_radius(5), abs=ATOL)
    # a has cuts at x = 1 and x = 4 (three regions), b at x = 3:
    # a's cut vertices at x = 1 are 2 from b, at x = 4 are 1; b's at x = 3 are 1 from a (x = 4)
    # pooled mean = (2 + 2 + 1 + 1 + 1 + 1) / 6 = 4/3
    two_cuts = np.digitize(col, [1, 4])
    assert cd(two_cuts, other) == pytest.approx((4 / 3) / strip_radius(5), abs=ATOL)
    assert cd(other, two_cuts) == pytest.approx(cd(two_cuts, other), abs=ATOL)
    assert cut_discrepancy(v, f, two_cuts, other) == pytest.approx(cd(two_cuts, other), abs=ATOL)


def test_cut_discrepancy_properties():
    v, f, col = strip(6)
    cd = CutDiscrepancy.from_mesh(v, f)
    lab = np.digitize(col, [2, 4])
    assert cd(lab, lab) == 0.0
    assert cd(lab, np.array([9, 5, 7])[lab]) == 0.0  # renaming does not move the cut
    # scale invariance: the distances and avgRadius scale together
    scaled = CutDiscrepancy.from_mesh(3.0 * v, f)
    other = (col >= 3).astype(int)
    assert scaled(lab, other) == pytest.approx(cd(lab, other), rel=1e-12)
    # one region: no cut, undefined
    assert np.isnan(cd(np.zeros(len(f), dtype=int), lab))
    cut = cd.cut(np.zeros(len(f), dtype=int))
    assert cut.nodes.size == 0 and cut.distance is None
    # lower against upper triangles: the diagonals (2x, 2x + 3), x = 0..5, and the inner verticals
    # (2x, 2x + 1), x = 1..5, separate faces of different labels; only the corners (0, 1) and (6, 0),
    # vertices 1 and 12, are on neither
    diagonal = (np.arange(len(f)) >= 6).astype(int)
    np.testing.assert_array_equal(cd.cut(diagonal).nodes, np.setdiff1d(np.arange(len(v)), [1, 12]))


def test_cut_discrepancy_unreachable_component_is_left_out():
    v, f, col = strip(3)
    # a second, disjoint copy of the strip far away
    v2 = np.r_[v, v + [100.0, 0.0, 0.0]]
    f2 = np.r_[f, f + len(v)]
    cd = CutDiscrepancy.from_mesh(v2, f2)
    a = np.r_[(col >= 1).astype(int), np.zeros(len(f), dtype=int)]
    b = np.r_[(col >= 2).astype(int), (col >= 1).astype(int) + 2]
    # a's cut (x = 1 on copy 1) is 1 from b's x = 2 and b's x = 2 is 1 from a's; b's cut on copy 2
    # cannot reach a's cut and is left out, so the pooled mean of the 4 reachable values is 1
    assert cd(a, b) * cd.avg_radius == pytest.approx(1.0, abs=ATOL)


def test_cut_discrepancy_points():
    # points on a line 0.1 apart; cut between 0.4|0.5 against 0.6|0.7
    x = np.round(np.linspace(0.0, 1.0, 11), 12)
    pts = np.c_[x, np.zeros(11), np.zeros(11)]
    a = (x > 0.45).astype(int)  # cut points 0.4 and 0.5
    b = (x > 0.65).astype(int)  # cut points 0.6 and 0.7
    # a's 0.4 -> 0.6 is 0.2, 0.5 -> 0.6 is 0.1; b's 0.6 -> 0.5 is 0.1, 0.7 -> 0.5 is 0.2: mean 0.15
    # mean distance of the points to 0.5: (0.5+0.4+0.3+0.2+0.1)*2 / 11 = 3/11
    expected = 0.15 / (3.0 / 11.0)
    assert cut_discrepancy_points(pts, a, b, n_neighbors=2) == pytest.approx(expected, rel=1e-9)
    assert cut_discrepancy_points(pts, a, a, n_neighbors=2) == 0.0


def test_cut_discrepancy_errors():
    v, f, col = strip(2)
    with pytest.raises(InvalidInputError, match="faces must have shape"):
        CutDiscrepancy.from_mesh(v, f[:, :2])
    with pytest.raises(InvalidInputError, match="faces index vertices 0..5"):
        CutDiscrepancy.from_mesh(v, f + 1)
    with pytest.raises(InvalidInputError, match="faces must hold integer"):
        CutDiscrepancy.from_mesh(v, f.astype(float))
    with pytest.raises(InvalidInputError, match="vertices must have shape"):
        CutDiscrepancy.from_mesh(v[:, :2], f)
    with pytest.raises(InvalidInputError, match="zero surface area"):
        CutDiscrepancy.from_mesh(np.zeros_like(v), f)
    cd = CutDiscrepancy.from_mesh(v, f)
    with pytest.raises(InvalidInputError, match="labels must have 4 entries"):
        cd.cut([0, 1])
    with pytest.raises(InvalidInputError, match="points must hold at least 9"):
        CutDiscrepancy.from_points(np.zeros((5, 3)))
    with pytest.raises(InvalidInputError, match="must not all coincide"):
        CutDiscrepancy.from_points(np.zeros((20, 3)))
