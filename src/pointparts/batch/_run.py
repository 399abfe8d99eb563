"""Run a batch: every input file decomposed by a Dask worker, a manifest row for each."""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import logging
import os
import shutil
import tempfile
import time
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .._file import decompose_file
from ..errors import InvalidInputError, MissingDependencyError, PointpartsError
from ._engine import dask_client, require_distributed, worker_name
from ._inputs import BatchInput, find_inputs, output_paths
from ._manifest import MANIFEST_NAME, BatchRecord, ManifestLog, read_manifest

__all__ = ["decompose_files"]

log = logging.getLogger("pointparts")

_TEMP_MARK = ".pointparts-"


def _one_line(exc: BaseException, source: Path) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, (PointpartsError, OSError)):
        text = f"{type(exc).__name__}: {text}"
    return text if text.startswith(str(source)) else f"{source}: {text}"


def _decompose_job(job: dict[str, Any]) -> dict[str, Any]:
    """The task a worker runs for one file: outputs staged in a hidden folder, renamed when all are made.

    It never raises for a bad file: the error is returned in the record.
    """
    start = time.perf_counter()
    source, outputs = Path(job["input"]), {k: Path(p) for k, p in job["outputs"].items()}
    record: dict[str, Any] = {"status": "failed", "worker": worker_name()}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            folder = next(iter(outputs.values())).parent
            folder.mkdir(parents=True, exist_ok=True)
            if not job["overwrite"]:
                for path in outputs.values():
                    if path.exists():
                        msg = f"{path}: output file exists (--resume keeps it, --overwrite replaces it)"
                        raise InvalidInputError(msg)
            stage = Path(tempfile.mkdtemp(prefix=f".{source.stem}{_TEMP_MARK}", dir=folder))
            try:
                staged = {kind: stage / path.name for kind, path in outputs.items()}
                # The worker owns one core: the method's own process pool stays off.
                options = {**job["options"], "n_jobs": 1}
                data, result, _ = decompose_file(source, staged, sample=job["sample"],
                                                 vertices=job["vertices"], **options)
                if "png" in staged:
                    from ..viz import save_png

                    save_png(staged["png"], data.points, result, title=source.name)
                for kind, path in staged.items():
                    os.replace(path, outputs[kind])
            finally:
                shutil.rmtree(stage, ignore_errors=True)
        record.update(status="done", points=len(data.points), parts=result.n_parts)
        record["warnings"] = " | ".join(dict.fromkeys(" ".join(str(w.message).split()) for w in caught))
    except Exception as exc:  # a bad file is a failed row; the batch goes on
        record["error"] = _one_line(exc, source)
    record["seconds"] = time.perf_counter() - start
    return record


def _digest(options: dict[str, Any], **reading: Any) -> str:
    """A digest of everything the outputs depend on: decompose()'s options with their defaults filled in.

    Raises InvalidInputError for an unknown method or fallback.
    """
    import inspect

    from .._decompose import decompose
    from .._options import resolve_method

    settings = {name: p.default for name, p in inspect.signature(decompose).parameters.items()
                if p.kind is p.KEYWORD_ONLY and name not in ("n_jobs", "progress")}
    settings.update(options, **reading)
    settings["method"] = resolve_method(settings["method"])
    if settings["fallback"] is not None:
        settings["fallback"] = resolve_method(settings["fallback"], name="fallback")
    return hashlib.sha1(repr(sorted(settings.items())).encode()).hexdigest()[:12]


def _stat(path: Path) -> tuple[int | None, int | None]:
    try:
        st = path.stat()
    except OSError:
        return None, None
    return st.st_size, st.st_mtime_ns


def _complete(old: BatchRecord | None, new: BatchRecord) -> bool:
    """Whether an earlier run's record still stands: same input file, same options, all outputs there."""
    return (old is not None and old.status in ("done", "skipped") and old.size == new.size
            and old.mtime_ns == new.mtime_ns and old.options == new.options
            and set(old.outputs) == set(new.outputs) and all(p.is_file() for p in new.outputs))


def _remove_staging(record: BatchRecord) -> None:
    """Remove what a killed worker left in its staging folder (never a finished output)."""
    if record.outputs:
        for leftover in record.outputs[0].parent.glob(f".{record.input.stem}{_TEMP_MARK}*"):
            shutil.rmtree(leftover, ignore_errors=True)


@contextlib.contextmanager
def _progress_bar(enabled: bool, total: int) -> Iterator[Any]:
    """Yield ``update(done, failed)`` and ``say(error)``; a rich bar over the files on stderr if enabled.

    Errors are logged (``pointparts: error: FILE: problem`` under the command line), or printed
    above the bar.
    """
    if not enabled:
        yield (lambda done, failed: None), (lambda error: log.warning("error: %s", error))
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn("batch"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[done]} done, {task.fields[failed]} failed, {task.fields[rate]},"),
               TimeElapsedColumn(), TextColumn("elapsed,"), TimeRemainingColumn(), TextColumn("left"))
    start = time.perf_counter()
    with Progress(*columns, console=Console(stderr=True), transient=False) as progress:
        task = progress.add_task("files", total=total, done=0, failed=0, rate="- files/min")

        def update(done: int, failed: int) -> None:
            minutes = (time.perf_counter() - start) / 60
            progress.update(task, completed=done + failed, done=done, failed=failed,
                            rate=f"{(done + failed) / minutes:.1f} files/min" if minutes > 0 else "")

        def say(error: str) -> None:
            line = f"pointparts: error: {error}"
            progress.console.print(line, markup=False, highlight=False, soft_wrap=True)

        yield update, say


def decompose_files(
    paths: Sequence[str | os.PathLike],
    out_dir: str | os.PathLike,
    *,
    client: Any = None,
    scheduler: str | None = None,
    workers: int | None = None,
    memory_limit: str | int = "auto",
    pattern: str = "**/*",
    format: str | None = "ply",
    labels: bool = False,
    tree: bool = False,
    face_labels: bool = False,
    png: bool = False,
    sample: int = 50000,
    vertices: bool = False,
    overwrite: bool = False,
    resume: bool = False,
    progress: bool = False,
    dashboard: bool = False,
    **options: Any,
) -> list[BatchRecord]:
    """Decompose many files on Dask workers, writing what ``pointparts decompose`` writes for each.

    Every input is read, decomposed and written by a worker (paths, not arrays, travel), with
    the same code and so the same labels as ``pointparts decompose``; its outputs mirror the
    input tree under ``out_dir``, and ``out_dir/pointparts-batch.csv`` gets one row per file.
    A file that fails (bad input, or its worker died) is a failed record; the others go on.

    Parameters
    ----------
    paths : sequence of path
        Files, folders (searched with ``pattern``) or lists of paths (a text file with one
        path per line, or a CSV with an ``input`` column such as an earlier manifest).
    out_dir : path
        Output folder (created).
    client : distributed.Client, default=None
        Run on this client's cluster (left open). None: ``scheduler``, or a new local cluster.
    scheduler : str, default=None
        Address of a running Dask scheduler (``tcp://host:8786``).
    workers : int, default=None
        Worker processes of the local cluster (default: one per core, one thread each).
    memory_limit : str or int, default="auto"
        Memory of each local worker; a worker past it is restarted and its file fails.
    pattern : str, default="**/*"
        Glob pattern of the files in a folder (``**`` recurses); unknown formats are left out.
    format : str or None, default="ply"
        Format of the points written with their labels, levels and colours
        (``NAME.parts.<format>``); None writes none.
    labels, tree, face_labels, png : bool, default=False
        Also write ``NAME.labels.txt``, ``NAME.tree.json``, ``NAME.face-labels.txt`` (mesh
        inputs) and ``NAME.png``.
    sample, vertices : int, bool
        How a mesh input becomes points (as ``pointparts decompose``).
    overwrite : bool, default=False
        Replace existing outputs and manifest.
    resume : bool, default=False
        Keep the files an earlier run into ``out_dir`` finished, when the input's size and
        modification time, the options and the outputs are unchanged (status "skipped"); redo
        the others.
    progress : bool, default=False
        A progress bar over the files on stderr.
    dashboard : bool, default=False
        Log the address of the Dask dashboard.
    **options
        Keywords of :func:`pointparts.decompose` (``method``, ``n_parts``, ...);
        ``random_state`` must be an int or None. Workers run with ``n_jobs=1``.

    Returns
    -------
    list of BatchRecord
        One per input file, in input order.

    Raises
    ------
    InvalidInputError
        If no input is found, an input is missing, two inputs would write the same outputs,
        nothing is to be written, the manifest exists without ``resume`` or ``overwrite``, or
        an option is invalid.
    MissingDependencyError
        Without Dask (``pip install "pointparts[batch]"``), or matplotlib for ``png``.
    KeyboardInterrupt
        When interrupted: finished files keep their outputs and rows, the others leave none.
    """
    from ..io import writer_for

    if client is None:
        require_distributed()
    out_dir = Path(out_dir)
    if format is not None:
        writer_for(f"points.{format}")
    elif not (labels or tree or face_labels or png):
        msg = "nothing to write: give a format for the points, or labels, tree, face_labels or png"
        raise InvalidInputError(msg)
    if png and importlib.util.find_spec("matplotlib") is None:
        msg = "--png needs matplotlib: pip install pointparts[render]"
        raise MissingDependencyError(msg)
    seed = options.get("random_state", 0)
    if seed is not None and not isinstance(seed, int):
        msg = f"random_state must be an int or None in a batch (one seed for every file), got {seed!r}"
        raise InvalidInputError(msg)
    options.pop("n_jobs", None)
    options.pop("progress", None)
    inputs: list[BatchInput] = find_inputs(list(paths), pattern=pattern, out_dir=out_dir)
    if not inputs:
        msg = f"no input files in {', '.join(str(p) for p in paths)} (pattern {pattern!r})"
        raise InvalidInputError(msg)
    manifest = out_dir / MANIFEST_NAME
    if manifest.exists() and not (resume or overwrite):
        msg = f"{manifest}: exists; use --resume to go on with that run or --overwrite to redo it"
        raise InvalidInputError(msg)
    earlier = read_manifest(manifest) if resume and manifest.is_file() else {}
    digest = _digest(options, sample=sample, vertices=vertices)
    out_dir.mkdir(parents=True, exist_ok=True)

    records: list[BatchRecord] = []
    jobs: dict[int, dict[str, Any]] = {}
    for i, entry in enumerate(inputs):
        outputs = output_paths(entry, out_dir, format=format, labels=labels, tree=tree,
                               face_labels=face_labels, png=png)
        size, mtime_ns = _stat(entry.path)
        record = BatchRecord(entry.path, tuple(outputs.values()), "failed", size=size, mtime_ns=mtime_ns,
                             options=digest)
        old = earlier.get(entry.path)
        if _complete(old, record):
            record.status = "skipped"
            record.points, record.parts, record.seconds = old.points, old.parts, old.seconds
            record.worker, record.warnings = old.worker, old.warnings
        else:
            jobs[i] = {"input": str(entry.path), "outputs": {k: str(p) for k, p in outputs.items()},
                       "options": options, "sample": sample, "vertices": vertices,
                       "overwrite": overwrite or resume}
        records.append(record)

    finished = [r for r in records if r.status == "skipped"]
    book = ManifestLog(manifest, finished)
    settled: set[int] = set()
    try:
        if jobs:
            _run_jobs(jobs, records, book, settled, client=client, scheduler=scheduler, workers=workers,
                      memory_limit=memory_limit, progress=progress, dashboard=dashboard)
    finally:
        for i in jobs:
            if records[i].status != "done":
                _remove_staging(records[i])
        book.close([r for i, r in enumerate(records) if i not in jobs or i in settled])
    return records


def _run_jobs(jobs: dict[int, dict[str, Any]], records: list[BatchRecord], book: ManifestLog,
              settled: set[int], **engine: Any) -> None:
    """Run the jobs, one in flight per worker thread; fill their records as they finish.

    Keeping no more tasks in flight than there are threads means a worker holds only the file
    it works on, so a worker that dies fails that file alone, and the scheduler holds a few
    tasks however long the batch. On interrupt, the tasks in flight are cancelled.
    """
    progress, dashboard = engine.pop("progress"), engine.pop("dashboard")
    with dask_client(dashboard=dashboard, **engine) as client, \
            _progress_bar(progress, len(jobs)) as (update, say):
        from distributed import as_completed

        token = hashlib.sha1(f"{os.getpid()} {time.time()}".encode()).hexdigest()[:8]
        waiting = iter(jobs)
        futures: dict[Any, int] = {}

        def top_up(queue: Any) -> None:
            width = max(1, sum(client.nthreads().values()))
            while len(futures) < width and (i := next(waiting, None)) is not None:
                key = f"pointparts-batch-{token}-{i}"
                future = client.submit(_decompose_job, jobs[i], key=key, pure=False)
                futures[future] = i
                queue.add(future)

        counts = {"done": 0, "failed": 0}
        queue = as_completed()
        try:
            top_up(queue)
            for future in queue:
                i = futures.pop(future)
                record = records[i]
                try:
                    outcome = future.result()
                except Exception as exc:  # the worker died (out of memory?) or was lost
                    why = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                    outcome = {"status": "failed",
                               "error": f"{record.input}: its worker died or was lost ({why})"}
                future.release()
                for key, value in outcome.items():
                    setattr(record, key, value)
                settled.add(i)
                counts[record.status] += 1
                book.add(record)
                if record.status == "failed":
                    say(record.error)
                update(counts["done"], counts["failed"])
                top_up(queue)
        except BaseException:
            client.cancel(list(futures))
            raise
