"""Moved to :mod:`pointparts.viz` (and ``load_result`` to :mod:`pointparts.io`); works until 0.3."""

from ._moved import warn_moved

warn_moved(__name__, "pointparts.viz")

from .io.results import load_result  # noqa: E402
from .result import tree_from_levels  # noqa: E402
from .viz import VIEWS, render_levels, save_png, view_basis  # noqa: E402

__all__ = ["VIEWS", "load_result", "render_levels", "save_png", "tree_from_levels", "view_basis"]
