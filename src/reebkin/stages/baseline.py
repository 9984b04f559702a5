"""``reebkin baseline``: per-frame baselines on the hulls, written like the proposed structure.

Methods: ``cylinder`` (the paper's articulated cylinder model, Sec 3.2;
``--params`` = config section ``cylinder``), ``kimimaro_dense`` and
``kimimaro_budget`` (the TEASAR skeleton peer; ``--params`` = config section
``peer``). The joints table has the columns of ``results/{ds}/joints.parquet``
(``frame, joint, x_mm, y_mm, z_mm``); the kimimaro tables add ``parent``
because their joints differ from frame to frame. ``kimimaro_budget`` can
reduce an existing ``kimimaro_dense`` table (``--dense``) instead of
skeletonising the hulls again.
"""

import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_path, write_json
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..params import from_mapping
from ..progress import FrameProgress

__all__ = ["add_arguments", "run", "METHODS", "write_joints"]

log = logging.getLogger(__name__)

METHODS = ("cylinder", "kimimaro_dense", "kimimaro_budget")


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--method", required=True, choices=METHODS, help="baseline method")
    parser.add_argument("--hulls", required=True, help="hull .npz path pattern with {frame}")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-79")
    parser.add_argument("--params", type=json_arg, default={},
                        help="JSON object of CylinderParams (cylinder) or PeerParams (kimimaro_*)")
    parser.add_argument("--dense", type=Path, default=None,
                        help="kimimaro_budget only: reduce this kimimaro_dense joints table instead of "
                             "skeletonising the hulls")
    parser.add_argument("--joints", required=True, type=Path, help="output joints .parquet")
    parser.add_argument("--structure", required=True, type=Path, help="output structure .json")


def write_joints(path, frames, names, positions_m, parents=None):
    """Write a joints table (metres in, millimetres out), atomically.

    Parameters
    ----------
    path : Path
    frames : (F,) int64
    names : list of (N_f,) sequences of str
        Joint names per frame.
    positions_m : list of (N_f, 3) float64
    parents : list of (N_f,) sequences of str, optional
        Parent names (``""`` for a root) per frame: adds a ``parent`` column.
    """
    import pandas as pd

    counts = [len(n) for n in names]
    xyz = np.concatenate([np.asarray(p, np.float64).reshape(-1, 3) for p in positions_m]) * 1000.0 \
        if sum(counts) else np.zeros((0, 3))
    columns = {"frame": np.repeat(np.asarray(frames, np.int64), counts),
               "joint": np.concatenate([np.asarray(n, dtype=object) for n in names]) if sum(counts)
               else np.zeros(0, dtype=object)}
    if parents is not None:
        columns["parent"] = (np.concatenate([np.asarray(p, dtype=object) for p in parents]) if sum(counts)
                             else np.zeros(0, dtype=object))
    columns.update({"x_mm": xyz[:, 0], "y_mm": xyz[:, 1], "z_mm": xyz[:, 2]})
    table = pd.DataFrame(columns)
    with atomic_path(path) as tmp:
        table.to_parquet(tmp, index=False)


def _load(pattern, frame):
    from ..hull.carve import load_hull

    return load_hull(pattern.format(frame=f"{frame:06d}"))


def _run_cylinder(args):
    from ..evaluate.cylinder import CylinderFitter, CylinderParams, hull_height

    params = from_mapping(CylinderParams, args.params, where="config key 'cylinder'")
    hulls = [_load(args.hulls, f) for f in args.frames]
    height = params.height_m
    if height == 0:
        heights = [hull_height(h.occupancy, h.voxel_size) for h in hulls]
        heights = [x for x in heights if x > 0]
        if not heights:
            raise ReebkinError(f"{args.hulls}: every hull of frames {args.frames[0]}-{args.frames[-1]} is "
                               "empty; check the silhouettes and the hull bounds")
        height = float(np.median(heights))
    fitter = CylinderFitter(params, height_m=height)
    names = list(fitter.model.names)
    positions = []
    progress = FrameProgress("cylinder", len(args.frames), logger=log)
    for frame, hull in zip(args.frames, hulls):
        p = fitter.fit(hull.occupancy, hull.origin, hull.voxel_size)
        if not np.isfinite(p).all():
            log.warning("%s: frame %d hull is empty; its joints are NaN", args.hulls, frame)
        positions.append(p)
        progress.frame(frame, "%d joints fitted", int(np.isfinite(p).all(axis=-1).sum()))
    progress.done("%d joints, height %.3f m", len(names), height)
    write_joints(args.joints, args.frames, [names] * len(positions), positions)
    m = fitter.model
    write_json(args.structure, {
        "method": "cylinder", "height_m": height, "per_frame_parents": False,
        "joints": [{"name": n, "parent": None if p < 0 else names[p], "branch": b}
                   for n, p, b in zip(names, m.parents, m.branches)],
    })


def _peer_output(args, frames, results, method):
    names, parents, positions = [], [], []
    for pos, par in results:
        n = [f"k{i:03d}" for i in range(len(pos))]
        names.append(n)
        parents.append(["" if p < 0 else n[p] for p in par])
        positions.append(pos)
    write_joints(args.joints, frames, names, positions, parents)
    # "frames" keeps a frame without joints (an empty hull) visible to the evaluation.
    write_json(args.structure, {"method": method, "per_frame_parents": True, "joints": [],
                                "frames": [int(f) for f in frames]})


def _run_kimimaro(args):
    from ..evaluate.skeleton_peer import PeerParams, SkeletonPeer, reduce_to_budget

    params = from_mapping(PeerParams, args.params, where="config key 'peer'")
    variant = args.method.split("_", 1)[1]
    if args.dense is not None:
        if variant != "budget":
            raise ReebkinError("--dense is only for --method kimimaro_budget; drop it")
        from .evaluate import load_structure

        frames, positions, parents, _, _ = load_structure(args.dense, args.dense.with_name(
            args.dense.name.replace(".joints.parquet", ".structure.json")))
        index = {int(f): k for k, f in enumerate(frames)}
        absent = [f for f in args.frames if f not in index]
        if absent:
            raise ReebkinError(f"{args.dense}: lacks frame(s) {absent[:5]}; run kimimaro_dense on these frames")
        results = []
        for f in args.frames:
            k = index[f]
            keep, kept = reduce_to_budget(positions[k], parents[k], budget=params.budget)
            results.append((positions[k][keep] / 1000.0, kept))
        log.info("%s: %d frames of %s reduced to at most %d joints", args.method, len(results),
                 args.dense, params.budget)
        _peer_output(args, args.frames, results, args.method)
        return
    peer = SkeletonPeer(method=variant, params=params)
    results = []
    progress = FrameProgress(args.method, len(args.frames), logger=log)
    for frame in args.frames:
        hull = _load(args.hulls, frame)
        pos, par = peer.joints(hull.occupancy, hull.origin, hull.voxel_size)
        if len(pos) == 0:
            log.warning("%s: frame %d gives no skeleton (empty hull?)", args.hulls, frame)
        results.append((pos, par))
        progress.frame(frame, "%d joints", len(pos))
    counts = [len(p) for p, _ in results]
    progress.done("%d-%d joints per frame", min(counts, default=0), max(counts, default=0))
    _peer_output(args, args.frames, results, args.method)


def run(args):
    """Run one baseline over the frames and write its joints and structure."""
    if args.method == "cylinder":
        _run_cylinder(args)
    else:
        _run_kimimaro(args)
