"""Tests of pointparts.convexity.visibility: farthest-point samples and lines of sight."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.convexity.inside import OccupancyGrid, occupancy_grid
from pointparts.convexity.visibility import farthest_point_samples, segment_visibility, visibility_matrix
from pointparts.errors import InvalidInputError


def _l_grid() -> OccupancyGrid:
    """Cells of an L: the row y = 0 and the column x = 0 of a 9 x 9 slab, 3 cells thick in z."""
    occ = np.zeros((9, 9, 3), dtype=bool)
    occ[:, 0:2, :] = True
    occ[0:2, :, :] = True
    return OccupancyGrid(origin=np.zeros(3), cell=1.0, occupied=occ, shell=occ, closed=True, ambiguity=0.0)


def test_l_of_cells_hand_made():
    grid = _l_grid()
    tip_x, corner, tip_y = [8.0, 0.5, 1], [0.5, 0.5, 1], [0.5, 8.0, 1]
    a = np.array([tip_x, tip_x, corner, [4.0, 0.0, 1]])
    b = np.array([corner, tip_y, tip_y, [0.0, 4.0, 1]])
    # Along an arm: visible; tip to tip across the missing quadrant: not; the short diagonal
    # (4, 0) - (0, 4) passes (2, 2), outside the arms.
    assert segment_visibility(grid, a, b).tolist() == [True, False, True, False]


def test_matrix_symmetric_with_true_diagonal():
    grid = _l_grid()
    pts = np.array([[8.0, 0.5, 1], [0.5, 0.5, 1], [0.5, 8.0, 1], [5.0, 1.0, 1]])
    vis = visibility_matrix(grid, pts)
    assert (vis == vis.T).all() and vis.diagonal().all()
    assert vis.astype(int).tolist() == [[1, 1, 0, 1], [1, 1, 1, 1], [0, 1, 1, 0], [1, 1, 0, 1]]


def test_matches_brute_force_walk(rng):
    occ = np.ones((16, 16, 16), dtype=bool)
    for _ in range(6):  # a few solid blocks of free cells
        x, y, z = rng.integers(0, 13, 3)
        occ[x:x + 3, y:y + 3, z:z + 3] = False
    grid = OccupancyGrid(origin=np.zeros(3), cell=1.0, occupied=occ, shell=occ, closed=True, ambiguity=0.0)
    cells = np.argwhere(occ)
    pts = cells[rng.choice(len(cells), 60, replace=False)].astype(float)
    vis = visibility_matrix(grid, pts)
    i, j = np.triu_indices(60, 1)
    brute = np.ones(len(i), dtype=bool)
    for t in np.linspace(0, 1, 200):
        q = np.rint(pts[i] + t * (pts[j] - pts[i])).astype(int)
        brute &= occ[q[:, 0], q[:, 1], q[:, 2]]
    # Sphere tracing takes steps of one cell and may cut a corner the dense walk catches.
    agree = (vis[i, j] == brute).mean()
    assert agree > 0.97


def test_dumbbell_ends_cannot_see_each_other(dumbbell):
    grid = occupancy_grid(dumbbell.points, dumbbell.normals, resolution=64)
    idx = farthest_point_samples(dumbbell.points, 400)
    vis = visibility_matrix(grid, dumbbell.points[idx])
    lab = dumbbell.labels[idx]
    names = dumbbell.part_names
    ends = [names.index("left_ball"), names.index("right_ball")]
    a, b = (lab == ends[0]), (lab == ends[1])
    # Within one sphere nearly all pairs see each other; across the two spheres few do.
    assert vis[np.ix_(a, a)].mean() > 0.9
    assert vis[np.ix_(a, b)].mean() < 0.1


def test_farthest_point_samples_spread(sphere):
    pts, _ = sphere
    idx = farthest_point_samples(pts, 100)
    assert len(np.unique(idx)) == 100
    d = np.linalg.norm(pts[idx][:, None] - pts[idx][None], axis=2) + np.eye(100) * 9
    # 100 even samples on the unit sphere are about 0.35 apart; none are close together.
    assert d.min() > 0.2
    assert farthest_point_samples(pts, 5000).size == len(pts)


def test_errors():
    grid = _l_grid()
    with pytest.raises(InvalidInputError, match="same shape"):
        segment_visibility(grid, np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(InvalidInputError, match="n_samples"):
        farthest_point_samples(np.zeros((4, 3)), 0)


def test_farthest_point_samples_are_those_of_the_plain_definition():
    # Each next sample is the point farthest from all samples so far, recomputed from scratch.
    pts = np.random.default_rng(4).normal(size=(3000, 3)) * [3.0, 1.0, 0.5]
    pts[1500:1600] = pts[:100]  # coincident points make ties
    expected = [int(np.argmax(((pts - pts.mean(axis=0)) ** 2).sum(axis=1)))]
    nearest = np.full(len(pts), np.inf)
    for _ in range(299):
        nearest = np.minimum(nearest, ((pts - pts[expected[-1]]) ** 2).sum(axis=1))
        expected.append(int(np.argmax(nearest)))
    got = farthest_point_samples(pts, 300)
    assert np.allclose(np.linalg.norm(pts[got] - pts[expected], axis=1), 0.0)


def test_lines_of_sight_are_the_same_on_any_number_of_threads(monkeypatch, rng):
    """160,000 segments through a grid with free blocks, walked on one thread and split over
    three: the same answer for every segment."""
    import pointparts.convexity.visibility as visibility

    occ = np.ones((20, 20, 20), dtype=bool)
    for _ in range(10):
        x, y, z = rng.integers(0, 17, 3)
        occ[x:x + 4, y:y + 4, z:z + 4] = False
    grid = OccupancyGrid(origin=np.zeros(3), cell=1.0, occupied=occ, shell=occ, closed=True, ambiguity=0.0)
    a, b = rng.uniform(0, 19, (2, 160_000, 3))
    chunks = []
    walk = visibility._trace_chunk
    monkeypatch.setattr(visibility, "_trace_chunk", lambda *args: chunks.append(len(args[2])) or walk(*args))
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    one = segment_visibility(grid, a, b)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    three = segment_visibility(grid, a, b)
    assert chunks == [160_000, 53_334, 53_333, 53_333]
    assert np.array_equal(one, three) and 0.2 < one.mean() < 0.9
