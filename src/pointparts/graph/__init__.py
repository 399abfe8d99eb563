"""Graph tools both methods use: neighbourhood graphs, edge distances, geodesics, min-cut boundaries.

Nothing here imports a method.
"""

from __future__ import annotations

from .boundary import fuzzy_band, refine_boundaries
from .distance import EdgeDistances, edge_distances, is_concave
from .geodesic import geodesic_distances
from .neighborhood import connected_parts, delaunay_graph, knn_graph, symmetrize

__all__ = ["EdgeDistances", "connected_parts", "delaunay_graph", "edge_distances", "fuzzy_band",
           "geodesic_distances", "is_concave", "knn_graph", "refine_boundaries", "symmetrize"]
