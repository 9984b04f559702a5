"""Integration of the piecewise kinematic structures into one (Sec 2.5).

Each fitting interval gives a piecewise structure. For every branch (head,
arms, legs) and the trunk the most detailed one is chosen, carried over all
frames by attaching its joints to the deformed model nodes of the other
intervals (matched by proximity where intervals meet; :mod:`reebkin.kin.carry`),
and the parts are joined into one structure by proximity, its trunk pruned or
made human (:mod:`reebkin.kin.humantrunk`). Method 'chains' instead builds
the compact structure of :mod:`reebkin.kin.chains` from the intervals' end
points, their labels made to agree first (:mod:`reebkin.kin.intervallabels`).
The options are :class:`reebkin.kin.integrate_params.IntegrateParams`; the
result is written as kinematic_structure.json, joints.parquet and skeleton.bvh
(:mod:`reebkin.kin.export`). The names of those modules stay importable from
here.
"""

import dataclasses
import logging

import numpy as np

from ..errors import ReebkinError
# Every name defined here before the split into the modules below stays importable from here.
from .articulation import impose_lengths
from .bodyparts import BRANCHES, FIVE, end_joint, rigid_groups
from .carry import DOUBT_TIE, carry_points, snap_to_graph
from .carry import assemble_frames as _assemble
from .chains import chain_structure
from .export import bvh_pose, export_bvh, fk_deviation, write_joints_table, write_structure_json
from .humantrunk import human_trunk
from .humantrunk import prune_trunk_leaves as _prune_trunk_leaves
from .integrate_params import METHODS as _METHODS
from .integrate_params import POSE_FITS as _POSE_FITS
from .integrate_params import TRUNKS as _TRUNKS
from .integrate_params import IntegrateParams, chain_options
from .intervallabels import TRAVEL_AGREEMENT_DEG, consistent_labels
from .intervallabels import end_tracks as _end_tracks
from .intervallabels import travel_facing as _travel_facing
from .rigid import minimal_rotation
from .shapefit import ShapeFitWeights, fit_volumes
from .tracks import smooth_tracks

__all__ = ["IntegrateParams", "KinematicStructure", "choose_branches", "carry_points", "human_trunk",
           "snap_to_graph",
           "integrate_structures", "consistent_labels", "minimal_rotation", "bvh_pose", "fk_deviation",
           "write_structure_json", "write_joints_table", "export_bvh"]

log = logging.getLogger(__name__)

# Below this length (m) a link has no usable direction.
_TINY = 1e-9


@dataclasses.dataclass(frozen=True, eq=False)
class KinematicStructure:
    """The integrated kinematic structure and its motion over all frames.

    Attributes
    ----------
    names, branches : tuple of str, length J
    parents : (J,) int64
        -1 for the root; ``parents[j] < j``.
    source : (J,) int64
        Index of the interval whose piecewise structure gave each joint.
    frames : (F,) int64
    positions : (F, J, 3) float64
        World metres.
    chosen : dict str -> int
        Interval chosen for each branch (``"trunk"`` included).
    notes : tuple of str
    """

    names: tuple
    parents: np.ndarray
    branches: tuple
    source: np.ndarray
    frames: np.ndarray
    positions: np.ndarray
    chosen: dict
    notes: tuple = ()

    def link_lengths(self):
        """(F, J) float64 per-frame length of each joint's link; NaN for the root."""
        out = np.full(self.positions.shape[:2], np.nan)
        for j, p in enumerate(self.parents):
            if p >= 0:
                out[:, j] = np.linalg.norm(self.positions[:, j] - self.positions[:, p], axis=1)
        return out


def _variation(structure, joints):
    lengths = structure.link_lengths()[:, joints]
    ok = [k for k, j in enumerate(joints) if structure.joint_parents[j] >= 0]
    if not ok:
        return 0.0
    mean = np.maximum(lengths[:, ok].mean(axis=0), _TINY)
    return float(np.mean(lengths[:, ok].std(axis=0) / mean))


def choose_branches(structures):
    """The most detailed interval for each branch.

    Parameters
    ----------
    structures : sequence of PiecewiseStructure

    Returns
    -------
    dict str -> int
        Branch -> index into `structures`, for every branch that some interval has.

    Notes
    -----
    "Most detailed" (Sec 2.5): most joints on the branch (end sites not
    counted; for the trunk the root counts), ties broken by the lowest mean
    coefficient of variation of the branch's link lengths, then by the
    earlier interval.
    """
    found = sorted({b for s in structures for b in s.joint_branches},
                   key=lambda b: (BRANCHES.index(b) if b in BRANCHES else len(BRANCHES), b))
    chosen = {}
    for branch in found:
        best = None
        for k, s in enumerate(structures):
            joints = [j for j, b in enumerate(s.joint_branches) if b == branch]
            if not joints:
                continue
            detail = sum(s.joint_kinds[j] != "end" for j in joints)
            key = (-detail, _variation(s, joints), k)
            if best is None or key < best:
                best = key
        chosen[branch] = best[2]
    return chosen


def integrate_structures(structures, fits, frames, *, params=None, graphs=None, volumes=None,
                         workers=1):
    """One kinematic structure over all frames from the piecewise ones.

    Parameters
    ----------
    structures : sequence of PiecewiseStructure
        One per fitting interval, in time order.
    fits : sequence of (frames (T_k,) int64, positions (T_k, n_k, 3) float64, edges (e_k, 2) int64)
        The deformed model of each interval (the cluster stage's input).
    frames : (F,) int64
        All frames of the output.
    params : IntegrateParams, optional
    graphs : sequence of (nodes (m_f, 3), edges (e_f, 2)[, areas (m_f,)]) arrays, optional
        Each frame's own Reeb graph at the fitted level, for ``params.snap``
        and method 'chains' (the area shares for ``chain_wrist='area'``).
    volumes : sequence of (occupancy (nx, ny, nz) bool, origin (3,), voxel_size), optional
        Each frame's visual hull, for method 'chains' with
        ``chain_pose_fit='volume'`` (a lazy sequence is fine).
    workers : int
        Processes for the per-frame fits, onto the branches (``chain_refine``)
        and into the volume (the result does not depend on it).

    Returns
    -------
    KinematicStructure

    Notes
    -----
    Sec 2.5, "Integration of Piecewise Kinematic Structure": per branch the
    most detailed piecewise structure (:func:`choose_branches`), carried over
    all frames (:func:`carry_points`), joined to the trunk at the trunk joint
    nearest (mean distance over all frames) to the joint it hung from in its
    own interval. With ``constant_lengths`` every link gets its mean length.

    References
    ----------
    Sec 2.5 of the paper, Fig 3.
    """
    params = params or IntegrateParams()
    if params.method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, not {params.method!r}")
    if params.trunk not in _TRUNKS:
        raise ValueError(f"trunk must be one of {_TRUNKS}, not {params.trunk!r}")
    if not structures:
        raise ReebkinError("no piecewise structures to integrate; pass the cluster stage's "
                           "kin.json files with --kin")
    if len(structures) != len(fits):
        raise ReebkinError(f"{len(structures)} kin file(s) but {len(fits)} fit file(s); pass one "
                           "fit per interval, in the same order")
    order = sorted(range(len(fits)), key=lambda k: (int(np.min(fits[k][0])), k))
    if order != list(range(len(fits))):
        raise ReebkinError("intervals are not in time order; pass --kin and --fits sorted by "
                           "interval")
    for k, (s, fit) in enumerate(zip(structures, fits)):
        if not np.array_equal(s.frames, np.asarray(fit[0])):
            raise ReebkinError(f"interval {k}: kin frames differ from the fit's; re-run cluster "
                               "on this fit")
    frames = np.asarray(frames, dtype=np.int64).ravel()
    if params.method == "chains":
        return _chains(structures, fits, frames, params, graphs, volumes, workers)
    notes = []
    chosen = choose_branches(structures)
    if "trunk" not in chosen:
        raise ReebkinError("no interval has a trunk; re-run the cluster stage")
    names, parents, branches, source, tracks = [], [], [], [], []
    trunk_k = chosen["trunk"]
    ts = structures[trunk_k]
    trunk_j = [j for j, b in enumerate(ts.joint_branches) if b == "trunk"]
    carried = carry_points(ts.joint_positions[:, trunk_j], trunk_k, fits,
                           node_labels=ts.node_segment, point_labels=_point_segments(ts, trunk_j))
    trunk_tracks = _assemble(carried, fits, trunk_k, frames, notes, "trunk")
    local = {j: i for i, j in enumerate(trunk_j)}
    for i, j in enumerate(trunk_j):
        p = ts.joint_parents[j]
        names.append(ts.joint_names[j])
        # A trunk piece reached through a limb has no trunk parent: hang it from the root.
        parents.append(local.get(p, 0) if p >= 0 else -1)
        branches.append("trunk")
        source.append(trunk_k)
        tracks.append(trunk_tracks[:, i])
    n_trunk = len(names)
    for branch, k in chosen.items():
        if branch == "trunk":
            continue
        s = structures[k]
        joints = [j for j, b in enumerate(s.joint_branches) if b == branch]
        hangs = sorted({int(s.joint_parents[j]) for j in joints} - set(joints))
        masks = [np.array([b == branch for b in st.node_branch]) for st in structures]
        carried = carry_points(s.joint_positions[:, joints + hangs], k, fits,
                               node_labels=s.node_segment,
                               point_labels=_point_segments(s, joints + hangs), node_masks=masks)
        all_tracks = _assemble(carried, fits, k, frames, notes, branch)
        trunk_now = np.stack(tracks[:n_trunk], axis=1)
        attach = {}
        for h, hang in enumerate(hangs):
            gap = np.linalg.norm(trunk_now - all_tracks[:, len(joints) + h, None], axis=2).mean(0)
            attach[hang] = int(np.argmin(gap))
            if gap.min() > 0.05:
                notes.append(f"{branch}: attached {1000 * gap.min():.0f} mm from trunk joint "
                             f"{names[attach[hang]]}")
        base = len(names)
        local = {j: base + i for i, j in enumerate(joints)}
        for i, j in enumerate(joints):
            p = int(s.joint_parents[j])
            names.append(s.joint_names[j])
            parents.append(local[p] if p in local else attach[p])
            branches.append(branch)
            source.append(k)
            tracks.append(all_tracks[:, i])
    positions = np.stack(tracks, axis=1)
    parents = np.array(parents, dtype=np.int64)
    names, parents, branches, source, positions = _prune_trunk_leaves(
        names, parents, branches, source, positions, notes)
    if params.trunk == "human":
        names, parents, branches, source, positions = human_trunk(
            names, parents, branches, source, positions, notes)
    if params.snap:
        if graphs is None or len(graphs) != len(frames):
            raise ReebkinError("integrate.snap needs each frame's Reeb graph: pass --graphs with "
                               "the reeb stage's pattern")
        positions = np.stack([snap_to_graph(positions[f], *graphs[f][:2]) for f in range(len(frames))])
    if params.constant_lengths:
        positions = _rigidify(positions, parents)
    if len(set(names)) != len(names):
        raise ReebkinError(f"joint names clash across intervals: {names}; re-run cluster")
    for note in notes:
        log.info("integrate: %s", note)
    return KinematicStructure(names=tuple(names), parents=parents, branches=tuple(branches),
                              source=np.array(source, dtype=np.int64), frames=frames.copy(),
                              positions=positions, chosen=dict(chosen), notes=tuple(notes))


def _chains(structures, fits, frames, params, graphs, volumes, workers):
    """Method 'chains': the compact constant-length structure of :mod:`reebkin.kin.chains`."""
    if params.chain_pose_fit not in _POSE_FITS:
        raise ValueError(f"chain_pose_fit must be one of {_POSE_FITS}, not "
                         f"{params.chain_pose_fit!r}")
    if graphs is None or len(graphs) != len(frames):
        raise ReebkinError("integrate.method 'chains' needs each frame's Reeb graph: pass --graphs "
                           "with the reeb stage's pattern")
    if params.chain_pose_fit == "volume" and (volumes is None or len(volumes) != len(frames)):
        raise ReebkinError("integrate.chain_pose_fit 'volume' needs each frame's visual hull: "
                           "pass --hulls with the hull stage's pattern, or set it to 'none'")
    missing = [b for b in FIVE if not any(end_joint(b) in s.joint_names for s in structures)]
    if missing:
        raise ReebkinError(f"integrate.method 'chains': no interval labels branch(es) {missing}; "
                           "check the cluster stage's notes (five end-points needed)")
    tracks = _end_tracks(structures)
    perms = consistent_labels([s.frames for s in structures], tracks)
    tracks = [t[:, p] for t, p in zip(tracks, perms)]
    # Each frame takes its end-points and deformed model from the interval whose centre is nearest.
    centre = np.array([0.5 * (s.frames[0] + s.frames[-1]) for s in structures])
    targets = np.full((len(frames), 5, 3), np.nan)
    model = []
    for i, f in enumerate(frames):
        covering = [k for k, s in enumerate(structures) if f in s.frames] or \
            list(range(len(structures)))
        ranked = sorted(covering, key=lambda k: (abs(centre[k] - f), k))
        for b_i in range(5):
            for k in ranked:
                s = structures[k]
                t = int(np.argmin(np.abs(s.frames - f)))
                if np.all(np.isfinite(tracks[k][t, b_i])):
                    targets[i, b_i] = tracks[k][t, b_i]
                    break
        k = ranked[0]
        t = int(np.argmin(np.abs(np.asarray(fits[k][0]) - f)))
        model.append((np.asarray(fits[k][1])[t], np.asarray(fits[k][2])))
    facing = _travel_facing(structures, perms, frames)
    cs = chain_structure(graphs, targets, facing, fallback=model, workers=workers,
                         **chain_options(params))
    positions = cs.positions
    notes = cs.notes
    if params.chain_pose_fit == "volume":
        positions = _volume_fit(cs, volumes,
                                pose_window=params.chain_smooth if params.chain_pose_smooth else 0,
                                coverage=params.chain_pose_coverage,
                                starts=params.chain_pose_starts, workers=workers)
        notes = notes + ("joints fitted into each frame's visual hull (chain_pose_fit 'volume')",)
    source = np.full(len(cs.names), -1, dtype=np.int64)
    if any(not np.array_equal(p, np.arange(5)) for p in perms):
        notes = (f"end labels of the intervals made consistent by proximity: "
                 f"{[p.tolist() for p in perms]}",) + notes
    return KinematicStructure(names=cs.names, parents=cs.parents, branches=cs.branches,
                              source=source, frames=frames.copy(), positions=positions,
                              chosen={}, notes=notes)


def _volume_fit(cs, volumes, *, pose_window, coverage, starts, workers):
    """The chains joints fitted into each frame's hull (:func:`reebkin.kin.shapefit.fit_volumes`).

    The pelvis (first spine joint, hips) and the thorax (last spine joint,
    neck, shoulders) keep their shapes, as in the chains refinement; the
    links' thicknesses are learnt from the frames whose own graph shows
    their branch; `coverage` is the coverage term's weight and `starts`
    where each frame's fit starts (:func:`reebkin.kin.shapefit.fit_volumes`). With a
    `pose_window` the fitted joints are then smoothed in time
    (``chain_pose_smooth``).
    """
    index = {n: j for j, n in enumerate(cs.names)}
    shown = {} if cs.own_ends is None else \
        {b: np.all(np.isfinite(cs.own_ends[:, i]), axis=1) for i, b in enumerate(FIVE)}
    observed = np.stack([shown.get(b, cs.valid) for b in cs.branches], axis=1)
    trunk = [n for n, b in zip(cs.names, cs.branches) if b == "trunk"]
    spine = trunk[1:-1] or trunk[:1]
    groups = [[index[n] for n in g if n in index] for g in rigid_groups(spine)]
    fitted, _ = fit_volumes(cs.positions, cs.parents, cs.lengths, volumes, observed=observed,
                            rigid_groups=groups, weights=ShapeFitWeights(coverage=coverage),
                            starts=starts, workers=workers)
    if pose_window:
        fitted = impose_lengths(smooth_tracks(fitted, window=pose_window), cs.parents,
                                cs.lengths)
    return fitted


def _point_segments(structure, joints):
    """The two segments each joint is fixed in: the one it leads into and its parent's."""
    own = structure.joint_segment[joints]
    parents = structure.joint_parents[joints]
    other = np.where(parents >= 0, structure.joint_segment[np.maximum(parents, 0)], own)
    return np.stack([own, other], axis=1)


def _rigidify(positions, parents):
    """Keep each link's direction, give it its mean length (root first)."""
    out = positions.copy()
    for j in range(1, positions.shape[1]):
        p = parents[j]
        d = positions[:, j] - positions[:, p]
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        unit = np.where(norm > _TINY, d / np.maximum(norm, _TINY), 0.0)
        out[:, j] = out[:, p] + norm.mean() * unit
    return out
