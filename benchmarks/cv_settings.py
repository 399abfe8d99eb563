"""Choose a setting by leave-one-category-out cross-validation on psb-dev, over several samplings.

    PYTHONPATH=src python benchmarks/cv_settings.py PSB_FOLDER WORK_DIR \
        --setting "default:" --setting "free01:--set convexity.crease_free=0.01" \
        [--setting "before@OLD/src:"] [--seeds 0 1 2] [--points 20000] [--parts auto bymodel] [--workers 2]

Every setting (a name, optionally ``@`` the ``src`` folder of another version of the code, and
the ``pointparts benchmark`` arguments it adds) is run once per seed
(the seed draws the sample of every mesh and seeds the method) and part-count mode, into
``WORK_DIR/<setting>/s<seed>-<parts>-<points>/`` (a run already there is reused, so an
interrupted study resumes). The per-model Rand Index errors of all seeds are pooled, a model
and seed counting as one case, and :func:`pointparts.evaluation.cv.category_cv` chooses the
setting per held-out category. Prints, for every mode, each setting's full-set mean (the mean
of category means) per seed and pooled, then the fold mean and which setting each fold chose.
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
    parser.add_argument("--parts", nargs="+", default=["auto", "bymodel"])
    parser.add_argument("--workers", type=int, default=2)
    opts = parser.parse_args()
    settings = {}
    for text in opts.setting:
        label, _, args = text.partition(":")
        name, _, src = label.partition("@")
        settings[name] = (shlex.split(args), src or None)
    print(f"psb-dev cross-validation: {opts.points} points, seeds {opts.seeds}; {os.uname().machine},"
          f" {os.cpu_count()} cores")
    for parts in opts.parts:
        pooled: dict[str, dict[str, tuple[str, float]]] = {}
        per_seed: dict[str, list[float]] = {}
        for name, (args, src) in settings.items():
            pooled[name] = {}
            per_seed[name] = []
            for seed in opts.seeds:
                folder = opts.work / name / f"s{seed}-{parts}-{opts.points}"
                report = run(opts.data, folder, args, src, seed, parts, opts.points, opts.workers)
                scores = read_scores(report)
                per_seed[name].append(category_mean(scores))
                pooled[name].update({f"{model}/s{seed}": value for model, value in scores.items()})
        cv = category_cv(pooled)
        print(f"\n--parts {parts}")
        print(f"{'setting':<24} " + " ".join(f"seed {s:<3}" for s in opts.seeds) + "  pooled")
        for name in settings:
            print(f"{name:<24} " + " ".join(f"{v:8.4f}" for v in per_seed[name]) + f"  {cv.full[name]:.4f}")
        print(f"fold mean {cv.fold_mean:.4f} (best on the full set: {cv.best})")
        chosen: dict[str, list[str]] = {}
        for category, name in cv.choices.items():
            chosen.setdefault(name, []).append(category)
        for name, categories in chosen.items():
            print(f"  chosen {name} for {len(categories)} folds: {', '.join(sorted(categories))}")


if __name__ == "__main__":
    main()
