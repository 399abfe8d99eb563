"""The manifest of a batch, ``OUTDIR/pointparts-batch.csv``: one row per input file.

Rows are appended (and flushed) as files finish, so a run that is stopped keeps what it did;
at the end the file is rewritten in input order through a temporary file renamed into place.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

from ..io._atomic import atomic_output

__all__ = ["COLUMNS", "MANIFEST_NAME", "BatchRecord", "ManifestLog", "read_manifest", "write_manifest"]

MANIFEST_NAME = "pointparts-batch.csv"
COLUMNS = ("input", "outputs", "status", "error", "points", "parts", "seconds", "worker", "warnings",
           "size", "mtime_ns", "options")
"""Columns: outputs relative to the output folder, separated by ``;``; status done, failed or
skipped; size and mtime_ns of the input and a digest of the options, which ``resume`` compares."""


@dataclass
class BatchRecord:
    """What happened to one input file.

    Attributes
    ----------
    input : Path
        The input file (absolute).
    outputs : tuple of Path
        Its output files (absolute); written only when ``status`` is done or skipped.
    status : {"done", "failed", "skipped"}
        Skipped: done by an earlier run (``resume``) and unchanged since.
    error : str
        One line, empty unless failed.
    points, parts : int or None
        Points read and final parts.
    seconds : float or None
        Time spent on the file by its worker.
    worker : str
        Address of the Dask worker that ran it.
    warnings : str
        The method's warnings, one line (such as a fallback to another method).
    size, mtime_ns : int or None
        The input's size and modification time when it was read.
    options : str
        Digest of the options the outputs were made with.
    """

    input: Path
    outputs: tuple[Path, ...]
    status: str
    error: str = ""
    points: int | None = None
    parts: int | None = None
    seconds: float | None = None
    worker: str = ""
    warnings: str = ""
    size: int | None = None
    mtime_ns: int | None = None
    options: str = ""

    def row(self, out_dir: Path) -> dict[str, str]:
        """The CSV row, outputs relative to ``out_dir``."""
        def text(v: object) -> str:
            return "" if v is None else (f"{v:.3f}" if isinstance(v, float) else str(v))

        outputs = ";".join(os.path.relpath(p, out_dir) for p in self.outputs)
        return {"input": str(self.input), "outputs": outputs, "status": self.status, "error": self.error,
                "points": text(self.points), "parts": text(self.parts), "seconds": text(self.seconds),
                "worker": self.worker, "warnings": self.warnings, "size": text(self.size),
                "mtime_ns": text(self.mtime_ns), "options": self.options}

    @classmethod
    def from_row(cls, row: dict[str, str], out_dir: Path) -> BatchRecord:
        """Read back a row written by :meth:`row`; raise ValueError if it is malformed."""
        def number(key: str, kind: type) -> int | float | None:
            return kind(row[key]) if row.get(key) else None

        if row.get("status") not in ("done", "failed", "skipped") or not row.get("input"):
            msg = f"not a manifest row: {row}"
            raise ValueError(msg)
        outputs = tuple(out_dir / p for p in row["outputs"].split(";") if p) if row.get("outputs") else ()
        return cls(input=Path(row["input"]), outputs=outputs, status=row["status"],
                   error=row.get("error", ""),
                   points=number("points", int), parts=number("parts", int), seconds=number("seconds", float),
                   worker=row.get("worker", ""), warnings=row.get("warnings", ""),
                   size=number("size", int), mtime_ns=number("mtime_ns", int), options=row.get("options", ""))


def read_manifest(path: Path) -> dict[Path, BatchRecord]:
    """The rows of a manifest by input; a row cut short by a stopped run is left out (last one wins)."""
    records: dict[Path, BatchRecord] = {}
    with open(path, encoding="utf-8", newline="") as handle:
        for row in csv.DictReader(handle):
            try:
                record = BatchRecord.from_row(row, path.parent)
            except (ValueError, TypeError, KeyError):
                continue
            records[record.input] = record
    return records


def write_manifest(path: Path, records: list[BatchRecord]) -> None:
    """Write (replace) the manifest with ``records``, through a temporary file."""
    import io

    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for record in records:
        writer.writerow(record.row(path.parent))
    with atomic_output(path, overwrite=True) as handle:
        handle.write(text.getvalue().encode("utf-8"))


class ManifestLog:
    """The manifest of a running batch: rows appended and flushed as files finish."""

    def __init__(self, path: Path, first: list[BatchRecord]) -> None:
        write_manifest(path, first)
        self.path = path
        self._handle = open(path, "a", encoding="utf-8", newline="")
        self._writer = csv.DictWriter(self._handle, fieldnames=COLUMNS, lineterminator="\n")

    def add(self, record: BatchRecord) -> None:
        self._writer.writerow(record.row(self.path.parent))
        self._handle.flush()

    def close(self, records: list[BatchRecord]) -> None:
        """Rewrite the manifest with ``records`` (in input order)."""
        self._handle.close()
        write_manifest(self.path, records)
