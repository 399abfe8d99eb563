"""The front: ``decompose()`` and the estimator ``PartDecomposer``.

It validates the input once, moves it to the unit frame, gives it normals (given, estimated
or smoothed; a method that reads a subset estimates its own, see ``Method.estimates_normals``),
runs the method the registry names, and falls back to another when the method
does not apply (:class:`NotClosedError`). Everything a method reads of its own is in its
options object (:class:`ConvexityOptions`, :class:`FuzzyOptions`).
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from . import convexity as _convexity  # noqa: F401  (registers the method)
from . import fuzzy as _fuzzy  # noqa: F401  (registers the method)
from ._degenerate import distinct_points, flat_rank, single_part
from ._options import METHODS, NORMALS_POLICIES, Method, MethodOptions, resolve_method
from ._validation import (
    MIN_POINTS,
    check_colors,
    check_int,
    check_normals,
    check_option,
    check_points,
    check_run,
    query_threads,
    unit_frame,
)
from .convexity.carving import per_point_viewpoints
from .errors import InvalidInputError, NotClosedError, NotFittedError, PointpartsWarning
from .normals import _estimate_normals, _smooth_normals
from .result import Decomposition
from .sampling import random_subset

__all__ = ["MIN_POINTS", "NORMALS_POLICIES", "PartDecomposer", "decompose"]

_MAX_SIGN_FLIPS = 0.005
"""Given normals are re-oriented when more of their tangent neighbour pairs than this disagree in sign."""

_FLIP_PROBES = 5_000
"""Points at most whose neighbours tell oriented normals from arbitrary signs (:func:`_sign_flips`).
Against 20,000 probes, psb-dev's 57 models take the same decision in all 456 cases (closed samples
of 20K and 50K points, normals oriented, flipped at random or facing a viewpoint; scans of 20K,
signs as given or facing the sensor; the share moves by 0.0007 at most within 0.003 of the 0.005
threshold), for 0.04 s less a 20K cloud (docs/PERFORMANCE.md, "Twenty-fifth session")."""

_FLIP_NEIGHBOURS = 50_000
"""Points at most among which :func:`_sign_flips` looks for those neighbours (a k-d tree of them)."""

_ORIENT_POINTS = 50_000
"""Points at most whose oriented PCA normals sign inconsistent given normals (:func:`_reoriented`)."""

log = logging.getLogger(__name__)

_COMMON = ("n_parts", "max_depth", "boundary", "smooth_normals", "normals_policy", "fallback", "random_state",
           "n_jobs", "progress")
"""Keywords of decompose() besides the points, normals and method: read by every method."""


@contextmanager
def _stages(enabled: bool) -> Iterator[Callable[[str], Any]]:
    """Yield ``stage(name)``, a context manager that logs (and shows, if enabled) a stage's time."""
    progress = None
    if enabled:
        from rich.console import Console
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                            console=Console(stderr=True), transient=True)
        progress.start()

    @contextmanager
    def stage(name: str) -> Iterator[None]:
        task = progress.add_task(name, total=None) if progress is not None else None
        start = time.perf_counter()
        yield
        log.debug("%s: %.3f s", name, time.perf_counter() - start)
        if progress is not None:
            progress.remove_task(task)

    try:
        yield stage
    finally:
        if progress is not None:
            progress.stop()


def decompose(
    points: Any,
    normals: Any = None,
    viewpoint: Any = None,
    *,
    colors: Any = None,
    method: str | MethodOptions = "convexity",
    n_parts: int | None = None,
    max_depth: int | None = None,
    boundary: str = "mincut",
    smooth_normals: bool = False,
    normals_policy: str = "auto",
    fallback: str | MethodOptions | None = "fuzzy",
    random_state: int | np.random.Generator | None = 0,
    n_jobs: int | None = -1,
    progress: bool = False,
    **deprecated: Any,
) -> Decomposition:
    """Decompose a point-sampled object into a hierarchy of parts.

    Parameters
    ----------
    points : (n, 3) array-like or object
        Point positions (any float dtype); n >= 10. Or an Open3D, trimesh or PyVista point
        cloud or mesh, or a torch tensor, whose normals are used when ``normals`` is None;
        a mesh is sampled as :func:`pointparts.io.read_points` samples it (the labels are
        those of its samples).
    normals : (n, 3) array-like, optional
        Outward normals; estimated from the points (PCA, oriented by a spanning tree) when omitted,
        where the method reads them: the convexity method on a cloud larger than the subset it
        reads (``max_closed_points`` or ``max_points``) estimates those of its subset only, and
        every other point's ``result.normals`` is its nearest subset point's.
        Signs that are not consistent (PCL or Open3D normals: arbitrary, or facing a sensor)
        are handled by ``normals_policy``.
    viewpoint : (3,) or (n, 3) array-like, optional
        Where the sensor stood: one position for the cloud, or one per point (a cloud merged
        from several scans). A cloud that encloses no volume (a scan from one side) is carved
        along the rays from its viewpoints; without them, one viewpoint is estimated from the
        points (``convexity.carving.estimate_viewpoint``).
    colors : (n, 3) array-like, optional
        Colours (0..1, or 0..255 integers), for a method that reads them (the fuzzy method's
        ``color_weight``).
    method : {"convexity", "fuzzy"} or options object, default="convexity"
        A registered method by name, with its default options, or its options object
        (``ConvexityOptions(tau=0.8)``, ``FuzzyOptions(delta=0.1)``). "convexity": parts by
        weak convexity, creases and thickness (docs/CONVEXITY.md); "fuzzy": the paper's
        hierarchical fuzzy clustering and cuts.
    n_parts : int, optional
        Exact number of final parts; by default chosen by the method.
    max_depth : int, optional
        Deepest hierarchy level, at least 1 (the root, the whole object, is level 0); the
        fuzzy method's default is 8 with automatic parts and unlimited with ``n_parts``; the
        convexity method's is unlimited.
    boundary : {"mincut", "argmax"}, default="mincut"
        Boundaries between parts by minimum cut (PyMaxflow), or the most likely part.
    smooth_normals : bool, default=False
        With given normals, use the PCA normals of the cloud instead, signed like the given
        ones (smooths a coarse mesh's facet normals; see ``normals.smooth_normals``).
    normals_policy : {"auto", "use", "orient", "ignore"}, default="auto"
        Given normals: "use" them as they are; "orient" their signs by a spanning tree
        (``normals.orient_normals``); "ignore" them and estimate normals; "auto": use them when
        their signs are consistent, orient them otherwise, and orient them and run again when
        signs that look consistent enclose no volume (normals facing a sensor across the sharp
        edges of a box) before falling back (logged at -v).
    fallback : method name, options object or None, default="fuzzy"
        The method to run when ``method`` does not apply (the convexity method on a cloud that
        encloses no volume), with a warning; None raises :class:`NotClosedError` instead.
    random_state : int, Generator or None, default=0
        Seed of the random steps (the convexity method's subset, grid probes and k-means).
    n_jobs : int or None, default=-1
        Processes for the fuzzy method's all-pairs shortest paths (-1: one per core; Linux
        only, see ``geodesic_distances``); for the convexity method, other than 1 or None, the
        samples' graph is built in a forked process while the occupancy grid is made (Linux, two
        cores or more). Results do not depend on it.
    progress : bool, default=False
        Show progress of the stages on stderr.
    **deprecated
        The fuzzy method's options as keywords (``delta=0.1``) and ``convexity_options``
        (a dict) still work until 0.3, with a DeprecationWarning: pass an options object.

    Returns
    -------
    Decomposition
        ``params`` records the options of the run and ``params["method"]`` the method that
        ran; ``options`` is its options object.

    Raises
    ------
    InvalidInputError
        On malformed points, normals or options.
    NotClosedError
        When the method does not apply and ``fallback`` is None.

    Warns
    -----
    PointpartsWarning
        When ``n_parts`` cannot be reached, or when the method falls back.

    See Also
    --------
    PartDecomposer : the same as an estimator object.
    pointparts.convexity.convexity_decomposition, pointparts.fuzzy.fuzzy_decomposition

    Examples
    --------
    >>> from pointparts.datasets import dumbbell
    >>> shape = dumbbell(2000, random_state=0)
    >>> result = decompose(shape.points, shape.normals)
    >>> result.n_parts, result.labels.shape, result.params["method"]
    (3, (2000,), 'convexity')
    """
    from .io import read_points  # here, not at the top: `import pointparts` stays light
    from .io.objects import is_foreign_object

    if is_foreign_object(points):  # Open3D, trimesh, PyVista, torch: read like a file
        data = read_points(points, random_state=random_state)
        points, normals = data.points, data.normals if normals is None else normals
        colors = data.colors if colors is None else colors
    points = check_points(points, min_points=MIN_POINTS)
    normals_given = normals is not None
    if normals_given:
        normals = check_normals(normals, len(points))
    colors = None if colors is None else check_colors(colors, len(points))
    options = resolve_method(method)
    fallback_options = None if fallback is None else resolve_method(fallback, name="fallback")
    if deprecated:
        options, fallback_options = _apply_deprecated(deprecated, options, fallback_options)
    n_parts, max_depth, boundary, rng = check_run(n_parts, max_depth, boundary, random_state)
    if not isinstance(smooth_normals, (bool, np.bool_)):
        msg = f"smooth_normals must be true or false, got {smooth_normals!r}"
        raise InvalidInputError(msg)
    if check_int(n_jobs, name="n_jobs", allow_none=True) == 0:
        msg = "n_jobs must be a positive number of processes, -1 (all cores) or None, got 0"
        raise InvalidInputError(msg)
    normals_policy = check_option(normals_policy, NORMALS_POLICIES, name="normals_policy")
    views = per_point_viewpoints(viewpoint, len(points))
    all_local, centre, scale = unit_frame(points)
    local, distinct, copy = all_local, distinct_points(points), None
    if distinct is not None:
        first, copy = distinct
        log.debug("%d of the %d points repeat another: the method runs on the %d distinct positions",
                  len(points) - len(first), len(points), len(first))
        local, normals, colors = all_local[first], _rows(normals, first), _rows(colors, first)
        views = _rows(views, first)
    common = dict(n_parts=n_parts, max_depth=max_depth, boundary=boundary, rng=rng, n_jobs=n_jobs,
                  colors=colors, viewpoint=None if views is None else (views - centre) / scale)
    if flat_rank(local) <= 1:
        warnings.warn("the points lie on one line (or at one place): one part", PointpartsWarning,
                      stacklevel=2)
        used = np.zeros((len(points), 3)) if normals is None else _rows(normals, copy)
        params = {"n_parts": n_parts, "max_depth": max_depth, "boundary": boundary, "method": None,
                  "fell_back_from": None, "collinear": True}
        return single_part(used, params)
    if len(local) < MIN_POINTS:
        msg = f"points must hold at least {MIN_POINTS} distinct positions, got {len(local)}"
        raise InvalidInputError(msg)

    with _stages(progress) as stage:
        if normals is not None and normals_policy != "use":
            with stage("checking normals"):
                normals, normals_used = _apply_normals_policy(local, normals, normals_policy)
        else:
            normals_used = "use" if normals_given else "estimated"
        if normals is not None and smooth_normals:
            with stage("smoothing normals"):
                normals = _smooth_normals(local, normals)
        normals = _normals_for(METHODS[options.method], local, normals, stage)
        ran, fell_back_from = options, None
        start = rng.bit_generator.state
        result, failure = _run_or_fail(METHODS[options.method], local, normals, options, stage, common)
        if failure is not None and normals_policy == "auto" and normals_used == "use":
            # Signs that look consistent can still face a sensor: across the creases of a CAD
            # part the local test cannot tell a flip from the crease itself.
            log.debug("normals: the given signs enclose no volume (%s); re-oriented by a spanning tree "
                      "and tried again", failure)
            with stage("checking normals"):
                normals, normals_used = _reoriented(local, normals), "orient"
            rng.bit_generator.state = start  # the draws of a first run
            result, failure = _run_or_fail(METHODS[options.method], local, normals, options, stage, common)
        if failure is not None:
            if fallback_options is None:
                raise failure
            warnings.warn(f"method={options.method!r}: {failure}; using method={fallback_options.method!r}",
                          PointpartsWarning, stacklevel=2)
            ran, fell_back_from = fallback_options, options.method
            normals = _normals_for(METHODS[ran.method], local, normals, stage)
            result = METHODS[ran.method].run(local, normals, ran, stage=stage, **common)
    if distinct is not None:
        result = result.carried_to(all_local, result.normals[copy], first, nearest=copy)
    params = {**result.params, "n_parts": n_parts, "max_depth": max_depth, "boundary": boundary,
              "smooth_normals": bool(smooth_normals), "normals_given": normals_given,
              "normals_policy": normals_policy, "normals_used": normals_used,
              "viewpoint_given": views is not None, "distinct_points": len(local), "collinear": False,
              "random_state": random_state if isinstance(random_state, (int, type(None))) else "Generator",
              "method": ran.method, "fell_back_from": fell_back_from}
    return replace(result, params=params, options=ran)


def _run_or_fail(method: Method, points: np.ndarray, normals: np.ndarray | None, options: MethodOptions,
                 stage: Callable[[str], Any], common: dict[str, Any]) -> tuple[Any, NotClosedError | None]:
    """The method's decomposition and None, or None and the :class:`NotClosedError` it raised."""
    try:
        return method.run(points, normals, options, stage=stage, **common), None
    except NotClosedError as exc:
        return None, exc


def _normals_for(method: Method, points: np.ndarray, normals: np.ndarray | None,
                 stage: Callable[[str], Any]) -> np.ndarray | None:
    """The normals ``method`` is given: ``normals``, or when there are none and the method does not
    estimate its own (:attr:`Method.estimates_normals`), PCA normals of every point."""
    if normals is not None or method.estimates_normals:
        return normals
    with stage("estimating normals"):
        return _estimate_normals(points)


def _rows(values: np.ndarray | None, rows: np.ndarray | None) -> np.ndarray | None:
    """``values[rows]``, or ``values`` when either is None."""
    return values if values is None or rows is None else values[rows]


def _apply_normals_policy(points: np.ndarray, normals: np.ndarray,
                          policy: str) -> tuple[np.ndarray | None, str]:
    """Given normals after ``policy`` ("auto", "orient" or "ignore"), and what was done with them.

    None stands for normals to estimate; what was done is "use", "orient" or "estimated".
    """
    if policy == "ignore":
        log.debug("normals: given normals ignored (normals_policy='ignore'); estimating them")
        return None, "estimated"
    if policy == "orient":
        log.debug("normals: given normals re-oriented by a spanning tree (normals_policy='orient')")
        return _reoriented(points, normals), "orient"
    flips = _sign_flips(points, normals)
    if flips > _MAX_SIGN_FLIPS:
        log.debug("normals: %.1f%% of the neighbours on one tangent plane disagree in sign (arbitrary, or "
                  "facing a sensor): re-oriented by a spanning tree", 100 * flips)
        return _reoriented(points, normals), "orient"
    log.debug("normals: the given normals are consistently oriented (%.2f%% of tangent neighbours disagree): "
              "used as given", 100 * flips)
    return normals, "use"


def _reoriented(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The given normals (n, 3), each signed like the cloud's PCA normals oriented by a spanning tree.

    The tree is grown on the PCA normals, which are smooth across creases; grown on exact facet
    normals it flips whole faces across creases of 90° or more (``tests/test_normals.py``). A
    cloud of more than :data:`_ORIENT_POINTS` gets them at a random subset of that many (the
    neighbourhoods still from the whole cloud), and every other point is signed like its
    nearest subset point's: the tree over a million points cost 28 s.
    """
    if len(points) <= _ORIENT_POINTS:
        reference = _estimate_normals(points)
    else:
        at = random_subset(points, _ORIENT_POINTS, 0)
        nearest = cKDTree(points[at]).query(points, workers=query_threads())[1]
        reference = _estimate_normals(points, at=at)[nearest]
    sign = np.sign(np.einsum("ij,ij->i", normals, reference))
    sign[sign == 0] = 1.0
    return normals * sign[:, None]


def _sign_flips(points: np.ndarray, normals: np.ndarray, n_neighbors: int = 8) -> float:
    """Share of neighbour pairs on one tangent plane (normals within 37°, the edge within 17° of
    the plane) whose normals point to opposite sides: about 0 for oriented normals, half for
    random signs, a percent or more for normals facing one viewpoint (along its silhouette).

    A large cloud is read at every k-th point (at most ``_FLIP_PROBES`` of them, each with its
    neighbours among at most ``_FLIP_NEIGHBOURS`` points, also every j-th), so that the share
    is taken near the densities the threshold was set at: for signs facing a sensor it falls
    as the spacing (0.027 at 20K points, 0.016 at 60K, 0.004 over every point of a million).
    """
    step = -(-len(points) // _FLIP_NEIGHBOURS)  # copied: gathers from a strided view cost three times more
    points, normals = np.ascontiguousarray(points[::step]), np.ascontiguousarray(normals[::step])
    every = -(-len(points) // _FLIP_PROBES)
    probe, own = points[::every], normals[::every]
    dist, idx = cKDTree(points).query(probe, k=n_neighbors + 1, workers=query_threads())
    dots = np.einsum("ik,ijk->ij", own, normals[idx[:, 1:]])
    edge = points[idx[:, 1:]] - probe[:, None, :]
    off_plane = np.abs(np.einsum("ik,ijk->ij", own, edge)) / np.maximum(dist[:, 1:], 1e-300)
    tangent = (np.abs(dots) > 0.8) & (off_plane < 0.3)
    return float(np.count_nonzero((dots < 0) & tangent) / max(np.count_nonzero(tangent), 1))


def _apply_deprecated(keywords: dict[str, Any], options: MethodOptions,
                      fallback: MethodOptions | None) -> tuple[MethodOptions, MethodOptions | None]:
    """Fold the keywords of pointparts < 0.2 into the options objects, with a DeprecationWarning."""
    keywords = dict(keywords)
    fuzzy_names = set(METHODS["fuzzy"].options.field_names())
    unknown = sorted(set(keywords) - fuzzy_names - {"convexity_options"})
    if unknown:
        msg = f"decompose() got an unexpected keyword argument {unknown[0]!r}"
        raise TypeError(msg)
    warnings.warn("passing method options to decompose() as keywords is deprecated and goes in 0.3: "
                  "pass method=FuzzyOptions(...) or ConvexityOptions(...)", DeprecationWarning, stacklevel=3)
    convexity_changes = keywords.pop("convexity_options", None)
    if convexity_changes is not None:
        if not isinstance(convexity_changes, dict):
            msg = f"convexity_options must be a dict, got {type(convexity_changes).__name__}"
            raise InvalidInputError(msg)
        if options.method != "convexity":
            msg = f"convexity_options given with method={options.method!r}"
            raise InvalidInputError(msg)
        options = options.replace(**convexity_changes)
    if keywords:
        if options.method == "fuzzy":
            options = options.replace(**keywords)
        elif fallback is not None and fallback.method == "fuzzy":
            fallback = fallback.replace(**keywords)
    return options, fallback


class PartDecomposer:
    """Estimator interface to :func:`decompose` (the same parameters, stored unchanged).

    The method's own options are nested parameters, as in scikit-learn:
    ``get_params()["method__tau"]``, ``set_params(method__tau=0.8)``, and a grid search over
    ``{"method__tau": [0.8, 0.9]}``.

    Attributes
    ----------
    labels_ : (n,) int64
        Final labels, after :meth:`fit`.
    hierarchy_ : PartTree
    result_ : Decomposition

    Examples
    --------
    >>> from pointparts.datasets import dumbbell
    >>> shape = dumbbell(2000, random_state=0)
    >>> int(PartDecomposer(n_parts=2).fit_predict(shape.points, shape.normals).max())
    1
    >>> PartDecomposer().set_params(method__tau=0.8).get_params()["method__tau"]
    0.8
    """

    def __init__(self, n_parts: int | None = None, *, method: str | MethodOptions = "convexity",
                 max_depth: int | None = None, boundary: str = "mincut", smooth_normals: bool = False,
                 normals_policy: str = "auto", fallback: str | MethodOptions | None = "fuzzy",
                 random_state: int | None = 0,
                 n_jobs: int | None = -1, progress: bool = False, **deprecated: Any) -> None:
        if deprecated:
            method, fallback = _apply_deprecated(deprecated, resolve_method(method),
                                                 None if fallback is None else resolve_method(fallback))
        self.n_parts = n_parts
        self.method = method
        self.max_depth = max_depth
        self.boundary = boundary
        self.smooth_normals = smooth_normals
        self.normals_policy = normals_policy
        self.fallback = fallback
        self.random_state = random_state
        self.n_jobs = n_jobs
        self.progress = progress

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's parameters; with ``deep``, also ``method__<option>`` for each option."""
        params = {"n_parts": self.n_parts, "method": self.method}
        params.update({name: getattr(self, name) for name in _COMMON if name != "n_parts"})
        if deep:
            for name, value in resolve_method(self.method).get_params().items():
                params[f"method__{name}"] = value
        return params

    def set_params(self, **params: Any) -> PartDecomposer:
        """Set parameters (``method__tau=0.8`` changes one option of the method); return self."""
        nested = {k.partition("__")[2]: v for k, v in params.items() if k.startswith("method__")}
        for name, value in params.items():
            if name.startswith("method__"):
                continue
            if name not in ("method", *_COMMON):
                msg = f"PartDecomposer has no parameter {name!r}"
                raise InvalidInputError(msg)
            setattr(self, name, value)
        if nested:
            self.method = resolve_method(self.method).replace(**nested)
        return self

    def __repr__(self) -> str:
        defaults = PartDecomposer().get_params(deep=False)
        changed = {k: v for k, v in self.get_params(deep=False).items() if v != defaults[k]}
        return "PartDecomposer(" + ", ".join(f"{k}={v!r}" for k, v in changed.items()) + ")"

    def fit(self, points: Any, normals: Any = None, viewpoint: Any = None,
            colors: Any = None) -> PartDecomposer:
        """Decompose ``points`` (n, 3), with optional ``normals``, ``viewpoint``, ``colors``; return self."""
        self.result_ = decompose(points, normals, viewpoint, colors=colors, **self.get_params(deep=False))
        self.labels_ = self.result_.labels
        self.hierarchy_ = self.result_.tree
        return self

    def fit_predict(self, points: Any, normals: Any = None, viewpoint: Any = None,
                    colors: Any = None) -> np.ndarray:
        """Fit and return the labels (n,) int64."""
        return self.fit(points, normals, viewpoint, colors).labels_

    def __getattr__(self, name: str) -> Any:
        if name in ("labels_", "hierarchy_", "result_"):
            msg = f"this PartDecomposer is not fitted yet: call fit() before using {name}"
            raise NotFittedError(msg)
        raise AttributeError(name)
