"""``reebkin hull``: visual hull of frames by coarse-to-fine carving.

The studio's input form decides where the hull comes from: carved from the
silhouettes (``videos`` and ``images`` after the silhouettes stage, given by
``--silhouettes``; ``silhouettes`` read from the studio itself), read from
the studio's occupancy grids (``volumes``, converted to the internal axes),
or voxelised from its surface meshes at ``hull.voxel_mm`` (``meshes``: the
hull only the baselines and figures read).
"""

import logging
from pathlib import Path

import cv2
import numpy as np

from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..hull.carve import HullCarver, HullParams, VisualHull, save_hull
from ..params import from_mapping
from ..progress import FrameProgress
from ..studio import load_cameras
from ..studio.inputs import read_mask, read_mesh, read_volume, voxelise_mesh
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    add_studio_arguments(parser)
    parser.add_argument("--silhouettes", default=None,
                        help="silhouette path pattern with {camera} and {frame} (6 digits) of the "
                             "silhouettes stage; not for studios bringing silhouettes, volumes or meshes")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-9,12")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of HullParams")
    parser.add_argument("--output", required=True, help="hull .npz path pattern with {frame}")


def _read_masks(pattern, cameras, frame, policy, studio=None):
    masks = {}
    for cam in cameras:
        if studio is not None:
            path = studio.input_path(camera=cam.id, frame=frame)
        else:
            path = Path(pattern.format(frame=f"{frame:06d}", camera=cam.id))
        if not path.is_file():
            if policy == "error":
                raise ReebkinError(f"{path}: frame {frame} has no silhouette of camera '{cam.id}'; run "
                                   "the silhouettes stage or set hull.missing_silhouette: skip_camera")
            masks[cam.id] = None
            continue
        mask = read_mask(studio, cam.id, frame) if studio is not None else cv2.imread(
            str(path), cv2.IMREAD_GRAYSCALE)
        if mask is None:
            raise ReebkinError(f"{path}: frame {frame} camera '{cam.id}' silhouette is not an image; "
                               "re-run the silhouettes stage")
        masks[cam.id] = mask
    return masks


def _cropped(occupancy, origin, voxel_size):
    """The hull file's form: cropped to the occupied voxels plus one empty voxel on every side."""
    occupancy = np.asarray(occupancy, bool)
    if not occupancy.any():
        return VisualHull(np.zeros((1, 1, 1), bool), np.asarray(origin, np.float64), float(voxel_size))
    idx = np.argwhere(occupancy)
    lo, hi = idx.min(axis=0), idx.max(axis=0) + 1
    box = occupancy[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    return VisualHull(np.pad(box, 1), np.asarray(origin, np.float64) + voxel_size * (lo - 1),
                      float(voxel_size))


def run(args):
    """Carve (or read, or voxelise) each frame and write its hull .npz."""
    params = from_mapping(HullParams, args.params, where="config key 'hull'")
    studio = studio_of(args)
    if studio.input_form in ("volumes", "meshes"):
        progress = FrameProgress("hull", len(args.frames), logger=log)
        for frame in args.frames:
            if studio.input_form == "volumes":
                hull = _cropped(*read_volume(studio, frame))
            else:
                vertices, faces = read_mesh(studio, frame)
                occupancy, origin = voxelise_mesh(vertices, faces, params.voxel_mm / 1000.0)
                hull = _cropped(occupancy, origin, params.voxel_mm / 1000.0)
            save_hull(args.output.format(frame=f"{frame:06d}"), hull)
            progress.frame(frame, "%d voxels from the studio's %s", int(hull.occupancy.sum()), studio.input_form)
        progress.done("from the studio's %s", studio.input_form)
        return
    own = studio.input_form == "silhouettes"
    if not own and args.silhouettes is None:
        raise ReebkinError(f"{studio.manifest}: '{studio.input_form}' input is carved from the "
                           "silhouettes stage's masks; pass --silhouettes")
    cameras = load_cameras(studio)
    carver = HullCarver(cameras, params=params)
    log.info("hull grid %s of %.1f mm over %s m", carver.shape, params.voxel_mm, carver.bounds.round(3).tolist())
    progress = FrameProgress("hull", len(args.frames), logger=log)
    voxels = 0
    for frame in args.frames:
        masks = _read_masks(args.silhouettes, cameras, frame, params.missing_silhouette,
                            studio if own else None)
        hull = carver.carve(masks, frame=frame, method=params.method)
        save_hull(args.output.format(frame=f"{frame:06d}"), hull)
        n = int(hull.occupancy.sum())
        voxels += n
        progress.frame(frame, "%d voxels, %.3f m^3%s", n, hull.volume,
                       f", cameras dropped: {', '.join(hull.dropped)}" if hull.dropped else "")
    progress.done("%d voxels per frame on average", voxels // max(len(args.frames), 1))
