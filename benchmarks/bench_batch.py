"""Batch throughput: a plain loop in one process vs ``pointparts batch --workers 1`` and ``--workers 2``.

Writes FILES synthetic clouds of POINTS points (binary PLY with normals) in two halves A and B
(every shape equally often in each), then times

- loop: :func:`pointparts.batch.decompose_file` on each file in turn, in one process (imports
  done), with the environment the batch engine gives its workers
  (:func:`~pointparts.batch._engine.worker_environment`: one BLAS/OpenMP thread), so that the two
  differ only by the batch machinery;
- ``pointparts batch DIR -o OUT --workers 1 --labels -q`` as a command (interpreter start, imports,
  the local cluster's start and stop included);
- the same with ``--workers 2``;
- with ``--machine-scaling``, two plain loops at once, one per half: the machine's own ceiling.

in the order loop A, w1 A, w2 A, [two loops], w2 B, w1 B, loop B: the speed of this shared VM
drifts by 10-20 % over minutes (the same work timed again), and the mirrored order cancels a
drift that is linear in time, so that each figure is a sum over both halves. Prints files per
minute, the overhead per file of ``--workers 1`` against the loop (target <= 0.1 s) and the
scaling from 1 to 2 workers (target >= 85% of ideal), and compares the labels of the runs.
Run on an idle machine; the load average is printed before and after.

    PYTHONPATH=src python benchmarks/bench_batch.py [--files 200] [--points 20000] [--machine-scaling]
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pointparts import datasets, io
from pointparts.batch import decompose_file
from pointparts.batch._engine import worker_environment

SHAPES = ("dumbbell", "snowman", "cross", "table", "quadruped", "l_shape")


def make_clouds(folder: Path, files: int, points: int) -> list[Path]:
    """Write the clouds under ``folder/A`` and ``folder/B``, alternating blocks of one cloud per shape."""
    paths = []
    for i in range(files):
        shape = datasets.make_shape(SHAPES[i % len(SHAPES)], n_points=points, random_state=i)
        half = "AB"[i // len(SHAPES) % 2]
        path = folder / half / f"g{i // 50:02d}" / f"cloud{i:04d}.ply"
        path.parent.mkdir(parents=True, exist_ok=True)
        io.write_points(path, io.PointCloudData(shape.points, normals=shape.normals))
        paths.append(path)
    return paths


def _worker_env() -> dict[str, str]:
    """This environment with what the batch engine sets in its workers (one BLAS/OpenMP thread)."""
    return dict(os.environ, **worker_environment())


def run_loop(root: Path, out: Path) -> float:
    """The loop in a fresh process with a Dask worker's environment; its seconds (imports excluded)."""
    command = [sys.executable, __file__, "--loop", str(root), str(out)]
    run = subprocess.run(command, check=True, capture_output=True, text=True, env=_worker_env())
    return float(run.stdout.split()[-1])


def run_two_loops(halves: list[Path], outs: list[Path]) -> float:
    """Two loops at once, one per half; the slower one's seconds."""
    commands = [[sys.executable, __file__, "--loop", str(half), str(out)]
                for half, out in zip(halves, outs, strict=True)]
    runs = [subprocess.Popen(c, stdout=subprocess.PIPE, text=True, env=_worker_env()) for c in commands]
    return max(float(r.communicate()[0].split()[-1]) for r in runs)


def loop(root: Path, out: Path) -> float:
    paths = sorted(root.rglob("*.ply"))
    start = time.perf_counter()
    for path in paths:
        target = out / path.relative_to(root).parent
        target.mkdir(parents=True, exist_ok=True)
        decompose_file(path, {"output": target / f"{path.stem}.parts.ply",
                              "labels": target / f"{path.stem}.labels.txt"}, n_jobs=1)
    return time.perf_counter() - start


def run_batch(root: Path, out: Path, workers: int) -> float:
    command = [sys.executable, "-m", "pointparts", "batch", str(root), "-o", str(out),
               "--workers", str(workers), "--labels", "-q"]
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def task_seconds(out: Path) -> float:
    """Sum of the per-file seconds the workers recorded in the manifest."""
    with open(out / "pointparts-batch.csv", newline="") as handle:
        return sum(float(row["seconds"]) for row in csv.DictReader(handle))


def same_labels(a: Path, b: Path) -> bool:
    files = sorted(p.relative_to(a) for p in a.rglob("*.labels.txt"))
    return bool(files) and files == sorted(p.relative_to(b) for p in b.rglob("*.labels.txt")) and all(
        np.array_equal(np.loadtxt(a / f), np.loadtxt(b / f)) for f in files)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--machine-scaling", action="store_true",
                        help="also time two plain loops at once, one per half (the machine's ceiling)")
    parser.add_argument("--loop", nargs=2, type=Path, metavar=("IN", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.loop:  # the child process of run_loop
        print(loop(*args.loop))
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}; "
          f"load average before: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        n = len(make_clouds(tmp / "in", args.files, args.points))
        print(f"{n} clouds of {args.points} points, halves A and B")
        runs = {"loop": lambda half: run_loop(tmp / "in" / half, tmp / "loop" / half)}
        for w in (1, 2):
            runs[f"batch -w {w}"] = lambda half, w=w: run_batch(tmp / "in" / half, tmp / f"w{w}" / half, w)
        times = dict.fromkeys(runs, 0.0)
        order = [(key, "A") for key in runs] + [(key, "B") for key in reversed(runs)]
        for step, (key, half) in enumerate(order):
            if args.machine_scaling and step == len(runs):
                pair = run_two_loops([tmp / "in" / h for h in "AB"], [tmp / "pair" / h for h in "AB"])
                print(f"two loops at once, one per half: {pair:8.1f} s", flush=True)
            seconds = runs[key](half)
            times[key] += seconds
            print(f"{key:<10} {half} {seconds:8.1f} s", flush=True)
        for key, seconds in times.items():
            print(f"{key:<10}   {seconds:8.1f} s  {60 * n / seconds:7.1f} files/min")
        overhead = (times["batch -w 1"] - times["loop"]) / n
        inside = sum(task_seconds(tmp / "w1" / half) for half in "AB")
        print(f"--workers 1: {inside:.1f} s in the tasks (loop: {times['loop']:.1f} s), "
              f"{times['batch -w 1'] - inside:.1f} s outside them (start, imports, cluster, scheduling)")
        scaling = times["batch -w 1"] / times["batch -w 2"] / 2
        print(f"overhead per file, --workers 1 vs loop: {overhead:+.3f} s (target <= 0.1 s)")
        print(f"scaling 1 -> 2 workers: {100 * scaling:.0f}% of ideal (target >= 85%)")
        if args.machine_scaling:
            machine = times["loop"] / pair / 2
            print(f"two plain loops at once: the machine scales to {100 * machine:.0f}% of ideal")
        same = same_labels(tmp / "loop", tmp / "w1") and same_labels(tmp / "loop", tmp / "w2")
        print(f"labels identical in the three runs: {same}")
    print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
