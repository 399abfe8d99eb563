"""Seconds per 20K-point model of the convexity method, stage by stage.

Run: ``python benchmarks/bench_convexity.py [--points 20000] [--repeat 3] [DATA]``. Without
DATA it times synthetic shapes of :mod:`pointparts.datasets`; with a PSB folder (for example
``/work/shared/data/psb-dev``) it times the first five models sampled with face normals.
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from pointparts import datasets
from pointparts.convexity import convexity_decomposition
from pointparts.inside import occupancy_grid
from pointparts.visibility import farthest_point_samples, visibility_matrix


def _clouds(data: Path | None, n_points: int):
    if data is None:
        for name in ("dumbbell", "quadruped", "table", "cross"):
            shape = datasets.make_shape(name, n_points=n_points, random_state=0)
            yield name, shape.points, shape.normals
        return
    from pointparts.benchmark import find_models, read_off
    from pointparts.sampling import sample_surface

    for model in find_models(data)[:5]:
        vertices, faces = read_off(model.mesh)
        sample = sample_surface(vertices, faces, n_points, random_state=0)
        yield f"psb {model.id}", sample.points, sample.normals


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, nargs="?", default=None)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    rows = []
    for name, points, normals in _clouds(args.data, args.points):
        local = (points - points.mean(0)) / np.linalg.norm(points - points.mean(0), axis=1).max()
        t_total, t_grid, t_vis = [], [], []
        for _ in range(args.repeat):
            start = time.perf_counter()
            grid = occupancy_grid(local, normals)
            t_grid.append(time.perf_counter() - start)
            samples = local[farthest_point_samples(local, 1000)]
            start = time.perf_counter()
            visibility_matrix(grid, samples)
            t_vis.append(time.perf_counter() - start)
            start = time.perf_counter()
            result = convexity_decomposition(points, normals)
            t_total.append(time.perf_counter() - start)
        parts = "open" if result is None else result.n_parts
        rows.append((name, min(t_grid), min(t_vis), min(t_total), parts))
    print(f"{'model':<16} {'grid s':>7} {'vis(1000) s':>12} {'total s':>8} {'parts':>6}")  # noqa: T201
    for name, g, v, t, parts in rows:
        print(f"{name:<16} {g:7.2f} {v:12.2f} {t:8.2f} {parts!s:>6}")  # noqa: T201
    print(f"mean seconds per {args.points}-point model: {np.mean([r[3] for r in rows]):.2f}")  # noqa: T201


if __name__ == "__main__":
    main()
