"""Users' own studios: the manifest, its calibration formats and its world axes.

Every stage reads a dataset directory (a user's studio or a synthesised one)
through :func:`load_studio`, so there is one path from the files on disk to
the pipeline; cameras come through :func:`load_cameras` already in the
library's frame (Y up, metres).
"""

from .axes import UP_AXES, Axes, up_rotation
from .calibration import (decompose_pmatrix, image_size, load_cameras, read_opencv, read_panoptic,
                          read_pmatrix)
from .inputs import read_camera_frames, read_mask, read_mesh, read_volume, voxelise_mesh
from .manifest import (CALIBRATION_FORMATS, GROUNDTRUTH_FILES, INPUT_FORMS, MANIFEST_NAMES, VIDEO_SUFFIXES,
                       CalibrationSource, Studio, load_studio)

__all__ = ["UP_AXES", "Axes", "up_rotation", "decompose_pmatrix", "image_size", "load_cameras",
           "read_opencv", "read_panoptic", "read_pmatrix", "CALIBRATION_FORMATS", "GROUNDTRUTH_FILES",
           "INPUT_FORMS", "MANIFEST_NAMES", "VIDEO_SUFFIXES", "CalibrationSource", "Studio", "load_studio",
           "read_camera_frames", "read_mask", "read_mesh", "read_volume", "voxelise_mesh"]
