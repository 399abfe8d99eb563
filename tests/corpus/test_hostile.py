"""Every case of the hostile-input corpus (tests/corpus/hostile.py) through the command line:
exit status, the exact one-line message, no traceback, nothing left on disk, bounded memory."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from pointparts import cli
from pointparts.io import read_points

sys.path.insert(0, str(Path(__file__).parent))
from hostile import CASES, OPTION_CASES, Case, obj_cube  # noqa: E402

ALL = CASES + OPTION_CASES
MEMORY_LIMIT = 200 * 2**20
_OUTPUT_FLAGS = {"-o", "--labels", "--tree", "--face-labels"}


def _argv(case: Case, path: Path, out: Path) -> list[str]:
    args = [a.replace("{out}", str(out)).replace("{path}", str(path)) for a in case.args]
    labelled = "--labels" in args or (case.status and _OUTPUT_FLAGS & set(args))
    if case.command == "decompose" and not labelled:
        args += ["--labels", str(out / "labels.txt")]
    if case.command == "decompose" and case.status == 0 and path.suffix in (".off", ".obj", ".stl"):
        args += ["--sample", "400"]
    return ["-q", case.command, str(path), *args]


def _pattern(case: Case, path: Path, out: Path) -> str:
    text = case.message if case.whole else "{path}: " + case.message
    for key, value in (("{path}", path), ("{out}", out)):
        text = text.replace(re.escape(key), re.escape(str(value))).replace(key, re.escape(str(value)))
    return "pointparts: error: " + text


def test_corpus_size():
    assert len(ALL) >= 100
    assert len({c.name for c in ALL}) == len(ALL)


@pytest.mark.parametrize("case", ALL, ids=[c.name for c in ALL])
def test_case(case, tmp_path, capsys):
    folder, out = tmp_path / "in", tmp_path / "out"
    folder.mkdir()
    out.mkdir()
    path = case.make(folder)
    before = sorted(os.listdir(folder))
    tracemalloc.start()
    try:
        status = cli.main(_argv(case, path, out))
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert status == case.status, err
    if case.status:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert re.fullmatch(_pattern(case, path, out), lines[0]), lines[0]
        assert os.listdir(out) == []
    else:
        assert err == ""
        labels = np.loadtxt(out / "labels.txt", dtype=np.int64)
        assert labels.min() == 0 and len(labels) >= 10
    assert sorted(os.listdir(folder)) == before  # no temporary file next to the input
    assert peak < MEMORY_LIMIT


def test_bombs_stay_small_in_a_fresh_process(tmp_path):
    """Every memory bomb in one fresh process: its peak resident memory (VmHWM, numpy and
    scipy included) stays under 200 MB, so no bomb allocated what its header declared."""
    bombs = [c for c in CASES if c.kind == "bomb"]
    paths = [str(c.make(tmp_path)) for c in bombs]
    code = textwrap.dedent(f"""
        from pointparts.cli import main
        statuses = [main(["-q", "decompose", p, "--labels", p + ".txt"]) for p in {paths!r}]
        hwm = next(line for line in open("/proc/self/status") if line.startswith("VmHWM"))
        print(statuses, hwm.split()[1])
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    statuses, peak_kb = run.stdout.rsplit(" ", 1)
    assert statuses == str([1] * len(bombs))
    assert int(peak_kb) * 1024 < MEMORY_LIMIT
    assert len(run.stderr.strip().splitlines()) == len(bombs)


def test_relative_obj_indices_read_as_the_cube(tmp_path):
    """``f -8 -6 -5 -7`` after eight vertices is the face 1 3 4 2: both files give the same
    12 triangles, the hand-written cube's, whose area is 6."""
    rel, pos = tmp_path / "rel.obj", tmp_path / "pos.obj"
    rel.write_bytes(obj_cube(relative=True))
    pos.write_bytes(obj_cube())
    from pointparts.io.mesh import read_obj

    a, b = read_obj(rel), read_obj(pos)
    assert a.faces.tolist() == b.faces.tolist()
    assert a.faces[:2].tolist() == [[0, 2, 3], [0, 3, 1]]
    v = a.points[a.faces]
    area = np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum() / 2
    assert area == pytest.approx(6.0)
    assert read_points(rel, sample=1000).points.min(axis=0).tolist() == pytest.approx([0, 0, 0], abs=0.05)
