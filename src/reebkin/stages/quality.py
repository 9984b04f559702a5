"""``reebkin quality``: criteria of one method's joints that need no ground truth.

For every frame of a joints table (any dataset, a user's studio included) the
joints are reprojected into every camera and compared with the silhouettes the
hull was carved from, the bones are sampled against the frame's hull, and over
the sequence the bone lengths, the joints' accelerations and the left/right
labels of the limbs are checked (:mod:`reebkin.evaluate.plausibility`).

Writes a per-frame table, a one-row summary (column names carry the units) and
optionally a per-joint table.
"""

import json
import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..cli import parse_frames
from ..errors import ReebkinError
from ..evaluate.plausibility import (SILHOUETTE_TOLERANCE_M, HullDistance, SilhouetteDistance,
                                     acceleration_magnitude, bone_inside_hull, left_right_pairs,
                                     left_right_swaps)

__all__ = ["add_arguments", "run", "load_views", "joints_to_world", "read_masks", "structure_branches", "FRAME_COLUMNS",
           "SUMMARY_COLUMNS", "JOINT_COLUMNS"]

log = logging.getLogger(__name__)

#: Columns of the per-frame table.
FRAME_COLUMNS = ("frame", "method", "n_joints", "n_absent", "inside_silhouettes_pct", "silhouette_distance_max_mm",
                 "bone_inside_hull_pct", "jitter_rms_mm_s2", "lr_swaps")
#: Columns of the summary (one row).
SUMMARY_COLUMNS = ("method", "n_frames", "n_joints", "absent_joints_pct", "inside_silhouettes_pct",
                   "frames_all_inside_pct", "silhouette_distance_p95_mm", "bone_inside_hull_pct",
                   "bone_length_cv_pct", "jitter_rms_mm_s2", "lr_swaps")
#: Columns of the per-joint table.
JOINT_COLUMNS = ("method", "joint", "branch", "inside_silhouettes_pct", "silhouette_distance_median_mm",
                 "silhouette_distance_max_mm")


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--dataset", required=True, type=Path,
                        help="dataset directory (calibration.json, dataset.json for the fps)")
    parser.add_argument("--silhouettes", required=True,
                        help="silhouette path pattern with {camera} and {frame} (those the hull used)")
    parser.add_argument("--hulls", required=True, help="hull .npz path pattern with {frame}")
    parser.add_argument("--joints", required=True, type=Path, help="joints .parquet of the method")
    parser.add_argument("--structure", required=True, type=Path, help="structure .json of the method")
    parser.add_argument("--method", required=True, help="method name written in the tables")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="only these frames (default: every frame of the joints table)")
    parser.add_argument("--frames-table", required=True, type=Path, help="per-frame criteria .tsv")
    parser.add_argument("--summary", required=True, type=Path, help="summary .tsv (one row)")
    parser.add_argument("--joints-table", type=Path, default=None, help="optional per-joint .tsv")


def load_views(dataset_dir):
    """Cameras and frame rate of a dataset directory.

    The one place the quality and overlay stages read a dataset's calibration,
    so that a new dataset loader replaces it alone.

    Returns
    -------
    cameras : tuple of Camera
        World frame of the library (Y up, metres).
    fps : float
    """
    from ..camera import load_calibration

    dataset_dir = Path(dataset_dir)
    cameras = load_calibration(dataset_dir / "calibration.json")
    path = dataset_dir / "dataset.json"
    try:
        fps = float(json.loads(path.read_text())["fps"])
    except FileNotFoundError:
        raise ReebkinError(f"{path}: not found; a dataset directory needs dataset.json with its fps")
    except (KeyError, TypeError, ValueError) as exc:
        raise ReebkinError(f"{path}: needs a numeric 'fps' ({exc}); add it")
    return cameras, fps


def joints_to_world(positions_mm):
    """Joints of a results table (the dataset's axes, mm) in the library's world (Y up, metres).

    Today a dataset's world is the library's; a studio in other axes converts here.
    """
    return np.asarray(positions_mm, dtype=np.float64) / 1000.0


def read_masks(pattern, cameras, frame):
    """One frame's silhouettes, one per camera (None where the file is absent)."""
    import cv2

    masks = []
    for cam in cameras:
        path = Path(pattern.format(frame=f"{frame:06d}", camera=cam.id))
        if not path.is_file():
            masks.append(None)
            continue
        mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if mask is None:
            raise ReebkinError(f"{path}: frame {frame} camera '{cam.id}' silhouette is not an image; "
                               "re-run the silhouettes stage")
        if mask.shape != (cam.height, cam.width):
            raise ReebkinError(f"{path}: frame {frame} camera '{cam.id}' silhouette is {mask.shape[::-1]}, "
                               f"the calibration says {cam.width}x{cam.height}; fix one of them")
        masks.append(mask)
    return masks


def structure_branches(structure_path, n):
    """Branch label of each of the `n` joints of a structure JSON (None where it has none)."""
    try:
        joints = json.loads(Path(structure_path).read_text()).get("joints", [])
    except (OSError, json.JSONDecodeError, AttributeError):
        return [None] * n
    branches = [j.get("branch") if isinstance(j, dict) else None for j in joints]
    return branches if len(branches) == n else [None] * n


def _pct(mask):
    mask = np.asarray(mask, dtype=np.float64)
    return 100.0 * float(mask.mean()) if mask.size else float("nan")


def _write_tsv(path, table):
    with atomic_path(path) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.6g")


def run(args):
    """Compute the criteria of one method and write the tables."""
    import pandas as pd

    from ..evaluate.criteria import link_length_cv
    from ..hull.carve import load_hull
    from .evaluate import load_structure

    cameras, fps = load_views(args.dataset)
    frames, positions, parents, fixed, fixed_parents = load_structure(args.joints, args.structure)
    if args.frames is not None:
        wanted = np.asarray(args.frames, dtype=np.int64)
        absent = np.setdiff1d(wanted, frames)
        if absent.size:
            raise ReebkinError(f"{args.joints}: lacks frame(s) {absent[:5].tolist()} of --frames; "
                               "choose frames the table has")
        sel = np.searchsorted(frames, wanted)
        frames, positions, parents = wanted, [positions[i] for i in sel], [parents[i] for i in sel]
        fixed = fixed[sel] if fixed is not None else None

    rows, worst_per_joint, missing_masks = [], [], 0
    for k, frame in enumerate(frames):
        frame = int(frame)
        world = joints_to_world(positions[k])
        masks = read_masks(args.silhouettes, cameras, frame)
        missing_masks += sum(m is None for m in masks)
        if all(m is None for m in masks):
            raise ReebkinError(f"{args.silhouettes}: frame {frame} has no silhouette of any camera; "
                               "give the pattern the hull stage used")
        d = SilhouetteDistance(cameras, masks).distance_m(world)
        present = np.isfinite(world).all(axis=1)
        worst = np.where(np.isnan(d), -np.inf, d).max(axis=1, initial=-np.inf)
        worst = np.where(present, worst, np.nan)
        worst_per_joint.append(worst)
        h = load_hull(args.hulls.format(frame=f"{frame:06d}"))
        bones = bone_inside_hull(world, parents[k], HullDistance(h.occupancy, h.origin, h.voxel_size))
        bones = bones[np.isfinite(bones)]
        rows.append({"frame": frame, "method": args.method, "n_joints": int(len(world)),
                     "n_absent": int((~present).sum()),
                     "inside_silhouettes_pct": _pct(worst[present] <= SILHOUETTE_TOLERANCE_M),
                     "silhouette_distance_max_mm": 1000.0 * float(worst[present].max()) if present.any()
                     else float("nan"),
                     "bone_inside_hull_pct": 100.0 * float(bones.mean()) if bones.size else float("nan")})
    table = pd.DataFrame(rows, columns=list(FRAME_COLUMNS))

    cv_pct = jitter = swaps_total = float("nan")
    if fixed is not None and len(frames):
        cv = link_length_cv(fixed, fixed_parents)
        cv = cv[np.isfinite(cv)]
        cv_pct = 100.0 * float(cv.mean()) if cv.size else float("nan")
        acc = acceleration_magnitude(fixed, frames, fps=fps)
        with np.errstate(invalid="ignore"):
            table["jitter_rms_mm_s2"] = [float(np.sqrt(np.mean(a[np.isfinite(a)] ** 2)))
                                         if np.isfinite(a).any() else np.nan for a in acc]
        finite = acc[np.isfinite(acc)]
        jitter = float(np.sqrt(np.mean(finite ** 2))) if finite.size else float("nan")
        pairs, limbs = left_right_pairs(structure_branches(args.structure, fixed.shape[1]))
        if len(pairs):
            swaps = left_right_swaps(fixed, pairs, limbs)
            table["lr_swaps"] = swaps
            swaps_total = int(swaps.sum())

    joints_all = np.concatenate(worst_per_joint) if worst_per_joint else np.zeros(0)
    present_all = joints_all[np.isfinite(joints_all)]
    all_inside = [(w[np.isfinite(w)] <= SILHOUETTE_TOLERANCE_M).all() for w in worst_per_joint]
    bone_rows = table["bone_inside_hull_pct"].to_numpy(np.float64)
    summary = pd.DataFrame([{
        "method": args.method, "n_frames": int(len(frames)),
        "n_joints": int(table["n_joints"].max()) if len(table) else 0,
        "absent_joints_pct": 100.0 * (1.0 - present_all.size / joints_all.size) if joints_all.size else float("nan"),
        "inside_silhouettes_pct": _pct(present_all <= SILHOUETTE_TOLERANCE_M),
        "frames_all_inside_pct": _pct(all_inside),
        "silhouette_distance_p95_mm": 1000.0 * float(np.percentile(present_all, 95)) if present_all.size
        else float("nan"),
        "bone_inside_hull_pct": float(np.nanmean(bone_rows)) if np.isfinite(bone_rows).any() else float("nan"),
        "bone_length_cv_pct": cv_pct, "jitter_rms_mm_s2": jitter, "lr_swaps": swaps_total,
    }], columns=list(SUMMARY_COLUMNS))
    _write_tsv(args.frames_table, table)
    _write_tsv(args.summary, summary)
    if args.joints_table is not None:
        _write_tsv(args.joints_table, _joint_table(args, fixed, worst_per_joint))
    if missing_masks:
        log.warning("%s: %d silhouettes absent (those cameras were not checked)", args.silhouettes, missing_masks)
    s = summary.iloc[0]
    log.info("%s: %d frames, %.1f %% of joints inside every silhouette, %.1f %% of bone samples inside the hull, "
             "bone-length CV %.2f %%, jitter %.0f mm/s^2, %s left/right swaps", args.method, len(frames),
             s["inside_silhouettes_pct"], s["bone_inside_hull_pct"], s["bone_length_cv_pct"],
             s["jitter_rms_mm_s2"], s["lr_swaps"])


def _joint_table(args, fixed, worst_per_joint):
    """Per joint of a fixed structure: how often and how far it leaves the silhouettes."""
    import pandas as pd

    if fixed is None or not worst_per_joint:
        return pd.DataFrame(columns=list(JOINT_COLUMNS))
    names = [j["name"] for j in json.loads(Path(args.structure).read_text())["joints"]]
    branches = structure_branches(args.structure, len(names))
    worst = np.stack(worst_per_joint)
    rows = []
    for j, name in enumerate(names):
        w = worst[:, j][np.isfinite(worst[:, j])]
        rows.append({"method": args.method, "joint": name, "branch": branches[j] or "",
                     "inside_silhouettes_pct": _pct(w <= SILHOUETTE_TOLERANCE_M),
                     "silhouette_distance_median_mm": 1000.0 * float(np.median(w)) if w.size else float("nan"),
                     "silhouette_distance_max_mm": 1000.0 * float(w.max()) if w.size else float("nan")})
    return pd.DataFrame(rows, columns=list(JOINT_COLUMNS))
