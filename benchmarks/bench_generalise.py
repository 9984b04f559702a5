"""Issue #14's whole target table over finished runs, and where the error sits.

Reads one or more finished runs (``--results DIR ...``; each a ``results/`` directory, its
datasets in ``DIR/../resources/datasets`` unless ``--resources`` says otherwise) and prints one
row per dataset: its set (development or regression, as ``bench_regression.py`` labels them),
subject height, frames, reebkin's joints, Edist and matched error (% of height), the ratios of the
cylinder model's and the budgeted kimimaro's matched errors to reebkin's, the share of joints
inside every camera's silhouette, the share of bone samples inside the hull, left/right swaps,
and pass/fail per target that applies to the dataset (``-``: not a target there):

* every DeepMimic clip and every body variant: Edist <= 2.5 % of height, matched <= 4 %,
  <= 24 joints, matched at least 2x below both the cylinder model and kimimaro at the same
  joint budget, and inside every silhouette >= 99 % (a synthetic clip);
* CMU 131_01 on the adult body: Edist <= 2.5 % (and inside >= 99 %, a synthetic clip);
* a studio without ground truth (child_rope): inside every silhouette >= 98 % and no
  left/right swap; the ground-truth columns stay empty.

A dataset's source is read from its run's ``results/tables/config.yaml`` (the run config),
its height from ``groundtruth/subject.json``.

With ``--diagnose`` a second table follows, for every dataset that fails a target: its worst
ground-truth joints (mean one-to-one matched error over frames, as ``bench_accuracy.py``), its
worst frames, and what the frames' own Reeb graphs at the integration's level
(``integrate.chain_level``) show: the share of frames with fewer than five end-points and the
matched error in those frames against the others. A studio without ground truth gets its joints
least often inside every silhouette (``quality_joints.tsv``) instead.

Usage::

    .venv/bin/python benchmarks/bench_generalise.py --results runs/regression/results \\
        runs/bodies/results runs/cmu_full/results runs/child_rope/results --diagnose

Writes ``benchmarks/out/generalise.csv`` (and ``generalise_joints.csv``, ``generalise_frames.csv``
with ``--diagnose``).
"""

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from _common import print_markdown, write_csv
from bench_regression import MATCHED_PCT, MAX_JOINTS, RATIO, EDIST_PCT, read_summary, is_development

#: Share of joints inside every silhouette: synthetic clips, the real capture (issue #14).
INSIDE_SYNTHETIC_PCT, INSIDE_REAL_PCT = 99.0, 98.0
#: Reeb-graph end-points of a human (head, two hands, two feet).
HUMAN_ENDS = 5
WORST_JOINTS, WORST_FRAMES = 5, 5
#: A ground-truth end joint (head, wrist, ankle) farther than this from every end node of the
#: frame's Reeb graph has lost its branch. Where the branch is there, the foot's end node lies
#: 140-165 mm from the ankle and the hand's 45-120 mm from the wrist (DeepMimic kick, adult body).
BRANCH_REACH_MM = 200.0
KEYS = ["set", "dataset", "source", "body", "frames", "height_mm", "joints", "edist_pct", "matched_pct",
        "ratio_cylinder", "ratio_kimimaro", "inside_pct", "bones_in_hull_pct", "lr_swaps",
        "edist", "matched", "n_joints", "ratios", "inside", "swaps", "all"]
CSV_KEYS = KEYS[:7] + ["edist_mm", "matched_mm", "cylinder_matched_mm", "kimimaro_budget_matched_mm"] + KEYS[7:] + [
    "results", "resources"]
TARGETS = ("edist", "matched", "n_joints", "ratios", "inside", "swaps")


def _run_datasets(results):
    """Dataset name -> source mapping of a finished run (its gathered config)."""
    path = Path(results) / "tables" / "config.yaml"
    if not path.is_file():
        return {}
    return (yaml.safe_load(path.read_text()) or {}).get("datasets", {}) or {}


def _label(source):
    kind = source.get("kind", "?")
    if kind == "deepmimic":
        return f"deepmimic {source.get('clip', '?')}"
    return f"{kind} {Path(str(source.get('path', '?'))).stem}"


def applicable(source, has_groundtruth):
    """The targets (of :data:`TARGETS`) that issue #14 sets for a dataset of this source."""
    kind, body = source.get("kind", "?"), source.get("body", "adult") or "adult"
    if not has_groundtruth:
        return {"inside", "swaps"}
    if kind == "deepmimic" or body != "adult":
        return {"edist", "matched", "n_joints", "ratios", "inside"}
    return {"edist", "inside"}


def _development(source):
    if source.get("kind") == "studio":
        # The real capture is development data (HELPERS.md); a user's other studio is not.
        return Path(str(source.get("path", ""))).name == "child_rope"
    return is_development(source)


def dataset_row(results, resources, dataset, source):
    """The target row of one dataset, or None when reebkin's tables are missing."""
    ev = Path(results) / "eval" / dataset
    quality = ev / "reebkin.quality_summary.tsv"
    summaries = {m: ev / f"{m}.summary.tsv" for m in ("reebkin", "cylinder", "kimimaro_budget")}
    has_gt = summaries["reebkin"].is_file()
    if not has_gt and not quality.is_file():
        return None
    subject = Path(resources) / dataset / "groundtruth" / "subject.json"
    height = float(json.loads(subject.read_text())["height_mm"]) if subject.is_file() else math.nan
    out = {"set": "development" if _development(source) else "regression", "dataset": dataset,
           "source": _label(source), "body": "-" if source.get("kind") == "studio" else source.get("body", "adult") or "adult", "height_mm": height,
           "results": str(results)}
    for key in KEYS[6:14] + CSV_KEYS[7:11]:
        out.setdefault(key, math.nan)
    if has_gt:
        s = {m: read_summary(p) for m, p in summaries.items() if p.is_file()}
        r = s["reebkin"]
        if not height == height:
            height = out["height_mm"] = 100.0 * r["edist_mm"] / r["edist_pct_height"]
        out.update(frames=int(r["n_frames"]), joints=int(r["n_joints"]), edist_mm=r["edist_mm"],
                   edist_pct=r["edist_pct_height"], matched_mm=r["matched_mm"],
                   matched_pct=100.0 * r["matched_mm"] / height)
        for m in ("cylinder", "kimimaro_budget"):
            value = s.get(m, {}).get("matched_mm", math.nan)
            out[f"{m}_matched_mm"] = value
            out["ratio_" + m.split("_")[0]] = value / r["matched_mm"]
    if quality.is_file():
        q = pd.read_csv(quality, sep="\t").iloc[0]
        out.update(inside_pct=float(q["inside_silhouettes_pct"]), bones_in_hull_pct=float(q["bone_inside_hull_pct"]),
                   lr_swaps=q["lr_swaps"])
        if not has_gt:
            out.update(frames=int(q["n_frames"]), joints=int(q["n_joints"]))
    inside_target = INSIDE_SYNTHETIC_PCT if has_gt else INSIDE_REAL_PCT
    checks = {
        "edist": out["edist_pct"] <= EDIST_PCT, "matched": out["matched_pct"] <= MATCHED_PCT,
        "n_joints": out["joints"] <= MAX_JOINTS,
        "ratios": min(out["ratio_cylinder"], out["ratio_kimimaro"]) >= RATIO,
        "inside": out["inside_pct"] >= inside_target, "swaps": out["lr_swaps"] == 0,
    }
    wanted = applicable(source, has_gt)
    # A criterion whose table is not (yet) written is '?', not a failure.
    measured = {"inside": quality.is_file(), "swaps": quality.is_file()}
    for key in TARGETS:
        out[key] = "-" if key not in wanted else "?" if not measured.get(key, True) else \
            "pass" if checks[key] else "FAIL"
    states = {out[k] for k in wanted}
    out["all"] = "FAIL" if "FAIL" in states else "?" if "?" in states else "pass"
    return out


def _acquired(results, dataset):
    table = pd.read_parquet(Path(results) / dataset / "joints.parquet")
    wide = table.set_index(["frame", "joint"])[["x_mm", "y_mm", "z_mm"]].unstack("joint").sort_index()
    names = list(dict.fromkeys(table["joint"]))
    return wide.index.to_numpy(np.int64), np.stack([wide[c][names].to_numpy(np.float64)
                                                    for c in ("x_mm", "y_mm", "z_mm")], axis=-1)


def _reeb_ends(results, dataset, frames, level):
    """Each frame's own Reeb graph at `level`: its end-point count (-1 where the graph is missing)
    and its end nodes' centroids (mm, the library's Y-up world)."""
    from reebkin.reeb.graph import load_reeb_graph, topology

    counts, centroids = np.full(len(frames), -1, dtype=np.int64), []
    for k, f in enumerate(frames):
        path = Path(results) / "reeb" / dataset / f"{int(f):06d}.reeb.json"
        if not path.is_file():
            centroids.append(np.zeros((0, 3)))
            continue
        lv = load_reeb_graph(path).levels
        lv = lv[min(level, len(lv) - 1)]
        counts[k] = topology(lv).n_end
        degree = np.bincount(lv.edges.ravel(), minlength=len(lv.centroid))
        centroids.append(1000.0 * lv.centroid[degree == 1])
    return counts, centroids


def missing_branches(gt_ends, centroids):
    """Per frame and ground-truth end joint, whether the frame's Reeb graph lacks its branch.

    A branch is missing when no end node lies within :data:`BRANCH_REACH_MM` of the end joint,
    or when the end node nearest to it is nearer to another end joint (two limbs merged into one
    branch, as legs in a dress).
    """
    out = np.ones(gt_ends.shape[:2], dtype=bool)
    for k, nodes in enumerate(centroids):
        if len(nodes) == 0:
            continue
        d = cdist(gt_ends[k], nodes)
        nearest = d.argmin(axis=1)
        owner = d.argmin(axis=0)
        out[k] = (d[np.arange(len(nearest)), nearest] > BRANCH_REACH_MM) | (owner[nearest] != np.arange(len(nearest)))
    return out


def errors(results, resources, dataset):
    """Per frame and ground-truth joint, the one-to-one matched error (mm), and the ground truth.

    Returns
    -------
    err : (F, K) float64
        NaN for a ground-truth joint left unmatched in its frame.
    gt : GroundTruth
        Restricted to the frames of the acquired joints.
    """
    from reebkin.stages.evaluate import load_groundtruth, select_frames

    own, acquired = _acquired(results, dataset)
    gt = load_groundtruth(Path(resources) / dataset / "groundtruth")
    frames = np.intersect1d(own, gt.frames)
    gt = select_frames(gt, frames)
    acquired = acquired[np.searchsorted(own, frames)]
    err = np.full((len(frames), len(gt.names)), np.nan)
    for k in range(len(frames)):
        ok = np.isfinite(acquired[k]).all(axis=1)
        cost = cdist(gt.positions[k], acquired[k][ok])
        rows, cols = linear_sum_assignment(cost)
        err[k, rows] = cost[rows, cols]
    return err, gt


def _share(mask, values):
    return float(np.mean(values[mask])) if mask.any() else math.nan


def diagnose(row, *, level):
    """Where a failing dataset's error sits: worst joints and frames, and its Reeb graphs' branches.

    Returns the diagnosis row and, with ground truth, the per-joint and per-frame rows (else None).
    """
    results, resources, dataset = Path(row["results"]), Path(row["resources"]), row["dataset"]
    failed = ", ".join(k for k in TARGETS if row[k] == "FAIL")
    if row["edist"] == "-" and row["matched"] == "-":
        ev = results / "eval" / dataset
        joints = pd.read_csv(ev / "reebkin.quality_joints.tsv", sep="\t").sort_values("inside_silhouettes_pct")
        frames = pd.read_csv(ev / "reebkin.quality.tsv", sep="\t")
        counts, _ = _reeb_ends(results, dataset, frames["frame"].to_numpy(), level)
        worst = frames.sort_values("inside_silhouettes_pct").head(WORST_FRAMES)
        lacking = counts < HUMAN_ENDS
        inside = frames["inside_silhouettes_pct"].to_numpy(np.float64)
        swaps = frames.loc[frames["lr_swaps"] > 0, "frame"].tolist() if "lr_swaps" in frames else []
        return {"dataset": dataset, "failed": failed, "unit": "inside %",
                "worst_joints": ", ".join(f"{j} {v:.0f}" for j, v in
                                          zip(joints["joint"][:WORST_JOINTS], joints["inside_silhouettes_pct"])),
                "worst_frames": ", ".join(f"{int(f)} ({v:.0f})" for f, v in
                                          zip(worst["frame"], worst["inside_silhouettes_pct"])),
                "lacking_ends_pct": 100.0 * lacking.mean(), "in_lacking": _share(lacking, inside),
                "in_others": _share(~lacking, inside), "missing_branches": "-",
                "swap_frames": " ".join(map(str, swaps[:10])) or "-"}, None, None
    err, gt = errors(results, resources, dataset)
    frames, names = gt.frames, gt.names
    per_joint, per_frame = np.nanmean(err, axis=0), np.nanmean(err, axis=1)
    counts, centroids = _reeb_ends(results, dataset, frames, level)
    lacking = counts < HUMAN_ENDS
    leaves = np.setdiff1d(np.arange(len(names)), gt.parents[gt.parents >= 0])
    missing = missing_branches(gt.positions[:, leaves], centroids)
    worst = np.argsort(-per_frame)[:WORST_FRAMES]
    joint_rows = [{"dataset": dataset, "joint": n, "matched_mm": float(e)} for n, e in zip(names, per_joint)]
    frame_rows = [{"dataset": dataset, "frame": int(f), "matched_mm": float(e), "reeb_ends": int(n),
                   "missing": " ".join(names[leaves[i]] for i in np.flatnonzero(missing[k]))}
                  for k, (f, e, n) in enumerate(zip(frames, per_frame, counts))]
    lost = missing.mean(axis=0)
    return {"dataset": dataset, "failed": failed, "unit": "matched mm",
            "worst_joints": ", ".join(f"{names[j]} {per_joint[j]:.0f}" for j in np.argsort(-per_joint)[:WORST_JOINTS]),
            "worst_frames": ", ".join(f"{int(frames[k])} ({per_frame[k]:.0f}, {int(counts[k])} ends)" for k in worst),
            "lacking_ends_pct": 100.0 * lacking.mean(), "in_lacking": _share(lacking, per_frame),
            "in_others": _share(~lacking, per_frame),
            "missing_branches": ", ".join(f"{names[leaves[i]]} {100 * lost[i]:.0f} %" for i in np.argsort(-lost)
                                          if lost[i] > 0) or "none",
            "swap_frames": "-"}, joint_rows, frame_rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", nargs="+", default=["results"], help="finished runs' results directories")
    parser.add_argument("--resources", nargs="*", default=None,
                        help="their datasets directories, one per --results (default: DIR/../resources/datasets)")
    parser.add_argument("--datasets", nargs="*", help="datasets to tabulate (default: every one of each run)")
    parser.add_argument("--diagnose", action="store_true", help="also tabulate where each failing dataset errs")
    parser.add_argument("--level", type=int, default=None,
                        help="Reeb-graph level of the diagnosis (default: the default run's integrate.chain_level)")
    parser.add_argument("--out", default="benchmarks/out/generalise.csv")
    args = parser.parse_args()
    resources = args.resources or [str(Path(r).resolve().parent / "resources" / "datasets") for r in args.results]
    if len(resources) != len(args.results):
        raise SystemExit("give one --resources directory per --results directory")
    rows = []
    for results, res in zip(args.results, resources):
        sources = _run_datasets(results)
        evaluated = sorted(p.name for p in (Path(results) / "eval").iterdir() if p.is_dir()) \
            if (Path(results) / "eval").is_dir() else []
        for dataset in evaluated:
            if args.datasets and dataset not in args.datasets:
                continue
            row = dataset_row(results, res, dataset, sources.get(dataset, {}))
            if row is not None:
                row["resources"] = res
                rows.append(row)
    if not rows:
        raise SystemExit(f"no dataset under {', '.join(args.results)} has reebkin's evaluation or quality tables")
    rows.sort(key=lambda r: (r["set"], r["source"], r["body"], r["dataset"]))
    shown = [{**r, "height_mm": round(r["height_mm"]) if r["height_mm"] == r["height_mm"] else "-"} for r in rows]
    print_markdown(shown, KEYS)
    for label in ("development", "regression"):
        part = [r for r in rows if r["set"] == label]
        if part:
            n = sum(r["all"] == "pass" for r in part)
            fails = {k: sum(r[k] == "FAIL" for r in part) for k in TARGETS}
            print(f"\n{label}: {n}/{len(part)} datasets meet every target that applies; failures per target: "
                  + ", ".join(f"{k} {v}" for k, v in fails.items()))
    write_csv(args.out, rows, CSV_KEYS)
    if not args.diagnose:
        return
    if args.level is None:
        from reebkin.kin.integrate import IntegrateParams

        args.level = IntegrateParams().chain_level
    table, joints, frames = [], [], []
    for r in rows:
        if r["all"] == "FAIL":
            d, j, f = diagnose(r, level=args.level)
            table.append(d)
            joints += j or []
            frames += f or []
    if not table:
        return
    print(f"\nWhere the failing datasets err (Reeb graphs at level {args.level}; 'lacking': frames whose own "
          f"graph has fewer than {HUMAN_ENDS} end-points):\n")
    print("'worst_joints' / 'worst_frames': matched mm (inside-every-silhouette % without ground truth); "
          "'in_lacking' / 'in_others': the same in frames whose graph lacks an end-point and in the others; "
          f"'missing_branches': share of frames whose graph has no end node within {BRANCH_REACH_MM:.0f} mm of "
          "that ground-truth end joint, or shares it with a nearer one.\n")
    print_markdown(table, ["dataset", "failed", "unit", "worst_joints", "worst_frames", "lacking_ends_pct",
                           "in_lacking", "in_others", "missing_branches", "swap_frames"])
    out = Path(args.out)
    write_csv(out.with_name(out.stem + "_diagnosis.csv"), table, list(table[0]))
    if joints:
        write_csv(out.with_name(out.stem + "_joints.csv"), joints, list(joints[0]))
        write_csv(out.with_name(out.stem + "_frames.csv"), frames, list(frames[0]))


if __name__ == "__main__":
    main()
