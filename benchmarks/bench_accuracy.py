"""Accuracy of the acquired kinematic structure on the default run's Reeb graphs.

Runs fit, cluster, integrate and evaluate in-process on the existing
``results/reeb/{ds}`` graphs and ``results/select/{ds}/intervals.tsv`` for the
paper mode and each named option, and prints one Markdown table: Edist and
matched error (mm and % of height), joints, human topology, link-length CV
(of the output, and of the carried positions before any length
rigidification), time, per-joint matched errors, and ratios against the cylinder model and kimimaro at
the same joint budget read from ``results/eval/{ds}/*.summary.tsv``.

Usage: ``python benchmarks/bench_accuracy.py [--dataset walk] [--variants a,b]``; with
``--from-files`` the integrate variants run on the workflow's own ``results/{fit,kin}/{ds}``
files (fast; deform and cluster overrides of a variant are then ignored), e.g.
``--results /tmp/clips/results --dataset-dir /tmp/clips/resources/datasets/dance_a
--dataset dance_a --from-files --variants chains``.
"""

import argparse
import dataclasses
import logging
import time
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from reebkin.kin.cluster import ClusterParams, piecewise_structure
from reebkin.kin.deform import DeformParams, fit_interval
from reebkin.kin.integrate import IntegrateParams, integrate_structures
from reebkin.kin.select import load_intervals
from reebkin.reeb.graph import load_reeb_graph
from reebkin.reeb.similarity import SimilarityParams
from reebkin.evaluate.criteria import link_length_cv
from reebkin.kin.simcache import SimilarityCache
from reebkin.stages.evaluate import evaluate_method, load_groundtruth, select_frames

OUT = Path(__file__).parent / "out"

#: The paper's integration (Sec 2.5), and method 'chains' with every option of the default run off:
#: the bases the variants below add their options to (the library's defaults are the default run).
_PAPER = {"method": "paper"}
_BARE_CHAINS = {"method": "chains", "chain_smooth": 0, "chain_wrist": "none", "chain_refine": False,
                "chain_symmetric": False, "chain_arm_split": False, "chain_missing_arm": "model",
                "chain_spine_joints": 1, "chain_end_weight": 2.0, "chain_pose_fit": "none"}

#: name -> (deform, cluster, integrate) overrides; "paper" is the paper's method as published,
#: "default_run" every default (the shipped run).
VARIANTS = {
    "paper": ({}, {}, _PAPER),
    "rotation_centre": ({}, {"joints": "rotation_centre"}, _PAPER),
    "cut_midpoint": ({}, {"joints": "cut_midpoint"}, _PAPER),
    "distance": ({}, {"rigidity": "distance", "distance_tolerance": 0.01}, _PAPER),
    "rigid_trunk": ({}, {"trunk": "rigid"}, _PAPER),
    "chains3": ({}, {"branch_segments": 3}, _PAPER),
    "chains3_rc": ({}, {"trunk": "rigid", "branch_segments": 3, "joints": "rotation_centre"}, _PAPER),
    "human_trunk": ({}, {}, {**_PAPER, "trunk": "human"}),
    "snap": ({}, {}, {**_PAPER, "snap": True, "constant_lengths": False}),
    "level5": ({}, {}, _PAPER, 5),
    "mid_human": ({}, {"trunk": "rigid", "joints": "cut_midpoint"}, {**_PAPER, "trunk": "human"}),
    "mid_human_snap_rigid": ({}, {"trunk": "rigid", "joints": "cut_midpoint"},
                             {**_PAPER, "trunk": "human", "snap": True}),
    "recommended": ({}, {"trunk": "rigid", "joints": "cut_midpoint"},
                    {**_PAPER, "trunk": "human", "snap": True, "constant_lengths": False}),
    # method 'chains': compact constant-length structure on each frame's own Reeb graph.
    "chains_level4": ({}, {}, {**_BARE_CHAINS, "chain_level": 4}),
    "chains_ik": ({}, {}, {**_BARE_CHAINS, "chain_placement": "ik"}),
    "chains_raw": ({}, {}, _BARE_CHAINS),
    "chains_smooth5": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 5}),
    "chains": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7}),
    "chains_smooth9": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 9}),
    "chains_smooth5_l4": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 5, "chain_level": 4}),
    # Two trunk frames (pelvis, thorax) and a hand link from the level-set areas or a share.
    "chains_split": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_trunk": "split"}),
    "chains_wrist_area": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_wrist": "area"}),
    "chains_wrist_frac": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7,
                                   "chain_wrist": "fraction"}),
    "chains_split_area": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_trunk": "split",
                                   "chain_wrist": "area"}),
    "chains_split_frac": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_trunk": "split",
                                   "chain_wrist": "fraction"}),
    "chains_thorax": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_trunk": "thorax"}),
    "chains_thorax_area": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_trunk": "thorax",
                                    "chain_wrist": "area"}),
    # The chains structure fitted per frame onto its polylines, then each option the default run
    # adds on top of that fit.
    "chains_refine": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_wrist": "area",
                               "chain_refine": True}),
    "refine_symmetric": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_wrist": "area",
                                  "chain_refine": True, "chain_symmetric": True}),
    "refine_symmetric_split": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7,
                                        "chain_wrist": "area", "chain_refine": True,
                                        "chain_symmetric": True, "chain_arm_split": True}),
    "missing_interpolate": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_wrist": "area",
                                     "chain_refine": True, "chain_symmetric": True,
                                     "chain_arm_split": True, "chain_missing_arm": "interpolate"}),
    # A jointed spine on top (session 3's default run, less its head joint).
    "jointed_spine": ({}, {}, {**_BARE_CHAINS, "chain_smooth": 7, "chain_wrist": "area",
                               "chain_refine": True, "chain_symmetric": True,
                               "chain_arm_split": True, "chain_missing_arm": "interpolate",
                               "chain_spine_joints": 3}),
    # The shipped run (config/config.yaml): every default, a branch's end node weighing as one
    # branch point.
    "default_run": ({}, {}, {}),
    # The default run's joints then fitted into each frame's visual hull (reebkin.kin.shapefit).
    "no_volume_fit": ({}, {}, {"chain_pose_fit": "none"}),
}


def _from_files(res, ds):
    """Fits and piecewise structures the workflow wrote for `ds`, in interval order."""
    from reebkin.kin.cluster import load_structure
    from reebkin.stages.cluster import load_fit

    fits = [load_fit(p)[:3] for p in sorted((res / "fit" / ds).glob("*.fit.npz"))]
    structures = [load_structure(p) for p in sorted((res / "kin" / ds).glob("*.kin.json"))]
    return fits, structures


class _Hulls:
    """Each frame's hull (occupancy, origin, voxel size) from ``results/hull/{ds}``, read when asked."""

    def __init__(self, hull_dir, frames):
        self.paths = [hull_dir / f"{int(f):06d}.hull.npz" for f in frames]

    def __len__(self):
        return len(self.paths)

    def __getitem__(self, i):
        from reebkin.hull.carve import load_hull

        hull = load_hull(self.paths[i])
        return hull.occupancy, hull.origin, hull.voxel_size


def _run(variant, graphs, intervals, levels, frames, gt, sim, mesh_dir, files=None):
    d_over, c_over, i_over = VARIANTS[variant][:3]
    fit_level = VARIANTS[variant][3] if len(VARIANTS[variant]) > 3 else None
    dp, cp = DeformParams(**d_over), ClusterParams(**c_over)
    ip = IntegrateParams(**i_over)
    t0 = time.perf_counter()
    fits, structures = ([], []) if files is None else files
    for k in range(len(intervals.model_frame) if files is None else 0):
        fr = list(range(int(intervals.start[k]), int(intervals.stop[k]) + 1))
        level = int(levels[k]) if fit_level is None else fit_level
        res = fit_interval(graphs, int(intervals.model_frame[k]), fr, level=level,
                           deform_params=dp, sim=sim)
        fits.append((res.frames, res.positions, res.edges))
        structures.append(piecewise_structure(res.frames, res.positions, res.edges, params=cp))
    level = int(levels[0]) if fit_level is None else fit_level
    if ip.method == "chains":
        level = ip.chain_level
    own = [(lv.centroid, lv.edges, lv.area) for lv in
           (graphs[int(f)].levels[min(level, len(graphs[int(f)].levels) - 1)] for f in frames)]
    volumes = (_Hulls(mesh_dir.parent.parent / "hull" / mesh_dir.name, frames)
               if ip.chain_pose_fit == "volume" else None)
    ks = integrate_structures(structures, fits, frames, params=ip, graphs=own, volumes=volumes)
    # Method 'chains' has constant lengths by construction (constant_lengths is unused there).
    loose = ks if ip.method == "chains" else integrate_structures(
        structures, fits, frames, graphs=own,
        params=dataclasses.replace(ip, constant_lengths=False))
    seconds = time.perf_counter() - t0
    mm = 1000.0 * ks.positions
    table, _ = evaluate_method(gt, list(mm), [ks.parents] * len(frames), method=variant)
    cv = link_length_cv(mm, ks.parents)
    cv_loose = link_length_cv(1000.0 * loose.positions, loose.parents)
    per_joint = np.zeros(len(gt.names))
    for f in range(len(frames)):
        cost = cdist(gt.positions[f], mm[f])
        rows, cols = linear_sum_assignment(cost)
        per_joint[rows] += cost[rows, cols] / len(frames)
    return {"variant": variant, "edist_mm": table["edist_mm"].mean(),
            "edist_pct": table["edist_pct_height"].mean(), "matched_mm": table["matched_mm"].mean(),
            "matched_pct": 100.0 * table["matched_mm"].mean() / gt.height_mm,
            "n_joints": len(ks.names), "human_pct": 100.0 * table["human_topology"].mean(),
            "n_branch": table["n_branch"].mean(), "end5_pct": 100.0 * (table["n_end"] == 5).mean(),
            "link_cv_pct": 100.0 * np.nanmean(cv), "carried_cv_pct": 100.0 * np.nanmean(cv_loose),
            "seconds": seconds, **{f"joint_{n}": e for n, e in zip(gt.names, per_joint)}}


def _baseline(path, criterion):
    import pandas as pd

    if not path.is_file():
        return float("nan")
    s = pd.read_csv(path, sep="\t")
    row = s[s["criterion"] == criterion]
    return float(row["mean"].iloc[0]) if len(row) else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="walk")
    parser.add_argument("--results", default="results", type=Path)
    parser.add_argument("--groundtruth", default=None, type=Path)
    parser.add_argument("--dataset-dir", default=None, type=Path,
                        help="dataset directory (its groundtruth/ is read)")
    parser.add_argument("--from-files", action="store_true",
                        help="integrate the workflow's fit/kin files instead of re-fitting")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    import pandas as pd

    ds, res = args.dataset, args.results
    intervals, levels = load_intervals(res / "select" / ds / "intervals.tsv")
    frames = np.arange(int(intervals.start.min()), int(intervals.stop.max()) + 1)
    graphs = {int(f): load_reeb_graph(res / "reeb" / ds / f"{int(f):06d}.reeb.json") for f in frames}
    gt_dir = args.groundtruth or ((args.dataset_dir / "groundtruth") if args.dataset_dir else
                                  Path("resources/datasets") / ds / "groundtruth")
    gt = select_frames(load_groundtruth(gt_dir), frames)
    sim = SimilarityCache(graphs, params=SimilarityParams())
    files = _from_files(res, ds) if args.from_files else None
    rows = [_run(v, graphs, intervals, levels, frames, gt, sim, res / "mesh" / ds, files)
            for v in args.variants.split(",")]
    ev = res / "eval" / ds
    cyl = _baseline(ev / "cylinder.summary.tsv", "matched_mm")
    kim = _baseline(ev / "kimimaro_budget.summary.tsv", "matched_mm")
    for r in rows:
        r["cylinder_over_matched"] = cyl / r["matched_mm"]
        r["kimimaro24_over_matched"] = kim / r["matched_mm"]
    table = pd.DataFrame(rows)
    OUT.mkdir(exist_ok=True)
    table.to_csv(OUT / f"bench_accuracy_{ds}.csv", index=False)
    print(f"Dataset {ds}: {len(frames)} frames, height {gt.height_mm:.0f} mm; baselines matched: "
          f"cylinder {cyl:.1f} mm, kimimaro_budget {kim:.1f} mm (from {ev}). Means over frames; "
          "ratios > 1: reebkin better. SIM cache shared across variants (first row pays it).\n")
    print("| variant | Edist mm | Edist % | matched mm | matched % | joints | branch pts | "
          "human % | 5 ends % | link CV % | carried CV % | time s | cyl/matched | kim/matched |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['variant']} | {r['edist_mm']:.1f} | {r['edist_pct']:.2f} | {r['matched_mm']:.1f} | "
              f"{r['matched_pct']:.2f} | {r['n_joints']} | {r['n_branch']:.1f} | {r['human_pct']:.0f} | "
              f"{r['end5_pct']:.0f} | "
              f"{r['link_cv_pct']:.2f} | {r['carried_cv_pct']:.2f} | {r['seconds']:.1f} | "
              f"{r['cylinder_over_matched']:.2f} | {r['kimimaro24_over_matched']:.2f} |")
    joints = [c[len("joint_"):] for c in table.columns if c.startswith("joint_")]
    print("\nMatched (Hungarian) error per ground-truth joint, mm, mean over frames:\n")
    print("| variant | " + " | ".join(joints) + " |")
    print("|---|" + "---|" * len(joints))
    for r in rows:
        print(f"| {r['variant']} | " + " | ".join(f"{r['joint_' + j]:.0f}" for j in joints) + " |")


if __name__ == "__main__":
    main()
