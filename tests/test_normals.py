"""Tests of normals: PCA estimation, outward orientation, surface variation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pointparts import datasets
from pointparts.errors import InvalidInputError
from pointparts.normals import estimate_normals, orient_normals, surface_variation

CLOSED_SHAPES = ("dumbbell", "snowman", "cross", "table", "quadruped", "ellipsoid", "l_shape")


def random_signs(rng, n: int) -> np.ndarray:
    return rng.choice([-1.0, 1.0], size=(n, 1))


@pytest.fixture(scope="module")
def shapes() -> dict[str, datasets.SyntheticShape]:
    """Every closed synthetic shape with 8000 points, randomly moved and scaled."""
    return {name: datasets.make_shape(name, n_points=8000, random_state=1) for name in CLOSED_SHAPES}


def test_pca_normals_of_a_plane_are_plus_or_minus_z(flat_plane):
    normals = estimate_normals(flat_plane.points, orient=False)
    np.testing.assert_allclose(np.abs(normals[:, 2]), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(normals[:, :2], 0.0, rtol=0, atol=1e-6)


def test_oriented_normals_of_a_tilted_plane_share_one_sign(rng, flat_plane):
    rot = Rotation.random(random_state=rng).as_matrix()
    points = flat_plane.points @ rot.T + [1.0, 2.0, 3.0]
    axis = rot[:, 2]  # the plane's normal after the rotation
    dots = estimate_normals(points) @ axis
    np.testing.assert_allclose(np.abs(dots), 1.0, rtol=0, atol=1e-9)
    # An open sheet has no outside, but its normals must all point to the same side.
    assert np.all(dots > 0) or np.all(dots < 0)


def test_orient_normals_makes_sphere_normals_outward(rng, sphere):
    points, outward = sphere
    oriented = orient_normals(points, outward * random_signs(rng, len(points)))
    np.testing.assert_allclose(oriented, outward, rtol=0, atol=1e-15)


def test_orient_normals_each_piece_outward(rng, sphere):
    # Two separate spheres of different sizes: every connected piece is oriented on its own.
    unit, _ = sphere
    points = np.vstack([unit, 0.5 * unit + [5.0, 0, 0]])
    outward = np.vstack([unit, unit])
    oriented = orient_normals(points, outward * random_signs(rng, len(points)))
    np.testing.assert_allclose(oriented, outward, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["dumbbell", "cross", "quadruped"])
def test_orient_normals_of_smooth_shapes_with_creases(rng, shapes, name):
    shape = shapes[name]
    oriented = orient_normals(shape.points, shape.normals * random_signs(rng, len(shape.points)))
    agree = np.sum(oriented * shape.normals, axis=1) > 0
    assert agree.mean() > 0.999


@pytest.mark.xfail(strict=True, reason=(
    "orient_normals fails on exact normals across creases of 90 degrees or more (box edges: "
    "N_i . N_j = 0; snowman: down to -0.49): the sign of N_i . N_j carries no or the wrong information, "
    "so whole faces or spheres come out inward (table 35%, l_shape 50%, snowman 73% outward). PCA "
    "normals, which decompose() orients, are smooth across creases and are not affected"))
@pytest.mark.parametrize("name", ["snowman", "table", "l_shape"])
def test_orient_normals_of_exact_normals_across_sharp_creases(rng, shapes, name):
    shape = shapes[name]
    oriented = orient_normals(shape.points, shape.normals * random_signs(rng, len(shape.points)))
    assert (np.sum(oriented * shape.normals, axis=1) > 0).mean() > 0.99


@pytest.mark.parametrize("name", CLOSED_SHAPES)
def test_estimated_normals_agree_with_true_normals(shapes, name):
    shape = shapes[name]
    normals = estimate_normals(shape.points)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=0, atol=1e-12)
    cos = np.sum(normals * shape.normals, axis=1)
    assert np.abs(cos).mean() > 0.95  # the right direction (boxes lose a little along their edges)
    assert (cos > 0).mean() > 0.99  # and outward


def test_normals_from_a_query_already_made_are_the_same(shapes, monkeypatch):
    """The pipeline's 65-neighbour query, handed over, replaces the two queries of their own and
    gives the same normals, to the bit (the first 16 and 11 neighbours of a sorted query are theirs)."""
    from scipy.spatial import cKDTree

    import pointparts.normals as normals_module

    points = shapes["snowman"].points
    query = cKDTree(points).query(points, k=65)
    own = normals_module._estimate_normals(points)

    def no_tree(*args, **kwargs):
        raise AssertionError("a k-d tree was built")

    monkeypatch.setattr(normals_module, "cKDTree", no_tree)
    assert np.array_equal(normals_module._estimate_normals(points, query=query), own)


@pytest.mark.parametrize("name", ["dumbbell", "snowman"])
def test_normals_of_a_subset_are_the_whole_clouds_at_those_points(shapes, name):
    """The same PCA (neighbourhoods in the whole cloud); the tree among the subset orients them alike."""
    from pointparts.normals import _estimate_normals

    shape = shapes[name]
    n = len(shape.points)
    at = np.sort(np.random.default_rng(0).choice(n, size=n // 4, replace=False))
    whole = _estimate_normals(shape.points)
    subset = _estimate_normals(shape.points, at=at)
    assert subset.shape == (len(at), 3)
    assert np.mean(np.einsum("ij,ij->i", subset, whole[at]) > 1 - 1e-9) > 0.99
    assert np.mean(np.einsum("ij,ij->i", subset, shape.normals[at]) > 0.5) > 0.97


def test_estimated_normals_follow_rigid_motion_and_scale(rng, shapes):
    shape = shapes["quadruped"]
    rot = Rotation.random(random_state=rng).as_matrix()
    moved = estimate_normals(7.5 * shape.points @ rot.T - [3.0, 1.0, 2.0])
    np.testing.assert_allclose(moved, estimate_normals(shape.points) @ rot.T, rtol=0, atol=1e-6)


def test_estimate_normals_float32_input(shapes):
    shape = shapes["dumbbell"]
    n32 = estimate_normals(shape.points.astype(np.float32))
    assert n32.dtype == np.float64
    cos = np.sum(n32 * shape.normals, axis=1)
    assert (cos > 0).mean() > 0.99


def test_surface_variation(rng, flat_plane, sphere):
    np.testing.assert_allclose(surface_variation(flat_plane.points), 0.0, rtol=0, atol=1e-12)
    curved = surface_variation(sphere[0])
    assert np.all((curved > 0) & (curved < 0.05))
    scattered = surface_variation(rng.random((2000, 3)), n_neighbors=30)
    assert 0.15 < np.median(scattered) <= 1 / 3 + 1e-12


def test_inputs_not_modified(rng, sphere):
    points, normals = sphere  # read-only: a write would raise
    estimate_normals(points)
    orient_normals(points, normals)
    surface_variation(points)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p: estimate_normals(p, n_neighbors=2), "n_neighbors must be at least 3, got 2"),
        (lambda p: estimate_normals(p[:2]), "points must hold at least 3 points, got 2"),
        (lambda p: estimate_normals(p[:, :2]), r"points must have shape \(n, 3\), got \(20, 2\)"),
        (lambda p: estimate_normals(np.where(p > 0.99, np.nan, p)), "non-finite rows"),
        (lambda p: surface_variation(p, n_neighbors=1), "n_neighbors must be at least 3, got 1"),
        (lambda p: orient_normals(p[:, :2], p), r"points must have shape \(n, 3\)"),
    ],
)
def test_errors(call, match):
    points = np.random.default_rng(0).random((20, 3))
    with pytest.raises(InvalidInputError, match=match):
        call(points)


def test_orient_normals_rejects_mismatched_normals(rng):
    points = rng.random((50, 3))
    with pytest.raises(InvalidInputError, match=r"normals must have one row per point \(50\), got 10"):
        orient_normals(points, points[:10])


def test_smooth_normals_follow_the_surface_and_keep_the_given_signs(rng):
    # A sphere whose given normals are noisy and half of them point inward: the smoothed
    # normals are radial again and keep each point's given side.
    from pointparts.normals import smooth_normals

    p = rng.normal(size=(2000, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    given = p + 0.3 * rng.normal(size=p.shape)
    given[::2] *= -1
    out = smooth_normals(p, given)
    cos = np.sum(out * p, axis=1)
    assert np.all(np.abs(cos) > 0.99)
    assert np.all(np.sign(cos) == np.sign(np.sum(given * p, axis=1)))
