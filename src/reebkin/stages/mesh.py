"""``reebkin mesh``: marching-cubes surface of hull frames (paper Sec 2.1 step 2)."""

import logging

from ..cli import json_arg, parse_frames
from ..hull.carve import load_hull
from ..mesh.plyio import write_ply
from ..mesh.surface import MeshParams, extract_surface
from ..params import from_mapping
from ..progress import FrameProgress

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--input", required=True, help="hull .npz path pattern with {frame} (6 digits)")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-9,12")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of MeshParams")
    parser.add_argument("--output", required=True, help="mesh .ply path pattern with {frame}")


def run(args):
    """Mesh each frame's hull and write its PLY."""
    params = from_mapping(MeshParams, args.params, where="config key 'mesh'")
    progress = FrameProgress("mesh", len(args.frames), logger=log)
    counts = []
    for frame in args.frames:
        path = args.input.format(frame=f"{frame:06d}")
        hull = load_hull(path)
        vertices, faces = extract_surface(hull.occupancy, hull.origin, hull.voxel_size, params=params,
                                          where=f"{path} (frame {frame})")
        write_ply(args.output.format(frame=f"{frame:06d}"), vertices, faces)
        counts.append(len(vertices))
        progress.frame(frame, "%d vertices, %d faces", len(vertices), len(faces))
    progress.done("%d-%d vertices per frame", min(counts, default=0), max(counts, default=0))
