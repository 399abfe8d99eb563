"""Property-based fuzzing of every reader (hypothesis): random bytes and mutations of valid
files (flipped bytes, truncations, insertions, changed counts) raise nothing but the
project's errors and allocate little (the memory guard). Derandomized, with a fixed budget
of examples, so that CI runs the same cases in a few seconds."""

from __future__ import annotations

import io
import re
import sys
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis", reason="hypothesis is a test extra")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pointparts.errors import PointpartsError  # noqa: E402
from pointparts.io import (  # noqa: E402
    PointCloudData,  # noqa: E402
    las,
    mesh,
    npy,
    pcd,
    ply,
    text,
)

sys.path.insert(0, str(Path(__file__).parents[1] / "corpus"))
from hostile import obj_cube, stl_ascii, stl_binary  # noqa: E402

LIMIT = 200 * 2**20
BUDGET = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                  suppress_health_check=list(HealthCheck))


def _cloud() -> PointCloudData:
    rng = np.random.default_rng(0)
    return PointCloudData(points=rng.random((16, 3)), normals=rng.random((16, 3)) + 0.1,
                          colors=rng.integers(0, 255, (16, 3)).astype(np.uint8),
                          attributes={"k": np.arange(16, dtype=np.int32)})


def _written(writer, **kwargs) -> bytes:
    buf = io.BytesIO()
    writer(buf, _cloud(), **kwargs)
    return buf.getvalue()


def _mesh() -> PointCloudData:
    return PointCloudData(points=np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                          faces=np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))


def _off() -> bytes:
    buf = io.BytesIO()
    mesh.write_off(buf, _mesh())
    return buf.getvalue()


def _npz_mesh() -> bytes:
    buf = io.BytesIO()
    npy.write_npz(buf, _mesh())
    return buf.getvalue()


READERS = {
    "ply": (ply.read_ply, [_written(ply.write_ply), _written(ply.write_ply, text=True),
                           _written(ply.write_ply, byte_order=">")]),
    "pcd": (pcd.read_pcd, [_written(pcd.write_pcd, encoding=e)
                           for e in ("ascii", "binary", "binary_compressed")]),
    "text": (text.read_text, [_written(text.write_text)]),
    "npy": (npy.read_npy, [_written(npy.write_npy)]),
    "npz": (npy.read_npz, [_written(npy.write_npz), _npz_mesh()]),
    "off": (mesh.read_off, [_off()]),
    "obj": (mesh.read_obj, [obj_cube(), obj_cube(relative=True)]),
    "stl": (lambda f: mesh.read_trimesh(f, file_type="stl"), [stl_binary(), stl_ascii()]),
    "las": (las.read_las, [_written(las.write_las), _written(las.write_las, compress=True)]),
}


def _mutate(raw: bytes, ops: list[tuple[int, int, int]]) -> bytes:
    data = bytearray(raw)
    for kind, where, value in ops:
        if not data:
            break
        i = where % len(data)
        if kind == 0:  # flip bits
            data[i] ^= value % 255 + 1
        elif kind == 1:  # truncate
            del data[i:]
        elif kind == 2:  # insert
            data[i:i] = bytes([value % 256]) * (value % 7 + 1)
        else:  # change a count: the next run of digits becomes a huge or negative number
            m = re.compile(rb"\d+").search(bytes(data), i)
            if m:
                data[m.start():m.end()] = str([10**12, -5, 0, 2**31, 10**30][value % 5]).encode()
    return bytes(data)


def _read(name: str, raw: bytes) -> None:
    reader = READERS[name][0]
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reader(io.BytesIO(raw))
    except PointpartsError:
        pass
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < LIMIT


@pytest.mark.parametrize("name", READERS)
@BUDGET
@given(raw=st.binary(max_size=2048))
def test_random_bytes(name, raw):
    _read(name, raw)


@pytest.mark.parametrize("name", READERS)
@BUDGET
@given(data=st.data())
def test_mutated_valid_files(name, data):
    seeds = READERS[name][1]
    raw = data.draw(st.sampled_from(seeds))
    ops = data.draw(st.lists(st.tuples(st.integers(0, 3), st.integers(0, 10**6), st.integers(0, 10**6)),
                             min_size=1, max_size=4))
    _read(name, _mutate(raw, ops))


@pytest.mark.parametrize("name", READERS)
def test_valid_seeds_read(name):
    reader, seeds = READERS[name]
    for raw in seeds:
        assert reader(io.BytesIO(raw)).n_points >= 4
