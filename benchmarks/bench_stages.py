"""Time every stage of the pointparts pipeline on generated clouds of 100K and 1M points.

Usage::

    python benchmarks/bench_stages.py                       # 100K and 1M points, normals given
    python benchmarks/bench_stages.py --sizes 100000        # one size
    python benchmarks/bench_stages.py --no-normals          # normals estimated (adds that stage)

For every size the cloud (``datasets.quadruped(n)``, sampled with exact outward normals) is
generated once and saved to a temporary folder. Three fresh Python processes then load it:
one times each stage of the fuzzy method separately with ``time.perf_counter`` (the same
calls, in the same order, as ``decompose(method="fuzzy")``), one runs that end to end, and one
runs the default convexity method end to end (above 50,000 points it works on a random subset
of 50,000 and labels every other point by its nearest subset point). Each process reports its peak resident
memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``, which covers numpy, scipy and PyMaxflow
allocations alike), so the figures are not polluted by the generation or by the other run.

Because the machine may be shared, every process also times a fixed baseline — all-pairs
``scipy.sparse.csgraph.dijkstra`` on a fixed 3000-node weighted grid, the same kind of work as
the shortest-path stage — and the table gives each time as a multiple of it. Those ratios are
comparable across machines and across loads; the seconds are not.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TARGETS = {100_000: 3.0, 1_000_000: 15.0}  # end-to-end seconds with normals given (issue 2)
MEMORY_TARGET_MB = 2048.0


# ----------------------------------------------------------------------------- worker side


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (ru_maxrss is in KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def baseline_seconds(repeat: int = 3, timer=time.perf_counter) -> float:
    """Best time of an all-pairs Dijkstra on a fixed 60 x 50 grid with fixed random weights (by ``timer``)."""
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import dijkstra

    rows, cols = 60, 50
    node = np.arange(rows * cols).reshape(rows, cols)
    a = np.concatenate([node[:, :-1].ravel(), node[:-1, :].ravel()])
    b = np.concatenate([node[:, 1:].ravel(), node[1:, :].ravel()])
    w = np.random.default_rng(0).uniform(0.5, 1.5, size=len(a))
    graph = coo_array((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(rows * cols,) * 2).tocsr()
    best = np.inf
    for _ in range(repeat):
        start = timer()
        dijkstra(graph, directed=True)
        best = min(best, timer() - start)
    return best


class Clock:
    """Records ``name -> seconds`` for the blocks timed with ``with clock("name"):``."""

    def __init__(self) -> None:
        self.times: dict[str, float] = {}

    def __call__(self, name: str) -> Clock:
        self._name = name
        return self

    def __enter__(self) -> None:
        self._start = time.perf_counter()

    def __exit__(self, *exc) -> None:
        self.times[self._name] = time.perf_counter() - self._start


def run_stages(points: np.ndarray, normals: np.ndarray | None) -> dict[str, float]:
    """Each stage of the fuzzy method with its default options, timed by the pipeline's own stages."""
    from pointparts import METHODS, FuzzyOptions
    from pointparts._validation import unit_frame
    from pointparts.normals import estimate_normals

    clock = Clock()
    with clock("centre and scale"):
        local, _, _ = unit_frame(points)
    if normals is None:
        with clock("normals (PCA + orient)"):
            normals = estimate_normals(local)
    result = METHODS["fuzzy"].run(local, normals, FuzzyOptions(), n_parts=None, max_depth=None,
                                  boundary="mincut", rng=np.random.default_rng(0), n_jobs=-1, stage=clock)
    clock.times["n_parts"] = result.n_parts
    clock.times["n_levels"] = result.max_depth + 1
    return clock.times


def run_end_to_end(points: np.ndarray, normals: np.ndarray | None, method: str) -> dict[str, float]:
    from pointparts import decompose

    start = time.perf_counter()
    result = decompose(points, normals, method=method)
    return {"decompose": time.perf_counter() - start, "n_parts": result.n_parts}


def worker(path: str, mode: str, no_normals: bool) -> None:
    """Child process: load the cloud, time, print one JSON line."""
    data = np.load(path)
    points = data["points"]
    normals = None if no_normals else data["normals"]
    base = baseline_seconds()
    if mode == "stages":
        times = run_stages(points, normals)
    else:
        times = run_end_to_end(points, normals, "fuzzy" if mode == "e2e" else "convexity")
    print(json.dumps({"baseline": base, "times": times, "peak_rss_mb": peak_rss_mb()}))


# ----------------------------------------------------------------------------- parent side


def spawn(path: Path, mode: str, no_normals: bool) -> dict:
    cmd = [sys.executable, __file__, "--worker", mode, "--cloud", str(path)]
    if no_normals:
        cmd.append("--no-normals")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def machine() -> str:
    import scipy

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    return (f"{platform.platform()} | {platform.machine()} {platform.processor() or ''}".rstrip()
            + f" | cpus={os.cpu_count()} | load average {load}\n"
            + f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")


def bench_size(n: int, no_normals: bool, folder: Path, seed: int) -> tuple[dict, dict, float, dict]:
    from pointparts import datasets

    start = time.perf_counter()
    shape = datasets.quadruped(n, random_state=seed)
    generated = time.perf_counter() - start
    path = folder / f"cloud_{n}.npz"
    np.savez(path, points=shape.points, normals=shape.normals)
    del shape
    return (spawn(path, "stages", no_normals), spawn(path, "e2e", no_normals), generated,
            spawn(path, "e2e-convexity", no_normals))


def report(results: list[tuple[int, dict, dict, float, dict]], no_normals: bool) -> None:
    sizes = [n for n, *_ in results]
    stage_names = [k for k in results[0][1]["times"] if not k.startswith("n_")]
    head = f"{'stage':<24}" + "".join(f"{f'{n:,} pts':>22}" for n in sizes)
    print(head)
    print(f"{'':<24}" + "".join(f"{'s':>11}{'x baseline':>11}" for _ in sizes))
    print("-" * len(head))

    def row(name: str, values: list[tuple[float, float]]) -> None:
        print(f"{name:<24}" + "".join(f"{t:>11.3f}{t / b:>11.2f}" for t, b in values))

    stages = [st for _, st, _, _, _ in results]
    ends = [e2e for _, _, e2e, _, _ in results]
    convex = [c for *_, c in results]
    for name in stage_names:
        row(name, [(st["times"][name], st["baseline"]) for st in stages])
    row("sum of stages", [(sum(st["times"][k] for k in stage_names), st["baseline"]) for st in stages])
    row("decompose (end to end)", [(e["times"]["decompose"], e["baseline"]) for e in ends])
    row("convexity (end to end)", [(c["times"]["decompose"], c["baseline"]) for c in convex])
    print("-" * len(head))

    def line(name: str, cells: list[str], note: str = "") -> None:
        print(f"{name:<24}" + "".join(cells) + (f"   ({note})" if note else ""))

    line("parts found", [f"{e['times']['n_parts']:>22}" for e in ends])
    line("parts found, convexity", [f"{c['times']['n_parts']:>22}" for c in convex])
    line("peak RSS, stages (MB)", [f"{st['peak_rss_mb']:>22.0f}" for st in stages])
    line("peak RSS, decompose (MB)", [f"{e['peak_rss_mb']:>22.0f}" for e in ends])
    line("peak RSS, convexity (MB)", [f"{c['peak_rss_mb']:>22.0f}" for c in convex])
    pairs = zip(stages, ends, strict=True)
    line("baseline (s)", [f"{st['baseline']:>11.3f}{e['baseline']:>11.3f}" for st, e in pairs],
         "in the stages run, in the end-to-end run")
    line("cloud generation (s)", [f"{g:>22.1f}" for _, _, _, g, _ in results], "not included above")
    if not no_normals:
        for n, _, e2e, _, convexity in results:
            if n in TARGETS:
                for name, run in (("fuzzy", e2e), ("convexity", convexity)):
                    t, mem = run["times"]["decompose"], run["peak_rss_mb"]
                    ok = "met" if t < TARGETS[n] and mem < MEMORY_TARGET_MB else "NOT met"
                    print(f"target {n:,} pts, {name}: < {TARGETS[n]:.0f} s and < "
                          f"{MEMORY_TARGET_MB:.0f} MB -> {t:.2f} s, {mem:.0f} MB: {ok}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="100000,1000000",
                        help="comma-separated cloud sizes (default: 100000,1000000)")
    parser.add_argument("--no-normals", action="store_true", help="estimate normals instead of giving them")
    parser.add_argument("--seed", type=int, default=0, help="seed of the generated clouds (default: 0)")
    parser.add_argument("--worker", choices=("stages", "e2e", "e2e-convexity"), help=argparse.SUPPRESS)
    parser.add_argument("--cloud", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.cloud, args.worker, args.no_normals)
        return 0
    try:
        sizes = [int(s.replace("_", "")) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        parser.error(f"--sizes must be comma-separated integers, got {args.sizes!r}")
    if not sizes or min(sizes) < 10:
        parser.error("--sizes must list at least one size of 10 points or more")
    print(machine())
    print(f"cloud: datasets.quadruped(n, random_state={args.seed}), "
          f"normals {'estimated' if args.no_normals else 'given'}; base_size 3000, graph delaunay, K 22\n")
    results = []
    with tempfile.TemporaryDirectory(prefix="pointparts-bench-") as tmp:
        for n in sizes:
            stages, e2e, generated, convex = bench_size(n, args.no_normals, Path(tmp), args.seed)
            results.append((n, stages, e2e, generated, convex))
    report(results, args.no_normals)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
