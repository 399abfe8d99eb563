"""Command line: argparse only; every subcommand calls the library and writes files."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from . import __version__
from .errors import InvalidInputError, PointpartsError

log = logging.getLogger("pointparts")


def _add_decompose_options(p: argparse.ArgumentParser) -> None:
    """Options of the method, shared by ``decompose`` and ``demo``."""
    g = p.add_argument_group("method")
    g.add_argument("--parts", type=int, default=None, metavar="K",
                   help="exact number of final parts (default: chosen automatically)")
    g.add_argument("--depth", type=int, default=4, metavar="D", help="maximum hierarchy depth (default: 4)")
    g.add_argument("--mode", choices=("kway", "binary"), default="kway",
                   help="k-way splits with automatic k, or the paper's binary splits (default: kway)")
    g.add_argument("--graph", choices=("delaunay", "knn"), default="delaunay",
                   help="neighbourhood graph on the base set (default: delaunay)")
    g.add_argument("--neighbors", type=int, default=22, metavar="K",
                   help="neighbours collected per base point (default: 22)")
    g.add_argument("--base-size", type=int, default=3000, metavar="M",
                   help="points in the simplified base set (default: 3000)")
    g.add_argument("--boundary", choices=("mincut", "argmax"), default="mincut",
                   help="boundary refinement inside the fuzzy band (default: mincut)")
    g.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")


def _method_kwargs(args: argparse.Namespace) -> dict:
    return dict(
        n_parts=args.parts,
        max_depth=args.depth,
        mode=args.mode,
        graph=args.graph,
        n_neighbors=args.neighbors,
        base_size=args.base_size,
        boundary=args.boundary,
        random_state=args.seed,
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pointparts`` command."""
    parser = argparse.ArgumentParser(
        prog="pointparts",
        description="Decompose point-sampled 3D objects into a hierarchy of meaningful parts.",
    )
    parser.add_argument("--version", action="version", version=f"pointparts {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    parser.add_argument("-v", "--verbose", action="store_true", help="detailed log on stderr")
    parser.add_argument("--debug", action="store_true", help="show the traceback of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("decompose", help="decompose a point cloud or mesh into parts")
    p.add_argument("input", type=Path, help="point cloud or mesh (see 'pointparts formats')")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="points with labels, levels and part colours; format by suffix "
                        "(.ply, .pcd, .las/.laz, .xyz/.txt/.csv, .npy/.npz)")
    p.add_argument("--labels", type=Path, default=None, help="one label per input point (.txt or .npy)")
    p.add_argument("--tree", type=Path, default=None, help="part tree as JSON")
    p.add_argument("--face-labels", type=Path, default=None, metavar="OUT.txt",
                   help="for a mesh input: one label per face (.txt, one per line, or .npy)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    g = p.add_argument_group("input")
    g.add_argument("--sample", type=int, default=50000, metavar="N",
                   help="points sampled on the surface of a mesh input (default: 50000)")
    g.add_argument("--vertices", action="store_true",
                   help="use a mesh's vertices (area-weighted normals) instead of sampling its surface")
    _add_decompose_options(p)
    p.set_defaults(func=_run_decompose)

    p = sub.add_parser("formats", help="list the file formats that can be read and written")
    p.set_defaults(func=_run_formats)

    p = sub.add_parser("demo", help="decompose the bundled example and write the results")
    p.add_argument("-o", "--output-dir", type=Path, default=Path("pointparts-demo"),
                   help="folder for the outputs (default: ./pointparts-demo)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    _add_decompose_options(p)
    p.set_defaults(func=_run_demo)
    return parser


def _decompose_file(args: argparse.Namespace, source: Path, outputs: dict[str, Path | None]) -> tuple:
    """Read ``source``, decompose it, write the requested outputs; return (data, result, seconds)."""
    from .io import (
        check_output_path,
        read_points,
        write_face_labels,
        write_labels,
        write_result_points,
        write_tree,
        writer_for,
    )

    # Refuse unwritable outputs before the work, not after it.
    for key, path in outputs.items():
        if path is not None:
            check_output_path(path, overwrite=args.overwrite)
            if key == "output":
                writer_for(path)
    start = time.perf_counter()
    data = read_points(source, sample=getattr(args, "sample", 50000),
                       vertices=getattr(args, "vertices", False), random_state=args.seed)
    if outputs.get("face_labels") is not None and data.faces is None:
        msg = f"{source}: --face-labels needs a mesh input (.off, .obj, .stl or a PLY with faces)"
        raise InvalidInputError(msg)
    from .decompose import decompose

    result = decompose(data.points, data.normals, progress=not args.quiet, **_method_kwargs(args))
    seconds = time.perf_counter() - start
    if outputs.get("output") is not None:
        write_result_points(outputs["output"], data, result, overwrite=args.overwrite)
    if outputs.get("labels") is not None:
        write_labels(outputs["labels"], result.labels, overwrite=args.overwrite)
    if outputs.get("tree") is not None:
        write_tree(outputs["tree"], result.tree, overwrite=args.overwrite)
    if outputs.get("face_labels") is not None:
        write_face_labels(outputs["face_labels"], data, result.labels, overwrite=args.overwrite)
    return data, result, seconds


def _run_decompose(args: argparse.Namespace) -> int:
    outputs = {"output": args.output, "labels": args.labels, "tree": args.tree,
               "face_labels": args.face_labels}
    if all(v is None for v in outputs.values()):
        log.warning("no output requested (-o, --labels, --tree or --face-labels): the result is not saved")
    data, result, seconds = _decompose_file(args, args.input, outputs)
    print(f"{args.input}: {len(data.points)} points, {result.n_parts} parts, "
          f"{result.max_depth} levels, {seconds:.2f} s")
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
    from .datasets import demo_path

    out = args.output_dir
    out.mkdir(parents=True, exist_ok=True)
    outputs = {"output": out / "demo_parts.ply", "labels": out / "demo_labels.txt", "tree": out / "demo_tree.json"}
    data, result, seconds = _decompose_file(args, demo_path(), outputs)
    print(f"demo: wrote {', '.join(str(p) for p in outputs.values())}")
    print(f"demo: {len(data.points)} points, {result.n_parts} parts, {seconds:.2f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 1 failure, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING if args.quiet else (logging.DEBUG if args.verbose else logging.INFO)
    logging.basicConfig(level=level, format="pointparts: %(message)s", stream=sys.stderr, force=True)
    try:
        return args.func(args)
    except (PointpartsError, OSError) as exc:
        if args.debug:
            raise
        print(f"pointparts: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pointparts: interrupted", file=sys.stderr)
        return 130
