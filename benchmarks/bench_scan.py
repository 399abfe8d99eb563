"""Time the convexity method on single-view scans against the fuzzy method (the old fallback) on them.

    PYTHONPATH=src python benchmarks/bench_scan.py [PSB_FOLDER] [--ids 1 21 101]

Each model is scanned once (20K points, seed 0, the scan benchmark's camera); both methods
decompose the same cloud with its viewpoint and normals; the best of two runs is printed in
seconds and as a ratio to the fuzzy method measured in the same run, with the in-process
baseline of ``bench_stages.py``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from bench_stages import baseline_seconds  # the same folder: run as a script

from pointparts import decompose
from pointparts.evaluation.psb import find_models, read_off
from pointparts.evaluation.scan import random_viewpoint, scan_mesh


def _best(scan, method: str, repeat: int = 2) -> float:
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        decompose(scan.points, scan.normals, scan.viewpoint, method=method, n_jobs=1)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, nargs="?", default=Path("../shared/data/psb-dev"))
    parser.add_argument("--ids", nargs="+", default=["1", "21", "101"])
    args = parser.parse_args()
    print(f"baseline (all-pairs Dijkstra, 3000 nodes): {baseline_seconds():.3f} s")
    for model in find_models(args.data, ids=args.ids):
        vertices, faces = read_off(model.mesh)
        rng = np.random.default_rng(0)
        viewpoint = random_viewpoint(vertices, rng)
        scan = scan_mesh(vertices, faces, 20000, viewpoint=viewpoint, random_state=rng)
        convexity, fuzzy = _best(scan, "convexity"), _best(scan, "fuzzy")
        print(f"model {model.id}: convexity {convexity:.2f} s, fuzzy {fuzzy:.2f} s, "
              f"ratio {convexity / fuzzy:.2f}")


if __name__ == "__main__":
    main()
