"""pointparts: hierarchical decomposition of point-sampled 3D objects into parts.

The public names below are imported on first use (PEP 562), so ``import pointparts`` and
``pointparts --version`` do not load numpy, scipy and the methods until they are needed.
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (type checkers read it the same)
__version__ = "0.1.0"

_SOURCES = {
    "METHODS": "._options",
    "MethodOptions": "._options",
    "PartDecomposer": "._decompose",
    "decompose": "._decompose",
    "ConvexityOptions": ".convexity",
    "FuzzyOptions": ".fuzzy",
    "FileFormatError": ".errors",
    "InvalidInputError": ".errors",
    "MissingDependencyError": ".errors",
    "NotClosedError": ".errors",
    "NotFittedError": ".errors",
    "PointpartsError": ".errors",
    "PointpartsWarning": ".errors",
    "PointCloudData": ".io",
    "load_result": ".io",
    "read_points": ".io",
    "write_points": ".io",
    "Decomposition": ".result",
    "PartTree": ".result",
    "relabel_sequential": ".result",
    "tree_from_levels": ".result",
    "MeshSample": ".sampling",
    "sample_surface": ".sampling",
    "render_levels": ".viz",
    "save_png": ".viz",
    "viewer_figure": ".viz",
    "write_html": ".viz",
}
"""Where each public name lives: ``pointparts.<name>`` is ``<module>.<name>``."""

_SUBMODULES = ("datasets", "evaluation", "io")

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

if TYPE_CHECKING:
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


def __getattr__(name: str) -> Any:
    if name in _SOURCES:
        if name == "METHODS":  # the registry is filled by importing the methods (their options only)
            importlib.import_module(".convexity", __name__)
            importlib.import_module(".fuzzy", __name__)
        value = getattr(importlib.import_module(_SOURCES[name], __name__), name)
    elif name in _SUBMODULES or name == "benchmark":  # benchmark: pointparts < 0.2 (now evaluation.psb)
        value = importlib.import_module(f".{name}", __name__)
    else:
        msg = f"module 'pointparts' has no attribute {name!r}"
        raise AttributeError(msg)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
