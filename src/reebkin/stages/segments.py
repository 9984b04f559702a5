"""``reebkin segments``: picture of one interval's nodes clustered into rigid segments (Fig 2)."""

import logging
import time
from pathlib import Path

from ..cli import json_arg
from ..errors import ReebkinError
from ..kin.figure import SegmentsFigureParams, save_segments
from ..kin.piecewise import load_structure
from ..params import from_mapping
from .cluster import load_fit

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--fit", required=True, help=".fit.npz written by 'reebkin fit'")
    parser.add_argument("--kin", required=True,
                        help=".kin.json written by 'reebkin cluster' from that fit")
    parser.add_argument("--params", type=json_arg, default={},
                        help="JSON object of SegmentsFigureParams")
    parser.add_argument("--output", required=True, help="output .png")


def run(args):
    """Draw the interval's segments at its first, middle and last frames and write the PNG."""
    start = time.perf_counter()
    params = from_mapping(SegmentsFigureParams, args.params, where="config key 'segments'")
    if not Path(args.fit).exists():
        raise ReebkinError(f"{args.fit}: fit not found; run 'reebkin fit' for this interval")
    if not Path(args.kin).exists():
        raise ReebkinError(f"{args.kin}: kin.json not found; run 'reebkin cluster --fit {args.fit}'")
    frames, positions, edges, model, _ = load_fit(args.fit)
    structure = load_structure(args.kin)
    # The interval id is the fit's file stem (results/fit/{ds}/{interval}.fit.npz).
    interval = Path(args.fit).name.split(".")[0]
    save_segments(args.output, frames, positions, edges, structure, interval=interval,
                  model_frame=model, params=params, where=(str(args.fit), str(args.kin)))
    log.info("segments %s: frames %d-%d, %d nodes, %d segments, %.2f s", args.output, frames[0],
             frames[-1], positions.shape[1], int(structure.node_segment.max()) + 1,
             time.perf_counter() - start)
