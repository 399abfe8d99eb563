"""Tests of simplify: size of the base set, the patch map, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from pointparts.errors import InvalidInputError
from pointparts.fuzzy.simplify import BaseSet, simplify


def check_base_set(base: BaseSet, points: np.ndarray, n_base: int) -> None:
    """The invariants of every base set of ``n_base`` points of ``points``."""
    n = len(points)
    assert base.size == n_base == len(base.indices)
    assert base.indices.dtype == np.int64 and base.patch.dtype == np.int64
    assert base.patch.shape == (n,)
    # Base points are distinct input points ...
    assert np.all((base.indices >= 0) & (base.indices < n))
    assert len(np.unique(base.indices)) == n_base
    # ... every input point maps to a base point, every base point has a non-empty patch ...
    assert np.all((base.patch >= 0) & (base.patch < n_base))
    assert np.all(np.bincount(base.patch, minlength=n_base) > 0)
    # ... and a base point lies in its own patch.
    np.testing.assert_array_equal(base.patch[base.indices], np.arange(n_base))


@pytest.mark.parametrize("n_base", [1, 2, 57, 400, 3999])
def test_exact_size_and_patch_map(dumbbell, n_base):
    base = simplify(dumbbell.points, n_base=n_base)
    check_base_set(base, dumbbell.points, n_base)


def test_base_point_is_the_member_nearest_its_patch_centroid(l_shape):
    points = l_shape.points
    base = simplify(points, n_base=300)
    for b in range(base.size):
        members = np.flatnonzero(base.patch == b)
        centroid = points[members].mean(axis=0)
        d = np.linalg.norm(points[members] - centroid, axis=1)
        assert np.isclose(d[members == base.indices[b]][0], d.min(), rtol=0, atol=1e-12)


def test_patches_are_compact(dumbbell):
    # 4000 -> 400 points: ten points a patch, so a point lies a few spacings from its base point.
    points = dumbbell.points
    spacing = cKDTree(points).query(points, k=2)[0][:, 1].mean()
    base = simplify(points, n_base=400)
    dist = np.linalg.norm(points - points[base.indices][base.patch], axis=1)
    assert dist.mean() < 3.5 * spacing
    assert np.bincount(base.patch).max() <= 40


def test_no_simplification_when_small(rng):
    points = rng.random((50, 3))
    for n_base in (50, 51, 3000):
        base = simplify(points, n_base=n_base)
        np.testing.assert_array_equal(base.indices, np.arange(50))
        np.testing.assert_array_equal(base.patch, np.arange(50))
        assert base.size == 50


def test_deterministic_and_input_not_modified(noisy_dumbbell):
    points = noisy_dumbbell.points  # read-only: a write would raise
    first = simplify(points, n_base=321)
    second = simplify(points.copy(), n_base=321)
    np.testing.assert_array_equal(first.indices, second.indices)
    np.testing.assert_array_equal(first.patch, second.patch)
    check_base_set(first, points, 321)


def test_float32_input_gives_the_same_base_set(dumbbell):
    # Positions rounded to float32 and back: the base set is computed in float64 either way.
    as32 = dumbbell.points.astype(np.float32)
    a = simplify(as32, n_base=200)
    b = simplify(as32.astype(np.float64), n_base=200)
    np.testing.assert_array_equal(a.indices, b.indices)


def test_coincident_points_still_give_n_base_patches():
    points = np.ones((100, 3))
    base = simplify(points, n_base=10)
    check_base_set(base, points, 10)


def test_variation_weight_keeps_more_points_where_the_cloud_is_not_flat(rng):
    # 2000 points on a flat square (surface variation 0) and 2000 scattered in a cube (about
    # 1/3): by size alone both get half the base set; weighted, the scattered half gets more.
    flat = np.column_stack([rng.random((2000, 2)), np.zeros(2000)])
    scatter = rng.random((2000, 3)) + 3.0
    points = np.vstack([flat, scatter])
    plain = simplify(points, n_base=200, variation_weight=0.0)
    weighted = simplify(points, n_base=200, variation_weight=3.0)
    assert 90 <= np.count_nonzero(plain.indices >= 2000) <= 110
    assert np.count_nonzero(weighted.indices >= 2000) > 1.4 * np.count_nonzero(weighted.indices < 2000)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((np.zeros((5, 3)),), dict(n_base=0), "n_base must be at least 1, got 0"),
        ((np.zeros((5, 3)),), dict(n_base=2.5), "n_base must be an integer, got 2.5"),
        ((np.zeros((5, 2)),), {}, r"points must have shape \(n, 3\), got \(5, 2\)"),
        ((np.full((5, 3), np.inf),), {}, "points has 5 non-finite rows"),
        ((np.zeros((0, 3)),), {}, "points must hold at least 1 points, got 0"),
        (("abc",), {}, "points must"),
    ],
)
def test_errors(args, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        simplify(*args, **kwargs)
