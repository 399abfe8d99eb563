"""LZF speed: liblzf through python-neo-lzf against the pure-Python fallback, on PCD data.

Run: ``python benchmarks/bench_lzf.py [--points 100000]``. The data is what a
``binary_compressed`` PCD of the demo-like cloud holds (float32 x y z nx ny nz and a uint32
label, field by field); both codecs compress it and decompress each other's streams, and the
script prints MB/s of each and the binding's speed as a multiple of the fallback's, measured
in the same process on the same machine.
"""

from __future__ import annotations

import argparse
import platform
import time

from pointparts import datasets
from pointparts.io import _lzf


def _rate(fn, *args, size: int) -> float:
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - start)
    return size / best / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000)
    args = parser.parse_args()
    shape = datasets.dumbbell(args.points, random_state=0)
    fields = [shape.points[:, i].astype("<f4") for i in range(3)]
    fields += [shape.normals[:, i].astype("<f4") for i in range(3)]
    fields.append(shape.labels.astype("<u4"))
    plain = b"".join(f.tobytes() for f in fields)
    n = len(plain)
    print(f"machine: {platform.node()} {platform.machine()}, python {platform.python_version()}; "
          f"{args.points:,} points, {n / 1e6:.1f} MB")
    py_stream = _lzf.py_compress(plain)
    py_c, py_d = _rate(_lzf.py_compress, plain, size=n), _rate(_lzf.py_decompress, py_stream, n, size=n)
    print(f"pure Python: compress {py_c:.2f} MB/s, decompress {py_d:.2f} MB/s, "
          f"ratio {len(py_stream) / n:.3f}")
    if _lzf._binding is None:
        print("python-neo-lzf is not installed (pip install 'pointparts[pcd]'): only the fallback runs")
        return
    c_stream = _lzf.compress(plain)
    assert _lzf.py_decompress(c_stream, n) == plain and _lzf.decompress(py_stream, n) == plain
    c_rate = _rate(_lzf.compress, plain, size=n)
    d_rate = _rate(_lzf.decompress, c_stream, n, size=n)
    print(f"liblzf:      compress {c_rate:.1f} MB/s, decompress {d_rate:.1f} MB/s, "
          f"ratio {len(c_stream) / n:.3f}")
    print(f"liblzf / pure Python: compress x{c_rate / py_c:.0f}, decompress x{d_rate / py_d:.0f}")


if __name__ == "__main__":
    main()
