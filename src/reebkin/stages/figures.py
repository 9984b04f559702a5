"""``reebkin figures``: the evaluation figures (paper Figs 6-8), an animation and a summary table.

Methods are given in one order across ``--frames-tables``, ``--joints`` and
``--structures`` (the method name is read from each frames table). Joint
tables are in the studio's own axes (``--dataset``) and are turned into the
internal ones to be drawn over the hulls, Y up.
"""

import logging
from pathlib import Path

import numpy as np

from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..params import from_mapping
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)

# Summary criteria drawn in the table figure, in order.
_TABLE_CRITERIA = ("edist_mm", "vdist_mm2", "matched_mm", "reverse_mm", "n_joints", "n_end", "link_cv_mean")


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--frames-tables", required=True, nargs="+", type=Path,
                        help="per-frame criteria .tsv of each method (from reebkin evaluate)")
    parser.add_argument("--joints", nargs="*", type=Path, default=[],
                        help="joints .parquet of each method, same order (for Fig 6 and the animation)")
    parser.add_argument("--structures", nargs="*", type=Path, default=[],
                        help="structure .json of each method, same order as --joints")
    parser.add_argument("--summaries", nargs="*", type=Path, default=[], help="summary .tsv of each method")
    parser.add_argument("--groundtruth", type=Path, default=None, help="ground-truth directory")
    parser.add_argument("--hulls", default=None, help="hull .npz path pattern with {frame} (Fig 6)")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="frames drawn over their hulls (overrides params frames_shown)")
    parser.add_argument("--animate", default=None, help="method animated over the ground truth")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of FiguresParams")
    parser.add_argument("--edist-png", type=Path, required=True, help="Fig 7: Edist per frame")
    parser.add_argument("--vdist-png", type=Path, required=True, help="Fig 8: Vdist per frame")
    parser.add_argument("--structures-png", type=Path, default=None, help="Fig 6: structures over the hulls")
    parser.add_argument("--animation-gif", type=Path, default=None, help="animation of --animate")
    parser.add_argument("--summary-png", type=Path, default=None, help="summary table image")
    add_studio_arguments(parser, required=False)


def _read_tsv(path):
    import pandas as pd

    try:
        return pd.read_csv(path, sep="\t")
    except FileNotFoundError:
        raise ReebkinError(f"{path}: file not found; run reebkin evaluate first")


def _per_frame(frames, positions, parents, wanted, source, rotation):
    """Positions (metres, internal axes) and parents of the `wanted` frames; `rotation` studio-to-internal."""
    index = {int(f): k for k, f in enumerate(frames)}
    absent = [f for f in wanted if f not in index]
    if absent:
        raise ReebkinError(f"{source}: lacks frame(s) {absent[:5]}; choose frames it has")
    return [((np.asarray(positions[index[f]], np.float64) / 1000.0) @ rotation.T, parents[index[f]])
            for f in wanted]


def run(args):
    """Draw the figures."""
    from ..evaluate.figures import (FiguresParams, animate_structures, plot_criteria, plot_structures,
                                    plot_summary_table)
    from .evaluate import load_groundtruth, load_structure

    params = from_mapping(FiguresParams, args.params, where="config key 'figures'")
    studio = studio_of(args)
    rotation = np.eye(3) if studio is None else studio.axes.rotation
    tables = [_read_tsv(p) for p in args.frames_tables]
    methods = [str(t["method"].iloc[0]) if len(t) else p.name.split(".")[0]
               for t, p in zip(tables, args.frames_tables)]
    for column, out, label in (("edist_mm", args.edist_png, "Edist (mm)"),
                               ("vdist_mm2", args.vdist_png, "Vdist (mm$^2$)")):
        plot_criteria(out, {m: (t["frame"].to_numpy(), t[column].to_numpy(np.float64))
                            for m, t in zip(methods, tables)}, ylabel=label, dpi=params.dpi)
    if args.joints and len(args.structures) != len(args.joints):
        raise ReebkinError(f"--joints lists {len(args.joints)} files but --structures {len(args.structures)}; "
                           "give one structure per joints table")
    if len(args.joints) > len(methods):
        raise ReebkinError(f"--joints lists {len(args.joints)} files for {len(methods)} frames tables; "
                           "give them in the same order")
    loaded = {m: load_structure(j, s) for m, j, s in zip(methods, args.joints, args.structures)}
    gt = load_groundtruth(args.groundtruth) if args.groundtruth is not None else None
    all_frames = tables[0]["frame"].to_numpy(np.int64) if len(tables[0]) else np.zeros(0, np.int64)
    if args.structures_png is not None:
        if args.hulls is None:
            raise ReebkinError("--structures-png needs --hulls (the hull pattern with {frame})")
        shown = list(args.frames or params.frames_shown)
        if not shown and len(all_frames):
            shown = sorted({int(all_frames[0]), int(all_frames[len(all_frames) // 2]), int(all_frames[-1])})
        from ..hull.carve import load_hull

        hulls = []
        for f in shown:
            h = load_hull(args.hulls.format(frame=f"{f:06d}"))
            hulls.append((h.occupancy, h.origin, h.voxel_size))
        structures = {m: _per_frame(v[0], v[1], v[2], shown, m, rotation) for m, v in loaded.items()}
        gt_shown = None
        if gt is not None:
            gt_shown = _per_frame(gt.frames, list(gt.positions), [gt.parents] * len(gt.frames), shown,
                                  args.groundtruth, rotation)
        plot_structures(args.structures_png, hulls, structures, frames=shown, groundtruth=gt_shown, params=params)
    if args.animation_gif is not None:
        if args.animate not in loaded or gt is None:
            raise ReebkinError(f"--animation-gif needs --animate naming one of {sorted(loaded)} and --groundtruth")
        have = set(int(g) for g in gt.frames)
        frames = [int(f) for f in loaded[args.animate][0] if int(f) in have]
        structure = _per_frame(*loaded[args.animate][:3], frames, args.animate, rotation)
        truth = _per_frame(gt.frames, list(gt.positions), [gt.parents] * len(gt.frames), frames, args.groundtruth, rotation)
        animate_structures(args.animation_gif, structure, truth, label=args.animate, params=params)
    if args.summary_png is not None:
        summaries = [_read_tsv(p) for p in args.summaries]
        if not summaries:
            raise ReebkinError("--summary-png needs --summaries (the summary .tsv of each method)")
        names = [str(s["method"].iloc[0]) for s in summaries]
        values = np.array([[float(s.loc[s["criterion"] == c, "mean"].iloc[0]) if (s["criterion"] == c).any()
                            else np.nan for c in _TABLE_CRITERIA] for s in summaries])
        plot_summary_table(args.summary_png, names, _TABLE_CRITERIA, values, dpi=params.dpi)
    log.info("figures of %d methods written", len(methods))
