"""Given normals that cannot be trusted: detected, re-oriented or ignored (decompose's normals_policy)."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import InvalidInputError, datasets, decompose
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
