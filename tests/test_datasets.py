"""Tests of pointparts.datasets: synthetic shapes with ground truth and the bundled demo."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from plyfile import PlyData
from scipy import integrate
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist

from pointparts import datasets
from pointparts.datasets import (
    SHAPES,
    SyntheticShape,
    demo_path,
    make_shape,
    noisy,
    quadruped,
    write_demo,
)
from pointparts.errors import InvalidInputError

N = 4000
EXPECTED_PARTS = {
    "dumbbell": 3,
    "snowman": 3,
    "cross": 5,
    "table": 5,
    "quadruped": 8,
    "ellipsoid": 1,
    "l_shape": 2,
    "plane": 1,
}
CLOSED = [name for name in SHAPES if name != "plane"]
MIN_PART_SHARE = 0.02  # the smallest part (the quadruped's tail) holds about 3.5 %


@pytest.fixture(scope="module")
def clean_shapes() -> dict[str, SyntheticShape]:
    """Every shape, untransformed, seed 0."""
    return {name: f(N, random_state=0, transform=False) for name, f in SHAPES.items()}


def _nn_spacing(points: np.ndarray) -> np.ndarray:
    dist, _ = cKDTree(points).query(points, k=2)
    return dist[:, 1]


def test_every_shape_is_listed():
    assert set(SHAPES) == set(EXPECTED_PARTS)


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("transform", [False, True])
def test_arrays_shapes_dtypes_and_unit_normals(name, transform):
    s = SHAPES[name](N, random_state=3, transform=transform)
    assert isinstance(s, SyntheticShape)
    assert s.name == name
    assert s.points.shape == (N, 3) and s.points.dtype == np.float64
    assert s.normals.shape == (N, 3) and s.normals.dtype == np.float64
    assert s.labels.shape == (N,) and s.labels.dtype == np.int64
    assert s.n_points == N
    assert np.isfinite(s.points).all() and np.isfinite(s.normals).all()
    np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", list(SHAPES))
def test_labels_cover_the_stated_parts(name, clean_shapes):
    s = clean_shapes[name]
    k = EXPECTED_PARTS[name]
    assert s.n_parts == k == len(s.part_names) == len(set(s.part_names))
    assert sorted(np.unique(s.labels).tolist()) == list(range(k))
    share = np.bincount(s.labels, minlength=k) / len(s.labels)
    assert share.min() >= MIN_PART_SHARE, share


@pytest.mark.parametrize("name", CLOSED)
def test_points_lie_on_the_union_and_normals_point_outward(name, clean_shapes):
    s = clean_shapes[name]
    layout = datasets._LAYOUTS[name]()
    step = 1e-3  # shapes are about 1-5 units across; creases affect a thin band only
    # On the surface: no point lies strictly inside the union.
    assert not layout.contains(s.points, tol=-1e-7).any()
    outside = ~layout.contains(s.points + step * s.normals)
    inside = layout.contains(s.points - step * s.normals)
    assert outside.mean() >= 0.99, outside.mean()
    assert inside.mean() >= 0.99, inside.mean()


def test_plane_is_flat_with_constant_normal():
    s = SHAPES["plane"](N, random_state=1, transform=True)
    centred = s.points - s.points.mean(axis=0)
    _, sing, vt = np.linalg.svd(centred, full_matrices=False)
    assert sing[2] < 1e-9 * sing[0]
    np.testing.assert_allclose(s.normals, np.broadcast_to(s.normals[0], s.normals.shape), atol=1e-12)
    assert abs(abs(vt[2] @ s.normals[0]) - 1.0) < 1e-9


@pytest.mark.parametrize("name", CLOSED)
def test_density_is_uniform_across_parts(name, clean_shapes):
    # Mean nearest-neighbour spacing scales as 1/sqrt(density): every part of the union
    # must show the same spacing (a wrong area weight of one primitive would not).
    s = clean_shapes[name]
    spacing = _nn_spacing(s.points)
    overall = spacing.mean()
    for part in range(s.n_parts):
        np.testing.assert_allclose(spacing[s.labels == part].mean(), overall, rtol=0.12)


def test_ellipsoid_sampling_is_uniform_by_area(clean_shapes):
    # Without the area correction the poles of the short axis would hold twice the density
    # of the long axis' poles; compare the spacing near each axis' poles.
    s = clean_shapes["ellipsoid"]
    q = s.points / np.array([1.0, 0.7, 0.5])
    region = np.abs(q).argmax(axis=1)
    spacing = _nn_spacing(s.points)
    means = [spacing[region == axis].mean() for axis in range(3)]
    np.testing.assert_allclose(means, spacing.mean(), rtol=0.05)


@pytest.mark.parametrize("axes", [(1.0, 0.7, 0.5), (2.0, 2.0, 0.5), (1.0, 1.0, 1.0), (0.3, 1.5, 0.9)])
def test_ellipsoid_area_matches_numerical_integration(axes):
    a, b, c = axes

    def element(theta, phi):  # |dr/dtheta x dr/dphi| of the standard parametrisation
        st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
        return st * math.sqrt((b * c * st * cp) ** 2 + (a * c * st * sp) ** 2 + (a * b * ct) ** 2)

    numeric, _ = integrate.dblquad(element, 0.0, 2.0 * math.pi, 0.0, math.pi, epsabs=1e-10)
    exact = datasets._Ellipsoid((0.0, 0.0, 0.0), axes).area
    np.testing.assert_allclose(exact, numeric, rtol=1e-7)


def _primitive_cases():
    """(primitive, analytic volume) for every kind of closed primitive."""
    pi = math.pi
    return [
        (datasets._Sphere((0.3, -1.0, 2.0), 0.8), 4 / 3 * pi * 0.8**3),
        (datasets._Ellipsoid((1.0, 0.0, -0.5), (1.6, 0.7, 0.6)), 4 / 3 * pi * 1.6 * 0.7 * 0.6),
        (datasets._Capsule((0.0, 0.0, 0.0), (1.0, 2.0, -0.5), 0.35),
         pi * 0.35**2 * math.sqrt(5.25) + 4 / 3 * pi * 0.35**3),
        (datasets._Cylinder((1.0, 1.0, 0.0), (1.0, 1.0, -1.7), 0.15), pi * 0.15**2 * 1.7),
        (datasets._Box((0.0, -1.0, 0.5), (4.0, 0.2, 1.0)), 4.0 * 1.2 * 0.5),
    ]


@pytest.mark.parametrize(("prim", "volume"), _primitive_cases(), ids=lambda v: type(v).__name__)
def test_primitive_area_and_sampling_agree_with_the_divergence_theorem(prim, volume):
    # For a closed surface, area * mean(p . n) over uniform samples = 3 * volume. This checks
    # each area formula against the analytic volume, and that sampling is uniform by area
    # with outward normals (a wrong split between caps and side would break the identity).
    p, n = prim.sample(200_000, np.random.default_rng(0))
    assert p.shape == n.shape == (200_000, 3)
    np.testing.assert_allclose(prim.area * np.einsum("ij,ij->i", p, n).mean(), 3.0 * volume, rtol=0.01)
    assert not prim.contains(p, -1e-9).any()  # samples lie on the surface, not inside
    assert prim.contains(p - 1e-4 * n, 0.0).all()


@pytest.mark.parametrize("name", list(SHAPES))
def test_every_primitive_samples_zero_points(name):
    for prim in datasets._LAYOUTS[name]().primitives:
        p, n = prim.sample(0, np.random.default_rng(0))
        assert p.shape == n.shape == (0, 3)


@pytest.mark.parametrize("name", CLOSED)
def test_part_shares_match_exposed_areas(name):
    # Expected share of each part = its exposed area / the union's area, estimated here
    # from independent samples of each primitive; the shape's counts must agree within
    # about 4 binomial standard deviations.
    layout = datasets._LAYOUTS[name]()
    rng = np.random.default_rng(123)
    exposed = np.zeros(len(layout.part_names))
    for i, prim in enumerate(layout.primitives):
        p, _ = prim.sample(50_000, rng)
        covered = np.zeros(len(p), dtype=bool)
        for j, other in enumerate(layout.primitives):
            if j != i:
                covered |= other.contains(p, 0.0)
        exposed[layout.part_of[i]] += prim.area * (~covered).mean()
    expected = exposed / exposed.sum()
    n = 8000
    s = SHAPES[name](n, random_state=0, transform=False)
    observed = np.bincount(s.labels, minlength=len(expected)) / n
    sd = np.sqrt(expected * (1 - expected) / n)
    assert np.all(np.abs(observed - expected) <= 4 * sd + 0.003), (observed, expected)


@pytest.mark.parametrize("name", list(SHAPES))
def test_no_duplicate_points(name, clean_shapes):
    s = clean_shapes[name]
    assert len(np.unique(s.points, axis=0)) == len(s.points)


@pytest.mark.parametrize("name", ["cross", "l_shape", "plane"])
def test_deterministic_for_a_seed(name):
    a = SHAPES[name](1000, random_state=7)
    b = SHAPES[name](1000, random_state=7)
    c = SHAPES[name](1000, random_state=8)
    for field in ("points", "normals", "labels"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.allclose(a.points, c.points)


def test_generator_is_accepted_and_advanced():
    rng = np.random.default_rng(5)
    first = SHAPES["snowman"](500, random_state=rng)
    second = SHAPES["snowman"](500, random_state=rng)
    again = SHAPES["snowman"](500, random_state=np.random.default_rng(5))
    np.testing.assert_array_equal(first.points, again.points)
    assert not np.allclose(first.points, second.points)


@pytest.mark.parametrize("name", ["dumbbell", "table", "quadruped"])
@pytest.mark.parametrize("seed", [0, 11])
def test_transform_is_a_rotation_scale_and_translation(name, seed):
    plain = SHAPES[name](600, random_state=seed, transform=False)
    moved = SHAPES[name](600, random_state=seed, transform=True)
    np.testing.assert_array_equal(plain.labels, moved.labels)
    assert not np.allclose(plain.points, moved.points)
    ratio = pdist(moved.points) / pdist(plain.points)
    scale = float(np.median(ratio))
    assert 0.1 <= scale <= 10.0
    np.testing.assert_allclose(ratio, scale, rtol=1e-9)
    # Recover the rotation by Procrustes and check the normals turned with the points.
    p0 = plain.points - plain.points.mean(axis=0)
    p1 = (moved.points - moved.points.mean(axis=0)) / scale
    u, _, vt = np.linalg.svd(p0.T @ p1)
    rotation = (u @ vt).T
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-9)  # proper, no mirror
    np.testing.assert_allclose(p0 @ rotation.T, p1, atol=1e-9)
    np.testing.assert_allclose(plain.normals @ rotation.T, moved.normals, atol=1e-9)


def test_transform_differs_between_seeds():
    a = SHAPES["ellipsoid"](300, random_state=1)
    b = SHAPES["ellipsoid"](300, random_state=2)
    assert not np.allclose(a.points.mean(axis=0), b.points.mean(axis=0))


@pytest.mark.parametrize("n_points", [1, 2, 7])
def test_tiny_sizes_are_exact(n_points):
    s = SHAPES["quadruped"](n_points, random_state=0)
    assert s.points.shape == (n_points, 3) and s.labels.shape == (n_points,)


def test_default_size():
    assert SHAPES["cross"]().n_points == 8000


def test_make_shape_matches_the_function():
    a = make_shape("table", n_points=300, random_state=4, transform=False)
    b = SHAPES["table"](300, random_state=4, transform=False)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.part_names == b.part_names


def test_make_shape_unknown_name_lists_choices():
    with pytest.raises(InvalidInputError, match=r"shape must be one of 'dumbbell', .*'plane', got 'teapot'"):
        make_shape("teapot")


def test_make_shape_unknown_keyword():
    with pytest.raises(InvalidInputError, match="unknown keyword.*n_pts"):
        make_shape("cross", n_pts=10)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_points": 0}, "n_points must be at least 1"),
        ({"n_points": 2.5}, "n_points must be an integer"),
        ({"n_points": True}, "n_points must be an integer"),
        ({"random_state": "seed"}, "random_state must be"),
        ({"transform": "yes"}, "transform must be True or False"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        SHAPES["dumbbell"](**{"n_points": 100, **kwargs})


def test_shape_is_frozen(clean_shapes):
    with pytest.raises(dataclasses.FrozenInstanceError):
        clean_shapes["cross"].name = "other"


def test_noisy_moves_points_by_sigma_spacing(clean_shapes):
    clean = clean_shapes["cross"]
    spacing = _nn_spacing(clean.points).mean()
    before = clean.points.copy()
    out = noisy(clean, 0.3, random_state=2)
    np.testing.assert_array_equal(clean.points, before)  # the input is not modified
    np.testing.assert_allclose((out.points - clean.points).std(), 0.3 * spacing, rtol=0.05)
    np.testing.assert_array_equal(out.labels, clean.labels)
    np.testing.assert_array_equal(out.normals, clean.normals)
    assert out.name == clean.name and out.part_names == clean.part_names
    np.testing.assert_array_equal(noisy(clean, 0.3, random_state=2).points, out.points)
    np.testing.assert_array_equal(noisy(clean, 0.0).points, clean.points)


def test_noisy_rejects_bad_input(clean_shapes):
    with pytest.raises(InvalidInputError, match="sigma must be"):
        noisy(clean_shapes["cross"], -1.0)
    with pytest.raises(InvalidInputError, match="shape must be a SyntheticShape"):
        noisy(np.zeros((10, 3)), 0.1)


def test_demo_file_is_the_untransformed_quadruped():
    path = demo_path()
    assert path.name == "demo_quadruped.ply"
    assert path.stat().st_size <= 600_000
    ply = PlyData.read(str(path))
    assert ply.text is False and ply.byte_order == "<"
    vertex = ply["vertex"].data
    assert vertex.dtype.names == ("x", "y", "z", "nx", "ny", "nz", "part")
    assert all(vertex.dtype[k] == np.float32 for k in "x y z nx ny nz".split())
    assert np.issubdtype(vertex.dtype["part"], np.integer)
    shape = quadruped(datasets.DEMO_POINTS, random_state=0, transform=False)
    assert len(vertex) == 15_000
    points = np.column_stack([vertex["x"], vertex["y"], vertex["z"]])
    np.testing.assert_allclose(points, shape.points, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(vertex["part"], shape.labels)


def test_write_demo_regenerates_the_bundled_file(tmp_path):
    out = write_demo(tmp_path / "demo.ply")
    assert out == tmp_path / "demo.ply"
    assert out.read_bytes() == demo_path().read_bytes()
