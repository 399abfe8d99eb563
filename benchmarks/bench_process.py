"""End to end as a process: ``pointparts decompose`` on 100K/1M/10M points, against PCL's CPC.

Usage::

    python benchmarks/bench_process.py [--sizes 100000,1000000] [--repeat 3] [--peer PATH] [--no-normals]

For every size a cloud (``datasets.quadruped(n)`` with exact outward normals) is written once
as a binary PLY (pointparts' input) and as ASCII ``x y z nx ny nz`` (the peer's input). Each
repetition then runs, one after the other in the same loop (so they see the same load):

- ``pointparts -q decompose IN.ply -o OUT.ply --labels OUT.txt`` (binary PLY in and out),
  as a fresh process, wall time and peak memory (``/usr/bin/time``-free: ``wait4``'s rusage);
- the peer, PCL's supervoxels + CPC (and LCCP) from ``/work/shared/peers`` (``pcl_parts``,
  built outside the repository; see that folder's README), with the settings that scored
  best on psb-dev relative to the bounding-box diagonal d (voxel 0.0075 d, seed 0.03 d,
  concavity 10°, smooth 0.1, min_seg 10, k_factor 0, sanity 1, max_cuts 20), its ASCII
  parsing included;
- when the peer is not built (``--peer`` missing), an in-process baseline instead: the fixed
  all-pairs Dijkstra of ``bench_stages.baseline_seconds``, in a fresh process.

The machine may be shared: the load average is printed before and after, every figure is the
median of the repetitions, and the result is the ratio pointparts / CPC of the same run.

pointparts runs from the checkout's ``src`` as an installed package does: from bytecode compiled
beforehand (``compileall`` into a temporary ``PYTHONPYCACHEPREFIX``, as pip compiles a package
when it installs it), even where ``PYTHONDONTWRITEBYTECODE`` is set, as it is on this project's
machines; otherwise every run would compile the package's modules first (about 0.1 s).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

PEER = Path("/tmp/wt16/peer/pcl_parts")
"""Where the peer's ``pcl_parts`` is built (outside the repository; ``../shared/peers``)."""
TARGETS = {100_000: ("CPC", 1.0), 1_000_000: ("seconds", 3.0), 10_000_000: ("seconds", 30.0)}


def peer_settings(diagonal: float) -> list[str]:
    """``pcl_parts`` arguments after MODE IN OUT: the settings that scored best on psb-dev, scaled
    to a cloud of this bounding-box diagonal (voxel 0.0075 d, seed 0.03 d, concavity 10°, smooth
    0.1, min_seg 10, k_factor 0, sanity 1, max_cuts 20)."""
    return [f"{0.0075 * diagonal:.9g}", f"{0.03 * diagonal:.9g}", "10", "0.1", "10", "0", "1", "20"]


def run(cmd: list[str], stderr_to: Path | None = None) -> tuple[float, float, float]:
    """Wall seconds, CPU seconds (user + system) and peak resident memory (MB) of a child process."""
    start = time.perf_counter()
    err = open(stderr_to, "w") if stderr_to else subprocess.DEVNULL  # noqa: SIM115
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
    finally:
        if stderr_to:
            err.close()
    seconds = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        msg = f"{cmd[0]} failed with status {os.waitstatus_to_exitcode(status)}: {' '.join(cmd)}"
        raise RuntimeError(msg)
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def write_clouds(n: int, folder: Path, normals: bool, xyz_too: bool) -> tuple[Path, Path, float]:
    """The cloud as binary PLY and (for the peer) as ASCII xyz; also its bounding-box diagonal.

    Made in a child process: the children this script times inherit its peak resident size
    across fork and exec (``ru_maxrss``), so it must never hold a large cloud itself.
    """
    ply, xyz = folder / f"cloud_{n}.ply", folder / f"cloud_{n}.xyz"
    code = textwrap.dedent(f"""
        import numpy as np
        from pointparts import PointCloudData, datasets, write_points
        shape = datasets.quadruped({n}, random_state=0)
        write_points({str(ply)!r}, PointCloudData(shape.points, shape.normals if {normals} else None),
                     overwrite=True)
        if {xyz_too}:
            columns = np.hstack([shape.points, shape.normals]) if {normals} else shape.points
            np.savetxt({str(xyz)!r}, columns, fmt="%.6f")
        print(float(np.linalg.norm(shape.points.max(axis=0) - shape.points.min(axis=0))))
    """)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return ply, xyz, float(out.stdout.strip().splitlines()[-1])


def baseline_process() -> float:
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            "from bench_stages import baseline_seconds; print(baseline_seconds())")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.strip())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="100000,1000000")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--peer", type=Path, default=PEER, help=f"pcl_parts binary (default: {PEER})")
    parser.add_argument("--no-normals", action="store_true", help="give no normals to either tool")
    parser.add_argument("--no-lccp", action="store_true", help="skip LCCP (CPC only)")
    parser.add_argument("--old-src", type=Path, default=None,
                        help="also time another checkout's src (the code before a change), in the same loop")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    peer = args.peer if args.peer.exists() else None
    src = Path(__file__).resolve().parents[1] / "src"
    env_python = [sys.executable, "-m", "pointparts", "-q", "decompose"]
    os.environ["PYTHONPATH"] = str(src)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    print(f"{platform.platform()} | cpus={os.cpu_count()} | load average before "
          + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(f"peer: {peer or 'not built: ratios against the in-process baseline'}; repeats: {args.repeat}; "
          f"normals {'not given' if args.no_normals else 'given'}\n")
    header = f"{'points':>10} {'pointparts s':>13} {'MB':>7} {'CPC s':>8} {'LCCP s':>8} {'baseline s':>11}" \
             f" {'pp / CPC':>9} {'pp / LCCP':>10} {'pp / base':>10}"
    print(header)
    rows = []
    with tempfile.TemporaryDirectory(prefix="pointparts-process-") as tmp:
        folder = Path(tmp)
        os.environ["PYTHONPYCACHEPREFIX"] = str(folder / "bytecode")
        for tree in {src, args.old_src or src}:
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(tree)], check=True)
        for n in sizes:
            ply, xyz, d = write_clouds(n, folder, not args.no_normals, peer is not None)
            settings = peer_settings(d)
            times: dict[str, list[float]] = {"pp": [], "mb": [], "cpc": [], "lccp": [], "base": [], "old": [],
                                             "pp_cpu": [], "cpc_cpu": [], "old_cpu": [], "old_mb": []}
            for _ in range(args.repeat):
                out = folder / "out.ply"
                labels = str(folder / "l.txt")
                seconds, cpu, mb = run([*env_python, str(ply), "-o", str(out), "--labels", labels,
                                        "--overwrite"])
                times["pp"].append(seconds)
                times["pp_cpu"].append(cpu)
                times["mb"].append(mb)
                if args.old_src is not None:
                    os.environ["PYTHONPATH"] = str(args.old_src)
                    seconds, cpu, mb = run([*env_python, str(ply), "-o", str(out), "--labels",
                                            str(folder / "l.txt"), "--overwrite"])
                    times["old"].append(seconds)
                    times["old_cpu"].append(cpu)
                    times["old_mb"].append(mb)
                    os.environ["PYTHONPATH"] = str(src)
                if peer is not None:
                    seconds, cpu, _ = run([str(peer), "cpc", str(xyz), str(folder / "cpc.txt"), *settings],
                                          folder / "cpc.err")
                    times["cpc"].append(seconds)
                    times["cpc_cpu"].append(cpu)
                    if not args.no_lccp:
                        times["lccp"].append(run([str(peer), "lccp", str(xyz), str(folder / "lccp.txt"),
                                                  *settings], folder / "lccp.err")[0])
                times["base"].append(baseline_process())
            med = {k: statistics.median(v) if v else float("nan") for k, v in times.items()}
            rows.append((n, med))
            print(f"{n:>10,} {med['pp']:>13.2f} {max(times['mb']):>7.0f} {med['cpc']:>8.2f} "
                  f"{med['lccp']:>8.2f} {med['base']:>11.3f} {med['pp'] / med['cpc']:>9.2f} "
                  f"{med['pp'] / med['lccp']:>10.2f} "
                  f"{med['pp'] / med['base']:>10.1f}", flush=True)
    for n, med in rows:
        if med["old"] == med["old"]:  # not NaN: --old-src was given
            print(f"{n:,} points: before the change {med['old']:.2f} s, "
                  f"now / before {med['pp'] / med['old']:.2f} "
                  f"(CPU time: {med['pp_cpu'] / med['old_cpu']:.2f}; "
                  f"median peak {med['old_mb']:.0f} MB before)")
    for n, med in rows:
        if med["cpc_cpu"] == med["cpc_cpu"]:
            print(f"{n:,} points: CPU seconds pointparts {med['pp_cpu']:.2f}, CPC {med['cpc_cpu']:.2f}, "
                  f"ratio {med['pp_cpu'] / med['cpc_cpu']:.2f}")
    print("\nload average after " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"this process's own peak memory {own:.0f} MB")
    for n, med in rows:
        if n in TARGETS:
            kind, limit = TARGETS[n]
            value = med["pp"] / med["cpc"] if kind == "CPC" else med["pp"]
            unit = "x CPC" if kind == "CPC" else "s (absolute, at this load)"
            print(f"target {n:,} points: <= {limit:g} {unit}: {value:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
