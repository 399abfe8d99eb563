"""Agreement between runs that differ only in seed or in density (Rand Index error between labellings).

    PYTHONPATH=src python benchmarks/bench_stability.py [PSB_FOLDER] [--closed] [--ids ...]

For every model: one scan (or, with ``--closed``, one area sample) of 20K points at seed 0,
decomposed with ``random_state`` 0 and 1 (seed-to-seed); and the same viewpoint (sample seed)
at 10K and 50K points, the 50K labels carried to the 10K points by their nearest 50K point
(density). Prints per model and the means.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from pointparts import decompose
from pointparts.evaluation import rand_index_error
from pointparts.evaluation.psb import find_models, read_off
from pointparts.evaluation.scan import random_viewpoint, scan_mesh
from pointparts.sampling import sample_surface


def _cloud(vertices, faces, n: int, closed: bool):
    if closed:
        s = sample_surface(vertices, faces, n, random_state=0)
        return s.points, s.normals, None
    rng = np.random.default_rng(0)
    viewpoint = random_viewpoint(vertices, rng)
    s = scan_mesh(vertices, faces, n, viewpoint=viewpoint, random_state=rng)
    return s.points, s.normals, viewpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, nargs="?", default=Path("../shared/data/psb-dev"))
    parser.add_argument("--closed", action="store_true", help="closed area samples instead of scans")
    parser.add_argument("--ids", nargs="+", default=None)
    args = parser.parse_args()
    seeds, densities = [], []
    for model in find_models(args.data, ids=args.ids):
        vertices, faces = read_off(model.mesh)
        p, n, vp = _cloud(vertices, faces, 20000, args.closed)
        a = decompose(p, n, vp, random_state=0, n_jobs=1).labels
        b = decompose(p, n, vp, random_state=1, n_jobs=1).labels
        seeds.append(rand_index_error(a, b))
        p10, n10, vp10 = _cloud(vertices, faces, 10000, args.closed)
        p50, n50, vp50 = _cloud(vertices, faces, 50000, args.closed)
        small = decompose(p10, n10, vp10, n_jobs=1).labels
        large = decompose(p50, n50, vp50, n_jobs=1).labels
        densities.append(rand_index_error(small, large[cKDTree(p50).query(p10)[1]]))
        print(f"model {model.id}: seed 0 vs 1 {seeds[-1]:.3f}, 10K vs 50K {densities[-1]:.3f}", flush=True)
    print(f"mean over {len(seeds)} models: seed-to-seed {np.mean(seeds):.3f}, "
          f"10K vs 50K {np.mean(densities):.3f}")


if __name__ == "__main__":
    main()
