"""Piecewise kinematic structure of one fitting interval (Sec 2.5, Eq 10-11).

The deformed initial model of an interval gives every graph node a
trajectory. Neighbouring nodes whose motions agree are merged into rigid
segments (:mod:`reebkin.kin.rigidsegments`); the five branches (head, arms,
legs) and the trunk are labelled from the structure's own geometry
(:mod:`reebkin.kin.branchlabels`); the trunk and the end chains may be
re-cut (:mod:`reebkin.kin.chaincuts`); joints are placed where two segments
meet (:mod:`reebkin.kin.segmentjoints`) and links join them. The options are
:class:`reebkin.kin.cluster_params.ClusterParams`, the result a
:class:`reebkin.kin.piecewise.PiecewiseStructure`. The names of those modules
stay importable from here.
"""

import logging

import numpy as np

from ..errors import ReebkinError
# Every name defined here before the split into the modules below stays importable from here.
from .bodyparts import BRANCHES
from .branchlabels import MIN_TRAVEL_M, label_branches
from .branchlabels import interval_facing as _facing
from .branchlabels import segment_branch as _segment_branch
from .chaincuts import segment_chains
from .cluster_params import FACINGS as _FACINGS
from .cluster_params import JOINTS as _JOINTS
from .cluster_params import ClusterParams
from .piecewise import PiecewiseStructure, load_structure, save_structure
from .rigid import node_velocities
from .rigidsegments import (STILL_VARIANCE, cluster_segments, distance_variation,
                            velocity_correlation)
from .segmentjoints import CENTRE_REGULARISATION
from .segmentjoints import boundary_joint as _boundary_joint
from .segmentjoints import cut_midpoint as _cut_midpoint
from .segmentjoints import rotation_centre as _rotation_centre

__all__ = ["ClusterParams", "PiecewiseStructure", "node_velocities", "velocity_correlation",
           "distance_variation", "cluster_segments", "label_branches", "piecewise_structure",
           "save_structure", "load_structure", "segment_chains", "BRANCHES"]

log = logging.getLogger(__name__)

_MIN_FRAMES = 3


def _fill_gaps(frames, positions, notes):
    bad = ~np.all(np.isfinite(positions), axis=2)
    if not np.any(bad):
        return positions
    out = positions.copy()
    for i in np.flatnonzero(bad.any(axis=0)):
        ok = ~bad[:, i]
        if not np.any(ok):
            raise ReebkinError(f"node {i} has no finite position in frames "
                               f"{frames[0]}-{frames[-1]}; re-run the fit stage for this interval")
        for k in range(3):
            out[:, i, k] = np.interp(frames, frames[ok], positions[ok, i, k])
    notes.append(f"{int(bad.sum())} NaN node position(s) excluded from r and interpolated in time "
                 f"for the geometry (nodes {np.flatnonzero(bad.any(axis=0)).tolist()})")
    return out


def piecewise_structure(frames, positions, edges, *, params=None):
    """The piecewise kinematic structure of one fitting interval.

    Parameters
    ----------
    frames : (T,) int64
        T >= 3 (a correlation needs two velocity samples).
    positions : (T, n, 3) float64
        Deformed model nodes per frame, world metres; NaN allowed.
    edges : (e, 2) int64
        The model graph.
    params : ClusterParams, optional

    Returns
    -------
    PiecewiseStructure

    Notes
    -----
    Segments by :func:`cluster_segments` (Eq 10-11). The segment holding most
    trunk nodes (after :func:`label_branches`) is the root segment; a root joint
    at its node centroid, one joint per segment adjacency found breadth-first
    from it, and one end site per graph end-point. Joint positions: the
    boundary node moving most rigidly with both segments (``"boundary"``),
    the least-squares centre of rotation (``"rotation_centre"``) or the mean
    midpoint of the cut edges (``"cut_midpoint"``).

    References
    ----------
    Sec 2.5 of the paper, Eq 10-11, Fig 2.

    Examples
    --------
    >>> t = np.arange(6.0)
    >>> p = np.zeros((6, 3, 3)); p[:, 1, 0] = 1.0
    >>> p[:, 2, 0] = 1 + np.cos(0.2 * t); p[:, 2, 1] = np.sin(0.2 * t)
    >>> s = piecewise_structure(t.astype(int), p, np.array([[0, 1], [1, 2]]))
    >>> s.joint_kinds
    ('root', 'joint', 'end', 'end')
    """
    params = params or ClusterParams()
    if params.joints not in _JOINTS:
        raise ValueError(f"joints must be one of {_JOINTS}, not {params.joints!r}")
    if params.facing not in _FACINGS:
        raise ValueError(f"facing must be one of {_FACINGS}, not {params.facing!r}")
    if params.trunk not in ("threshold", "rigid"):
        raise ValueError(f"trunk must be 'threshold' or 'rigid', not {params.trunk!r}")
    frames = np.asarray(frames, dtype=np.int64).ravel()
    positions = np.asarray(positions, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if positions.ndim != 3 or positions.shape[2] != 3 or positions.shape[0] != len(frames):
        raise ReebkinError(f"positions have shape {positions.shape}, expected ({len(frames)}, n, 3);"
                           " re-run the fit stage")
    n = positions.shape[1]
    if len(frames) < _MIN_FRAMES:
        raise ReebkinError(f"interval of {len(frames)} frame(s) is too short for the velocity "
                           f"correlation of Eq 10 (needs >= {_MIN_FRAMES}); use longer fitting "
                           "intervals in the select stage")
    if n == 0 or (len(edges) and (edges.min() < 0 or edges.max() >= n)):
        raise ReebkinError(f"model graph of {n} nodes has edges outside it; re-run the fit stage")
    notes = []
    # r and the distance measures leave NaN samples out; the geometry uses a filled track.
    labels, rigidity, more = cluster_segments(frames, positions, edges, params=params)
    geometry = _fill_gaps(frames, positions, notes)
    notes.extend(more)
    facing = _facing(geometry, params, notes)
    node_branch, ends = label_branches(geometry, edges, facing=facing)
    if len(ends) != 5:
        notes.append(f"{len(ends)} graph end-point(s) instead of 5: branches {sorted(ends)}")
    if params.trunk == "rigid" or params.branch_segments > 0:
        labels = segment_chains(geometry, labels, edges, node_branch, ends, trunk=params.trunk,
                                branch_segments=params.branch_segments)
    n_seg = int(labels.max()) + 1
    seg_nodes = [np.flatnonzero(labels == s).tolist() for s in range(n_seg)]
    seg_branch = [_segment_branch(nodes, node_branch) for nodes in seg_nodes]
    trunk_count = [sum(node_branch[i] == "trunk" for i in nodes) for nodes in seg_nodes]
    root_seg = max(range(n_seg), key=lambda s: (trunk_count[s], len(seg_nodes[s]), -s))
    seg_branch[root_seg] = "trunk"
    cut = {}
    for i, j in edges:
        a, b = labels[i], labels[j]
        if a != b:
            cut.setdefault((min(a, b), max(a, b)), []).append((i, j))
    seg_nb = {s: [] for s in range(n_seg)}
    for a, b in sorted(cut):
        seg_nb[a].append(b)
        seg_nb[b].append(a)

    names, parents, branches, kinds, segs, tracks = [], [], [], [], [], []

    def add(name, parent, branch, kind, seg, track):
        names.append(name)
        parents.append(parent)
        branches.append(branch)
        kinds.append(kind)
        segs.append(seg)
        tracks.append(track)
        return len(names) - 1

    entry = {root_seg: add("root", -1, "trunk", "root", root_seg,
                           geometry[:, seg_nodes[root_seg]].mean(axis=1))}
    depth = {"trunk": 0}
    queue, seen, cycles = [root_seg], {root_seg}, 0
    while queue:
        s = queue.pop(0)
        for c in seg_nb[s]:
            if c in seen:
                cycles += 1
                continue
            seen.add(c)
            pair = np.array(cut[(min(s, c), max(s, c))], dtype=np.int64)
            track, _ = _boundary_joint(geometry, seg_nodes[s], seg_nodes[c], pair)
            if params.joints == "rotation_centre":
                centre = _rotation_centre(geometry, seg_nodes[s], seg_nodes[c], track[0])
                if centre is None:
                    notes.append(f"segments {s}/{c}: too few nodes for a centre of rotation; "
                                 "boundary node used")
                else:
                    track = centre
            elif params.joints == "cut_midpoint":
                track = _cut_midpoint(geometry, pair)
            branch = seg_branch[c]
            depth[branch] = depth.get(branch, 0) + 1
            entry[c] = add(f"{branch}_{depth[branch]}", entry[s], branch, "joint", c, track)
            queue.append(c)
    if cycles > len(seen) - 1:
        notes.append("segment graph has loops: a breadth-first spanning tree was kept")
    unreached = [s for s in range(n_seg) if s not in seen]
    if unreached:
        notes.append(f"segment(s) {unreached} not connected to the root segment: left out")
    for name, node in sorted(ends.items(), key=lambda kv: kv[1]):
        seg = int(labels[node])
        if seg in entry:
            add(f"{name}_end", entry[seg], name, "end", seg, geometry[:, node].copy())
    for note in notes:
        log.info("frames %d-%d: %s", frames[0], frames[-1], note)
    return PiecewiseStructure(
        frames=frames.copy(), node_segment=labels, node_branch=node_branch,
        segment_branch=tuple(seg_branch), joint_names=tuple(names),
        joint_parents=np.array(parents, dtype=np.int64), joint_branches=tuple(branches),
        joint_kinds=tuple(kinds), joint_segment=np.array(segs, dtype=np.int64),
        joint_positions=np.stack(tracks, axis=1), edge_rigidity=rigidity, facing=facing,
        notes=tuple(notes))
