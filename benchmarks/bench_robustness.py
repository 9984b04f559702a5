"""Robustness to bad silhouettes: Edist against mask noise, one wrong mask per frame, and cameras removed.

A synthetic walk (DeepMimic, 15 cameras, ``reebkin synth``) is turned into
studio directories whose ready-made silhouettes are the exact masks, degraded:

* ``noise``: salt-and-pepper (each pixel of the silhouette's bounding box,
  widened by 10 px, flipped with probability p: noise over the whole image
  only slows the octree, which cannot decide the cells it speckles),
  boundary erosion and dilation (a disc of r pixels), every camera and frame;
* ``wrong``: one random camera per frame gets a wrong mask, another frame's
  (12 frames away) on even frames, its own shifted by 30 px on odd ones;
* ``cameras``: exact masks of 15, 12, 8 or 4 of the cameras (evenly spread).

Each is run through the workflow (Snakemake in a scratch directory, up to the
evaluation of reebkin; no baselines) with ``hull.inconsistent_camera: drop``
(the default) and, where it matters, ``keep``. The table gives Edist (mm) and
the cameras the hull stage dropped; a run that fails (e.g. an empty hull)
says so. A PNG plots the three panels.

Usage: ``python benchmarks/bench_robustness.py [--frames 36] [--dataset DIR] [--cores 2] [--plot PNG]
[--scratch DIR --keep-scratch]`` (``--dataset`` reuses a synthesised dataset directory, e.g. the
default run's ``resources/datasets/walk``, else one is synthesised; ``--scratch`` with a killed
run's kept directory resumes it, Snakemake doing only what is left). Writes
``benchmarks/out/bench_robustness.csv`` and ``.png`` (or ``--plot``).
"""

import argparse
import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import yaml

from _common import print_markdown, write_csv
from reebkin.atomic import atomic_path
from reebkin.camera import load_calibration, save_calibration
from reebkin.hull import load_dropped

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
OUT = Path(__file__).parent / "out"
SEED = 0
SALT_PEPPER = (0.02, 0.05)
NOISE_MARGIN_PX = 10
EROSION_PX = (1, 2)
DILATION_PX = (2,)
CAMERAS = (15, 12, 8, 4)
SHIFT_PX = 30
OTHER_FRAME = 12
# (condition, policies): "keep" only where the detector changes the result: a run that
# drops nothing carves the same hulls as with "keep" (its drop count says so).
CONDITIONS = ([(f"cams{n}", ("drop",)) for n in CAMERAS]
              + [(f"saltpepper{p}", ("drop",)) for p in SALT_PEPPER]
              + [(f"erode{r}", ("drop",)) for r in EROSION_PX]
              + [(f"dilate{r}", ("drop",)) for r in DILATION_PX]
              + [("wrong", ("drop", "keep"))])

log = logging.getLogger("bench_robustness")


def _read_mask(dataset, camera, frame):
    return cv2.imread(str(dataset / "groundtruth" / "masks" / camera / f"{frame:06d}.png"), cv2.IMREAD_GRAYSCALE)


def degrade(condition, masks, frames, cameras, rng):
    """Masks {(camera, frame): uint8} of one condition, and the (frame, camera) made wrong."""
    out, wrong = {}, []
    if condition.startswith("saltpepper"):
        p = float(condition[len("saltpepper"):])
        for key, m in masks.items():
            x, y, w, h = cv2.boundingRect(m)
            box = (slice(max(y - NOISE_MARGIN_PX, 0), y + h + NOISE_MARGIN_PX),
                   slice(max(x - NOISE_MARGIN_PX, 0), x + w + NOISE_MARGIN_PX))
            noisy = m.copy()
            flip = rng.random(noisy[box].shape) < p
            noisy[box] = np.where(flip, 255 - noisy[box], noisy[box])
            out[key] = noisy
    elif condition.startswith(("erode", "dilate")):
        op = cv2.erode if condition.startswith("erode") else cv2.dilate
        r = int(condition.removeprefix("erode").removeprefix("dilate"))
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        out = {key: op(m, kernel) for key, m in masks.items()}
    elif condition == "wrong":
        out = dict(masks)
        for i, frame in enumerate(frames):
            cam = cameras[int(rng.integers(len(cameras)))]
            if i % 2 == 0:
                out[cam, frame] = masks[cam, frames[(i + OTHER_FRAME) % len(frames)]]
            else:
                out[cam, frame] = np.roll(masks[cam, frame], SHIFT_PX, axis=1)
            wrong.append((frame, cam))
    else:
        out = dict(masks)
    return out, wrong


def make_studio(dataset, directory, condition, frames, rng):
    """A studio directory (dataset.json, calibration, ground truth, silhouettes) of one condition."""
    cams = load_calibration(dataset / "calibration.json")
    n = int(condition[len("cams"):]) if condition.startswith("cams") else len(cams)
    keep = np.linspace(0, len(cams), n, endpoint=False).astype(int)
    cams = [cams[i] for i in keep]
    ids = [c.id for c in cams]
    masks = {(c, f): _read_mask(dataset, c, f) for c in ids for f in frames}
    masks, wrong = degrade(condition, masks, frames, ids, rng)
    if (directory / "dataset.json").is_file():
        # Resuming (--scratch): the same seed made the same masks; rewriting them would only make
        # Snakemake carve again.
        return wrong
    directory.mkdir(parents=True, exist_ok=True)
    info = json.loads((dataset / "dataset.json").read_text())
    (directory / "dataset.json").write_text(json.dumps({"name": directory.name, "fps": info["fps"],
                                                        "frames": list(frames), "cameras": ids}))
    save_calibration(directory / "calibration.json", cams)
    (directory / "groundtruth").symlink_to((dataset / "groundtruth").resolve())
    for (cam, frame), m in masks.items():
        path = directory / "silhouettes" / cam / f"{frame:06d}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(path), m)
    return wrong


def run_workflow(scratch, names, policy, cores):
    """Snakemake on the studios `names` with one hull policy; keep going past failed datasets."""
    config = {"datasets": {name: {"kind": "studio", "path": str(scratch / "studios" / name)} for name in names},
              "hull": {"inconsistent_camera": policy}}
    work = scratch / policy
    resume = (work / "run.yaml").is_file()
    (work / "config").mkdir(parents=True, exist_ok=True)
    for item in (ROOT / "config").iterdir():
        target = work / "config" / item.name
        if item.is_dir():
            shutil.copytree(item, target, dirs_exist_ok=True)
        else:
            shutil.copy(item, target)
    (work / "run.yaml").write_text(yaml.safe_dump(config))
    targets = [f"results/eval/{name}/reebkin.summary.tsv" for name in names]
    cmd = [str(BIN / "snakemake"), "-s", str(ROOT / "Snakefile"), "--directory", str(work), "--cores", str(cores),
           "--configfile", str(work / "run.yaml"), "--keep-going", "--rerun-incomplete", *targets]
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    with open(work / "snakemake.log", "a" if resume else "w") as fh:
        if resume:
            # A run killed half-way leaves its lock: lift it, then Snakemake does what is left.
            subprocess.run(cmd + ["--unlock"], cwd=work, env=env, stdout=fh, stderr=subprocess.STDOUT, check=False)
        subprocess.run(cmd, cwd=work, env=env, stdout=fh, stderr=subprocess.STDOUT, check=False)
    return work


def collect(work, name, wrong):
    """Edist and drops of one dataset of one run (NaN Edist and the error when it failed)."""
    summary = work / "results" / "eval" / name / "reebkin.summary.tsv"
    row = {"edist_mm": float("nan"), "matched_mm": float("nan"), "status": "ok"}
    if summary.is_file():
        table = pd.read_csv(summary, sep="\t").set_index("criterion")
        row["edist_mm"] = float(table.loc["edist_mm", "mean"])
        if "matched_mm" in table.index:
            row["matched_mm"] = float(table.loc["matched_mm", "mean"])
    else:
        errors = [line for p in sorted((work / "logs").rglob(f"*{name}*/*.log")) if p.is_file()
                  for line in p.read_text().splitlines() if "error:" in line]
        row["status"] = "failed: " + (errors[0].split("error: ", 1)[1][:90] if errors else "see snakemake.log")
    drops = []
    for manifest in sorted((work / "results" / "hull" / name).glob("*.hull.tsv")):
        for rec in pd.read_csv(manifest, sep="\t").to_dict("records"):
            drops += [(int(rec["frame"]), cam) for cam in load_dropped(work / rec["path"])[0]]
    row["cameras_dropped"] = len(drops)
    if wrong:
        row["wrong_dropped"] = len(set(drops) & set(wrong))
        row["clean_dropped"] = len(set(drops) - set(wrong))
    else:
        row["clean_dropped"] = len(drops)
    return row


def plot(path, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = pd.DataFrame(rows)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
    panels = [("mask noise", ["cams15"] + [c for c in df["condition"].unique()
                                          if c.startswith(("saltpepper", "erode", "dilate"))]),
              ("one wrong mask per frame", ["cams15", "wrong"]),
              ("cameras", [f"cams{n}" for n in CAMERAS])]
    for ax, (title, conditions) in zip(axes, panels):
        for k, policy in enumerate(("drop", "keep")):
            sub = df[(df["policy"] == policy) & df["condition"].isin(conditions)].set_index("condition")
            xs = [i for i, c in enumerate(conditions) if c in sub.index]
            ys = [sub.loc[conditions[i], "edist_mm"] for i in xs]
            ax.bar(np.array(xs) + (k - 0.5) * 0.38, np.nan_to_num(ys, nan=0.0), width=0.38, label=policy,
                   color=f"C{k}")
            for x, y in zip(xs, ys):
                if not np.isfinite(y):
                    ax.text(x + (k - 0.5) * 0.38, 1, "failed", rotation=90, ha="center", va="bottom", fontsize=8)
        ax.set_xticks(range(len(conditions)), conditions, rotation=20, fontsize=8)
        ax.set_title(title)
        ax.set_ylabel("Edist (mm)")
        ax.grid(alpha=0.3, axis="y")
    axes[1].legend(title="inconsistent_camera")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=36, help="frames of the walk")
    parser.add_argument("--conditions", help="comma-separated subset of the conditions, e.g. cams15,wrong")
    parser.add_argument("--dataset", type=Path, help="a synthesised dataset directory to reuse")
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--plot", type=Path, default=OUT / "bench_robustness.png", help="the PNG written")
    parser.add_argument("--scratch", type=Path, help="the scratch directory: a killed run's (kept) to resume "
                                                      "it, else a new temporary one")
    parser.add_argument("--keep-scratch", action="store_true", help="leave the scratch directory")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    scratch = args.scratch or Path(tempfile.mkdtemp(prefix="reebkin_robust_"))
    scratch.mkdir(parents=True, exist_ok=True)
    dataset = args.dataset
    if dataset is None:
        dataset = scratch / "walk"
    if not (dataset / "dataset.json").is_file():
        source = {"kind": "deepmimic", "clip": "walk", "fps": 30, "max_frames": args.frames}
        subprocess.run([str(BIN / "reebkin"), "synth", "--name", "walk", "--source", json.dumps(source),
                        "--seed", str(SEED), "--out", str(dataset)], check=True)
    frames = json.loads((dataset / "dataset.json").read_text())["frames"][:args.frames]
    rng = np.random.default_rng(SEED)
    wrong = {}
    chosen = [c for c, _ in CONDITIONS if not args.conditions or c in args.conditions.split(",")]
    conditions = [(c, p) for c, p in CONDITIONS if c in chosen]
    for condition, _ in conditions:
        wrong[condition] = make_studio(dataset, scratch / "studios" / condition, condition, frames, rng)
    rows = []
    for policy in ("drop", "keep"):
        names = [c for c, policies in conditions if policy in policies]
        log.info("running %s on %s", policy, names)
        start = time.perf_counter()
        work = run_workflow(scratch, names, policy, args.cores)
        log.info("%s: %.1f min", policy, (time.perf_counter() - start) / 60)
        for name in names:
            rows.append({"condition": name, "policy": policy, **collect(work, name, wrong[name])})
    keys = ["condition", "policy", "edist_mm", "matched_mm", "cameras_dropped", "wrong_dropped", "clean_dropped",
            "status"]
    rows.sort(key=lambda r: ([c for c, _ in CONDITIONS].index(r["condition"]), r["policy"]))
    print(f"## Edist against bad silhouettes (walk, {len(frames)} frames, 15 cameras 640x480, exact masks "
          "degraded)\n")
    print_markdown(rows, keys)
    write_csv(OUT / "bench_robustness.csv", rows, keys)
    plot(args.plot, rows)
    print(f"\nwritten {OUT / 'bench_robustness.csv'} and {args.plot}; scratch {scratch}")
    if not args.keep_scratch:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
