"""Per-stage seconds of the default (convexity) method, from one profiled ``decompose`` call.

Usage::

    python benchmarks/profile_convexity.py --sizes 20000,100000,1000000 [--src OTHER/src] [--no-normals]
        [--wall]

Each size runs in a fresh process (``datasets.quadruped(n, random_state=0)``, exact normals
given unless ``--no-normals``): one warm-up call on 20,000 points, then ``decompose`` under
``cProfile`` with the process's CPU time as its clock (user + system, all threads: on a
shared machine wall time mostly measures the other sessions), or with ``--wall`` the wall
clock (on an idle machine: the stages that run on threads shorten the wall time, not the
CPU time); a stage's time is the
cumulative time of the function that does it (so a stage includes what it calls; the
profiler adds a few percent to the Python loops). With
``--src`` the same is run on another checkout's ``src`` (the code before a change), in the
same loop, so both see the same load; the last column is then new / old. The fixed baseline
of ``bench_stages.py`` is timed (in CPU time) in every process and the times are also given as
multiples of it. ``decompose`` runs with ``n_jobs=1``, every stage in the profiled process: with
more, the samples' graph is built in a forked process beside the grid, where the profiler does not
see it (``bench_process.py`` times the whole).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

STAGES = [  # (row, function names that do it: the first one found is used)
    ("checks, unit frame, normals", ("decompose",), "minus run"),
    ("random subset (> max_points)", ("random_subset",), ""),
    ("normals estimated (none given)", ("_estimate_normals",), ""),  # old: in the front, of every point
    ("occupancy grid", ("_occupancy_grid", "occupancy_grid"), ""),
    ("  winding numbers (libigl)", ("_winding_number", "winding_number"), ""),
    ("  shell", ("_shell",), ""),
    ("clearance (distance transform)", ("clearance",), ""),
    ("farthest-point samples", ("_farthest_point_samples", "farthest_point_samples"), ""),
    ("visibility (sphere tracing)", ("_trace",), "minus clearance"),
    ("sample graph + edge distances", ("_knn_graph", "knn_graph"), "plus edges"),  # old: and the cut's
    ("kinks along the sample edges", ("_chord_kinks",), ""),
    ("geodesics (all pairs, samples)", ("geodesic_distances",), ""),
    ("spectral embedding (+ k-means, old)", ("spectral_embedding", "over_segment"), ""),
    ("k-means runs", ("kmeans_pieces",), ""),
    ("thickness (inner radius)", ("inner_radius",), ""),
    ("merges (every run)", ("merge_pieces",), ""),
    ("medoid of the runs", ("_medoid",), ""),
    ("labels of every point", ("_label_points",), "minus cut"),
    ("boundary band (from the samples)", ("_boundary_band",), ""),
    ("boundary cut", ("_cut_boundaries",), ""),
    ("expansion to every point", ("carried_to",), "plus nearest"),  # the nearest read point of the others
]


def worker(n: int, normals_given: bool, wall: bool) -> None:
    import cProfile
    import pstats
    import time

    sys.path.insert(0, str(Path(__file__).parent))
    from bench_stages import baseline_seconds, peak_rss_mb

    from pointparts import datasets, decompose

    base = baseline_seconds(timer=time.process_time)
    shape = datasets.quadruped(n, random_state=0)
    normals = shape.normals if normals_given else None
    decompose(shape.points[:20000], None if normals is None else normals[:20000], n_jobs=1)
    clock = time.perf_counter if wall else time.process_time
    profile = cProfile.Profile(clock)
    start = clock()
    profile.enable()
    decompose(shape.points, normals, n_jobs=1)  # the samples' graph here, not in a forked process
    profile.disable()
    total = clock() - start
    stats = pstats.Stats(profile).stats
    cum: dict[str, float] = {}
    for (_, _, name), (_, _, _, ct, _) in stats.items():
        cum[name] = cum.get(name, 0.0) + ct
    print(json.dumps({"total": total, "baseline": base, "cum": cum, "peak_rss_mb": peak_rss_mb()}))


def stage_times(cum: dict[str, float]) -> dict[str, float]:
    out = {}
    for row, names, adjust in STAGES:
        name = next((x for x in names if x in cum), None)
        if name is None:
            continue
        value = cum[name]
        if adjust == "minus run":
            value -= cum.get("run", 0.0)
        elif adjust == "minus clearance":
            value -= cum.get("clearance", 0.0)
        elif adjust == "plus edges":
            value += cum.get("_edge_distances", cum.get("edge_distances", 0.0))
        elif adjust == "minus cut":
            value -= cum.get("_cut_boundaries", 0.0) + cum.get("_boundary_band", 0.0)
        elif adjust == "plus nearest":
            value += cum.get("nearest", 0.0)
        out[row] = value
    return out


def spawn(src: Path, n: int, normals_given: bool, wall: bool) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    cmd = [sys.executable, __file__, "--worker", str(n)] + ([] if normals_given else ["--no-normals"])
    cmd += ["--wall"] if wall else []
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="20000,100000,1000000")
    parser.add_argument("--src", type=Path, default=None, help="another checkout's src to compare with")
    parser.add_argument("--no-normals", action="store_true")
    parser.add_argument("--wall", action="store_true",
                        help="wall-clock seconds (idle machine: threads shorten wall time, not CPU time)")
    parser.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.worker, not args.no_normals, args.wall)
        return 0
    here = Path(__file__).resolve().parents[1] / "src"
    print("load average before " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    for n in [int(s) for s in args.sizes.split(",")]:
        new = spawn(here, n, not args.no_normals, args.wall)
        old = spawn(args.src, n, not args.no_normals, args.wall) if args.src else None
        t_new = stage_times(new["cum"])
        t_old = stage_times(old["cum"]) if old else {}
        kind = "estimated" if args.no_normals else "given"
        print(f"\n{n:,} points, normals {kind}, {'wall' if args.wall else 'CPU'} seconds; "
              f"baseline {new['baseline']:.3f} s"
              + (f" (old run: {old['baseline']:.3f} s)" if old else ""))
        head = f"{'stage':<50}{'s':>8}{'x base':>8}{'share':>7}"
        print(head + (f"{'old s':>8}{'x base':>8}{'new/old':>8}" if old else ""))
        rows = [row for row, _, _ in STAGES if row in t_old or row in t_new]
        for row in rows:
            a = t_new.get(row, 0.0)
            line = f"{row:<50}{a:>8.3f}{a / new['baseline']:>8.2f}{a / new['total']:>7.0%}"
            if old:
                b = t_old.get(row, 0.0)
                line += f"{b:>8.3f}{b / old['baseline']:>8.2f}" + (f"{a / b:>8.2f}" if b > 0 else f"{'-':>8}")
            print(line)
        line = f"{'decompose (total)':<50}{new['total']:>8.3f}{new['total'] / new['baseline']:>8.2f}{1:>7.0%}"
        if old:
            line += f"{old['total']:>8.3f}{old['total'] / old['baseline']:>8.2f}"
            line += f"{new['total'] / old['total']:>8.2f}"
        print(line)
        if old:
            ratio = (new["total"] / new["baseline"]) / (old["total"] / old["baseline"])
            print(f"new / old, each as a multiple of its own process's baseline: {ratio:.2f}")
        memory = f"peak RSS {new['peak_rss_mb']:.0f} MB"
        print(memory + (f" (old {old['peak_rss_mb']:.0f} MB)" if old else ""))
    print("\nload average after " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
