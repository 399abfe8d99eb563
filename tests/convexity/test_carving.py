"""Open clouds: free space carved along sensor rays, viewpoints estimated, single-view scans decomposed."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from pointparts import ConvexityOptions, datasets, decompose
from pointparts._validation import thread_count
from pointparts._workers import can_fork
from pointparts.convexity import _pipeline, carving
from pointparts.convexity._pipeline import _BEHIND_ROWS, _behind, _Neighbours
from pointparts.convexity.carving import (
    assign_viewpoints,
    carved_grid,
    estimate_viewpoint,
    hidden_from,
    per_point_viewpoints,
    plate_grid,
)
from pointparts.convexity.visibility import visibility_matrix
from pointparts.errors import InvalidInputError, PointpartsWarning
from pointparts.evaluation import rand_index_error
from pointparts.evaluation.scan import ScanSettings, scan_mesh


def one_side(shape: datasets.SyntheticShape, direction, *, distance: float = 2.5):
    """The points of ``shape`` a camera sees from ``direction``: facing it and first in their pixel."""
    p, n = shape.points, shape.normals
    diagonal = float(np.linalg.norm(p.max(0) - p.min(0)))
    direction = np.asarray(direction, float) / np.linalg.norm(direction)
    viewpoint = p.mean(0) + distance * diagonal * direction
    ray = p - viewpoint
    depth = np.linalg.norm(ray, axis=1)
    u = np.cross(direction, [0.0, 0, 1] if abs(direction[2]) < 0.9 else [1.0, 0, 0])
    u /= np.linalg.norm(u)
    w = np.cross(direction, u)
    pixel = 0.01 * diagonal
    ij = np.floor(np.column_stack([ray @ u, ray @ w]) / (-(ray @ direction))[:, None] * depth.mean() / pixel)
    key = (ij[:, 0] - ij[:, 0].min()) * (ij[:, 1].max() - ij[:, 1].min() + 1) + ij[:, 1] - ij[:, 1].min()
    nearest = np.full(int(key.max()) + 1, np.inf)
    np.minimum.at(nearest, key.astype(int), depth)
    seen = (depth - nearest[key.astype(int)] < 2 * pixel) & (np.einsum("ij,ij->i", n, -ray) > 0)
    return seen, viewpoint


@pytest.fixture(scope="module")
def scanned_quadruped():
    shape = datasets.quadruped(24000, random_state=0)
    seen, viewpoint = one_side(shape, [1.0, 0.2, 0.5])
    return shape, seen, viewpoint


def test_carving_keeps_what_lies_behind_the_seen_surface_and_frees_the_rest():
    """A half-sphere seen from above: its inside (behind the surface) stays occupied, so two rim
    points see each other through it; the space above it and around it is free."""
    k = np.arange(4000) + 0.5
    z = 1 - k / 4000
    phi = np.pi * (1 + 5**0.5) * k
    cap = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z])
    grid = carved_grid(cap, np.array([0.0, 0, 6]), resolution=48)
    assert grid.contains(np.array([[0.0, 0, 0.5], [0.0, 0, 0.05]])).all()  # under the dome
    assert not grid.contains(np.array([[0.0, 0, 1.3], [1.3, 0, 0.5], [0.0, 1.2, 0.2]])).any()
    rim = np.array([[1.0, 0, 0.02], [-1.0, 0, 0.02], [0.0, 0, 1.0]])
    assert visibility_matrix(grid, rim).all()  # chords of a convex cap run through the unseen inside


def test_carving_frees_the_space_outside_the_silhouette():
    """Rays that hit nothing are empty: a cell beside the object, seen from above, is free."""
    points = datasets.dumbbell(6000, random_state=0).points
    grid = carved_grid(points, points.mean(0) + np.array([0.0, 0, 8]), resolution=48)
    lo, hi = points.min(0), points.max(0)
    assert not grid.contains(np.array([[lo[0] - 0.2, lo[1] - 0.2, hi[2]]]))[0]  # off to the side: free


def test_carving_in_chunks_and_from_several_views_is_the_union_of_the_views(monkeypatch):
    """The cells are projected a chunk at a time, and a second view tests only what the first did
    not free: the same grid as one pass over every cell, and the union of the views' free space."""
    points = datasets.dumbbell(6000, random_state=0).points
    above, beside = points.mean(0) + np.array([0.0, 0, 8]), points.mean(0) + np.array([8.0, 0, 0])
    both = np.where((np.arange(6000) % 2 == 0)[:, None], above, beside)
    whole = {name: carved_grid(points, vp, resolution=40) for name, vp in
             [("above", above), ("beside", beside), ("both", both)]}
    monkeypatch.setattr(carving, "_CELLS_AT_ONCE", 997)
    for name, vp in [("above", above), ("both", both)]:
        chunked = carved_grid(points, vp, resolution=40)
        assert np.array_equal(chunked.occupied, whole[name].occupied)
    shell = whole["both"].shell
    free_either = (~whole["above"].occupied | ~whole["beside"].occupied) & ~shell
    assert np.array_equal(~whole["both"].occupied, free_either)
    assert free_either.sum() > (~whole["above"].occupied).sum()  # the second view frees more


def test_viewpoint_estimated_on_the_camera_side(scanned_quadruped):
    shape, seen, viewpoint = scanned_quadruped
    estimate, hidden = estimate_viewpoint(shape.points[seen])
    centre = shape.points[seen].mean(0)
    cos = (estimate - centre) @ (viewpoint - centre) / np.linalg.norm(estimate - centre) / np.linalg.norm(
        viewpoint - centre)
    assert cos > 0.95 and hidden < 0.05
    assert hidden_from(shape.points, viewpoint) > 0.3  # the whole closed animal is not one view


@pytest.mark.slow
def test_single_view_scan_recovers_its_visible_parts(scanned_quadruped):
    """The body, legs, neck-and-head and tail seen from one side come out as parts, with the
    viewpoint given or estimated, instead of the fuzzy fallback."""
    shape, seen, viewpoint = scanned_quadruped
    p, n, truth = shape.points[seen], shape.normals[seen], shape.labels[seen]
    given = decompose(p, n, viewpoint)
    estimated = decompose(p)
    for result in (given, estimated):
        assert result.params["method"] == "convexity" and result.params["fell_back_from"] is None
        assert result.params["occupancy"].startswith("carved")
        assert rand_index_error(truth, result.labels) < 0.1
    assert given.params["occupancy"] == "carved from the given viewpoint"


@pytest.mark.slow
def test_single_view_scan_is_stable_across_seeds(scanned_quadruped):
    shape, seen, viewpoint = scanned_quadruped
    p, n = shape.points[seen], shape.normals[seen]
    runs = [decompose(p, n, viewpoint, random_state=seed).labels for seed in (0, 1, 2)]
    for other in runs[1:]:
        assert rand_index_error(runs[0], other) < 0.05


@pytest.mark.slow
def test_a_scan_of_the_dumbbell_splits_its_seen_halves():
    shape = datasets.dumbbell(12000, random_state=1)
    seen, viewpoint = one_side(shape, [0.0, 1.0, 0.3])
    result = decompose(shape.points[seen], None, viewpoint)
    assert rand_index_error(shape.labels[seen], result.labels) < 0.08


def test_a_single_view_is_read_on_max_points_as_without_the_closed_trial(scanned_quadruped):
    """A scan from its given viewpoint is not tried on the sparser ``max_closed_points`` subset:
    read on ``max_points``, with the labels of a run that could not try it."""
    shape, seen, viewpoint = scanned_quadruped
    runs = [decompose(shape.points[seen], shape.normals[seen], viewpoint,
                      method=ConvexityOptions(max_closed_points=m, max_points=4000, n_samples=500))
            for m in (2000, 4000)]
    assert runs[0].params["read_points"] == runs[1].params["read_points"] == 4000
    assert runs[0].params["occupancy"] == "carved from the given viewpoint"
    assert np.array_equal(runs[0].labels, runs[1].labels)


@pytest.mark.parametrize("scan", [False, True], ids=["closed", "one side"])
def test_a_viewpoint_among_the_points_is_not_used_and_said_once(scan):
    """A viewpoint with points on every side (a file's default 0, 0, 0 at the cloud's centre): one
    warning, also when the cloud is first tried on ``max_closed_points`` and, open, read again on
    more, and the labels of the cloud given no viewpoint."""
    shape = datasets.dumbbell(6000 if scan else 3000, random_state=2)
    seen = one_side(shape, [0.0, 1.0, 0.3])[0] if scan else np.ones(len(shape.points), bool)
    points, normals = shape.points[seen], shape.normals[seen]
    options = ConvexityOptions(max_closed_points=2000, n_samples=300)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        given = decompose(points, normals, points.mean(0), method=options, random_state=0)
    said = [str(w.message) for w in caught if issubclass(w.category, PointpartsWarning)]
    assert len(said) == 1 and "points on every side of it" in said[0]
    none = decompose(points, normals, method=options, random_state=0)
    assert given.params["occupancy"] == none.params["occupancy"] == (
        "carved from an estimated viewpoint" if scan else "winding number")
    assert np.array_equal(given.labels, none.labels)


def test_a_point_behind_its_viewpoint_is_found_in_any_chunk():
    """``_behind`` reads the cloud in chunks: a point behind the sensor in the last one counts."""
    rng = np.random.default_rng(5)
    n = _BEHIND_ROWS + 10
    points = rng.uniform(-1, 1, (n, 3))
    views = np.tile([0.0, 0.0, 10.0], (n, 1))
    assert not _behind(points, views)
    points[-1] = [0.0, 0.0, 11.0]
    assert _behind(points, views)


def test_a_plate_from_the_pipelines_neighbour_query_is_the_plate_of_its_own_query():
    """The pipeline hands its 65-neighbour distances to the plate: the same grid as a fresh query."""
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-1, 1, (3000, 2)) * [1.0, 0.4], np.zeros(3000)]) @ [
        [0.8, 0.6, 0.0], [-0.6, 0.8, 0.0], [0.0, 0.0, 1.0]]
    fresh = plate_grid(points, resolution=48)
    reused = carving._plate_grid(points, _Neighbours.of(points).distances, resolution=48)
    assert np.array_equal(fresh.origin, reused.origin) and fresh.cell == reused.cell
    assert np.array_equal(fresh.shell, reused.shell) and np.array_equal(fresh.occupied, reused.occupied)
    assert fresh.shell.sum() > 0 and np.array_equal(fresh.occupied, fresh.shell)


def test_viewpoints_of_a_merged_cloud_are_assigned_and_checked():
    g = np.stack(np.meshgrid(np.linspace(-1, 1, 20), np.linspace(-1, 1, 20)), -1).reshape(-1, 2)
    sheets = np.vstack([np.column_stack([g, np.zeros(400)]), np.column_stack([g, np.ones(400)])])
    views = assign_viewpoints(sheets, np.array([[0.0, 0, -9], [0.0, 0, 9]]))
    assert (views[:400, 2] == -9).all() and (views[400:, 2] == 9).all()
    with pytest.raises(InvalidInputError, match=r"shape \(3,\) or \(n, 3\)"):
        per_point_viewpoints(np.zeros((2, 3)), 800)


def test_stray_points_are_left_out_and_take_their_nearest_points_label(rng):
    """Strays scattered in the bounding box, away from the surface (a scanner's outliers), do not
    change the parts: the surface gets the labels it gets without them, each stray its nearest
    surface point's."""
    shape = datasets.dumbbell(4000, random_state=0)
    p, n = shape.points, shape.normals
    lo, hi = p.min(0), p.max(0)
    candidates = lo + rng.random((4000, 3)) * (hi - lo)
    gap = cKDTree(p).query(candidates)[0]
    strays = candidates[gap > 0.15 * np.linalg.norm(hi - lo)][:40]
    assert len(strays) == 40
    clean = decompose(p, n)
    dirty = decompose(np.vstack([p, strays]), np.vstack([n, rng.normal(size=(40, 3))]))
    assert dirty.params["isolated_points"] == 40 and clean.params["isolated_points"] == 0
    assert np.array_equal(dirty.labels[:len(p)], clean.labels)
    assert np.array_equal(dirty.labels[len(p):], clean.labels[cKDTree(p).query(strays)[1]])


def test_a_cup_seen_into_its_bowl_is_not_cut_into_tiles():
    """A cup without a handle (a solid of revolution, rounded inside and out) scanned from above.

    The pieces of its bowl meet without a crease, but their inner radii are the depths of the
    shadows behind them, which change along one smooth surface. Across their wide boundaries the
    thickness test is skipped (``wide_neck``) and the cup falls into a few parts; with the test
    kept everywhere it is cut into tiles.
    """
    t = np.linspace(0.0, np.pi / 2, 8)
    outer = np.column_stack([0.7 + 0.3 * np.sin(t), 0.3 - 0.3 * np.cos(t)])  # (0.7, 0) to (1, 0.3)
    inner = np.column_stack([0.6 + 0.3 * np.cos(t), 0.4 - 0.3 * np.sin(t)])  # (0.9, 0.4) to (0.6, 0.1)
    cup = trimesh.creation.revolve(np.vstack([[0, 0], outer, [1, 2], [0.9, 2], inner, [0, 0.1]]), sections=64)
    viewpoint = np.array([0.0, -2.0, 7.5])
    shot = scan_mesh(cup.vertices, cup.faces, 12000, viewpoint=viewpoint, random_state=0)
    kept = decompose(shot.points, shot.normals, viewpoint=viewpoint, random_state=0)
    tiles = decompose(shot.points, shot.normals, viewpoint=viewpoint, random_state=0,
                      method=ConvexityOptions(wide_neck=None))
    assert kept.params["occupancy"].startswith("carved from")
    assert kept.n_parts <= 6 and tiles.n_parts >= 2 * kept.n_parts
    whole = np.zeros(len(shot.points), dtype=int)
    assert rand_index_error(kept.labels, whole) < rand_index_error(tiles.labels, whole) - 0.1


@pytest.mark.parametrize("noise", [0.0, 0.005])
def test_a_shoulder_whose_riser_the_view_hides_cuts_the_shaft(noise):
    """A shaft of radius 1 on one of 0.9, seen from above its shoulder: the riser is not scanned.

    The two cylinders' surfaces have parallel normals and no point lies on the riser between
    them, so neither the samples' normals nor the kinks see a crease there, and the shaft is one
    part. The chords over the hidden riser leave the samples' tangent plane (``min_step``): the
    shaft splits at its shoulder, also under depth noise of 0.5 % of the diagonal.
    """
    profile = np.array([[0, 0], [0.9, 0], [0.9, 1], [1, 1], [1, 2], [0, 2]])
    shaft = trimesh.creation.revolve(profile, sections=64)
    viewpoint = np.array([0.0, -7.0, 3.5])
    shot = scan_mesh(shaft.vertices, shaft.faces, 12000, viewpoint=viewpoint, random_state=0,
                     settings=ScanSettings(noise=noise))
    face_normals = shaft.face_normals[shot.face_index]
    assert not (face_normals[:, 2] < -0.9).any()  # the riser faces down: hidden
    upper = shaft.triangles_center[shot.face_index][:, 2] > 1.0
    cut = decompose(shot.points, shot.normals, viewpoint=viewpoint, random_state=0)
    whole = decompose(shot.points, shot.normals, viewpoint=viewpoint, random_state=0,
                      method=ConvexityOptions(min_step=None))
    assert cut.params["occupancy"].startswith("carved from")
    assert whole.n_parts == 1
    assert cut.n_parts == 2 and rand_index_error(cut.labels, upper.astype(int)) < 0.01


@pytest.mark.skipif(not can_fork() or thread_count() < 2, reason="the graph is forked on Linux, on 2+ cores")
def test_a_single_views_graph_built_beside_its_grid_has_its_steps(monkeypatch):
    """A single view from its viewpoint: the graph built in a forked process while the grid is carved
    takes the normals turned to the sensor and the steps over the hidden riser, so the shaft splits
    at its shoulder as with n_jobs=1. Without the viewpoint the grid is carved from an estimated one,
    which the fork did not foresee: that graph is dropped and this process builds its own."""
    results = []

    class Recorded(_pipeline.Forked):
        def result(self):
            results.append(super().result())
            return results[-1]

    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setattr(_pipeline, "Forked", Recorded)
    profile = np.array([[0, 0], [0.9, 0], [0.9, 1], [1, 1], [1, 2], [0, 2]])
    shaft = trimesh.creation.revolve(profile, sections=64)
    viewpoint = np.array([0.0, -7.0, 3.5])
    shot = scan_mesh(shaft.vertices, shaft.faces, 12000, viewpoint=viewpoint, random_state=0)
    serial = decompose(shot.points, shot.normals, viewpoint=viewpoint, n_jobs=1)
    assert results == []
    beside = decompose(shot.points, shot.normals, viewpoint=viewpoint)
    assert len(results) == 1 and isinstance(results[0], _pipeline._SampleGraph)
    assert beside.n_parts == 2 and np.array_equal(beside.labels, serial.labels)
    estimated = decompose(shot.points, shot.normals)
    assert estimated.params["occupancy"] == "carved from an estimated viewpoint" and len(results) == 1
    assert np.array_equal(estimated.labels, decompose(shot.points, shot.normals, n_jobs=1).labels)
