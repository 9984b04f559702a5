"""``reebkin fit``: deform an initial model over its fitting interval (Sec 2.4)."""

import logging
import time

import numpy as np

from ..atomic import save_npz
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..kin.deform import DeformParams, fit_interval
from ..kin.select import load_intervals
from ..params import from_mapping
from ..reeb.graph import load_reeb_graph
from ..reeb.similarity import SimilarityParams
from .samples import FrameSamples

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--intervals", required=True, help="intervals.tsv written by 'reebkin select'")
    parser.add_argument("--interval", required=True, type=int, help="interval id (row of intervals.tsv)")
    parser.add_argument("--graphs", required=True, help="Reeb graph JSON path pattern with {frame}")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of DeformParams")
    parser.add_argument("--similarity", type=json_arg, default={},
                        help="JSON object of SimilarityParams (model update)")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="the dataset's frame list; the interval keeps only these, and the "
                             "fit records each frame's sample index in it (default: every frame "
                             "from start to stop)")
    parser.add_argument("--output", required=True, help="output .fit.npz")


def run(args):
    """Fit the interval's model to each of its frames and write the .fit.npz."""
    start = time.perf_counter()
    params = from_mapping(DeformParams, args.params, where="config key 'deform'")
    sim_params = from_mapping(SimilarityParams, args.similarity, where="config key 'similarity'")
    intervals, levels = load_intervals(args.intervals)
    k = args.interval
    if not 0 <= k < len(intervals.model_frame):
        raise ReebkinError(f"{args.intervals}: no interval {k} (it has {len(intervals.model_frame)}); "
                           f"re-run 'reebkin select' or the workflow")
    lo, hi = int(intervals.start[k]), int(intervals.stop[k])
    frames = list(range(lo, hi + 1))
    samples = np.array(frames, dtype=np.int64)
    if args.frames is not None:
        # The listed frames are the sequence's consecutive samples (reebkin.stages.samples): the
        # cluster stage takes velocities per sample, so a gap in the numbering is one step.
        wanted = set(args.frames)
        frames = [f for f in frames if f in wanted]
        samples = FrameSamples.of(args.frames).index(frames, where="--frames")
    graphs = {f: load_reeb_graph(args.graphs.format(frame=f"{f:06d}")) for f in frames}
    model = int(intervals.model_frame[k])
    result = fit_interval(graphs, model, frames, level=int(levels[k]), deform_params=params,
                          similarity_params=sim_params)
    save_npz(args.output, frames=result.frames, samples=samples, positions=result.positions,
             edges=result.edges, model_frame=np.int64(result.model_frame), init_frame=result.init_frame,
             level=np.int64(levels[k]), converged=result.converged, n_iter=result.n_iter)
    log.info("fit interval %03d: model %d, frames %d-%d, %d nodes, median %d steps, %d not converged, "
             "%.2f s", k, model, lo, hi, result.positions.shape[1], int(np.median(result.n_iter)),
             int((~result.converged).sum()), time.perf_counter() - start)
