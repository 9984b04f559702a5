"""``reebkin mesh``: marching-cubes surface of hull frames (paper Sec 2.1 step 2).

A studio that brings its own meshes (``meshes:`` input, named by
``--dataset``) skips the hull: each frame's mesh is read, converted to the
internal axes, reduced to its largest closed component and decimated as a
hull's surface is, and written like one.
"""

import logging
import time

from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..hull.carve import load_hull
from ..mesh.plyio import write_ply
from ..mesh.surface import MeshParams, extract_surface
from ..params import from_mapping
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--input", default=None, help="hull .npz path pattern with {frame} (6 digits)")
    add_studio_arguments(parser, required=False)
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-9,12")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of MeshParams")
    parser.add_argument("--output", required=True, help="mesh .ply path pattern with {frame}")


def run(args):
    """Mesh each frame's hull and write its PLY."""
    params = from_mapping(MeshParams, args.params, where="config key 'mesh'")
    studio = studio_of(args)
    if studio is not None and studio.input_form == "meshes":
        from ..mesh.surface import prepare_surface
        from ..studio.inputs import read_mesh

        for frame in args.frames:
            start = time.perf_counter()
            vertices, faces = read_mesh(studio, frame)
            vertices, faces = prepare_surface(vertices, faces, params=params,
                                              where=f"{studio.input_path(frame=frame)} (frame {frame})")
            write_ply(args.output.format(frame=f"{frame:06d}"), vertices, faces)
            log.info("frame %d: %d vertices, %d faces from the studio's mesh, %.3f s", frame, len(vertices),
                     len(faces), time.perf_counter() - start)
        return
    if args.input is None:
        raise ReebkinError("--input (the hull pattern with {frame}) is needed unless --dataset names a "
                           "studio that brings meshes")
    for frame in args.frames:
        start = time.perf_counter()
        path = args.input.format(frame=f"{frame:06d}")
        hull = load_hull(path)
        vertices, faces = extract_surface(hull.occupancy, hull.origin, hull.voxel_size, params=params,
                                          where=f"{path} (frame {frame})")
        write_ply(args.output.format(frame=f"{frame:06d}"), vertices, faces)
        log.info("frame %d: %d vertices, %d faces, %.3f s", frame, len(vertices), len(faces),
                 time.perf_counter() - start)
