"""Single-view scans of benchmark meshes, as a depth camera would hand them over, and their scores.

``pointparts benchmark DATA --scan`` scores a method on what users hold rather than on closed
samples: for every model, one seeded random viewpoint; a perspective depth camera at 2.5
bounding-box diagonals from the centre, its field of view framing the bounding sphere; rays
cast through a jittered pixel grid on the mesh (trimesh, with Embree through ``embreex`` when
installed), about ``n_points`` hits, each knowing its face. The cloud goes to the method as a
scanner gives it: the points, the viewpoint, and normals only when asked (facing the sensor,
as depth cameras and PCL give them, or with signs flipped at random). Depth noise moves each
hit along its ray; outliers are scattered in the bounding box (they have no face).

The labels are scored at the points (each counting once; outliers are not scored) against
every human segmentation read at the hit faces, next to every person against the others on
the same points. :func:`spoil_normals` also serves the closed benchmark (``--flip-normals``
without ``--scan``): face normals with random signs, or turned to face a random viewpoint.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import check_float, check_int, check_option
from ..errors import InvalidInputError, MissingDependencyError
from ..sampling import face_normals
from .metrics import CutDiscrepancy

__all__ = ["FLIPS", "Scan", "ScanSettings", "evaluate_scan", "random_viewpoint", "scan_mesh",
           "spoil_normals"]

log = logging.getLogger(__name__)

FLIPS = ("random", "view")
"""Ways of spoiling the signs of normals: at random, or all facing one viewpoint."""

_DISTANCE = 2.5
"""Camera distance from the bounding-box centre, in bounding-box diagonals."""

_OVERSHOOT = 1.15
"""Rays cast per wanted hit, beyond the hit rate a coarse first grid measures."""

_RAY_BATCH = 1000
"""Rays cast at once (:func:`_cast`): bounds the pure ray back-end's memory."""


@dataclass(frozen=True)
class ScanSettings:
    """How scans are taken and handed to the method.

    Attributes
    ----------
    noise : float
        Standard deviation of the depth noise along each ray, a fraction of the bounding-box
        diagonal (0.005: half a percent).
    outliers : float
        Outliers scattered uniformly in the bounding box, a fraction of the points.
    flip : {"random", "view"} or None
        Signs of the given normals: None leaves them facing the sensor (a depth camera's);
        "random" flips each at random; "view" turns them all towards the sensor (the same as
        None on a single view: PCL's default).
    """

    noise: float = 0.0
    outliers: float = 0.0
    flip: str | None = None

    def __post_init__(self) -> None:
        check_float(self.noise, name="noise", low=0.0)
        check_float(self.outliers, name="outliers", low=0.0, high=0.5)
        if self.flip is not None:
            check_option(self.flip, FLIPS, name="flip")


@dataclass(frozen=True)
class Scan:
    """One depth image of a mesh, as points.

    Attributes
    ----------
    points : (n, 3) float64
    normals : (n, 3) float64
        Unit face normals turned to face the viewpoint (random directions for outliers).
    face_index : (n,) int64
        Face hit by each point's ray; -1 for an outlier.
    viewpoint : (3,) float64
    """

    points: np.ndarray
    normals: np.ndarray
    face_index: np.ndarray
    viewpoint: np.ndarray


def random_viewpoint(vertices: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A viewpoint (3,) 2.5 bounding-box diagonals from the box centre, in a uniform random direction.

    Examples
    --------
    >>> box = np.array([[0.0, 0, 0], [1, 1, 1]])
    >>> v = random_viewpoint(box, np.random.default_rng(0))
    >>> round(float(np.linalg.norm(v - 0.5)) / 3**0.5, 6)
    2.5
    """
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return (lo + hi) / 2 + _DISTANCE * float(np.linalg.norm(hi - lo)) * direction


def _cast(mesh: Any, origin: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First hits of rays from ``origin``: locations (h, 3), ray index (h,), face index (h,).

    Cast :data:`_RAY_BATCH` rays at a time: trimesh's pure back-end (rtree) holds every
    candidate triangle of every ray at once (1.4 GB for 10,000 rays on psb 1, a 20K-point scan
    killed at 24 GB), so memory stays bounded whatever the image size; embree is indifferent.
    """
    locations, ray, face = [np.zeros((0, 3))], [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    for start in range(0, len(directions), _RAY_BATCH):
        chunk = directions[start:start + _RAY_BATCH]
        try:
            hits = mesh.ray.intersects_location(np.broadcast_to(origin, chunk.shape), chunk,
                                                multiple_hits=False)
        except (ImportError, ModuleNotFoundError) as exc:
            msg = (f"casting rays needs trimesh's ray back-end: pip install 'pointparts[scan]' (rtree, or "
                   f"embreex for speed): {exc}")
            raise MissingDependencyError(msg) from None
        locations.append(np.asarray(hits[0], dtype=np.float64).reshape(-1, 3))
        ray.append(np.asarray(hits[1], dtype=np.int64) + start)
        face.append(np.asarray(hits[2], dtype=np.int64))
    return np.concatenate(locations), np.concatenate(ray), np.concatenate(face)


def _camera_rays(centre: np.ndarray, radius: float, viewpoint: np.ndarray, side: int,
                 rng: np.random.Generator) -> np.ndarray:
    """Unit directions (side², 3) through a jittered side × side grid framing the bounding sphere."""
    forward = centre - viewpoint
    distance = float(np.linalg.norm(forward))
    forward /= distance
    helper = np.array([0.0, 0, 1]) if abs(forward[2]) < 0.9 else np.array([1.0, 0, 0])
    right = np.cross(forward, helper)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    half = np.tan(np.arcsin(min(radius / distance, 0.999)))
    grid = (np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2)
            + rng.random((side * side, 2))) / side * 2 - 1
    rays = forward + half * (grid[:, :1] * right + grid[:, 1:] * up)
    return rays / np.linalg.norm(rays, axis=1, keepdims=True)


def scan_mesh(vertices: np.ndarray, faces: np.ndarray, n_points: int, *, viewpoint: np.ndarray | None = None,
              settings: ScanSettings | None = None,
              random_state: int | np.random.Generator | None = 0) -> Scan:
    """One perspective depth image of a mesh: ``n_points`` hits (outliers included).

    Parameters
    ----------
    vertices : (v, 3) float64
    faces : (f, 3) int64
    n_points : int
        Points of the scan, outliers included.
    viewpoint : (3,) float64, optional
        Camera position; :func:`random_viewpoint` by default.
    settings : ScanSettings, optional
        Noise and outliers; none by default.
    random_state : int, Generator or None, default=0

    Returns
    -------
    Scan

    Raises
    ------
    InvalidInputError
        When the camera sees too little of the mesh to give ``n_points`` hits.

    Examples
    --------
    >>> import trimesh
    >>> box = trimesh.creation.box()
    >>> s = scan_mesh(box.vertices, box.faces, 500, viewpoint=np.array([0.0, 0, 5]))
    >>> s.points.shape, bool(np.allclose(s.points[:, 2], 0.5)), bool((s.normals[:, 2] > 0.99).all())
    ((500, 3), True, True)
    """
    import trimesh

    n_points = check_int(n_points, name="n_points", minimum=10)
    settings = settings or ScanSettings()
    rng = np.random.default_rng(random_state)
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    if viewpoint is None:
        viewpoint = random_viewpoint(vertices, rng)
    viewpoint = np.asarray(viewpoint, dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, diagonal = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    radius = float(np.linalg.norm(vertices - centre, axis=1).max())
    n_outliers = int(round(settings.outliers * n_points))
    wanted = n_points - n_outliers
    # A coarse image measures the share of rays that hit; the real one is sized from it.
    coarse = _camera_rays(centre, radius, viewpoint, 48, rng)
    rate = max(len(_cast(mesh, viewpoint, coarse)[1]) / len(coarse), 1.0 / len(coarse))
    side = int(np.ceil(np.sqrt(_OVERSHOOT * wanted / rate)))
    for _ in range(4):
        locations, ray, face = _cast(mesh, viewpoint, _camera_rays(centre, radius, viewpoint, side, rng))
        if len(ray) >= wanted:
            break
        side = int(np.ceil(side * np.sqrt(_OVERSHOOT * wanted / max(len(ray), 1))))
    if len(ray) < wanted:
        msg = f"the camera sees {len(ray)} points of the mesh, fewer than the {wanted} asked"
        raise InvalidInputError(msg)
    pick = np.sort(rng.choice(len(ray), wanted, replace=False))
    points, face = locations[pick], face[pick]
    rays = points - viewpoint
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    if settings.noise > 0:
        points = points + rays * rng.normal(scale=settings.noise * diagonal, size=(wanted, 1))
    normals, _ = face_normals(vertices, faces)
    normals = normals[face]
    normals *= np.where(np.einsum("ij,ij->i", normals, rays) > 0, -1.0, 1.0)[:, None]
    if n_outliers:
        scattered = lo + rng.random((n_outliers, 3)) * (hi - lo)
        directions = rng.normal(size=(n_outliers, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        at = np.sort(rng.choice(n_points, n_outliers, replace=False))
        keep = np.setdiff1d(np.arange(n_points), at)
        all_points, all_normals = np.empty((n_points, 3)), np.empty((n_points, 3))
        all_face = np.full(n_points, -1, dtype=np.int64)
        all_points[keep], all_normals[keep], all_face[keep] = points, normals, face
        all_points[at], all_normals[at] = scattered, directions
        points, normals, face = all_points, all_normals, all_face
    return Scan(points=points, normals=normals, face_index=face, viewpoint=viewpoint)


def spoil_normals(points: np.ndarray, normals: np.ndarray, how: str, rng: np.random.Generator,
                 viewpoint: np.ndarray | None = None) -> np.ndarray:
    """Normals (n, 3) with spoilt signs: ``"random"`` flips each with probability 1/2, ``"view"``
    turns every one to face ``viewpoint`` (3,) (as PCL and Open3D orient towards a sensor).

    Examples
    --------
    >>> p = np.array([[0.0, 0, 1], [0.0, 0, -1]])
    >>> spoil_normals(p, p, "view", np.random.default_rng(0), np.array([0.0, 0, 9])).tolist()
    [[0.0, 0.0, 1.0], [-0.0, -0.0, 1.0]]
    """
    check_option(how, FLIPS, name="flip")
    if how == "random":
        return normals * rng.choice([-1.0, 1.0], size=(len(normals), 1))
    if viewpoint is None:
        msg = "flip='view' needs a viewpoint"
        raise InvalidInputError(msg)
    sign = np.where(np.einsum("ij,ij->i", normals, viewpoint - points) < 0, -1.0, 1.0)
    return normals * sign[:, None]


def evaluate_scan(model: Any, *, n_points: int = 20000, parts: str | int = "auto", use_normals: bool = True,
                  scan: ScanSettings | None = None, method_options: dict[str, Any] | None = None,
                  random_state: int = 0, method: Callable[..., Any] | None = None,
                  flip_normals: str | None = None, **_: Any) -> Any:
    """Scan, decompose and score one benchmark model; see the module docstring.

    Parameters are those of :func:`pointparts.evaluation.psb.evaluate_model` (``weighting`` is
    not read: points count once each), plus ``scan``; ``flip_normals`` stands for ``scan.flip``
    when that is None. The method is called as
    ``method(points, normals, viewpoint=..., n_parts=..., random_state=..., **method_options)``.

    Returns
    -------
    ModelScores
        ``n_faces`` counts the faces hit, ``face_labels`` holds the labels of the points.
    """
    from .psb import METRICS, ModelScores, _Labelling, _mean_scores, _score, _target_parts, read_off, read_seg

    if method is None:
        from .._decompose import decompose as method
    scan = scan or ScanSettings()
    flip = scan.flip or flip_normals
    vertices, faces = read_off(model.mesh)
    humans = [read_seg(p, len(faces)) for p in model.segmentations]
    target = _target_parts(model, parts)
    rng = np.random.default_rng(random_state)
    viewpoint = random_viewpoint(vertices, rng)
    shot = scan_mesh(vertices, faces, n_points, viewpoint=viewpoint, settings=scan, random_state=rng)
    normals = None
    if use_normals:
        normals = shot.normals
        if flip is not None:
            normals = spoil_normals(shot.points, normals, flip, rng, viewpoint)
    start = time.perf_counter()
    result = method(shot.points, normals, viewpoint=viewpoint, n_parts=target, random_state=random_state,
                    **(method_options or {}))
    seconds = time.perf_counter() - start
    labels = np.asarray(getattr(result, "labels", result))
    if labels.shape != (n_points,):
        msg = f"the method returned labels of shape {labels.shape} for {n_points} points"
        raise InvalidInputError(msg)
    hit = shot.face_index >= 0
    cd = CutDiscrepancy.from_points(shot.points[hit])
    ours = _Labelling.make(labels[hit], cd)
    people = [_Labelling.make(h[shot.face_index[hit]], cd) for h in humans]
    scores = _mean_scores([_score(cd, ours, h, None) for h in people])
    per_person = []
    for i, h in enumerate(people):
        others = [_score(cd, h, g, None) for j, g in enumerate(people) if j != i]
        if others:
            per_person.append(_mean_scores(others))
    human = _mean_scores(per_person) if per_person else dict.fromkeys(METRICS, float("nan"))
    n_parts = int(np.unique(labels[hit]).size)
    log.info("model %s (%s), scan: %d parts, RI error %.3f (people %.3f), %.1f s",
             model.id, model.category or "-", n_parts, scores["ri"], human["ri"], seconds)
    return ModelScores(model=model, n_faces=int(np.unique(shot.face_index[hit]).size), n_points=n_points,
                       n_parts=n_parts, target_parts=target, method=scores, human=human, seconds=seconds,
                       face_labels=labels)
