"""Tests of boundary: the fuzzy band and min-cut labelling along the sharpest edges."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse import csr_array

from pointparts.errors import InvalidInputError
from pointparts.graph.boundary import fuzzy_band, refine_boundaries

# Probability of cluster 0 in the 8 columns of the ladder: columns 2..5 are fuzzy (the two
# memberships differ by less than 0.1); argmax puts columns 0..4 in cluster 0, 5..7 in cluster 1.
LADDER_P0 = np.array([1.0, 0.9, 0.54, 0.53, 0.52, 0.48, 0.1, 0.0])
FLAT, SHARP, MEAN_ANG = 0.01, 2.0, 0.1  # capacities 1 / (1 + ang / mean): 0.909 and 0.048


def ladder(crease_after: int):
    """A 2 x 8 ladder (node 8 r + c) whose two edges between columns c and c + 1 are sharp."""
    rows, cols, ang = [], [], []

    def edge(a, b, value):
        rows.extend([a, b])
        cols.extend([b, a])
        ang.extend([value, value])

    for c in range(8):
        edge(c, 8 + c, FLAT)  # rung
        if c < 7:
            for r in (0, 1):
                edge(8 * r + c, 8 * r + c + 1, SHARP if c == crease_after else FLAT)
    shape = (16, 16)
    graph = csr_array((np.ones(len(rows)), (rows, cols)), shape=shape)
    angular = csr_array((np.array(ang), (rows, cols)), shape=shape)
    p0 = np.tile(LADDER_P0, 2)
    return graph, angular, np.column_stack([p0, 1 - p0])


def cut_cost(graph, angular, labels) -> float:
    coo = csr_array(graph).tocoo()
    upper = coo.row < coo.col
    i, j = coo.row[upper], coo.col[upper]
    cap = 1.0 / (1.0 + np.asarray(csr_array(angular)[i, j]).ravel() / MEAN_ANG)
    return float(cap[labels[i] != labels[j]].sum())


@pytest.mark.parametrize("crease_after", [1, 2, 3, 4, 5])
def test_mincut_follows_the_sharpest_edge_argmax_does_not(crease_after):
    graph, angular, membership = ladder(crease_after)
    column = np.tile(np.arange(8), 2)
    argmax, fuzzy = refine_boundaries(graph, angular, membership, mean_angular=MEAN_ANG, method="argmax")
    labels, fuzzy_cut = refine_boundaries(graph, angular, membership, mean_angular=MEAN_ANG)
    np.testing.assert_array_equal(fuzzy, (column >= 2) & (column <= 5))
    np.testing.assert_array_equal(fuzzy_cut, fuzzy)
    # argmax: the boundary sits where the probabilities cross, after column 4, whatever the crease.
    np.testing.assert_array_equal(argmax, (column > 4).astype(np.int64))
    # min cut: the boundary moves onto the crease.
    np.testing.assert_array_equal(labels, (column > crease_after).astype(np.int64))
    assert labels.dtype == np.int64
    if crease_after != 4:
        assert cut_cost(graph, angular, labels) < cut_cost(graph, angular, argmax)


def test_mincut_is_the_minimum_over_every_band_labelling():
    # Brute force over the 2^8 labellings of the fuzzy nodes, the crisp ones fixed: the min cut
    # must reach the smallest cut cost. Ladder with the crease after column 3 and one rung sharp.
    graph, angular, membership = ladder(3)
    angular = angular.tolil()
    angular[2, 10] = angular[10, 2] = SHARP
    angular = csr_array(angular)
    labels, fuzzy = refine_boundaries(graph, angular, membership, mean_angular=MEAN_ANG)
    band = np.flatnonzero(fuzzy)
    base = membership.argmax(axis=1)
    best = np.inf
    for bits in itertools.product((0, 1), repeat=len(band)):
        trial = base.copy()
        trial[band] = bits
        best = min(best, cut_cost(graph, angular, trial))
    np.testing.assert_allclose(cut_cost(graph, angular, labels), best, rtol=1e-12)


def test_points_outside_the_band_keep_their_argmax_label(rng):
    # A 12 x 12 grid, three clusters with smoothly varying memberships, random sharp edges.
    side = 12
    r, c = np.divmod(np.arange(side * side), side)
    centres = np.array([[0, 0], [0, 11], [11, 5]])
    d = np.linalg.norm(np.column_stack([r, c])[:, None] - centres[None], axis=2) + 0.5
    membership = (1 / d) / (1 / d).sum(axis=1, keepdims=True)
    rows, cols = [], []
    for n in range(side * side):
        if c[n] < side - 1:
            rows.append(n)
            cols.append(n + 1)
        if r[n] < side - 1:
            rows.append(n)
            cols.append(n + side)
    rows, cols = np.array(rows), np.array(cols)
    ang = np.where(rng.random(len(rows)) < 0.2, 1.5, 0.01)
    graph = csr_array((np.ones(2 * len(rows)), (np.r_[rows, cols], np.r_[cols, rows])), shape=(144, 144))
    angular = csr_array((np.r_[ang, ang], (np.r_[rows, cols], np.r_[cols, rows])), shape=(144, 144))
    labels, fuzzy = refine_boundaries(graph, angular, membership, mean_angular=float(ang.mean()), band=0.15)
    best, second, expected_fuzzy = fuzzy_band(membership, band=0.15)
    np.testing.assert_array_equal(fuzzy, expected_fuzzy)
    assert 10 < fuzzy.sum() < 100  # a real band, not everything
    np.testing.assert_array_equal(labels[~fuzzy], membership.argmax(axis=1)[~fuzzy])
    # Band points go to one of their two most likely clusters.
    assert np.all((labels[fuzzy] == best[fuzzy]) | (labels[fuzzy] == second[fuzzy]))
    assert (labels[fuzzy] != best[fuzzy]).any()  # the cut moved some of them


def test_no_fuzzy_point_means_argmax():
    graph, angular, membership = ladder(3)
    left = np.tile(np.r_[np.ones(4), np.zeros(4)], 2)
    crisp = np.column_stack([left, 1 - left])
    labels, fuzzy = refine_boundaries(graph, angular, crisp, mean_angular=MEAN_ANG)
    assert not fuzzy.any()
    np.testing.assert_array_equal(labels, crisp.argmax(axis=1))


def test_fuzzy_band():
    p = np.array([[0.9, 0.1, 0.0], [0.2, 0.35, 0.45], [0.5, 0.5, 0.0], [0.3, 0.3, 0.4]])
    best, second, fuzzy = fuzzy_band(p, band=0.2)
    assert best.tolist() == [0, 2, 0, 2]
    assert second.tolist() == [1, 1, 1, 0]  # ties: the lower cluster index first (stable sort, pinned)
    assert fuzzy.tolist() == [False, True, True, True]
    assert not fuzzy_band(p, band=0.0)[2].any()  # an empty band: nothing is fuzzy, not even ties


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(method="graphcut"), "boundary must be one of 'mincut', 'argmax', got 'graphcut'"),
        (dict(band=1.5), r"band must be a finite number in \[0.0, 1.0\], got 1.5"),
        (dict(band=-0.1), "band must be a finite number"),
    ],
)
def test_errors(kwargs, match):
    graph, angular, membership = ladder(3)
    with pytest.raises(InvalidInputError, match=match):
        refine_boundaries(graph, angular, membership, mean_angular=MEAN_ANG, **kwargs)
