"""``method="fuzzy"``: Laga et al. 2005, hierarchical fuzzy clustering and cuts on points.

The stages: progressive simplification to a base set (:mod:`pointparts.fuzzy.simplify`), the
shared graph tools (:mod:`pointparts.graph`), fuzzy c-medoids on the all-pairs distances
(:mod:`pointparts.fuzzy.clustering`) and the priority-queue hierarchy with min-cut
boundaries (:mod:`pointparts.fuzzy.hierarchy`); :func:`fuzzy_decomposition` runs them all.
"""

from __future__ import annotations

from .._options import LazyRun, Method, lazy_exports, register_method
from ._options import FuzzyOptions
from .simplify import BaseSet, simplify  # numpy only; and the name is the function, not the module

__all__ = ["BaseHierarchy", "BaseSet", "FuzzyOptions", "FuzzyPartition", "SplitOptions", "build_hierarchy",
           "choose_representatives", "fuzzy_decomposition", "fuzzy_partition", "memberships", "simplify"]

_SOURCES = {"fuzzy_decomposition": "._pipeline", "FuzzyPartition": ".clustering",
            "choose_representatives": ".clustering", "fuzzy_partition": ".clustering",
            "memberships": ".clustering", "BaseHierarchy": ".hierarchy", "SplitOptions": ".hierarchy",
            "build_hierarchy": ".hierarchy"}
"""Where each public name lives: imported when first used (the options need none of them)."""

register_method(Method(name="fuzzy", options=FuzzyOptions, run=LazyRun(f"{__name__}._pipeline"),
                       summary="the paper's hierarchical fuzzy clustering and cuts (Laga et al. 2005)"))


__getattr__, __dir__ = lazy_exports(__name__, _SOURCES, __all__)
