"""pointparts: hierarchical decomposition of point-sampled 3D objects into parts."""

from __future__ import annotations

from . import datasets
from .errors import (
    FileFormatError,
    InvalidInputError,
    MissingDependencyError,
    NotFittedError,
    PointpartsError,
    PointpartsWarning,
)
from .result import Decomposition, PartTree, relabel_sequential
from .sampling import MeshSample, sample_surface

__version__ = "0.1.0"

__all__ = [
    "Decomposition",
    "FileFormatError",
    "InvalidInputError",
    "MeshSample",
    "MissingDependencyError",
    "NotFittedError",
    "PartTree",
    "PointpartsError",
    "PointpartsWarning",
    "__version__",
    "datasets",
    "relabel_sequential",
    "sample_surface",
]
