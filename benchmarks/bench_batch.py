"""Batch throughput: a plain loop in one process vs ``pointparts batch --workers 1`` and ``--workers 2``.

Writes FILES synthetic clouds of POINTS points (binary PLY with normals), then times

- loop: :func:`pointparts.batch.decompose_file` on each file in turn, in one process (imports
  done), with the environment a Dask worker gets (``distributed.nanny.pre-spawn-environ``: one
  BLAS/OpenMP thread), so that the two differ only by the batch machinery;
- ``pointparts batch DIR -o OUT --workers 1 --labels -q`` as a command (interpreter start, imports,
  the local cluster's start and stop included);
- the same with ``--workers 2``.

and prints files per minute, the overhead per file of ``--workers 1`` against the loop (target
<= 0.1 s) and the scaling from 1 to 2 workers (target >= 85% of ideal). The labels of the three
runs are compared. Run on an idle machine for figures that mean something; the load average is
printed before and after.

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

SHAPES = ("dumbbell", "snowman", "cross", "table", "quadruped", "l_shape")


def make_clouds(folder: Path, files: int, points: int) -> list[Path]:
    paths = []
    for i in range(files):
        shape = datasets.make_shape(SHAPES[i % len(SHAPES)], n_points=points, random_state=i)
        path = folder / f"g{i // 50:02d}" / f"cloud{i:04d}.ply"
        path.parent.mkdir(parents=True, exist_ok=True)
        io.write_points(path, io.PointCloudData(shape.points, normals=shape.normals))
        paths.append(path)
    return paths


def _worker_env() -> dict[str, str]:
    """This environment with what Dask sets in its workers (one BLAS/OpenMP thread)."""
    import dask
    import distributed  # noqa: F401  (loads its configuration)

    worker_env = dask.config.get("distributed.nanny.pre-spawn-environ")
    return dict(os.environ, **{key: str(value) for key, value in worker_env.items()})


def run_loop(root: Path, out: Path) -> float:
    """The loop in a fresh process with a Dask worker's environment; its seconds (imports excluded)."""
    command = [sys.executable, __file__, "--loop", str(root), str(out)]
    run = subprocess.run(command, check=True, capture_output=True, text=True, env=_worker_env())
    return float(run.stdout.split()[-1])


def run_two_loops(root: Path, work: Path) -> float:
    """The machine's own scaling: two loops at once on half the files each; the slower one's seconds."""
    halves = [work / "half0", work / "half1"]
    for k, path in enumerate(sorted(root.rglob("*.ply"))):
        target = halves[k % 2] / path.relative_to(root)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.link(path, target)
    commands = [[sys.executable, __file__, "--loop", str(half), str(work / f"out{k}")]
                for k, half in enumerate(halves)]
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
                        help="also time two plain loops at once, half the files each (the machine's ceiling)")
    parser.add_argument("--loop", nargs=2, type=Path, metavar=("IN", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.loop:  # the child process of run_loop
        print(loop(*args.loop))
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}; "
          f"load average before: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        paths = make_clouds(tmp / "in", args.files, args.points)
        n = len(paths)
        print(f"{n} clouds of {args.points} points")
        times = {"loop": run_loop(tmp / "in", tmp / "loop")}
        print(f"loop       {times['loop']:8.1f} s  {60 * n / times['loop']:7.1f} files/min", flush=True)
        for workers in (1, 2):
            key = f"batch -w {workers}"
            times[key] = run_batch(tmp / "in", tmp / f"w{workers}", workers)
            print(f"{key} {times[key]:8.1f} s  {60 * n / times[key]:7.1f} files/min", flush=True)
        overhead = (times["batch -w 1"] - times["loop"]) / n
        inside = task_seconds(tmp / "w1")
        print(f"--workers 1: {inside:.1f} s in the tasks (loop: {times['loop']:.1f} s), "
              f"{times['batch -w 1'] - inside:.1f} s outside them (start, imports, cluster, scheduling)")
        scaling = times["batch -w 1"] / times["batch -w 2"] / 2
        print(f"overhead per file, --workers 1 vs loop: {overhead:+.3f} s (target <= 0.1 s)")
        print(f"scaling 1 -> 2 workers: {100 * scaling:.0f}% of ideal (target >= 85%)")
        if args.machine_scaling:
            pair = run_two_loops(tmp / "in", tmp / "pair")
            print(f"two plain loops at once, {n // 2} files each: {pair:.1f} s; the machine scales to "
                  f"{100 * times['loop'] / pair / 2:.0f}% of ideal")
        same = same_labels(tmp / "loop", tmp / "w1") and same_labels(tmp / "loop", tmp / "w2")
        print(f"labels identical in the three runs: {same}")
    print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
