"""Given normals that cannot be trusted: detected, re-oriented or ignored (decompose's normals_policy)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from pointparts import InvalidInputError, NotClosedError, datasets, decompose
from pointparts.evaluation import rand_index_error


@pytest.fixture(scope="module")
def animal():
    shape = datasets.quadruped(6000, random_state=4)
    return shape, decompose(shape.points, shape.normals)


def _spoilt(shape, how):
    if how == "random":
        return shape.normals * np.random.default_rng(0).choice([-1.0, 1.0], size=(len(shape.points), 1))
    viewpoint = shape.points.mean(0) + np.array([5.0, 1.0, 2.0])  # PCL style: all facing one sensor
    sign = np.sign(np.einsum("ij,ij->i", shape.normals, viewpoint - shape.points))
    return shape.normals * sign[:, None]


@pytest.mark.parametrize("how", ["random", "view"])
def test_spoilt_signs_are_reoriented_and_decompose_like_oriented_ones(animal, how):
    shape, oriented = animal
    assert oriented.params["normals_used"] == "use"
    result = decompose(shape.points, _spoilt(shape, how))
    assert result.params["normals_used"] == "orient" and result.params["method"] == "convexity"
    assert result.params["fell_back_from"] is None
    assert rand_index_error(oriented.labels, result.labels) < 0.03
    truth = shape.labels
    assert rand_index_error(truth, result.labels) < rand_index_error(truth, oriented.labels) + 0.02


@pytest.mark.parametrize("how", ["random", "view"])
def test_a_large_cloud_is_reoriented_from_a_subset(monkeypatch, animal, how):
    """Above _ORIENT_POINTS the spanning tree grows on a subset; every point keeps its normal, re-signed."""
    import pointparts._decompose as front
    import pointparts.normals as normals_module

    original, centres = normals_module._local_pca, []

    def counting(points, n_neighbors, at=None, neighbours=None):
        centres.append(len(points) if at is None else len(at))
        return original(points, n_neighbors, at, neighbours)

    monkeypatch.setattr(normals_module, "_local_pca", counting)
    monkeypatch.setattr(front, "_ORIENT_POINTS", 1500)
    shape, _ = animal
    spoilt = _spoilt(shape, how)
    out = front._reoriented(shape.points, spoilt)
    assert centres == [1500]
    assert np.array_equal(np.abs(out), np.abs(spoilt))  # signs alone change
    assert np.mean(np.einsum("ij,ij->i", out, shape.normals) > 0) > 0.995


@pytest.mark.slow
def test_policies_use_and_ignore(animal):
    shape, _ = animal
    spoilt = _spoilt(shape, "random")
    used = decompose(shape.points, spoilt, normals_policy="use")  # taken as they are
    assert used.params["normals_used"] == "use"
    np.testing.assert_allclose(used.normals, spoilt / np.linalg.norm(spoilt, axis=1, keepdims=True))
    ignored = decompose(shape.points, spoilt, normals_policy="ignore")
    assert ignored.params["normals_used"] == "estimated"
    assert np.array_equal(ignored.labels, decompose(shape.points).labels)
    with pytest.raises(InvalidInputError, match="normals_policy"):
        decompose(shape.points, spoilt, normals_policy="trust")


@pytest.mark.parametrize("how", ["oriented", "random", "view"])
def test_a_large_cloud_is_judged_on_a_subset(monkeypatch, how):
    """120,000 points: the sign test reads 5,000 of them, with their neighbours among 40,000,
    and tells oriented normals from random signs and from signs that face a sensor."""
    import pointparts._decompose as front

    shape = datasets.quadruped(120_000, random_state=1)
    normals = shape.normals if how == "oriented" else _spoilt(shape, how)
    read = []
    monkeypatch.setattr(front, "cKDTree", lambda pts: read.append(len(pts)) or cKDTree(pts))
    share = front._sign_flips(shape.points, normals)
    assert read == [40_000]
    if how == "oriented":
        assert share < 0.1 * front._MAX_SIGN_FLIPS
    else:
        assert share == pytest.approx(0.5, abs=0.01) if how == "random" else share > 2 * front._MAX_SIGN_FLIPS


@pytest.mark.slow
def test_signs_facing_a_sensor_are_found_in_a_million_points():
    """The share of disagreeing neighbours falls with the density (the silhouette's band thins:
    0.049, 0.027, 0.016 and 0.009 at 6K, 20K, 60K and 200K points; 0.004, under the threshold,
    on every one of a million). Read among 50,000 of them, a million points are re-oriented."""
    import pointparts._decompose as front

    shape = datasets.quadruped(1_000_000, random_state=0)
    assert front._sign_flips(shape.points, _spoilt(shape, "view")) > 2 * front._MAX_SIGN_FLIPS
    assert front._sign_flips(shape.points, shape.normals) < 0.1 * front._MAX_SIGN_FLIPS


def test_signs_facing_a_sensor_across_creases_are_reoriented_when_they_enclose_nothing():
    """An L of boxes with its exact normals turned to face a sensor: every flip lies across a
    90° edge, where the local test sees a crease, so the signs look consistent; the grid they
    give is not closed, and the decomposition is redone with re-oriented signs instead of
    falling back: the labels of the oriented cloud."""
    shape = datasets.l_shape(6000, random_state=0)
    viewpoint = shape.points.mean(0) + 10 * np.array([1.0, 0.7, 0.4])
    facing = shape.normals * np.where(np.einsum("ij,ij->i", shape.normals, viewpoint - shape.points) < 0,
                                      -1.0, 1.0)[:, None]
    assert (np.einsum("ij,ij->i", facing, shape.normals) < 0).mean() > 0.3
    oriented = decompose(shape.points, shape.normals)
    result = decompose(shape.points, facing)
    assert result.params["normals_used"] == "orient" and result.params["fell_back_from"] is None
    assert np.array_equal(result.labels, oriented.labels) and result.n_parts == 2
    with pytest.raises(NotClosedError):  # used as given, the signs enclose no volume
        decompose(shape.points, facing, normals_policy="use", fallback=None)
