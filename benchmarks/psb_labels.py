"""Store or compare the labels of every psb-dev model: the quality gate of a speed change.

Usage::

    python benchmarks/psb_labels.py DATA --save before.npz [--method convexity|fuzzy]
    python benchmarks/psb_labels.py DATA --compare before.npz [--method ...]

Every model is sampled with ``sample_surface(v, f, 20000, random_state=0)`` (face normals
given) and decomposed with the method's defaults; ``--save`` stores ``decompose(...).labels``
per model, ``--compare`` reports the models whose labels differ from the stored ones (and the
fraction of points that changed). The per-model seconds and a baseline timed in the same
process (see ``bench_stages.baseline_seconds``) are printed as a ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
from bench_stages import baseline_seconds  # the same folder: run as a script

from pointparts import decompose
from pointparts.evaluation.psb import find_models, read_off
from pointparts.sampling import sample_surface


def _adjusted_changes(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of points whose label differs, after matching labels by overlap (permutation-free)."""
    k = int(max(a.max(), b.max())) + 1
    overlap = np.zeros((k, k), dtype=np.int64)
    np.add.at(overlap, (a, b), 1)
    return 1.0 - float(overlap.max(axis=1).sum()) / len(a)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data")
    parser.add_argument("--method", default="convexity", choices=("convexity", "fuzzy"))
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--limit", type=int, default=None, help="only the first N models")
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save")
    group.add_argument("--compare")
    args = parser.parse_args(argv)
    models = find_models(args.data)[: args.limit]
    stored = dict(np.load(args.compare)) if args.compare else {}
    base = baseline_seconds()
    labels, seconds, differ = {}, [], []
    for model in models:
        v, f = read_off(model.mesh)
        s = sample_surface(v, f, args.points, random_state=0)
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            labels[model.id] = decompose(s.points, s.normals, method=args.method, n_jobs=1).labels
        seconds.append(time.perf_counter() - start)
        if args.compare:
            old, new = stored[model.id], labels[model.id]
            if not np.array_equal(old, new):
                differ.append(model.id)
                print(f"model {model.id}: labels differ, {100 * _adjusted_changes(old, new):.2f}% "
                      f"of points changed, parts {old.max() + 1} -> {new.max() + 1}")
    mean = float(np.mean(seconds))
    print(f"{args.method}: {len(models)} models, {mean:.3f} s per model = {mean / base:.2f} x baseline "
          f"({base:.3f} s)")
    if args.save:
        np.savez_compressed(args.save, **labels)
        print(f"saved {args.save}")
    else:
        print(f"{len(models) - len(differ)} of {len(models)} models have identical labels")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
