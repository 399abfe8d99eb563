"""``method="fuzzy"``: Laga et al. 2005, hierarchical fuzzy clustering and cuts on points.

The stages: progressive simplification to a base set (:mod:`pointparts.fuzzy.simplify`), the
shared graph tools (:mod:`pointparts.graph`), fuzzy c-medoids on the all-pairs distances
(:mod:`pointparts.fuzzy.clustering`) and the priority-queue hierarchy with min-cut
boundaries (:mod:`pointparts.fuzzy.hierarchy`); :func:`fuzzy_decomposition` runs them all.
"""

from __future__ import annotations

from .._options import Method, register_method
from ._pipeline import FuzzyOptions, fuzzy_decomposition, run
from .clustering import FuzzyPartition, choose_representatives, fuzzy_partition, memberships
from .hierarchy import BaseHierarchy, SplitOptions, build_hierarchy
from .simplify import BaseSet, simplify

__all__ = ["BaseHierarchy", "BaseSet", "FuzzyOptions", "FuzzyPartition", "SplitOptions", "build_hierarchy",
           "choose_representatives", "fuzzy_decomposition", "fuzzy_partition", "memberships", "simplify"]

register_method(Method(name="fuzzy", options=FuzzyOptions, run=run,
                       summary="the paper's hierarchical fuzzy clustering and cuts (Laga et al. 2005)"))
