"""The import paths of pointparts 0.1 keep working until 0.3, with a DeprecationWarning."""

from __future__ import annotations

import importlib
import sys

import pytest

MOVED = {
    "pointparts.neighborhood": ("pointparts.graph.neighborhood", "knn_graph"),
    "pointparts.distance": ("pointparts.graph.distance", "edge_distances"),
    "pointparts.geodesic": ("pointparts.graph.geodesic", "geodesic_distances"),
    "pointparts.boundary": ("pointparts.graph.boundary", "refine_boundaries"),
    "pointparts.simplify": ("pointparts.fuzzy.simplify", "simplify"),
    "pointparts.hierarchy": ("pointparts.fuzzy.hierarchy", "build_hierarchy"),
    "pointparts.inside": ("pointparts.convexity.inside", "occupancy_grid"),
    "pointparts.visibility": ("pointparts.convexity.visibility", "visibility_matrix"),
    "pointparts.benchmark": ("pointparts.evaluation.psb", "run_benchmark"),
    "pointparts.viewer": ("pointparts.viz.html", "write_html"),
    "pointparts.render": ("pointparts.viz.png", "save_png"),
}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_path_warns_and_gives_the_same_object(old, monkeypatch):
    new, name = MOVED[old]
    monkeypatch.delitem(sys.modules, old, raising=False)
    with pytest.warns(DeprecationWarning, match=f"{old} is now"):
        module = importlib.import_module(old)
    assert getattr(module, name) is getattr(importlib.import_module(new), name)


def test_old_decompose_module_leaves_the_function_callable(monkeypatch):
    import pointparts

    monkeypatch.setattr(pointparts, "decompose", pointparts.decompose)  # restored after the test
    monkeypatch.delitem(sys.modules, "pointparts.decompose", raising=False)
    with pytest.warns(DeprecationWarning):
        from pointparts.decompose import MIN_POINTS, decompose
    assert MIN_POINTS == 10 and decompose is pointparts._decompose.decompose
    assert callable(pointparts.decompose)
