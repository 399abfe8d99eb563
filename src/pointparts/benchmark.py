"""Moved to :mod:`pointparts.evaluation.psb`; this path works until 0.3."""

from ._moved import alias

alias(__name__, "pointparts.evaluation.psb")
