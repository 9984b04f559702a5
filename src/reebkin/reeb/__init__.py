"""Reeb graphs of surfaces: geodesic mu (Eq 1), multiresolution graph, similarity (Sec 2.2, 2.4)."""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "geodesic": ["GeodesicIntegral", "GeodesicParams", "geodesic_integral", "normalize_mu"],
    "graph": ["CollapsedGraph", "ReebGraph", "ReebLevel", "ReebParams", "Topology",
              "build_reeb_graph", "collapse_chains", "graph_from_dict", "graph_to_dict",
              "load_reeb_graph", "save_reeb_graph", "smooth_mu", "topology"],
    "similarity": ["GraphMatcher", "Matching", "SimilarityParams", "similarity"],
})
