"""End-to-end tests of decompose() and PartDecomposer on shapes with known parts."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import (
    FuzzyOptions,
    InvalidInputError,
    NotFittedError,
    PartDecomposer,
    PointpartsWarning,
    datasets,
    decompose,
)
from pointparts.evaluation import rand_index_error

MAX_RI_ERROR = 0.05

# Shapes a method does not yet recover within MAX_RI_ERROR (see the closing note of issue 2):
# fuzzy: box-like parts joined to a thin slab, the quadruped's legs and the cross (one extra
# part on the ball) with estimated normals. The convexity table with estimated normals sat at a
# tie of its merge criterion (a change of the coordinates by ~1e-16 gave 6 parts instead of 5,
# issue 10) until the medoid of nine k-means runs replaced the single run; with its exact
# (facet) normals it is recovered with the kinks along the sample edges (ninth session).
KNOWN_MISSES = {
    "fuzzy": {("table", True), ("table", False), ("quadruped", False), ("cross", False)},
    "convexity": set(),
}


@pytest.fixture(scope="module")
def shapes():
    return {name: datasets.make_shape(name, random_state=0) for name in
            ("dumbbell", "snowman", "cross", "table", "quadruped", "ellipsoid")}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["convexity", "fuzzy"])
@pytest.mark.parametrize("given", [True, False], ids=["normals-given", "normals-estimated"])
@pytest.mark.parametrize("name", ["dumbbell", "snowman", "cross", "table", "quadruped"])
def test_parts_are_recovered(shapes, name, given, method, request):
    if (name, given) in KNOWN_MISSES[method]:
        request.applymarker(pytest.mark.xfail(strict=True, reason="not yet recovered, see issue 2 note"))
    shape = shapes[name]
    result = decompose(shape.points, shape.normals if given else None, method=method)
    assert rand_index_error(result.labels, shape.labels) <= MAX_RI_ERROR


@pytest.mark.slow
@pytest.mark.parametrize("method", ["convexity", "fuzzy"])
@pytest.mark.parametrize("given", [True, False], ids=["normals-given", "normals-estimated"])
def test_convex_ellipsoid_stays_whole(shapes, given, method):
    shape = shapes["ellipsoid"]
    result = decompose(shape.points, shape.normals if given else None, method=method)
    assert result.n_parts == 1
    assert result.max_depth == 0
    assert result.membership is None


@pytest.fixture(scope="module")
def small():
    return datasets.snowman(2500, random_state=5)


@pytest.fixture(scope="module", params=["convexity", "fuzzy"])
def method(request):
    return request.param


@pytest.fixture(scope="module")
def small_result(small, method):
    return decompose(small.points, small.normals, method=method)


@pytest.mark.slow
def test_result_is_consistent(small, small_result):
    r = small_result
    n = len(small.points)
    assert r.labels.shape == (n,) and r.labels.dtype == np.int64
    # Labels are contiguous and numbered by first appearance in input order.
    first = np.unique(r.labels, return_index=True)[1]
    assert np.array_equal(np.sort(first), first) and np.array_equal(np.unique(r.labels), np.arange(r.n_parts))
    assert np.array_equal(r.labels, r.labels_at_depth(r.max_depth))
    assert r.tree.size[0] == n
    for node in range(1, r.tree.n_nodes):
        kids = r.tree.children(node)
        if len(kids):
            assert r.tree.size[kids].sum() == r.tree.size[node]
    assert r.membership is not None and r.membership.shape[0] == n
    np.testing.assert_allclose(r.membership.sum(axis=1), 1.0, atol=1e-9)
    assert np.array_equal(r.patch[r.base_indices], np.arange(len(r.base_indices)))
    assert r.level_labels().shape == (r.max_depth + 1, n)


@pytest.mark.slow
def test_same_seed_same_labels(small, small_result, method):
    again = decompose(small.points, small.normals, random_state=0, method=method)
    assert np.array_equal(again.labels, small_result.labels)


@pytest.mark.slow
def test_invariant_to_point_order(small, small_result, method):
    perm = np.random.default_rng(11).permutation(len(small.points))
    result = decompose(small.points[perm], small.normals[perm], method=method)
    assert rand_index_error(result.labels, small_result.labels[perm]) == 0.0


@pytest.mark.slow
def test_invariant_to_rigid_motion_and_scale(small, small_result, method):
    rng = np.random.default_rng(12)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    moved = 7.5 * small.points @ q.T + np.array([100.0, -3.0, 42.0])
    result = decompose(moved, small.normals @ q.T, method=method)
    assert rand_index_error(result.labels, small_result.labels) < 1e-3


@pytest.mark.slow
def test_float32_input(small, small_result, method):
    result = decompose(small.points.astype(np.float32), small.normals.astype(np.float32),
                       method=method)
    assert rand_index_error(result.labels, small_result.labels) < 1e-2


@pytest.mark.slow
def test_n_parts_gives_exactly_that_many(small, method):
    for k in (2, 4):
        result = decompose(small.points, small.normals, n_parts=k, method=method)
        assert result.n_parts == k


@pytest.mark.slow
def test_binary_mode_splits_in_two(small):
    result = decompose(small.points, small.normals, n_parts=3, method=FuzzyOptions(mode="binary"))
    assert result.n_parts == 3
    assert all(len(result.tree.children(i)) in (0, 2) for i in range(result.tree.n_nodes))


@pytest.mark.slow
def test_max_depth_bounds_levels(small, method, recwarn):
    """At most one level; when its one split holds fewer parts than asked (the fuzzy k-way cut), a
    warning says so."""
    result = decompose(small.points, small.normals, n_parts=6, max_depth=1, method=method)
    assert result.max_depth <= 1
    short = [w for w in recwarn
             if issubclass(w.category, PointpartsWarning) and "found only" in str(w.message)]
    assert bool(short) == (result.n_parts < 6)


@pytest.mark.parametrize("option", [{"graph": "knn"}, {"priority": "paper"},
                                    {"medoid_power": 1.0, "average_refine": False}])
@pytest.mark.slow
def test_options_run_and_label_every_point(small, option):
    result = decompose(small.points, small.normals, method=FuzzyOptions(**option), boundary="argmax")
    assert result.labels.shape == (len(small.points),)
    assert result.labels.min() == 0


@pytest.mark.slow
def test_disconnected_pieces_are_separate_parts(method):
    a = datasets.ellipsoid(1500, random_state=1, transform=False)
    pts = np.vstack([a.points, a.points + [10.0, 0, 0]])
    nrm = np.vstack([a.normals, a.normals])
    result = decompose(pts, nrm, method=method)
    assert result.n_parts == 2
    assert np.array_equal(result.labels, np.repeat([0, 1], len(a.points)))


def test_unreachable_n_parts_warns():
    a = datasets.ellipsoid(60, random_state=1)
    with pytest.warns(PointpartsWarning, match="n_parts"):
        decompose(a.points, a.normals, n_parts=50, method="fuzzy")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"points": np.zeros((20, 2))}, r"points must have shape \(n, 3\)"),
    ({"points": np.zeros((5, 3))}, "at least 10 points"),
    ({"points": np.full((20, 3), np.nan)}, "non-finite"),
    ({"normals": np.zeros((20, 3))}, "zero-length"),
    ({"normals": np.ones((19, 3))}, "one row per point"),
    ({"n_parts": 0}, "n_parts must be at least 1"),
    ({"boundary": "snap"}, "boundary must be one of"),
    ({"method": "convex"}, "method must be one of 'convexity', 'fuzzy'"),
    ({"fallback": "magic"}, "fallback must be one of"),
    ({"smooth_normals": "no"}, "smooth_normals must be true or false"),
])
def test_invalid_input(kwargs, match):
    rng = np.random.default_rng(0)
    args = {"points": rng.random((20, 3)), "normals": None, **kwargs}
    with pytest.raises(InvalidInputError, match=match):
        decompose(args.pop("points"), args.pop("normals"), **args)


@pytest.mark.slow
def test_estimator(small, small_result, method):
    est = PartDecomposer(method=method)
    with pytest.raises(NotFittedError, match="not fitted"):
        _ = est.labels_
    assert est.get_params()["n_parts"] is None
    labels = est.fit_predict(small.points, small.normals)
    assert np.array_equal(labels, small_result.labels)
    assert est.hierarchy_ is est.result_.tree


@pytest.mark.parametrize("method", ["convexity", "fuzzy"])
@pytest.mark.parametrize("given", [True, False])
def test_one_call_checks_the_arrays_once(monkeypatch, method, given):
    """Only the front validates (and copies) the points and normals; the stages trust it."""
    import sys

    import pointparts._validation as validation

    original = validation.check_points
    names = []

    def counting(points, *, name="points", min_points=1):
        names.append(name)
        return original(points, name=name, min_points=min_points)

    for module in [m for key, m in sys.modules.items() if key.startswith("pointparts") and m is not None]:
        if getattr(module, "check_points", None) is original:
            monkeypatch.setattr(module, "check_points", counting)
    shape = datasets.dumbbell(1500, random_state=0)
    result = decompose(shape.points, shape.normals if given else None, method=method, n_jobs=1)
    assert result.n_parts >= 2
    assert names == (["points", "normals"] if given else ["points"])


@pytest.mark.parametrize("method, stage", [("convexity", "pointparts.convexity._pipeline.spectral_embedding"),
                                           ("fuzzy", "pointparts.fuzzy._pipeline.build_hierarchy")])
def test_methods_run_blas_on_one_thread(monkeypatch, method, stage):
    """Inside a method BLAS has one thread (its small products are slower on more); after it, as before."""
    import importlib

    import threadpoolctl

    def blas_threads():
        return [lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"]

    module_name, name = stage.rsplit(".", 1)
    module = importlib.import_module(module_name)
    original, seen = getattr(module, name), []

    def recording(*args, **kwargs):
        seen.append(blas_threads())
        return original(*args, **kwargs)

    monkeypatch.setattr(module, name, recording)
    shape = datasets.dumbbell(1500, random_state=0)
    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):  # as on a 2-core machine
        before = blas_threads()
        decompose(shape.points, shape.normals, method=method, n_jobs=1)
        assert blas_threads() == before == [2] * len(before)
    assert seen and all(threads == [1] * len(before) for threads in seen)
