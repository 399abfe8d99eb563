"""pointparts: hierarchical decomposition of point-sampled 3D objects into parts."""

from __future__ import annotations

from typing import Any

from . import datasets, evaluation, io
from ._decompose import PartDecomposer, decompose
from ._options import METHODS, MethodOptions
from .convexity import ConvexityOptions
from .errors import (
    FileFormatError,
    InvalidInputError,
    MissingDependencyError,
    NotClosedError,
    NotFittedError,
    PointpartsError,
    PointpartsWarning,
)
from .fuzzy import FuzzyOptions
from .io import PointCloudData, load_result, read_points, write_points
from .result import Decomposition, PartTree, relabel_sequential, tree_from_levels
from .sampling import MeshSample, sample_surface
from .viz import render_levels, save_png, viewer_figure, write_html

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "ConvexityOptions",
    "Decomposition",
    "FileFormatError",
    "FuzzyOptions",
    "InvalidInputError",
    "MeshSample",
    "MethodOptions",
    "MissingDependencyError",
    "NotClosedError",
    "NotFittedError",
    "PartDecomposer",
    "PartTree",
    "PointCloudData",
    "PointpartsError",
    "PointpartsWarning",
    "__version__",
    "datasets",
    "decompose",
    "evaluation",
    "io",
    "load_result",
    "read_points",
    "relabel_sequential",
    "render_levels",
    "sample_surface",
    "save_png",
    "tree_from_levels",
    "viewer_figure",
    "write_html",
    "write_points",
]


def __getattr__(name: str) -> Any:
    if name == "benchmark":  # pointparts < 0.2; now pointparts.evaluation.psb
        from . import benchmark

        return benchmark
    msg = f"module 'pointparts' has no attribute {name!r}"
    raise AttributeError(msg)
