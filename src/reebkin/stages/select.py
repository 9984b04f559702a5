"""``reebkin select``: initial models and fitting intervals (Sec 2.3; the checkpoint)."""

import logging
import time

import numpy as np

from ..atomic import write_text
from ..cli import json_arg, parse_frames
from ..kin.deform import level_of
from ..kin.select import (SelectParams, centrality, choose_intervals, qualify, save_intervals,
                          strict_failure)
from ..kin.simcache import SimilarityCache
from ..params import from_mapping
from ..reeb.graph import load_reeb_graph
from ..reeb.similarity import SimilarityParams

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)

_QUALIFY_COLUMNS = ("frame", "level", "n_end", "branch_degrees", "n_loops", "qualifies", "reason",
                    "score", "centrality", "feet_apart")


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--graphs", required=True, help="Reeb graph JSON path pattern with {frame}")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-79")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of SelectParams")
    parser.add_argument("--similarity", type=json_arg, default={},
                        help="JSON object of SimilarityParams (ranks candidate model frames)")
    parser.add_argument("--qualify", required=True, help="output qualify.tsv (one row per frame)")
    parser.add_argument("--output", required=True, help="output intervals.tsv")


def run(args):
    """Qualify every frame, choose the model frames and write both tables."""
    start = time.perf_counter()
    params = from_mapping(SelectParams, args.params, where="config key 'select'")
    sim_params = from_mapping(SimilarityParams, args.similarity, where="config key 'similarity'")
    frames = np.array(sorted(set(args.frames)), dtype=np.int64)
    graphs = {int(f): load_reeb_graph(args.graphs.format(frame=f"{int(f):06d}")) for f in frames}
    levels, quals = [], []
    for f in frames.tolist():
        lv = level_of(graphs[f], params.level, frame=f)
        levels.append(params.level % len(graphs[f].levels))
        quals.append(qualify(lv, params=params))
    ok = np.array([q.qualifies for q in quals], dtype=bool)
    score = np.array([q.score for q in quals])
    if not ok.any():
        if params.strict:
            raise strict_failure(frames.tolist(), quals, level=params.level)
        best = int(frames[np.argmin(score)])
        log.warning("select: no frame qualifies at level %d; taking the closest frames (lowest score, "
                    "best frame %d: %s); intervals.tsv marks them model_qualifies=false",
                    params.level, best, quals[int(np.argmin(score))].reason)
    sim = SimilarityCache(graphs, params=sim_params)
    cent = centrality(frames, ok if ok.any() else np.ones(len(frames), bool), sim,
                      radius=params.centrality_radius)
    intervals = choose_intervals(frames, ok, score, centrality=cent, params=params)
    rows = ["\t".join(_QUALIFY_COLUMNS)]
    for f, lvl, q, c in zip(frames.tolist(), levels, quals, cent.tolist()):
        rows.append("\t".join([str(f), str(lvl), str(q.n_end),
                               "(" + ",".join(map(str, q.branch_degrees)) + ")", str(q.n_loops),
                               "true" if q.qualifies else "false", q.reason, f"{q.score:g}",
                               f"{c:.6f}", "true" if q.feet_apart else "false"]))
    write_text(args.qualify, "\n".join(rows) + "\n")
    model_level = [levels[int(np.flatnonzero(frames == m)[0])] for m in intervals.model_frame]
    save_intervals(args.output, intervals, level=np.array(model_level, dtype=np.int64))
    for k in range(len(intervals.model_frame)):
        log.info("interval %03d: model %d (%s), frames %d-%d", k, intervals.model_frame[k],
                 "qualifies" if intervals.model_qualifies[k] else "closest, does not qualify",
                 intervals.start[k], intervals.stop[k])
    apart = sum(q.qualifies and q.feet_apart for q in quals)
    log.info("select: %d of %d frames qualify (%d with the feet apart), %d intervals, %d SIM "
             "calls, %.2f s", int(ok.sum()), len(frames), apart, len(intervals.model_frame),
             sim.n_calls, time.perf_counter() - start)
