"""Compact constant-length chains fitted to each frame's own Reeb graph.

The integrated structure of Sec 2.5 hangs many joints on nodes that slide
along the limbs. This module turns it into a human-sized structure with
constant link lengths: per frame the five branches and the trunk are read
off that frame's own Reeb graph (its nodes are level-set centroids, on the
medial axis); the limb roots (hips, shoulders), which no node represents,
are the points nearest to the limbs' proximal axis lines in a trunk-fixed
frame over all frames; each limb is cut into its rigid pieces at arc-length
shares common to all frames, each link gets the median of those pieces'
lengths, and the joints are
stepped along each frame's branch (or placed by a two-link inverse
kinematics); optionally all of a frame's joints are then fitted together
onto its branch polylines (:mod:`reebkin.kin.refine`).

:func:`chain_structure` runs these as named steps; each heuristic lives with
its constant and its note in a module of its own: :mod:`~reebkin.kin.endlabels`
(labels kept through the model's drift), :mod:`~reebkin.kin.laterality` (arms
labelled against the legs, the facing), :mod:`~reebkin.kin.framegraph` (a
frame's own branches or the model's), :mod:`~reebkin.kin.trunkframe` (the neck
of a frame that lost an arm, the frames learnt from),
:mod:`~reebkin.kin.limbroots`, :mod:`~reebkin.kin.linklengths`,
:mod:`~reebkin.kin.narrowing` (wrist joints), :mod:`~reebkin.kin.ik`
and :mod:`~reebkin.kin.chainrefine`.
"""

import dataclasses
import logging

import numpy as np

from ..errors import ReebkinError
from .bodyparts import FIVE, LIMB_LINKS, LIMB_NAMES, LIMBS, SPINE_NAMES, SPINE_SHARES, limb_kind
from .chainrefine import refine_chains
from .endlabels import LABEL_DISTANCE_M, neighbour_labels
from .framegraph import (branch_paths, frame_branches, label_ends, own_branches, pick_polylines,
                         tree_paths)
from .ik import ik_chain, rechain, two_link_ik
from .laterality import SWAP_ARMS, chirality_votes, facing_from_branches
from .limbroots import (LINE_PRIOR_WEIGHT, mirror_roots, nearest_point_to_lines, pairs_shown,
                        proximal_lines, root_frames, root_prior)
from .linklengths import longer_half, pooled_lengths, share_sides, split_arm
from .narrowing import hand_link, own_wrist_arc, wrist_arc
from .polyline import Resampled, arc_length, arc_point, compass_walk, corners
from .refine import RefineWeights
from .rigid import to_local, to_world, unit
from .tracks import interp_invalid, median_lengths, smooth_tracks
from .trunkframe import TRUNKS, fit_frames, half_axes, neck_below_head, trunk_frames

__all__ = ["ChainStructure", "LIMB_LINKS", "tree_paths", "branch_paths", "label_ends", "corners",
           "frame_branches", "facing_from_branches",
           "compass_walk",
           "nearest_point_to_lines", "two_link_ik", "trunk_frames", "smooth_tracks",
           "wrist_arc", "chain_structure"]

log = logging.getLogger(__name__)

_PLACEMENTS = ("compass", "ik")
_WRISTS = ("none", "area", "fraction")
_MISSING_ARMS = ("model", "interpolate")
_PARTS = ("trunk",) + FIVE
# Below this length (m) a vector has no direction.
_TINY = 1e-9


@dataclasses.dataclass(frozen=True, eq=False)
class ChainStructure:
    """A compact structure with constant link lengths over all frames.

    Attributes
    ----------
    names, branches : tuple of str, length J
    parents : (J,) int64
        -1 for the root; ``parents[j] < j``.
    positions : (F, J, 3) float64
        World metres.
    lengths : (J,) float64
        Link length to each joint's parent (0 for the root).
    valid : (F,) bool
        Frames whose own graph gave the branches (others interpolated in time).
    notes : tuple of str
    own_ends : (F, 5, 3) float64 or None
        Per frame the end node of each branch (head, left_arm, right_arm,
        left_leg, right_leg) in the frame's own graph; NaN where the frame's
        own graph does not show the branch.
    """

    names: tuple
    branches: tuple
    parents: np.ndarray
    positions: np.ndarray
    lengths: np.ndarray
    valid: np.ndarray
    notes: tuple = ()
    own_ends: np.ndarray = None


def chain_structure(graphs, end_targets, facing=None, *, fallback=None, smooth_window=0,
                    n_links=None, placement="compass", label_distance=LABEL_DISTANCE_M,
                    trunk="rigid", wrist="none", refine=False, symmetric=False,
                    arm_split=False, missing_arm="model", spine_joints=1,
                    end_weight=RefineWeights.ends, workers=1):
    """The compact constant-length structure over all frames.

    Parameters
    ----------
    graphs : sequence of (nodes (m_f, 3) float64, edges (e_f, 2) int64[, areas (m_f,) float64])
        Each frame's own Reeb graph (a fine level: its nodes on the medial
        axis), length F; the nodes' area shares are needed by
        ``wrist="area"``. Loops and missing or extra end nodes are allowed.
    end_targets : (F, 5, 3) float64
        Labelled end-points per frame in the order head, left_arm, right_arm,
        left_leg, right_leg (the deformed model's), used to label each
        graph's end nodes.
    facing : (F, 3) float64, optional
        Forward direction of the body per frame; None: from the left-right
        spread of the legs and arms (:func:`facing_from_branches`).
    fallback : sequence of (nodes (n_f, 3) float64, edges (e_f, 2) int64), optional
        Per frame the deformed model (a tree whose five end nodes lie at
        `end_targets`): a branch (or the trunk) the frame's own graph does
        not give is read off it.
    smooth_window : int
        Savitzky-Golay window (frames) applied to the trunk frames, corners
        and end-points before the constant-length fit; 0: none.
    n_links : dict str -> int, optional
        Links per limb chain from its root joint (1-3), default
        :data:`LIMB_LINKS`.
    placement : {"compass", "ik"}
    label_distance : float
        Largest distance (m) of an own end node from its target.
    trunk : {"rigid", "split", "thorax"}
        ``"rigid"``: one trunk frame per frame from the pelvis node to the
        neck node; ``"split"``: a pelvis frame (up along the line fitted to
        the trunk path's lower half, forward from `facing`) for the hips and
        a thorax frame (up along its upper half's line, square to the
        pelvis's left) for the shoulders and neck, joined at the chest (the
        path's midpoint); ``"thorax"``: the rigid frame for the hips, the
        thorax frame for the shoulders and neck.
    wrist : {"none", "area", "fraction"}
        ``"none"``: an arm ends at its end node; otherwise a hand link is
        added from a wrist joint whose arc length before the end node is the
        median over the frames of :func:`wrist_arc` (``"area"``, needs the
        areas; :data:`HAND_SHARE` of the arm where none is found) or
        :data:`HAND_SHARE` of the arm's median arc length (``"fraction"``).
    symmetric : bool
        A body symmetric left to right: the hips and shoulders mirror each
        other in the trunk frame, and the left and right limbs share their
        link lengths (the means of the two sides').
    arm_split : bool
        An arm whose upper arm / forearm ratio falls outside
        :data:`ARM_RATIO_RANGE` (a bend seldom seen, or a misplaced
        shoulder) is split at the anthropometric :data:`ARM_RATIO` of its
        length.
    missing_arm : {"model", "interpolate"}
        An arm the frame's own graph does not show (touching the torso):
        read off the deformed model (`fallback`), or its joints interpolated
        in time from the frames that show it.
    spine_joints : {1, 2, 3}
        Trunk joints between the pelvis and the neck (:data:`SPINE_NAMES`):
        ``chest`` at the middle of the trunk path (arc length), ``spine`` a
        quarter of the way up it, ``upper_chest`` three quarters; 1: the
        chest; 2: spine and chest; 3: all three. The shoulders hang from
        the last of them.
    refine : bool
        Move each frame's joints together onto its branch polylines
        (:func:`reebkin.kin.refine.refine_frame`), keeping the link lengths
        and the shapes of the pelvis (hips, chest) and thorax (neck,
        shoulders), then smooth them in time (`smooth_window`) and restore
        the exact lengths.
    end_weight : float
        With `refine`: the weight of a branch's end node against one branch
        point (:attr:`reebkin.kin.refine.RefineWeights.ends`).
    workers : int
        With `refine`: processes fitting frames at once (the result does not
        depend on it).

    Returns
    -------
    ChainStructure
        Joints ``pelvis``, the spine joints, ``neck``, ``head_end``
        and per limb its root joint, bends and end (arms: ``<side>_shoulder, _elbow, _wrist, <side>_arm_end``;
        legs: ``<side>_hip, _knee, _ankle, <side>_leg_end``; fewer with fewer
        links; with a `wrist`, arms of n links get ``<side>_wrist`` (or
        ``_hand`` after a third link) before the end), at most 22.

    Notes
    -----
    A five-ended graph is labelled after the deformed model's end-points and
    its neighbouring frames' labels together (:data:`NEIGHBOUR_LABEL_WEIGHT`),
    which keeps the labels through the model's drift at an interval's far
    end. Each branch of each frame comes from the frame's own graph when its end
    node is found there (:func:`frame_branches`), else from the deformed
    model (Sec 2.4: the model keeps the five branches through osculations),
    else it is interpolated in time from the frames that have it.
    Trunk frame per frame: origin halfway between the pelvis node (where the
    legs meet the path to the head) and the neck node (where the arms meet
    it), up along them, forward from `facing`; in a frame that lost an arm on
    the torso the neck node is the head branch's usual path length below the
    head end, and the arms' labels are swapped first when their left-right
    spread disagrees with the legs' in most frames. The fixed places below are
    learnt from the frames that show both arms. Hips and shoulders: fixed in
    the trunk frame at the point nearest to the lines of the limb's first
    straight piece over the frames whose own graph shows both limbs of the
    pair (:func:`root_frames`; :func:`nearest_point_to_lines`), pulled
    weakly towards that line's crossing of the trunk level of the pelvis
    (legs) or neck (arms) node; where those lines run more across than up
    the trunk, or hardly agree (:data:`LINE_COHERENCE`), towards the
    lateral and forward place of the limb's first node past its anchor at
    that level instead. Pelvis: midpoint of the hips; spine joints: their
    shares of the trunk path; neck: the neck node (all fixed in the trunk
    frame, the trunk is one rigid piece before `refine`). Each limb
    polyline (root joint, then the branch's nodes) is cut into its links at
    the arc-length shares that fit all frames best (as :func:`corners` does
    for one frame); every link gets its median length over the frames; the
    joints are then stepped along each frame's polyline
    (:func:`compass_walk`) or placed by :func:`two_link_ik`. The head is one
    link from the neck towards the head end node.
    Lengths are thus exactly constant. The paper's conclusion asks
    for links kept inside the body: the corners lie on the medial axis.

    References
    ----------
    Sec 2.4, 2.5 and 4 of the paper.
    """

    n_links, end_targets, facing = _checked(
        graphs, end_targets, facing, fallback=fallback, n_links=n_links, placement=placement,
        trunk=trunk, wrist=wrist, missing_arm=missing_arm, spine_joints=spine_joints,
        end_weight=end_weight)
    notes = []
    end_targets = _labelled_targets(graphs, end_targets, label_distance, notes)
    seen = _read_frames(graphs, end_targets, fallback, label_distance=label_distance,
                        missing_arm=missing_arm, wrist=wrist)
    neck_below_head(seen.polylines, seen.lost_arm, seen.head_paths)
    path = _trunk_path(seen, SPINE_SHARES[spine_joints], notes)
    if facing is None:
        facing = _own_facing(path, seen.polylines, smooth_window)
    if smooth_window:
        path = _TrunkPath(*(smooth_tracks(x, window=smooth_window)
                            for x in (path.low, path.high, path.on_trunk, path.halves)))
    frames = _trunk_frames(path, facing, trunk=trunk, spine_joints=spine_joints,
                           fit=fit_frames(seen.have["trunk"], seen.shows_arms))
    roots = _limb_roots(seen, path, frames, n_links, symmetric=symmetric)
    free, polys, searches = _free_corners(seen, frames, roots, n_links, wrist=wrist)
    skeleton = _trunk_and_head(seen, path, frames, roots, spine_joints=spine_joints,
                               smooth_window=smooth_window)
    lengths = _limb_lengths(seen, free, polys, searches, n_links, wrist=wrist, arm_split=arm_split,
                            symmetric=symmetric, notes=notes)
    for b in LIMBS:
        _add_limb(skeleton, b, *lengths[b], polys[b], seen.have[b], placement=placement,
                  smooth_window=smooth_window, shoulder_parent=len(SPINE_NAMES[spine_joints]))
    names, branches = skeleton.names, skeleton.branches
    positions = np.stack(skeleton.tracks, axis=1)
    parents = np.array(skeleton.parents, dtype=np.int64)
    if refine:
        positions = refine_chains(positions, parents, names, branches, seen.polylines, seen.have,
                                  smooth_window, SPINE_NAMES[spine_joints],
                                  weights=RefineWeights(ends=end_weight), workers=workers)
    for note in notes:
        log.info("chains: %s", note)
    return ChainStructure(names=tuple(names), branches=tuple(branches), parents=parents,
                          positions=positions, lengths=median_lengths(positions, parents),
                          valid=seen.valid, notes=tuple(notes), own_ends=seen.own_ends)


def _checked(graphs, end_targets, facing, *, fallback, n_links, placement, trunk, wrist,
             missing_arm, spine_joints, end_weight):
    """The options checked (ValueError naming the allowed values): n_links, targets, facing."""
    for option, value, allowed in (("placement", placement, _PLACEMENTS), ("trunk", trunk, TRUNKS),
                                   ("wrist", wrist, _WRISTS),
                                   ("missing_arm", missing_arm, _MISSING_ARMS),
                                   ("spine_joints", spine_joints, tuple(SPINE_NAMES))):
        if value not in allowed:
            raise ValueError(f"{option} must be one of {allowed}, not {value!r}")
    n_links = dict(LIMB_LINKS if n_links is None else n_links)
    for b in LIMBS:
        if not 1 <= n_links.get(b, 0) <= 3:
            raise ValueError(f"n_links[{b!r}] must be 1, 2 or 3, not {n_links.get(b)}")
        if wrist != "none" and b.endswith("arm") and n_links[b] == 3:
            raise ValueError(f"n_links[{b!r}] = 3 with wrist={wrist!r}: the hand link is the "
                             "third; use 2")
    end_targets = np.asarray(end_targets, dtype=np.float64)
    n_frames = len(graphs)
    if facing is not None:
        facing = np.asarray(facing, dtype=np.float64)
    if end_targets.shape != (n_frames, 5, 3) or (facing is not None
                                                 and facing.shape != (n_frames, 3)):
        raise ValueError(f"end_targets {end_targets.shape} / facing "
                         f"{None if facing is None else facing.shape} do not match "
                         f"{n_frames} frames")
    if fallback is not None and len(fallback) != n_frames:
        raise ValueError(f"fallback has {len(fallback)} frames, not {n_frames}")
    if not end_weight >= 0:
        raise ValueError(f"end_weight must be >= 0, not {end_weight}")
    return n_links, end_targets, facing


def _labelled_targets(graphs, end_targets, label_distance, notes):
    """Step 1: end targets relabelled after the neighbouring frames, arms against the legs."""
    end_targets, relabelled = neighbour_labels(graphs, end_targets, label_distance)
    if relabelled:
        notes.append(f"{len(relabelled)} frame(s) labelled after their neighbours rather than the "
                     f"deformed model: {', '.join(map(str, relabelled))}")
    agree, disagree = chirality_votes(graphs, end_targets)
    if disagree > agree:
        end_targets = end_targets[:, list(SWAP_ARMS)]
        notes.append(f"arms' left and right swapped to agree with the legs': their left-right "
                     f"spreads disagreed in {disagree} of {agree + disagree} five-ended frame(s)")
    return end_targets


@dataclasses.dataclass(frozen=True, eq=False)
class _Seen:
    """What the frames' own graphs (or the model) show, frame by frame (:func:`_read_frames`)."""

    valid: np.ndarray        # (F,) bool: all five branches from the frame's own graph
    have: dict               # part -> (F,) bool: a polyline for it
    from_model: dict         # part -> frames that took it from the deformed model
    polylines: list          # per frame: part -> (k, 3) polyline
    hand_arcs: dict          # arm -> wrist arcs of the frames showing it
    shows_arms: np.ndarray   # (F,) bool: own trunk, head and both arms
    lost_arm: list           # per frame lacking an arm: pelvis-to-head-end path, else None
    head_paths: list         # head branch path lengths of the frames showing both arms
    own_ends: np.ndarray     # (F, 5, 3): own end nodes, NaN where not shown


def _read_frames(graphs, end_targets, fallback, *, label_distance, missing_arm, wrist):
    """Step 2: each frame's trunk and branch polylines, and what they show."""
    n_frames = len(graphs)
    seen = _Seen(valid=np.zeros(n_frames, dtype=bool),
                 have={b: np.zeros(n_frames, dtype=bool) for b in _PARTS},
                 from_model={b: 0 for b in _PARTS}, polylines=[dict() for _ in range(n_frames)],
                 hand_arcs={b: [] for b in ("left_arm", "right_arm")},
                 shows_arms=np.zeros(n_frames, dtype=bool), lost_arm=[None] * n_frames,
                 head_paths=[], own_ends=np.full((n_frames, 5, 3), np.nan))
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        own, tree = own_branches(nodes, edges, end_targets[f], label_distance=label_distance)
        model = {}
        if fallback is not None and len(own) < 6:
            model = frame_branches(*fallback[f], end_targets[f]) or {}
        picked = pick_polylines(own, model, tree=tree, model_arms=missing_arm == "model")
        for b, (poly, from_model) in picked.items():
            seen.polylines[f][b] = poly
            seen.have[b][f] = True
            seen.from_model[b] += from_model
            if b != "trunk" and poly is own.get(b):
                seen.own_ends[f, FIVE.index(b)] = poly[-1]
        seen.valid[f] = len(own) == 6 and all(b in seen.polylines[f] and b in own for b in FIVE)
        _narrowings(seen, f, graph, own, wrist=wrist)
        if "head" in own and seen.polylines[f].get("trunk") is own.get("trunk"):
            seen.shows_arms[f] = "left_arm" in own and "right_arm" in own
            if not seen.shows_arms[f]:
                seen.lost_arm[f] = np.vstack([own["trunk"], own["head"][1:]])
            else:
                seen.head_paths.append(arc_length(own["head"]))
    return seen


def _narrowings(seen, f, graph, own, *, wrist):
    """Frame `f`'s wrist narrowings on its own arms (in `seen`)."""
    if wrist == "area":
        if len(graph) < 3:
            raise ValueError("wrist='area' needs each graph's node areas (nodes, edges, areas)")
        for b in seen.hand_arcs:
            if b in own and seen.polylines[f].get(b) is own[b]:
                seen.hand_arcs[b].append(own_wrist_arc(own[b], graph[0], graph[2]))


@dataclasses.dataclass(frozen=True, eq=False)
class _TrunkPath:
    """Per frame the trunk path's ends, spine joint points and half axes (all (F, ...))."""

    low: np.ndarray          # (F, 3) pelvis node
    high: np.ndarray         # (F, 3) neck node
    on_trunk: np.ndarray     # (F, S, 3) the spine joints' path points
    halves: np.ndarray       # (F, 2, 3) axis of the path's lower and upper half


def _trunk_path(seen, spine_share, notes):
    """Step 3: the trunk path's points per frame, interpolated where no frame gives it."""
    n_frames = len(seen.polylines)
    low, high = np.zeros((n_frames, 3)), np.zeros((n_frames, 3))
    on_trunk = np.zeros((n_frames, len(spine_share), 3))
    halves = np.zeros((n_frames, 2, 3))
    for f in np.flatnonzero(seen.have["trunk"]):
        spine = seen.polylines[f]["trunk"]
        low[f], high[f] = spine[0], spine[-1]
        on_trunk[f] = [arc_point(spine, a * arc_length(spine)) for a in spine_share]
        halves[f] = half_axes(spine)
    if not np.any(seen.have["trunk"]) or not all(np.any(seen.have[b]) for b in FIVE):
        raise ReebkinError("no frame's own Reeb graph (nor the deformed model) shows the trunk "
                           "and all five branches; use another integrate.chain_level, or "
                           "method 'paper'")
    if not np.all(seen.valid):
        notes.append(f"{int((~seen.valid).sum())} frame(s) without all five branches in their own "
                     "graph: " + ", ".join(f"{b} {n} from the model" for b, n in
                                          seen.from_model.items() if n) + "; the rest interpolated")
    tv = seen.have["trunk"]
    return _TrunkPath(*(interp_invalid(x, tv) for x in (low, high, on_trunk, halves)))


def _own_facing(path, polylines, smooth_window):
    """Step 4 (no facing given): the facing from the legs' and arms' left-right spread."""
    n_frames = len(polylines)
    pairs = (("left_leg", "right_leg"), ("left_arm", "right_arm"))
    facing = facing_from_branches(
        path.low, path.high, [[polylines[f].get(lb) for f in range(n_frames)] for lb, _ in pairs],
        [[polylines[f].get(rb) for f in range(n_frames)] for _, rb in pairs])
    known = np.all(np.isfinite(facing), axis=1)
    if not np.any(known):
        raise ReebkinError("no frame shows both legs or both arms: the body's facing is "
                           "unknown; use method 'paper'")
    facing = unit(interp_invalid(facing, known))
    if smooth_window:
        facing = unit(smooth_tracks(facing, window=smooth_window))
    return facing


@dataclasses.dataclass(frozen=True, eq=False)
class _Frames:
    """The trunk frames: pelvis (low) and thorax (high) rotations and origins, spine tracks."""

    rot_low: np.ndarray      # (F, 3, 3)
    org_low: np.ndarray      # (F, 3)
    rot_high: np.ndarray
    org_high: np.ndarray
    spine: list              # per spine joint its (F, 3) track
    fit: np.ndarray          # (F,) bool: the frames the fixed places are learnt from

    def of(self, branch):
        """(rotations, origins) of the frame a limb hangs in: legs the pelvis's, else the thorax's."""
        return (self.rot_low, self.org_low) if branch.endswith("leg") else \
            (self.rot_high, self.org_high)


def _trunk_frames(path, facing, *, trunk, spine_joints, fit):
    """Step 5: the pelvis and thorax frames per frame and the spine joints fixed in them."""
    spine_share = SPINE_SHARES[spine_joints]
    chest_at = SPINE_NAMES[spine_joints].index("chest")
    mid_trunk = path.on_trunk[:, chest_at]        # the chest sits at the trunk path's middle
    if trunk == "split":
        rot_low = trunk_frames(mid_trunk - path.halves[:, 0], mid_trunk, facing)
        org_low = mid_trunk
    else:
        rot_low = trunk_frames(path.low, path.high, facing)
        org_low = 0.5 * (path.low + path.high)
    # The trunk path's middle is fixed in the pelvis frame and is the thorax frame's origin:
    # the trunk links keep their lengths.
    middle_local = np.median(to_local(rot_low, org_low, mid_trunk)[fit], axis=0)
    middle = to_world(rot_low, org_low, middle_local)
    if trunk == "rigid":
        rot_high, org_high = rot_low, org_low
    else:
        rot_high = trunk_frames(middle, middle + path.halves[:, 1], facing,
                                lateral=rot_low[:, :, 0])
        org_high = middle
    # Each spine joint is fixed in the frame of its half of the trunk.
    spine = []
    for k, share in enumerate(spine_share):
        if k == chest_at:
            spine.append(middle)
            continue
        rot, origin = (rot_low, org_low) if share < 0.5 else (rot_high, org_high)
        local = np.median(to_local(rot, origin, path.on_trunk[:, k])[fit], axis=0)
        spine.append(to_world(rot, origin, local))
    return _Frames(rot_low, org_low, rot_high, org_high, spine, fit)


def _limb_roots(seen, path, frames, n_links, *, symmetric):
    """Step 6: each limb's root (hip, shoulder) fixed in its trunk frame (frame coordinates).

    A pair's roots are placed from the frames whose own graph shows both its
    limbs (:func:`reebkin.kin.limbroots.root_frames`).
    """
    ok = np.flatnonzero(frames.fit)
    both = pairs_shown(seen.own_ends)
    roots = {}
    for b in LIMBS:
        rot, origin = frames.of(b)
        use = root_frames(seen.have[b], frames.fit, both[b])
        pts, dirs, firsts = proximal_lines([seen.polylines[f][b][1:] for f in use], rot[use],
                                           origin[use], n_links[b])
        anchor = path.low if b.endswith("leg") else path.high
        level = np.median(to_local(rot, origin, anchor)[ok, 1])
        if len(pts) == 0:
            raise ReebkinError(f"chains: branch {b} has no usable polyline in any frame; use "
                               "another integrate.chain_level, or method 'paper'")
        roots[b] = nearest_point_to_lines(pts, dirs, prior=root_prior(pts, dirs, firsts, level),
                                          weight=LINE_PRIOR_WEIGHT[limb_kind(b)])
    if symmetric:
        mirror_roots(roots)
    return roots


def _free_corners(seen, frames, roots, n_links, *, wrist):
    """Step 7: per limb and frame its polyline from the root joint and that polyline's corners.

    Also each polyline resampled for the corner search (:class:`Resampled`), whose costs
    the link lengths (step 9) search again. An arm with a hand link (a `wrist`) gets its
    corners from :func:`hand_link` instead: only its root joint is tracked here.
    """
    n_frames = len(seen.polylines)
    free, polys, searches = {}, {}, {}
    for b in LIMBS:
        root_world = to_world(*frames.of(b), roots[b])
        track = np.full((n_frames, n_links[b] + 1, 3), np.nan)
        polys[b], searches[b] = [None] * n_frames, [None] * n_frames
        own_corners = not (limb_kind(b) == "arm" and wrist != "none")
        for f in np.flatnonzero(seen.have[b]):
            polys[b][f] = np.vstack([root_world[f], seen.polylines[f][b][1:]])
            if own_corners:
                searches[b][f] = Resampled(polys[b][f])
                track[f] = corners(polys[b][f], n_links[b], resampled=searches[b][f])
        track[:, 0] = root_world
        free[b] = interp_invalid(track, seen.have[b]) if own_corners else track
    return free, polys, searches


@dataclasses.dataclass(eq=False)
class _Skeleton:
    """The joints as they are added: names, branches, parents and (F, 3) tracks."""

    names: list
    branches: list
    parents: list
    tracks: list

    def add(self, name, branch, parent, track):
        self.names.append(name)
        self.branches.append(branch)
        self.parents.append(parent)
        self.tracks.append(track)
        return len(self.names) - 1


def _trunk_and_head(seen, path, frames, roots, *, spine_joints, smooth_window):
    """Step 8: pelvis, spine joints, neck, head end."""
    n_frames = len(seen.polylines)
    spine_names = SPINE_NAMES[spine_joints]
    ok = np.flatnonzero(frames.fit)
    neck_local = np.median(to_local(frames.rot_high, frames.org_high, path.high)[ok], axis=0)
    pelvis_local = 0.5 * (roots["left_leg"] + roots["right_leg"])
    hv = seen.have["head"]
    head_end = interp_invalid(np.array([seen.polylines[f]["head"][-1] if hv[f] else np.zeros(3)
                                        for f in range(n_frames)]), hv)
    if smooth_window:
        head_end = smooth_tracks(head_end, window=smooth_window)
    names = ["pelvis", *spine_names, "neck"]
    pelvis = to_world(frames.rot_low, frames.org_low, pelvis_local)
    neck = to_world(frames.rot_high, frames.org_high, neck_local)
    skeleton = _Skeleton(names, ["trunk"] * len(names), list(range(-1, len(names) - 1)),
                         [pelvis, *frames.spine, neck])
    head_len = float(np.median(np.linalg.norm(head_end[hv] - neck[hv], axis=1)))
    skeleton.add("head_end", "head", len(names) - 1, neck + head_len * unit(head_end - neck))
    return skeleton


def _limb_lengths(seen, free, polys, searches, n_links, *, wrist, arm_split, symmetric, notes):
    """Step 9: per limb its joint labels, per-frame corners and link lengths."""
    out, lengths = {}, {}
    for b in LIMBS:
        kind = limb_kind(b)
        labels, fr = LIMB_NAMES[kind], free[b]
        if kind == "arm" and wrist != "none":
            hand, length, fr = hand_link(fr, polys[b], seen.have[b], n_links[b],
                                         seen.hand_arcs.get(b, []), wrist)
            labels = ("shoulder", "elbow")[:len(length) - 1] + ("wrist",)
            notes.append(f"{b}: hand link {1000 * hand:.0f} mm ({wrist})")
        else:
            have = np.flatnonzero(seen.have[b])
            lines = [polys[b][f] for f in have]
            # An arm against the torso cuts its branch short; a leg ends at its foot.
            length = pooled_lengths(lines, n_links[b], resampled=[searches[b][f] for f in have],
                                    measure=longer_half(lines) if kind == "arm" else None)
        if arm_split and kind == "arm" and len(length) >= 2:
            length, note = split_arm(length)
            if note:
                notes.append(f"{b}: {note}")
        out[b], lengths[b] = (labels, fr), length
    if symmetric:
        share_sides(lengths)
    return {b: (*out[b], lengths[b]) for b in LIMBS}


def _add_limb(skeleton, b, labels, fr, length, polys, have, *, placement, smooth_window,
              shoulder_parent):
    """Step 10: one limb's joints placed per frame (compass walk or IK) and added."""
    side, kind = b.split("_")
    if placement == "ik":
        joints = ik_chain(fr, length)
    else:
        joints = np.array([compass_walk(polys[f], fr[f, 0], length) if have[f]
                           else np.full((len(length) + 1, 3), np.nan)
                           for f in range(len(fr))])
        joints = interp_invalid(joints, have)
    if smooth_window:
        joints = rechain(smooth_tracks(joints, window=smooth_window), fr[:, 0], length)
    parent = 0 if kind == "leg" else shoulder_parent
    for k in range(joints.shape[1]):
        name = f"{side}_{labels[k]}" if k < joints.shape[1] - 1 else f"{side}_{kind}_end"
        parent = skeleton.add(name, b, parent, joints[:, k])
