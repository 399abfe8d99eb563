"""Inside and outside of an oriented point cloud: winding numbers on an occupancy grid.

The generalised winding number of oriented points (Barill et al. 2018) is about 1 inside a
closed surface and 0 outside. Evaluating it on every cell of a fine grid is slow, so the grid
is built in two stages: the cells near the samples form a *shell* (the surface itself, kept at
the resolution of the sampling, so walls and sheets thinner than a cell survive), and the
cells away from the surface fall into connected regions of free space that the shell walls
off. A region is wholly inside or wholly outside, so a few winding numbers per region decide
it. A region whose winding numbers disagree leaks through a hole in the surface; its cells are
then decided one by one on a coarser sub-grid. Regions of neither clear inside nor outside
mark a cloud that is not closed (:attr:`OccupancyGrid.closed`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from .._validation import (
    check_float,
    check_int,
    check_normals,
    check_points,
    check_random_state,
    query_threads,
    thread_count,
)
from ..sampling import _lexicographic_order, random_subset

__all__ = ["OccupancyGrid", "occupancy_grid", "point_areas", "winding_number"]

log = logging.getLogger(__name__)

_PAD = 2
"""Free cells added around the bounding box beyond the shell, so the outside is one region."""

_AREA_NEIGHBOURS = 12
"""Neighbours whose disc gives a sample's area (:func:`point_areas`' default)."""

_PROBES = 256
"""Samples whose two sides are probed to tell a closed surface from an open one."""

_EXACT_PAIRS = 60_000_000
"""Point-query pairs up to which winding numbers are summed exactly rather than by libigl."""


def point_areas(points: np.ndarray, *, n_neighbors: int = 12) -> np.ndarray:
    """Surface area each sample stands for: π r² / k, r the distance to its k-th neighbour.

    The k nearest neighbours of a sample cover a disc of radius r, so the local density is
    k / (π r²) samples per unit area.

    Parameters
    ----------
    points : (n, 3) float64
    n_neighbors : int, default=12

    Returns
    -------
    (n,) float64

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(30.0), np.arange(30.0)), -1).reshape(-1, 2)
    >>> a = point_areas(np.column_stack([g, np.zeros(900)]), n_neighbors=12)
    >>> round(float(np.median(a)), 2)  # a unit grid: 12 neighbours within r = 2, area 1.05
    1.05
    """
    points = check_points(points, min_points=2)
    k = min(check_int(n_neighbors, name="n_neighbors", minimum=1), len(points) - 1)
    dist, _ = cKDTree(points).query(points, k=k + 1)
    return _areas_from_distances(dist, k)


def _areas_from_distances(dist: np.ndarray, k: int) -> np.ndarray:
    """:func:`point_areas` from the distances (n, >= k + 1) of every point to its nearest ones."""
    return np.pi * dist[:, k] ** 2 / k


def winding_number(points: np.ndarray, normals: np.ndarray, queries: np.ndarray, *,
                   areas: np.ndarray | None = None, beta: float = 2.0) -> np.ndarray:
    """Generalised winding number of oriented points at query positions.

    ``w(q) = Σ_i a_i (p_i - q) · n_i / (4π |p_i - q|³)``: about 1 inside a closed, outward-
    oriented surface, 0 outside and 1/2 on it. Sums over every point, without approximation
    but in float32 after the squared distances (values to about 1e-3), up to 60 million
    point-query pairs (two matrix products per block of numpy: at 20K points a thousand
    queries take about 0.06 s, where libigl's precomputation alone takes 0.44 s); beyond,
    libigl's Barnes-Hut evaluation (``igl.fast_winding_number``, the ``convexity`` extra) when
    it is installed.

    Parameters
    ----------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit outward normals.
    queries : (q, 3) float64
    areas : (n,) float64, optional
        Area of every sample; :func:`point_areas` by default.
    beta : float, default=2.0
        Barnes-Hut accuracy of libigl (larger is more accurate); unused by the exact sum.

    Returns
    -------
    (q,) float64

    References
    ----------
    .. [1] G. Barill, N. Dickson, R. Schmidt, D. Levin, A. Jacobson, "Fast winding numbers for
       soups and clouds", ACM Transactions on Graphics 37(4), 2018.

    Examples
    --------
    >>> k = np.arange(2000) + 0.5
    >>> z = 1 - 2 * k / 2000; phi = np.pi * (1 + 5**0.5) * k; r = np.sqrt(1 - z**2)
    >>> sphere = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    >>> w = winding_number(sphere, sphere, np.array([[0.0, 0, 0], [0, 0, 3]]))
    >>> (np.round(w, 1) + 0.0).tolist()
    [1.0, 0.0]
    """
    points = check_points(points)
    normals = check_normals(normals, len(points))
    queries = check_points(queries, name="queries")
    if areas is None:
        areas = point_areas(points)
    return _winding_number(points, normals, queries, np.ascontiguousarray(areas, dtype=np.float64),
                           float(beta))


def _winding_number(points: np.ndarray, normals: np.ndarray, queries: np.ndarray, areas: np.ndarray,
                    beta: float) -> np.ndarray:
    """:func:`winding_number` of valid arrays (the pipeline's entry: no checks, no copies).

    Up to ``_EXACT_PAIRS`` point-query pairs the exact sum is cheaper than libigl's
    precomputation, which costs the same for ten queries as for ten thousand (0.44 s at 20K
    points); beyond, libigl's Barnes-Hut evaluation when it is installed.
    """
    if len(queries) * len(points) > _EXACT_PAIRS:
        try:
            import igl
        except ImportError:
            igl = None
        if igl is not None:
            points, normals, areas = _distinct_points(points, normals, areas)
            return np.asarray(igl.fast_winding_number(points, normals, areas, np.ascontiguousarray(queries),
                                                      2, beta))
    return _exact_winding_number(points, normals, queries, areas)


def _exact_winding_number(points: np.ndarray, normals: np.ndarray, queries: np.ndarray,
                          areas: np.ndarray, block: int = 1 << 18) -> np.ndarray:
    """The sum of :func:`winding_number` over every point, ``block`` point-query pairs at a time: (q,).

    With ``u_i = a_i n_i / 4π``, ``w(q) = Σ_i r_i u_i·p_i - q · Σ_i r_i u_i``, where
    ``r_i = |p_i - q|^-3``: two matrix products per block and three passes over its distances.
    The squared distances are taken in float64 (their differences cancel), the rest in float32:
    1500 queries at 20K points take 0.09 s, against 0.15 s in float64 and 0.20 s in blocks of
    16 MB, and the values move by at most 7e-4 (psb-dev: the same labels on all 57 closed
    models, with or without normals, and on all 57 scans). Blocks of 2 MB stay in cache.
    """
    u = normals * (areas / (4.0 * np.pi))[:, None]
    weights = np.column_stack([np.einsum("ij,ij->i", u, points), u]).astype(np.float32)  # (n, 4)
    squares = np.einsum("ij,ij->i", points, points)
    minus_twice = -2.0 * points.T
    out = np.empty(len(queries))
    step = max(1, block // max(len(points), 1))
    for start in range(0, len(queries), step):
        q = queries[start:start + step]
        r = q @ minus_twice
        r += squares
        r += np.einsum("ij,ij->i", q, q)[:, None]
        np.maximum(r, 1e-24, out=r)  # |p - q|², then |p - q|^-3 in place
        r = r.astype(np.float32)
        root = np.sqrt(r)
        r *= root
        np.reciprocal(r, out=r)
        sums = (r @ weights).astype(np.float64)
        out[start:start + step] = sums[:, 0] - np.einsum("ij,ij->i", q, sums[:, 1:])
    return out


def _distinct_points(points: np.ndarray, normals: np.ndarray,
                     areas: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points sorted by position, one of each coincident group (areas summed), as libigl needs.

    libigl's octree cannot split coincident points. This is ``np.unique(points, axis=0)`` (the
    same order, the first of each group), without its slow row-wise sort when no two points
    coincide, which is the usual case.
    """
    order = _lexicographic_order(points)
    ordered = points[order]
    if not (ordered[1:] == ordered[:-1]).all(axis=1).any():
        return ordered, np.ascontiguousarray(normals[order]), np.ascontiguousarray(areas[order])
    points, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    areas = np.bincount(inverse.ravel(), weights=areas, minlength=len(points))
    return np.ascontiguousarray(points), np.ascontiguousarray(normals[first]), areas


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Occupancy of a regular grid: inside the object or on its surface.

    Attributes
    ----------
    origin : (3,) float64
        Centre of cell (0, 0, 0).
    cell : float
        Edge length of a cell.
    occupied : (nx, ny, nz) bool
        Inside the object or on its shell; segments through occupied cells stay "inside".
    shell : (nx, ny, nz) bool
        Cells near a sample (the surface at the sampling's resolution).
    closed : bool
        The free space split cleanly into inside and outside regions, and the winding number
        just off the surface is near 0 on one side (a closed surface).
    ambiguity : float
        Fraction of the free cells tested whose winding number was neither near 0 nor near 1.
    leaking : int
        Cells of the free regions whose tests disagree (a hole in the surface between inside and
        outside), decided cell by cell or, where the caller asked, left free.
    """

    origin: np.ndarray
    cell: float
    occupied: np.ndarray
    shell: np.ndarray
    closed: bool
    ambiguity: float
    leaking: int = 0

    @cached_property
    def clearance(self) -> np.ndarray:
        """(nx, ny, nz) float32: distance, in cells, from every cell to the nearest free cell (0 if free)."""
        return _clearance_field(self.occupied)

    @property
    def inside(self) -> np.ndarray:
        """(nx, ny, nz) bool: occupied cells away from the shell (the object's interior)."""
        return self.occupied & ~self.shell

    def cells(self, positions: np.ndarray) -> np.ndarray:
        """Integer cell (m, 3) of every position (m, 3), clipped to the grid."""
        idx = np.rint((np.asarray(positions, dtype=np.float64) - self.origin) / self.cell).astype(np.int64)
        return np.clip(idx, 0, np.array(self.occupied.shape) - 1)

    def inner_radius(self, points: np.ndarray, normals: np.ndarray, *, step: float = 0.5) -> np.ndarray:
        """Local thickness: radius of the largest inner ball met along each inward normal.

        The walk starts at each point (m, 3) and follows ``-normals`` (m, 3) through occupied
        cells, ``step`` cells at a time, until it reaches a free cell. The largest clearance
        seen, less the clearance at the start (the shell's reach outside the surface), is the
        radius, in the points' units and at least half a cell: half the shape diameter of
        Shapira et al. (2008) on a tube or a slab, read off the clearance field.

        Returns
        -------
        (m,) float64
        """
        clearance = self.clearance
        hi = np.array(clearance.shape) - 1
        start = (np.asarray(points, dtype=np.float64) - self.origin) / self.cell
        direction = -np.asarray(normals, dtype=np.float64)
        idx = np.clip(np.rint(start).astype(np.int64), 0, hi)
        at_start = clearance[idx[:, 0], idx[:, 1], idx[:, 2]].astype(np.float64)
        best = at_start.copy()
        active = np.flatnonzero(at_start > 0)
        for k in range(1, int(np.ceil(float(hi.max()) * 1.8 / step)) + 1):
            if not active.size:
                break
            idx = np.clip(np.rint(start[active] + (k * step) * direction[active]).astype(np.int64), 0, hi)
            c = clearance[idx[:, 0], idx[:, 1], idx[:, 2]]
            best[active] = np.maximum(best[active], c)
            active = active[c > 0]
        return np.maximum(best - at_start, 0.5) * self.cell

    def contains(self, positions: np.ndarray) -> np.ndarray:
        """(m,) bool: whether every position (m, 3) falls in an occupied cell (False off the grid)."""
        raw = np.rint((np.asarray(positions, dtype=np.float64) - self.origin) / self.cell)
        on_grid = ((raw >= 0) & (raw < np.array(self.occupied.shape))).all(axis=1)
        i = self.cells(positions)
        return self.occupied[i[:, 0], i[:, 1], i[:, 2]] & on_grid


def _clearance_field(occupied: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance, in cells, from every cell of ``occupied`` (3-D bool) to the nearest
    free cell, as float32 (0 on free cells).

    The ``edt`` package (the ``fast`` extra: seung-lab's exact, multi-threaded transform) is
    four times faster than scipy's on one thread on a 128³ grid (0.2 against 0.85 s); both are
    exact, so the values are the same (the squares are integers and float32 rounds the root
    once either way; ``tests/convexity/test_inside.py`` compares them). Without a free cell
    there is no distance to take: scipy's convention then applies.
    """
    try:
        import edt
    except ImportError:
        edt = None
    if edt is None or occupied.all():
        return ndimage.distance_transform_edt(occupied).astype(np.float32)
    return edt.edt(np.ascontiguousarray(occupied), parallel=thread_count())


def occupancy_grid(points: np.ndarray, normals: np.ndarray, *, resolution: int = 128,
                   spacing_factor: float = 1.0, shell_width: int = 1, hole_factor: float = 2.0,
                   samples_per_region: int = 48, max_winding_points: int = 20_000,
                   random_state: int | np.random.Generator | None = 0) -> OccupancyGrid:
    """Occupancy grid of an oriented cloud, refined near the surface by a shell of cells.

    Parameters
    ----------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit outward normals (a global flip is tolerated: ``|w|`` is used).
    resolution : int, default=128
        Cells along the longest side of the bounding box, at most.
    spacing_factor : float, default=1.0
        The cell is at least this times the mean nearest-neighbour distance of the samples,
        so the shell has no holes where the sampling is sparse.
    shell_width : int, default=1
        Least distance, in cells, from a cell that holds a sample to the cells it adds to the
        shell.
    hole_factor : float, default=2.0
        The shell also reaches this times the sampling spacing (the square root of the mean
        area per sample), so it closes the holes of a random sampling (a few spacings wide).
    samples_per_region : int, default=48
        Winding numbers evaluated per region of free space.
    max_winding_points : int, default=20000
        Larger clouds evaluate winding numbers on a random subset of this many points (each
        standing for a larger area); the shell is built from every point.
    random_state : int, Generator or None, default=0
        Seed of the cells chosen in each region.

    Returns
    -------
    OccupancyGrid

    Notes
    -----
    The shell keeps any wall, however thin, as long as its samples are no farther apart than
    about two cells (``tests/test_inside.py`` measures a wall of a tenth of the sampling
    spacing). The price is that gaps narrower than about two cells count as inside.

    Examples
    --------
    >>> k = np.arange(3000) + 0.5
    >>> z = 1 - 2 * k / 3000; phi = np.pi * (1 + 5**0.5) * k; r = np.sqrt(1 - z**2)
    >>> sphere = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    >>> grid = occupancy_grid(sphere, sphere, resolution=32)
    >>> grid.closed, bool(grid.contains(np.array([[0.0, 0, 0]]))[0])
    (True, True)
    >>> bool(grid.contains(np.array([[0.0, 0, 1.3]]))[0])
    False
    """
    points = check_points(points, min_points=4)
    normals = check_normals(normals, len(points))
    resolution = check_int(resolution, name="resolution", minimum=4)
    spacing_factor = check_float(spacing_factor, name="spacing_factor", low=0.0)
    shell_width = check_int(shell_width, name="shell_width", minimum=0)
    hole_factor = check_float(hole_factor, name="hole_factor", low=0.0)
    samples_per_region = check_int(samples_per_region, name="samples_per_region", minimum=1)
    max_winding_points = check_int(max_winding_points, name="max_winding_points", minimum=4)
    rng = check_random_state(random_state)
    return _occupancy_grid(points, normals, resolution=resolution, spacing_factor=spacing_factor,
                           shell_width=shell_width, hole_factor=hole_factor,
                           samples_per_region=samples_per_region, max_winding_points=max_winding_points,
                           rng=rng)


def _occupancy_grid(points: np.ndarray, normals: np.ndarray, *, resolution: int = 128,
                    spacing_factor: float = 1.0, shell_width: int = 1, hole_factor: float = 2.0,
                    samples_per_region: int = 48, max_winding_points: int = 20_000,
                    rng: np.random.Generator, decide_leaks: str = "always",
                    distances: np.ndarray | None = None) -> OccupancyGrid:
    """:func:`occupancy_grid` of valid arrays (the pipeline's entry: no checks, no copies).

    ``decide_leaks``: "always", a leaking free region is decided cell by cell; "closed", only
    when the grid is closed (an open one is carved or given up, and only its ``closed`` and
    ``ambiguity`` are read); "never", leaking regions are left free and counted in
    ``leaking`` (a sparser subset's trial, dropped when it leaks). The same random stream, and
    the same grid wherever the cells are decided.
    ``distances`` (n, >= 13), each point's sorted distances to its nearest points, itself first:
    a query already made, reused.
    """
    # Winding numbers from a subset of a large cloud: the sum over the surface barely changes.
    source = random_subset(points, max_winding_points, rng)
    k = min(_AREA_NEIGHBOURS, len(source) - 1)
    whole = len(source) == len(points)  # then one neighbour query gives the spacing and the areas
    if distances is None:
        distances, _ = cKDTree(points).query(points, k=k + 1 if whole else 2, workers=query_threads())
    spacing = float(distances[:, 1].mean())
    if whole:
        w_points, w_normals, dist = points, normals, distances
    else:
        w_points, w_normals = points[source], normals[source]
        dist, _ = cKDTree(w_points).query(w_points, k=k + 1, workers=query_threads())
    areas = _areas_from_distances(dist, k)
    origin, cell, shell = _shell_grid(points, spacing, float(areas.mean()) * len(source) / len(points),
                                      resolution=resolution, spacing_factor=spacing_factor,
                                      shell_width=shell_width, hole_factor=hole_factor)
    shape = shell.shape

    regions, n_regions = ndimage.label(~shell)
    occupied = shell.copy()
    flat = regions.ravel()
    # The same stable order; numpy sorts 16-bit keys by radix (0.10-0.21 -> 0.07 s on 2M cells).
    order = np.argsort(flat.astype(np.uint16) if n_regions < 2**16 else flat, kind="stable")
    starts = np.searchsorted(flat[order], np.arange(1, n_regions + 2))
    picks = []
    for region in range(1, n_regions + 1):
        members = order[starts[region - 1]:starts[region]]
        # Large regions get more tests, so a small leaking interior is not outvoted.
        want = samples_per_region * (1 + int(np.log2(max(len(members) / 10000, 1.0))) * 2)
        picks.append(members if len(members) <= want else rng.choice(members, want, replace=False))
    picked = np.concatenate(picks) if picks else np.zeros(0, dtype=np.int64)
    centres = origin + np.column_stack(np.unravel_index(picked, shape)) * cell
    # Probes on both sides of some samples: about {0, 1} on a closed surface (0 and 0 across
    # a thin wall), about 1/2 on both sides of an open sheet.
    probe = rng.choice(len(w_points), min(_PROBES, len(w_points)), replace=False)
    offset = 2.0 * cell * w_normals[probe]
    queries = np.vstack([centres, w_points[probe] + offset, w_points[probe] - offset])
    w_queries = np.abs(_winding_number(w_points, w_normals, queries, areas, 1.0))
    w_all = w_queries[:len(centres)]
    sides = w_queries[len(centres):].reshape(2, -1)
    openness = float(np.median(sides.min(axis=0)))
    bounds = np.cumsum([0] + [len(p) for p in picks])
    unclear = int(((w_all > 0.25) & (w_all < 0.75)).sum())
    ambiguity = unclear / max(len(w_all), 1)
    closed = bool(ambiguity < 0.08 and openness < 0.12)
    leaking = []
    for region in range(1, n_regions + 1):
        share = float((w_all[bounds[region - 1]:bounds[region]] > 0.5).mean())
        members = order[starts[region - 1]:starts[region]]
        if share >= 0.95:
            occupied.ravel()[members] = True
        elif share > 0.01:
            leaking.append(members)
            log.debug("free region %d of %d cells leaks (%.0f%% inside)", region, len(members), 100 * share)
    if leaking and (decide_leaks == "always" or (decide_leaks == "closed" and closed)):
        members = np.concatenate(leaking)
        occupied.ravel()[members] = _decide_cells(w_points, w_normals, areas, members, shape, origin, cell)
        log.debug("the %d cells of the leaking regions decided one by one", len(members))
    inside_cells = int((occupied & ~shell).sum())
    log.debug("occupancy grid %s, cell %.4g, %d free regions, ambiguity %.3f, openness %.3f, %d inside cells",
              shape, cell, n_regions, ambiguity, openness, inside_cells)
    return OccupancyGrid(origin=origin, cell=cell, occupied=occupied, shell=shell, closed=closed,
                         ambiguity=float(ambiguity), leaking=sum(len(m) for m in leaking))


def _shell_grid(points: np.ndarray, spacing: float, mean_area: float, *, resolution: int,
                spacing_factor: float, shell_width: int,
                hole_factor: float) -> tuple[np.ndarray, float, np.ndarray]:
    """Grid origin (3,), cell and shell (nx, ny, nz) bool of the points (n, 3).

    The cell is the box's longest side over ``resolution``, and at least ``spacing_factor``
    times the points' mean ``spacing``; the shell is every cell within the larger of
    ``shell_width`` cells and ``hole_factor`` times the square root of ``mean_area`` (a point's
    share of the surface) of a cell holding a point; the box is padded by ``_PAD`` cells beyond
    the shell.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    cell = max(float((hi - lo).max()) / resolution, spacing_factor * spacing, 1e-12)
    reach = max(float(shell_width), hole_factor * np.sqrt(mean_area) / cell)  # in cells
    pad = _PAD + int(np.ceil(reach))
    origin = lo - pad * cell
    shape = tuple(np.ceil((hi - lo) / cell).astype(int) + 2 * pad + 1)
    idx = np.clip(np.rint((points - origin) / cell).astype(np.int64), 0, np.array(shape) - 1)
    return origin, cell, _shell(idx, shape, reach)


def _shell(cells: np.ndarray, shape: tuple[int, ...], reach: float) -> np.ndarray:
    """(shape) bool: the grid cells within ``reach`` cells of a cell of ``cells`` (m, 3).

    The same cells as a Euclidean distance transform thresholded at ``reach`` (exact integer
    offsets, the same square roots), stamped from a ball of offsets around the occupied cells
    when that is less work than transforming the whole grid.
    """
    shell = np.zeros(shape, dtype=bool)
    shell[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    if reach <= 0:
        return shell
    r = int(np.floor(reach + 1e-9))
    span = np.arange(-r, r + 1)
    offsets = np.stack(np.meshgrid(span, span, span, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = offsets[np.sqrt((offsets**2).sum(axis=1).astype(np.float64)) <= reach + 1e-9]
    occupied = np.column_stack(np.unravel_index(np.flatnonzero(shell), shape))
    if len(occupied) * len(offsets) > 4 * shell.size:
        return ndimage.distance_transform_edt(~shell) <= reach + 1e-9
    size = np.array(shape)
    flat = shell.ravel()
    for offset in offsets:
        moved = occupied + offset
        ok = ((moved >= 0) & (moved < size)).all(axis=1)
        moved = moved[ok]
        flat[(moved[:, 0] * size[1] + moved[:, 1]) * size[2] + moved[:, 2]] = True
    return shell


def _decide_cells(points: np.ndarray, normals: np.ndarray, areas: np.ndarray, members: np.ndarray,
                  shape: tuple[int, ...], origin: np.ndarray, cell: float, stride: int = 2) -> np.ndarray:
    """Inside test of every cell of a leaking region, on a sub-grid of ``stride`` (nearest value)."""
    ijk = np.column_stack(np.unravel_index(members, shape))
    coarse_shape = tuple(-(-np.asarray(shape) // stride))
    # The sub-grid cells' flat indices sort as their rows do: np.unique(rows, axis=0) without
    # its sort of rows (2.5 s -> 0.06 s for the 1.25 million cells of a leaking outside).
    flat, inverse = np.unique(np.ravel_multi_index((ijk // stride).T, coarse_shape), return_inverse=True)
    keys = np.column_stack(np.unravel_index(flat, coarse_shape))
    centres = origin + (keys * stride + (stride - 1) / 2.0) * cell
    w = np.abs(_winding_number(points, normals, centres, areas, 1.0))
    return (w > 0.5)[inverse.ravel()]
