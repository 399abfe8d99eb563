"""pointparts: hierarchical decomposition of point-sampled 3D objects into parts."""

from __future__ import annotations

from . import benchmark, datasets, evaluation, io
from .decompose import PartDecomposer, decompose
from .errors import (
    FileFormatError,
    InvalidInputError,
    MissingDependencyError,
    NotFittedError,
    PointpartsError,
    PointpartsWarning,
)
from .io import PointCloudData, read_points, write_points
from .render import load_result, render_levels, save_png, tree_from_levels
from .result import Decomposition, PartTree, relabel_sequential
from .sampling import MeshSample, sample_surface
from .viewer import viewer_figure, write_html

__version__ = "0.1.0"

__all__ = [
    "Decomposition",
    "FileFormatError",
    "InvalidInputError",
    "MeshSample",
    "MissingDependencyError",
    "NotFittedError",
    "PartDecomposer",
    "PartTree",
    "PointCloudData",
    "PointpartsError",
    "PointpartsWarning",
    "__version__",
    "benchmark",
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
