"""Checks every registered method must pass: options, determinism, order invariance, labels, fallback.

In the spirit of scikit-learn's estimator checks: the values a check uses come from the
declarations of the options (:func:`pointparts._options.option`), so a new method or option is
checked without a line added here.
"""

from __future__ import annotations

import dataclasses
import inspect
import pickle
import re
from pathlib import Path

import numpy as np
import pytest

from pointparts import METHODS, InvalidInputError, NotClosedError, PartDecomposer, datasets, decompose
from pointparts._options import Boolean, OneOf
from pointparts.evaluation import rand_index_error

README = Path(__file__).resolve().parents[1] / "README.md"


def _invalid_values(check):
    """Values the constraint must refuse."""
    if isinstance(check, OneOf):
        return ["no-such-choice", 1]
    if isinstance(check, Boolean):
        return ["yes", 1, None]
    out = ["1", float("nan")] + ([] if check.allow_none else [None])
    if check.kind is int:
        out.append(1.5)
    if check.low is not None:
        out.append(check.low - 1)
    if check.high is not None:
        out.append(check.high + 1)
    return out


@pytest.fixture(scope="module")
def shape():
    return datasets.dumbbell(1200, random_state=3)


@pytest.fixture(scope="module", params=sorted(METHODS))
def method(request):
    return request.param


@pytest.fixture(scope="module")
def result(shape, method):
    return decompose(shape.points, shape.normals, method=method, n_jobs=1)


def test_invalid_option_values_are_refused_naming_method_and_option(method):
    options = METHODS[method].options
    for d, f in zip(options.describe(), dataclasses.fields(options), strict=True):
        for value in _invalid_values(f.metadata["check"]):
            with pytest.raises(InvalidInputError, match=re.escape(f"{method}.{d['name']} must be")):
                options(**{d["name"]: value})


def test_options_parse_from_text_and_survive_pickling(method):
    options = METHODS[method].options
    parsed = options(**{d["name"]: options.parse(d["name"], str(d["default"])) for d in options.describe()})
    assert parsed == options()
    assert pickle.loads(pickle.dumps(parsed)) == parsed
    with pytest.raises(InvalidInputError, match=f"{method} has no option 'nope'"):
        options.parse("nope", "1")


def test_same_seed_same_labels(shape, method, result):
    again = decompose(shape.points, shape.normals, method=method, n_jobs=1)
    assert np.array_equal(again.labels, result.labels)
    assert result.params["method"] == method and result.options == METHODS[method].options()


def test_point_order_does_not_change_the_parts(shape, method, result):
    perm = np.random.default_rng(7).permutation(len(shape.points))
    shuffled = decompose(shape.points[perm], shape.normals[perm], method=method, n_jobs=1)
    assert rand_index_error(shuffled.labels, result.labels[perm]) < 0.01


def test_label_contract(shape, result):
    labels = result.labels
    assert labels.shape == (len(shape.points),) and labels.dtype == np.int64
    first = np.unique(labels, return_index=True)[1]
    assert np.array_equal(np.argsort(first), np.arange(len(first)))  # numbered by first appearance
    assert set(np.unique(labels)) == set(range(result.n_parts))
    for d in range(1, result.max_depth + 1):  # every level refines the one above
        coarse, fine = result.labels_at_depth(d - 1), result.labels_at_depth(d)
        table = np.zeros((coarse.max() + 1, fine.max() + 1), int)
        np.add.at(table, (coarse, fine), 1)
        assert ((table > 0).sum(axis=0) == 1).all()


def test_fallback_policy(flat_plane, method):
    """A method that does not apply raises NotClosedError with fallback=None; the default falls back."""
    try:
        alone = decompose(flat_plane.points, flat_plane.normals, method=method, fallback=None, n_jobs=1)
    except NotClosedError:
        with pytest.warns(match="using method='fuzzy'"):
            fell = decompose(flat_plane.points, flat_plane.normals, method=method, n_jobs=1)
        assert fell.params["fell_back_from"] == method and fell.params["method"] == "fuzzy"
    else:
        assert alone.params["method"] == method and alone.params["fell_back_from"] is None


def test_estimator_nested_params_and_clone(method):
    sklearn_base = pytest.importorskip("sklearn.base", reason="scikit-learn is a test extra")
    est = PartDecomposer(n_parts=3, method=method)
    params = est.get_params()
    for name, value in METHODS[method].options().get_params().items():
        assert params[f"method__{name}"] == value
    first = METHODS[method].options.describe()[0]
    changed = first["default"] * 2 if isinstance(first["default"], int) else first["default"]
    est.set_params(**{f"method__{first['name']}": changed})
    assert est.get_params()[f"method__{first['name']}"] == changed
    twin = sklearn_base.clone(est)
    assert twin.get_params() == est.get_params() and twin is not est
    with pytest.raises(InvalidInputError, match="no parameter 'nope'"):
        est.set_params(nope=1)


def test_estimator_and_decompose_take_the_same_parameters():
    front = set(inspect.signature(decompose).parameters) - {"points", "normals", "viewpoint", "colors",
                                                          "deprecated"}
    estimator = set(inspect.signature(PartDecomposer).parameters) - {"deprecated"}
    assert front == estimator


def test_readme_documents_every_parameter():
    """The README's tables are the generated ones, and list exactly the signature's parameters."""
    text = README.read_text(encoding="utf-8")
    for name, method in METHODS.items():
        assert method.options.markdown_table() in text, f"README's table of {name} options is stale"
    section = text.split("### Parameters of `decompose`", 1)[1].split("| parameter |", 1)[1]
    table = section.split("\n\n", 1)[0]
    documented = set(re.findall(r"^\| `(\w+)`", table, flags=re.M))
    assert documented == set(inspect.signature(decompose).parameters) - {"points", "deprecated"}


def test_docstring_of_decompose_documents_every_parameter():
    doc = inspect.getdoc(decompose).split("Parameters\n----------", 1)[1].split("Returns\n-------", 1)[0]
    documented = set(re.findall(r"^(\w+) :", doc, flags=re.M))
    documented |= set(re.findall(r"^\*\*(\w+)$", doc, flags=re.M))
    assert documented == set(inspect.signature(decompose).parameters)
