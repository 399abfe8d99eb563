"""The module ``pointparts.decompose`` of pointparts < 0.2, now ``pointparts._decompose``; works until 0.3.

Importing it leaves ``pointparts.decompose`` callable, as the function it shadows.
"""

import sys

from ._decompose import MIN_POINTS, PartDecomposer, decompose
from ._moved import CallableModule, warn_moved

warn_moved(__name__, "pointparts (decompose, PartDecomposer)")
sys.modules[__name__].__class__ = CallableModule

__all__ = ["MIN_POINTS", "PartDecomposer", "decompose"]
