"""Array type aliases used in signatures and docstrings."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Points = NDArray[np.float64]
"""(n, 3) float64 point coordinates."""
Normals = NDArray[np.float64]
"""(n, 3) float64 unit normals."""
Labels = NDArray[np.int64]
"""(n,) int64 part labels."""
DistanceMatrix = NDArray[np.floating]
"""(m, m) float32/float64 pairwise distances."""

__all__ = ["ArrayLike", "DistanceMatrix", "Labels", "Normals", "Points"]
