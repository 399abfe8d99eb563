"""Tests of pointparts.fuzzy._pipeline: the fuzzy method's options reach its stages."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import FuzzyOptions, datasets, decompose
from pointparts.evaluation import rand_index_error


@pytest.mark.parametrize("axis", [0, 2])
def test_colour_term_finds_parts_that_differ_only_in_colour(axis):
    """A smooth ellipsoid with a painted cap: only the colour term can find the cap."""
    shape = datasets.ellipsoid(1500, random_state=0, transform=False)
    cap = shape.points[:, axis] > np.quantile(shape.points[:, axis], 0.75)
    colors = np.where(cap[:, None], [230, 40, 40], [40, 40, 230])
    options = FuzzyOptions(base_size=800)
    blind = decompose(shape.points, shape.normals, colors=colors, method=options, n_parts=2, n_jobs=1)
    seeing = decompose(shape.points, shape.normals, colors=colors, n_parts=2, n_jobs=1,
                       method=options.replace(color_weight=0.5))
    assert rand_index_error(seeing.labels, cap.astype(int)) < 0.05
    assert rand_index_error(blind.labels, cap.astype(int)) > 0.3


def test_without_colours_the_colour_weight_is_not_read(dumbbell):
    small = dict(n_parts=3, n_jobs=1)
    plain = decompose(dumbbell.points, dumbbell.normals, method=FuzzyOptions(base_size=600), **small)
    weighted = decompose(dumbbell.points, dumbbell.normals,
                         method=FuzzyOptions(base_size=600, color_weight=1.0), **small)
    assert np.array_equal(plain.labels, weighted.labels)
