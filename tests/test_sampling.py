"""Tests of pointparts.sampling.random_subset."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.errors import InvalidInputError
from pointparts.sampling import random_subset


def test_random_subset_is_a_seeded_draw_of_distinct_points():
    pts = np.random.default_rng(0).uniform(size=(1000, 3))
    a = random_subset(pts, 100, random_state=5)
    assert a.shape == (100,) and len(np.unique(a)) == 100 and np.array_equal(a, np.sort(a))
    assert np.array_equal(a, random_subset(pts, 100, random_state=5))
    assert not np.array_equal(a, random_subset(pts, 100, random_state=6))


def test_random_subset_does_not_depend_on_the_input_order():
    pts = np.random.default_rng(0).uniform(size=(1000, 3))
    perm = np.random.default_rng(1).permutation(1000)
    a = pts[random_subset(pts, 50)]
    b = pts[perm][random_subset(pts[perm], 50)]
    assert {tuple(p) for p in a} == {tuple(p) for p in b}


def test_random_subset_keeps_everything_when_asked_for_more():
    pts = np.zeros((7, 3))
    assert random_subset(pts, 7).tolist() == list(range(7))
    assert random_subset(pts, 100).tolist() == list(range(7))
    with pytest.raises(InvalidInputError, match="size"):
        random_subset(pts, 0)


@pytest.mark.parametrize("ties", [False, True], ids=["distinct x", "repeated x"])
def test_random_subset_is_the_draw_on_the_points_in_lexicographic_order(ties):
    """One sort of x stands for the sort of (x, y, z) when no two x are equal; with ties, the full
    sort: the same indices as drawing on ``np.lexsort`` order either way."""
    pts = np.random.default_rng(0).normal(size=(5000, 3))
    if ties:
        pts[:, 0] = np.round(pts[:, 0], 1)
    by_position = np.lexsort(pts.T[::-1])
    expected = np.sort(by_position[np.random.default_rng(3).choice(5000, 300, replace=False)])
    assert np.array_equal(random_subset(pts, 300, random_state=3), expected)
