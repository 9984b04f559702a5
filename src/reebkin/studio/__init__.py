"""Users' own studios: the manifest, its calibration formats and its world axes.

Every stage reads a dataset directory (a user's studio or a synthesised one)
through :func:`load_studio`, so there is one path from the files on disk to
the pipeline; cameras come through :func:`load_cameras` already in the
library's frame (Y up, metres). :func:`check_studio` lists every problem of a
directory before a run (``reebkin check``).
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "axes": ["UP_AXES", "Axes", "up_rotation"],
    "check": ["check_studio"],
    "calibration": ["decompose_pmatrix", "image_size", "load_cameras", "read_opencv",
                    "read_panoptic", "read_pmatrix"],
    "inputs": ["read_camera_frames", "read_mask", "read_mesh", "read_volume", "voxelise_mesh"],
    "manifest": ["CALIBRATION_FORMATS", "GROUNDTRUTH_FILES", "INPUT_FORMS", "MANIFEST_NAMES",
                 "VIDEO_SUFFIXES", "CalibrationSource", "Studio", "load_studio"],
    "problem": ["Problem", "format_table"],
})
