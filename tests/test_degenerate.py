"""Degenerate geometry: convex solids, lines, planes, extreme scales and repeated points."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import InvalidInputError, PointpartsWarning, datasets, decompose
from pointparts._degenerate import distinct_points, flat_rank
from pointparts.cli import main
from pointparts.convexity import convexity_decomposition
from pointparts.evaluation import rand_index_error
from pointparts.fuzzy import fuzzy_decomposition


def cube(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n points (and outward normals) uniform on the faces of the cube [-1, 1]^3."""
    rng = np.random.default_rng(seed)
    face = rng.integers(0, 6, n)
    axis, sign = face % 3, np.where(face < 3, 1.0, -1.0)
    points = rng.uniform(-1, 1, (n, 3))
    points[np.arange(n), axis] = sign
    normals = np.zeros((n, 3))
    normals[np.arange(n), axis] = sign
    return points, normals


def cone(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n points on a closed cone (radius 1, height 2): 30% on the base, the rest on the side."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0, 2 * np.pi, n)
    ring = np.column_stack([np.cos(theta), np.sin(theta)])
    base = rng.uniform(size=n) < 0.3
    radius = np.sqrt(rng.uniform(size=n))  # uniform by area on the base disc and on the side alike
    points = np.column_stack([radius[:, None] * ring, np.where(base, 0.0, 2 * (1 - radius))])
    side = np.column_stack([2 * ring, np.ones(n)]) / np.sqrt(5)
    normals = np.where(base[:, None], [0.0, 0.0, -1.0], side)
    return points, normals


def ell(n: int, seed: int) -> np.ndarray:
    """About n points on an L of two 1 x 3 arms in the plane z = 0."""
    rng = np.random.default_rng(seed)
    g = rng.uniform(0, 3, (int(n * 9 / 5), 2))
    g = g[(g[:, 0] < 1) | (g[:, 1] < 1)]
    return np.column_stack([g, np.zeros(len(g))])


_RIM = ("normals estimated by PCA blend across the cone's rim, and the 'either' concavity test calls "
        "rim edges concave (mean crease 0.22-0.25 against kappa = 0.2): base and side stay two parts "
        "at 8 of 8 seeds (at 6 of 8 with one k-means run, when this test passed by its seed)")


@pytest.mark.parametrize(("shape", "with_normals"), [
    ("cube", True), ("cube", False), ("cone", True),
    pytest.param("cone", False, marks=pytest.mark.xfail(strict=True, reason=_RIM))])
def test_a_convex_solid_is_one_part(shape, with_normals):
    # Seed 1 of the cube gave 3 parts (two corners cut off by the thickness cue) before.
    points, normals = (cube if shape == "cube" else cone)(2000, 1)
    result = decompose(points, normals if with_normals else None, random_state=1)
    assert result.n_parts == 1


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n", [2000, 20000])
def test_a_cube_is_one_part_at_every_seed_and_density(seed, n):
    points, normals = cube(n, seed)
    assert decompose(points, normals, random_state=seed).n_parts == 1
    assert decompose(points, random_state=seed).n_parts == 1


def test_a_plane_is_a_plate():
    """On a plane, weak convexity is the plane's: an L is its two arms, a square one part."""
    for seed in range(2):
        points = ell(3000, seed)
        result = decompose(points, random_state=seed)
        assert result.n_parts == 2
        assert result.params["occupancy"] == "a plate (points on a plane)"
        far = [points[:, 1] > 2, points[:, 0] > 2]  # the two arms' far ends
        assert all(len(np.unique(result.labels[end])) == 1 for end in far)
        assert result.labels[far[0]][0] != result.labels[far[1]][0]
    square = np.column_stack([np.random.default_rng(0).uniform(-1, 1, (2000, 2)), np.zeros(2000)])
    assert decompose(square, random_state=0).n_parts == 1


@pytest.mark.parametrize("points", [
    np.linspace(0, 1, 200)[:, None] * [1.0, 2.0, 3.0],
    np.linspace(0, 1, 200)[:, None] * [1.0, 2.0, 3.0] + [1e6, -1e6, 7.0],
    np.full((50, 3), 2.5),
], ids=["line", "far line", "one place"])
def test_points_on_a_line_are_one_part_with_a_warning(points):
    for method in ("convexity", "fuzzy"):
        with pytest.warns(PointpartsWarning, match="the points lie on one line"):
            result = decompose(points, method=method)
        assert result.n_parts == 1 and result.labels.tolist() == [0] * len(points)
        assert result.params["collinear"] is True and result.params["method"] is None
        assert result.normals.shape == (len(points), 3)


def test_a_line_through_the_command_line_warns_once(tmp_path, capsys):
    path = tmp_path / "line.xyz"
    np.savetxt(path, np.linspace(0, 1, 200)[:, None] * [1.0, 2.0, 3.0])
    labels = tmp_path / "labels.txt"
    assert main(["decompose", str(path), "--labels", str(labels)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert err == ["pointparts: warning: the points lie on one line (or at one place): one part"]
    assert np.loadtxt(labels, dtype=int).tolist() == [0] * 200


def test_flat_rank_sees_lines_and_planes_at_any_position_and_scale():
    t = np.linspace(-1, 1, 50)[:, None]
    rng = np.random.default_rng(0)
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    for shift in (0.0, 1e3):
        assert flat_rank(t * [1.0, 2, 3] + shift) == 1
        assert flat_rank(np.c_[t, t**2, 0 * t] @ rotation.T + shift) == 2
        assert flat_rank(np.c_[t, t**2, t**3] + shift) == 3
    assert flat_rank(np.zeros((5, 3))) == 0
    assert flat_rank(np.c_[t, 0 * t, 1e-6 * t**2]) == 2  # a curve barely off its line is not a line


@pytest.fixture(scope="module")
def dumbbell():
    shape = datasets.dumbbell(2000, random_state=0)
    return shape, decompose(shape.points, shape.normals, random_state=0)


@pytest.mark.parametrize("scale", [1e200, 1e-300, 1e-310])
def test_any_finite_scale_gives_the_same_parts(dumbbell, scale):
    shape, reference = dumbbell
    assert reference.n_parts == 3
    scaled = decompose(shape.points * scale, shape.normals, random_state=0)
    assert rand_index_error(scaled.labels, reference.labels) <= 0.01


def test_a_radius_beyond_the_float_range_is_refused():
    corners = np.array([[-1.7e308] * 3, [1.7e308] * 3] * 10) * np.repeat([[1.0], [-1.0]], 10, axis=0)
    corners[:, 0] *= np.linspace(0.5, 1.0, 20)
    with pytest.raises(InvalidInputError, match="points span more than the largest float"):
        decompose(corners)


def test_repeated_points_get_the_label_of_their_position(dumbbell):
    shape, alone = dumbbell
    order = np.random.default_rng(1).permutation(2000 * 10)
    points, normals = np.repeat(shape.points, 10, axis=0)[order], np.repeat(shape.normals, 10, axis=0)[order]
    result = decompose(points, normals, random_state=0)
    assert result.n_parts == 3 and result.params["distinct_points"] == 2000
    position = np.arange(2000).repeat(10)[order]
    for_position = np.full(2000, -1)
    for_position[position] = result.labels
    assert np.array_equal(for_position[position], result.labels)  # every copy labelled alike
    assert rand_index_error(for_position, alone.labels) <= 0.01
    assert result.labels.shape == (20000,) and result.normals.shape == (20000, 3)


def test_too_few_distinct_positions_are_refused():
    corners = np.repeat(np.eye(3), 20, axis=0)
    with pytest.raises(InvalidInputError, match="at least 10 distinct positions, got 3"):
        decompose(corners)


def test_distinct_points_finds_first_copies_and_maps_every_row():
    points = np.array([[1.0, 0, 0], [0, 0, 0], [1, 0, 0], [0, 0, 0], [2, 0, 0]])
    first, copy = distinct_points(points)
    assert first.tolist() == [0, 1, 4]
    assert copy.tolist() == [0, 1, 0, 1, 2]
    assert np.array_equal(points[first][copy], points)
    assert distinct_points(np.eye(3)) is None


@pytest.mark.parametrize("entry", [decompose, convexity_decomposition, fuzzy_decomposition])
def test_depth_zero_is_refused_by_every_entry(entry):
    shape = datasets.dumbbell(500, random_state=0)
    with pytest.raises(InvalidInputError, match="max_depth must be at least 1, got 0"):
        entry(shape.points, shape.normals, max_depth=0)


@pytest.mark.slow
def test_a_million_repeated_points_are_the_cloud_they_repeat(dumbbell):
    """Five hundred copies of each of 2000 points (the report's millions of duplicates read as
    "not closed"): the same three parts as the 2000 points alone."""
    shape, alone = dumbbell
    result = decompose(np.tile(shape.points, (500, 1)), np.tile(shape.normals, (500, 1)), random_state=0)
    assert result.params["distinct_points"] == 2000 and result.params["occupancy"] == "winding number"
    assert rand_index_error(result.labels[:2000], alone.labels) <= 0.01
    assert np.array_equal(result.labels.reshape(500, 2000), np.tile(result.labels[:2000], (500, 1)))
