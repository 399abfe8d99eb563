"""Moved to :mod:`pointparts.graph.geodesic`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.graph.geodesic")
