"""The regression table: every evaluated dataset of a finished run against the issue's targets.

Reads ``results/eval/{dataset}/{method}.summary.tsv`` (reebkin, cylinder, kimimaro_budget) and each
dataset's ``groundtruth/subject.json`` (its source and body), and prints one row per dataset:
subject height, reebkin's joints, Edist and matched error (mm and % of height), the cylinder's and
the budgeted kimimaro's matched errors, the two ratios, and pass/fail per target. Each row says
whether the dataset is development (tuning allowed: DeepMimic walk and dance_a, CMU 131_01,
child_rope, and every body variant other than the adult) or regression (never tuned on).

Targets (issue #14): Edist <= 2.5 % of height, matched <= 4 %, at most 24 joints, matched at least
2x below both the cylinder model and kimimaro at the same joint budget.

Usage, after ``snakemake --configfile config/bodies.yaml`` and/or ``config/regression.yaml``::

    .venv/bin/python benchmarks/bench_regression.py              # every dataset under results/eval
    .venv/bin/python benchmarks/bench_regression.py --datasets walk_child walk_heavy

Writes ``benchmarks/out/regression.csv``.
"""

import argparse
import json
import math
from pathlib import Path

import pandas as pd

from _common import print_markdown, write_csv

#: Clips tuning may use (HELPERS.md "Generalise, don't tune"), by source kind.
DEV_CLIPS = {("deepmimic", "walk"), ("deepmimic", "dance_a"), ("bvh", "131_01"), ("bvh", "child_rope")}
EDIST_PCT, MATCHED_PCT, MAX_JOINTS, RATIO = 2.5, 4.0, 24, 2.0
METHODS = ("reebkin", "cylinder", "kimimaro_budget")
KEYS = ["set", "dataset", "clip", "body", "frames", "height_mm", "joints", "edist_mm", "edist_pct",
        "matched_mm", "matched_pct", "cylinder_matched_mm", "kimimaro_budget_matched_mm", "ratio_cylinder",
        "ratio_kimimaro", "pass_edist", "pass_matched", "pass_joints", "pass_ratios", "pass_all"]


def read_summary(path):
    """{criterion: mean} of one method's summary.tsv."""
    table = pd.read_csv(path, sep="\t")
    return dict(zip(table["criterion"], table["mean"]))


def _source(dataset_dir):
    subject = Path(dataset_dir) / "groundtruth" / "subject.json"
    if not subject.is_file():
        return {}, math.nan
    record = json.loads(subject.read_text())
    return record.get("source", {}), float(record.get("height_mm", math.nan))


def is_development(source):
    """Whether a dataset's source is in the development set."""
    kind = source.get("kind", "")
    clip = source.get("clip", "") if kind == "deepmimic" else Path(source.get("path", "")).stem
    return (kind, clip) in DEV_CLIPS or source.get("body", "adult") != "adult"


def row(dataset, results, resources):
    """The regression row of one dataset, or None when a method's summary is missing."""
    base = Path(results) / "eval" / dataset
    paths = {m: base / f"{m}.summary.tsv" for m in METHODS}
    if not all(p.is_file() for p in paths.values()):
        return None
    s = {m: read_summary(p) for m, p in paths.items()}
    # A sweep point that changes the synthesis has its own dataset; the others share their base's.
    own = Path(resources) / dataset
    source, height = _source(own if own.is_dir() else Path(resources) / dataset.split("@")[0])
    r = s["reebkin"]
    if not height == height:
        height = 100.0 * r["edist_mm"] / r["edist_pct_height"]
    kind = source.get("kind", "?")
    out = {
        "set": "dev" if is_development(source) else "regression", "dataset": dataset,
        "clip": source.get("clip") if kind == "deepmimic" else Path(source.get("path", "?")).stem,
        "body": source.get("body", "adult"), "frames": int(r.get("n_frames", 0)), "height_mm": round(height),
        "joints": r["n_joints"], "edist_mm": r["edist_mm"], "edist_pct": r["edist_pct_height"],
        "matched_mm": r["matched_mm"], "matched_pct": 100.0 * r["matched_mm"] / height,
        "cylinder_matched_mm": s["cylinder"]["matched_mm"],
        "kimimaro_budget_matched_mm": s["kimimaro_budget"]["matched_mm"],
    }
    out["ratio_cylinder"] = out["cylinder_matched_mm"] / out["matched_mm"]
    out["ratio_kimimaro"] = out["kimimaro_budget_matched_mm"] / out["matched_mm"]
    checks = {"pass_edist": out["edist_pct"] <= EDIST_PCT, "pass_matched": out["matched_pct"] <= MATCHED_PCT,
              "pass_joints": out["joints"] <= MAX_JOINTS,
              "pass_ratios": min(out["ratio_cylinder"], out["ratio_kimimaro"]) >= RATIO}
    out.update({k: "pass" if v else "FAIL" for k, v in checks.items()})
    out["pass_all"] = "pass" if all(checks.values()) else "FAIL"
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results", help="the run's results directory")
    parser.add_argument("--resources", default="resources/datasets", help="the run's synthesised datasets")
    parser.add_argument("--datasets", nargs="*", help="datasets to tabulate (default: all evaluated)")
    parser.add_argument("--out", default="benchmarks/out/regression.csv")
    args = parser.parse_args()
    names = args.datasets or sorted(p.name for p in (Path(args.results) / "eval").iterdir() if p.is_dir())
    rows = [r for r in (row(d, args.results, args.resources) for d in names) if r is not None]
    rows.sort(key=lambda r: (r["set"], r["clip"], r["body"], r["dataset"]))
    if not rows:
        raise SystemExit(f"no dataset under {args.results}/eval has the summaries of {', '.join(METHODS)}")
    print_markdown(rows, KEYS)
    for label in ("dev", "regression"):
        part = [r for r in rows if r["set"] == label]
        if part:
            n = sum(r["pass_all"] == "pass" for r in part)
            print(f"\n{label}: {n}/{len(part)} datasets meet every target; median Edist "
                  f"{pd.Series([r['edist_pct'] for r in part]).median():.2f} % of height, median matched "
                  f"{pd.Series([r['matched_pct'] for r in part]).median():.2f} %, lowest ratios "
                  f"{min(r['ratio_cylinder'] for r in part):.2f} (cylinder) "
                  f"{min(r['ratio_kimimaro'] for r in part):.2f} (kimimaro)")
    write_csv(args.out, rows, KEYS)


if __name__ == "__main__":
    main()
