"""``reebkin hull``: visual hull of frames by coarse-to-fine carving."""

import logging
import time
from pathlib import Path

import cv2

from ..camera import load_calibration
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..hull.carve import HullCarver, HullParams, save_hull
from ..params import from_mapping

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--dataset", required=True, type=Path, help="dataset directory (calibration.json)")
    parser.add_argument("--silhouettes", required=True,
                        help="silhouette path pattern with {camera} and {frame} (6 digits)")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-9,12")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of HullParams")
    parser.add_argument("--output", required=True, help="hull .npz path pattern with {frame}")


def _read_masks(pattern, cameras, frame, policy):
    masks = {}
    for cam in cameras:
        path = Path(pattern.format(frame=f"{frame:06d}", camera=cam.id))
        if not path.is_file():
            if policy == "error":
                raise ReebkinError(f"{path}: frame {frame} has no silhouette of camera '{cam.id}'; run "
                                   "the silhouettes stage or set hull.missing_silhouette: skip_camera")
            masks[cam.id] = None
            continue
        mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if mask is None:
            raise ReebkinError(f"{path}: frame {frame} camera '{cam.id}' silhouette is not an image; "
                               "re-run the silhouettes stage")
        masks[cam.id] = mask
    return masks


def run(args):
    """Carve each frame and write its hull .npz."""
    params = from_mapping(HullParams, args.params, where="config key 'hull'")
    cameras = load_calibration(args.dataset / "calibration.json")
    carver = HullCarver(cameras, params=params)
    log.info("hull grid %s of %.1f mm over %s m", carver.shape, params.voxel_mm, carver.bounds.round(3).tolist())
    for frame in args.frames:
        start = time.perf_counter()
        masks = _read_masks(args.silhouettes, cameras, frame, params.missing_silhouette)
        hull = carver.carve(masks, frame=frame, method=params.method)
        save_hull(args.output.format(frame=f"{frame:06d}"), hull)
        log.info("frame %d: %d voxels, %.3f m^3, %.3f s%s", frame, int(hull.occupancy.sum()), hull.volume,
                 time.perf_counter() - start,
                 f", cameras dropped: {', '.join(hull.dropped)}" if hull.dropped else "")
