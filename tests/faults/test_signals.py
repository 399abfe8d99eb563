"""Killing a run: SIGTERM behaves like SIGINT (clean exit, 143 / 130), SIGKILL of the parent
takes its worker processes with it, and in every case no process and no file is left.

The runs go through ``python -m pointparts`` in their own session, so that every process of
the run (the shortest-path workers included) can be found by its session id."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pointparts import cli, datasets

SIGNALS = {"SIGTERM": (signal.SIGTERM, 143), "SIGINT": (signal.SIGINT, 130), "SIGKILL": (signal.SIGKILL, -9)}
# the line printed (with -v) when a stage ends, so the run is inside the next stage
STAGES = {"reading": "pointparts: reading", "neighbourhood": "simplifying",
          "shortest paths": "edge distances", "clustering": "shortest paths"}


def _session(sid: int) -> list[int]:
    """Live processes of session ``sid``."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if fields[0] != "Z" and int(fields[3]) == sid:
            found.append(int(entry))
    return found


@pytest.fixture(scope="module")
def cloud(tmp_path_factory) -> Path:
    shape = datasets.dumbbell(6000, random_state=0)
    path = tmp_path_factory.mktemp("cloud") / "dumbbell.xyz"
    np.savetxt(path, np.column_stack([shape.points, shape.normals]))
    return path


def _interruptible() -> None:
    """Ctrl-C reaches the child even when the tests run as a background job (which ignores SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _kill_during(cloud: Path, out: Path, after: str, sig: int, *, workers: bool = False,
                 method: tuple[str, ...] = ("--method", "fuzzy")) -> tuple[int, str, list[int]]:
    """Run a decomposition (``method``: its arguments), send ``sig`` to it once the line ``after`` is
    printed (and, with ``workers``, once its worker processes run); return (status, stderr, processes
    left)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    env.pop("OMP_NUM_THREADS", None)
    run = subprocess.Popen([sys.executable, "-m", "pointparts", "-v", "decompose", str(cloud), *method,
                            "-o", str(out / "parts.ply"), "--labels", str(out / "labels.txt")],
                           stderr=subprocess.PIPE, text=True, env=env, start_new_session=True,
                           preexec_fn=_interruptible)
    for line in run.stderr:
        if after in line:
            break
    deadline = time.monotonic() + 30
    while workers and len(_session(run.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    if workers:
        assert len(_session(run.pid)) >= 2
    os.kill(run.pid, sig)
    err = run.stderr.read()
    status = run.wait(timeout=60)
    deadline = time.monotonic() + 5
    while _session(run.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return status, err, _session(run.pid)


@pytest.mark.slow
@pytest.mark.parametrize("name", SIGNALS)
@pytest.mark.parametrize("stage", STAGES)
def test_kill_at_every_stage(cloud, tmp_path, stage, name):
    sig, expected = SIGNALS[name]
    # Inside the shortest paths, wait for their worker processes: the stage lasts about 2 s, and
    # a test process slowed down by a loaded machine could otherwise signal a finished run.
    status, err, left = _kill_during(cloud, tmp_path, STAGES[stage], sig, workers=stage == "shortest paths")
    assert status == expected
    assert "Traceback" not in err
    assert left == []
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", [pytest.param("SIGTERM", marks=pytest.mark.slow), "SIGKILL"])
def test_kill_during_shortest_paths_leaves_no_worker(cloud, tmp_path, name):
    """The stage with worker processes: SIGTERM ends the run with 143; SIGKILL of the parent
    alone takes the workers with it (PR_SET_PDEATHSIG); nothing is left on disk."""
    sig, expected = SIGNALS[name]
    status, err, left = _kill_during(cloud, tmp_path, "edge distances", sig, workers=True)
    assert status == expected
    assert left == []
    assert os.listdir(tmp_path) == []
    if name == "SIGTERM":
        assert err.strip().splitlines()[-1] == "pointparts: terminated"


@pytest.mark.slow
@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="the samples' graph is forked on 2+ cores")
@pytest.mark.parametrize("name", ["SIGTERM", "SIGKILL"])
def test_kill_while_the_samples_graph_is_built_beside_the_grid_leaves_no_process(cloud, tmp_path, name):
    """The convexity method's forked process (the samples' graph, 2,500 samples here so that it
    lasts about a second): SIGTERM ends the run with 143, SIGKILL of the parent takes it along."""
    sig, expected = SIGNALS[name]
    status, err, left = _kill_during(cloud, tmp_path, "pointparts: neighbours:", sig, workers=True,
                                     method=("--set", "convexity.n_samples=2500"))
    assert status == expected
    assert "Traceback" not in err
    assert left == []
    assert os.listdir(tmp_path) == []


def test_sigterm_during_a_write_leaves_nothing(tmp_path, monkeypatch, capsys):
    """SIGTERM while the second output is being written: exit 143, neither output exists, no
    temporary file (the first output, already written, is withdrawn with the rest)."""
    import pointparts.io.results as results

    original = results.write_tree

    def write_tree(path, tree, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        return original(path, tree, **kwargs)

    monkeypatch.setattr("pointparts.io.write_tree", write_tree)
    shape = datasets.dumbbell(600, random_state=0)
    src = tmp_path / "in.xyz"
    np.savetxt(src, shape.points)
    out = tmp_path / "out"
    out.mkdir()
    status = cli.main(["-q", "decompose", str(src), "--labels", str(out / "l.txt"), "--tree",
                       str(out / "t.json"), "-o", str(out / "p.ply")])
    assert status == 143
    assert capsys.readouterr().err.strip() == "pointparts: terminated"
    assert os.listdir(out) == []


def test_a_failing_output_withdraws_the_others_and_keeps_old_files(tmp_path, monkeypatch, capsys):
    """With --overwrite, a failure in the last output keeps the old content of every file."""
    from pointparts.errors import FileFormatError

    def write_tree(path, tree, **kwargs):
        raise FileFormatError(f"{path}: disk full (simulated)")

    monkeypatch.setattr("pointparts.io.write_tree", write_tree)
    shape = datasets.dumbbell(600, random_state=0)
    src = tmp_path / "in.xyz"
    np.savetxt(src, shape.points)
    old = {name: f"old {name}".encode() for name in ("l.txt", "p.ply", "t.json")}
    for name, content in old.items():
        (tmp_path / name).write_bytes(content)
    status = cli.main(["-q", "decompose", str(src), "--labels", str(tmp_path / "l.txt"), "--tree",
                       str(tmp_path / "t.json"), "-o", str(tmp_path / "p.ply"), "--overwrite"])
    assert status == 1
    expected = f"pointparts: error: {tmp_path / 't.json'}: disk full (simulated)"
    assert capsys.readouterr().err.strip() == expected
    assert {name: (tmp_path / name).read_bytes() for name in old} == old
    assert sorted(os.listdir(tmp_path)) == ["in.xyz", "l.txt", "p.ply", "t.json"]
