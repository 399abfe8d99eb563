"""PCL's CPC (or LCCP) on the benchmark's own clouds: closed samples or single-view scans.

Usage::

    PYTHONPATH=src python benchmarks/bench_peer.py PSB [--scan [--noise R] [--outliers F]] [--no-normals]
        [--mode cpc|lccp] [--seed 0] [--ids 1 21 ...] [--workers 2] [--peer PATH] [--ours]

The peer is ``pcl_parts`` from ``../shared/peers`` (built outside the repository; see that
folder's README) with the settings that scored best on psb-dev, relative to the cloud's
bounding-box diagonal d: voxel 0.0075 d, seed 0.03 d, concavity 10°, smooth 0.1, min_seg 10,
k_factor 0, sanity 1, max_cuts 20. It is handed the very points ``pointparts benchmark`` hands
pointparts (``run_benchmark(method=...)``: the same sampling or scan, the same seed), with
their normals unless ``--no-normals`` (on a scan they face the sensor, as a depth camera's do;
the peer estimates its own otherwise). The few points the supervoxels leave unlabelled (label
0) take the label of the nearest labelled point, so that every point is scored.

``--ours`` runs ``pointparts.decompose`` on the same clouds in the same run, so the two rows
share the machine's load. The report is the benchmark's: mean Rand Index error and the other
metrics, per category, people against people on the same points.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from bench_process import PEER, peer_settings  # the same folder: run as a script
from scipy.spatial import cKDTree

from pointparts.evaluation.psb import run_benchmark
from pointparts.evaluation.scan import ScanSettings


def peer_labels(points: np.ndarray, normals: np.ndarray | None, *, peer: Path, mode: str) -> np.ndarray:
    """Labels of ``pcl_parts MODE`` for points (n, 3) with normals (n, 3) or None: (n,) int."""
    d = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
    columns = points if normals is None else np.hstack([points, normals])
    with tempfile.TemporaryDirectory(prefix="pointparts-peer-") as tmp:
        cloud, out = Path(tmp) / "in.xyz", Path(tmp) / "out.txt"
        np.savetxt(cloud, columns, fmt="%.7g")
        cmd = [str(peer), mode, str(cloud), str(out), *peer_settings(d)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        labels = np.loadtxt(out, dtype=np.int64, ndmin=1)
    if labels.shape != (len(points),):
        msg = f"{peer} wrote {labels.size} labels for {len(points)} points"
        raise RuntimeError(msg)
    unlabelled = labels == 0
    if unlabelled.any() and not unlabelled.all():
        nearest = cKDTree(points[~unlabelled]).query(points[unlabelled])[1]
        labels[unlabelled] = labels[~unlabelled][nearest]
    return labels


class Peer:
    """The peer as a benchmark method: ``method(points, normals, viewpoint=..., n_parts=..., ...)``.

    CPC and LCCP choose their own part count and take no seed; ``n_parts``, ``viewpoint`` and
    ``random_state`` are accepted and not used.
    """

    def __init__(self, peer: Path, mode: str) -> None:
        self.peer, self.mode = peer, mode

    def __call__(self, points: np.ndarray, normals: np.ndarray | None, **_: object) -> np.ndarray:
        return peer_labels(points, normals, peer=self.peer, mode=self.mode)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", type=Path)
    parser.add_argument("--scan", action="store_true", help="single-view scans (the scan benchmark's camera)")
    parser.add_argument("--noise", type=float, default=0.0, help="depth noise of the scans (× diagonal)")
    parser.add_argument("--outliers", type=float, default=0.0, help="outliers of the scans (a fraction)")
    parser.add_argument("--no-normals", action="store_true", help="hand the clouds over without normals")
    parser.add_argument("--mode", choices=("cpc", "lccp"), default="cpc")
    parser.add_argument("--seed", type=int, default=0, help="sampling (and viewpoint) seed")
    parser.add_argument("--points", type=int, default=20000)
    parser.add_argument("--ids", nargs="+", default=None)
    parser.add_argument("--workers", type=int, default=1, help="Dask worker processes (one model per task)")
    parser.add_argument("--peer", type=Path, default=PEER, help=f"pcl_parts binary (default: {PEER})")
    parser.add_argument("--ours", action="store_true", help="also run pointparts on the same clouds")
    args = parser.parse_args()
    if not args.peer.is_file():
        parser.error(f"{args.peer}: no pcl_parts binary; build it from ../shared/peers (see its README)")
    if not args.scan and (args.noise or args.outliers):
        parser.error("--noise and --outliers need --scan")
    scan = ScanSettings(noise=args.noise, outliers=args.outliers) if args.scan else None
    common = dict(ids=args.ids, n_points=args.points, use_normals=not args.no_normals,
                  random_state=args.seed, jobs=args.workers, scan=scan)
    rows = [(args.mode.upper(), Peer(args.peer, args.mode))]
    if args.ours:
        rows.insert(0, ("pointparts", None))
    cloud = "scans" if args.scan else "closed samples"
    print(f"{cloud}, {args.points} points, seed {args.seed}, normals {'no' if args.no_normals else 'yes'}, "
          f"noise {args.noise}, outliers {args.outliers}")
    results = {name: run_benchmark(args.data, method=method, **common) for name, method in rows}
    first = next(iter(results.values()))
    names = list(results)
    print(f"{'category':<10}" + "".join(f"{n:>12}" for n in names) + f"{'people':>9}")
    for category in sorted(first.categories(), key=lambda c: c or "-"):
        cells = "".join(f"{results[n].mean(category=category)['ri']:>12.3f}" for n in names)
        print(f"{category or '-':<10}" + cells + f"{first.mean('human', category=category)['ri']:>9.3f}")
    print(f"{'mean':<10}" + "".join(f"{results[n].mean()['ri']:>12.3f}" for n in names)
          + f"{first.mean('human')['ri']:>9.3f}")
    for name, result in results.items():
        parts = np.mean([m.n_parts for m in result.models])
        seconds = np.mean([m.seconds for m in result.models])
        mean = result.mean()
        print(f"{name}: RI {mean['ri']:.4f}, GCE {mean['gce']:.4f}, LCE {mean['lce']:.4f}, "
              f"parts {parts:.1f}, {seconds:.2f} s a model, {result.seconds:.0f} s in all")


if __name__ == "__main__":
    main()
