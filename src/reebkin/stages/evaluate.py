"""``reebkin evaluate``: Edist, Vdist and companions of one method against motion capture.

Reads the ground truth of a dataset (``groundtruth/joints.parquet``,
``skeleton.json``, ``subject.json``) and one acquired structure (a joints
table and its structure JSON), and writes a per-frame table and a summary
table (mean, median, upper percentile of each criterion), and optionally the
ground-truth joint set used.

The acquired joints table has columns ``frame, joint, x_mm, y_mm, z_mm``; an
optional ``parent`` column (joint name, ``""`` or null for a root) gives
per-frame parent links (the kimimaro peer, whose joints differ per frame);
otherwise the links come from the structure JSON's ``joints`` list.
"""

import dataclasses
import json
import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..evaluate.criteria import EvaluateParams, frame_criteria, link_length_cv, summarize, topology
from ..params import from_mapping

__all__ = ["add_arguments", "run", "has_groundtruth", "GroundTruth", "load_groundtruth", "load_structure",
           "select_frames", "evaluate_method", "FRAME_COLUMNS"]

log = logging.getLogger(__name__)

_XYZ = ["x_mm", "y_mm", "z_mm"]

#: Columns of the per-frame table, in order.
FRAME_COLUMNS = ("frame", "method", "edist_mm", "edist_pct_height", "vdist_mm2", "reverse_mm", "matched_mm",
                 "unmatched_groundtruth", "unmatched_acquired", "nan_groundtruth", "nan_acquired",
                 "n_joints", "n_end", "n_branch", "human_topology")


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--groundtruth", required=True, type=Path,
                        help="ground-truth directory (joints.parquet, skeleton.json, subject.json)")
    parser.add_argument("--joints", required=True, type=Path, help="acquired joints .parquet")
    parser.add_argument("--structure", required=True, type=Path, help="acquired structure .json")
    parser.add_argument("--method", required=True, help="method name written in the tables")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="evaluate only these frames (default: all frames of both tables)")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of EvaluateParams")
    parser.add_argument("--frames-table", required=True, type=Path, help="per-frame criteria .tsv")
    parser.add_argument("--summary", required=True, type=Path, help="summary .tsv")
    parser.add_argument("--joint-set", type=Path, default=None,
                        help="optional .tsv of the ground-truth joints used (for the report)")


def has_groundtruth(dataset_dir):
    """Whether a dataset directory has the ground truth the evaluation needs.

    Examples
    --------
    >>> has_groundtruth("/nonexistent")
    False
    """
    gt = Path(dataset_dir) / "groundtruth"
    return all((gt / name).is_file() for name in ("joints.parquet", "skeleton.json", "subject.json"))


def _read_json(path):
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ReebkinError(f"{path}: file not found; run the stage that writes it")
    except json.JSONDecodeError as exc:
        raise ReebkinError(f"{path}: not JSON ({exc.msg} at line {exc.lineno}); re-run the stage that writes it")


def _read_parquet(path, columns):
    import pandas as pd

    try:
        table = pd.read_parquet(path)
    except FileNotFoundError:
        raise ReebkinError(f"{path}: file not found; run the stage that writes it")
    except Exception as exc:  # pyarrow raises several types for a bad file
        raise ReebkinError(f"{path}: not a parquet table ({type(exc).__name__}); re-run the stage that writes it")
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ReebkinError(f"{path}: missing column(s) {missing}; expected {list(columns)}")
    return table


def _joint_set(skeleton_json, path):
    from ..mocap.groundtruth import anatomical_joints
    from ..mocap.skeleton import Skeleton

    try:
        names = tuple(skeleton_json["names"])
        parents = np.asarray(skeleton_json["parents"], dtype=np.int64)
        offsets = np.asarray(skeleton_json["offsets_m"], dtype=np.float64).reshape(len(names), 3)
    except (KeyError, TypeError, ValueError) as exc:
        raise ReebkinError(f"{path}: needs 'names', 'parents', 'offsets_m' of one length ({exc}); "
                           "re-run the synth stage")
    skeleton = Skeleton(names, parents, offsets)
    keep, kept_parents, kept_names = anatomical_joints(skeleton)
    return skeleton, keep, kept_parents, kept_names


@dataclasses.dataclass(frozen=True, eq=False)
class GroundTruth:
    """Ground truth of a dataset for the evaluation.

    Attributes
    ----------
    frames : (F,) int64
    positions : (F, K, 3) float64
        The anatomical joint set, millimetres.
    parents : (K,) int64
    names : tuple of str
        Names of the joint set (a kept head top may be renamed).
    height_mm : float
    joint_set : pandas.DataFrame
        ``joint, parent, source, merged``: the source joint and the joints
        folded into it.
    skeleton_positions : (F, J, 3) float64
        Every joint of the capture skeleton (for the reverse distance's bones).
    skeleton_parents : (J,) int64
    """

    frames: np.ndarray
    positions: np.ndarray
    parents: np.ndarray
    names: tuple
    height_mm: float
    joint_set: object
    skeleton_positions: np.ndarray
    skeleton_parents: np.ndarray


def load_groundtruth(directory):
    """Ground-truth joints of a dataset, restricted to the anatomical joint set.

    Parameters
    ----------
    directory : Path
        The ``groundtruth`` directory.

    Returns
    -------
    GroundTruth
    """
    import pandas as pd

    directory = Path(directory)
    skel_path, subject_path = directory / "skeleton.json", directory / "subject.json"
    skeleton, keep, parents, names = _joint_set(_read_json(skel_path), skel_path)
    subject = _read_json(subject_path)
    height_mm = subject.get("height_mm") if isinstance(subject, dict) else None
    if not isinstance(height_mm, (int, float)) or not height_mm > 0:
        raise ReebkinError(f"{subject_path}: needs a positive 'height_mm'; re-run the synth stage")
    table_path = directory / "joints.parquet"
    table = _read_parquet(table_path, ["frame", "joint", *_XYZ])
    source = [skeleton.names[j] for j in keep]
    table = table[table["joint"].isin(skeleton.names)]
    frames = np.sort(table["frame"].unique()).astype(np.int64)
    if table.duplicated(["frame", "joint"]).any():
        raise ReebkinError(f"{table_path}: a joint appears twice in one frame; re-run the synth stage")
    wide = table.set_index(["frame", "joint"])[_XYZ].unstack("joint").sort_index()
    missing = [n for n in source if ("x_mm", n) not in wide.columns]
    if missing:
        raise ReebkinError(f"{table_path}: joint(s) {missing} of skeleton.json are absent; re-run the synth stage")
    positions = np.stack([wide[c][source].to_numpy(np.float64) for c in _XYZ], axis=-1)
    everything = [n for n in skeleton.names if ("x_mm", n) in wide.columns]
    skeleton_positions = np.stack([wide[c][everything].to_numpy(np.float64) for c in _XYZ], axis=-1)
    where = {n: i for i, n in enumerate(everything)}
    skeleton_parents = np.array([-1 if p < 0 or skeleton.names[p] not in where else where[skeleton.names[p]]
                                 for p in (skeleton.parents[skeleton.names.index(n)] for n in everything)],
                                dtype=np.int64)
    merged = {n: [] for n in source}
    kept = set(int(j) for j in keep)
    for j in range(len(skeleton.names)):
        if j in kept:
            continue
        a = int(skeleton.parents[j])
        while a >= 0 and a not in kept:
            a = int(skeleton.parents[a])
        if a >= 0:
            merged[skeleton.names[a]].append(skeleton.names[j])
    joint_set = pd.DataFrame({
        "joint": list(names),
        "parent": ["" if p < 0 else names[p] for p in parents],
        "source": source,
        "merged": [",".join(merged[n]) for n in source],
    })
    return GroundTruth(frames=frames, positions=positions, parents=parents, names=tuple(names),
                       height_mm=float(height_mm), joint_set=joint_set, skeleton_positions=skeleton_positions,
                       skeleton_parents=skeleton_parents)


def select_frames(gt, frames):
    """The ground truth restricted to `frames` (all present)."""
    sel = np.searchsorted(gt.frames, np.asarray(frames, dtype=np.int64))
    return dataclasses.replace(gt, frames=gt.frames[sel], positions=gt.positions[sel],
                               skeleton_positions=gt.skeleton_positions[sel])


def load_structure(joints_path, structure_path):
    """An acquired structure: per-frame joints and parent links.

    The frames are those of the table and those listed under ``"frames"`` in
    the structure JSON (a listed frame without rows has no joints).

    Returns
    -------
    frames : (F,) int64
    positions : list of (N_f, 3) float64
        Millimetres, per frame.
    parents : list of (N_f,) int64
    fixed : (F, N, 3) float64 or None
        Positions in a common joint order when the structure is the same in
        every frame (for the link-length stability), else None.
    fixed_parents : (N,) int64 or None
    """
    table = _read_parquet(joints_path, ["frame", "joint", *_XYZ])
    structure = _read_json(structure_path)
    listed = structure.get("frames", []) if isinstance(structure, dict) else []
    # A frame listed in the structure but without rows has no joints (an empty hull).
    frames = np.union1d(table["frame"].unique(), np.asarray(listed, dtype=np.int64)).astype(np.int64)
    # Each frame's rows in table order, from plain arrays: per-frame pandas groups cost a
    # tenth of a second per table, and every evaluation, quality and figure job reads some.
    rows_of = _frame_rows(table["frame"].to_numpy(np.int64))
    joint = table["joint"].to_numpy(object)
    xyz = table[_XYZ].to_numpy(np.float64)
    none = np.zeros(0, dtype=np.int64)
    positions, parents = [], []
    if "parent" in table.columns:
        parent = table["parent"].to_numpy(object)
        for f in frames:
            rows = rows_of.get(int(f), none)
            index = {n: i for i, n in enumerate(joint[rows])}
            par = np.array([index.get(p, -1) if isinstance(p, str) and p else -1 for p in parent[rows]],
                           dtype=np.int64)
            positions.append(xyz[rows])
            parents.append(par)
        return frames, positions, parents, None, None
    try:
        joints = structure["joints"]
        names = [j["name"] for j in joints]
        index = {n: i for i, n in enumerate(names)}
        fixed_parents = np.array([-1 if j.get("parent") is None else index[j["parent"]] for j in joints],
                                 dtype=np.int64)
    except (KeyError, TypeError) as exc:
        raise ReebkinError(f"{structure_path}: 'joints' must list {{'name', 'parent'}} with parents among the "
                           f"names ({exc}); re-run the stage that writes it")
    fixed = np.full((len(frames), len(names), 3), np.nan)
    for k, f in enumerate(frames):
        rows = rows_of.get(int(f), none)
        unknown = sorted(set(joint[rows]) - set(index))
        if unknown:
            raise ReebkinError(f"{joints_path}: frame {int(f)} has joint(s) {unknown[:3]} not in "
                               f"{structure_path}; write both from one run")
        fixed[k, np.array([index[n] for n in joint[rows]], dtype=np.int64)] = xyz[rows]
    positions = [fixed[k] for k in range(len(frames))]
    return frames, positions, [fixed_parents] * len(frames), fixed, fixed_parents


def _frame_rows(frame):
    """Row indices (ascending) of each frame number in a table's frame column."""
    order = np.argsort(frame, kind="stable")
    keys, starts = np.unique(frame[order], return_index=True)
    return {int(f): rows for f, rows in zip(keys, np.split(order, starts[1:]))}


def evaluate_method(gt, positions, parents, *, method, fixed=None, fixed_parents=None, percentile=95.0):
    """Per-frame and summary tables of one method.

    Parameters
    ----------
    gt : GroundTruth
        Restricted to the evaluated frames.
    positions, parents : list of (N_f, 3) float64 and (N_f,) int64
        The acquired joints per frame (millimetres), one per ``gt.frames``.
    method : str
    fixed, fixed_parents : optional
        Positions (F, N, 3) in a common joint order and their parents, for
        the link-length stability.
    percentile : float

    Returns
    -------
    frames_table, summary : pandas.DataFrame
    """
    import pandas as pd

    rows = []
    for k, f in enumerate(gt.frames):
        c = frame_criteria(gt.positions[k], gt.parents, positions[k], skeleton=gt.skeleton_positions[k],
                           skeleton_parents=gt.skeleton_parents)
        t = topology(parents[k])
        rows.append((int(f), method, c.edist, 100.0 * c.edist / gt.height_mm, c.vdist, c.reverse, c.matched,
                     c.unmatched_groundtruth, c.unmatched_acquired, c.nan_groundtruth, c.nan_acquired,
                     t.n_joints, t.n_end, t.n_branch, t.is_human))
    table = pd.DataFrame(rows, columns=list(FRAME_COLUMNS))
    label = f"p{percentile:g}"
    summary = []
    for col in FRAME_COLUMNS[2:]:
        summary.append((method, col, *summarize(table[col].to_numpy(np.float64), percentile=percentile)))
    gt_top = topology(gt.parents)
    for name, value in (("groundtruth_n_joints", gt_top.n_joints), ("groundtruth_n_end", gt_top.n_end),
                        ("groundtruth_n_branch", gt_top.n_branch), ("n_frames", len(gt.frames))):
        summary.append((method, name, value, value, value))
    cv = link_length_cv(fixed, fixed_parents) if fixed is not None else np.zeros(0)
    finite = cv[np.isfinite(cv)]
    cv_mean = float(finite.mean()) if finite.size else float("nan")
    cv_max = float(finite.max()) if finite.size else float("nan")
    summary.append((method, "link_cv", *summarize(cv, percentile=percentile)))
    summary.append((method, "link_cv_mean", cv_mean, cv_mean, cv_mean))
    summary.append((method, "link_cv_max", cv_max, cv_max, cv_max))
    return table, pd.DataFrame(summary, columns=["method", "criterion", "mean", "median", label])


def _write_tsv(path, table):
    with atomic_path(path) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.6g")


def run(args):
    """Evaluate one method and write its tables."""
    params = from_mapping(EvaluateParams, args.params, where="config key 'evaluate'")
    gt = load_groundtruth(args.groundtruth)
    frames, positions, parents, fixed, fixed_parents = load_structure(args.joints, args.structure)
    gt_frames = gt.frames
    if args.frames is not None:
        wanted = np.asarray(args.frames, dtype=np.int64)
        for label, have, path in (("ground truth", gt_frames, args.groundtruth / "joints.parquet"),
                                  ("results", frames, args.joints)):
            absent = np.setdiff1d(wanted, have)
            if absent.size:
                raise ReebkinError(f"{path}: {label} lacks frame(s) {absent[:5].tolist()} of --frames; "
                                   "evaluate frames both tables have")
        sel = np.searchsorted(frames, wanted)
        frames, positions, parents = wanted, [positions[i] for i in sel], [parents[i] for i in sel]
        fixed = fixed[sel] if fixed is not None else None
        gt_frames = wanted
    if len(gt_frames) != len(frames) or np.any(gt_frames != frames):
        raise ReebkinError(f"{args.joints}: {len(frames)} result frames but {len(gt_frames)} ground-truth frames "
                           f"in {args.groundtruth / 'joints.parquet'} (or different frame numbers); "
                           "run the pipeline over the dataset's frames")
    gt = select_frames(gt, frames)
    table, summary = evaluate_method(gt, positions, parents, method=args.method, fixed=fixed,
                                     fixed_parents=fixed_parents, percentile=params.percentile)
    n_nan = int(table["nan_acquired"].sum())
    if n_nan:
        log.warning("%s: %d acquired joint positions over %d frames are not finite (dropped)",
                    args.joints, n_nan, int((table["nan_acquired"] > 0).sum()))
    _write_tsv(args.frames_table, table)
    _write_tsv(args.summary, summary)
    if args.joint_set is not None:
        _write_tsv(args.joint_set, gt.joint_set)
    log.info("%s: %d frames, Edist %.1f mm (%.2f %% of height), Vdist %.0f mm^2, matched %.1f mm",
             args.method, len(frames), table["edist_mm"].mean(), table["edist_pct_height"].mean(),
             table["vdist_mm2"].mean(), table["matched_mm"].mean())
