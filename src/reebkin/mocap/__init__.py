"""Motion capture: skeletons, forward kinematics, DeepMimic and BVH clips, retiming, ground truth.

Importing this package is cheap (numpy and scipy only); pandas is imported by
:func:`joints_table` when called.
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "bvh": ["CMU_UNIT_SCALE", "read_bvh", "write_bvh", "write_motion_bvh"],
    "deepmimic": ["humanoid_skeleton", "list_clips", "load_deepmimic"],
    "groundtruth": ["ROLES", "anatomical_joints", "body_parts", "joints_table", "standing_height"],
    "retime": ["heading", "loop_motion", "resample_motion"],
    "skeleton": ["EULER_ORDERS", "Motion", "Skeleton", "euler_to_matrix", "forward_kinematics",
                 "is_end_site", "local_rotations", "matrix_to_euler", "quat_to_matrix",
                 "rest_positions", "root_positions"],
})
