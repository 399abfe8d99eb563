"""Tests of pointparts.evaluation.psb on tiny hand-made benchmark folders, plus a psb-dev smoke test."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from pointparts import FuzzyOptions
from pointparts.cli import main
from pointparts.errors import FileFormatError, InvalidInputError
from pointparts.evaluation import CutDiscrepancy, rand_index_error, segmentation_scores
from pointparts.evaluation.psb import (
    METRICS,
    evaluate_model,
    find_models,
    read_off,
    read_seg,
    run_benchmark,
)
from pointparts.io import PointCloudData, face_labels
from pointparts.sampling import face_normals, sample_surface

REPO = Path(__file__).resolve().parents[2]
PSB = Path(os.environ.get("POINTPARTS_PSB", REPO.parent / "shared" / "data" / "psb-dev"))


def write_off(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = ["OFF", f"{len(vertices)} {len(faces)} 0"]
    lines += [" ".join(f"{x:.9g}" for x in v) for v in vertices]
    lines += ["3 " + " ".join(str(i) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")


def box(extents: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.creation.box(extents=extents)
    v, f = mesh.vertices, mesh.faces
    for _ in range(3):
        v, f = trimesh.remesh.subdivide(v, f)
    return np.asarray(v, dtype=float), np.asarray(f, dtype=np.int64)


def make_folder(root: Path, *, layout: str = "flat", tsv: bool = True) -> dict[str, dict]:
    """Two boxes: model 1 (2 x 1 x 1, people cut it at x = 0, x = 0 again, and x = 0.5),
    model 2 (1 x 1 x 3, people cut it at z = 0 and into three at z = -0.75, 0.75)."""
    (root / "off").mkdir(parents=True)
    models = {}
    for model_id, extents, cuts in (("1", (2, 1, 1), [(0, [0.0]), (0, [0.0]), (0, [0.5])]),
                                    ("2", (1, 1, 3), [(2, [0.0]), (2, [-0.75, 0.75])])):
        v, f = box(extents)
        write_off(root / "off" / f"{model_id}.off", v, f)
        centroid = v[f].mean(axis=1)
        seg_dir = root / "seg" / model_id if layout == "flat" else root / "seg" / "Benchmark" / model_id
        seg_dir.mkdir(parents=True)
        segs = []
        for k, (axis, at) in enumerate(cuts):
            labels = np.digitize(centroid[:, axis], at)
            (seg_dir / f"{model_id}_{k}.seg").write_text("\n".join(map(str, labels)) + "\n")
            segs.append(labels)
        models[model_id] = {"vertices": v, "faces": f, "segs": segs}
    if tsv:
        (root / "models.tsv").write_text("id\tcategory\tsegments_by_model\n1\tslab\t2\n2\ttower\t3\n")
    return models


def constant_method(points, normals, *, n_parts, random_state, **options):
    return np.zeros(len(points), dtype=np.int64)


def quantile_method(points, normals, *, n_parts, random_state, axis=0):
    """n_parts (2 if None) slabs of equal point count along ``axis``."""
    k = 2 if n_parts is None else n_parts
    edges = np.quantile(points[:, axis], np.linspace(0, 1, k + 1)[1:-1])
    return np.digitize(points[:, axis], edges)


def test_find_models_flat_and_benchmark_layouts(tmp_path):
    make_folder(tmp_path / "a")
    make_folder(tmp_path / "b", layout="benchmark", tsv=False)
    a = find_models(tmp_path / "a")
    assert [(m.id, m.category, m.count, len(m.segmentations)) for m in a] == [("1", "slab", 2, 3),
                                                                               ("2", "tower", 3, 2)]
    assert [p.name for p in a[0].segmentations] == ["1_0.seg", "1_1.seg", "1_2.seg"]
    b = find_models(tmp_path / "b", ids=[2])
    # no models.tsv: the benchmark's numbering gives the category, no count
    assert [(m.id, m.category, m.count) for m in b] == [("2", "human", None)]


def test_find_models_counts_file_overrides(tmp_path):
    make_folder(tmp_path)
    counts = tmp_path / "nSeg-ByModel.txt"
    counts.write_text("4\n7\n")
    assert [m.count for m in find_models(tmp_path, counts=counts)] == [4, 7]


def test_find_models_errors(tmp_path):
    with pytest.raises(FileFormatError, match="no off/ subfolder"):
        find_models(tmp_path)
    make_folder(tmp_path)
    with pytest.raises(FileFormatError, match="no such mesh for model '9'"):
        find_models(tmp_path, ids=["9"])
    (tmp_path / "off" / "3.off").write_text((tmp_path / "off" / "1.off").read_text())
    with pytest.raises(FileFormatError, match="no human segmentation for model '3'"):
        find_models(tmp_path, ids=["3"])
    assert [m.id for m in find_models(tmp_path)] == ["1", "2"]  # skipped when not asked for
    (tmp_path / "models.tsv").write_text("id\tcategory\tsegments_by_model\n1\tslab\tmany\n")
    with pytest.raises(FileFormatError, match=r"models.tsv: line 2: segments_by_model must be an integer"):
        find_models(tmp_path)
    (tmp_path / "models.tsv").write_text("model\tcount\n")
    with pytest.raises(FileFormatError, match="expected a header line"):
        find_models(tmp_path)
    (tmp_path / "models.tsv").unlink()
    bad = tmp_path / "counts.txt"
    bad.write_text("2\nthree\n")
    with pytest.raises(FileFormatError, match="counts.txt: line 2 must hold an integer"):
        find_models(tmp_path, counts=bad)


def test_read_off_and_seg(tmp_path):
    models = make_folder(tmp_path)
    v, f = read_off(tmp_path / "off" / "1.off")
    np.testing.assert_allclose(v, models["1"]["vertices"], rtol=0, atol=1e-8)
    np.testing.assert_array_equal(f, models["1"]["faces"])
    seg = read_seg(tmp_path / "seg" / "1" / "1_2.seg", len(f))
    np.testing.assert_array_equal(seg, models["1"]["segs"][2])
    with pytest.raises(FileFormatError, match=r"1_2.seg: .* labels for a mesh of 5 faces"):
        read_seg(tmp_path / "seg" / "1" / "1_2.seg", 5)
    bad = tmp_path / "bad.seg"
    bad.write_text("0\nx\n")
    with pytest.raises(FileFormatError, match="bad.seg: not a segmentation"):
        read_seg(bad)
    for name, text in (("trunc.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n"), ("junk.off", "garbage\n"),
                       ("index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"),
                       ("empty.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n")):
        (tmp_path / name).write_text(text)
        with pytest.raises(FileFormatError, match=f"{name}: "):
            read_off(tmp_path / name)


def _by_side(points, normals, **kwargs):
    return (points[:, 0] > 0).astype(np.int64)


def test_benchmark_scores_the_face_labels_users_get(tmp_path):
    """The benchmark labels faces by the rule of --face-labels: the majority of the samples on each face."""
    make_folder(tmp_path)
    model = find_models(tmp_path, ids=["1"])[0]
    v, f = read_off(model.mesh)
    scores = evaluate_model(model, n_points=500, method=_by_side)
    sample = sample_surface(v, f, 500, random_state=0)
    mesh = PointCloudData(sample.points, faces=f, face_index=sample.face_index, vertices=v)
    np.testing.assert_array_equal(scores.face_labels, face_labels(mesh, _by_side(sample.points, None)))


def test_evaluate_model_scores_against_every_person(tmp_path):
    data = make_folder(tmp_path)
    model = find_models(tmp_path, ids=["1"])[0]
    v, f, segs = data["1"]["vertices"], data["1"]["faces"], data["1"]["segs"]
    _, area = face_normals(v, f)

    one = evaluate_model(model, n_points=500, method=constant_method)
    assert one.n_parts == 1 and one.target_parts is None and one.n_faces == len(f)
    # one region against each person's two regions, area-weighted, averaged over the 3 people
    expected = np.mean([rand_index_error(np.zeros(len(f)), s, weights=area) for s in segs])
    assert one.method["ri"] == pytest.approx(expected, rel=1e-12)
    assert one.method["rm"] == 0.0  # a coarser segmentation misses nothing
    assert math.isnan(one.method["cd"])  # no cut: undefined
    np.testing.assert_array_equal(one.face_labels, 0)

    # the human row: each person against the two others, then the mean over people
    cd = CutDiscrepancy.from_mesh(v, f)
    rows = []
    for i in range(3):
        others = [dict(segmentation_scores(segs[i], segs[j], weights=area), cd=cd(segs[i], segs[j]))
                  for j in range(3) if j != i]
        rows.append({k: np.mean([o[k] for o in others]) for k in METRICS})
    for key in METRICS:
        assert one.human[key] == pytest.approx(np.mean([r[key] for r in rows]), rel=1e-9, abs=1e-12)
    assert one.human["ri"] > 0  # person 2 cut elsewhere

    # the method's output reaches the faces: two slabs split at the median x ~ 0 agree with people 0, 1
    two = evaluate_model(model, n_points=4000, parts="bymodel", method=quantile_method)
    assert two.target_parts == 2 and two.n_parts == 2
    assert two.method["ri"] < one.method["ri"]
    by_faces = evaluate_model(model, n_points=4000, parts=2, weighting="faces", method=quantile_method)
    np.testing.assert_array_equal(by_faces.face_labels, two.face_labels)
    face_ri = np.mean([rand_index_error(two.face_labels, s) for s in segs])
    assert by_faces.method["ri"] == pytest.approx(face_ri, rel=1e-12)


def test_evaluate_model_options(tmp_path):
    make_folder(tmp_path, tsv=False)
    model = find_models(tmp_path, ids=["2"])[0]
    with pytest.raises(InvalidInputError, match="model 2 has no target segment count"):
        evaluate_model(model, parts="bymodel", method=quantile_method)
    three = evaluate_model(model, n_points=3000, parts=3, method=quantile_method,
                           method_options={"axis": 2})
    assert three.n_parts == 3
    # sampling and method share the seed: the same call gives the same labels
    again = evaluate_model(model, n_points=3000, parts=3, method=quantile_method, method_options={"axis": 2})
    np.testing.assert_array_equal(three.face_labels, again.face_labels)
    with pytest.raises(InvalidInputError, match="weighting must be one of"):
        evaluate_model(model, weighting="volume", method=quantile_method)

    def wrong_length(points, normals, **kwargs):
        return np.zeros(3)

    with pytest.raises(InvalidInputError, match=r"labels of shape \(3,\) for 200 points"):
        evaluate_model(model, n_points=200, method=wrong_length)


def test_run_benchmark_means_report_and_jobs(tmp_path):
    make_folder(tmp_path / "data")
    result = run_benchmark(tmp_path / "data", n_points=2000, parts="bymodel", method=quantile_method)
    assert [m.target_parts for m in result.models] == [2, 3]
    for key in METRICS:
        values = [m.method[key] for m in result.models]
        assert result.mean()[key] == pytest.approx(np.nanmean(values), rel=1e-12)
    assert result.categories() == ["slab", "tower"]
    assert result.mean(category="tower")["ri"] == result.models[1].method["ri"]

    parallel = run_benchmark(tmp_path / "data", n_points=2000, parts="bymodel", method=quantile_method,
                             jobs=2)
    for a, b in zip(result.models, parallel.models, strict=True):
        np.testing.assert_array_equal(a.face_labels, b.face_labels)
        assert a.method == b.method

    csv_path, md_path = result.write_report(tmp_path / "report")
    with open(csv_path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["id"] for r in rows] == ["1", "2"]
    assert {"ri", "cd", "human_ri", "parts", "target_parts"} <= set(rows[0])
    assert float(rows[0]["ri"]) == pytest.approx(result.models[0].method["ri"], abs=1e-6)
    text = md_path.read_text()
    assert "human vs human" in text and "| tower | 1 |" in text and "parts: bymodel" in text
    assert "| quantile_method | 2 |" in text  # a given method is named after its callable
    with pytest.raises(FileExistsError, match="use --overwrite"):
        result.write_report(tmp_path / "report")
    result.write_report(tmp_path / "report", overwrite=True)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"parts": "some"}, "parts must be 'auto', 'bymodel' or a positive integer, got 'some'"),
    ({"parts": "-3"}, "parts must be 'auto', 'bymodel' or a positive integer"),
    ({"parts": 0}, "parts must be at least 1"),
    ({"jobs": 0}, "jobs must be at least 1"),
    ({"weighting": "volume"}, "weighting must be one of"),
])
def test_run_benchmark_bad_options(tmp_path, kwargs, match):
    make_folder(tmp_path)
    with pytest.raises(InvalidInputError, match=match):
        run_benchmark(tmp_path, method=quantile_method, **kwargs)


def test_cli_benchmark(tmp_path, capsys):
    make_folder(tmp_path / "data")
    args = ["-q", "benchmark", str(tmp_path / "data"), "--points", "1500", "--method", "fuzzy",
            "--base-size", "400",
            "--parts", "bymodel", "--report", str(tmp_path / "out")]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "human vs human" in out and "over 2 models" in out
    assert (tmp_path / "out" / "models.csv").is_file() and (tmp_path / "out" / "report.md").is_file()
    assert main(args) == 1  # the report exists and --overwrite is missing
    assert "use --overwrite" in capsys.readouterr().err
    assert main(["benchmark", str(tmp_path / "missing")]) == 1
    assert "no off/ subfolder" in capsys.readouterr().err
    assert main(["benchmark", str(tmp_path / "data"), "--set", "oops"]) == 1
    assert "--set takes [METHOD.]NAME=VALUE" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.psb
def test_psb_smoke():
    if not (PSB / "off").is_dir():
        pytest.skip(f"psb-dev data not found at {PSB} (set POINTPARTS_PSB to the benchmark folder)")
    result = run_benchmark(PSB, ids=["343", "243"], n_points=3000, parts="bymodel",
                           method_options={"method": FuzzyOptions(base_size=1000)})
    assert [m.model.category for m in result.models] == ["bearing", "bird"]
    for m in result.models:
        assert m.n_parts >= 2 and m.target_parts == m.model.count
        assert all(0.0 <= m.method[k] <= 1.0 for k in ("ri", "rm", "rf", "hd", "gce", "lce"))
        assert 0.0 <= m.human["ri"] < 0.3
    # the method is worse than people but far from the worst labelling
    assert result.mean("human")["ri"] < result.mean()["ri"] < 0.5
