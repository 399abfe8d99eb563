"""Princeton Segmentation Benchmark runs: sample each mesh, decompose, score against people.

A benchmark folder has the layout of the Princeton Segmentation Benchmark's ``data/`` folder
(Chen, Golovinskiy and Funkhouser 2009):

- ``off/<id>.off``: the triangle mesh;
- ``seg/<id>/<id>_<k>.seg`` or ``seg/Benchmark/<id>/<id>_<k>.seg``: human segmentations, one
  integer label per face and line, in face order;
- optional ``models.tsv``: tab-separated ``id``, ``category``, ``segments_by_model`` (the
  segment count most people chose). Without it, categories follow the benchmark's numbering
  (20 models per category) and counts may come from a ``--counts`` file such as the
  benchmark's ``nSeg-ByModel.txt`` (line i holds model i's count).

For every model, :func:`evaluate_model` samples points on the surface (area-weighted, seeded,
with the face normals or without normals), runs :func:`pointparts.decompose`, gives each face
the most frequent label of the samples on it (the rule of ``--face-labels``,
:func:`pointparts.io.face_labels`; a face without samples takes the sample nearest its
centroid), and scores that labelling
against every human segmentation with the metrics of :mod:`pointparts.evaluation` (face
areas as weights by default); the scores are averaged per model. It also scores every human
segmentation against the other people's segmentations of the same model (the
"human" row). :func:`run_benchmark` does this for a set of models, in parallel if asked, and
returns a :class:`BenchmarkResult` that averages over models and per category and writes the
per-model CSV and a Markdown report.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._validation import check_int, check_option
from ..errors import FileFormatError, InvalidInputError
from ..io._data import PointCloudData
from ..io.results import face_labels
from ..sampling import face_normals, sample_surface
from .metrics import CutDiscrepancy, segmentation_scores
from .scan import ScanSettings, evaluate_scan, random_viewpoint, spoil_normals

__all__ = [
    "METRICS",
    "BenchmarkModel",
    "BenchmarkResult",
    "ModelScores",
    "evaluate_model",
    "find_models",
    "read_off",
    "read_seg",
    "run_benchmark",
]

log = logging.getLogger(__name__)

METRICS = ("ri", "rm", "rf", "hd", "gce", "lce", "cd")
"""Metric keys, in report order: Rand Index error, Hamming missing / false-alarm rate and
distance, global / local consistency error, cut discrepancy."""

METRIC_NAMES = {
    "ri": "Rand Index err.",
    "rm": "Hamming Rm",
    "rf": "Hamming Rf",
    "hd": "Hamming",
    "gce": "GCE",
    "lce": "LCE",
    "cd": "Cut discr.",
}

_SHORT = {"ri": "RI", "rm": "Rm", "rf": "Rf", "hd": "HD", "gce": "GCE", "lce": "LCE", "cd": "CD"}

# The benchmark numbers its 380 models 1..400 in blocks of 20 per category (261-280 is empty).
PSB_CATEGORIES = (
    "human", "cup", "glasses", "airplane", "ant", "chair", "octopus", "table", "teddy", "hand",
    "plier", "fish", "bird", "", "armadillo", "bust", "mech", "bearing", "vase", "fourleg",
)


@dataclass(frozen=True)
class BenchmarkModel:
    """One model of a benchmark folder.

    Attributes
    ----------
    id : str
        Model id (the OFF file's stem).
    category : str
        Category name ("" when unknown).
    count : int or None
        The benchmark's "ByModel" segment count, if known.
    mesh : Path
        The OFF file.
    segmentations : tuple of Path
        The human segmentations (``.seg`` files), in order of their number.
    """

    id: str
    category: str
    count: int | None
    mesh: Path
    segmentations: tuple[Path, ...]


def _numeric_key(text: str) -> tuple[int, int | str]:
    return (0, int(text)) if text.isdigit() else (1, text)


def _read_models_tsv(path: Path) -> dict[str, tuple[str, int | None]]:
    table: dict[str, tuple[str, int | None]] = {}
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle, delimiter="\t"))
    if not rows or [c.strip() for c in rows[0][:2]] != ["id", "category"]:
        msg = f"{path}: expected a header line 'id<TAB>category<TAB>segments_by_model'"
        raise FileFormatError(msg)
    for line, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) < 2:
            msg = f"{path}: line {line} has {len(row)} field(s), expected id, category and count"
            raise FileFormatError(msg)
        count = None
        if len(row) > 2 and row[2].strip():
            try:
                count = int(row[2])
            except ValueError:
                msg = f"{path}: line {line}: segments_by_model must be an integer, got {row[2]!r}"
                raise FileFormatError(msg) from None
        table[row[0].strip()] = (row[1].strip(), count)
    return table


def _read_counts(path: Path) -> dict[str, int]:
    counts = {}
    with open(path, encoding="utf-8") as handle:
        for line, text in enumerate(handle, start=1):
            if not text.strip():
                continue
            try:
                counts[str(line)] = int(text.split()[0])
            except ValueError:
                msg = f"{path}: line {line} must hold an integer segment count, got {text.strip()!r}"
                raise FileFormatError(msg) from None
    return counts


def find_models(
    data: str | os.PathLike,
    *,
    ids: Sequence[str | int] | None = None,
    counts: str | os.PathLike | None = None,
) -> list[BenchmarkModel]:
    """The models of a benchmark folder that have a mesh and at least one human segmentation.

    Parameters
    ----------
    data : path
        Folder with ``off/`` and ``seg/`` (see the module docstring).
    ids : sequence of str or int, default=None
        Only these models, in this order; None takes every model, by numeric id.
    counts : path, default=None
        File whose line i holds model i's target segment count (the benchmark's
        ``nSeg-ByModel.txt``); it overrides ``models.tsv``.

    Returns
    -------
    list of BenchmarkModel

    Raises
    ------
    FileFormatError
        If the folder lacks ``off/``, a requested id has no mesh or no segmentation, or
        ``models.tsv`` / the counts file is malformed.

    Examples
    --------
    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> (root / "off").mkdir(); (root / "seg" / "7").mkdir(parents=True)
    >>> _ = (root / "off" / "7.off").write_text("OFF\\n3 1 0\\n0 0 0\\n1 0 0\\n0 1 0\\n3 0 1 2\\n")
    >>> _ = (root / "seg" / "7" / "7_0.seg").write_text("0\\n")
    >>> [(m.id, m.category, len(m.segmentations)) for m in find_models(root)]
    [('7', 'human', 1)]
    """
    root = Path(data)
    off_dir = root / "off"
    if not off_dir.is_dir():
        msg = f"{root}: not a benchmark folder (no off/ subfolder)"
        raise FileFormatError(msg)
    info = _read_models_tsv(root / "models.tsv") if (root / "models.tsv").is_file() else {}
    count_file = _read_counts(Path(counts)) if counts is not None else {}
    available = sorted((p.stem for p in off_dir.glob("*.off")), key=_numeric_key)
    wanted = available if ids is None else [str(i) for i in ids]
    models = []
    for model_id in wanted:
        mesh = off_dir / f"{model_id}.off"
        if not mesh.is_file():
            msg = f"{mesh}: no such mesh for model {model_id!r}"
            raise FileFormatError(msg)
        seg_dir = next((d for d in (root / "seg" / model_id, root / "seg" / "Benchmark" / model_id)
                        if d.is_dir()), None)
        segs = () if seg_dir is None else tuple(sorted(seg_dir.glob(f"{model_id}_*.seg"),
                                                       key=lambda p: _numeric_key(p.stem.rsplit("_", 1)[-1])))
        if not segs:
            if ids is not None:
                msg = f"{root / 'seg'}: no human segmentation for model {model_id!r}"
                raise FileFormatError(msg)
            log.warning("model %s has no human segmentation; skipped", model_id)
            continue
        category, count = info.get(model_id, ("", None))
        if not category and model_id.isdigit() and 1 <= int(model_id) <= 20 * len(PSB_CATEGORIES):
            category = PSB_CATEGORIES[(int(model_id) - 1) // 20]
        count = count_file.get(model_id, count)
        models.append(BenchmarkModel(model_id, category, count, mesh, segs))
    return models


def read_off(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh from an OFF file (with trimesh, vertices and faces unchanged).

    Parameters
    ----------
    path : path

    Returns
    -------
    vertices : (v, 3) float64
    faces : (f, 3) int64

    Raises
    ------
    FileFormatError
        If the file is not a readable OFF mesh with at least one triangle.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "t.off"
    >>> _ = path.write_text("OFF\\n3 1 0\\n0 0 0\\n1 0 0\\n0 1 0\\n3 0 1 2\\n")
    >>> v, f = read_off(path)
    >>> v.shape, f.tolist()
    ((3, 3), [[0, 1, 2]])
    """
    import trimesh

    path = Path(path)
    try:
        mesh = trimesh.load(path, file_type="off", process=False, force="mesh")
    except (ValueError, IndexError, TypeError, KeyError) as exc:
        msg = f"{path}: not a readable OFF mesh: {exc}"
        raise FileFormatError(msg) from None
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64)
    if faces.ndim != 2 or faces.shape[0] == 0 or faces.shape[1] != 3:
        msg = f"{path}: the OFF mesh has no triangles"
        raise FileFormatError(msg)
    if not np.isfinite(vertices).all():
        msg = f"{path}: the OFF mesh has non-finite vertex coordinates"
        raise FileFormatError(msg)
    return vertices, faces


def read_seg(path: str | os.PathLike, n_faces: int | None = None) -> np.ndarray:
    """Read a benchmark segmentation: one integer label per line, in face order.

    Parameters
    ----------
    path : path
    n_faces : int, default=None
        Expected number of labels (the mesh's face count); None accepts any.

    Returns
    -------
    (f,) int64

    Raises
    ------
    FileFormatError
        If a line is not an integer or the count differs from ``n_faces``.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "m_0.seg"
    >>> _ = path.write_text("0\\n0\\n1\\n")
    >>> read_seg(path, 3).tolist()
    [0, 0, 1]
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8").split()
    try:
        labels = np.array([int(t) for t in text], dtype=np.int64)
    except ValueError as exc:
        msg = f"{path}: not a segmentation (one integer label per line): {exc}"
        raise FileFormatError(msg) from None
    if n_faces is not None and labels.size != n_faces:
        msg = f"{path}: {labels.size} labels for a mesh of {n_faces} faces"
        raise FileFormatError(msg)
    return labels


@dataclass
class ModelScores:
    """Scores of one model.

    Attributes
    ----------
    model : BenchmarkModel
    n_faces, n_points : int
    n_parts : int
        Parts found by the method (on the faces).
    target_parts : int or None
        Part count asked of the method (None for ``auto``).
    method : dict
        Mean over the human segmentations of each metric of :data:`METRICS`.
    human : dict
        Mean over ordered pairs of different people of each metric (NaN with one person).
    seconds : float
        Time of sampling plus decomposition.
    face_labels : (f,) int64
        The method's labels on the faces.
    """

    model: BenchmarkModel
    n_faces: int
    n_points: int
    n_parts: int
    target_parts: int | None
    method: dict[str, float]
    human: dict[str, float]
    seconds: float
    face_labels: np.ndarray = field(repr=False)


def _mean_scores(rows: list[dict[str, float]]) -> dict[str, float]:
    out = {}
    for key in METRICS:
        values = np.array([r[key] for r in rows], dtype=float)
        values = values[np.isfinite(values)]
        out[key] = float(values.mean()) if values.size else float("nan")
    return out


@dataclass(frozen=True)
class _Labelling:
    """A face labelling prepared once for many comparisons: codes 0..k-1 and its cut."""

    labels: np.ndarray
    codes: np.ndarray
    k: int
    cut: Any

    @classmethod
    def make(cls, labels: np.ndarray, cd: CutDiscrepancy) -> _Labelling:
        _, codes = np.unique(labels, return_inverse=True)
        codes = codes.ravel()
        return cls(labels, codes, int(codes.max()) + 1, cd.cut(labels))


def _score(cd: CutDiscrepancy, a: _Labelling, b: _Labelling, weights: np.ndarray | None) -> dict[str, float]:
    counts = np.bincount(a.codes * b.k + b.codes, weights=weights, minlength=a.k * b.k)
    table = sp.csr_array(counts.reshape(a.k, b.k).astype(np.float64))
    scores = segmentation_scores(a.labels, b.labels, weights=weights, table=table)
    scores["cd"] = cd.discrepancy(a.cut, b.cut)
    return scores


def _target_parts(model: BenchmarkModel, parts: str | int) -> int | None:
    if parts == "auto":
        return None
    if parts == "bymodel":
        if model.count is None:
            msg = (f"model {model.id} has no target segment count: give models.tsv in the data folder "
                   f"or a --counts file to use --parts bymodel")
            raise InvalidInputError(msg)
        return model.count
    return int(parts)


def evaluate_model(
    model: BenchmarkModel,
    *,
    n_points: int = 20000,
    parts: str | int = "auto",
    use_normals: bool = True,
    weighting: str = "area",
    method_options: dict[str, Any] | None = None,
    random_state: int = 0,
    method: Callable[..., Any] | None = None,
    flip_normals: str | None = None,
) -> ModelScores:
    """Sample, decompose and score one benchmark model.

    Parameters
    ----------
    model : BenchmarkModel
    n_points : int, default=20000
        Points sampled on the surface.
    parts : {"auto", "bymodel"} or int, default="auto"
        Part count given to the method: none, the model's ByModel count, or a fixed K.
    use_normals : bool, default=True
        Give the method the sampled faces' normals; False lets it estimate them.
    weighting : {"area", "faces"}, default="area"
        Measure of a face set in the metrics: its area (as the benchmark's Hamming distance
        defines it) or its number of faces.
    method_options : dict, default=None
        Further keyword arguments of :func:`pointparts.decompose` (``graph``,
        ``boundary``, ``base_size``, ``delta``, ...).
    random_state : int, default=0
        Seed of the sampling and of the method.
    method : callable, default=None
        The segmentation method, called as ``method(points, normals, n_parts=...,
        random_state=..., **method_options)``; it returns per-point labels or an object with a
        ``labels`` attribute. None uses :func:`pointparts.decompose`. With
        ``jobs > 1`` it must be picklable (a module-level function).
    flip_normals : {"random", "view"}, default=None
        Spoil the signs of the given normals (:func:`pointparts.evaluation.scan.spoil_normals`;
        "view" faces them all towards a seeded random viewpoint), as PCL and Open3D give them.

    Returns
    -------
    ModelScores

    Raises
    ------
    FileFormatError
        If the mesh or a segmentation cannot be read or do not match.
    InvalidInputError
        If ``parts="bymodel"`` and the model has no count, or an option is invalid.
    """
    if method is None:
        from .._decompose import decompose as method

    check_option(weighting, ("area", "faces"), name="weighting")
    vertices, faces = read_off(model.mesh)
    humans = [read_seg(p, len(faces)) for p in model.segmentations]
    target = _target_parts(model, parts)

    start = time.perf_counter()
    sample = sample_surface(vertices, faces, n_points, random_state=random_state)
    normals = sample.normals if use_normals else None
    if normals is not None and flip_normals is not None:
        rng = np.random.default_rng(random_state)
        normals = spoil_normals(sample.points, normals, flip_normals, rng, random_viewpoint(vertices, rng))
    result = method(sample.points, normals, n_parts=target, random_state=random_state,
                    **(method_options or {}))
    seconds = time.perf_counter() - start
    point_labels = np.asarray(getattr(result, "labels", result))
    if point_labels.shape != (n_points,):
        msg = f"the method returned labels of shape {point_labels.shape} for {n_points} points"
        raise InvalidInputError(msg)

    _, area = face_normals(vertices, faces)
    mesh = PointCloudData(sample.points, faces=faces, face_index=sample.face_index, vertices=vertices)
    labels = face_labels(mesh, point_labels)  # the rule --face-labels writes
    weights = area if weighting == "area" and area.sum() > 0 else None

    cd = CutDiscrepancy.from_mesh(vertices, faces)
    ours = _Labelling.make(labels, cd)
    people = [_Labelling.make(h, cd) for h in humans]
    method = _mean_scores([_score(cd, ours, h, weights) for h in people])
    per_person = []
    for i, h in enumerate(people):
        others = [_score(cd, h, g, weights) for j, g in enumerate(people) if j != i]
        if others:
            per_person.append(_mean_scores(others))
    human = _mean_scores(per_person) if per_person else dict.fromkeys(METRICS, float("nan"))
    n_parts = int(np.unique(labels).size)
    log.info("model %s (%s): %d parts, RI error %.3f (people %.3f), %.1f s",
             model.id, model.category or "-", n_parts, method["ri"], human["ri"], seconds)
    return ModelScores(model=model, n_faces=len(faces), n_points=n_points, n_parts=n_parts,
                       target_parts=target, method=method, human=human, seconds=seconds,
                       face_labels=labels)


@dataclass
class BenchmarkResult:
    """Scores of a benchmark run.

    Attributes
    ----------
    models : list of ModelScores
        One entry per model, in the order asked.
    settings : dict
        The run's options (points, parts, normals, weighting, method options, seed, jobs).
    seconds : float
        Wall-clock time of the whole run.
    """

    models: list[ModelScores]
    settings: dict[str, Any]
    seconds: float

    def mean(self, which: str = "method", category: str | None = None) -> dict[str, float]:
        """Mean over models (of one category, or all) of each metric.

        Parameters
        ----------
        which : {"method", "human"}, default="method"
        category : str, default=None
            Only the models of this category; None takes all.

        Returns
        -------
        dict
            Metric key -> mean (models where it is undefined are left out; NaN if none).
        """
        check_option(which, ("method", "human"), name="which")
        rows = [getattr(m, which) for m in self.models if category is None or m.model.category == category]
        return _mean_scores(rows) if rows else dict.fromkeys(METRICS, float("nan"))

    def categories(self) -> list[str]:
        """Categories present, in order of first appearance."""
        return list(dict.fromkeys(m.model.category for m in self.models))

    def rows(self) -> list[dict[str, Any]]:
        """One flat dictionary per model (the CSV rows)."""
        out = []
        for m in self.models:
            row: dict[str, Any] = {
                "id": m.model.id,
                "category": m.model.category,
                "faces": m.n_faces,
                "people": len(m.model.segmentations),
                "target_parts": "" if m.target_parts is None else m.target_parts,
                "parts": m.n_parts,
                "seconds": round(m.seconds, 3),
            }
            row.update({k: m.method[k] for k in METRICS})
            row.update({f"human_{k}": m.human[k] for k in METRICS})
            out.append(row)
        return out

    def write_csv(self, path: str | os.PathLike) -> None:
        """Write the per-model scores as CSV (columns of :meth:`rows`)."""
        rows = self.rows()
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else ["id"])
            writer.writeheader()
            for row in rows:
                writer.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in row.items()})

    @property
    def method_name(self) -> str:
        """Name of the method in the tables: "pointparts", or the name of a given callable."""
        name = self.settings.get("method", "decompose")
        return "pointparts" if name == "decompose" else str(name)

    def to_markdown(self) -> str:
        """Markdown report: settings, the overall and per-category tables, the per-model table."""
        s = self.settings
        head = "| | models | " + " | ".join(METRIC_NAMES[k] for k in METRICS) + " |"
        rule = "|---|---:|" + "---:|" * len(METRICS)

        def line(name: str, n: int, scores: dict[str, float]) -> str:
            return f"| {name} | {n} | " + " | ".join(_fmt(scores[k]) for k in METRICS) + " |"

        n = len(self.models)
        lines = [
            "# Benchmark report",
            "",
            f"- data: `{s.get('data', '')}`, {n} models",
            f"- points per model: {s.get('n_points')}, parts: {s.get('parts')}, "
            f"normals: {'given' if s.get('use_normals') else 'estimated'}, "
            f"metric weights: {s.get('weighting')}, seed: {s.get('random_state')}",
            f"- method options: {_options_text(s.get('method_options') or {})}",
            f"- time: {self.seconds:.1f} s with {s.get('jobs', 1)} job(s)",
            "",
            "## Summary (mean over models)",
            "",
            head,
            rule,
            line(self.method_name, n, self.mean("method")),
            line("human vs human", n, self.mean("human")),
            "",
            "## Per category (method)",
            "",
            head.replace("| |", "| category |", 1),
            rule,
        ]
        for cat in self.categories():
            count = sum(m.model.category == cat for m in self.models)
            lines.append(line(cat or "-", count, self.mean("method", cat)))
        lines += [
            "",
            "## Per model",
            "",
            "| id | category | parts (target) | Rand Index err. | human RI err. | Cut discr. | s |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for m in self.models:
            target = "" if m.target_parts is None else f" ({m.target_parts})"
            lines.append(f"| {m.model.id} | {m.model.category} | {m.n_parts}{target} | "
                         f"{_fmt(m.method['ri'])} | {_fmt(m.human['ri'])} | {_fmt(m.method['cd'])} | "
                         f"{m.seconds:.1f} |")
        return "\n".join(lines) + "\n"

    def write_report(self, folder: str | os.PathLike, *, overwrite: bool = False) -> tuple[Path, Path]:
        """Write ``models.csv`` and ``report.md`` into ``folder`` (created if needed).

        Parameters
        ----------
        folder : path
        overwrite : bool, default=False
            Replace existing report files.

        Returns
        -------
        (Path, Path)
            The CSV and Markdown paths.

        Raises
        ------
        FileExistsError
            If a report file exists and ``overwrite`` is False.
        """
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        csv_path, md_path = folder / "models.csv", folder / "report.md"
        for path in (csv_path, md_path):
            if path.exists() and not overwrite:
                msg = f"{path} exists; use --overwrite to replace it"
                raise FileExistsError(msg)
        self.write_csv(csv_path)
        md_path.write_text(self.to_markdown(), encoding="utf-8")
        return csv_path, md_path

    def summary_table(self) -> Any:
        """A ``rich.table.Table`` with the method, per-category and human rows."""
        from rich.table import Table

        table = Table(title=f"Benchmark: {len(self.models)} models, parts={self.settings.get('parts')}",
                      caption="RI: Rand Index error; Rm, Rf, HD: Hamming; GCE, LCE: consistency "
                              "errors; CD: cut discrepancy. Lower is better.")
        table.add_column("")
        table.add_column("n", justify="right")
        for key in METRICS:
            table.add_column(_SHORT[key], justify="right")
        n = len(self.models)
        for cat in self.categories():
            count = sum(m.model.category == cat for m in self.models)
            table.add_row(cat or "-", str(count), *(_fmt(v) for v in self.mean("method", cat).values()))
        table.add_section()
        table.add_row(self.method_name, str(n), *(_fmt(v) for v in self.mean("method").values()),
                      style="bold")
        table.add_row("human vs human", str(n), *(_fmt(v) for v in self.mean("human").values()))
        return table


def _fmt(value: float) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.3f}"


def _options_text(options: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(options.items())) or "defaults"


def _evaluate_task(args: tuple[BenchmarkModel, dict[str, Any]]) -> ModelScores:
    model, kwargs = args
    if kwargs.get("scan") is not None:
        return evaluate_scan(model, **kwargs)
    return evaluate_model(model, **{k: v for k, v in kwargs.items() if k != "scan"})


_PARTS_RE = re.compile(r"^\d+$")


def run_benchmark(
    data: str | os.PathLike,
    *,
    ids: Sequence[str | int] | None = None,
    n_points: int = 20000,
    parts: str | int = "auto",
    use_normals: bool = True,
    weighting: str = "area",
    counts: str | os.PathLike | None = None,
    method_options: dict[str, Any] | None = None,
    random_state: int = 0,
    jobs: int = 1,
    method: Callable[..., Any] | None = None,
    scheduler: str | None = None,
    client: Any = None,
    scan: ScanSettings | None = None,
    flip_normals: str | None = None,
) -> BenchmarkResult:
    """Run the benchmark on a folder in the Princeton Segmentation Benchmark's layout.

    Parameters
    ----------
    data : path
        Benchmark folder (see the module docstring).
    ids : sequence of str or int, default=None
        Only these models; None runs all.
    n_points : int, default=20000
        Points sampled per model.
    parts : {"auto", "bymodel"} or int, default="auto"
        Part count given to the method (see :func:`evaluate_model`).
    use_normals : bool, default=True
        Give the method the face normals of the samples.
    weighting : {"area", "faces"}, default="area"
        Measure of a face set in the metrics.
    counts : path, default=None
        Per-model target counts, line i for model i (overrides ``models.tsv``).
    method_options : dict, default=None
        Further keyword arguments of :func:`pointparts.decompose`.
    random_state : int, default=0
        Seed of sampling and method, the same for every model.
    jobs : int, default=1
        Worker processes of a local Dask cluster (one model per task); 1 runs in this process,
        without Dask. On Dask workers the default method runs with ``n_jobs=1`` unless
        ``method_options`` says otherwise. The scores do not depend on it.
    method : callable, default=None
        Segmentation method (see :func:`evaluate_model`); None uses
        :func:`pointparts.decompose`.
    scheduler : str, default=None
        Address of a running Dask scheduler (``tcp://host:8786``) to run the models on;
        ``jobs`` is then unused. The data folder must be readable by the workers.
    client : distributed.Client, default=None
        Run on this Dask client's cluster.
    scan : ScanSettings, default=None
        Score single-view scans of the meshes instead of closed samples
        (:func:`pointparts.evaluation.scan.evaluate_scan`); its ``flip`` spoils their normals.
    flip_normals : {"random", "view"}, default=None
        Without ``scan``: spoil the signs of the closed samples' normals (see :func:`evaluate_model`).

    Returns
    -------
    BenchmarkResult

    Raises
    ------
    FileFormatError
        If the folder or one of its files is malformed.
    InvalidInputError
        If an option is invalid or no model is found.
    MissingDependencyError
        If Dask is needed (``jobs > 1``, ``scheduler`` or ``client``) and not installed.
    """
    n_points = check_int(n_points, name="n_points", minimum=10)
    jobs = check_int(jobs, name="jobs", minimum=1)
    check_option(weighting, ("area", "faces"), name="weighting")
    if isinstance(parts, str) and _PARTS_RE.match(parts):
        parts = int(parts)
    if isinstance(parts, str):
        if parts not in ("auto", "bymodel"):
            msg = f"parts must be 'auto', 'bymodel' or a positive integer, got {parts!r}"
            raise InvalidInputError(msg)
    else:
        parts = check_int(parts, name="parts", minimum=1)
    models = find_models(data, ids=ids, counts=counts)
    if not models:
        msg = f"{data}: no model with a mesh and a human segmentation"
        raise InvalidInputError(msg)
    if parts == "bymodel":
        for model in models:
            _target_parts(model, parts)
    options = dict(method_options or {})
    in_process = jobs == 1 and scheduler is None and client is None
    if not in_process and method is None:
        options.setdefault("n_jobs", 1)  # one worker per core already; do not oversubscribe the cores
    kwargs = dict(n_points=n_points, parts=parts, use_normals=use_normals, weighting=weighting,
                  method_options=options, random_state=random_state, method=method, scan=scan,
                  flip_normals=flip_normals)
    start = time.perf_counter()
    tasks = [(m, kwargs) for m in models]
    if in_process:
        scores = [_evaluate_task(t) for t in tasks]
    else:
        from ..batch import dask_client

        with dask_client(client=client, scheduler=scheduler, workers=min(jobs, len(models))) as engine:
            scores = engine.gather(engine.map(_evaluate_task, tasks, pure=False))
    settings = dict(kwargs, data=str(data), jobs=jobs, counts=None if counts is None else str(counts),
                    method=getattr(method, "__name__", "decompose") if method is not None else "decompose")
    return BenchmarkResult(models=scores, settings=settings, seconds=time.perf_counter() - start)
