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
