"""``method="convexity"``: parts by weak convexity, joined with the paper's concave-crease cue.

A part is *weakly convex* when most pairs of its surface samples see each other through the
inside of the object (Asafi, Goren and Cohen-Or 2013; van Kaick et al. 2014 on oriented
clouds). The method:

1. an occupancy grid of the cloud from its winding numbers (:mod:`pointparts.convexity.inside`),
   or, for a single view (a scan from one side), free space carved along its sensor rays
   (:mod:`pointparts.convexity.carving`);
2. farthest-point samples and their visibility matrix (:mod:`pointparts.convexity.visibility`);
3. an over-segmentation of the samples by spectral clustering of visibility times a kernel of
   the paper's geodesic-plus-angular distance (:func:`over_segment`), its k-means run
   ``n_runs`` times and every run merged (step 4), keeping the run whose parts agree most
   with the others';
4. greedy merging of adjacent pieces, best first, while the union stays weakly convex (visible
   pairs ≥ τ), no concave crease separates them (mean angular distance along their boundary
   ≤ κ) and they are about as thick (inner radius within a factor of 2), or from fewer visible
   pairs when they are equally thick and meet along a wide boundary (a cut round a body's
   girth) (:func:`merge_pieces`, :class:`MergeRule`); the merge order, read backwards, is the tree;
5. the samples beside another part join the part they see the largest share of
   (:func:`pointparts.convexity.merge.reassign_by_sight`); every point takes the label of its
   geodesically nearest sample, and the boundaries between final parts are placed by a minimum
   cut in a band about a sample spacing wide either side of them
   (:func:`pointparts.graph.refine_boundaries`), cheap along concave edges.

A cloud of more than ``max_closed_points`` (20,000) points that a random subset of that many
closes without a leak is decomposed on that subset; another cloud of more than ``max_points``
(50,000) on a random subset of that many (a scan is carved better from more points). Every
other point takes the label of its nearest subset point. Convexity is undefined for a
cloud that neither encloses a volume nor is one view, when no viewpoint is given (several
scans merged without their viewpoints): the method raises
:class:`pointparts.errors.NotClosedError`, and :func:`pointparts.decompose` falls back to its
``fallback`` method.
"""

from __future__ import annotations

from .._options import LazyRun, Method, lazy_exports, register_method
from ._options import ConvexityOptions

__all__ = ["ConvexityOptions", "MergeRule", "MergeTree", "OccupancyGrid", "convexity_decomposition",
           "farthest_point_samples", "merge_pieces", "occupancy_grid", "over_segment", "visibility_matrix"]

_SOURCES = {"convexity_decomposition": "._pipeline", "OccupancyGrid": ".inside", "occupancy_grid": ".inside",
            "MergeRule": ".merge", "MergeTree": ".merge", "merge_pieces": ".merge", "over_segment": ".merge",
            "farthest_point_samples": ".visibility", "visibility_matrix": ".visibility"}
"""Where each public name lives: imported when first used (the options need none of them)."""

register_method(Method(name="convexity", options=ConvexityOptions, run=LazyRun(f"{__name__}._pipeline"),
                       summary="parts by weak convexity (lines of sight), concave creases and thickness",
                       estimates_normals=True))


__getattr__, __dir__ = lazy_exports(__name__, _SOURCES, __all__)
