"""Batch runs: many files decomposed on Dask workers, on one machine or a cluster (docs/BATCH.md).

:func:`decompose_files` sends the paths of the input files to ``dask.distributed`` workers (a
local cluster of one process per core by default, or a running cluster); each worker reads,
decomposes and writes one file with :func:`decompose_file`, the code of ``pointparts
decompose``. A manifest records every file, and a run can be resumed. The scheduling, worker
restarts and dashboard are Dask's; this package only adds the per-file task, the output
layout and the manifest. Dask is an optional extra: ``pip install "pointparts[batch]"``.
"""

from __future__ import annotations

from .._file import decompose_file
from ._engine import dask_client
from ._inputs import BatchInput, find_inputs
from ._manifest import MANIFEST_NAME, BatchRecord
from ._run import decompose_files

__all__ = ["MANIFEST_NAME", "BatchInput", "BatchRecord", "dask_client", "decompose_file", "decompose_files",
           "find_inputs"]
