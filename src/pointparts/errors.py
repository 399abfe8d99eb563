"""Exception and warning classes of pointparts."""

from __future__ import annotations

__all__ = [
    "PointpartsError",
    "InvalidInputError",
    "FileFormatError",
    "NotClosedError",
    "NotFittedError",
    "MissingDependencyError",
    "PointpartsWarning",
]


class PointpartsError(Exception):
    """Base class of every error raised by pointparts."""


class InvalidInputError(PointpartsError, ValueError):
    """An array or option given to the library is not usable."""


class FileFormatError(PointpartsError, ValueError):
    """A file is malformed, truncated or of an unsupported kind."""


class NotClosedError(InvalidInputError):
    """The cloud does not enclose a volume, so a method that needs an inside does not apply."""


class NotFittedError(PointpartsError, ValueError, AttributeError):
    """An estimator's results were asked for before ``fit`` was called."""


class MissingDependencyError(PointpartsError, ImportError):
    """An optional dependency needed by a feature is not installed."""


class PointpartsWarning(RuntimeWarning):
    """A recoverable oddity of the input, such as a disconnected graph."""
