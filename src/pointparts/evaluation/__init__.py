"""Scores against human segmentations: the Princeton Segmentation Benchmark's metrics and harness.

:mod:`pointparts.evaluation.metrics` holds the metrics (Rand Index, Hamming distance,
consistency errors, cut discrepancy); :mod:`pointparts.evaluation.psb` reads the benchmark's
files and runs a method over its models.
"""

from __future__ import annotations

from .metrics import (
    ConsistencyError,
    Cut,
    CutDiscrepancy,
    HammingDistance,
    consistency_error,
    contingency_table,
    cut_discrepancy,
    cut_discrepancy_points,
    hamming_distance,
    rand_index_error,
    segmentation_scores,
)

__all__ = ["ConsistencyError", "Cut", "CutDiscrepancy", "HammingDistance", "consistency_error",
           "contingency_table", "cut_discrepancy", "cut_discrepancy_points", "hamming_distance",
           "rand_index_error", "segmentation_scores"]
