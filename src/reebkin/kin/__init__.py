"""Kinematic structure from time-series Reeb graphs (paper Sec 2.3-2.5).

The stages: ``select``: initial models and fitting intervals (Sec 2.3);
``deform``: fitting an initial model over its interval (Sec 2.4);
``simcache``: cached pairwise SIM; ``cluster``: piecewise kinematic structure
(Sec 2.5); ``integrate``: one structure over all frames, joints table and BVH
(Sec 2.5); ``figure``: Fig 2.

Shared vocabulary and helpers: ``bodyparts``: branch and joint names, the
human-like topology; ``rigid``: least rotations, Kabsch fits, velocities,
frame changes; ``laterality``: left and right, the facing; ``articulation``:
a joint tree's articulated parameterisation; ``solver``: damped Newton.

Method 'chains' (``chains``: the steps) and its parts: ``framegraph``: a
frame's own trunk and branches; ``endlabels``: end labels kept through the
model's drift; ``polyline``: corners and fixed-length steps along a branch;
``trunkframe``: pelvis and thorax frames; ``limbroots``: hips and shoulders;
``linklengths``: constant link lengths; ``narrowing``: wrist and head joints;
``ik``: two-link inverse kinematics; ``tracks``: smoothing and gaps over the
frames; ``chainrefine``: every frame fitted together; ``refine``: one frame's
joints fitted to its branches; ``sidearm``: an arm lying on the torso traced
down the side of the surface; ``shapefit``: a frame's joints fitted into its
own visual hull.
"""

from .bodyparts import BRANCHES
from .rigid import minimal_rotation, node_velocities
from .cluster import (ClusterParams, PiecewiseStructure, cluster_segments,
                      distance_variation, label_branches, load_structure,
                      piecewise_structure, save_structure, segment_chains, velocity_correlation)
from .deform import (DeformParams, DeformResult, Deformer, FitResult, deform, fit_interval,
                     level_of, spring_pairs)
from .select import (Intervals, Qualification, SelectParams, centrality, choose_intervals,
                     load_intervals, qualify, save_intervals, strict_failure)
from .integrate import (IntegrateParams, KinematicStructure, bvh_pose, carry_points,
                        choose_branches, consistent_labels, export_bvh, fk_deviation, human_trunk,
                        integrate_structures, snap_to_graph,
                        write_joints_table, write_structure_json)
from .simcache import SimilarityCache
from .chains import ChainStructure, chain_structure
from .framegraph import branch_paths, frame_branches, label_ends
from .polyline import compass_walk, corners
from .laterality import facing_from_branches
from .limbroots import nearest_point_to_lines
from .ik import two_link_ik
from .trunkframe import trunk_frames
from .tracks import smooth_tracks
from .narrowing import wrist_arc
from .refine import RefineWeights, refine_frame
from .articulation import impose_lengths
from .sidearm import is_hanging, side_arm
from .shapefit import ShapeFitWeights, VolumeField, fit_frame, fit_volumes, link_radii

__all__ = ["DeformParams", "DeformResult", "Deformer", "FitResult", "deform", "fit_interval",
           "level_of", "spring_pairs",
           "Intervals", "Qualification", "SelectParams", "centrality", "choose_intervals", "qualify",
           "strict_failure", "save_intervals", "load_intervals", "SimilarityCache",
           "BRANCHES", "ClusterParams", "PiecewiseStructure", "cluster_segments",
           "distance_variation", "label_branches", "load_structure", "node_velocities",
           "piecewise_structure", "save_structure", "segment_chains", "velocity_correlation",
           "IntegrateParams", "KinematicStructure", "bvh_pose", "carry_points", "choose_branches",
           "export_bvh", "fk_deviation", "human_trunk", "integrate_structures",
           "minimal_rotation", "snap_to_graph", "write_joints_table", "write_structure_json",
           "ChainStructure", "branch_paths", "chain_structure", "compass_walk", "corners",
           "consistent_labels", "facing_from_branches", "frame_branches",
           "label_ends", "nearest_point_to_lines", "smooth_tracks", "trunk_frames", "two_link_ik",
           "wrist_arc", "RefineWeights", "impose_lengths", "refine_frame", "is_hanging",
           "side_arm", "ShapeFitWeights", "VolumeField", "fit_frame", "fit_volumes",
           "link_radii"]
