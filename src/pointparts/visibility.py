"""Moved to :mod:`pointparts.convexity.visibility`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.convexity.visibility")
