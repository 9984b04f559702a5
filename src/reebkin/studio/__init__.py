"""Users' own studios: the manifest, its calibration formats and its world axes.

Every stage reads a dataset directory (a user's studio or a synthesised one)
through :func:`load_studio`, so there is one path from the files on disk to
the pipeline; cameras come through :func:`load_cameras` already in the
library's frame (Y up, metres). :func:`check_studio` lists every problem of a
directory before a run (``reebkin check``).
"""

from .axes import UP_AXES, Axes, up_rotation
from .check import check_studio
from .calibration import (decompose_pmatrix, image_size, load_cameras, read_opencv, read_panoptic,
                          read_pmatrix)
from .inputs import read_camera_frames, read_mask, read_mesh, read_volume, voxelise_mesh
from .manifest import (CALIBRATION_FORMATS, GROUNDTRUTH_FILES, INPUT_FORMS, MANIFEST_NAMES, VIDEO_SUFFIXES,
                       CalibrationSource, Studio, load_studio)
from .problem import Problem, format_table

__all__ = ["UP_AXES", "Axes", "up_rotation", "decompose_pmatrix", "image_size", "load_cameras",
           "read_opencv", "read_panoptic", "read_pmatrix", "CALIBRATION_FORMATS", "GROUNDTRUTH_FILES",
           "INPUT_FORMS", "MANIFEST_NAMES", "VIDEO_SUFFIXES", "CalibrationSource", "Studio", "load_studio",
           "read_camera_frames", "read_mask", "read_mesh", "read_volume", "voxelise_mesh", "check_studio",
           "Problem", "format_table"]
