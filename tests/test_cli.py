"""Command-line tests: main([...]) exit codes, the --labels contract, demo, python -m."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from pointparts import datasets, io
from pointparts.cli import main
from pointparts.errors import InvalidInputError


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
    assert np.array_equal(data.attributes["scalar_label"], written)
    assert "scalar_level_0" in data.attributes and data.colors is not None
    assert f"{n_parts} parts" in capsys.readouterr().out


def test_decompose_options_reach_the_method(cloud_xyz, tmp_path):
    path, shape = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--parts", "2", "--method", "fuzzy",
                 "--mode", "binary", "--graph", "knn", "--neighbors", "12", "--base-size", "1000",
                 "--seed", "3"]) == 0
    assert len(np.unique(np.loadtxt(labels))) == 2


def test_set_reaches_the_method_and_foreign_options_are_refused(cloud_xyz, tmp_path, capsys):
    from pointparts import ConvexityOptions, decompose

    path, shape = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--set", "convexity.n_samples=300",
                 "--set", "thickness_ratio=none"]) == 0
    options = ConvexityOptions(n_samples=300, thickness_ratio=None)
    expected = decompose(shape.points, shape.normals, method=options)
    assert np.array_equal(np.loadtxt(labels, dtype=np.int64), expected.labels)
    for bad, message in ((["--set", "foo=1"], "convexity has no option 'foo'"),
                         (["--set", "fuzzy.tau=1"], "fuzzy has no option 'tau'"),
                         (["--set", "fuzzy.delta=1"], "'delta' is an option of --method fuzzy"),
                         (["--method", "fuzzy", "--set", "tau=1"],
                          "'tau' is an option of --method convexity"),
                         (["--delta", "0.5"],
                          "--delta is an option of --method fuzzy, not of --method convexity"),
                         (["--mode", "binary"], "--mode is an option of --method fuzzy"),
                         (["--set", "max_parts=5"], "'max_parts' is an option of --method fuzzy"),
                         (["--set", "convexity.taus=1"], "convexity has no option 'taus'"),
                         (["--set", "convexity.tau=abc"],
                          "convexity.tau must be a number in [0, 1], got 'abc'"),
                         (["--set", "convexity.tau=2"], "convexity.tau must be a number in [0, 1], got 2.0"),
                         (["--method", "fuzzy", "--set", "average_refine=maybe"], "must be true or false"),
                         (["--fallback", "magic"], "--fallback must be one of convexity, fuzzy or none")):
        out = tmp_path / "bad.ply"
        assert main(["-q", "decompose", str(path), "-o", str(out), *bad]) == 1
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_global_options_after_the_subcommand(cloud_xyz, tmp_path, capsys):
    path, _ = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["decompose", str(path), "--labels", str(labels), "--method", "fuzzy", "--parts", "2",
                 "-q"]) == 0
    assert capsys.readouterr().err == ""  # -q after the subcommand silences the progress
    with pytest.raises(InvalidInputError):  # --debug after the subcommand shows the error itself
        main(["decompose", str(tmp_path / "nope.ply"), "--labels", str(tmp_path / "l.txt"), "--debug"])
    assert main(["-q", "decompose", str(tmp_path / "nope.ply"), "--labels", str(tmp_path / "l.txt")]) == 1


@pytest.mark.slow
def test_no_normals_ignores_the_input_normals(cloud_xyz, tmp_path):
    from pointparts import decompose

    path, shape = cloud_xyz
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--no-normals", "--method", "fuzzy",
                 "--parts", "3"]) == 0
    expected = decompose(shape.points, None, method="fuzzy", n_parts=3)
    assert np.array_equal(np.loadtxt(labels, dtype=np.int64), expected.labels)


@pytest.mark.slow
def test_demo_twice_replaces_its_outputs_and_prints_each_once(tmp_path, capsys):
    out = tmp_path / "demo"
    for _ in range(2):
        assert main(["-q", "demo", "-o", str(out)]) == 0
        printed = capsys.readouterr()
        lines = printed.out.splitlines()
        assert len(lines) == 2 and all(lines), printed.out  # no stray empty line
        written = lines[0].removeprefix("demo: wrote ").split(", ")
        assert len(written) == len(set(written)) and str(out / "demo_parts.ply") in written


def _crossing_sheets(tmp_path):
    """Two open sheets crossing at right angles: no inside, and no side that sees all of them."""
    g = np.stack(np.meshgrid(np.linspace(-1, 1, 45), np.linspace(-1, 1, 45)), -1).reshape(-1, 2)
    zeros = np.zeros(len(g))
    points = np.vstack([np.column_stack([g[:, 0], zeros, g[:, 1]]),
                        np.column_stack([zeros, g[:, 0], g[:, 1]])])
    path = tmp_path / "sheets.xyz"
    np.savetxt(path, points)
    return path


@pytest.mark.slow
def test_fallback_is_one_warning_line_that_says_why_and_q_silences_it(tmp_path, capsys):
    path = _crossing_sheets(tmp_path)
    labels = tmp_path / "labels.txt"
    assert main(["decompose", str(path), "--labels", str(labels)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(err) == 1
    assert err[0].startswith("pointparts: warning: method='convexity': the cloud does not enclose a volume")
    assert "is not a single view" in err[0] and err[0].endswith("using method='fuzzy'")
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--overwrite"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_viewpoint_flag_is_parsed_and_checked(cloud_xyz, tmp_path, capsys):
    path, shape = cloud_xyz
    with pytest.raises(SystemExit) as exc:
        main(["decompose", str(path), "--viewpoint", "1,2"])
    assert exc.value.code == 2 and "--viewpoint must be three numbers X,Y,Z" in capsys.readouterr().err
    labels = tmp_path / "labels.txt"
    assert main(["-q", "decompose", str(path), "--labels", str(labels), "--viewpoint", "0,0,9",
                 "--normals", "orient"]) == 0
    assert np.loadtxt(labels).shape == (len(shape.points),)
