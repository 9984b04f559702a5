"""``reebkin quality``: criteria of the methods' joints that need no ground truth.

For every frame of the joints tables of a dataset's methods (any dataset, a user's studio included) the
joints are reprojected into every camera and compared with the silhouettes the
hull was carved from, the bones are sampled against the frame's hull, and over
the sequence the bone lengths, the joints' accelerations and the left/right
labels of the limbs are checked (:mod:`reebkin.evaluate.plausibility`).

Writes per method a per-frame table, a one-row summary (column names carry
the units) and optionally a per-joint table. The methods are judged in one
pass, so each frame's silhouettes are read and distance-transformed once.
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
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run", "load_views", "joints_to_world", "read_masks", "structure_branches", "method_tables", "FRAME_COLUMNS",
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
    add_studio_arguments(parser)
    parser.add_argument("--silhouettes", default=None,
                        help="silhouette path pattern with {camera} and {frame} (those the hull used; "
                             "default: the studio's own silhouettes)")
    parser.add_argument("--hulls", required=True, help="hull .npz path pattern with {frame}")
    parser.add_argument("--methods", required=True, nargs="+", help="method names written in the tables")
    parser.add_argument("--joints", required=True, nargs="+", type=Path,
                        help="joints .parquet of each method, same order as --methods")
    parser.add_argument("--structures", required=True, nargs="+", type=Path,
                        help="structure .json of each method, same order")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="only these frames (default: every frame of the first joints table)")
    parser.add_argument("--frames-tables", required=True, nargs="+", type=Path,
                        help="per-frame criteria .tsv of each method")
    parser.add_argument("--summaries", required=True, nargs="+", type=Path, help="summary .tsv (one row) of each method")
    parser.add_argument("--joints-tables", nargs="*", type=Path, default=[],
                        help="optional per-joint .tsv of each method")


def load_views(studio):
    """Cameras and frame rate of a dataset, read through its manifest.

    Returns
    -------
    cameras : tuple of Camera
        World frame of the library (Y up, metres); empty for a studio without cameras
        (volumes or meshes), whose silhouette criterion is then not computed.
    fps : float
    """
    from ..studio import load_cameras

    cameras = load_cameras(studio) if studio.calibration is not None else ()
    return cameras, float(studio.fps)


def joints_to_world(positions_mm, studio):
    """Joints of a results table (the dataset's axes, mm) in the library's world (Y up, metres)."""
    return studio.axes.from_studio_mm(positions_mm)


def read_masks(pattern, cameras, frame, studio):
    """One frame's silhouettes, one per camera (None where the file is absent).

    `pattern` names the silhouettes stage's masks; None reads the studio's own.
    """
    import cv2

    from ..studio.inputs import read_mask

    masks = []
    for cam in cameras:
        if pattern is None:
            path = studio.input_path(camera=cam.id, frame=frame)
            mask = read_mask(studio, cam.id, frame)
        else:
            path = Path(pattern.format(frame=f"{frame:06d}", camera=cam.id))
            mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE) if path.is_file() else None
            if mask is None and path.is_file():
                raise ReebkinError(f"{path}: frame {frame} camera '{cam.id}' silhouette is not an image; "
                                   "re-run the silhouettes stage")
        if mask is not None and mask.shape != (cam.height, cam.width):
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


def _load(joints, structure, wanted):
    """One method's joints on the frames `wanted` (all of its frames when None)."""
    from .evaluate import load_structure

    frames, positions, parents, fixed, fixed_parents = load_structure(joints, structure)
    if wanted is not None:
        absent = np.setdiff1d(wanted, frames)
        if absent.size:
            raise ReebkinError(f"{joints}: lacks frame(s) {absent[:5].tolist()} of --frames; "
                               "choose frames every table has")
        sel = np.searchsorted(frames, wanted)
        frames, positions, parents = wanted, [positions[i] for i in sel], [parents[i] for i in sel]
        fixed = fixed[sel] if fixed is not None else None
    n = fixed.shape[1] if fixed is not None else 0
    return frames, positions, parents, fixed, fixed_parents, structure_branches(structure, n)


def run(args):
    """Compute the criteria of every method and write their tables.

    The silhouettes and the hull of a frame are read once and serve every method.
    """
    from ..hull.carve import load_hull

    n = len(args.methods)
    for name in ("joints", "structures", "frames_tables", "summaries"):
        if len(getattr(args, name)) != n:
            raise ReebkinError(f"--{name.replace('_', '-')} lists {len(getattr(args, name))} files for {n} "
                               "--methods; give one per method, same order")
    if args.joints_tables and len(args.joints_tables) != n:
        raise ReebkinError(f"--joints-tables lists {len(args.joints_tables)} files for {n} --methods; "
                           "give one per method or none")
    studio = studio_of(args)
    cameras, fps = load_views(studio)
    wanted = None if args.frames is None else np.asarray(args.frames, dtype=np.int64)
    first = _load(args.joints[0], args.structures[0], wanted)
    frames = first[0]
    loaded = [first] + [_load(j, s, frames) for j, s in zip(args.joints[1:], args.structures[1:])]

    worst = [[] for _ in range(n)]
    bones = [[] for _ in range(n)]
    missing_masks = dropped_views = 0
    for k, frame in enumerate(frames):
        frame = int(frame)
        masks = read_masks(args.silhouettes, cameras, frame, studio)
        missing_masks += sum(m is None for m in masks)
        if cameras and all(m is None for m in masks):
            raise ReebkinError(f"{args.silhouettes or studio.manifest}: frame {frame} has no silhouette of "
                               "any camera; give the pattern the hull stage used")
        h = load_hull(args.hulls.format(frame=f"{frame:06d}"))
        # A camera whose silhouette the hull stage found inconsistent and dropped from the frame
        # judges nothing there either: its mask is wrong (criteria of the data the result used).
        dropped_views += sum(c.id in h.dropped for c in cameras)
        masks = [None if c.id in h.dropped else m for c, m in zip(cameras, masks)]
        worlds = [joints_to_world(positions[k], studio) for _, positions, *_rest in loaded]
        # The tables need only cover the silhouette and the joints judged against it.
        silhouettes = SilhouetteDistance(cameras, masks, points=np.concatenate(worlds)) \
            if cameras else None
        hull = HullDistance(h.occupancy, h.origin, h.voxel_size)
        for m, (world, (_, _, parents, *_rest)) in enumerate(zip(worlds, loaded)):
            if silhouettes is None:
                # A studio without cameras (volumes or meshes): no silhouette to judge against.
                worst[m].append(np.full(len(world), np.nan))
            else:
                d = silhouettes.distance_m(world)
                w = np.where(np.isnan(d), -np.inf, d).max(axis=1, initial=-np.inf)
                worst[m].append(np.where(np.isfinite(world).all(axis=1), w, np.nan))
            bones[m].append(bone_inside_hull(world, parents[k], hull))
    if missing_masks:
        log.warning("%s: %d silhouettes absent (those cameras were not checked)", args.silhouettes, missing_masks)
    if dropped_views:
        log.info("%d silhouettes the hull stage dropped as inconsistent were not checked", dropped_views)

    for m, method in enumerate(args.methods):
        _, _, _, fixed, fixed_parents, branches = loaded[m]
        table, summary, joints = method_tables(method, frames, worst[m], bones[m], fixed, fixed_parents,
                                               branches, fps=fps, names=_names(args.structures[m], fixed))
        _write_tsv(args.frames_tables[m], table)
        _write_tsv(args.summaries[m], summary)
        if args.joints_tables:
            _write_tsv(args.joints_tables[m], joints)
        s = summary.iloc[0]
        log.info("%s: %d frames, %.1f %% of joints inside every silhouette, %.1f %% of bone samples inside the "
                 "hull, bone-length CV %.2f %%, jitter %.0f mm/s^2, %s left/right swaps", method, len(frames),
                 s["inside_silhouettes_pct"], s["bone_inside_hull_pct"], s["bone_length_cv_pct"],
                 s["jitter_rms_mm_s2"], s["lr_swaps"])


def _names(structure, fixed):
    if fixed is None:
        return []
    return [j["name"] for j in json.loads(Path(structure).read_text())["joints"]]


def method_tables(method, frames, worst, bones, fixed, fixed_parents, branches, *, fps, names):
    """The per-frame, summary and per-joint tables of one method.

    Parameters
    ----------
    method : str
    frames : (F,) int64
        The frames judged, taken as consecutive samples at `fps` (for the jitter).
    worst : list of F (J_f,) float64
        Each joint's distance from its worst camera's silhouette, metres (NaN: absent).
    bones : list of F (B_f,) float64
        Share of each bone's samples inside the hull (NaN: an end absent).
    fixed : (F, J, 3) float64 or None
        Millimetres in a joint order common to all frames (a fixed structure), else None:
        the bone lengths, jitter and swaps are then NaN.
    fixed_parents : (J,) int64 or None
    branches : sequence of str or None, length J
    fps : float
    names : sequence of str, length J (or empty when `fixed` is None)

    Returns
    -------
    frames_table, summary, joints_table : pandas.DataFrame
        Columns :data:`FRAME_COLUMNS`, :data:`SUMMARY_COLUMNS`, :data:`JOINT_COLUMNS`.
    """
    import pandas as pd

    from ..evaluate.criteria import link_length_cv

    tol = SILHOUETTE_TOLERANCE_M
    rows = []
    for frame, w, b in zip(frames, worst, bones):
        present, b = w[np.isfinite(w)], b[np.isfinite(b)]
        rows.append({"frame": int(frame), "method": method, "n_joints": int(len(w)),
                     "n_absent": int(len(w) - len(present)), "inside_silhouettes_pct": _pct(present <= tol),
                     "silhouette_distance_max_mm": 1000.0 * float(present.max()) if present.size else np.nan,
                     "bone_inside_hull_pct": 100.0 * float(b.mean()) if b.size else np.nan})
    table = pd.DataFrame(rows, columns=list(FRAME_COLUMNS))

    cv_pct = jitter = swaps_total = np.nan
    if fixed is not None and len(frames):
        cv = link_length_cv(fixed, fixed_parents)
        cv = cv[np.isfinite(cv)]
        cv_pct = 100.0 * float(cv.mean()) if cv.size else np.nan
        # The frames are the sequence's consecutive samples (reebkin.stages.samples): a gap in the
        # studio's numbering is one step of 1/fps.
        acc = acceleration_magnitude(fixed, np.arange(len(frames)), fps=fps)
        table["jitter_rms_mm_s2"] = [float(np.sqrt(np.mean(a[np.isfinite(a)] ** 2))) if np.isfinite(a).any()
                                     else np.nan for a in acc]
        finite = acc[np.isfinite(acc)]
        jitter = float(np.sqrt(np.mean(finite ** 2))) if finite.size else np.nan
        pairs, limbs = left_right_pairs(branches)
        if len(pairs):
            swaps = left_right_swaps(fixed, pairs, limbs)
            table["lr_swaps"] = swaps
            swaps_total = int(swaps.sum())

    every = np.concatenate(worst) if worst else np.zeros(0)
    present = every[np.isfinite(every)]
    bone_rows = table["bone_inside_hull_pct"].to_numpy(np.float64)
    summary = pd.DataFrame([{
        "method": method, "n_frames": int(len(frames)), "n_joints": int(table["n_joints"].max()) if len(table) else 0,
        "absent_joints_pct": 100.0 * (1.0 - present.size / every.size) if every.size else np.nan,
        "inside_silhouettes_pct": _pct(present <= tol),
        "frames_all_inside_pct": _pct([(w[np.isfinite(w)] <= tol).all() for w in worst]),
        "silhouette_distance_p95_mm": 1000.0 * float(np.percentile(present, 95)) if present.size else np.nan,
        "bone_inside_hull_pct": float(np.nanmean(bone_rows)) if np.isfinite(bone_rows).any() else np.nan,
        "bone_length_cv_pct": cv_pct, "jitter_rms_mm_s2": jitter, "lr_swaps": swaps_total,
    }], columns=list(SUMMARY_COLUMNS))

    joint_rows = []
    if fixed is not None and worst:
        stacked = np.stack(worst)
        for j, name in enumerate(names):
            w = stacked[:, j][np.isfinite(stacked[:, j])]
            joint_rows.append({"method": method, "joint": name, "branch": branches[j] or "",
                               "inside_silhouettes_pct": _pct(w <= tol),
                               "silhouette_distance_median_mm": 1000.0 * float(np.median(w)) if w.size else np.nan,
                               "silhouette_distance_max_mm": 1000.0 * float(w.max()) if w.size else np.nan})
    return table, summary, pd.DataFrame(joint_rows, columns=list(JOINT_COLUMNS))
