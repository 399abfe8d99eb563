"""Moved to :mod:`pointparts.convexity.inside`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.convexity.inside")
