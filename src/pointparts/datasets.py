"""Synthetic point clouds with ground-truth parts, and the bundled demo shape.

Every shape is a *union of primitives* (spheres, ellipsoids, capsules, cylinders, boxes).
Each primitive's surface is sampled uniformly by area at one common density, samples that
fall inside another primitive are dropped (exact analytic inside tests), and the survivors
are subsampled to the requested count, so the density is uniform over the union's surface.
Normals are the exact analytic outward normals of the primitive a point lies on, and the
label of a point is the part its primitive belongs to. Parts meet along concave creases and
every protruding part is several times longer than it is thick, so the ground truth is the
decomposition the method of Laga et al. (2005) is expected to find.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from importlib.resources import files
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation
from scipy.special import ellipeinc, ellipkinc

from ._typing import Labels, Normals, Points
from ._validation import check_float, check_int, check_option, check_random_state
from .errors import InvalidInputError, PointpartsError

__all__ = [
    "SHAPES",
    "SyntheticShape",
    "cross",
    "demo_path",
    "dumbbell",
    "ellipsoid",
    "l_shape",
    "make_shape",
    "noisy",
    "plane",
    "quadruped",
    "snowman",
    "table",
    "write_demo",
]

log = logging.getLogger(__name__)

DEMO_FILE = "demo_quadruped.ply"
"""Name of the bundled demo file inside ``pointparts/data``."""
DEMO_POINTS = 15_000
"""Number of points of the bundled demo shape."""
_ON_SURFACE_TOL = 1e-9
"""Distance under which a point counts as lying on another primitive's surface."""


@dataclass(frozen=True)
class SyntheticShape:
    """A sampled synthetic shape with its ground-truth parts.

    Attributes
    ----------
    name : str
        Name of the shape (a key of :data:`SHAPES`).
    points : (n, 3) float64
        Point positions, pairwise distinct.
    normals : (n, 3) float64
        Exact unit outward normals of the underlying surface.
    labels : (n,) int64
        Ground-truth part of each point, in ``0..k-1``.
    part_names : tuple of str
        Name of each part; ``part_names[i]`` describes label ``i``.

    Examples
    --------
    >>> s = ellipsoid(200, transform=False)
    >>> s.points.shape, s.n_parts, s.part_names
    ((200, 3), 1, ('ellipsoid',))
    """

    name: str
    points: Points
    normals: Normals
    labels: Labels
    part_names: tuple[str, ...]

    @property
    def n_parts(self) -> int:
        """Number of ground-truth parts, ``len(part_names)``."""
        return len(self.part_names)

    @property
    def n_points(self) -> int:
        """Number of points."""
        return int(self.points.shape[0])


# --------------------------------------------------------------------------- primitives


def _unit_vectors(n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) directions uniform on the unit sphere."""
    v = rng.standard_normal((n, 3))
    norm = np.linalg.norm(v, axis=1)
    while np.any(norm < 1e-12):  # astronomically unlikely; keeps the division safe
        bad = norm < 1e-12
        v[bad] = rng.standard_normal((int(bad.sum()), 3))
        norm = np.linalg.norm(v, axis=1)
    return v / norm[:, None]


def _frame(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``direction`` (unit) to an orthonormal frame."""
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    e1 = np.cross(direction, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(direction, e1)


@dataclass(frozen=True)
class _Sphere:
    center: tuple[float, float, float]
    radius: float

    @property
    def area(self) -> float:
        return 4.0 * math.pi * self.radius**2

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        u = _unit_vectors(n, rng)
        return np.asarray(self.center) + self.radius * u, u

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        return np.linalg.norm(p - np.asarray(self.center), axis=1) < self.radius + tol


@dataclass(frozen=True)
class _Ellipsoid:
    """Axis-aligned ellipsoid with semi-axes ``axes``."""

    center: tuple[float, float, float]
    axes: tuple[float, float, float]

    @property
    def area(self) -> float:
        # Exact surface area (Legendre's formula with incomplete elliptic integrals).
        a, b, c = sorted(self.axes, reverse=True)
        if a - c < 1e-12 * a:
            return 4.0 * math.pi * a * a
        phi = math.acos(c / a)
        m = (a * a * (b * b - c * c)) / (b * b * (a * a - c * c))
        s = math.sin(phi)
        return 2.0 * math.pi * c * c + 2.0 * math.pi * a * b / s * (
            float(ellipeinc(phi, m)) * s * s + float(ellipkinc(phi, m)) * (1.0 - s * s)
        )

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        # Map uniform sphere directions onto the ellipsoid and keep each with probability
        # proportional to the local area stretch, which makes the result uniform by area.
        a, b, c = self.axes
        stretch = np.array([b * c, a * c, a * b])
        top = stretch.max()
        kept: list[np.ndarray] = [np.empty((0, 3))]
        have = 0
        while have < n:
            u = _unit_vectors(max(2 * (n - have), 16), rng)
            g = np.sqrt(((u * stretch) ** 2).sum(axis=1))
            u = u[rng.random(len(u)) * top < g]
            kept.append(u)
            have += len(u)
        u = np.concatenate(kept)[:n]
        axes = np.asarray(self.axes)
        normals = u / axes
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        return np.asarray(self.center) + u * axes, normals

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        q = (p - np.asarray(self.center)) / np.asarray(self.axes)
        return (q * q).sum(axis=1) < (1.0 + tol / min(self.axes)) ** 2


@dataclass(frozen=True)
class _Capsule:
    """Cylinder of radius ``radius`` around the segment ``start``-``end``, with hemispherical caps."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    @property
    def area(self) -> float:
        return 2.0 * math.pi * self.radius * self.length + 4.0 * math.pi * self.radius**2

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        a, b = np.asarray(self.start), np.asarray(self.end)
        d = (b - a) / self.length
        e1, e2 = _frame(d)
        n_side = int(rng.binomial(n, self.length / (self.length + 2.0 * self.radius)))
        t = rng.random(n_side) * self.length
        theta = rng.random(n_side) * 2.0 * math.pi
        side_n = np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2
        side_p = a + t[:, None] * d + self.radius * side_n
        u = _unit_vectors(n - n_side, rng)
        centers = np.where((u @ d >= 0.0)[:, None], b, a)
        cap_p = centers + self.radius * u
        return np.concatenate([side_p, cap_p]), np.concatenate([side_n, u])

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        a, b = np.asarray(self.start), np.asarray(self.end)
        d = (b - a) / self.length
        t = np.clip((p - a) @ d, 0.0, self.length)
        return np.linalg.norm(p - (a + t[:, None] * d), axis=1) < self.radius + tol


@dataclass(frozen=True)
class _Cylinder:
    """Cylinder of radius ``radius`` around the segment ``start``-``end``, with flat caps."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    @property
    def area(self) -> float:
        return 2.0 * math.pi * self.radius * (self.length + self.radius)

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        a, b = np.asarray(self.start), np.asarray(self.end)
        d = (b - a) / self.length
        e1, e2 = _frame(d)
        n_side = int(rng.binomial(n, self.length / (self.length + self.radius)))
        t = rng.random(n_side) * self.length
        theta = rng.random(n_side) * 2.0 * math.pi
        side_n = np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2
        side_p = a + t[:, None] * d + self.radius * side_n
        n_cap = n - n_side
        rho = self.radius * np.sqrt(rng.random(n_cap))
        theta = rng.random(n_cap) * 2.0 * math.pi
        top = rng.random(n_cap) < 0.5
        cap_p = np.where(top[:, None], b, a) + (rho * np.cos(theta))[:, None] * e1 \
            + (rho * np.sin(theta))[:, None] * e2
        cap_n = np.where(top[:, None], d, -d)
        return np.concatenate([side_p, cap_p]), np.concatenate([side_n, cap_n])

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        a, b = np.asarray(self.start), np.asarray(self.end)
        d = (b - a) / self.length
        t = (p - a) @ d
        radial = np.linalg.norm(p - a - t[:, None] * d, axis=1)
        return (t > -tol) & (t < self.length + tol) & (radial < self.radius + tol)


@dataclass(frozen=True)
class _Box:
    """Axis-aligned box between the corners ``low`` and ``high``."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]

    def _face_areas(self) -> np.ndarray:
        ex, ey, ez = np.subtract(self.high, self.low)
        return np.array([ey * ez, ey * ez, ex * ez, ex * ez, ex * ey, ex * ey])

    @property
    def area(self) -> float:
        return float(self._face_areas().sum())

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        low, high = np.asarray(self.low, dtype=np.float64), np.asarray(self.high, dtype=np.float64)
        areas = self._face_areas()
        face = rng.choice(6, size=n, p=areas / areas.sum())
        points = low + rng.random((n, 3)) * (high - low)
        axis = face // 2
        upper = face % 2 == 1
        rows = np.arange(n)
        points[rows, axis] = np.where(upper, high[axis], low[axis])
        normals = np.zeros((n, 3))
        normals[rows, axis] = np.where(upper, 1.0, -1.0)
        return points, normals

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        return np.all((p > np.asarray(self.low) - tol) & (p < np.asarray(self.high) + tol), axis=1)


@dataclass(frozen=True)
class _Square:
    """Flat square patch ``[-half, half]^2`` in the plane z = 0, normal +z (an open surface)."""

    half: float

    @property
    def area(self) -> float:
        return 4.0 * self.half**2

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        xy = (rng.random((n, 2)) * 2.0 - 1.0) * self.half
        points = np.column_stack([xy, np.zeros(n)])
        return points, np.tile([0.0, 0.0, 1.0], (n, 1))

    def contains(self, p: np.ndarray, tol: float) -> np.ndarray:
        return np.zeros(len(p), dtype=bool)


_Primitive = _Sphere | _Ellipsoid | _Capsule | _Cylinder | _Box | _Square


@dataclass(frozen=True)
class _Layout:
    """The primitives of a shape, the part of each primitive and the part names."""

    primitives: tuple[_Primitive, ...]
    part_of: tuple[int, ...]
    part_names: tuple[str, ...]

    def contains(self, points: np.ndarray, *, tol: float = 0.0) -> np.ndarray:
        """(n,) bool: which points lie strictly inside the union (grown by ``tol``)."""
        inside = np.zeros(len(points), dtype=bool)
        for prim in self.primitives:
            inside |= prim.contains(points, tol)
        return inside


# --------------------------------------------------------------------------- shape layouts


def _layout_dumbbell() -> _Layout:
    bar = _Capsule((-2.5, 0.0, 0.0), (2.5, 0.0, 0.0), 0.4)
    return _Layout(
        (_Sphere((-2.5, 0.0, 0.0), 1.0), bar, _Sphere((2.5, 0.0, 0.0), 1.0)),
        (0, 1, 2),
        ("left_ball", "handle", "right_ball"),
    )


def _layout_snowman() -> _Layout:
    return _Layout(
        (_Sphere((0.0, 0.0, 0.0), 1.0), _Sphere((0.0, 0.0, 1.4), 0.7), _Sphere((0.0, 0.0, 2.4), 0.45)),
        (0, 1, 2),
        ("bottom", "middle", "head"),
    )


def _layout_cross() -> _Layout:
    tips = [(2.6, 0.0, 0.0), (0.0, 2.6, 0.0), (-2.6, 0.0, 0.0), (0.0, -2.6, 0.0)]
    arms = tuple(_Capsule((0.0, 0.0, 0.0), tip, 0.35) for tip in tips)
    return _Layout(
        (_Sphere((0.0, 0.0, 0.0), 1.0), *arms),
        (0, 1, 2, 3, 4),
        ("center", "arm_+x", "arm_+y", "arm_-x", "arm_-y"),
    )


def _layout_table() -> _Layout:
    top = _Box((-1.5, -1.0, -0.1), (1.5, 1.0, 0.1))
    corners = [(1.2, 0.7), (-1.2, 0.7), (-1.2, -0.7), (1.2, -0.7)]
    legs = tuple(_Cylinder((x, y, -1.7), (x, y, 0.0), 0.15) for x, y in corners)
    return _Layout(
        (top, *legs),
        (0, 1, 2, 3, 4),
        ("top", "leg_+x+y", "leg_-x+y", "leg_-x-y", "leg_+x-y"),
    )


def _layout_quadruped() -> _Layout:
    body = _Ellipsoid((0.0, 0.0, 0.0), (1.6, 0.7, 0.6))
    feet = [(1.0, 0.3), (1.0, -0.3), (-1.0, 0.3), (-1.0, -0.3)]
    legs = tuple(_Capsule((x, y, -0.1), (x, y, -1.9), 0.22) for x, y in feet)
    neck = _Capsule((1.2, 0.0, 0.15), (2.2, 0.0, 1.25), 0.24)
    head = _Ellipsoid((2.25, 0.0, 1.3), (0.55, 0.4, 0.4))
    tail = _Capsule((-1.2, 0.0, 0.05), (-2.5, 0.0, 0.7), 0.12)
    return _Layout(
        (body, *legs, neck, head, tail),
        (0, 1, 2, 3, 4, 5, 6, 7),
        ("body", "leg_front_left", "leg_front_right", "leg_back_left", "leg_back_right",
         "neck", "head", "tail"),
    )


def _layout_ellipsoid() -> _Layout:
    return _Layout((_Ellipsoid((0.0, 0.0, 0.0), (1.0, 0.7, 0.5)),), (0,), ("ellipsoid",))


def _layout_l_shape() -> _Layout:
    # A long foot and an upright box standing on one end of it, 0.1 in from the foot's edges
    # so that the two parts meet along one closed concave crease (no coplanar faces).
    foot = _Box((0.0, 0.0, 0.0), (4.0, 1.2, 1.0))
    upright = _Box((0.1, 0.1, 0.9), (1.1, 1.1, 3.5))
    return _Layout((foot, upright), (0, 1), ("foot", "upright"))


def _layout_plane() -> _Layout:
    return _Layout((_Square(1.0),), (0,), ("plane",))


_LAYOUTS: dict[str, Callable[[], _Layout]] = {
    "dumbbell": _layout_dumbbell,
    "snowman": _layout_snowman,
    "cross": _layout_cross,
    "table": _layout_table,
    "quadruped": _layout_quadruped,
    "ellipsoid": _layout_ellipsoid,
    "l_shape": _layout_l_shape,
    "plane": _layout_plane,
}


# --------------------------------------------------------------------------- sampling


def _sample_layout(layout: _Layout, n_points: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Uniform-by-area sample of the union's surface: (points, normals, labels)."""
    areas = np.array([p.area for p in layout.primitives])
    exposed = 1.0  # running estimate of the fraction of samples that survive
    while True:
        n_draw = math.ceil(1.2 * n_points / exposed) + 16
        counts = rng.multinomial(n_draw, areas / areas.sum())
        pts, nrm, lab = [], [], []
        for i, (prim, count) in enumerate(zip(layout.primitives, counts, strict=True)):
            p, n = prim.sample(int(count), rng)
            drop = np.zeros(len(p), dtype=bool)
            for j, other in enumerate(layout.primitives):
                if j != i:
                    # Coincident surfaces (measure zero for curved primitives) are kept once,
                    # by the primitive listed first.
                    drop |= other.contains(p, _ON_SURFACE_TOL if j < i else -_ON_SURFACE_TOL)
            pts.append(p[~drop])
            nrm.append(n[~drop])
            lab.append(np.full(int((~drop).sum()), layout.part_of[i], dtype=np.int64))
        points, normals, labels = np.concatenate(pts), np.concatenate(nrm), np.concatenate(lab)
        _, first = np.unique(points, axis=0, return_index=True)
        first.sort()
        if len(first) >= n_points:
            pick = first[rng.choice(len(first), size=n_points, replace=False)]
            return points[pick], normals[pick], labels[pick]
        exposed = max(len(first) / n_draw, 1e-3) / 1.5
        log.debug("resampling: %d of %d samples left, need %d", len(first), n_draw, n_points)


def _random_similarity(
    points: np.ndarray, normals: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Apply a uniform random rotation, a log-uniform scale in [0.1, 10] and a translation."""
    quat = rng.standard_normal(4)  # a normalised 4-d Gaussian is a uniform unit quaternion
    rotation = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    scale = 10.0 ** rng.uniform(-1.0, 1.0)
    shift = rng.uniform(-10.0, 10.0, size=3)
    return scale * points @ rotation.T + shift, normals @ rotation.T


def _make(name: str, n_points: int, random_state, transform: bool) -> SyntheticShape:
    n_points = check_int(n_points, name="n_points", minimum=1)
    if not isinstance(transform, (bool, np.bool_)):
        msg = f"transform must be True or False, got {transform!r}"
        raise InvalidInputError(msg)
    rng = check_random_state(random_state)
    layout = _LAYOUTS[name]()
    points, normals, labels = _sample_layout(layout, n_points, rng)
    if transform:
        points, normals = _random_similarity(points, normals, rng)
    normals = normals / np.linalg.norm(normals, axis=1)[:, None]
    return SyntheticShape(name=name, points=points, normals=normals, labels=labels,
                          part_names=layout.part_names)


# --------------------------------------------------------------------------- public shapes


def dumbbell(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
             transform: bool = True) -> SyntheticShape:
    """Two balls joined by a long round bar: 3 parts.

    Parts: ``left_ball``, ``handle``, ``right_ball``. The balls have radius 1 and centres 5
    apart; the bar (radius 0.4) shows a length of about 3.2 between them and meets each
    ball along a concave circle.

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = dumbbell(500)
    >>> s.points.shape, s.part_names
    ((500, 3), ('left_ball', 'handle', 'right_ball'))
    """
    return _make("dumbbell", n_points, random_state, transform)


def snowman(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
            transform: bool = True) -> SyntheticShape:
    """Three stacked, overlapping balls of decreasing radius: 3 parts.

    Parts: ``bottom`` (radius 1), ``middle`` (radius 0.7), ``head`` (radius 0.45); each
    ball overlaps the next, so consecutive balls meet along a concave circle.

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = snowman(500, transform=False)
    >>> s.part_names, bool(s.points[:, 2].max() < 2.86)
    (('bottom', 'middle', 'head'), True)
    """
    return _make("snowman", n_points, random_state, transform)


def cross(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
          transform: bool = True) -> SyntheticShape:
    """A ball with four equal round arms in one plane, like a plus sign: 5 parts.

    Parts: ``center`` (ball of radius 1), ``arm_+x``, ``arm_+y``, ``arm_-x``, ``arm_-y``
    (capsules of radius 0.35 reaching 2.95 from the centre, about 2 long outside the ball).

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = cross(500)
    >>> s.n_parts, sorted(set(s.labels.tolist()))
    (5, [0, 1, 2, 3, 4])
    """
    return _make("cross", n_points, random_state, transform)


def table(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
          transform: bool = True) -> SyntheticShape:
    """A rectangular slab on four round legs: 5 parts.

    Parts: ``top`` (a 3 x 2 x 0.2 box), ``leg_+x+y``, ``leg_-x+y``, ``leg_-x-y``,
    ``leg_+x-y`` (flat-ended cylinders of radius 0.15, 1.6 long below the slab).

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = table(500, transform=False)
    >>> s.part_names[0], bool(np.isclose(s.points[:, 2].min(), -1.7))
    ('top', True)
    """
    return _make("table", n_points, random_state, transform)


def quadruped(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
              transform: bool = True) -> SyntheticShape:
    """A four-legged animal: 8 parts.

    Parts, in label order: ``body`` (ellipsoid 1.6 x 0.7 x 0.6), ``leg_front_left``,
    ``leg_front_right``, ``leg_back_left``, ``leg_back_right`` (capsules of radius 0.22),
    ``neck`` (capsule of radius 0.24), ``head`` (ellipsoid), ``tail`` (capsule of radius
    0.12). The animal faces +x, with +z up. This is the bundled demo shape (see
    :func:`write_demo`).

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = quadruped(1000)
    >>> s.n_parts, s.part_names[-1]
    (8, 'tail')
    """
    return _make("quadruped", n_points, random_state, transform)


def ellipsoid(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
              transform: bool = True) -> SyntheticShape:
    """A convex ellipsoid with semi-axes 1, 0.7 and 0.5: 1 part.

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = ellipsoid(300, transform=False)
    >>> q = s.points / [1.0, 0.7, 0.5]
    >>> bool(np.allclose((q * q).sum(axis=1), 1.0))
    True
    """
    return _make("ellipsoid", n_points, random_state, transform)


def l_shape(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
            transform: bool = True) -> SyntheticShape:
    """An L of two boxes: 2 parts.

    Parts: ``foot`` (a 4 x 1.2 x 1 box) and ``upright`` (a 1 x 1 x 2.6 box standing on one
    end of the foot, 0.1 in from the foot's edges, so that no faces are coplanar and the two
    parts meet along one closed concave crease).

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = l_shape(400, transform=False)
    >>> s.part_names, sorted(np.unique(np.abs(s.normals).argmax(axis=1)).tolist())
    (('foot', 'upright'), [0, 1, 2])
    """
    return _make("l_shape", n_points, random_state, transform)


def plane(n_points: int = 8000, *, random_state: int | np.random.Generator | None = 0,
          transform: bool = True) -> SyntheticShape:
    """A flat 2 x 2 square patch with normal +z: 1 part, an open surface.

    Parameters
    ----------
    n_points : int, default=8000
        Number of points.
    random_state : int, Generator or None, default=0
        Seed of the sampling and of the random motion; the same seed gives the same shape.
    transform : bool, default=True
        Apply a uniform random rotation, a translation and a uniform scale in [0.1, 10].

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``n_points`` is not a positive integer or ``random_state`` is not a seed.

    Examples
    --------
    >>> s = plane(100, transform=False)
    >>> bool(np.all(s.points[:, 2] == 0.0)), s.normals[0].tolist()
    (True, [0.0, 0.0, 1.0])
    """
    return _make("plane", n_points, random_state, transform)


SHAPES: dict[str, Callable[..., SyntheticShape]] = {
    "dumbbell": dumbbell,
    "snowman": snowman,
    "cross": cross,
    "table": table,
    "quadruped": quadruped,
    "ellipsoid": ellipsoid,
    "l_shape": l_shape,
    "plane": plane,
}
"""Every synthetic shape by name; each value is called as ``f(n_points, *, random_state, transform)``."""


def make_shape(name: str, **kwargs) -> SyntheticShape:
    """Build a synthetic shape by name.

    Parameters
    ----------
    name : str
        One of the keys of :data:`SHAPES`: ``'dumbbell'``, ``'snowman'``, ``'cross'``,
        ``'table'``, ``'quadruped'``, ``'ellipsoid'``, ``'l_shape'``, ``'plane'``.
    **kwargs
        Passed to the shape function: ``n_points``, ``random_state``, ``transform``.

    Returns
    -------
    SyntheticShape

    Raises
    ------
    InvalidInputError
        If ``name`` is not a known shape (the message lists the choices), or a keyword
        value is invalid.

    Examples
    --------
    >>> make_shape("snowman", n_points=300).labels.shape
    (300,)
    >>> make_shape("teapot")
    Traceback (most recent call last):
    ...
    pointparts.errors.InvalidInputError: shape must be one of 'dumbbell', 'snowman', \
'cross', 'table', 'quadruped', 'ellipsoid', 'l_shape', 'plane', got 'teapot'
    """
    check_option(name, SHAPES, name="shape")
    allowed = {"n_points", "random_state", "transform"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        msg = f"make_shape got unknown keyword(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}"
        raise InvalidInputError(msg)
    return SHAPES[name](**kwargs)


def _mean_spacing(points: np.ndarray) -> float:
    """Mean distance from each point to its nearest neighbour."""
    dist, _ = cKDTree(points).query(points, k=2)
    return float(dist[:, 1].mean())


def noisy(shape: SyntheticShape, sigma: float, *,
          random_state: int | np.random.Generator | None = 0) -> SyntheticShape:
    """A copy of ``shape`` with Gaussian noise on the positions.

    Parameters
    ----------
    shape : SyntheticShape
        The clean shape (at least 2 points).
    sigma : float
        Standard deviation of the noise on each coordinate, in units of the mean
        nearest-neighbour spacing of ``shape.points``; 0 returns an unchanged copy.
    random_state : int, Generator or None, default=0
        Seed of the noise.

    Returns
    -------
    SyntheticShape
        Same name, labels, part names and (exact, noise-free) normals; new points.

    Raises
    ------
    InvalidInputError
        If ``shape`` is not a SyntheticShape with 2 or more points or ``sigma`` is negative.

    Examples
    --------
    >>> clean = ellipsoid(400)
    >>> moved = noisy(clean, 0.5).points - clean.points
    >>> moved.shape, bool(moved.std() > 0)
    ((400, 3), True)
    """
    if not isinstance(shape, SyntheticShape) or shape.n_points < 2:
        msg = f"shape must be a SyntheticShape with at least 2 points, got {type(shape).__name__}"
        raise InvalidInputError(msg)
    sigma = check_float(sigma, name="sigma", low=0.0)
    rng = check_random_state(random_state)
    spacing = _mean_spacing(shape.points)
    points = shape.points + rng.normal(scale=sigma * spacing, size=shape.points.shape)
    return replace(shape, points=points, normals=shape.normals.copy(), labels=shape.labels.copy())


# --------------------------------------------------------------------------- bundled demo


def demo_path() -> Path:
    """Path of the bundled demo point cloud, a quadruped with ground-truth parts.

    The file is a binary little-endian PLY with 15,000 vertices carrying ``x y z nx ny nz``
    (float32) and ``part`` (int32, the ground-truth label, see :func:`quadruped`). It is
    written by :func:`write_demo`.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    PointpartsError
        If the installed package does not contain the file.

    Examples
    --------
    >>> p = demo_path()
    >>> p.name, p.is_file()
    ('demo_quadruped.ply', True)
    """
    path = Path(str(files("pointparts").joinpath("data", DEMO_FILE)))
    if not path.is_file():
        msg = f"the bundled demo file {path} is missing from the installation; reinstall pointparts"
        raise PointpartsError(msg)
    return path


def write_demo(path: str | os.PathLike) -> Path:
    """Write the demo point cloud (regenerates the bundled file byte for byte).

    Parameters
    ----------
    path : str or PathLike
        Output file; replaced if it exists.

    Returns
    -------
    pathlib.Path
        The path written.

    See Also
    --------
    demo_path : The bundled copy.

    Notes
    -----
    The content is ``quadruped(15000, random_state=0, transform=False)`` stored as float32
    positions and normals and an int32 ``part`` property, with no comments in the header,
    so the output is the same on every run.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = write_demo(Path(tmp) / "demo.ply")
    ...     out.read_bytes() == demo_path().read_bytes()
    True
    """
    from plyfile import PlyData, PlyElement

    shape = quadruped(DEMO_POINTS, random_state=0, transform=False)
    vertex = np.empty(
        shape.n_points,
        dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
               ("part", "<i4")],
    )
    for i, axis in enumerate("xyz"):
        vertex[axis] = shape.points[:, i]
        vertex["n" + axis] = shape.normals[:, i]
    vertex["part"] = shape.labels
    out = Path(path)
    PlyData([PlyElement.describe(vertex, "vertex")], text=False, byte_order="<").write(str(out))
    return out
