"""Integration of the piecewise kinematic structures into one (Sec 2.5), and its export.

Each fitting interval gives a piecewise structure. For every branch (head,
arms, legs) and the trunk the most detailed one is chosen, carried over all
frames by attaching its joints to the deformed model nodes of the other
intervals (matched by proximity where intervals meet), and the parts are
joined into one structure by proximity. The result is written as
kinematic_structure.json, joints.parquet and skeleton.bvh.
"""

import dataclasses
import logging

import numpy as np

from ..atomic import atomic_path, write_json
from ..errors import ReebkinError
from ..params import param
from .cluster import BRANCHES

__all__ = ["IntegrateParams", "KinematicStructure", "choose_branches", "carry_points", "human_trunk",
           "snap_to_graph",
           "integrate_structures", "consistent_labels", "minimal_rotation", "bvh_pose", "fk_deviation",
           "write_structure_json", "write_joints_table", "export_bvh"]

log = logging.getLogger(__name__)

# Below this length (m) a link or edge has no usable direction.
_TINY = 1e-9
# Offset of the cosmetic BVH end site after a leaf joint, as a share of its link.
END_SITE_SHARE = 0.1
# BVH round-trip tolerance the export promises (m).
BVH_TOLERANCE = 1e-3
# Segments whose doubt about a carried point differs by less than this (m) are averaged.
DOUBT_TIE = 1e-3
_TRUNKS = ("piecewise", "human")
_METHODS = ("paper", "chains")
_FIVE = ("head", "left_arm", "right_arm", "left_leg", "right_leg")
# Intervals whose travel directions agree within this angle (deg) walk straight: their travel
# gives the facing of method 'chains'; otherwise the body's own left-right spread does.
TRAVEL_AGREEMENT_DEG = 30.0
#: Branches whose first joints define the pelvis and the thorax of the 'human' trunk.
_PELVIS = ("left_leg", "right_leg")
_THORAX = ("left_arm", "right_arm")
_POSE_FITS = ("none", "volume")
_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


@dataclasses.dataclass(frozen=True)
class IntegrateParams:
    """Integration of the piecewise kinematic structures over all frames (Sec 2.5)."""

    constant_lengths: bool = param(True, "Place every joint at its link's mean length from its "
                                   "parent (directions kept), so the structure is rigid and "
                                   "skeleton.bvh reproduces joints.parquet; false keeps the "
                                   "carried positions (the BVH then deviates by the length "
                                   "changes).")
    trunk: str = param("piecewise", "Trunk joints: 'piecewise' keeps those of the most detailed "
                       "interval, every branch hung from its nearest one (paper); 'human' "
                       "replaces them by a pelvis at the mean of the legs' first joints, a "
                       "thorax at the mean of the arms' first joints and a spine joint halfway, "
                       "legs hung from the pelvis, arms and head from the thorax (branch points "
                       "(4,3) of Sec 2.3 (ii)).", choices=_TRUNKS)
    snap: bool = param(False, "Move every joint, frame by frame, to the nearest point of that "
                       "frame's own Reeb graph (its edges at the fitted level), keeping the "
                       "links inside the body; needs the graphs (reebkin integrate --graphs). "
                       "Applied before constant_lengths.")
    method: str = param("chains", "'paper': the most detailed piecewise structure per branch, "
                        "carried over all frames (Sec 2.5); 'chains': a compact structure "
                        "(pelvis, chest (and spine joints), neck, (head,) head end, "
                        "shoulder/elbow/wrist/hand end, "
                        "hip/knee/ankle/foot end) with constant link lengths, fitted to each "
                        "frame's own Reeb graph at chain_level (needs --graphs); trunk, snap and "
                        "constant_lengths are then unused.", choices=_METHODS)
    chain_level: int = param(5, "Reeb graph level whose nodes give each frame's branch "
                             "polylines (method 'chains'); the finest level stored is used when "
                             "it is deeper.", minimum=0)
    chain_smooth: int = param(7, "Savitzky-Golay window (frames, odd) over the trunk frames, "
                              "chain corners and end-points before the constant-length fit "
                              "(method 'chains'); 0 or 1: none.", minimum=0)
    chain_placement: str = param("compass", "Per-frame joints of a chain (method 'chains'): "
                                 "'compass' steps the fixed link lengths along the frame's "
                                 "branch polyline; 'ik' a two-link inverse kinematics towards "
                                 "the polyline's corners.", choices=("compass", "ik"))
    chain_trunk: str = param("rigid", "Trunk of method 'chains': 'rigid' one trunk frame per "
                             "frame (pelvis node to neck node) holds hips, shoulders, chest and "
                             "neck; 'split' a pelvis frame "
                             "(lower half of the trunk path) holds the hips and a thorax frame "
                             "(its upper half, square to the pelvis's left) the shoulders and "
                             "neck, joined at the chest (a body bending forward); 'thorax' the "
                             "rigid frame for the hips, the thorax frame above.",
                             choices=("rigid", "split", "thorax"))
    chain_wrist: str = param("area", "Hand link of method 'chains': 'none' the arm ends at the "
                             "hand's end node; 'area' a wrist where the level-set areas narrow "
                             "before the hand widens (median over the frames); 'fraction' a "
                             "wrist at an anthropometric share of the arm before its end.",
                             choices=("none", "area", "fraction"))
    chain_refine: bool = param(True, "Method 'chains': move each frame's joints together onto "
                               "its branch polylines by least squares (links keep their lengths, "
                               "pelvis and thorax their shapes), so a trunk bending or twisting "
                               "carries the hips and shoulders with it.")
    chain_symmetric: bool = param(True, "Method 'chains': a body symmetric left to right (hips "
                                  "and shoulders mirrored in the trunk frame, left and right "
                                  "limbs sharing their link lengths).")
    chain_arm_split: bool = param(True, "Method 'chains': an arm whose upper arm / forearm ratio "
                                  "is outside the human range 0.8-1.6 (its bend seldom seen) is "
                                  "split at the anthropometric ratio 1.27 (Winter 2009).")
    chain_missing_arm: str = param("surface", "Method 'chains': an arm a frame's own Reeb graph does "
                                   "not show (touching the torso) is read off the deformed model "
                                   "('model') or interpolated in time from the frames that show "
                                   "it ('interpolate'); 'surface' (needs chain_refine): "
                                   "interpolated, then, where it hangs in the nearest frames "
                                   "that show it, fitted to its centre line traced down the "
                                   "side of the frame's surface mesh.",
                                   choices=("model", "interpolate", "surface"))
    chain_spine_joints: int = param(3, "Method 'chains': trunk joints between the pelvis and the "
                                    "neck: 1 the chest (the trunk path's middle); 2 also a "
                                    "spine joint a quarter up the path; 3 also an upper chest "
                                    "three quarters up (the "
                                    "shoulders hang from the last; with chain_refine the spine "
                                    "bends between the pelvis and the thorax).", minimum=1,
                                    maximum=3)
    chain_head: str = param("narrowing", "Method 'chains': 'none' the head is one link from the neck "
                            "to the head end; 'narrowing' a head joint splits it where the "
                            "level-set areas of the head branch narrow (the neck).",
                            choices=("none", "narrowing"))
    chain_end_weight: float = param(1.0, "Method 'chains' with chain_refine: weight of a branch's "
                                    "end node in the per-frame fit, against one of its branch "
                                    "points (the square root of its residual's weight; "
                                    "reebkin.kin.refine.RefineWeights.ends): 1 weighs it as one "
                                    "branch point, more pulls the limb's end joint to it.",
                                    minimum=0.0)
    chain_pose_fit: str = param("none", "Method 'chains': 'none' keeps each frame's joints as "
                                "read off its Reeb graph; 'volume' then fits them, frame by "
                                "frame, to the frame's own shape (bones inside its visual hull by "
                                "a share of their learnt thickness and inside every camera's "
                                "silhouette, held to the Reeb-graph joints and the previous "
                                "frame where the data agree; reebkin.kin.shapefit), so that a "
                                "limb the graph lost is still placed in the body; needs the "
                                "hulls (reebkin integrate --hulls) and reads the silhouettes "
                                "the hull was carved from (--silhouettes).", choices=_POSE_FITS)
    bvh_order: str = param("ZXY", "Euler order of the BVH rotation channels.", choices=_ORDERS)
    bvh_unit_scale: float = param(0.01, "Metres per BVH file unit (0.01 writes centimetres).",
                                  exclusive_minimum=0.0)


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


def minimal_rotation(u, v):
    """Rotation of least angle taking direction `u` onto direction `v`.

    Parameters
    ----------
    u, v : (..., 3) float64
        Non-zero vectors (normalised here).

    Returns
    -------
    (..., 3, 3) float64
        ``R @ u/|u| == v/|v|``; for opposite vectors a half turn about an axis
        perpendicular to `u`.

    Examples
    --------
    >>> R = minimal_rotation(np.array([1.0, 0, 0]), np.array([0.0, 2, 0]))
    >>> np.round(R @ [1.0, 0, 0], 12) + 0.0
    array([0., 1., 0.])
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), _TINY)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _TINY)
    k = np.cross(u, v)
    c = np.sum(u * v, axis=-1)
    kx = np.zeros(k.shape[:-1] + (3, 3))
    kx[..., 0, 1], kx[..., 0, 2], kx[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    kx[..., 1, 0], kx[..., 2, 0], kx[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    opposite = c < -1.0 + 1e-9
    scale = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    rot = np.eye(3) + kx + (kx @ kx) * scale[..., None, None]
    if np.any(opposite):
        uo = u[opposite]
        helper = np.eye(3)[np.argmin(np.abs(uo), axis=-1)]
        axis = np.cross(uo, helper)
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        rot[opposite] = 2.0 * axis[..., :, None] * axis[..., None, :] - np.eye(3)
    return rot


def _anchor(points, nodes, edges):
    """Nearest edge, position along it and residual of each point."""
    qa, qb = nodes[edges[:, 0]], nodes[edges[:, 1]]
    d = qb - qa
    dd = np.maximum(np.sum(d * d, axis=1), _TINY ** 2)
    lam = np.clip(np.einsum("pek,ek->pe", points[:, None] - qa[None], d) / dd, 0.0, 1.0)
    foot = qa[None] + lam[..., None] * d[None]
    dist = np.linalg.norm(points[:, None] - foot, axis=2)
    best = np.argmin(dist, axis=1)
    idx = np.arange(len(points))
    return best, lam[idx, best], points - foot[idx, best]


def _follow(track, edges, best, lam, residual, ref):
    """Positions over an interval's frames of points anchored on its edges at frame `ref`."""
    e = edges[best]
    qa, qb = track[:, e[:, 0]], track[:, e[:, 1]]                 # (T, P, 3)
    d = qb - qa
    rot = minimal_rotation(np.broadcast_to(d[ref], d.shape), d)
    short = np.linalg.norm(d, axis=2) < _TINY
    rot[short | short[ref][None]] = np.eye(3)
    return qa + lam[None, :, None] * d + np.einsum("tpab,pb->tpa", rot, residual)


def _reference(frames_a, frames_b):
    """Frame indices (in a, in b) where two intervals meet: mid-overlap or closest pair."""
    common = np.intersect1d(frames_a, frames_b)
    if len(common):
        f = common[len(common) // 2]
        return int(np.searchsorted(frames_a, f)), int(np.searchsorted(frames_b, f))
    gap = np.abs(frames_a[:, None] - frames_b[None, :])
    ia, ib = np.unravel_index(np.argmin(gap), gap.shape)
    return int(ia), int(ib)


def _rigid_follow(track, nodes, point, ref):
    """`point` (given at frame `ref`) moving rigidly with `nodes` over an interval.

    Returns the (T, 3) track and its doubt (m): 0 for a solid set of nodes,
    the point's distance from their line when they lie on one (the line's
    twist, hence where a point off it goes, is unobservable).
    """
    from .cluster import COLLINEAR, _kabsch

    sub = track[:, nodes]
    centre = sub[ref].mean(axis=0)
    _, spread, axes = np.linalg.svd(sub[ref] - centre)
    doubt = 0.0
    if len(nodes) < 3 or spread[1] <= COLLINEAR * spread[0]:
        off = point - centre
        doubt = float(np.linalg.norm(off - (off @ axes[0]) * axes[0])) if len(nodes) > 1 else \
            float(np.linalg.norm(off))
    rot, shift = _kabsch(sub[ref], sub)
    return rot @ point + shift, doubt


def carry_points(points, source, fits, *, node_labels=None, point_labels=None, node_masks=None):
    """Carry points known over one interval's frames to every interval.

    Parameters
    ----------
    points : (T_s, P, 3) float64
        The points over the frames of interval `source`.
    source : int
    fits : sequence of (frames (T_k,) int64, positions (T_k, n_k, 3) float64, edges (e_k, 2) int64)
        The deformed model of each interval, in time order.
    node_labels : (n_source,) int64, optional
        Rigid segment of each node of the source interval. With `point_labels`,
        points follow the rigid motion of their segments; without, the edges.
    point_labels : (P, 2) int64, optional
        The segments each point moves with (a joint: its two; an end site:
        its own twice).
    node_masks : sequence of (n_k,) bool, optional
        Nodes each interval may anchor on by edge (edges touching one); all
        when None or when no edge qualifies.

    Returns
    -------
    list of (T_k, P, 3) float64
        The points over each interval's frames.

    Notes
    -----
    Sec 2.5, "proximity of partial kinematic structures at overlapping
    fitting intervals". Where two intervals meet (the middle of their
    overlap, else the closest pair of frames) each node of the next interval
    takes the segment label of the nearest node of the current one; a point
    then moves with the least-squares rigid motion (Kabsch) of the nodes of
    its segments, averaged over its two segments (the point is fixed in
    both: a joint), leaving out a segment whose nodes lie on a line the point
    is farther from (a line's twist is unobservable). A segment with no node
    there, or no labels at all, falls back to the nearest model edge:
    position along it and residual, turned with the edge. Intervals are visited outwards from `source`, each from its
    already carried neighbour.

    Examples
    --------
    >>> f = np.arange(3)
    >>> nodes = np.zeros((3, 2, 3)); nodes[:, 1, 0] = 1.0; nodes[:, :, 1] = f[:, None]
    >>> fits = [(f, nodes, np.array([[0, 1]])), (f + 2, nodes + [0, 2, 0], np.array([[0, 1]]))]
    >>> pts = nodes[:, :1] + [0.5, 0, 0]
    >>> np.round(carry_points(pts, 0, fits)[1][:, 0], 6) + 0.0
    array([[0.5, 2. , 0. ],
           [0.5, 3. , 0. ],
           [0.5, 4. , 0. ]])
    """
    out = [None] * len(fits)
    out[source] = np.asarray(points, dtype=np.float64)
    labels = [None] * len(fits)
    use_labels = node_labels is not None and point_labels is not None
    if use_labels:
        labels[source] = np.asarray(node_labels, dtype=np.int64)
        point_labels = np.asarray(point_labels, dtype=np.int64).reshape(-1, 2)
    order = [(k, k - 1) for k in range(source + 1, len(fits))]
    order += [(k, k + 1) for k in range(source - 1, -1, -1)]
    for k, prev in order:
        frames_k, track_k, edges_k = fits[k]
        track_k = np.asarray(track_k, dtype=np.float64)
        edges_k = np.asarray(edges_k, dtype=np.int64).reshape(-1, 2)
        ip, ik = _reference(np.asarray(fits[prev][0]), np.asarray(frames_k))
        here = out[prev][ip]
        result = np.full((track_k.shape[0], here.shape[0], 3), np.nan)
        if use_labels:
            near = np.argmin(np.linalg.norm(track_k[ik][:, None] - np.asarray(fits[prev][1])[ip][None],
                                            axis=2), axis=1)
            labels[k] = labels[prev][near]
            for p, segs in enumerate(point_labels):
                follows = [_rigid_follow(track_k, np.flatnonzero(labels[k] == g), here[p], ik)
                           for g in sorted(set(segs.tolist())) if np.any(labels[k] == g)]
                if follows:
                    least = min(doubt for _, doubt in follows)
                    result[:, p] = np.mean([tr for tr, doubt in follows
                                            if doubt <= least + DOUBT_TIE], axis=0)
        todo = np.flatnonzero(np.isnan(result[0, :, 0]))
        if len(todo):
            anchor_edges = edges_k
            if node_masks is not None:
                mask = np.asarray(node_masks[k], dtype=bool)
                keep = mask[edges_k[:, 0]] | mask[edges_k[:, 1]]
                if np.any(keep):
                    anchor_edges = edges_k[keep]
            best, lam, residual = _anchor(here[todo], track_k[ik], anchor_edges)
            result[:, todo] = _follow(track_k, anchor_edges, best, lam, residual, ik)
        out[k] = result
    return out


def _assemble(per_interval, fits, source, frames, notes, what):
    """Per-frame positions over `frames` from the interval nearest `source` holding each frame."""
    n_pts = per_interval[source].shape[1]
    out = np.full((len(frames), n_pts, 3), np.nan)
    done = np.zeros(len(frames), dtype=bool)
    for k in sorted(range(len(fits)), key=lambda k: (abs(k - source), k)):
        fk = np.asarray(fits[k][0])
        where = np.searchsorted(frames, fk)
        inside = (where < len(frames)) & (frames[np.minimum(where, len(frames) - 1)] == fk)
        take = inside & ~done[np.minimum(where, len(frames) - 1)]
        out[where[take]] = per_interval[k][take]
        done[where[take]] = True
    if not np.all(done):
        missing = frames[~done]
        if not np.any(done):
            raise ReebkinError(f"no fitting interval covers frames {frames[0]}-{frames[-1]}; "
                               "pass the fits of the select stage's intervals")
        notes.append(f"{what}: {len(missing)} frame(s) outside every interval "
                     f"({missing[:5].tolist()}...) interpolated in time")
        for p in range(n_pts):
            for c in range(3):
                out[~done, p, c] = np.interp(missing, frames[done], out[done, p, c])
    return out


def integrate_structures(structures, fits, frames, *, params=None, graphs=None, surfaces=None,
                         volumes=None):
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
    surfaces : sequence of (n_f, 3) float64, optional
        Each frame's surface mesh vertices, for method 'chains' with
        ``chain_missing_arm='surface'``.
    volumes : sequence of (occupancy (nx, ny, nz) bool, origin (3,), voxel_size), optional
        Each frame's visual hull, for method 'chains' with
        ``chain_pose_fit='volume'`` (a lazy sequence is fine).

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
        return _chains(structures, fits, frames, params, graphs, surfaces, volumes)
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


def _prune_trunk_leaves(names, parents, branches, source, positions, notes):
    """Drop trunk joints (other than the root) that no branch hangs from.

    The five branches are the body's only end-points (Sec 2.3); a trunk piece beyond the
    joints where the limbs attach would be a sixth, spurious one.
    """
    keep = np.ones(len(names), dtype=bool)
    while True:
        has_child = np.zeros(len(names), dtype=bool)
        has_child[parents[keep & (parents >= 0)]] = True
        drop = keep & ~has_child & (np.array(branches) == "trunk") & (parents >= 0)
        if not drop.any():
            break
        keep &= ~drop
    if keep.all():
        return names, parents, branches, source, positions
    dropped = [n for n, k in zip(names, keep) if not k]
    notes.append(f"trunk: dropped leaf trunk joint(s) {dropped} (no branch hangs from them)")
    index = np.cumsum(keep) - 1
    new_parents = np.where(parents[keep] >= 0, index[np.maximum(parents[keep], 0)], -1)
    return ([n for n, k in zip(names, keep) if k], new_parents.astype(np.int64),
            [b for b, k in zip(branches, keep) if k], [x for x, k in zip(source, keep) if k],
            positions[:, keep])


def _end_tracks(structures):
    """Per interval the (T_k, 5, 3) end-points in the order of :data:`_FIVE` (NaN if absent)."""
    out = []
    for s in structures:
        t = np.full((len(s.frames), 5, 3), np.nan)
        for i, b in enumerate(_FIVE):
            if f"{b}_end" in s.joint_names:
                t[:, i] = s.joint_positions[:, s.joint_names.index(f"{b}_end")]
        out.append(t)
    return out


def consistent_labels(frames_list, tracks):
    """Relabel each interval's five end-points so that labels agree where intervals meet.

    Parameters
    ----------
    frames_list : sequence of (T_k,) int64
        Frames of each interval, in time order.
    tracks : sequence of (T_k, 5, 3) float64
        End-points of each interval (NaN: absent).

    Returns
    -------
    list of (5,) int64
        Per interval the permutation ``perm`` such that ``tracks[k][:, perm]``
        follows the labels of the first interval.

    Notes
    -----
    Each interval labels its branches on its own (left from right by its
    travel); a dancer who turns, or stands still, may get them swapped or
    mixed between intervals. Sec 2.5 joins intervals by proximity where they
    overlap: each interval takes the permutation of least summed distance to
    the previous one over the shared frames (the closest pair when none).

    Examples
    --------
    >>> t0 = np.arange(15.0).reshape(1, 5, 3); t1 = t0[:, [1, 0, 2, 3, 4]]
    >>> [p.tolist() for p in consistent_labels([np.array([0]), np.array([0])], [t0, t1])]
    [[0, 1, 2, 3, 4], [1, 0, 2, 3, 4]]
    """
    from scipy.optimize import linear_sum_assignment

    perms = [np.arange(5)]
    for k in range(1, len(tracks)):
        prev = tracks[k - 1][:, perms[-1]]
        common = np.intersect1d(frames_list[k - 1], frames_list[k])
        if len(common):
            ia = np.searchsorted(frames_list[k - 1], common)
            ib = np.searchsorted(frames_list[k], common)
        else:
            ia, ib = _reference(np.asarray(frames_list[k - 1]), np.asarray(frames_list[k]))
            ia, ib = np.array([ia]), np.array([ib])
        cost = np.nanmean(np.linalg.norm(prev[ia][:, :, None] - tracks[k][ib][:, None], axis=3),
                          axis=0)
        if not np.all(np.isfinite(cost)):
            perms.append(np.arange(5))
            continue
        rows, cols = linear_sum_assignment(cost)
        perm = np.empty(5, dtype=np.int64)
        perm[rows] = cols
        perms.append(perm)
    return perms


def _travel_facing(structures, perms, frames):
    """Per-frame facing from the intervals' travel when they agree (a straight walk), else None.

    An interval whose labels were swapped left for right (`perms`) faces the
    other way in the first interval's convention. A turning or standing
    subject (intervals disagree, or one has no travel) gets None: the facing
    then comes from the body's own left-right spread.
    """
    # A left-right swap of an interval swaps both pairs (its facing was reversed); anything
    # else (an arm taken for a leg) leaves its travel meaningless here.
    if any(p[1] not in (1, 2) or p[3] not in (3, 4) or (p[1] == 2) != (p[3] == 4)
           for p in perms):
        return None
    facing = np.array([(-1.0 if p[1] == 2 else 1.0) * np.asarray(s.facing, dtype=np.float64)
                       for s, p in zip(structures, perms)])
    if any(any("facing" in n and "assumed" in n for n in s.notes) for s in structures):
        return None
    if np.min(facing @ facing.T) < np.cos(np.radians(TRAVEL_AGREEMENT_DEG)):
        return None
    centre = np.array([0.5 * (s.frames[0] + s.frames[-1]) for s in structures])
    return facing[np.argmin(np.abs(np.asarray(frames)[:, None] - centre[None]), axis=1)]


def _chains(structures, fits, frames, params, graphs, surfaces, volumes):
    """Method 'chains': the compact constant-length structure of :mod:`reebkin.kin.chains`."""
    from .chains import chain_structure

    if params.chain_pose_fit not in _POSE_FITS:
        raise ValueError(f"chain_pose_fit must be one of {_POSE_FITS}, not "
                         f"{params.chain_pose_fit!r}")
    if params.chain_pose_fit == "volume" and (volumes is None or len(volumes) != len(frames)):
        raise ReebkinError("integrate.chain_pose_fit 'volume' needs each frame's visual hull: "
                           "pass --hulls with the hull stage's pattern")
    if graphs is None or len(graphs) != len(frames):
        raise ReebkinError("integrate.method 'chains' needs each frame's Reeb graph: pass --graphs "
                           "with the reeb stage's pattern")
    if params.chain_missing_arm == "surface":
        if surfaces is None or len(surfaces) != len(frames):
            raise ReebkinError("integrate.chain_missing_arm 'surface' needs each frame's surface "
                               "mesh: pass --meshes with the mesh stage's pattern")
        if not params.chain_refine:
            raise ReebkinError("integrate.chain_missing_arm 'surface' needs "
                               "integrate.chain_refine: true; or use 'interpolate'")
    missing = [b for b in _FIVE if not any(f"{b}_end" in s.joint_names for s in structures)]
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
    cs = chain_structure(graphs, targets, facing, fallback=model,
                         smooth_window=params.chain_smooth, placement=params.chain_placement,
                         trunk=params.chain_trunk, wrist=params.chain_wrist,
                         refine=params.chain_refine, symmetric=params.chain_symmetric,
                         arm_split=params.chain_arm_split,
                         missing_arm=params.chain_missing_arm,
                         spine_joints=params.chain_spine_joints, head=params.chain_head,
                         end_weight=params.chain_end_weight,
                         surfaces=surfaces)
    positions = cs.positions
    notes = cs.notes
    if params.chain_pose_fit == "volume":
        positions = _volume_fit(cs, volumes, params.chain_smooth)
        notes = notes + ("joints fitted into each frame's visual hull (chain_pose_fit 'volume')",)
    source = np.full(len(cs.names), -1, dtype=np.int64)
    if any(not np.array_equal(p, np.arange(5)) for p in perms):
        notes = (f"end labels of the intervals made consistent by proximity: "
                 f"{[p.tolist() for p in perms]}",) + notes
    return KinematicStructure(names=cs.names, parents=cs.parents, branches=cs.branches,
                              source=source, frames=frames.copy(), positions=positions,
                              chosen={}, notes=notes)


def _volume_fit(cs, volumes, smooth_window):
    """The chains joints fitted into each frame's hull (:func:`reebkin.kin.shapefit.fit_volumes`).

    The end joint of each of the five branches is drawn to the end node of
    the frame's own graph where it shows the branch; the pelvis (first spine
    joint, hips) and the thorax (last spine joint, neck, shoulders) keep
    their shapes, as in the chains refinement.
    """
    from .chains import smooth_tracks
    from .refine import impose_lengths
    from .shapefit import fit_volumes

    index = {n: j for j, n in enumerate(cs.names)}
    n_frames, n_joints = cs.positions.shape[:2]
    targets = np.full((n_frames, n_joints, 3), np.nan)
    shown = {}
    for i, b in enumerate(_FIVE):
        end = index.get("head_end" if b == "head" else f"{b}_end")
        if end is not None and cs.own_ends is not None:
            targets[:, end] = cs.own_ends[:, i]
            shown[b] = np.all(np.isfinite(cs.own_ends[:, i]), axis=1)
    observed = np.stack([shown.get(b, cs.valid) for b in cs.branches], axis=1)
    trunk = [n for n, b in zip(cs.names, cs.branches) if b == "trunk"]
    spine = trunk[1:-1] or trunk[:1]
    groups = [[index[n] for n in g if n in index]
              for g in (("pelvis", spine[0], "left_hip", "right_hip"),
                        (spine[-1], "neck", "left_shoulder", "right_shoulder"))]
    fitted, _ = fit_volumes(cs.positions, cs.parents, cs.lengths, volumes, end_targets=targets,
                            observed=observed, rigid_groups=groups)
    if smooth_window:
        fitted = impose_lengths(smooth_tracks(fitted, window=smooth_window), cs.parents,
                                cs.lengths)
    return fitted


def snap_to_graph(points, nodes, edges):
    """Nearest point of a graph's straight edges to each point.

    Parameters
    ----------
    points : (P, 3) float64
    nodes : (m, 3) float64
    edges : (e, 2) int64
        With no edge the nearest node is taken.

    Returns
    -------
    (P, 3) float64

    Notes
    -----
    The Reeb graph of a frame runs inside its body (centroids of level-set
    pieces); the paper's conclusion asks for links kept inside the volume.

    Examples
    --------
    >>> snap_to_graph(np.array([[0.5, 1.0, 0.0]]), np.array([[0.0, 0, 0], [1.0, 0, 0]]),
    ...               np.array([[0, 1]])).tolist()
    [[0.5, 0.0, 0.0]]
    """
    points = np.asarray(points, dtype=np.float64)
    nodes = np.asarray(nodes, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if len(edges) == 0:
        return nodes[np.argmin(np.linalg.norm(points[:, None] - nodes[None], axis=2), axis=1)]
    best, lam, _ = _anchor(points, nodes, edges)
    qa, qb = nodes[edges[best, 0]], nodes[edges[best, 1]]
    return qa + lam[:, None] * (qb - qa)


def human_trunk(names, parents, branches, source, positions, notes=None):
    """Replace the trunk joints by pelvis, spine and thorax branch points.

    Parameters
    ----------
    names, branches : sequence of str, length J
    parents : (J,) int64
        ``parents[j] < j``; trunk joints (branch ``"trunk"``) first.
    source : sequence of int, length J
    positions : (F, J, 3) float64
    notes : list, optional
        Receives a line when the trunk is kept for want of legs or arms.

    Returns
    -------
    names, parents, branches, source, positions
        Same types; the trunk is ``pelvis`` (root), ``spine``, ``thorax``.

    Notes
    -----
    The hips and the shoulders are the first joints of the leg and arm
    chains; the pelvis is their legs' mean, the thorax the arms' mean, the
    spine halfway. Legs hang from the pelvis, arms and head from the thorax,
    other branches from the nearest of the three. This gives the branch
    points of Sec 2.3 condition (ii): a three-way one (pelvis) and a
    four-way one (thorax).

    Examples
    --------
    >>> p = np.array([[[0, 1, 0], [-1, 0, 0], [1, 0, 0], [-1, 2, 0], [1, 2, 0], [0, 3, 0.]]])
    >>> out = human_trunk(["root", "lh", "rh", "ls", "rs", "neck"], np.array([-1, 0, 0, 0, 0, 0]),
    ...                   ["trunk", "left_leg", "right_leg", "left_arm", "right_arm", "head"],
    ...                   [0] * 6, p)
    >>> out[0], out[1].tolist()
    (('pelvis', 'spine', 'thorax', 'lh', 'rh', 'ls', 'rs', 'neck'), [-1, 0, 1, 0, 0, 2, 2, 2])
    >>> out[4][0, :3].tolist()
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    """
    parents = np.asarray(parents, dtype=np.int64)
    trunk = {j for j, b in enumerate(branches) if b == "trunk"}
    first = {}
    for j, b in enumerate(branches):
        if b != "trunk" and (parents[j] < 0 or branches[parents[j]] != b):
            first.setdefault(b, j)
    if not all(b in first for b in _PELVIS + _THORAX):
        if notes is not None:
            notes.append(f"trunk 'human' needs both legs and both arms, found {sorted(first)}: "
                         "piecewise trunk kept")
        return tuple(names), parents, tuple(branches), np.asarray(source), positions
    pelvis = positions[:, [first[b] for b in _PELVIS]].mean(axis=1)
    thorax = positions[:, [first[b] for b in _THORAX]].mean(axis=1)
    core = [pelvis, 0.5 * (pelvis + thorax), thorax]
    keep = [j for j in range(len(names)) if j not in trunk]
    index = {j: 3 + i for i, j in enumerate(keep)}
    new_parents = [-1, 0, 1]
    for j in keep:
        b = branches[j]
        if j != first.get(b):
            new_parents.append(index[int(parents[j])])
        elif b in _PELVIS:
            new_parents.append(0)
        elif b in _THORAX or b == "head":
            new_parents.append(2)
        else:
            gap = [np.linalg.norm(c - positions[:, j], axis=1).mean() for c in core]
            new_parents.append(int(np.argmin(gap)))
    src = np.asarray(source)
    trunk_src = int(src[sorted(trunk)[0]]) if trunk else int(src[first[_PELVIS[0]]])
    return (("pelvis", "spine", "thorax") + tuple(names[j] for j in keep),
            np.array(new_parents, dtype=np.int64),
            ("trunk",) * 3 + tuple(branches[j] for j in keep),
            np.r_[[trunk_src] * 3, src[keep]].astype(np.int64),
            np.concatenate([np.stack(core, axis=1), positions[:, keep]], axis=1))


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


def bvh_pose(names, parents, positions):
    """A skeleton and per-frame local rotations whose forward kinematics gives `positions`.

    Parameters
    ----------
    names : sequence of str, length J
    parents : (J,) int64
        ``parents[j] < j``, -1 for the root.
    positions : (F, J, 3) float64

    Returns
    -------
    skeleton : reebkin.mocap.skeleton.Skeleton
        The joints (in depth-first order), a zero-offset ``<child>_base`` joint
        before the second and later children of a joint, and an end site
        ``<leaf>_end`` after each leaf.
    root_positions : (F, 3) float64
    local_rotations : (F, K, 3, 3) float64
    index : (J,) int64
        Skeleton index of each input joint.

    Notes
    -----
    Offsets are the mean link lengths along the first frame's directions, so
    the first frame is the rest pose. Each joint turns by the minimal rotation
    taking its child's rest direction onto the child's current direction in
    the parent's frame, so the twist is inherited from the parent. A joint
    with several children can aim only one; each further child hangs from a
    zero-offset joint of its own. Forward kinematics is then exact when the
    link lengths are constant.

    Examples
    --------
    >>> p = np.array([[[0, 0, 0], [1, 0, 0.]], [[0, 0, 0], [0, 1, 0.]]])
    >>> sk, root, rot, idx = bvh_pose(["a", "b"], np.array([-1, 0]), p)
    >>> sk.names
    ('a', 'b', 'b_end')
    >>> from reebkin.mocap.skeleton import forward_kinematics
    >>> np.allclose(forward_kinematics(sk, root, rot)[0][:, idx], p)
    True
    """
    from ..mocap.skeleton import Skeleton

    positions = np.asarray(positions, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    n_frames, n = positions.shape[:2]
    children = [[c for c in range(n) if parents[c] == j] for j in range(n)]
    lengths = np.zeros(n)
    rest_dir = np.zeros((n, 3))
    for j in range(1, n):
        d = positions[:, j] - positions[:, parents[j]]
        lengths[j] = np.linalg.norm(d, axis=1).mean()
        rest_dir[j] = _direction(d)
    sk_names, sk_parents, sk_offsets, driver, index = [], [], [], [], np.zeros(n, dtype=np.int64)

    def emit(name, parent, offset, drive):
        sk_names.append(name)
        sk_parents.append(parent)
        sk_offsets.append(offset)
        driver.append(drive)
        return len(sk_names) - 1

    def visit(j, parent_slot):
        offset = positions[0, 0] if parent_slot < 0 else lengths[j] * rest_dir[j]
        kids = children[j]
        slot = emit(names[j], parent_slot, offset, (j, kids[0]) if kids else None)
        index[j] = slot
        if not kids:
            emit(f"{names[j]}_end", slot, END_SITE_SHARE * lengths[j] * rest_dir[j], None)
            return
        visit(kids[0], slot)
        for c in kids[1:]:
            base = emit(f"{names[c]}_base", slot, np.zeros(3), (j, c))
            visit(c, base)

    visit(0, -1)
    k = len(sk_names)
    local = np.tile(np.eye(3), (n_frames, k, 1, 1))
    world = np.tile(np.eye(3), (n_frames, k, 1, 1))
    for slot in range(k):
        parent = sk_parents[slot]
        g_parent = world[:, parent] if parent >= 0 else np.tile(np.eye(3), (n_frames, 1, 1))
        if driver[slot] is not None:
            j, c = driver[slot]
            d = positions[:, c] - positions[:, j]
            moving = np.linalg.norm(d, axis=1) > _TINY
            if lengths[c] > _TINY and np.any(moving):
                target = np.einsum("fba,fb->fa", g_parent, d)      # into the parent's frame
                rot = minimal_rotation(np.broadcast_to(rest_dir[c], target.shape), target)
                rot[~moving] = np.eye(3)
                local[:, slot] = rot
        world[:, slot] = g_parent @ local[:, slot]
    skeleton = Skeleton(tuple(sk_names), np.array(sk_parents, dtype=np.int64),
                        np.array(sk_offsets, dtype=np.float64))
    return skeleton, positions[:, 0].copy(), local, index


def _direction(d):
    """Rest direction of a link: the first frame where it has one."""
    norm = np.linalg.norm(d, axis=1)
    ok = np.flatnonzero(norm > _TINY)
    if len(ok) == 0:
        return np.array([0.0, 1.0, 0.0])
    return d[ok[0]] / norm[ok[0]]


def fk_deviation(structure):
    """Largest distance (m) between the structure's joints and the FK of its BVH pose."""
    sk, root, rot, index = bvh_pose(structure.names, structure.parents, structure.positions)
    return _fk_gap(sk, root, rot, index, structure.positions)


def _fk_gap(sk, root, rot, index, positions):
    from ..mocap.skeleton import forward_kinematics

    fk = forward_kinematics(sk, root, rot)[0][:, index]
    return float(np.max(np.linalg.norm(fk - positions, axis=2)))


def export_bvh(path, structure, *, fps, order, unit_scale):
    """Write `structure` as a BVH file and check it by reading it back.

    Parameters
    ----------
    path : str or Path
    structure : KinematicStructure
    fps : float
    order : str
        Euler order of the rotation channels.
    unit_scale : float
        Metres per file unit.

    Returns
    -------
    fk_deviation_m : float
        Largest distance between the joints and the forward kinematics of the pose.
    roundtrip_m : float
        Largest distance between the joints and those read back from the file.
    """
    from ..mocap.bvh import read_bvh, write_bvh

    sk, root, rot, index = bvh_pose(structure.names, structure.parents, structure.positions)
    fk_dev = _fk_gap(sk, root, rot, index, structure.positions)
    write_bvh(path, sk, root, rot, fps, order=order, unit_scale=unit_scale)
    back = read_bvh(path, unit_scale=unit_scale)
    names = list(back.skeleton.names)
    try:
        cols = [names.index(n) for n in structure.names]
    except ValueError:
        raise ReebkinError(f"{path}: joints missing when read back; check reebkin.mocap.bvh")
    trip = float(np.max(np.linalg.norm(back.positions[:, cols] - structure.positions, axis=2)))
    if trip > BVH_TOLERANCE:
        log.warning("%s: joints read back within %.2f mm only (FK %.3f mm)", path, 1000 * trip,
                    1000 * fk_dev)
    return fk_dev, trip


def write_structure_json(path, structure, *, extra=None):
    """Write kinematic_structure.json (atomically): joints, links (mm), choices, notes."""
    s = structure
    lengths = s.link_lengths()
    doc = {"joints": [{"name": s.names[j], "parent": s.names[p] if p >= 0 else None,
                       "branch": s.branches[j], "source_interval": int(s.source[j])}
                      for j, p in enumerate(s.parents)],
           "links": [{"parent": s.names[p], "child": s.names[j],
                      "length_mm": float(1000 * lengths[:, j].mean()),
                      "length_std_mm": float(1000 * lengths[:, j].std())}
                     for j, p in enumerate(s.parents) if p >= 0],
           "frames": [int(s.frames[0]), int(s.frames[-1])],
           "n_frames": int(len(s.frames)),
           "chosen_interval": {k: int(v) for k, v in s.chosen.items()},
           "notes": list(s.notes)}
    doc.update(extra or {})
    write_json(path, doc)


def write_joints_table(path, structure):
    """Write joints.parquet (atomically): frame, joint, x_mm, y_mm, z_mm, frame-major."""
    import pandas as pd

    s = structure
    n_frames, n = s.positions.shape[:2]
    mm = 1000.0 * s.positions.reshape(-1, 3)
    table = pd.DataFrame({"frame": np.repeat(s.frames, n).astype(np.int64),
                          "joint": np.tile(np.array(s.names, dtype=object), n_frames),
                          "x_mm": mm[:, 0], "y_mm": mm[:, 1], "z_mm": mm[:, 2]})
    with atomic_path(path) as tmp:
        table.to_parquet(tmp, index=False)
