"""Pictures of a decomposition: PNG of every level (matplotlib) and an offline HTML viewer (plotly)."""

from __future__ import annotations

from ._views import VIEWS, view_basis
from .html import viewer_figure, write_html
from .png import render_levels, save_png

__all__ = ["VIEWS", "render_levels", "save_png", "view_basis", "viewer_figure", "write_html"]
