"""Old import paths of pointparts < 0.2, kept as thin aliases until 0.3."""

from __future__ import annotations

import importlib
import sys
import types
import warnings


def warn_moved(old: str, new: str) -> None:
    """Warn that module ``old`` is now ``new``."""
    warnings.warn(f"{old} is now {new}; the old path goes in 0.3", DeprecationWarning, stacklevel=3)


def alias(old: str, new: str) -> None:
    """Make module ``old`` the module ``new`` (``from old import x`` keeps working), with a warning."""
    warn_moved(old, new)
    sys.modules[old] = importlib.import_module(new)


class CallableModule(types.ModuleType):
    """A module that can be called like the function it was named after (``pointparts.decompose``)."""

    def __call__(self, *args, **kwargs):
        return self.decompose(*args, **kwargs)
