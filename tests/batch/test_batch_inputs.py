"""Inputs and manifest of a batch, without a cluster: what is found, where outputs go, what resume reads."""

from __future__ import annotations

import csv
import sys

import numpy as np
import pytest

from pointparts.batch import BatchRecord, find_inputs
from pointparts.batch._inputs import output_paths
from pointparts.batch._manifest import read_manifest, write_manifest
from pointparts.errors import InvalidInputError, MissingDependencyError, PointpartsError


def _touch(root, *names):
    for name in names:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("0 0 0\n")


def test_folders_are_searched_recursively_and_mirrored(tmp_path):
    _touch(tmp_path, "scans/a/b/chair.ply", "scans/cup.off", "scans/README.md", "scans/.hidden/x.ply",
           "scans/a/.x.ply")
    found = find_inputs([tmp_path / "scans"])
    assert [str(e.name) for e in found] == ["a/b/chair", "cup"]
    assert found[0].path == (tmp_path / "scans/a/b/chair.ply").resolve()
    only_ply = find_inputs([tmp_path / "scans"], pattern="**/*.ply")
    assert [str(e.name) for e in only_ply] == ["a/b/chair"]
    assert find_inputs([tmp_path / "scans"], pattern="*") == [found[1]]


def test_lists_of_paths_plain_and_csv(tmp_path):
    _touch(tmp_path, "d/x/one.xyz", "d/y/two.pts")
    listing = tmp_path / "files.txt"
    listing.write_text("# my files\nd/x/one.xyz\n\n" + str(tmp_path / "d/y/two.pts") + "\n")
    assert [str(e.name) for e in find_inputs([listing])] == ["x/one", "y/two"]
    table = tmp_path / "runs.csv"
    with open(table, "w", newline="") as handle:
        csv.writer(handle).writerows([["status", "input"], ["failed", "d/y/two.pts"]])
    assert [e.path for e in find_inputs([table])] == [(tmp_path / "d/y/two.pts").resolve()]
    # A text point cloud is a point cloud, not a list.
    cloud = tmp_path / "cloud.xyz"
    cloud.write_text("0 0 0\n1 0 0\n")
    points = tmp_path / "points.txt"
    points.write_text("0 0 0 0 0 1\n")
    assert [str(e.name) for e in find_inputs([cloud, points])] == ["cloud", "points"]


def test_clashes_missing_inputs_and_the_output_folder(tmp_path):
    _touch(tmp_path, "in/chair.ply", "in/chair.off", "in/out/old.ply")
    with pytest.raises(InvalidInputError, match="would write the same outputs"):
        find_inputs([tmp_path / "in"])
    assert [str(e.name) for e in find_inputs([tmp_path / "in"], pattern="*.ply",
                                             out_dir=tmp_path / "in/out")] == ["chair"]
    with pytest.raises(InvalidInputError, match="must not be an input folder"):
        find_inputs([tmp_path / "in"], out_dir=tmp_path / "in")
    with pytest.raises(InvalidInputError, match="nothing.ply: no such file or folder"):
        find_inputs([tmp_path / "nothing.ply"])
    # The same file twice is one input.
    assert len(find_inputs([tmp_path / "in/chair.ply", tmp_path / "in" / "." / "chair.ply"])) == 1


def test_output_names(tmp_path):
    (entry,) = find_inputs([_make(tmp_path / "in/a/mesh.off")])
    out = output_paths(entry, tmp_path / "out", format="npz", labels=True, tree=True, face_labels=True,
                       png=True)
    assert {k: p.name for k, p in out.items()} == {
        "output": "mesh.parts.npz", "labels": "mesh.labels.txt", "tree": "mesh.tree.json",
        "face_labels": "mesh.face-labels.txt", "png": "mesh.png"}
    assert output_paths(entry, tmp_path, format=None, labels=True, tree=False, face_labels=False,
                        png=False) == {"labels": tmp_path / "mesh.labels.txt"}


def _make(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("")
    return path


def test_manifest_round_trip_and_a_row_cut_short(tmp_path):
    path = tmp_path / "pointparts-batch.csv"
    records = [BatchRecord(tmp_path / "a.ply", (tmp_path / "sub/a.parts.ply",), "done", points=10, parts=2,
                           seconds=1.5, worker="tcp://w:1", size=100, mtime_ns=7, options="abc"),
               BatchRecord(tmp_path / "b.ply", (tmp_path / "b.parts.ply",), "failed",
                           error='b.ply: bad "header", line 3', size=5, mtime_ns=8, options="abc")]
    write_manifest(path, records)
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert rows[0]["outputs"] == "sub/a.parts.ply" and rows[0]["seconds"] == "1.500"
    assert rows[1]["error"] == 'b.ply: bad "header", line 3' and rows[1]["points"] == ""
    with open(path, "a") as handle:  # a run killed while appending a row
        handle.write(f"{tmp_path / 'c.ply'},c.parts.ply,do")
    back = read_manifest(path)
    assert list(back) == [tmp_path / "a.ply", tmp_path / "b.ply"]
    assert back[tmp_path / "a.ply"] == records[0] and back[tmp_path / "b.ply"] == records[1]


def test_without_dask_one_line_names_the_extra(tmp_path, monkeypatch, capsys):
    from pointparts.cli import main

    _touch(tmp_path, "in/a.xyz")
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert main(["batch", str(tmp_path / "in"), "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err == ('pointparts: error: batch runs need Dask (dask.distributed): '
                   'pip install "pointparts[batch]"\n')
    assert not (tmp_path / "out").exists()
    from pointparts.batch._engine import require_distributed

    with pytest.raises(MissingDependencyError):
        require_distributed()


def test_refusals_before_any_work(tmp_path):
    pytest.importorskip("distributed", reason="the batch extra (dask.distributed) is not installed")
    from pointparts.batch import decompose_files

    _touch(tmp_path, "in/a.xyz")
    out = tmp_path / "out"
    for kwargs, message in (({"format": None}, "nothing to write"),
                            ({"format": "doc"}, "cannot write '.doc' files"),
                            ({"method": "kmeans"}, "method must be one of"),
                            ({"random_state": np.random.default_rng(0)}, "random_state must be an int")):
        with pytest.raises(PointpartsError, match=message):
            decompose_files([tmp_path / "in"], out, **kwargs)
    with pytest.raises(InvalidInputError, match="no input files"):
        decompose_files([tmp_path / "in"], out, pattern="*.ply")
    assert not out.exists()
