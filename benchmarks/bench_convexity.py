"""Seconds per 20K-point model of the convexity method, stage by stage.

Run: ``python benchmarks/bench_convexity.py [--points 20000] [--repeat 3] [DATA]``. Without
DATA it times synthetic shapes of :mod:`pointparts.datasets`; with a PSB folder (for example
``/work/shared/data/psb-dev``) it times the first five models sampled with face normals.

The machine may be shared, so the same process also times the fixed baseline of
``bench_stages.py`` (all-pairs Dijkstra on a 3000-node grid) and gives every total as a
multiple of it; the issue's budget is 3 s per 20K-point model on a 2-core machine.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import time
from pathlib import Path

import numpy as np
from bench_stages import baseline_seconds  # the same folder: run as a script

from pointparts import datasets
from pointparts.convexity import convexity_decomposition
from pointparts.convexity import farthest_point_samples, occupancy_grid, visibility_matrix


def _clouds(data: Path | None, n_points: int):
    if data is None:
        for name in ("dumbbell", "quadruped", "table", "cross"):
            shape = datasets.make_shape(name, n_points=n_points, random_state=0)
            yield name, shape.points, shape.normals
        return
    from pointparts.evaluation.psb import find_models, read_off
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
    base = baseline_seconds()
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
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "  # noqa: T201
          f"numpy {np.__version__}; baseline {base:.3f} s")
    print(f"{'model':<16} {'grid s':>7} {'vis(1000) s':>12} {'total s':>8} {'x baseline':>11} {'parts':>6}")  # noqa: T201
    for name, g, v, t, parts in rows:
        print(f"{name:<16} {g:7.2f} {v:12.2f} {t:8.2f} {t / base:11.2f} {parts!s:>6}")  # noqa: T201
    mean = float(np.mean([r[3] for r in rows]))
    print(f"mean per {args.points}-point model: {mean:.2f} s = {mean / base:.2f} x baseline "  # noqa: T201
          f"(budget 3 s on 2 cores)")


if __name__ == "__main__":
    main()
