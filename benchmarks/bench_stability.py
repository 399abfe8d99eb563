"""Agreement between runs that differ only in seed or in density (Rand Index error between labellings).

    PYTHONPATH=src python benchmarks/bench_stability.py [PSB_FOLDER] [--closed] [--ids ...]

For every model: one scan (or, with ``--closed``, one area sample) of 20K points at seed 0,
decomposed with ``random_state`` 0 and 1 (seed-to-seed); and the same viewpoint (sample seed)
at 10K and 50K points, the 50K labels carried to the 10K points by their nearest 50K point
(density), and, from the same runs, which density differs: 10K against the seed-0 20K run,
and that run against 50K, each carried to the sparser points. ``--resample`` adds a second
20K-point sample of the same surface (sampling seed 1, the same viewpoint), its labels carried
to the first sample's points in the same way: how much of the density figure a new sample at
the same density already gives. The 10K-against-50K figure is also given on the 10K points away
from the boundaries of both labellings (every one of a point's 16 nearest 10K points has its two
labels): what whole parts, rather than moved boundaries, make of it. Prints per model
and the means.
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


def _cloud(vertices, faces, n: int, closed: bool, sample_seed: int = 0):
    if closed:
        s = sample_surface(vertices, faces, n, random_state=sample_seed)
        return s.points, s.normals, None
    rng = np.random.default_rng(0)
    viewpoint = random_viewpoint(vertices, rng)
    rays = rng if sample_seed == 0 else np.random.default_rng(sample_seed)  # seed 0: the benchmark's scan
    s = scan_mesh(vertices, faces, n, viewpoint=viewpoint, random_state=rays)
    return s.points, s.normals, viewpoint


def _carried(points, labels, to_points):
    """Labels of ``points`` carried to ``to_points`` by their nearest point."""
    return labels[cKDTree(points).query(to_points)[1]]


def _away_from_boundaries(points: np.ndarray, a: np.ndarray, b: np.ndarray, k: int = 16) -> np.ndarray:
    """Points (n, 3) whose k nearest points (themselves included) all have their labels in both ``a``
    and ``b`` (each (n,)): (n,) bool."""
    near = cKDTree(points).query(points, k=min(k, len(points)))[1]
    return (a[near] == a[:, None]).all(axis=1) & (b[near] == b[:, None]).all(axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path, nargs="?", default=Path("../shared/data/psb-dev"))
    parser.add_argument("--closed", action="store_true", help="closed area samples instead of scans")
    parser.add_argument("--ids", nargs="+", default=None)
    parser.add_argument("--resample", action="store_true", help="also compare two samples of 20K points")
    args = parser.parse_args()
    seeds, densities, low, high, resampled, inner, inner_share = [], [], [], [], [], [], []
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
        large10 = _carried(p50, large, p10)
        densities.append(rand_index_error(small, large10))
        away = _away_from_boundaries(p10, small, large10)
        inner.append(rand_index_error(small[away], large10[away]) if away.sum() > 1 else np.nan)
        inner_share.append(float(away.mean()))
        low.append(rand_index_error(small, _carried(p, a, p10)))
        high.append(rand_index_error(a, _carried(p50, large, p)))
        line = (f"model {model.id}: seed 0 vs 1 {seeds[-1]:.3f}, 10K vs 50K {densities[-1]:.3f} "
                f"(10K vs 20K {low[-1]:.3f}, 20K vs 50K {high[-1]:.3f}; away from boundaries "
                f"{inner[-1]:.3f} on {inner_share[-1]:.0%} of the points)")
        if args.resample:
            q, m, vq = _cloud(vertices, faces, 20000, args.closed, sample_seed=1)
            other = decompose(q, m, vq, n_jobs=1).labels
            resampled.append(rand_index_error(a, _carried(q, other, p)))
            line += f", resampled {resampled[-1]:.3f}"
        print(line, flush=True)
    summary = (f"mean over {len(seeds)} models: seed-to-seed {np.mean(seeds):.3f}, "
               f"10K vs 50K {np.mean(densities):.3f} (10K vs 20K {np.mean(low):.3f}, "
               f"20K vs 50K {np.mean(high):.3f}; away from boundaries {np.nanmean(inner):.3f} on "
               f"{np.mean(inner_share):.0%} of the points)")
    if args.resample:
        summary += f", resampled 20K {np.mean(resampled):.3f}"
    print(summary)


if __name__ == "__main__":
    main()
