"""``reebkin overlay``: a structure over its hull and silhouettes (figure) and an animation.

For every dataset, with or without ground truth: the shown frames
(``figures.frames_shown``, else first, middle and last) with the structure
over the hull and reprojected onto a few cameras' silhouettes, and a GIF of
the structure reprojected onto two cameras' silhouettes
(:mod:`reebkin.evaluate.overlay`).
"""

import logging
from pathlib import Path

import numpy as np

from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..params import from_mapping
from .quality import joints_to_world, load_views, read_masks, structure_branches
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)

# Cameras pictured in the figure and in the animation.
_FIGURE_CAMERAS = 3
_ANIMATION_CAMERAS = 2


def add_arguments(parser):
    """Register the command-line arguments."""
    add_studio_arguments(parser)
    parser.add_argument("--silhouettes", default=None,
                        help="silhouette path pattern with {camera} and {frame} (default: the studio's own)")
    parser.add_argument("--hulls", required=True, help="hull .npz path pattern with {frame}")
    parser.add_argument("--joints", required=True, type=Path, help="joints .parquet")
    parser.add_argument("--structure", required=True, type=Path, help="structure .json")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="frames of the figure (overrides params frames_shown)")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of FiguresParams")
    parser.add_argument("--png", required=True, type=Path, help="figure to write")
    parser.add_argument("--gif", required=True, type=Path, help="animation to write")


def run(args):
    """Draw the figure and the animation."""
    from ..evaluate.figures import FiguresParams
    from ..evaluate.overlay import animate_overlay, plot_overlay, spread_cameras
    from ..hull.carve import load_hull
    from .evaluate import load_structure

    params = from_mapping(FiguresParams, args.params, where="config key 'figures'")
    studio = studio_of(args)
    cameras, _ = load_views(studio)
    if not cameras:
        raise ReebkinError(f"{studio.manifest}: the overlay needs cameras; a {studio.input_form} studio has none")
    frames, positions, parents, fixed, _ = load_structure(args.joints, args.structure)
    if not len(frames):
        raise ReebkinError(f"{args.joints}: no frames to draw; re-run the stage that writes it")
    index = {int(f): k for k, f in enumerate(frames)}
    branches = structure_branches(args.structure, len(positions[0])) if fixed is not None else [None] * len(positions[0])

    shown = list(args.frames or params.frames_shown) or sorted({int(frames[0]), int(frames[len(frames) // 2]),
                                                                 int(frames[-1])})
    absent = [f for f in shown if f not in index]
    if absent:
        raise ReebkinError(f"{args.joints}: lacks frame(s) {absent[:5]} to draw; set figures.frames_shown "
                           "to frames the dataset has")
    picked = [cameras[i] for i in spread_cameras(cameras, _FIGURE_CAMERAS)]
    masks = [read_masks(args.silhouettes, picked, f, studio) for f in shown]
    hulls = []
    for f in shown:
        h = load_hull(args.hulls.format(frame=f"{f:06d}"))
        hulls.append((h.occupancy, h.origin, h.voxel_size))
    structures = [(joints_to_world(positions[index[f]], studio), parents[index[f]]) for f in shown]
    plot_overlay(args.png, picked, masks, hulls, structures, frames=shown, branches=branches, dpi=params.dpi,
                 max_points=params.max_points)

    animated = [int(f) for f in frames[::params.animation_stride]]
    picked = [cameras[i] for i in spread_cameras(cameras, _ANIMATION_CAMERAS)]
    masks = [read_masks(args.silhouettes, picked, f, studio) for f in animated]
    structures = [(joints_to_world(positions[index[f]], studio), parents[index[f]]) for f in animated]
    animate_overlay(args.gif, picked, masks, structures, frames=animated, branches=branches,
                    fps=params.animation_fps)
    log.info("overlay of %d frames and animation of %d frames written", len(shown), len(animated))
