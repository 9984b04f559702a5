"""Kinematic structure from time-series Reeb graphs (paper Sec 2.3-2.5).

The stages: ``select``: initial models and fitting intervals (Sec 2.3);
``deform``: fitting an initial model over its interval (Sec 2.4);
``simcache``: cached pairwise SIM; ``cluster``: piecewise kinematic structure
(Sec 2.5; ``cluster_params``: its options); ``integrate``: one structure over
all frames, joints table and BVH (Sec 2.5; ``integrate_params``: its options,
``export``: the files); ``figure``: Fig 2.

Shared vocabulary and helpers: ``bodyparts``: branch and joint names, the
human-like topology; ``rigid``: least rotations, Kabsch fits, velocities,
frame changes; ``laterality``: left and right, the facing; ``articulation``:
a joint tree's articulated parameterisation; ``solver``: damped Newton.

The piecewise structure's parts: ``piecewise``: the structure and its kin.json;
``rigidsegments``: rigid segments by the velocity correlation of Eq 10-11;
``branchlabels``: head, arms and legs from the structure's geometry;
``chaincuts``: a rigid trunk and a budget of pieces per end chain;
``segmentjoints``: where two segments meet.

The integration's parts: ``carry``: joints carried from their interval to
every other, and onto a frame's graph; ``humantrunk``: the trunk of method
'paper', pruned or pelvis-spine-thorax; ``intervallabels``: the intervals'
end labels made to agree, and their travel's facing.

Method 'chains' (``chains``: the steps) and its parts: ``framegraph``: a
frame's own trunk and branches; ``endlabels``: end labels kept through the
model's drift; ``polyline``: corners and fixed-length steps along a branch;
``trunkframe``: pelvis and thorax frames; ``limbroots``: hips and shoulders;
``linklengths``: constant link lengths; ``narrowing``: wrist joints;
``ik``: two-link inverse kinematics; ``tracks``: smoothing and gaps over the
frames; ``chainrefine``: every frame fitted together; ``refine``: one frame's
joints fitted to its branches; ``shapefit``: a frame's joints fitted into its
own visual hull (``shapeweights``: its terms' weights); ``silhouettefield``:
distance from a frame's silhouettes.
"""

import lazy_loader

# The submodules are imported on first use, so that a stage importing one module
# does not pay for every library the others need (scipy.optimize, scipy.signal).
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "bodyparts": ["BRANCHES"],
    "rigid": ["minimal_rotation", "node_velocities"],
    "cluster": ["piecewise_structure"],
    "cluster_params": ["ClusterParams"],
    "piecewise": ["PiecewiseStructure", "load_structure", "save_structure"],
    "rigidsegments": ["cluster_segments", "distance_variation", "velocity_correlation"],
    "branchlabels": ["label_branches"],
    "chaincuts": ["segment_chains"],
    "deform": ["DeformParams", "DeformResult", "Deformer", "FitResult", "deform", "fit_interval",
               "level_of", "spring_pairs"],
    "select": ["Intervals", "Qualification", "SelectParams", "centrality", "choose_intervals",
               "feet_apart", "load_intervals", "qualify", "save_intervals", "strict_failure"],
    "integrate": ["IntegrateParams", "KinematicStructure", "bvh_pose", "choose_branches",
                  "export_bvh", "fk_deviation", "integrate_structures", "write_joints_table",
                  "write_structure_json"],
    "carry": ["carry_points", "snap_to_graph"],
    "intervallabels": ["consistent_labels"],
    "humantrunk": ["human_trunk"],
    "simcache": ["SimilarityCache"],
    "chains": ["ChainStructure", "chain_structure"],
    "framegraph": ["branch_paths", "frame_branches", "label_ends"],
    "polyline": ["compass_walk", "corners"],
    "laterality": ["facing_from_branches"],
    "limbroots": ["nearest_point_to_lines"],
    "ik": ["two_link_ik"],
    "trunkframe": ["trunk_frames"],
    "tracks": ["smooth_tracks"],
    "narrowing": ["wrist_arc"],
    "refine": ["RefineWeights", "refine_frame"],
    "articulation": ["impose_lengths"],
    "shapefit": ["ShapeFitWeights", "fit_frame", "fit_volumes", "link_radii"],
    "volumefield": ["VolumeField"],
})
