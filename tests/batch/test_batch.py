"""Batch runs on a real Dask LocalCluster (2 worker processes): the manifest, failures, resume, labels.

Needs the ``batch`` extra (dask.distributed); skipped without it.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="the batch extra (dask.distributed) is not installed")

from pointparts import datasets  # noqa: E402
from pointparts.batch import MANIFEST_NAME, dask_client, decompose_files  # noqa: E402
from pointparts.cli import main  # noqa: E402

pytestmark = pytest.mark.slow  # real Dask clusters: CI runs them


SHAPES = ("dumbbell", "snowman", "cross", "l_shape")
N_POINTS = 200


def _write_cloud(path: Path, seed: int, n: int = N_POINTS) -> None:
    shape = datasets.make_shape(SHAPES[seed % len(SHAPES)], n_points=n, random_state=seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([shape.points, shape.normals]), fmt="%.6f")


def _manifest(out: Path) -> list[dict[str, str]]:
    with open(out / MANIFEST_NAME, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """20 clouds in a tree (18 good, 2 broken)."""
    root = tmp_path_factory.mktemp("scans")
    for i in range(18):
        _write_cloud(root / ("a" if i % 3 == 0 else "b/c" if i % 3 == 1 else ".") / f"cloud{i:02d}.xyz", i)
    (root / "b" / "truncated.ply").write_text("ply\nformat ascii 1.0\nelement vertex 50\nproperty float x\n"
                                               "property float y\nproperty float z\nend_header\n0 0 0\n1 1\n")
    (root / "a" / "junk.xyz").write_text("these are not numbers\n")
    return root


@pytest.fixture(scope="module")
def cli_run(folder, tmp_path_factory):
    """``pointparts batch FOLDER -o OUT --workers 2 --labels --tree``, run once for the module."""
    out = tmp_path_factory.mktemp("batch") / "out"
    proc = subprocess.run([sys.executable, "-m", "pointparts", "batch", str(folder), "-o", str(out),
                           "--workers", "2", "--labels", "--tree", "-q"],
                          capture_output=True, text=True, timeout=600, env=dict(os.environ))
    return proc, out


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2) as c:
        yield c


def test_folder_with_broken_files(cli_run, folder):
    proc, out = cli_run
    assert proc.returncode == 1, proc.stderr
    rows = _manifest(out)
    assert len(rows) == 20
    assert list(rows[0]) == ["input", "outputs", "status", "error", "points", "parts", "seconds", "worker",
                             "warnings", "size", "mtime_ns", "options"]
    failed = {Path(r["input"]).name: r["error"] for r in rows if r["status"] == "failed"}
    assert set(failed) == {"truncated.ply", "junk.xyz"}
    assert failed["truncated.ply"].startswith(f"{folder / 'b' / 'truncated.ply'}: ")
    assert "truncated.ply" in failed["truncated.ply"] and "\n" not in failed["truncated.ply"]
    assert failed["junk.xyz"].startswith(f"{folder / 'a' / 'junk.xyz'}: ")
    done = [r for r in rows if r["status"] == "done"]
    assert len(done) == 18
    assert all(int(r["points"]) == N_POINTS and int(r["parts"]) >= 1 and r["worker"].startswith("tcp://")
               for r in done)
    assert len({r["worker"] for r in done}) == 2  # both workers took files
    # The manifest is in input order: sorted paths of the folder.
    assert [r["input"] for r in rows] == sorted(r["input"] for r in rows)
    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == f"pointparts: error: 2 of 20 files failed (see {out / MANIFEST_NAME})"
    assert sum(line.startswith("pointparts: error: ") and "junk.xyz" in line for line in lines) == 1
    summary = rf"batch: 18 done, 0 skipped, 2 failed of 20 files in [0-9.]+ s -> {out / MANIFEST_NAME}"
    assert re.fullmatch(summary, proc.stdout.strip())


def test_outputs_mirror_the_tree_and_match_decompose(cli_run, folder, tmp_path):
    _, out = cli_run
    made = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    expected = sorted(f"{p.parent.relative_to(folder) / p.stem}.{kind}".removeprefix("./")
                      for p in folder.rglob("cloud*.xyz")
                      for kind in ("parts.ply", "labels.txt", "tree.json"))
    assert made == sorted([*expected, MANIFEST_NAME])  # nothing for the broken files, no leftovers
    for name in ("cloud00", "b/c/cloud04", "cloud08"):
        source = next(folder.rglob(f"{Path(name).name}.xyz"))
        labels = tmp_path / f"{Path(name).name}.txt"
        assert main(["-q", "decompose", str(source), "--labels", str(labels)]) == 0
        batch = out / source.relative_to(folder).with_suffix(".labels.txt")
        assert np.array_equal(np.loadtxt(batch, dtype=np.int64), np.loadtxt(labels, dtype=np.int64))


def test_a_manifest_needs_resume_or_overwrite(cli_run, folder, capsys):
    _, out = cli_run
    assert main(["-q", "batch", str(folder), "-o", str(out)]) == 1
    assert capsys.readouterr().err == (f"pointparts: error: {out / MANIFEST_NAME}: exists; use --resume "
                                       "to go on with that run or --overwrite to redo it\n")


def test_resume_redoes_only_what_is_missing_and_what_changed(client, tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    for i in range(6):
        _write_cloud(src / f"s{i}.xyz", i)
    first = decompose_files([src], out, client=client, labels=True, method="fuzzy")
    assert [r.status for r in first] == ["done"] * 6
    labels = {r.input.name: np.loadtxt(r.outputs[1]) for r in first}
    # A run killed half-way: 3 rows written; s3 wrote its outputs but not its row; s4, s5 nothing.
    rows = _manifest(out)
    kept = rows[:3]
    assert [Path(r["input"]).name for r in kept] == ["s0.xyz", "s1.xyz", "s2.xyz"]
    with open(out / MANIFEST_NAME, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(kept)
    for name in ("s4", "s5"):
        for path in out.glob(f"{name}.*"):
            path.unlink()
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("s[012].*")}

    second = decompose_files([src], out, client=client, labels=True, method="fuzzy", resume=True)
    assert [r.status for r in second] == ["skipped"] * 3 + ["done"] * 3
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("s[012].*")} == before
    assert all(np.array_equal(np.loadtxt(r.outputs[1]), labels[r.input.name]) for r in second)
    assert [r["status"] for r in _manifest(out)] == ["skipped"] * 3 + ["done"] * 3

    time.sleep(0.01)
    _write_cloud(src / "s1.xyz", 11, n=150)  # a changed input is redone
    third = decompose_files([src], out, client=client, labels=True, method="fuzzy", resume=True)
    assert [r.status for r in third] == ["skipped", "done"] + ["skipped"] * 4
    assert len(np.loadtxt(third[1].outputs[1])) == 150
    # Other options are another run: all redone.
    fourth = decompose_files([src], out, client=client, labels=True, method="fuzzy", resume=True, n_parts=2)
    assert [r.status for r in fourth] == ["done"] * 6
    assert all(r.parts == 2 for r in fourth)


def test_the_methods_own_processes_stay_off_in_a_worker(client):
    """geodesic_distances with n_jobs=2 inside a (daemonic) Dask worker: serial, not a crash."""
    from scipy.sparse import csr_array

    from pointparts.graph.geodesic import geodesic_distances

    n = 2500
    chain = csr_array((np.ones(n - 1), (np.arange(n - 1), np.arange(1, n))), shape=(n, n))
    dist = client.submit(geodesic_distances, chain, n_jobs=2, dtype=np.float64, pure=False).result()
    assert dist[0, n - 1] == n - 1 and dist[n - 1, 0] == n - 1 and dist[10, 4] == 6


def _omp_threads():
    return os.environ.get("OMP_NUM_THREADS")


def test_a_local_cluster_leaves_the_environment_as_it_was():
    """Dask writes its workers' settings into the starting process's environment; we undo it."""
    before = dict(os.environ)
    with dask_client(workers=1) as c:
        assert set(c.run(_omp_threads).values()) == {"1"}
    assert dict(os.environ) == before


def _worker_threads():
    import dask

    from pointparts._validation import query_threads

    return (query_threads(), dask.config.get("distributed.worker.profile.enabled"),
            os.environ.get("MALLOC_TRIM_THRESHOLD_"))


def test_a_worker_queries_on_one_thread_without_the_profiler(client, monkeypatch):
    """Two workers on two cores: each k-d query on one thread (OMP_NUM_THREADS=1, which Dask
    sets in its workers), no statistical profiler, and glibc's own malloc thresholds (not Dask's
    MALLOC_TRIM_THRESHOLD_); outside a worker every core."""
    assert "MALLOC_TRIM_THRESHOLD_" not in os.environ
    assert set(client.run(_worker_threads).values()) == {(1, False, None)}
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert _worker_threads()[0] == -1
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert _worker_threads()[0] == 3


@pytest.mark.slow
def test_ctrl_c_leaves_no_partial_output_and_resume_finishes(folder, tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "pointparts", "batch", str(folder), "-o", str(out), "--workers", "2",
               "--labels", "-q"]
    # Ctrl-C reaches the child even when the tests run as a background job (which ignores SIGINT).
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / MANIFEST_NAME).exists() and len(_manifest(out)) >= 5:
            break
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C at a terminal reaches the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    rows = _manifest(out)
    assert 5 <= len(rows) < 20
    # No partial file and no staging folder: every file there is a finished output.
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    done = {Path(r["input"]).stem for r in rows if r["status"] == "done"}
    written = {p.name.removesuffix(".parts.ply") for p in out.rglob("*.parts.ply")}
    assert written >= done and len(written - done) <= 2  # at most one file per worker without its row
    proc = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 1
    assert f"batch: {18 - len(done)} done, {len(done)} skipped, 2 failed of 20 files" in proc.stdout
    statuses = {Path(r["input"]).stem: r["status"] for r in _manifest(out)}
    assert len(statuses) == 20 and all(statuses[name] == "skipped" for name in done)


@pytest.mark.slow
def test_a_worker_that_dies_fails_its_file_and_the_rest_go_on(client, tmp_path):
    src = tmp_path / "in"
    _write_cloud(src / "a_big.xyz", 0, n=100_000)  # about a second's work on a fast machine
    for i in range(4):
        _write_cloud(src / f"small{i}.xyz", i)
    pids = client.run(os.getpid)

    def kill_the_big_one() -> None:
        for _ in range(600):
            for address, keys in client.processing().items():
                if any(str(k).endswith("-0") for k in keys):
                    time.sleep(0.3)  # inside its work (30,000 points were done within 1 s here)
                    os.kill(pids[address], signal.SIGKILL)
                    return
            time.sleep(0.1)

    killer = threading.Thread(target=kill_the_big_one)
    killer.start()
    records = decompose_files([src], tmp_path / "out", client=client, labels=True)
    killer.join()
    assert [r.status for r in records] == ["failed"] + ["done"] * 4
    assert "its worker died or was lost (KilledWorker" in records[0].error
    assert not list((tmp_path / "out").glob("a_big*")) and not list((tmp_path / "out").glob(".*"))
    client.wait_for_workers(2, timeout=120)  # the nanny restarted it
    shutil.rmtree(tmp_path / "out")
