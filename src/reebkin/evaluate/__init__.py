"""Evaluation against motion capture and the two baselines (paper Sec 3.2).

``criteria`` (Edist, Vdist and companions), ``cylinder`` (the paper's
cylinder-model baseline), ``skeleton_peer`` (kimimaro), ``plausibility``
(criteria without ground truth, OpenCV) and ``figures`` and ``overlay``
(matplotlib). Each loads on first use of one of its names.
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__, submodules=["skeleton_peer"], submod_attrs={
    "criteria": ["HUMAN_END_POINTS", "EvaluateParams", "FrameCriteria", "Topology", "edist",
                 "frame_criteria", "link_length_cv", "matched_error", "nearest_distances",
                 "point_segment_distances", "reverse_distance", "summarize", "topology", "vdist"],
    "cylinder": ["CHAINS", "CylinderFitter", "CylinderModel", "CylinderParams",
                 "fit_cylinder_model", "hull_height"],
    "skeleton_peer": ["PeerParams", "SkeletonPeer", "skeletonize_hull", "reduce_to_budget"],
    "figures": ["plot_criteria", "plot_structures", "animate_structures", "plot_summary_table"],
    "plausibility": ["SILHOUETTE_TOLERANCE_M", "HULL_TOLERANCE_M", "BONE_SAMPLES",
                     "SilhouetteDistance", "silhouette_distance", "silhouette_inside",
                     "HullDistance", "bone_samples", "bone_inside_hull", "acceleration_magnitude",
                     "jitter_rms_acceleration", "left_right_pairs", "left_right_swaps"],
    "overlay": ["branch_colors", "spread_cameras", "mask_picture", "draw_structure", "crop_box",
                "plot_overlay", "animate_overlay"],
})
