"""Shared fixtures of the stage tests: a seeded generator and small synthetic shapes.

Every random draw goes through an explicit ``np.random.default_rng(seed)``; nothing is
seeded globally. The shapes come from :mod:`pointparts.datasets` (exact outward normals,
ground-truth parts); they are cheap, so they are built once per session and must not be
modified by the tests (the arrays are made read-only to enforce this).
"""

from __future__ import annotations

import numpy as np
import pytest

from pointparts import datasets


def _frozen(shape: datasets.SyntheticShape) -> datasets.SyntheticShape:
    for array in (shape.points, shape.normals, shape.labels):
        array.flags.writeable = False
    return shape


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh generator with a fixed seed for every test."""
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def dumbbell() -> datasets.SyntheticShape:
    """Two spheres joined by a bar (3 parts), 4000 points, randomly moved and scaled."""
    return _frozen(datasets.dumbbell(4000, random_state=0))


@pytest.fixture(scope="session")
def l_shape() -> datasets.SyntheticShape:
    """An L of two boxes (2 parts), 4000 points, randomly moved and scaled."""
    return _frozen(datasets.l_shape(4000, random_state=0))


@pytest.fixture(scope="session")
def flat_plane() -> datasets.SyntheticShape:
    """The 2 x 2 square z = 0 with normal +z, 2000 points, not moved."""
    return _frozen(datasets.plane(2000, random_state=0, transform=False))


@pytest.fixture(scope="session")
def noisy_dumbbell(dumbbell: datasets.SyntheticShape) -> datasets.SyntheticShape:
    """The dumbbell with Gaussian noise of 0.1 mean point spacing."""
    return _frozen(datasets.noisy(dumbbell, 0.1, random_state=1))


@pytest.fixture(scope="session")
def sphere() -> tuple[np.ndarray, np.ndarray]:
    """1500 points spread evenly on the unit sphere (Fibonacci lattice) and their outward normals."""
    n = 1500
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5**0.5) * k
    r = np.sqrt(1.0 - z**2)
    points = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    points.flags.writeable = False
    return points, points
