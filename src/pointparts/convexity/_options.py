"""The convexity method's options (numpy only, no scipy: the command line lists them before it reads)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .._options import Interval, MethodOptions, OneOf, option
from .._validation import MIN_POINTS

if TYPE_CHECKING:
    from .merge import MergeRule

__all__ = ["ConvexityOptions"]


@dataclass(frozen=True)
class ConvexityOptions(MethodOptions):
    """Options of ``method="convexity"`` (weak convexity + creases + thickness).

    The paper symbols of the criteria: τ (``tau``), κ (``kappa``), σ (``sigma``); the
    over-segmentation's distance weighs its geodesic term by ``geodesic_weight`` (the role of
    the paper's δ, with its own value). Names before 0.2: ``smooth`` (now ``crease_free``),
    ``thickness`` (``thickness_ratio``), ``smooth_thickness`` (``crease_free_thickness_ratio``),
    ``delta`` (``geodesic_weight``).
    """

    method = "convexity"
    renamed = {"smooth": "crease_free", "thickness": "thickness_ratio",
               "smooth_thickness": "crease_free_thickness_ratio", "delta": "geodesic_weight"}

    n_samples: int = option(1000, Interval(int, 10), "farthest-point samples whose visibility is computed")
    resolution: int = option(128, Interval(int, 4), "cells along the longest side of the occupancy grid")
    n_pieces: int = option(24, Interval(int, 1), "pieces of the over-segmentation (at least n_parts + 4)")
    n_runs: int = option(15, Interval(int, 1), "k-means runs of the over-segmentation, each merged; the run "
                         "whose parts agree most with the others' is kept")
    tau: float = option(0.9, Interval(float, 0.0, 1.0), "weak-convexity threshold of a merge (visible pairs)",
                        symbol="τ")
    kappa: float = option(0.2, Interval(float, 0.0),
                          "largest mean concave angular distance along a boundary a merge may cross",
                          symbol="κ")
    crease_free: float = option(0.02, Interval(float, 0.0),
                                "boundaries whose mean concave angular distance is below this merge even "
                                "when their union is not weakly convex (two sides of a wall)")
    crease_free_visibility: float | None = option(
        0.05, Interval(float, 0.0, 1.0, allow_none=True),
        "smallest fraction of visible pairs between the two parts of a crease-free merge (two sides "
        "of a wall see each other over its rim; a carved scan's shadows hide them, so not there); "
        "none: no floor")
    wrinkle_visibility: float | None = option(
        0.98, Interval(float, 0.0, 1.0, allow_none=True),
        "visible pairs from which a merge of parts whose own surface creases (by crease_free or more) "
        "crosses a boundary creased more than kappa (the union is convex, its crease one more wrinkle); "
        "none: kappa always applies")
    measure: str = option("cross", OneOf(("cross", "union")),
                          "visible pairs between the two parts, or within their union")
    thickness_ratio: float | None = option(2.0, Interval(float, 1.0, allow_none=True),
                                           "largest ratio of inner radii a merge may join; none: no "
                                           "thickness cue")
    crease_free_thickness_ratio: float | None = option(
        1.5, Interval(float, 1.0, allow_none=True),
        "the same for the crease-free merges (two sides of one wall are equally thick); "
        "none: thickness_ratio")
    wide_neck: float | None = option(
        3.5, Interval(float, 0.0, allow_none=True),
        "on a scan carved from its viewpoints, whose inner radii are the depths of shadows, a merge "
        "across a boundary creased less than crease_free that crosses at least this many edges of the "
        "samples' graph per square root of the two parts' geometric mean of samples skips the thickness "
        "test (a thin part meets its parent along a narrow neck); only with normals given (estimated "
        "ones smooth the creases) and not on closed clouds; none: never")
    girth_visibility: float | None = option(
        0.8, Interval(float, 0.0, 1.0, allow_none=True),
        "visible pairs from which a merge that kappa does not refuse, of two parts about equally thick "
        "(within girth_ratio) along a wide boundary (girth_width), is convex though below tau: a cut "
        "round a body's whole girth, not the narrow neck a part grows from; none (or thickness_ratio "
        "none): tau always applies")
    girth_ratio: float = option(1.25, Interval(float, 1.0), "largest ratio of the two parts' inner radii for "
                                "girth_visibility")
    girth_width: float = option(3.5, Interval(float, 0.0),
                                "edges of the samples' graph a boundary crosses, per square root of the two "
                                "parts' geometric mean of samples, for girth_visibility (counted as for "
                                "wide_neck)")
    crease_free_width: float | None = option(
        2.0, Interval(float, 0.0, allow_none=True),
        "edges of the samples' graph a crease-free merge that is not weakly convex must cross, per square "
        "root of the two parts' geometric mean of samples (counted as for wide_neck): two sides of a wall "
        "meet along its rim, a part that grows smoothly from another along a narrow neck; not on a scan "
        "carved from its viewpoints (shadows narrow the boundaries of one surface's pieces); none: no floor")
    crease_free_ratio: float | None = option(
        3.0, Interval(float, 1.0, allow_none=True),
        "boundaries creased less than this multiple of the crease inside the two parts (at most "
        "of crease_free) merge as crease free too (a faceted wall); none: crease_free alone")
    sigma: float = option(0.5, Interval(float, 1e-9), "width of the over-segmentation's distance kernel, a "
                          "fraction of the mean distance", symbol="σ")
    geodesic_weight: float = option(0.35, Interval(float, 0.0, 1.0),
                                    "weight of the geodesic term in the over-segmentation's distance")
    min_kink: float | None = option(0.3, Interval(float, 0.0, 2.0, allow_none=True),
                                    "smallest concave kink between neighbouring points that creases the "
                                    "samples' graph (a step narrower than their spacing); none: the "
                                    "samples' own normals only")
    min_step: float | None = option(
        0.5, Interval(float, 0.0, 1.0, allow_none=True),
        "on a scan carved from its viewpoints, a sample edge whose chord leaves its two ends' tangent plane "
        "by this sine of a tilt (their normals within about 25 degrees) creases the samples' graph: a step "
        "whose riser the view hid (a shaft's shoulder seen from its larger side); none: never")
    split_order: str = option("size", OneOf(("score", "size")),
                              "with more parts than the merge criterion gives, undo first the merges "
                              "made last, or those joining the smallest pair of clusters; with fewer, "
                              "merge first by score, or by doubt weighed by the clusters' sizes")
    reassign_margin: float | None = option(
        1.1, Interval(float, 1.0, allow_none=True),
        "a sample beside another part joins the part of whose samples it sees the largest share, when "
        "that share is more than this multiple of its own part's; none: the samples keep their pieces' "
        "parts")
    max_points: int = option(50_000, Interval(int, MIN_POINTS),
                             "a larger cloud is decomposed on a random subset of this many points")
    max_closed_points: int = option(20_000, Interval(int, MIN_POINTS),
                                    "a larger cloud is decomposed on a random subset of this many points "
                                    "when their winding numbers close it without a leak (else on one of "
                                    "max_points)")

    @property
    def merge_rule(self) -> MergeRule:
        """The merge criteria of these options."""
        from .merge import MergeRule

        return MergeRule(tau=self.tau, kappa=self.kappa, crease_free=self.crease_free, measure=self.measure,
                         thickness_ratio=self.thickness_ratio,
                         crease_free_thickness_ratio=self.crease_free_thickness_ratio,
                         split_order=self.split_order,
                         crease_free_ratio=self.crease_free_ratio,
                         wrinkle_visibility=self.wrinkle_visibility,
                         crease_free_visibility=self.crease_free_visibility,
                         girth_visibility=self.girth_visibility, girth_ratio=self.girth_ratio,
                         girth_width=self.girth_width, crease_free_width=self.crease_free_width)
