"""Command line: argparse only; every subcommand calls the library and writes files."""

from __future__ import annotations

import argparse
import contextlib
import functools
import logging
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import InvalidInputError, PointpartsError

log = logging.getLogger("pointparts")


def _add_decompose_options(p: argparse.ArgumentParser, *, parts: bool = True) -> None:
    """Options of the methods, shared by ``decompose``, ``demo`` and ``benchmark`` (its own --parts).

    Each method's flags are made from the fields of its options class, so they cannot drift.
    """
    from . import convexity, fuzzy  # noqa: F401  (register the methods: their options, not their code)
    from ._options import METHODS, NORMALS_POLICIES

    g = p.add_argument_group("method")
    names = ", ".join(f"{name}: {m.summary}" for name, m in METHODS.items())
    g.add_argument("--method", choices=tuple(METHODS), default="convexity",
                   help=f"{names} (default: convexity)")
    if parts:
        g.add_argument("--parts", type=int, default=None, metavar="K",
                       help="exact number of final parts (default: chosen automatically)")
    g.add_argument("--depth", type=int, default=None, metavar="D",
                   help="maximum hierarchy depth (default: 8 for fuzzy with automatic parts, else unlimited)")
    g.add_argument("--boundary", choices=("mincut", "argmax"), default="mincut",
                   help="boundaries between parts by minimum cut, or the most likely part (default: mincut)")
    g.add_argument("--smooth-normals", action="store_true",
                   help="replace given normals by PCA normals signed like them (smooths facet noise)")
    g.add_argument("--normals", choices=NORMALS_POLICIES, default="auto", dest="normals_policy",
                   help="given normals: use, orient their signs, ignore; auto: orient when inconsistent")
    g.add_argument("--fallback", default="fuzzy", metavar="METHOD|none",
                   help="method to run when the chosen one does not apply, e.g. convexity on a cloud "
                        "that encloses no volume; none: fail instead (default: fuzzy)")
    g.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    g.add_argument("--set", action="append", default=[], metavar="[METHOD.]NAME=VALUE", dest="options",
                   help="an option of the method, e.g. --set convexity.tau=0.8 or --set tau=0.8; "
                        "see the groups below (repeatable)")
    for name, method in METHODS.items():
        others = [f"{d['name']} ({d['allowed']}; default {d['default']}): {d['help']}"
                  for d in method.options.describe() if not d["flag"]]
        group = p.add_argument_group(f"options of --method {name}",
                                     "set with --set NAME=VALUE: " + "; ".join(others) if others else None)
        for d in method.options.describe():
            if d["flag"]:
                group.add_argument(d["flag"], dest=f"{name}.{d['name']}", default=argparse.SUPPRESS,
                                   metavar="X", help=f"{d['help']}; {d['allowed']} (default: {d['default']})")


def _method_kwargs(args: argparse.Namespace) -> dict:
    """Keywords of :func:`pointparts.decompose` from the parsed command line."""
    from ._options import METHODS

    chosen = METHODS[args.method].options
    given: dict[str, str] = {}
    for key, text in vars(args).items():
        method, dot, name = key.partition(".")
        if dot and method in METHODS:
            if method != args.method:
                flag = next(d["flag"] for d in METHODS[method].options.describe() if d["name"] == name)
                msg = f"{flag} is an option of --method {method}, not of --method {args.method}"
                raise InvalidInputError(msg)
            given[name] = text
    for item in args.options:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            msg = f"--set takes [METHOD.]NAME=VALUE, got {item!r}"
            raise InvalidInputError(msg)
        method, dot, name = key.rpartition(".")
        if dot and method not in METHODS:
            msg = f"--set {key}: unknown method {method!r}; methods: {', '.join(sorted(METHODS))}"
            raise InvalidInputError(msg)
        if dot and method != args.method:
            METHODS[method].options.parse(name, text)  # an option that method does not have: that message
        elif not dot:
            owners = [m for m, reg in METHODS.items()
                      if name in reg.options.field_names() or name in reg.options.renamed]
            method = args.method if args.method in owners or not owners else owners[0]
        if method != args.method:
            msg = f"--set {key}: {name!r} is an option of --method {method}, not of --method {args.method}"
            raise InvalidInputError(msg)
        given[name] = text
    values = {name: chosen.parse(name, text) for name, text in given.items()}
    fallback = None if args.fallback.strip().lower() == "none" else args.fallback
    if fallback is not None and fallback not in METHODS:
        msg = f"--fallback must be one of {', '.join(sorted(METHODS))} or none, got {args.fallback!r}"
        raise InvalidInputError(msg)
    return dict(method=chosen().replace(**values), n_parts=getattr(args, "parts", None), max_depth=args.depth,
                boundary=args.boundary, smooth_normals=args.smooth_normals, fallback=fallback,
                random_state=args.seed, normals_policy=args.normals_policy)


def _add_global_options(p: argparse.ArgumentParser, *, default: object) -> None:
    """``-q``, ``-v`` and ``--debug``, accepted before and after the subcommand."""
    g = p.add_argument_group("output") if default is argparse.SUPPRESS else p
    g.add_argument("-q", "--quiet", action="store_true", default=default, help="no progress on stderr")
    g.add_argument("-v", "--verbose", action="store_true", default=default, help="detailed log on stderr")
    g.add_argument("--debug", action="store_true", default=default, help="show the traceback of errors")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pointparts`` command."""
    parser = argparse.ArgumentParser(
        prog="pointparts",
        description="Decompose point-sampled 3D objects into a hierarchy of meaningful parts.",
    )
    parser.add_argument("--version", action="version", version=f"pointparts {__version__}")
    _add_global_options(parser, default=False)
    # The same options after the subcommand; SUPPRESS leaves the value given before it alone.
    common = argparse.ArgumentParser(add_help=False)
    _add_global_options(common, default=argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    add_parser = functools.partial(sub.add_parser, parents=[common])

    p = add_parser("decompose", help="decompose a point cloud or mesh into parts")
    p.add_argument("input", type=Path, help="point cloud or mesh (see 'pointparts formats')")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="points with labels, levels and part colours; format by suffix "
                        "(.ply, .pcd, .las/.laz, .xyz/.pts/.txt/.csv, .npy/.npz, .vtp/.vtk); "
                        "for a mesh input .ply/.obj/.off write the mesh with a label and colour per face")
    p.add_argument("--labels", type=Path, default=None, help="one label per input point (.txt or .npy)")
    p.add_argument("--tree", type=Path, default=None, help="part tree as JSON")
    p.add_argument("--face-labels", type=Path, default=None, metavar="OUT.txt",
                   help="for a mesh input: one label per face (.txt, one per line, or .npy)")
    p.add_argument("--png", type=Path, default=None, metavar="OUT.png",
                   help="picture of every level, front and back, and the first split's probabilities")
    p.add_argument("--html", type=Path, default=None, metavar="OUT.html",
                   help="interactive 3D viewer, one self-contained offline file (needs plotly)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    g = p.add_argument_group("input")
    g.add_argument("--sample", type=int, default=50000, metavar="N",
                   help="points sampled on the surface of a mesh input (default: 50000)")
    g.add_argument("--vertices", action="store_true",
                   help="use a mesh's vertices (area-weighted normals) instead of sampling its surface")
    g.add_argument("--no-normals", action="store_true",
                   help="ignore the normals of the input; the method estimates them")
    g.add_argument("--viewpoint", action="append", type=_parse_viewpoint, default=None, metavar="X,Y,Z",
                   help="sensor position of a scan (repeatable: a cloud merged from several scans); "
                        "default: the PCD VIEWPOINT, else estimated for a cloud that encloses no volume")
    _add_decompose_options(p)
    p.set_defaults(func=_run_decompose)

    p = add_parser("formats", help="list the file formats that can be read and written")
    p.set_defaults(func=_run_formats)

    p = add_parser("render", help="PNG picture of the levels of a saved decomposition")
    _add_result_arguments(p, "OUT.png")
    p.add_argument("--level", default="all", metavar="D|all",
                   help="hierarchy level to draw, or 'all' (default: all)")
    p.add_argument("--views", default="front,back", metavar="V,V,...",
                   help="comma-separated views among front, back, left, right, top, bottom "
                        "(default: front,back)")
    p.add_argument("--frame", choices=("box", "principal", "world"), default="box",
                   help="views along the axes of the cloud's oriented bounding box, its principal "
                        "axes, or x, y (up), z (default: box)")
    p.add_argument("--size", default=None, metavar="WxH",
                   help="picture size in pixels (default: 420 wide per view, height to fit)")
    p.add_argument("--max-points", type=int, default=40000, metavar="N",
                   help="points drawn; larger clouds are subsampled for drawing only (default: 40000)")
    p.set_defaults(func=_run_render)

    p = add_parser("view", help="interactive HTML viewer of a saved decomposition")
    _add_result_arguments(p, "OUT.html")
    p.add_argument("--max-points", type=int, default=300000, metavar="N",
                   help="points shown; larger clouds show a subsample and say so (default: 300000)")
    p.set_defaults(func=_run_view)

    p = add_parser("demo", help="decompose the bundled example and write the results")
    p.add_argument("-o", "--output-dir", type=Path, default=Path("pointparts-demo"),
                   help="folder for the outputs, replaced by a new run (default: ./pointparts-demo)")
    p.add_argument("--no-normals", action="store_true",
                   help="ignore the example's normals; the method estimates them")
    _add_decompose_options(p)
    p.set_defaults(func=_run_demo)

    p = add_parser("benchmark", help="score the method against the human segmentations of a "
                                         "Princeton Segmentation Benchmark folder")
    p.add_argument("data", type=Path, help="folder with off/<id>.off and seg/<id>/ (or seg/Benchmark/<id>/)")
    p.add_argument("--ids", nargs="+", default=None, metavar="ID", help="only these models (default: all)")
    p.add_argument("--points", type=int, default=20000, metavar="N",
                   help="points sampled on each mesh (default: 20000)")
    p.add_argument("--parts", default="auto", metavar="auto|bymodel|K",
                   help="part count: chosen by the method, the benchmark's per-model count "
                        "(models.tsv or --counts), or K for every model (default: auto)")
    p.add_argument("--counts", type=Path, default=None, metavar="FILE",
                   help="per-model target counts, line i for model i (the benchmark's nSeg-ByModel.txt)")
    p.add_argument("--no-normals", action="store_true",
                   help="do not give the method the face normals; it estimates them")
    p.add_argument("--scan", action="store_true",
                   help="score single-view depth scans of the meshes (one seeded viewpoint each)")
    p.add_argument("--noise", type=float, default=0.0, metavar="R",
                   help="with --scan: depth noise along the rays, a fraction of the box diagonal")
    p.add_argument("--outliers", type=float, default=0.0, metavar="F",
                   help="with --scan: outliers in the bounding box, a fraction of the points")
    p.add_argument("--flip-normals", choices=("random", "view"), default=None,
                   help="spoil the normals' signs: at random, or all facing a random viewpoint")
    p.add_argument("--weighting", choices=("area", "faces"), default="area",
                   help="measure of a face set in the metrics (default: area)")
    p.add_argument("--workers", "--jobs", type=int, default=1, metavar="N", dest="jobs",
                   help="worker processes of a local Dask cluster; 1: in this process (default: 1)")
    p.add_argument("--scheduler", default=os.environ.get("POINTPARTS_SCHEDULER") or None,
                   metavar="tcp://HOST:8786", help="run the models on a running Dask scheduler "
                                                   "(default: $POINTPARTS_SCHEDULER)")
    p.add_argument("--report", type=Path, default=None, metavar="DIR",
                   help="write DIR/models.csv (per model) and DIR/report.md")
    p.add_argument("--overwrite", action="store_true", help="replace existing report files")
    _add_decompose_options(p, parts=False)
    p.set_defaults(func=_run_benchmark)
    _add_batch_parser(sub)
    return parser


def _add_result_arguments(p: argparse.ArgumentParser, output: str) -> None:
    """Arguments of ``render`` and ``view``: the saved result and the output file."""
    p.add_argument("result", type=Path,
                   help="points written by 'pointparts decompose -o' (level_<d> properties), "
                        "or the input cloud together with --tree")
    p.add_argument("-o", "--output", type=Path, required=True, metavar=output, help="output file")
    p.add_argument("--tree", type=Path, default=None, metavar="TREE.json",
                   help="part tree written by 'pointparts decompose --tree'")
    p.add_argument("--seed", type=int, default=0, help="seed of the display subsample (default: 0)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output file")


def _write_views(result, points, png: Path | None, html: Path | None, *, overwrite: bool,
                 required: bool, title: str | None = None) -> list[Path]:
    """Write the PNG and/or HTML of a decomposition; return the files written.

    When ``required`` is false, a missing optional extra (matplotlib, plotly) is reported in
    one log line instead of failing.
    """
    from .errors import MissingDependencyError

    written = []
    for path, kind in ((png, "picture"), (html, "viewer")):
        if path is None:
            continue
        try:
            if kind == "picture":
                from .viz import save_png

                save_png(path, points, result, overwrite=overwrite, title=title)
            else:
                from .viz import write_html

                write_html(path, points, result, overwrite=overwrite, title=title)
        except MissingDependencyError as exc:
            if required:
                raise
            log.warning("%s not written: %s", path, exc)
            continue
        written.append(path)
    return written


def _parse_viewpoint(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(map(math.isfinite, values)):
        msg = f"--viewpoint must be three numbers X,Y,Z, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return values


def _parse_size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        msg = f"--size must be WIDTHxHEIGHT in pixels, such as 1200x1000, got {text!r}"
        raise InvalidInputError(msg)
    width, height = int(parts[0]), int(parts[1])
    if not (16 <= width <= _MAX_SIDE and 16 <= height <= _MAX_SIDE):
        msg = f"--size: width and height must be from 16 to {_MAX_SIDE} pixels, got {text!r}"
        raise InvalidInputError(msg)
    return width, height


def _parse_level(text: str) -> str | int:
    if text == "all":
        return text
    if not text.isdigit():
        msg = f"--level must be a level number (0, 1, ...) or 'all', got {text!r}"
        raise InvalidInputError(msg)
    return int(text)


def _run_render(args: argparse.Namespace) -> int:
    from .io import check_output_path, load_result
    from .viz import save_png

    _check_numbers(args)
    check_output_path(args.output, overwrite=args.overwrite)
    options = dict(levels=_parse_level(args.level), views=[v.strip() for v in args.views.split(",")],
                   frame=args.frame, size=None if args.size is None else _parse_size(args.size),
                   max_points=args.max_points,
                   random_state=args.seed, title=args.result.name)
    points, tree = load_result(args.result, tree=args.tree)
    save_png(args.output, points, tree, overwrite=args.overwrite, **options)
    print(f"{args.result}: {len(points)} points, {tree.max_depth} levels -> {args.output}")
    return 0


def _run_view(args: argparse.Namespace) -> int:
    from .io import check_output_path, load_result
    from .viz import write_html

    _check_numbers(args)
    check_output_path(args.output, overwrite=args.overwrite)
    points, tree = load_result(args.result, tree=args.tree)
    write_html(args.output, points, tree, overwrite=args.overwrite, max_points=args.max_points,
               random_state=args.seed, title=args.result.name)
    print(f"{args.result}: {len(points)} points, {tree.max_depth} levels -> {args.output}")
    return 0


_MAX_SEED = 2**32 - 1
_MAX_SIDE = 8192


def _check_numbers(args: argparse.Namespace) -> None:
    """Refuse, before any work, a number option outside its range (the range is in the message)."""
    from .io import MAX_SAMPLE, MIN_POINTS

    ranges = {"seed": ("--seed", 0, _MAX_SEED), "sample": ("--sample", MIN_POINTS, MAX_SAMPLE),
              "parts": ("--parts", 1, None), "depth": ("--depth", 1, None),
              "max_points": ("--max-points", 1, None), "points": ("--points", MIN_POINTS, MAX_SAMPLE),
              "jobs": ("--jobs", 1, 256)}
    for key, (flag, low, high) in ranges.items():
        value = getattr(args, key, None)
        if not isinstance(value, int) or isinstance(value, bool):
            continue
        if value < low or (high is not None and value > high):
            allowed = f"from {low} to {high}" if high is not None else f"at least {low}"
            extra = "; omit it for no limit" if key == "depth" else ""
            msg = f"{flag} must be an integer {allowed}, got {value}{extra}"
            raise InvalidInputError(msg)


def _decompose_file(args: argparse.Namespace, source: Path, outputs: dict[str, Path | None], *,
                    overwrite: bool) -> tuple:
    """Read ``source``, decompose it, write the requested outputs; return (data, result).

    Every option and output is checked before the reading and the work; run inside
    :func:`~pointparts.io._atomic.output_transaction` (as :func:`main` does), the outputs appear
    together at the end or not at all.
    """
    from ._file import decompose_file

    _check_numbers(args)
    method_kwargs = _method_kwargs(args)  # every option checked before the reading
    data, result, _ = decompose_file(source, outputs, sample=getattr(args, "sample", 50000),
                                     vertices=getattr(args, "vertices", False), overwrite=overwrite,
                                     use_normals=not getattr(args, "no_normals", False),
                                     viewpoints=getattr(args, "viewpoint", None),
                                     progress=not args.quiet, **method_kwargs)
    return data, result


def _run_decompose(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    outputs = {"output": args.output, "labels": args.labels, "tree": args.tree,
               "face_labels": args.face_labels, "png": args.png, "html": args.html}
    if all(v is None for v in outputs.values()):
        log.warning("no output requested (-o, --labels, --tree or --face-labels): the result is not saved")
    data, result = _decompose_file(args, args.input, outputs, overwrite=args.overwrite)
    _write_views(result, data.points, args.png, args.html, overwrite=args.overwrite, required=True,
                 title=args.input.name)
    print(f"{args.input}: {len(data.points)} points, {result.n_parts} parts, "
          f"{result.max_depth} levels, {time.perf_counter() - start:.2f} s")
    return 0


def _run_formats(args: argparse.Namespace) -> int:
    from .io import available_formats

    for ext, info in available_formats().items():
        modes = "/".join(m for m in ("read", "write") if info[m])
        note = ""
        if info["extra"] and not info["installed"]:
            note = f"  [needs: pip install pointparts[{info['extra']}]]"
        print(f"{ext:<6} {modes:<10} {info['description']}{note}")
    return 0


def _run_demo(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    from .datasets import demo_path

    out = args.output_dir
    out.mkdir(parents=True, exist_ok=True)
    outputs = {"output": out / "demo_parts.ply", "labels": out / "demo_labels.txt",
               "tree": out / "demo_tree.json", "png": out / "demo_levels.png",
               "html": out / "demo_viewer.html"}
    # The demo's outputs are its own files: a second run replaces them.
    data, result = _decompose_file(args, demo_path(), outputs, overwrite=True)
    views = _write_views(result, data.points, outputs["png"], outputs["html"], overwrite=True,
                         required=False, title="pointparts demo: quadruped")
    written = [outputs[k] for k in ("output", "labels", "tree")] + views
    print(f"demo: wrote {', '.join(str(p) for p in written)}")
    print(f"demo: {len(data.points)} points, {result.n_parts} parts, {time.perf_counter() - start:.1f} s")
    return 0


def _run_benchmark(args: argparse.Namespace) -> int:
    from rich.console import Console

    from .evaluation.psb import run_benchmark

    _check_numbers(args)
    options = _method_kwargs(args)
    options.pop("n_parts", None)
    seed = options.pop("random_state")
    if args.report is not None and not args.overwrite:
        for name in ("models.csv", "report.md"):
            if (args.report / name).exists():
                msg = f"{args.report / name} exists; use --overwrite to replace it"
                raise FileExistsError(msg)
    from .evaluation.scan import ScanSettings

    if not args.scan and (args.noise or args.outliers):
        raise InvalidInputError("--noise and --outliers need --scan")
    scan = None
    if args.scan:
        scan = ScanSettings(noise=args.noise, outliers=args.outliers, flip=args.flip_normals)
    result = run_benchmark(args.data, ids=args.ids, n_points=args.points, parts=args.parts,
                           use_normals=not args.no_normals, weighting=args.weighting, counts=args.counts,
                           method_options=options, random_state=seed, jobs=args.jobs,
                           scheduler=args.scheduler, scan=scan,
                           flip_normals=None if args.scan else args.flip_normals)
    Console().print(result.summary_table())
    print(f"benchmark: mean Rand Index error {result.mean()['ri']:.3f} (human vs human "
          f"{result.mean('human')['ri']:.3f}) over {len(result.models)} models, {result.seconds:.1f} s")
    if args.report is not None:
        paths = result.write_report(args.report, overwrite=args.overwrite)
        print(f"benchmark: wrote {', '.join(str(p) for p in paths)}")
    return 0


def _add_batch_parser(sub: argparse._SubParsersAction) -> None:
    """The ``batch`` subcommand: many files on Dask workers (pointparts.batch)."""
    from .io import available_formats

    writable = sorted(ext[1:] for ext, info in available_formats().items() if info["write"])
    p = sub.add_parser("batch", help="decompose many files on Dask workers, on this machine or a cluster")
    p.add_argument("inputs", nargs="+", type=Path, metavar="INPUT",
                   help="files, folders (see --glob) or lists of paths (one per line, or a CSV with an "
                        "'input' column such as a pointparts-batch.csv)")
    p.add_argument("-o", "--output-dir", type=Path, required=True, metavar="OUTDIR",
                   help="outputs mirror the input tree here; the manifest is OUTDIR/pointparts-batch.csv")
    p.add_argument("--glob", default="**/*", metavar="PATTERN",
                   help="files of a folder, e.g. '**/*.ply' (** recurses; default: every readable file)")
    p.add_argument("--format", choices=(*writable, "none"), default="ply",
                   help="format of NAME.parts.FORMAT, the points with labels, levels and colours; "
                        "none: do not write it (default: ply)")
    p.add_argument("--labels", action="store_true", help="also write NAME.labels.txt, one label per point")
    p.add_argument("--tree", action="store_true", help="also write NAME.tree.json, the part tree")
    p.add_argument("--face-labels", action="store_true",
                   help="also write NAME.face-labels.txt, one label per face (mesh inputs)")
    p.add_argument("--png", action="store_true", help="also write NAME.png, a picture of the levels")
    p.add_argument("--resume", action="store_true",
                   help="keep the files an earlier run finished (same input size, time and options); "
                        "redo the rest")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs and manifest")
    g = p.add_argument_group("engine (Dask)")
    g.add_argument("--scheduler", default=os.environ.get("POINTPARTS_SCHEDULER") or None,
                   metavar="tcp://HOST:8786",
                   help="a running Dask scheduler (default: $POINTPARTS_SCHEDULER, else a local cluster)")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    g.add_argument("--memory-limit", default="auto", metavar="SIZE",
                   help="memory of each local worker, e.g. 4GiB; past it the worker is restarted and its "
                        "file fails (default: auto, the memory shared equally)")
    g.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress bar")
    g.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                   help="detailed log, with the address of the Dask dashboard")
    g = p.add_argument_group("input")
    g.add_argument("--sample", type=int, default=50000, metavar="N",
                   help="points sampled on the surface of a mesh input (default: 50000)")
    g.add_argument("--vertices", action="store_true",
                   help="use a mesh's vertices (area-weighted normals) instead of sampling its surface")
    _add_decompose_options(p)
    p.set_defaults(func=_run_batch)


def _run_batch(args: argparse.Namespace) -> int:
    from .batch import MANIFEST_NAME, decompose_files

    start = time.perf_counter()
    records = decompose_files(
        args.inputs, args.output_dir, scheduler=args.scheduler, workers=args.workers,
        memory_limit=args.memory_limit, pattern=args.glob,
        format=None if args.format == "none" else args.format, labels=args.labels, tree=args.tree,
        face_labels=args.face_labels, png=args.png, sample=args.sample, vertices=args.vertices,
        overwrite=args.overwrite, resume=args.resume, progress=not args.quiet,
        dashboard=args.verbose, **_method_kwargs(args))
    seconds = time.perf_counter() - start
    count = {s: sum(r.status == s for r in records) for s in ("done", "skipped", "failed")}
    manifest = args.output_dir / MANIFEST_NAME
    print(f"batch: {count['done']} done, {count['skipped']} skipped, {count['failed']} failed of "
          f"{len(records)} files in {seconds:.1f} s -> {manifest}")
    if count["failed"]:
        print(f"pointparts: error: {count['failed']} of {len(records)} files failed (see {manifest})",
              file=sys.stderr)
        return 1
    return 0


def _asks_version(argv: list[str]) -> bool:
    """Whether ``--version`` comes before the subcommand (where argparse would print it and exit)."""
    for arg in argv:
        if arg == "--version":
            return True
        if not arg.startswith("-"):
            return False
    return False


class Terminated(BaseException):
    """SIGTERM (``kill PID``), turned into an exception so that the run cleans up like on Ctrl-C."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated


def _error_text(exc: BaseException) -> str:
    """One line for an error; an OSError names its file."""
    if isinstance(exc, OSError) and not isinstance(exc, PointpartsError):
        name = exc.filename
        what = exc.strerror or str(exc)
        if exc.filename2 is not None:
            name = f"{exc.filename} -> {exc.filename2}"
        return f"{name}: {what}" if name is not None else what
    return " ".join(str(exc).split("\n")[0].split()) or type(exc).__name__


def _setup_messages(quiet: bool, verbose: bool) -> None:
    """Our log lines as ``pointparts: ...``, Python warnings as one ``pointparts: warning: ...`` line
    (silenced by -q), and third-party loggers (trimesh, matplotlib, laspy) only with -v."""
    level = logging.WARNING if quiet else (logging.DEBUG if verbose else logging.INFO)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("pointparts: %(message)s"))
    log.handlers[:] = [handler]
    log.setLevel(level)
    log.propagate = False
    root = logging.getLogger()
    other = logging.StreamHandler(sys.stderr)
    other.setFormatter(logging.Formatter("pointparts: [%(name)s] %(levelname)s: %(message)s"))
    other.setLevel(logging.DEBUG if verbose else logging.CRITICAL + 1)
    root.handlers[:] = [other]
    root.setLevel(logging.DEBUG if verbose else logging.WARNING)
    shown: set[str] = set()

    def showwarning(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        if quiet or text in shown:
            return
        shown.add(text)
        print(f"pointparts: warning: {text}", file=sys.stderr)

    warnings.showwarning = showwarning
    warnings.simplefilter("default")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 1 failure, 2 usage, 130 Ctrl-C, 143 SIGTERM).

    Every output of a run appears together at its end, or none does (an error, Ctrl-C or
    SIGTERM removes them and their temporary files).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    if _asks_version(argv):  # answered before the parser imports the methods to list their options
        print(f"pointparts {__version__}")
        return 0
    from .io._atomic import output_transaction

    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        # A batch publishes each file's outputs on its own (and rewrites its manifest as rows
        # finish); every other command's outputs appear together at its end, or not at all.
        transaction = contextlib.nullcontext() if args.command == "batch" else output_transaction()
        with warnings.catch_warnings(), transaction:
            _setup_messages(args.quiet, args.verbose)
            return args.func(args)
    except (PointpartsError, OSError, MemoryError) as exc:
        if args.debug:
            raise
        text = "out of memory" if isinstance(exc, MemoryError) else _error_text(exc)
        print(f"pointparts: error: {text}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pointparts: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("pointparts: terminated", file=sys.stderr)
        return 143
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
