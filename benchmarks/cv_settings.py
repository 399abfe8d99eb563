"""Choose a setting by leave-one-category-out cross-validation on psb-dev, over several samplings.

    PYTHONPATH=src python benchmarks/cv_settings.py PSB_FOLDER WORK_DIR \
        --setting "default:" --setting "free01:--set convexity.crease_free=0.01" \
        [--setting "before@OLD/src:"] [--seeds 0 1 2] [--points 20000] [--extra-points 10000 50000]
        [--parts auto bymodel] [--workers 2]

Every setting (a name, optionally ``@`` the ``src`` folder of another version of the code, and
the ``pointparts benchmark`` arguments it adds) is run once per seed
(the seed draws the sample of every mesh and seeds the method) and part-count mode, into
``WORK_DIR/<setting>/s<seed>-<parts>-<points>/`` (a run already there is reused, so an
interrupted study resumes); ``--extra-points`` adds runs at other densities, at the first seed.
The per-model Rand Index errors of all runs are pooled, a model, seed and density counting as
one case, and :func:`pointparts.evaluation.cv.category_cv` chooses the
setting per held-out category. Prints, for every mode, each setting's full-set mean (the mean
of category means) per run (seed and density) and pooled, then the fold mean and which
setting each fold chose.
A setting counts as better when the fold mean says so, not the full-set mean alone.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pointparts.evaluation.cv import category_cv, read_scores


def run(data: Path, folder: Path, args: list[str], src: str | None, seed: int, parts: str, points: int,
        workers: int) -> Path:
    report = folder / "models.csv"
    if report.exists():
        return report
    command = [sys.executable, "-m", "pointparts", "-q", "benchmark", str(data), "--points", str(points),
               "--parts", parts, "--seed", str(seed), "--workers", str(workers), "--report", str(folder),
               "--overwrite", *args]
    start = time.perf_counter()
    env = dict(os.environ, **({"PYTHONPATH": src} if src else {}))
    subprocess.run(command, check=True, env=env)
    print(f"  ran {folder} in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return report


def category_mean(scores: dict[str, tuple[str, float]]) -> float:
    by: dict[str, list[float]] = {}
    for category, value in scores.values():
        by.setdefault(category, []).append(value)
    return float(np.mean([np.mean(v) for v in by.values()]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path)
    parser.add_argument("work", type=Path)
    parser.add_argument("--setting", action="append", required=True, metavar="NAME:ARGS")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--extra-points", type=int, nargs="*", default=[],
                        help="other densities, run at the first seed")
    parser.add_argument("--parts", nargs="+", default=["auto", "bymodel"])
    parser.add_argument("--workers", type=int, default=2)
    opts = parser.parse_args()
    settings = {}
    for text in opts.setting:
        label, _, args = text.partition(":")
        name, _, src = label.partition("@")
        settings[name] = (shlex.split(args), src or None)
    cases = [(seed, opts.points) for seed in opts.seeds] + [(opts.seeds[0], n) for n in opts.extra_points]
    print(f"psb-dev cross-validation: {opts.points} points, seeds {opts.seeds}; at seed {opts.seeds[0]} also "
          f"{opts.extra_points or 'no other'} points; {os.uname().machine}, {os.cpu_count()} cores")
    for parts in opts.parts:
        pooled: dict[str, dict[str, tuple[str, float]]] = {}
        per_case: dict[str, list[float]] = {}
        for name, (args, src) in settings.items():
            pooled[name] = {}
            per_case[name] = []
            for seed, points in cases:
                folder = opts.work / name / f"s{seed}-{parts}-{points}"
                report = run(opts.data, folder, args, src, seed, parts, points, opts.workers)
                scores = read_scores(report)
                per_case[name].append(category_mean(scores))
                pooled[name].update({f"{model}/s{seed}/{points}": value for model, value in scores.items()})
        cv = category_cv(pooled)
        print(f"\n--parts {parts}")
        print(f"{'setting':<24} " + " ".join(f"{f's{s}/{n // 1000}K':>8}" for s, n in cases) + "  pooled")
        for name in settings:
            print(f"{name:<24} " + " ".join(f"{v:8.4f}" for v in per_case[name]) + f"  {cv.full[name]:.4f}")
        print(f"fold mean {cv.fold_mean:.4f} (best on the full set: {cv.best})")
        chosen: dict[str, list[str]] = {}
        for category, name in cv.choices.items():
            chosen.setdefault(name, []).append(category)
        for name, categories in chosen.items():
            print(f"  chosen {name} for {len(categories)} folds: {', '.join(sorted(categories))}")


if __name__ == "__main__":
    main()
