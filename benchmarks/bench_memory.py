"""Peak memory (and time) of reading and decomposing large clouds, and of every memory bomb.

Each measurement runs in a fresh process and reports its peak resident memory (``ru_maxrss``)
next to the baseline of a process that only imports pointparts, measured in the same run.

    PYTHONPATH=src python benchmarks/bench_memory.py [--points 1000000 10000000] [--decompose]

``--decompose`` also decomposes the large clouds (minutes each); the bombs are the memory-bomb
cases of the test corpus (tests/corpus/hostile.py), each read through ``pointparts decompose``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _child(code: str, setup: str = "") -> tuple[float, float]:
    """Run ``setup`` then ``code`` in a fresh interpreter; return (peak MB, seconds of ``code``).

    The peak is the process's VmHWM (peak resident set of its own address space; ``ru_maxrss``
    would carry over the parent's across exec).
    """
    wrapper = (textwrap.dedent(setup).strip() + "\nimport time\nt0 = time.perf_counter()\n"
               + textwrap.dedent(code).strip() + "\nseconds = time.perf_counter() - t0\n"
               + "hwm = next(l for l in open('/proc/self/status') if l.startswith('VmHWM'))\n"
               + "print('@@', hwm.split()[1], seconds)\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    run = subprocess.run([sys.executable, "-c", wrapper], capture_output=True, text=True, env=env)
    if run.returncode != 0:
        raise RuntimeError(run.stderr)
    line = next(x for x in run.stdout.splitlines() if x.startswith("@@"))
    _, kb, seconds = line.split()
    return int(kb) / 1024, float(seconds)


_CLOUD = """
import numpy as np
from pointparts.io import PointCloudData, write_points
points = np.random.default_rng(0).normal(size=({n}, 3))
points /= np.linalg.norm(points, axis=1, keepdims=True)
write_points({path!r}, PointCloudData(points=points, normals=points.copy()), overwrite=True)
"""


def _row(label: str, peak: float, base: float, seconds: float) -> None:
    print(f"{label:<38} {peak:8.0f} {peak - base:10.0f} {seconds:8.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[1_000_000, 10_000_000])
    parser.add_argument("--decompose", action="store_true", help="also decompose the large clouds")
    args = parser.parse_args()
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}")
    base, _ = _child("import pointparts, pointparts.cli, pointparts.io")
    print(f"baseline (import pointparts): {base:.0f} MB")
    print(f"{'case':<38} {'peak MB':>8} {'over base':>10} {'seconds':>8}")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        for n in args.points:
            path = folder / f"sphere_{n}.ply"
            _child(_CLOUD.format(n=n, path=str(path)))
            peak, seconds = _child(f"read_points({str(path)!r})", "from pointparts.io import read_points")
            _row(f"read {n:,} points (PLY)", peak, base, seconds)
            if args.decompose:
                setup = "import pointparts\nfrom pointparts.io import read_points"
                code = f"d = read_points({str(path)!r})\npointparts.decompose(d.points, d.normals)"
                peak, seconds = _child(code, setup)
                _row(f"decompose {n:,} points", peak, base, seconds)
            path.unlink()
        sys.path.insert(0, str(ROOT / "tests" / "corpus"))
        from hostile import CASES

        for case in (c for c in CASES if c.kind == "bomb"):
            path = case.make(folder)
            code = f"assert main(['-q', 'decompose', {str(path)!r}, '--labels', {str(path) + '.txt'!r}]) == 1"
            peak, seconds = _child(code, "from pointparts.cli import main")
            _row(f"bomb {case.name} ({path.stat().st_size:,} B)", peak, base, seconds)


if __name__ == "__main__":
    main()
