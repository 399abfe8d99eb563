"""Tests of pointparts.convexity.inside: winding numbers and the occupancy grid."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
from scipy import ndimage

from pointparts import ConvexityOptions
from pointparts.convexity import inside
from pointparts.convexity._pipeline import _occupancy
from pointparts.convexity.inside import _clearance_field, occupancy_grid, point_areas, winding_number
from pointparts.errors import InvalidInputError


def _fibonacci_sphere(n: int, radius: float = 1.0) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5**0.5) * k
    r = np.sqrt(1.0 - z**2)
    return radius * np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _box_surface(lo: np.ndarray, hi: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Regular samples on the 6 faces of a box, with outward normals (edges sampled once per face)."""
    pts, nrm = [], []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        gu = np.arange(lo[u], hi[u] + 1e-9, spacing)
        gv = np.arange(lo[v], hi[v] + 1e-9, spacing)
        uu, vv = np.meshgrid(gu, gv, indexing="ij")
        for side, value in ((-1.0, lo[axis]), (1.0, hi[axis])):
            p = np.zeros((uu.size, 3))
            p[:, u], p[:, v], p[:, axis] = uu.ravel(), vv.ravel(), value
            n = np.zeros_like(p)
            n[:, axis] = side
            pts.append(p)
            nrm.append(n)
    return np.concatenate(pts), np.concatenate(nrm)


def _closed_cylinder(radius: float, length: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples on a cylinder along z with its two caps, with outward normals."""
    t = np.linspace(0.0, 2 * np.pi, int(2 * np.pi * radius / spacing), endpoint=False)
    tt, zz = np.meshgrid(t, np.arange(-length / 2, length / 2 + 1e-9, spacing))
    side = np.column_stack([radius * np.cos(tt.ravel()), radius * np.sin(tt.ravel()), zz.ravel()])
    pts, nrm = [side], [side * [1, 1, 0] / radius]
    g = np.arange(-radius, radius, spacing)
    xx, yy = np.meshgrid(g, g)
    disc = xx**2 + yy**2 < radius**2
    for z in (-length / 2, length / 2):
        pts.append(np.column_stack([xx[disc], yy[disc], np.full(disc.sum(), z)]))
        nrm.append(np.tile([0.0, 0.0, np.sign(z)], (int(disc.sum()), 1)))
    return np.concatenate(pts), np.concatenate(nrm)


def test_point_areas_sum_to_sphere_area():
    pts = _fibonacci_sphere(3000)
    np.testing.assert_allclose(point_areas(pts).sum(), 4 * np.pi, rtol=0.08)


def test_winding_number_inside_outside_and_flip(sphere):
    pts, nrm = sphere
    queries = np.array([[0.0, 0, 0], [0.5, 0.2, -0.3], [0, 0, 2.0], [3.0, 1, 0]])
    w = winding_number(pts, nrm, queries)
    np.testing.assert_allclose(w, [1, 1, 0, 0], atol=0.1)  # areas of a lattice: 8% high
    np.testing.assert_allclose(winding_number(pts, -nrm, queries), [-1, -1, 0, 0], atol=0.1)


def test_winding_number_of_one_dipole_is_worked_out_by_hand():
    """One point of area 4π at the origin, normal +x: w(q) = (p - q)·n / |p - q|³."""
    queries = np.array([[-2.0, 0, 0], [0, 3.0, 0], [1.0, 1, 0]])
    w = winding_number(np.zeros((1, 3)), np.array([[1.0, 0, 0]]), queries, areas=np.array([4 * np.pi]))
    np.testing.assert_allclose(w, [2 / 8, 0.0, -1 / 2**1.5], rtol=1e-6)  # float32 after the distances


def test_winding_number_exact_sum_and_libigl_agree(monkeypatch, sphere):
    """Few pairs are summed exactly; beyond ``_EXACT_PAIRS`` libigl evaluates them, or the exact
    sum again without libigl: the same values either way."""
    pts, nrm = sphere
    queries = np.array([[0.0, 0, 0], [0.3, 0, 0.1], [0, 0, 1.8], [0.0, 0, 1.1]])
    exact = winding_number(pts, nrm, queries)
    np.testing.assert_allclose(exact, [1, 1, 0, 0], atol=0.1)
    monkeypatch.setattr(inside, "_EXACT_PAIRS", 0)
    if importlib.util.find_spec("igl") is not None:
        np.testing.assert_allclose(winding_number(pts, nrm, queries), exact, atol=0.02)
    import builtins

    real_import = builtins.__import__

    def no_igl(name, *args, **kwargs):
        if name == "igl":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_igl)
    np.testing.assert_array_equal(winding_number(pts, nrm, queries), exact)


def test_sphere_grid_is_closed_and_filled():
    pts = _fibonacci_sphere(4000)
    grid = occupancy_grid(pts, pts, resolution=40)
    assert grid.closed
    assert grid.ambiguity < 0.05
    inner = _fibonacci_sphere(200, radius=0.6)
    assert grid.contains(inner).all()
    assert not grid.contains(_fibonacci_sphere(200, radius=1.4)).any()
    # The interior (occupied, not shell) holds the centre; the shell is near the surface only.
    centre_cell = grid.cells(np.zeros((1, 3)))[0]
    assert grid.inside[tuple(centre_cell)]


@pytest.mark.parametrize("ratio", [0.1, 0.5, 2.0])
def test_thin_wall_survives(ratio):
    """A plate whose thickness is `ratio` times the sampling spacing stays occupied along its length."""
    spacing = 0.02
    lo = np.array([-0.5, -0.5, -ratio * spacing / 2])
    pts, nrm = _box_surface(lo, -lo, spacing)
    grid = occupancy_grid(pts, nrm, resolution=64)
    assert grid.closed
    line = np.column_stack([np.linspace(-0.45, 0.45, 200), np.zeros(200), np.zeros(200)])
    assert grid.contains(line).all()
    # Away from the plate the space is free.
    assert not grid.contains(line + [0, 0, 0.2]).any()


@pytest.mark.parametrize("radius", [0.05, 0.1, 0.2, 0.4])
def test_inner_radius_of_a_tube_is_its_radius(radius):
    """Along the middle of a tube the inner radius is the tube's radius, to within two cells."""
    pts, nrm = _closed_cylinder(radius, 2.0, 0.01)
    grid = occupancy_grid(pts, nrm, resolution=128)
    middle = np.abs(pts[:, 2]) < 0.5
    r = grid.inner_radius(pts[middle], nrm[middle])
    assert np.abs(r - radius).max() <= 2.0 * grid.cell
    assert abs(np.median(r) - radius) <= 1.5 * grid.cell


def test_inner_radius_of_a_thin_plate_is_at_least_half_a_cell():
    spacing = 0.02
    lo = np.array([-0.5, -0.5, -0.05 * spacing])
    pts, nrm = _box_surface(lo, -lo, spacing)
    grid = occupancy_grid(pts, nrm, resolution=64)
    face = (np.abs(pts[:, 0]) < 0.3) & (np.abs(pts[:, 1]) < 0.3)
    r = grid.inner_radius(pts[face], nrm[face])
    np.testing.assert_allclose(r, 0.5 * grid.cell, atol=1.0 * grid.cell)


def test_winding_numbers_on_a_subset_decide_the_same_cells():
    pts = _fibonacci_sphere(20000)
    full = occupancy_grid(pts, pts, resolution=48)
    sub = occupancy_grid(pts, pts, resolution=48, max_winding_points=2000)
    assert sub.closed and np.array_equal(sub.shell, full.shell)
    assert (sub.occupied != full.occupied).mean() < 0.001


def test_thick_box_interior_is_inside_not_shell():
    pts, nrm = _box_surface(np.array([-0.5, -0.5, -0.5]), np.array([0.5, 0.5, 0.5]), 0.02)
    grid = occupancy_grid(pts, nrm, resolution=48)
    assert grid.closed
    cell = grid.cells(np.zeros((1, 3)))[0]
    assert grid.inside[tuple(cell)] and not grid.shell[tuple(cell)]


def test_open_sheet_is_not_closed(flat_plane):
    grid = occupancy_grid(flat_plane.points, flat_plane.normals, resolution=48)
    assert not grid.closed
    assert not grid.inside.any()


def test_half_sphere_scan_is_not_closed():
    pts = _fibonacci_sphere(4000)
    half = pts[:, 2] > 0
    grid = occupancy_grid(pts[half], pts[half], resolution=48)
    assert not grid.closed


def test_leaking_region_is_decided_cell_by_cell():
    """A sphere with a hole wider than the shell: the inside still comes out inside."""
    pts = _fibonacci_sphere(6000)
    keep = pts[:, 2] < 0.97  # a cap of radius ~0.24 removed
    grid = occupancy_grid(pts[keep], pts[keep], resolution=48)
    assert grid.contains(np.array([[0.0, 0, 0], [0.3, 0.3, 0]])).all()
    assert not grid.contains(np.array([[0.0, 0, 1.5], [1.3, 0, 0]])).any()


def test_leaking_regions_are_decided_cell_by_cell_only_where_the_caller_reads_them(monkeypatch):
    """``decide_leaks``: "closed" decides a closed grid's leaks as "always" does and skips an open
    one's; "never" leaves them free and counts their cells (the pipeline's sparser trial)."""
    pts = _fibonacci_sphere(6000)
    leaky, half = pts[:, 2] < 0.97, pts[:, 2] > 0
    grids, decide_cells, calls = {}, inside._decide_cells, []

    def counted(*args, **kwargs):
        calls.append(1)
        return decide_cells(*args, **kwargs)

    monkeypatch.setattr(inside, "_decide_cells", counted)
    for name, keep in (("leaky", leaky), ("half", half)):
        for decide in ("always", "closed", "never"):
            calls.clear()
            grid = inside._occupancy_grid(pts[keep], pts[keep], resolution=48, rng=np.random.default_rng(0),
                                          decide_leaks=decide)
            grids[name, decide] = grid, len(calls)
    (closed, n_closed), (same, n_same) = grids["leaky", "always"], grids["leaky", "closed"]
    assert closed.closed and n_closed == n_same == 1
    assert np.array_equal(closed.occupied, same.occupied)
    (left, n_left) = grids["leaky", "never"]
    assert left.closed and n_left == 0 and left.leaking == closed.leaking > 0
    assert not (left.occupied & ~closed.occupied).any()
    assert 0 < int((closed.occupied & ~left.occupied).sum()) < closed.leaking  # the ball's, not the outside
    (decided, n_decided), (skipped, n_skipped) = grids["half", "always"], grids["half", "closed"]
    assert not decided.closed and not skipped.closed
    assert n_decided == 1 and n_skipped == 0  # the half sphere's free space leaks: work saved
    assert decided.ambiguity == skipped.ambiguity


def test_the_pipelines_closed_trial_takes_a_closed_grid_and_refuses_a_leaking_one():
    """``_occupancy(closed_only=True)``: the winding-number grid of a whole sphere; None for one
    with a hole (its grid closes only once its leaking region is decided cell by cell)."""
    pts = _fibonacci_sphere(6000)
    options = ConvexityOptions(resolution=48)
    whole = _occupancy(pts, pts, None, options, np.random.default_rng(0), hidden=1.0, closed_only=True)
    assert whole is not None and whole[2] == "winding number" and whole[0].leaking == 0
    leaky = pts[:, 2] < 0.97
    holed = pts[leaky], pts[leaky], None, options
    assert _occupancy(*holed, np.random.default_rng(0), hidden=1.0, closed_only=True) is None
    decided = _occupancy(*holed, np.random.default_rng(0), hidden=1.0)
    assert decided[2] == "winding number" and decided[0].leaking > 0


def test_invariant_to_translation_and_scale(sphere):
    pts, nrm = sphere
    a = occupancy_grid(pts, nrm, resolution=32)
    b = occupancy_grid(pts * 3.0 + 5.0, nrm, resolution=32)
    assert a.occupied.shape == b.occupied.shape
    assert (a.occupied == b.occupied).mean() > 0.999


def test_errors(sphere):
    pts, nrm = sphere
    with pytest.raises(InvalidInputError, match="normals"):
        occupancy_grid(pts, nrm[:10])
    with pytest.raises(InvalidInputError, match="resolution"):
        occupancy_grid(pts, nrm, resolution=2)
    with pytest.raises(InvalidInputError, match="queries"):
        winding_number(pts, nrm, np.zeros((3, 2)))


@pytest.mark.parametrize("reach", [0.0, 1.0, 1.5, 2.0, 2.9])
def test_shell_is_the_thresholded_distance_transform(reach):
    from scipy import ndimage

    from pointparts.convexity.inside import _shell

    shape = (30, 25, 20)
    cells = np.column_stack([np.random.default_rng(1).integers(0, s, 400) for s in shape])
    seeds = np.zeros(shape, dtype=bool)
    seeds[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    assert np.array_equal(_shell(cells, shape, reach), ndimage.distance_transform_edt(~seeds) <= reach + 1e-9)


def test_distinct_points_are_those_of_unique_with_areas_summed():
    from pointparts.convexity.inside import _distinct_points

    rng = np.random.default_rng(2)
    pts, nrm, area = rng.normal(size=(500, 3)), rng.normal(size=(500, 3)), rng.uniform(size=500)
    for points, normals, areas in ((pts, nrm, area), (np.vstack([pts, pts[:7]]), np.vstack([nrm, nrm[:7]]),
                                                      np.r_[area, area[:7]])):
        unique, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
        got = _distinct_points(points, normals, areas)
        assert np.array_equal(got[0], unique) and np.array_equal(got[1], normals[first])
        assert np.allclose(got[2], np.bincount(inverse.ravel(), weights=areas))


@pytest.mark.parametrize("fast", [True, False], ids=["edt", "scipy"])
def test_clearance_is_the_exact_distance_to_the_nearest_free_cell(monkeypatch, fast):
    """The clearance of a sphere's grid and of a grid without a free cell, against scipy's EDT,
    with the ``edt`` package (the fast extra) and without it: the same float32 values."""
    if fast:
        pytest.importorskip("edt", reason="the fast extra (edt) is not installed")
    else:
        monkeypatch.setitem(sys.modules, "edt", None)  # import edt raises ImportError
    pts = _fibonacci_sphere(6000)
    grid = occupancy_grid(pts, pts, resolution=40)
    expected = ndimage.distance_transform_edt(grid.occupied).astype(np.float32)
    assert grid.clearance.dtype == np.float32 and np.array_equal(grid.clearance, expected)
    centre = grid.cells(np.zeros((1, 3)))[0]
    assert grid.clearance[tuple(centre)] == pytest.approx(1.0 / grid.cell, abs=3.0)  # about the radius
    full = np.ones((6, 5, 4), dtype=bool)
    assert np.array_equal(_clearance_field(full), ndimage.distance_transform_edt(full).astype(np.float32))


def test_cells_of_a_leaking_region_take_the_inside_test_of_their_coarse_cell():
    """Each cell decided cell by cell takes the winding test at the centre of its 2 x 2 x 2 block."""
    points = _fibonacci_sphere(3000)
    areas = np.full(len(points), 4.0 * np.pi / len(points))
    shape, origin, cell = (23, 21, 22), np.full(3, -1.15), 0.1
    members = np.sort(np.random.default_rng(0).choice(np.prod(shape), 4000, replace=False))
    got = inside._decide_cells(points, points, areas, members, shape, origin, cell)
    centres = origin + ((np.column_stack(np.unravel_index(members, shape)) // 2) * 2 + 0.5) * cell
    expected = np.abs(inside._winding_number(points, points, centres, areas, 1.0)) > 0.5
    assert np.array_equal(got, expected)
    assert 0.1 < got.mean() < 0.9  # both inside and outside cells
    assert np.array_equal(got, np.linalg.norm(centres, axis=1) < 1.0)
