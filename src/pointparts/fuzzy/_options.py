"""The fuzzy method's options (numpy only, no scipy: the command line lists them before it reads)."""

from __future__ import annotations

from dataclasses import dataclass

from .._options import Boolean, Interval, MethodOptions, OneOf, option
from .._validation import MIN_POINTS

__all__ = ["FuzzyOptions"]


@dataclass(frozen=True)
class FuzzyOptions(MethodOptions):
    """Options of ``method="fuzzy"``: Laga et al. 2005 after Katz and Tal 2003 (see the README).

    The paper's symbols: δ (``delta``), η (``eta_convex``, ``eta_concave``); γ
    (``variation_weight``) and ε (``color_weight``) weigh the surface-variation and colour
    terms, which the paper names but does not use (both off by default; docs/BENCHMARK.md).
    """

    method = "fuzzy"

    mode: str = option("kway", OneOf(("kway", "binary")),
                       "k children per split, k from G(k); or the paper's two-way splits", flag="--mode")
    graph: str = option("delaunay", OneOf(("delaunay", "knn")),
                        "neighbourhood graph on the base set: local Delaunay one-rings, or k-NN",
                        flag="--graph")
    n_neighbors: int = option(22, Interval(int, 3), "K of either graph", flag="--neighbors")
    base_size: int = option(3000, Interval(int, MIN_POINTS),
                            "points of the simplified base set; every input point keeps its patch",
                            flag="--base-size")
    delta: float = option(0.02, Interval(float, 0.0, 1.0),
                          "weight of the geodesic term against the angular term in eq. (1)", flag="--delta",
                          symbol="δ")
    eta_convex: float = option(0.1, Interval(float, 0.0), "η of eq. (3) for convex pairs",
                               flag="--eta-convex", symbol="η")
    eta_concave: float = option(1.0, Interval(float, 0.0), "η of eq. (3) for concave pairs",
                                flag="--eta-concave", symbol="η")
    concavity: str = option("either", OneOf(("either", "sum")),
                            "a pair is concave when either point lies above the other's tangent plane, or "
                            "by the specification's symmetric sum", flag="--concavity")
    priority: str = option("sized", OneOf(("sized", "paper")),
                           "queue weight: eq. (5) times the part's share of points, or eq. (5) alone",
                           flag="--priority")
    medoid_power: float = option(2.0, Interval(float, 0.0),
                                 "exponent of the memberships in the representative update (1: Katz & Tal)")
    average_refine: bool = option(True, Boolean(),
                                  "Katz & Tal's average-distance stabiliser of the memberships")
    max_parts: int = option(20, Interval(int, 1),
                            "cap on the number of parts when it is chosen automatically")
    variation_weight: float = option(0.0, Interval(float, 0.0),
                                     "γ: the angular term times (1 + γ · mean surface variation of the "
                                     "pair), the abstract's surface-variation term (0: off)", symbol="γ")
    color_weight: float = option(0.0, Interval(float, 0.0),
                                 "ε: weight of the colour difference in the edge distance, where the cloud "
                                 "has colours (0: off)", symbol="ε")
