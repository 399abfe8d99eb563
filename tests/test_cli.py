"""Command-line tests: main([...]) exit codes, the --labels contract, demo, python -m."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from pointparts import datasets, io
from pointparts.cli import main


@pytest.fixture(scope="module")
def cloud_xyz(tmp_path_factory):
    shape = datasets.dumbbell(2500, random_state=2)
    path = tmp_path_factory.mktemp("in") / "dumbbell.xyz"
    np.savetxt(path, np.column_stack([shape.points, shape.normals]))
    return path, shape


def test_decompose_writes_labels_in_input_order(cloud_xyz, tmp_path, capsys):
    path, shape = cloud_xyz
    out, labels, tree = tmp_path / "out.ply", tmp_path / "labels.txt", tmp_path / "tree.json"
    argv = ["-q", "decompose", str(path), "-o", str(out), "--labels", str(labels), "--tree", str(tree)]
    assert main(argv) == 0
    written = np.loadtxt(labels, dtype=np.int64)
    assert written.shape == (len(shape.points),)
    n_parts = len(np.unique(written))
    assert n_parts >= 2
    data = io.read_points(out)
    np.testing.assert_allclose(data.points, shape.points, rtol=1e-6, atol=1e-6)
    assert np.array_equal(data.attributes["label"], written)
    assert "level_0" in data.attributes and data.colors is not None
    assert f"{n_parts} parts" in capsys.readouterr().out


def test_decompose_options_reach_the_method(cloud_xyz, tmp_path):
    path, shape = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--parts", "2", "--method", "fuzzy",
                 "--mode", "binary", "--graph", "knn", "--neighbors", "12", "--base-size", "1000",
                 "--seed", "3"]) == 0
    assert len(np.unique(np.loadtxt(labels))) == 2


def test_set_reaches_decompose_and_the_convexity_method(cloud_xyz, tmp_path, capsys):
    from pointparts.decompose import decompose

    path, shape = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--set", "convexity.n_samples=300",
                 "--set", "convexity.thickness=none", "--set", "max_parts=5"]) == 0
    expected = decompose(shape.points, shape.normals, max_parts=5,
                         convexity_options={"n_samples": 300, "thickness": None})
    assert np.array_equal(np.loadtxt(labels, dtype=np.int64), expected.labels)
    for bad, message in ((["--set", "foo=1"], "unknown option 'foo'"),
                         (["--set", "fuzzy.tau=1"], "is not NAME or convexity.NAME"),
                         (["--set", "convexity.taus=1"], "unknown option 'taus'")):
        out = tmp_path / "bad.ply"
        assert main(["-q", "decompose", str(path), "-o", str(out), *bad]) == 1
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
        assert not out.exists()


def test_missing_input_fails_cleanly(tmp_path, capsys):
    labels = tmp_path / "labels.txt"
    assert main(["decompose", str(tmp_path / "nope.ply"), "--labels", str(labels)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pointparts: error:") and "nope.ply" in err[0]
    assert not labels.exists()


def test_existing_output_is_not_overwritten(cloud_xyz, tmp_path, capsys):
    path, _ = cloud_xyz
    labels = tmp_path / "labels.txt"
    labels.write_text("keep\n")
    assert main(["-q", "decompose", str(path), "--labels", str(labels)]) == 1
    assert labels.read_text() == "keep\n"
    assert "overwrite" in capsys.readouterr().err


def test_usage_error_exits_2():
    with pytest.raises(SystemExit) as exc:
        main(["decompose"])
    assert exc.value.code == 2


def test_demo_writes_its_outputs(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["-q", "demo", "-o", str(out)]) == 0
    for name in ("demo_parts.ply", "demo_labels.txt", "demo_tree.json"):
        assert (out / name).is_file()
    n = len(io.read_points(datasets.demo_path()).points)
    assert len(np.loadtxt(out / "demo_labels.txt")) == n
    assert f"{n} points" in capsys.readouterr().out


def test_python_m_runs_the_cli():
    done = subprocess.run([sys.executable, "-m", "pointparts", "--version"], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0 and done.stdout.startswith("pointparts ")
