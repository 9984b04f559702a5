"""Evaluation against motion capture and the two baselines (paper Sec 3.2).

``criteria`` (Edist, Vdist and companions) and ``cylinder`` (the paper's
cylinder-model baseline) are imported here; ``skeleton_peer`` (kimimaro),
``plausibility`` (criteria without ground truth, OpenCV) and ``figures`` and
``overlay`` (matplotlib) load their libraries lazily, on first use of one of
their names.
"""

import importlib

from .criteria import (HUMAN_END_POINTS, EvaluateParams, FrameCriteria, Topology, edist, frame_criteria,
                       link_length_cv, matched_error, nearest_distances, point_segment_distances,
                       reverse_distance, summarize, topology, vdist)
from .cylinder import CHAINS, CylinderFitter, CylinderModel, CylinderParams, fit_cylinder_model, hull_height

_LAZY = {
    "PeerParams": "skeleton_peer", "SkeletonPeer": "skeleton_peer", "skeleton_peer": "skeleton_peer",
    "skeletonize_hull": "skeleton_peer", "reduce_to_budget": "skeleton_peer",
    "plot_criteria": "figures", "plot_structures": "figures", "animate_structures": "figures",
    "plot_summary_table": "figures",
    "SILHOUETTE_TOLERANCE_M": "plausibility", "HULL_TOLERANCE_M": "plausibility", "BONE_SAMPLES": "plausibility",
    "SilhouetteDistance": "plausibility", "silhouette_distance": "plausibility", "silhouette_inside": "plausibility",
    "HullDistance": "plausibility", "bone_samples": "plausibility", "bone_inside_hull": "plausibility",
    "acceleration_magnitude": "plausibility", "jitter_rms_acceleration": "plausibility",
    "left_right_pairs": "plausibility", "left_right_swaps": "plausibility",
    "branch_colors": "overlay", "spread_cameras": "overlay", "mask_picture": "overlay", "draw_structure": "overlay",
    "crop_box": "overlay", "plot_overlay": "overlay", "animate_overlay": "overlay",
}

__all__ = [
    "HUMAN_END_POINTS", "EvaluateParams", "FrameCriteria", "Topology", "edist", "frame_criteria",
    "link_length_cv", "matched_error", "nearest_distances", "point_segment_distances", "reverse_distance",
    "summarize", "topology", "vdist",
    "CHAINS", "CylinderFitter", "CylinderModel", "CylinderParams", "fit_cylinder_model", "hull_height",
    *_LAZY,
]


def __getattr__(name):
    if name in _LAZY:
        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return module if name == _LAZY[name] else getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
