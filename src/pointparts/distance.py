"""Moved to :mod:`pointparts.graph.distance`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.graph.distance")
