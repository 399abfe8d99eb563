"""The one place where user arrays and options are checked."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from .errors import InvalidInputError

MIN_POINTS = 10
"""Fewest points a decomposition works with."""


def check_points(points: Any, *, name: str = "points", min_points: int = 1) -> np.ndarray:
    """Return ``points`` as a new C-contiguous (n, 3) float64 array, or raise.

    Raises
    ------
    InvalidInputError
        If the shape is not (n, 3), values are not finite, or n < ``min_points``.
    """
    try:
        arr = np.array(points, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        msg = f"{name} must be numeric, got {type(points).__name__}: {exc}"
        raise InvalidInputError(msg) from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        msg = f"{name} must have shape (n, 3), got {arr.shape}"
        raise InvalidInputError(msg)
    if arr.shape[0] < min_points:
        msg = f"{name} must hold at least {min_points} points, got {arr.shape[0]}"
        raise InvalidInputError(msg)
    if not np.isfinite(arr).all():  # the rows only when one is bad: the test by rows is slower
        bad = ~np.isfinite(arr).all(axis=1)
        first = int(np.flatnonzero(bad)[0])
        msg = f"{name} has {int(bad.sum())} non-finite rows (NaN or infinity), first at index {first}"
        raise InvalidInputError(msg)
    return np.ascontiguousarray(arr)


def check_normals(normals: Any, n_points: int, *, name: str = "normals") -> np.ndarray:
    """Return ``normals`` as unit-length (n, 3) float64, or raise.

    Raises
    ------
    InvalidInputError
        If the shape differs from (n_points, 3), values are not finite, or a normal has
        zero length.
    """
    arr = check_points(normals, name=name)
    if arr.shape[0] != n_points:
        msg = f"{name} must have one row per point ({n_points}), got {arr.shape[0]}"
        raise InvalidInputError(msg)
    length = _row_lengths(arr)
    zero = length < 1e-12
    if zero.any():
        first = int(np.flatnonzero(zero)[0])
        msg = f"{name} has {int(zero.sum())} zero-length rows, first at index {first}"
        raise InvalidInputError(msg)
    arr /= length[:, None]  # arr is check_points' own copy
    return arr


def _row_lengths(arr: np.ndarray) -> np.ndarray:
    """(n,) Euclidean lengths of the rows of ``arr`` (n, 3): ``np.linalg.norm(arr, axis=1)`` bit for bit
    (the same sum, x² + y² first), in a quarter of its time."""
    x, y, z = arr.T
    return np.sqrt(x * x + y * y + z * z)


def check_colors(colors: Any, n_points: int, *, name: str = "colors") -> np.ndarray:
    """Return ``colors`` as (n, 3) float64 in [0, 1] (integers 0..255 are scaled), or raise."""
    arr = check_points(colors, name=name)
    if arr.shape[0] != n_points:
        msg = f"{name} must have one row per point ({n_points}), got {arr.shape[0]}"
        raise InvalidInputError(msg)
    if arr.size and (arr.min() < 0 or arr.max() > 255):
        msg = f"{name} must lie in [0, 1] or [0, 255], got values in [{arr.min():g}, {arr.max():g}]"
        raise InvalidInputError(msg)
    return arr / 255.0 if arr.size and arr.max() > 1.0 else arr


def check_labels(labels: Any, n_points: int | None = None, *, name: str = "labels") -> np.ndarray:
    """Return ``labels`` as a (n,) int64 array, or raise."""
    arr = np.asarray(labels)
    if arr.ndim != 1:
        msg = f"{name} must be one-dimensional, got shape {arr.shape}"
        raise InvalidInputError(msg)
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            msg = f"{name} must hold integers, got dtype {arr.dtype}"
            raise InvalidInputError(msg)
    if n_points is not None and arr.shape[0] != n_points:
        msg = f"{name} must have {n_points} entries, got {arr.shape[0]}"
        raise InvalidInputError(msg)
    return arr.astype(np.int64)


def check_option(value: Any, allowed: Iterable[Any], *, name: str) -> Any:
    """Return ``value`` if it is one of ``allowed``, else raise with the choices."""
    allowed = tuple(allowed)
    if value not in allowed:
        choices = ", ".join(repr(a) for a in allowed)
        msg = f"{name} must be one of {choices}, got {value!r}"
        raise InvalidInputError(msg)
    return value


def check_int(value: Any, *, name: str, minimum: int | None = None, allow_none: bool = False,
              maximum: int | None = None) -> int | None:
    """Return ``value`` as an int in [``minimum``, ``maximum``], or raise."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        msg = f"{name} must be an integer, got {value!r}"
        raise InvalidInputError(msg)
    if minimum is not None and value < minimum:
        msg = f"{name} must be at least {minimum}, got {value}"
        raise InvalidInputError(msg)
    if maximum is not None and value > maximum:
        msg = f"{name} must be at most {maximum}, got {value}"
        raise InvalidInputError(msg)
    return int(value)


def check_float(value: Any, *, name: str, low: float | None = None, high: float | None = None) -> float:
    """Return ``value`` as a finite float within [low, high], or raise."""
    if isinstance(value, bool):
        msg = f"{name} must be a number, got {value!r}"
        raise InvalidInputError(msg)
    try:
        out = float(value)
    except (TypeError, ValueError):
        msg = f"{name} must be a number, got {value!r}"
        raise InvalidInputError(msg) from None
    if not np.isfinite(out) or (low is not None and out < low) or (high is not None and out > high):
        msg = f"{name} must be a finite number in [{low}, {high}], got {value!r}"
        raise InvalidInputError(msg)
    return out


def check_random_state(seed: Any) -> np.random.Generator:
    """Turn ``None``, an int or a Generator into a ``numpy.random.Generator``."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
        if seed is not None and seed < 0:
            msg = f"random_state must be a non-negative integer, got {seed}"
            raise InvalidInputError(msg)
        return np.random.default_rng(seed)
    msg = f"random_state must be None, an int or a numpy Generator, got {seed!r}"
    raise InvalidInputError(msg)


def query_threads() -> int:
    """Threads for scipy's k-d tree queries: ``OMP_NUM_THREADS`` when set (a Dask worker sets 1,
    so that workers sharing a machine do not oversubscribe it), else every core (-1)."""
    import os

    value = os.environ.get("OMP_NUM_THREADS", "").strip()
    return int(value) if value.isdigit() and int(value) > 0 else -1


def one_blas_thread(function: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator: ``function`` runs with BLAS (numpy's, scipy's OpenBLAS) on one thread, by threadpoolctl.

    The methods' matrix products are small (a thousand samples): OpenBLAS's threads, which spin
    between calls, made the spectral step 10 times slower on a loaded 2-core machine and take
    cores from the method's own threads; the values are the same (docs/PERFORMANCE.md).
    """

    @functools.wraps(function)
    def wrapped(*args: Any, **kwargs: Any) -> Any:
        from threadpoolctl import threadpool_limits  # 40 ms: not at import

        with threadpool_limits(limits=1, user_api="blas"):
            return function(*args, **kwargs)

    return wrapped


def thread_count() -> int:
    """:func:`query_threads` as a count (≥ 1): every core this process may run on stands for -1.

    For the loops the method splits over threads itself (lines of sight) and the distance
    transform; their results do not depend on it.
    """
    import os

    threads = query_threads()
    if threads > 0:
        return threads
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


BOUNDARIES = ("mincut", "argmax")
"""How every method decides the points of a fuzzy band (``boundary=``)."""


def check_run(n_parts: Any, max_depth: Any, boundary: Any,
              random_state: Any) -> tuple[int | None, int | None, str, np.random.Generator]:
    """The options every method reads, checked: n_parts and max_depth (≥ 1 or None), boundary, the seed.

    ``max_depth=1`` keeps the first split; there is no depth 0 (the root alone is one part:
    ``n_parts=1``).
    """
    return (check_int(n_parts, name="n_parts", minimum=1, allow_none=True),
            check_int(max_depth, name="max_depth", minimum=1, allow_none=True),
            check_option(boundary, BOUNDARIES, name="boundary"), check_random_state(random_state))


def unit_frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``points`` (n, 3) moved to their centroid and scaled to unit radius; also the centre and scale.

    Results of the methods do not depend on position or scale: both work in this frame. Any
    finite scale survives: the points are first multiplied by a power of two that brings them
    near 1 (which changes no digit), so neither the centroid nor the radius overflows (1e200)
    or underflows (1e-300), and the frame is the same, bit for bit, as without that step.

    Raises
    ------
    InvalidInputError
        If the points span more than the largest float (their radius overflows).

    Examples
    --------
    >>> local, centre, scale = unit_frame(np.array([[0.0, 0, 0], [4, 0, 0]]))
    >>> local.tolist(), centre.tolist(), scale
    ([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [2.0, 0.0, 0.0], 2.0)
    >>> unit_frame(np.array([[0.0, 0, 0], [4e-300, 0, 0]]))[0].tolist()
    [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    """
    exponent = int(np.frexp(max(points.max(), -points.min()))[1]) if points.size else 0
    if -1022 <= -exponent <= 1023:  # a normal power of two: the product is ldexp's, eight times sooner
        local = points * np.ldexp(1.0, -exponent)
    else:
        local = np.ldexp(points, -exponent)
    centre = local.mean(axis=0)
    local -= centre  # in place, and the scale below: one copy of the points
    radius = float(_row_lengths(local).max()) if points.size else 0.0
    if radius == 0.0:  # every point at one place: the frame only moves them
        return local, np.ldexp(centre, exponent), 1.0
    with np.errstate(over="ignore"):
        scale = float(np.ldexp(radius, exponent))
    if not np.isfinite(scale):
        msg = "points span more than the largest float: their radius overflows"
        raise InvalidInputError(msg)
    local /= radius
    return local, np.ldexp(centre, exponent), scale
