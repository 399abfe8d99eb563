"""Moved to :mod:`pointparts.fuzzy.hierarchy`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.fuzzy.hierarchy")
