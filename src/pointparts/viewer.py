"""Moved to :mod:`pointparts.viz.html`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.viz.html")
