"""Occupancy of an open cloud (a scan from one side or a few): free space carved along the sensor's rays.

A single-view scan encloses no volume, so the winding number of :mod:`.inside` cannot split
space. What a scanner does know is where it looked: the segment from its viewpoint to every
point it measured is empty, and so is every ray that hit nothing. What lies behind the
measured surface is unknown and may be solid. As depth fusion does (space carving, the free
part of a TSDF), a cell is *free* when some view saw through it, and *occupied* otherwise:

- each view's depth image is a z-buffer of the whole cloud seen from its viewpoint
  (perspective, pixels about two sampling spacings wide, small holes closed);
- a cell is free in a view when it projects outside the object's silhouette, lies between
  the viewpoint and the depth of its pixel, or lies behind the viewpoint;
- with several views, the free space is the union of theirs;
- the cells near the samples (the shell, as in :func:`.inside.occupancy_grid`) stay occupied.

Lines of sight through the result are then defined on a partial scan: two visible points see
each other when the segment between them stays behind the seen surface. Viewpoints come from
the data (the PCD ``VIEWPOINT`` field, ``--viewpoint``, ``decompose(viewpoint=...)``) or from
:func:`estimate_viewpoint`. Written here because no library we depend on carves a grid from
a point cloud's depth images (Open3D's TSDF needs depth images and intrinsics, not points).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.cluster.vq import kmeans2
from scipy.spatial import cKDTree

from .._validation import check_int, check_points, query_threads
from ..errors import InvalidInputError
from ..sampling import random_subset
from .inside import _AREA_NEIGHBOURS, OccupancyGrid, _areas_from_distances, _shell_grid

__all__ = ["assign_viewpoints", "carved_grid", "estimate_viewpoint", "hidden_from", "orient_towards",
           "per_point_viewpoints", "plate_grid"]

_PAD = 2
"""Free cells around the bounding box beyond the shell (as in :mod:`.inside`)."""

_MAX_VIEWS = 16
"""Distinct viewpoints carved one by one; more (one per point, say) are clustered to this many."""

_PIXEL = 2.0
"""Depth-image pixels are this many sampling spacings wide at the object's depth."""

_DIRECTIONS = 64
"""Candidate view directions of :func:`estimate_viewpoint` (a Fibonacci half-sphere)."""

_CELLS_AT_ONCE = 65536
"""Grid cells projected into the depth images at a time."""

_ESTIMATE_POINTS = 3000
"""Points of the subset :func:`estimate_viewpoint` tests directions on."""

_DISTANCE = 2.5
"""An estimated viewpoint stands this many bounding-box diagonals from the centroid."""


def per_point_viewpoints(viewpoint: np.ndarray | None, n: int) -> np.ndarray | None:
    """Viewpoints as an (n, 3) array: one per cloud (3,) or (v, 3) with v != n is not per point.

    Parameters
    ----------
    viewpoint : (3,), (1, 3) or (n, 3) float64, or None
    n : int
        Number of points.

    Returns
    -------
    (n, 3) float64 or None

    Examples
    --------
    >>> per_point_viewpoints(np.array([0.0, 0, 5]), 2).tolist()
    [[0.0, 0.0, 5.0], [0.0, 0.0, 5.0]]
    """
    if viewpoint is None:
        return None
    vp = np.asarray(viewpoint, dtype=np.float64)
    if vp.ndim == 1:
        vp = vp[None, :]
    if vp.ndim != 2 or vp.shape[1] != 3 or len(vp) not in (1, n) or not np.isfinite(vp).all():
        msg = f"viewpoint must be finite, of shape (3,) or (n, 3) = ({n}, 3), got shape {vp.shape}"
        raise InvalidInputError(msg)
    return np.broadcast_to(vp, (n, 3)).copy()


def orient_towards(points: np.ndarray, normals: np.ndarray, viewpoints: np.ndarray) -> np.ndarray:
    """Normals (n, 3) signed to face their point's viewpoint (n, 3): a seen surface faces its sensor.

    Examples
    --------
    >>> orient_towards(np.zeros((1, 3)), np.array([[0.0, 0, 1]]), np.array([[0.0, 0, -4]])).tolist()
    [[-0.0, -0.0, -1.0]]
    """
    sign = np.sign(np.einsum("ij,ij->i", normals, viewpoints - points))
    sign[sign == 0] = 1.0
    return normals * sign[:, None]


def _fibonacci_half_sphere(m: int) -> np.ndarray:
    """(m, 3) unit directions spread evenly over the half-sphere z >= 0."""
    k = np.arange(m) + 0.5
    z = 1.0 - k / m
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1.0 - z**2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _frame(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``direction`` to an orthonormal frame."""
    helper = np.array([1.0, 0, 0]) if abs(direction[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(direction, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(direction, u)


def _hidden(points: np.ndarray, direction: np.ndarray, pixel: float, tolerance: float) -> np.ndarray:
    """(n,) bool: points behind another point of their pixel, seen orthographically along ``direction``."""
    u, w = _frame(direction)
    ij = np.floor(np.column_stack([points @ u, points @ w]) / pixel).astype(np.int64)
    ij -= ij.min(axis=0)
    key = ij[:, 0] * (int(ij[:, 1].max()) + 1) + ij[:, 1]
    depth = points @ direction
    order = np.lexsort((depth, key))
    first = np.r_[True, key[order][1:] != key[order][:-1]]
    nearest = depth[order][np.maximum.accumulate(np.where(first, np.arange(len(order)), 0))]
    hidden = np.empty(len(points), dtype=bool)
    # A point deeper than its pixel's nearest by more than the tolerance is a second surface, hidden.
    hidden[order] = depth[order] - nearest > tolerance
    return hidden


def estimate_viewpoint(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Where a single-view scan was taken from, guessed from the points alone.

    A scan is a depth image: seen from its sensor, no point hides behind another. Among 64
    directions of a half-sphere, the one along which the fewest points share a pixel with a
    nearer point (orthographic z-buffer, pixels two spacings wide) is the view axis. The side
    is the one the surface bulges towards: seen from its sensor, an object's rim lies deeper
    than its middle. The viewpoint is put 2.5 bounding-box diagonals away on that side.

    Parameters
    ----------
    points : (n, 3) float64

    Returns
    -------
    viewpoint : (3,) float64
    hidden : float
        Share of the points hidden from the chosen direction: near 0 for one view; a cloud
        merged from several sides (or closed) hides many whatever the direction.

    Notes
    -----
    A wrong side (a bowl seen from inside, a concave facade) carves the space behind the
    surface and keeps the space before it: convex and concave swap, so the parts come out cut
    along ridges instead of creases. A wrong axis leaves parts of the surface hidden, whose
    rays are then carved through the object. Give the viewpoint when it is known.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40)), -1).reshape(-1, 2)
    >>> dome = np.column_stack([g, -0.4 * (g**2).sum(axis=1)])  # bulges towards +z
    >>> vp, hidden = estimate_viewpoint(dome)
    >>> bool(vp[2] > 3 * abs(vp[:2]).max()), hidden < 0.05
    (True, True)
    """
    points = check_points(points, min_points=4)
    # The test needs the shape, not every point: a subset, with its own (wider) spacing.
    subset = points[random_subset(points, _ESTIMATE_POINTS, np.random.default_rng(0))]
    nn, _ = cKDTree(subset).query(subset, k=2)
    spacing = float(np.median(nn[:, 1])) or 1e-12
    pixel = _PIXEL * spacing
    tolerance = 4.0 * spacing
    centred = subset - points.mean(axis=0)
    candidates = _fibonacci_half_sphere(_DIRECTIONS)
    shares = np.array([_hidden(centred, d, pixel, tolerance).mean() for d in candidates])
    best = int(np.argmin(shares))
    direction = candidates[best]  # looking along +direction, the sensor stands at -direction
    u, w = _frame(direction)
    radial = np.hypot(centred @ u, centred @ w)
    depth = centred @ direction
    if np.corrcoef(radial, depth)[0, 1] < 0:  # the rim must lie deeper than the middle
        direction = -direction
    diagonal = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    return points.mean(axis=0) - _DISTANCE * diagonal * direction, float(shares[best])


def _hidden_mask(points: np.ndarray, viewpoint: np.ndarray, spacing: float) -> np.ndarray:
    """(n,) bool: points behind a nearer point of their pixel, seen in perspective from ``viewpoint``."""
    rel = points - viewpoint
    forward = rel.mean(axis=0) / max(float(np.linalg.norm(rel.mean(axis=0))), 1e-300)
    u, w = _frame(forward)
    z = rel @ forward
    if (z <= 0).any():
        return z <= 0
    scale = float(np.median(z))  # perspective division, then the orthographic test at the object's depth
    projected = np.column_stack([(rel @ u) / z * scale, (rel @ w) / z * scale, z])
    return _hidden(projected, np.array([0.0, 0.0, 1.0]), _PIXEL * spacing, 4.0 * spacing)


def assign_viewpoints(points: np.ndarray, viewpoints: np.ndarray) -> np.ndarray:
    """The viewpoint (n, 3) of every point of a cloud merged from scans taken at ``viewpoints`` (v, 3).

    Each point takes the nearest viewpoint that sees it (no nearer point in its pixel), or the
    nearest viewpoint when none does.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.linspace(-1, 1, 30), np.linspace(-1, 1, 30)), -1).reshape(-1, 2)
    >>> two = np.vstack([np.column_stack([g, np.zeros(900)]), np.column_stack([g, np.ones(900)])])
    >>> vp = assign_viewpoints(two, np.array([[0.0, 0, -9], [0.0, 0, 9]]))
    >>> vp[:900, 2].max(), vp[900:, 2].min()  # each sheet is seen from its own side
    (np.float64(-9.0), np.float64(9.0))
    """
    points = check_points(points, min_points=4)
    views = np.atleast_2d(np.asarray(viewpoints, dtype=np.float64))
    if len(views) == 1:
        return np.broadcast_to(views[0], points.shape).copy()
    nn, _ = cKDTree(points).query(points, k=2)
    spacing = float(np.median(nn[:, 1])) or 1e-12
    distance = np.linalg.norm(points[:, None, :] - views[None, :, :], axis=2)
    seen = np.column_stack([~_hidden_mask(points, v, spacing) for v in views])
    best = np.argmin(np.where(seen, distance, distance + 1e300), axis=1)
    return views[best]


def hidden_from(points: np.ndarray, viewpoint: np.ndarray) -> float:
    """Share of the points (n, 3) hidden behind others seen from ``viewpoint`` (3,) (perspective).

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.linspace(-1, 1, 30), np.linspace(-1, 1, 30)), -1).reshape(-1, 2)
    >>> two = np.vstack([np.column_stack([g, np.zeros(900)]), np.column_stack([g, np.ones(900)])])
    >>> hidden_from(two, np.array([0.0, 0, 9]))  # the lower sheet, behind the upper
    0.5
    """
    subset = points[random_subset(points, _ESTIMATE_POINTS, np.random.default_rng(0))]
    nn, _ = cKDTree(subset).query(subset, k=2)
    return float(_hidden_mask(subset, viewpoint, float(np.median(nn[:, 1])) or 1e-12).mean())


def _one_viewpoint(viewpoints: np.ndarray) -> bool:
    """Whether every row of the (n, 3) viewpoints is the first: np.unique's one row, without its sort."""
    return bool((viewpoints == viewpoints[0]).all())


def _distinct_views(viewpoints: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The distinct viewpoints of an (n, 3) array, clustered to at most 16."""
    if _one_viewpoint(viewpoints):
        return np.round(viewpoints[:1], 9)
    distinct = np.unique(np.round(viewpoints, 9), axis=0)
    if len(distinct) <= _MAX_VIEWS:
        return distinct
    centres, _ = kmeans2(viewpoints, _MAX_VIEWS, minit="++", seed=rng)
    return centres


class _DepthImage:
    """A view's depth image: the z-buffer of the cloud seen in perspective from its viewpoint."""

    def __init__(self, points: np.ndarray, viewpoint: np.ndarray, spacing: float) -> None:
        forward = points.mean(axis=0) - viewpoint
        forward /= max(np.linalg.norm(forward), 1e-300)
        u, w = _frame(forward)
        rel = points - viewpoint
        z = rel @ forward
        if (z <= 0).any():
            msg = "a viewpoint must see every point in front of it: some points lie behind it"
            raise InvalidInputError(msg)
        self.viewpoint, self.forward, self.u, self.w = viewpoint, forward, u, w
        self.pixel = _PIXEL * spacing / float(np.median(z))  # in tangent units
        xy = np.column_stack([rel @ u, rel @ w]) / z[:, None] / self.pixel
        self.lo = np.floor(xy.min(axis=0)).astype(np.int64) - 2
        ij = np.floor(xy).astype(np.int64) - self.lo
        depth = np.full(tuple(ij.max(axis=0) + 3), np.inf)
        np.minimum.at(depth, (ij[:, 0], ij[:, 1]), z)
        seen = np.isfinite(depth)
        # Close pinholes of the sampling: a pixel between seen ones takes its nearest seen depth.
        closed = ndimage.binary_closing(seen, structure=np.ones((3, 3), bool), iterations=1) | seen
        _, (ni, nj) = ndimage.distance_transform_edt(~seen, return_indices=True)
        self.depth = np.where(closed, depth[ni, nj], np.inf)
        # Two pixels of margin hold no point, so the rim is unseen: a cell beyond it looks it up.
        self.depth[[0, -1], :] = self.depth[:, [0, -1]] = np.inf

    def sees_through(self, centres: np.ndarray) -> np.ndarray:
        """(m,) bool: the cell centres (m, 3) the camera sees through: behind it, outside the
        silhouette, or nearer than the depth of their pixel."""
        crel = centres - self.viewpoint
        cz = crel @ self.forward
        front = cz > 1e-12
        free = ~front
        every = bool(front.all())  # the usual case: no copy
        if not every:
            crel, cz = crel[front], cz[front]
        xy = np.column_stack([crel @ self.u, crel @ self.w]) / cz[:, None] / self.pixel
        cij = np.floor(xy).astype(np.int64) - self.lo
        np.clip(cij, 0, np.array(self.depth.shape) - 1, out=cij)  # outside the image: its rim, inf
        free_front = cz < self.depth[cij[:, 0], cij[:, 1]]  # outside the silhouette the depth is inf
        if every:
            return free_front
        free[front] = free_front
        return free


def _free_cells(images: list[_DepthImage], origin: np.ndarray, cell: float, shape: tuple[int, ...],
                cells: np.ndarray) -> np.ndarray:
    """(m,) bool: the grid cells (m,) (flat indices) some view sees through.

    Their centres are made and projected ``_CELLS_AT_ONCE`` at a time (the arrays of a chunk stay
    in cache), and a view tests only the cells the views before it did not see through: the same
    union as every view over every cell.
    """
    free = np.zeros(len(cells), dtype=bool)
    for start in range(0, len(cells), _CELLS_AT_ONCE):
        chunk = cells[start:start + _CELLS_AT_ONCE]
        centres = origin + np.column_stack(np.unravel_index(chunk, shape)) * cell
        part = free[start:start + len(chunk)]
        for image in images:
            todo = np.flatnonzero(~part)
            if not len(todo):
                break
            part[todo] = image.sees_through(centres[todo] if len(todo) < len(centres) else centres)
    return free


def _sorted_distances(points: np.ndarray) -> np.ndarray:
    """(n, 13) each point's sorted distances to its 12 nearest points (or n - 1), itself first."""
    k = min(_AREA_NEIGHBOURS, len(points) - 1) + 1
    return cKDTree(points).query(points, k=k, workers=query_threads())[0]


def _surface_shell(points: np.ndarray, distances: np.ndarray, *, resolution: int, spacing_factor: float,
                   shell_width: int, hole_factor: float) -> tuple[np.ndarray, float, np.ndarray]:
    """Grid origin (3,), cell and shell (nx, ny, nz) bool of the points (n, 3), built as the
    winding-number grid's (:func:`.inside._shell_grid`), their spacing and sample areas read off
    ``distances`` (n, >= 13), each point's sorted distances to its nearest points, itself first."""
    k = min(_AREA_NEIGHBOURS, distances.shape[1] - 1)
    mean_area = float(_areas_from_distances(distances, k).mean())
    return _shell_grid(points, float(distances[:, 1].mean()), mean_area, resolution=resolution,
                       spacing_factor=spacing_factor, shell_width=shell_width, hole_factor=hole_factor)


def plate_grid(points: np.ndarray, *, resolution: int = 128, spacing_factor: float = 1.0,
               shell_width: int = 1, hole_factor: float = 2.0) -> OccupancyGrid:
    """Occupancy grid of points on a plane, as a plate of no thickness: its shell alone is occupied.

    A flat cloud encloses no volume and hides nothing from any side, so lines of sight stay
    in the plate: weak convexity in the plane (an L is two parts, a disc one).

    Parameters
    ----------
    points : (n, 3) float64
        On one plane.
    resolution, spacing_factor, shell_width, hole_factor
        As in :func:`pointparts.convexity.inside.occupancy_grid`.

    Returns
    -------
    OccupancyGrid
        ``occupied`` equals ``shell``; ``closed`` is True and ``ambiguity`` 0.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.linspace(0, 2, 41), np.linspace(0, 2, 41)), -1).reshape(-1, 2)
    >>> ell = g[(g[:, 0] < 1) | (g[:, 1] < 1)]
    >>> grid = plate_grid(np.column_stack([ell, np.zeros(len(ell))]), resolution=32)
    >>> grid.contains(np.array([[0.5, 1.5, 0], [1.5, 1.5, 0], [0.5, 0.5, 0.5]])).tolist()
    [True, False, False]
    """
    points = check_points(points, min_points=4)
    resolution = check_int(resolution, name="resolution", minimum=4)
    return _plate_grid(points, resolution=resolution, spacing_factor=spacing_factor,
                       shell_width=shell_width, hole_factor=hole_factor)


def _plate_grid(points: np.ndarray, distances: np.ndarray | None = None, *, resolution: int = 128,
                spacing_factor: float = 1.0, shell_width: int = 1, hole_factor: float = 2.0) -> OccupancyGrid:
    """:func:`plate_grid` of valid points (n, 3) (the pipeline's entry, as :func:`_carved_grid`).

    ``distances`` (n, >= 13), each point's sorted distances to its nearest points, itself first:
    a query already made, reused.
    """
    distances = _sorted_distances(points) if distances is None else distances
    origin, cell, shell = _surface_shell(points, distances, resolution=resolution,
                                         spacing_factor=spacing_factor, shell_width=shell_width,
                                         hole_factor=hole_factor)
    return OccupancyGrid(origin=origin, cell=cell, occupied=shell.copy(), shell=shell, closed=True,
                         ambiguity=0.0)


def carved_grid(points: np.ndarray, viewpoints: np.ndarray, *, resolution: int = 128,
                spacing_factor: float = 1.0, shell_width: int = 1, hole_factor: float = 2.0,
                random_state: int | np.random.Generator | None = 0) -> OccupancyGrid:
    """Occupancy grid of an open cloud from the free space its viewpoints saw through.

    Parameters
    ----------
    points : (n, 3) float64
    viewpoints : (n, 3) or (3,) float64
        The sensor position of every point, or one for the cloud. Points of the same
        viewpoint form one view; more than 16 distinct viewpoints are clustered to 16.
    resolution, spacing_factor, shell_width, hole_factor
        As in :func:`pointparts.convexity.inside.occupancy_grid`: the grid and its shell are
        built the same way.
    random_state : int, Generator or None, default=0
        Seed of the clustering of many viewpoints.

    Returns
    -------
    OccupancyGrid
        ``occupied`` is the shell plus every cell no view saw through; ``closed`` is True
        (the occupancy is defined) and ``ambiguity`` the share of grid cells no view saw.

    Examples
    --------
    A dome scanned from above: the space under it is unknown (occupied), above it free.

    >>> g = np.stack(np.meshgrid(np.linspace(-1, 1, 60), np.linspace(-1, 1, 60)), -1).reshape(-1, 2)
    >>> dome = np.column_stack([g, -0.4 * (g**2).sum(axis=1)])
    >>> grid = carved_grid(dome, np.array([0.0, 0, 6]), resolution=32)
    >>> grid.contains(np.array([[0.0, 0, -0.4], [0.0, 0, 0.3]])).tolist()
    [True, False]
    """
    from .._validation import check_random_state

    points = check_points(points, min_points=4)
    return _carved_grid(points, per_point_viewpoints(viewpoints, len(points)),
                        resolution=check_int(resolution, name="resolution", minimum=4),
                        spacing_factor=spacing_factor, shell_width=shell_width, hole_factor=hole_factor,
                        rng=check_random_state(random_state))


def _carved_grid(points: np.ndarray, viewpoints: np.ndarray, *, resolution: int = 128,
                 spacing_factor: float = 1.0, shell_width: int = 1, hole_factor: float = 2.0,
                 rng: np.random.Generator, distances: np.ndarray | None = None) -> OccupancyGrid:
    """:func:`carved_grid` of valid arrays, ``viewpoints`` (n, 3) (the pipeline's entry: no checks).

    ``distances`` (n, >= 13), each point's sorted distances to its nearest points, itself first:
    a query already made, reused.
    """
    views = _distinct_views(viewpoints, rng)
    distances = _sorted_distances(points) if distances is None else distances
    origin, cell, shell = _surface_shell(points, distances, resolution=resolution,
                                         spacing_factor=spacing_factor, shell_width=shell_width,
                                         hole_factor=hole_factor)
    flat = np.flatnonzero(~shell)
    median_spacing = float(np.median(distances[:, 1]))
    free_cells = _free_cells([_DepthImage(points, view, median_spacing) for view in views], origin, cell,
                             shell.shape, flat)
    occupied = np.ones(shell.shape, dtype=bool)
    occupied.ravel()[flat[free_cells]] = False
    unseen = float(np.count_nonzero(~free_cells)) / occupied.size
    return OccupancyGrid(origin=origin, cell=cell, occupied=occupied, shell=shell, closed=True,
                         ambiguity=unseen)
