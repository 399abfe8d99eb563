"""Tests of pointparts.evaluation.scan: the rays of the scan benchmark's camera."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from pointparts.evaluation.scan import _RAY_BATCH, _camera_rays, _cast


def test_rays_are_cast_in_bounded_batches_with_the_same_hits():
    """The pure back-end holds every candidate triangle of a call: calls of at most _RAY_BATCH rays."""
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("rtree", reason="trimesh's pure ray back-end needs rtree (the scan extra)")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    origin = np.array([0.0, 0.0, 5.0])
    directions = _camera_rays(np.zeros(3), 1.0, origin, 60, np.random.default_rng(0))  # 3600 rays
    sizes = []

    def counting(origins, chunk, multiple_hits):
        sizes.append(len(chunk))
        return sphere.ray.intersects_location(origins, chunk, multiple_hits=multiple_hits)

    locations, ray, face = _cast(SimpleNamespace(ray=SimpleNamespace(intersects_location=counting)), origin,
                                 directions)
    assert sizes == [_RAY_BATCH] * (len(directions) // _RAY_BATCH) + [len(directions) % _RAY_BATCH]
    whole = sphere.ray.intersects_location(np.broadcast_to(origin, directions.shape), directions,
                                           multiple_hits=False)
    ours, theirs = np.argsort(ray), np.argsort(whole[1])
    assert np.array_equal(ray[ours], whole[1][theirs]) and np.array_equal(face[ours], whole[2][theirs])
    assert np.allclose(locations[ours], whole[0][theirs])
    assert 0.1 * len(directions) < len(ray) < len(directions)  # the sphere fills part of the image
    assert np.allclose(np.linalg.norm(locations, axis=1), 1.0, atol=0.02)
