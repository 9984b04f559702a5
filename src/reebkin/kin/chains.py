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
"""

import dataclasses
import logging

import numpy as np

from ..errors import ReebkinError
from .refine import RefineWeights, impose_lengths, refine_frame
from .sidearm import is_hanging, side_arm

__all__ = ["ChainStructure", "LIMB_LINKS", "tree_paths", "branch_paths", "label_ends", "corners",
           "frame_branches", "facing_from_branches",
           "compass_walk",
           "nearest_point_to_lines", "two_link_ik", "trunk_frames", "smooth_tracks",
           "wrist_arc", "chain_structure"]

log = logging.getLogger(__name__)

#: Links of each limb chain from its root joint: upper limb, lower limb (+ foot); the wrist
#: of a nearly straight arm bends too little to be seen, so the arm ends at the hand.
LIMB_LINKS = {"left_arm": 2, "right_arm": 2, "left_leg": 3, "right_leg": 3}
_LIMB_NAMES = {"arm": ("shoulder", "elbow", "wrist"), "leg": ("hip", "knee", "ankle")}
_LIMBS = ("left_arm", "right_arm", "left_leg", "right_leg")
_FIVE = ("head",) + _LIMBS
# Spacing (m) at which a branch polyline is resampled before its corners are chosen (the
# corner search is cubic in the samples), and the most samples it takes: a polyline longer
# than a limb (2.4 m) is resampled more coarsely, which keeps the search's memory near 50 MB.
RESAMPLE_M = 0.02
MAX_CORNER_SAMPLES = 121
# Spacing (m) of the polyline samples a compass walk steps over (exact crossing between them).
WALK_STEP_M = 0.005
# Below this length (m) a vector has no direction.
_TINY = 1e-9
# Weight of the prior point in the line intersection, per frame, relative to one line: a
# walking thigh swings widely (its lines meet well), an arm hardly (its lines are nearly
# parallel, the crossing along them ill-posed, so the neck node's level decides).
LINE_PRIOR_WEIGHT = {"leg": 0.01, "arm": 0.3}
# Length of the mean of a limb's unit line directions below which they disagree too much (more
# than ~60 degrees about their mean) for the mean line's crossing to place the limb's root.
LINE_COHERENCE = 0.5
# Steps of the arc-length shares at which a limb's inner corners are sought in every frame.
POOLED_SHARES = 60
# Fewest frames showing both arms from which the trunk frame's fixed places are learnt;
# with fewer, every frame with a trunk counts.
MIN_FIT_FRAMES = 3
_PLACEMENTS = ("compass", "ik")
# Largest distance (m) of a frame's own end node from the deformed model's end-point: farther,
# the end is another (spurious) tip and the branch is taken from the model.
LABEL_DISTANCE_M = 0.15
# Weight of each neighbouring frame's labelled end-points, against the deformed model's, in
# the labelling of a five-ended graph: at an interval's far end the model may have drifted
# far (an arm's end left at the knee), while the body moves little from one frame to the next.
NEIGHBOUR_LABEL_WEIGHT = 1.0
# Passes of the neighbour-aware labelling (it stops earlier once no label changes).
_LABEL_PASSES = 5
# Own branch arc length over the model's outside this range: a path cut short or led round a
# loop (an arm touching the torso), not the limb.
BRANCH_RATIO = (0.6, 1.6)
# Arc length (m) down each branch at which left and right are compared for the facing.
LATERAL_ARC_M = 0.1
# Reach of a two-link chain is kept this share inside its singular (straight or folded) poses.
REACH_MARGIN = 1e-6
# Arc length (m) back from an arm's end node within which the wrist's narrowing is sought (a
# hand is ~0.11 of the body height long, its end node about halfway along it).
HAND_REACH_M = 0.15
# Hand link (wrist to the end node) as a share of the arm's arc length (shoulder to end node),
# from the anthropometric segment lengths (upper arm 0.186 H, forearm 0.146 H, half hand
# 0.054 H; Winter 2009, Fig 4.1): 0.054 / (0.186 + 0.146 + 0.054).
HAND_SHARE = 0.14
_TRUNKS = ("rigid", "split", "thorax")
# Upper arm / forearm length ratio of humans (Winter 2009, Fig 4.1: 0.186 H / 0.146 H), and
# the range of ratios taken from the data as they are; outside it, the bend that would place
# the elbow was hardly ever seen.
ARM_RATIO = 0.186 / 0.146
ARM_RATIO_RANGE = (0.8, 1.6)
_WRISTS = ("none", "area", "fraction")
_MISSING_ARMS = ("model", "interpolate", "surface")
# Trunk joints between the pelvis and the neck, by their number, and their shares of the
# trunk path's arc length: the chest at its middle (where the split trunk's two frames
# meet, so no link crosses from one frame to the other), the spine and upper chest halfway
# to either end.
SPINE_NAMES = {1: ("chest",), 2: ("spine", "chest"), 3: ("spine", "chest", "upper_chest")}
_SPINE_SHARES = {1: (0.5,), 2: (0.25, 0.5), 3: (0.25, 0.5, 0.75)}
_HEADS = ("none", "narrowing")
# Arc length (m) back from the head's end node within which the neck's narrowing is sought (a
# head is ~0.13 of the body height tall; Winter 2009, Fig 4.1).
HEAD_REACH_M = 0.3
# Head joint's share of the neck-to-head-end link where no frame shows the narrowing.
HEAD_SHARE = 0.5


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


def _neighbours(n, edges):
    nb = [[] for _ in range(n)]
    for i, j in edges:
        nb[int(i)].append(int(j))
        nb[int(j)].append(int(i))
    return nb


def tree_paths(n, edges, source):
    """Parent of every node in a breadth-first tree from `source` (-1: source or unreached).

    Examples
    --------
    >>> tree_paths(3, np.array([[0, 1], [1, 2]]), 2).tolist()
    [1, 2, -1]
    """
    nb = _neighbours(n, np.asarray(edges, dtype=np.int64).reshape(-1, 2))
    parent = np.full(n, -1, dtype=np.int64)
    seen = np.zeros(n, dtype=bool)
    seen[source] = True
    queue = [int(source)]
    while queue:
        i = queue.pop(0)
        for m in nb[i]:
            if not seen[m]:
                seen[m] = True
                parent[m] = i
                queue.append(m)
    return parent


def _distances(n, edges, nodes=None):
    """All-pairs shortest path lengths and predecessors (edge lengths, or hops)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    if len(edges) == 0:
        dist = np.where(np.eye(n, dtype=bool), 0.0, np.inf)
        return dist, np.full((n, n), -9999, dtype=np.int64)
    w = (np.ones(len(edges)) if nodes is None else
         np.maximum(np.linalg.norm(nodes[edges[:, 0]] - nodes[edges[:, 1]], axis=1), _TINY))
    graph = coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, return_predecessors=True)
    return dist, pred.astype(np.int64)


def _shortest(pred, source, target):
    out = [int(target)]
    while out[-1] != source:
        p = int(pred[source, out[-1]])
        if p < 0:
            return None
        out.append(p)
    return out[::-1]


def branch_paths(n, edges, ends, *, nodes=None):
    """Node paths of the trunk and the branches of a graph from its labelled end nodes.

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : (e, 2) int64
        A connected graph (loops allowed: paths are shortest paths).
    ends : dict str -> int
        End node of ``head``, ``left_arm``, ``right_arm``, ``left_leg``,
        ``right_leg`` (all five needed).
    nodes : (n, 3) float64, optional
        Node positions: paths are then shortest in length, else in hops.

    Returns
    -------
    dict str -> (k,) int64 or None
        ``trunk``: from the pelvis node (where the legs meet the path to the
        head: least summed distance to both leg ends and the head end) to the
        neck node (likewise for the arms and the head); each branch from its
        anchor (pelvis node for legs, neck node otherwise) to its end. None
        when some end cannot be reached.

    Notes
    -----
    In a tree the least-sum node of three ends is the node on all three
    paths between them; in a graph with loops (arms touching the torso) it
    is the nearest thing to it.

    Examples
    --------
    >>> e = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    >>> p = branch_paths(7, e, {"head": 2, "left_arm": 3, "right_arm": 4, "left_leg": 5,
    ...                          "right_leg": 6})
    >>> p["trunk"].tolist(), p["left_leg"].tolist(), p["head"].tolist()
    ([0, 1], [0, 5], [1, 2])
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if nodes is not None:
        nodes = np.asarray(nodes, dtype=np.float64)
    dist, pred = _distances(n, edges, nodes)
    trio = {"low": ("left_leg", "right_leg", "head"), "high": ("left_arm", "right_arm", "head")}
    anchor = {}
    for key, names in trio.items():
        total = sum(dist[ends[b]] for b in names)
        if not np.isfinite(total.min()):
            return None
        anchor[key] = int(np.argmin(total))
    out = {"trunk": _shortest(pred, anchor["low"], anchor["high"])}
    for b in _FIVE:
        a = anchor["low"] if b.endswith("leg") else anchor["high"]
        out[b] = _shortest(pred, a, ends[b])
    if any(v is None for v in out.values()):
        return None
    return {k: np.array(v, dtype=np.int64) for k, v in out.items()}


def label_ends(nodes, edges, targets, *, max_distance=None):
    """Match a graph's end nodes to labelled target points (least total distance).

    Parameters
    ----------
    nodes : (m, 3) float64
    edges : (e, 2) int64
    targets : dict str -> (3,) float64
    max_distance : float, optional
        When given, any number of end nodes is matched (rectangular
        assignment) and pairs farther apart than this (m) are dropped.

    Returns
    -------
    dict str -> int or None
        End node of each target. Without `max_distance`: None unless the
        graph has exactly as many end nodes as there are targets; with it,
        the targets left unmatched are absent.

    Examples
    --------
    >>> label_ends(np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1], [1, 2]]),
    ...            {"a": np.array([2.1, 0, 0]), "b": np.array([-0.2, 0, 0])})
    {'a': 2, 'b': 0}
    >>> label_ends(np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1], [1, 2]]),
    ...            {"a": np.array([2.1, 0, 0]), "b": np.array([-0.2, 0, 0]),
    ...             "c": np.array([9.0, 0, 0])}, max_distance=0.5)
    {'a': 2, 'b': 0}
    """
    from scipy.optimize import linear_sum_assignment

    nodes = np.asarray(nodes, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    deg = np.bincount(edges.ravel(), minlength=len(nodes))
    ends = np.flatnonzero(deg == 1)
    names = list(targets)
    if max_distance is None and len(ends) != len(names):
        return None
    if len(ends) == 0 or len(names) == 0:
        return {}
    pts = np.array([targets[k] for k in names], dtype=np.float64)
    cost = np.linalg.norm(pts[:, None] - nodes[ends][None], axis=2)
    cost = np.where(np.isfinite(cost), cost, 1e12)
    rows, cols = linear_sum_assignment(cost)
    limit = np.inf if max_distance is None else max_distance
    return {names[r]: int(ends[c]) for r, c in zip(rows, cols) if cost[r, c] <= limit}


def _resample(polyline, step):
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    arc = np.r_[0.0, np.cumsum(seg)]
    if arc[-1] < _TINY:
        return polyline[:1].copy()
    s = np.linspace(0.0, arc[-1], max(2, int(np.ceil(arc[-1] / step)) + 1))
    return np.stack([np.interp(s, arc, polyline[:, k]) for k in range(3)], axis=1)


def _segment_costs(q):
    """cost[i, j]: summed squared distance of q[i..j] to the segment q[i] q[j] (i < j)."""
    n = len(q)
    d = q[None, :] - q[:, None]                                # (i, j, 3) segment vectors
    dd = np.maximum(np.sum(d * d, axis=2), _TINY ** 2)
    r = q[None, :] - q[:, None]                                # (i, k, 3) points from q[i]
    lam = np.clip(np.einsum("ikc,ijc->ikj", r, d) / dd[:, None, :], 0.0, 1.0)   # (i, k, j)
    dist2 = (np.sum(r * r, axis=2)[:, :, None] - 2 * lam * np.einsum("ikc,ijc->ikj", r, d)
             + lam ** 2 * dd[:, None, :])
    idx = np.arange(n)
    # Only points between the segment's ends count: i <= k <= j.
    inside = (idx[None, :, None] >= idx[:, None, None]) & (idx[None, :, None] <= idx[None, None, :])
    cost = np.sum(np.where(inside, np.maximum(dist2, 0.0), 0.0), axis=1)
    return np.where(idx[:, None] < idx[None, :], cost, np.inf)


def corners(polyline, n_links, *, step=RESAMPLE_M):
    """Best piecewise-linear approximation of a polyline by `n_links` straight links.

    Parameters
    ----------
    polyline : (k, 3) float64
        k >= 2 points, from the chain's root to its end.
    n_links : int
        >= 1.
    step : float
        Resampling spacing (m): the inner corners lie on the resampled polyline;
        coarser where it would give more than :data:`MAX_CORNER_SAMPLES` points.

    Returns
    -------
    (n_links + 1, 3) float64
        The first and last points of `polyline` and the inner corners.

    Notes
    -----
    Exact by dynamic programming over the resampled points: least summed
    squared distance of the points to the links. A rigid limb piece is a
    straight stretch of the medial axis; its ends are where the axis bends.

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [0.5, 0, 0], [1, 0, 0], [1, 0.5, 0], [1, 1, 0]])
    >>> np.round(corners(p, 2, step=0.1), 6).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    polyline = np.asarray(polyline, dtype=np.float64)
    if polyline.ndim != 2 or polyline.shape[1] != 3 or len(polyline) < 2:
        raise ValueError(f"polyline must be (k>=2, 3), not {polyline.shape}")
    if n_links < 1:
        raise ValueError(f"n_links must be >= 1, not {n_links}")
    q = _resample(polyline, max(step, _arc_length(polyline) / (MAX_CORNER_SAMPLES - 1)))
    n = len(q)
    if n < n_links + 1:
        s = np.linspace(0.0, 1.0, n_links + 1)
        return polyline[0] + s[:, None] * (polyline[-1] - polyline[0])
    cost = _segment_costs(q)
    best = np.full((n_links + 1, n), np.inf)
    back = np.zeros((n_links + 1, n), dtype=np.int64)
    best[0, 0] = 0.0
    for k in range(1, n_links + 1):
        total = best[k - 1][:, None] + cost                    # (i, j)
        back[k] = np.argmin(total, axis=0)
        best[k] = total[back[k], np.arange(n)]
    idx = [n - 1]
    for k in range(n_links, 0, -1):
        idx.append(int(back[k, idx[-1]]))
    return q[idx[::-1]]


def compass_walk(polyline, start, lengths):
    """Joints of fixed link lengths stepped along a polyline from a start point.

    Parameters
    ----------
    polyline : (k, 3) float64
        The branch from its root side to its end.
    start : (3,) float64
        The chain's root joint (near the polyline's start).
    lengths : (L,) float64
        Link lengths (> 0).

    Returns
    -------
    (L + 1, 3) float64
        `start`, then each joint the first point of the polyline (after the
        previous joint's foot on it) at its link's length from the previous
        joint; past the polyline's end the chain goes on straight towards
        the end point.

    Notes
    -----
    On a nearly straight limb the bends are invisible in one frame, so the
    joints are placed at the lengths measured where the limb bends (over the
    frames) and follow the medial axis between them: every link's end lies
    on the axis, the link inside the body.

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    >>> np.round(compass_walk(p, p[0], [1.0, 1.0]), 9).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    q = _resample(np.asarray(polyline, dtype=np.float64), WALK_STEP_M)
    x = np.asarray(start, dtype=np.float64)
    out = [x]
    lo = 0
    for length in np.asarray(lengths, dtype=np.float64):
        dist = np.linalg.norm(q[lo:] - x, axis=1)
        beyond = np.flatnonzero(dist >= length)
        if len(beyond) == 0:
            x = x + length * _unit(q[-1] - x)
            lo = len(q) - 1
        else:
            i = lo + int(beyond[0])
            if i == lo:
                x = x + length * _unit(q[i] - x)
            else:
                # The sphere about x crosses the sample step q[i-1] -> q[i]: solve for it.
                a, d = q[i - 1], q[i] - q[i - 1]
                r = a - x
                qa, qb, qc = d @ d, 2 * r @ d, r @ r - length ** 2
                t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * max(qa, _TINY))
                x = a + np.clip(t, 0.0, 1.0) * d
            lo = i
        out.append(x)
    return np.array(out)


def nearest_point_to_lines(points, directions, *, prior=None, weight=0.0):
    """Point of least summed squared distance to a set of lines.

    Parameters
    ----------
    points : (L, 3) float64
        A point on each line.
    directions : (L, 3) float64
        Each line's direction (normalised here; zero rows are left out).
    prior : (3,) float64, optional
        Point pulled towards with `weight` (per line): fixes the directions
        the lines leave free (parallel lines).
    weight : float

    Returns
    -------
    (3,) float64

    Notes
    -----
    Solves ``sum_l (I - d_l d_l^T)(x - a_l) + w L (x - prior) = 0``. A limb
    node sliding along its limb stays on the limb's axis line, so the point
    where the axis lines of all frames meet (in the trunk's frame) is the
    limb's centre of rotation whatever the sliding.

    Examples
    --------
    >>> a = np.array([[1.0, 0, 0], [0, 2, 0]]); d = np.array([[1.0, 0, 0], [0, 1, 0]])
    >>> np.round(nearest_point_to_lines(a, d), 9).tolist()
    [0.0, 0.0, 0.0]
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(directions, axis=1)
    ok = (norm > _TINY) & np.all(np.isfinite(points), axis=1) & np.isfinite(norm)
    d = directions[ok] / norm[ok, None]
    proj = np.eye(3)[None] - d[:, :, None] * d[:, None, :]
    a = proj.sum(axis=0)
    b = np.einsum("lij,lj->i", proj, points[ok])
    if prior is not None and weight > 0:
        w = weight * max(int(ok.sum()), 1)
        a = a + w * np.eye(3)
        b = b + w * np.asarray(prior, dtype=np.float64)
    return np.linalg.lstsq(a, b, rcond=None)[0]


def two_link_ik(root, target, upper, lower, hint):
    """Bend and end points of a two-link chain of fixed lengths reaching for a target.

    Parameters
    ----------
    root, target, hint : (F, 3) float64
        Chain root, wanted end, and a point the bend should be near.
    upper, lower : float
        Link lengths (> 0).

    Returns
    -------
    bend, end : (F, 3) float64
        ``|bend - root| = upper`` and ``|end - bend| = lower``; `end` is the
        target when it is within reach, else the nearest reachable point on
        the line from the root to it. The bend is the point of the circle of
        possible bends nearest to `hint`.

    Examples
    --------
    >>> b, e = two_link_ik(np.zeros((1, 3)), np.array([[1.0, 1, 0]]), 1.0, 1.0,
    ...                    np.array([[1.0, 0, 0]]))
    >>> np.round(b, 9).tolist(), np.round(e, 9).tolist()
    ([[1.0, 0.0, 0.0]], [[1.0, 1.0, 0.0]])
    """
    root = np.asarray(root, dtype=np.float64).reshape(-1, 3)
    target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    hint = np.asarray(hint, dtype=np.float64).reshape(-1, 3)
    if not (upper > 0 and lower > 0):
        raise ValueError(f"link lengths must be positive, got {upper}, {lower}")
    v = target - root
    dist = np.linalg.norm(v, axis=1)
    u = np.where(dist[:, None] > _TINY, v / np.maximum(dist, _TINY)[:, None], [0.0, -1.0, 0.0])
    lo = abs(upper - lower) * (1 + REACH_MARGIN) + _TINY
    hi = (upper + lower) * (1 - REACH_MARGIN)
    d = np.clip(dist, lo, hi)
    end = root + d[:, None] * u
    x = (upper ** 2 - lower ** 2 + d ** 2) / (2 * d)
    rho = np.sqrt(np.maximum(upper ** 2 - x ** 2, 0.0))
    centre = root + x[:, None] * u
    w = hint - centre
    w -= np.sum(w * u, axis=1, keepdims=True) * u
    wn = np.linalg.norm(w, axis=1)
    # A hint on the chain's axis leaves the bend free: take any perpendicular.
    helper = np.eye(3)[np.argmin(np.abs(u), axis=1)]
    alt = np.cross(u, helper)
    w = np.where(wn[:, None] > _TINY, w / np.maximum(wn, _TINY)[:, None],
                 alt / np.linalg.norm(alt, axis=1, keepdims=True))
    return centre + rho[:, None] * w, end


def trunk_frames(low, high, facing, *, lateral=None):
    """Orthonormal trunk frames: columns (left, up the trunk, forward).

    Parameters
    ----------
    low, high : (F, 3) float64
        Lower (pelvis) and upper (neck) trunk points.
    facing : (F, 3) float64
        Forward direction (projected perpendicular to the trunk here).
    lateral : (F, 3) float64, optional
        Left direction; when given it fixes the frame instead of `facing`
        (projected perpendicular to the trunk, forward is then ``left x up``):
        a thorax bent far forward points its up axis along the facing, but
        stays square to the pelvis's left.

    Returns
    -------
    (F, 3, 3) float64
        ``R[f] @ local + origin`` maps trunk coordinates to world.

    Examples
    --------
    >>> R = trunk_frames(np.zeros((1, 3)), np.array([[0.0, 2, 0]]), np.array([[0.0, 0, 1]]))
    >>> R[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    >>> R = trunk_frames(np.zeros((1, 3)), np.array([[0.0, 0, 2]]), np.array([[0.0, 0, 1]]),
    ...                  lateral=np.array([[1.0, 0, 0]]))
    >>> R[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    """
    y = np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)
    y /= np.maximum(np.linalg.norm(y, axis=1, keepdims=True), _TINY)
    if lateral is not None:
        x = np.asarray(lateral, dtype=np.float64)
        x = x - np.sum(x * y, axis=1, keepdims=True) * y
        x /= np.maximum(np.linalg.norm(x, axis=1, keepdims=True), _TINY)
        return np.stack([x, y, np.cross(x, y)], axis=2)
    z = np.asarray(facing, dtype=np.float64)
    z = z - np.sum(z * y, axis=1, keepdims=True) * y
    z /= np.maximum(np.linalg.norm(z, axis=1, keepdims=True), _TINY)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=2)


def wrist_arc(polyline, areas, *, reach=HAND_REACH_M):
    """Arc length back from an arm's end to its wrist, where the level sets narrow.

    Parameters
    ----------
    polyline : (k, 3) float64
        The arm's nodes from its root to its end node.
    areas : (k,) float64
        Each node's area share a(m) (Sec 2.1).
    reach : float
        Largest arc length (m) from the end searched.

    Returns
    -------
    float
        Arc length (m) from the end node to the wrist node; NaN when the
        areas within `reach` show no narrowing after a widening.

    Notes
    -----
    Going back from the end node the level sets widen over the hand, then
    narrow to the wrist and widen again over the forearm: the wrist is the
    first node, past the hand's widest one, whose area is below both of its
    neighbours' (a strict local minimum of a(m) along the branch).

    Examples
    --------
    >>> p = np.c_[np.arange(6.0) * 0.03, np.zeros((6, 2))]
    >>> round(wrist_arc(p, np.array([9.0, 8, 7, 5, 6, 2])), 9)
    0.06
    >>> bool(np.isnan(wrist_arc(p, np.arange(6.0)[::-1])))
    True
    """
    polyline = np.asarray(polyline, dtype=np.float64).reshape(-1, 3)
    areas = np.asarray(areas, dtype=np.float64).reshape(-1)
    if len(areas) != len(polyline):
        raise ValueError(f"{len(areas)} areas for {len(polyline)} polyline points")
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    back = np.r_[np.cumsum(seg[::-1])[::-1], 0.0]             # arc from each node to the end
    for i in range(len(areas) - 2, 0, -1):
        if back[i] > reach:
            break
        if areas[i] < areas[i - 1] and areas[i] < areas[i + 1]:
            return float(back[i])
    return float("nan")


def smooth_tracks(tracks, *, window, order=2):
    """Savitzky-Golay smoothing of tracks over frames (axis 0).

    Parameters
    ----------
    tracks : (F, ...) float64
    window : int
        Odd number of frames; < 3 (or more than F) returns a copy.
    order : int

    Returns
    -------
    (F, ...) float64

    Examples
    --------
    >>> t = np.arange(7.0)[:, None] ** 2
    >>> np.allclose(smooth_tracks(t, window=5), t)
    True
    """
    from scipy.signal import savgol_filter

    tracks = np.asarray(tracks, dtype=np.float64)
    window = int(window) - (1 - int(window) % 2)
    if window < 3 or window > len(tracks) or order >= window:
        return tracks.copy()
    return savgol_filter(tracks, window, order, axis=0, mode="interp")


def _interp_invalid(x, valid):
    """Fill the rows of invalid frames by linear interpolation over frame index."""
    if np.all(valid):
        return x
    idx = np.arange(len(x))
    flat = x.reshape(len(x), -1).copy()
    for c in range(flat.shape[1]):
        flat[~valid, c] = np.interp(idx[~valid], idx[valid], flat[valid, c])
    return flat.reshape(x.shape)


def _line_of(points):
    """Centroid and main direction of a set of points (direction from first to last)."""
    c = points.mean(axis=0)
    if len(points) < 2:
        return c, np.zeros(3)
    d = np.linalg.svd(points - c)[2][0]
    if d @ (points[-1] - points[0]) < 0:
        d = -d
    return c, d


def _to_local(rot, origin, world):
    return np.einsum("fji,fj->fi", rot, world - origin)


def _to_world(rot, origin, local):
    return np.einsum("fij,fj->fi", rot, np.broadcast_to(local, origin.shape)) + origin


def _arc_point(polyline, arc):
    """The point at arc length `arc` along a polyline (its end when shorter)."""
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    return np.stack([np.interp(min(arc, cum[-1]), cum, polyline[:, k]) for k in range(3)])


def _arc_length(polyline):
    return float(np.sum(np.linalg.norm(np.diff(polyline, axis=0), axis=1)))


def _is_five_tree(nodes, edges):
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = len(nodes)
    if n == 0 or len(edges) != n - 1:
        return False
    deg = np.bincount(edges.ravel(), minlength=n)
    return int(np.sum(deg == 1)) == 5 and bool(np.all(np.isfinite(_distances(n, edges)[0][0])))


def frame_branches(nodes, edges, targets, *, max_distance=None):
    """Trunk and branch polylines of one frame's graph from labelled end-points.

    Parameters
    ----------
    nodes : (m, 3) float64
    edges : (e, 2) int64
        Loops allowed.
    targets : (5, 3) float64
        End-points in the order head, left_arm, right_arm, left_leg, right_leg.
    max_distance : float, optional
        Largest distance (m) of an end node from its target; None: the graph
        must have exactly five end nodes.

    Returns
    -------
    dict str -> (k, 3) float64 or None
        ``trunk`` (pelvis node to neck node) and the branches whose end node
        was found; None when no trunk is found. A missing end (an arm
        touching the torso) is stood in for by the node nearest its target
        to find the trunk's nodes, its branch left out.

    Examples
    --------
    >>> nodes = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0], [-1, 1, 0], [1, 1, 0],
    ...                   [-1, -1, 0], [1, -1, 0]])
    >>> e = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    >>> sorted(frame_branches(nodes, e, nodes[[2, 3, 4, 5, 6]]))
    ['head', 'left_arm', 'left_leg', 'right_arm', 'right_leg', 'trunk']
    """
    nodes = np.asarray(nodes, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    targets = np.asarray(targets, dtype=np.float64)
    if len(nodes) == 0 or not np.all(np.isfinite(targets)):
        return None
    ends = label_ends(nodes, edges, dict(zip(_FIVE, targets)), max_distance=max_distance)
    if ends is None:
        return None
    full = dict(ends)
    for k, b in enumerate(_FIVE):
        if b not in full:
            full[b] = int(np.argmin(np.linalg.norm(nodes - targets[k], axis=1)))
    paths = branch_paths(len(nodes), edges, full, nodes=nodes)
    if paths is None:
        return None
    out = {"trunk": nodes[paths["trunk"]]}
    for b in ends:
        out[b] = nodes[paths[b]]
    return out


def facing_from_branches(low, high, lefts, rights, *, arc=LATERAL_ARC_M):
    """Forward direction per frame from the left-right spread of paired branches.

    Parameters
    ----------
    low, high : (F, 3) float64
        Pelvis and neck nodes.
    lefts, rights : sequence of (F,) lists of (k, 3) float64 or None
        Per pair (legs, arms) the left and right branch polylines per frame,
        each from its trunk anchor.
    arc : float
        Arc length (m) along each branch of the points compared.

    Returns
    -------
    (F, 3) float64
        Unit forward direction, ``left x up``; NaN rows where no pair is known.

    Notes
    -----
    The subject need not travel (a dance): the hips and shoulders lie left
    and right of the trunk whatever the motion, and the labels say which is
    left.

    Examples
    --------
    >>> low, high = np.zeros((1, 3)), np.array([[0.0, 1, 0]])
    >>> left = [[np.array([[0.0, 0, 0], [1, 0, 0]])]]; right = [[np.array([[0.0, 0, 0], [-1, 0, 0]])]]
    >>> np.round(facing_from_branches(low, high, left, right), 9).tolist()
    [[0.0, 0.0, 1.0]]
    """
    low = np.asarray(low, dtype=np.float64)
    up = _unit(np.asarray(high, dtype=np.float64) - low)
    lateral = np.zeros_like(low)
    for lp, rp in zip(lefts, rights):
        for f in range(len(low)):
            if lp[f] is None or rp[f] is None:
                continue
            d = _arc_point(lp[f], arc) - _arc_point(rp[f], arc)
            d = d - (d @ up[f]) * up[f]
            n = np.linalg.norm(d)
            if n > _TINY:
                lateral[f] += d / n
    forward = np.cross(lateral, up)
    n = np.linalg.norm(forward, axis=1, keepdims=True)
    return np.where(n > _TINY, forward / np.maximum(n, _TINY), np.nan)


def chain_structure(graphs, end_targets, facing=None, *, fallback=None, smooth_window=0,
                    n_links=None, placement="compass", label_distance=LABEL_DISTANCE_M,
                    trunk="rigid", wrist="none", refine=False, symmetric=False,
                    arm_split=False, missing_arm="model", spine_joints=1, head="none",
                    surfaces=None, end_weight=RefineWeights.ends):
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
    missing_arm : {"model", "interpolate", "surface"}
        An arm the frame's own graph does not show (touching the torso):
        read off the deformed model (`fallback`), or its joints interpolated
        in time from the frames that show it; ``"surface"``: interpolated,
        then, where the nearest frames that show it have it hanging
        (:func:`reebkin.kin.sidearm.is_hanging`), fitted to its centre line
        traced down the side of the frame's surface
        (:func:`reebkin.kin.sidearm.side_arm`); needs `surfaces` and
        `refine`.
    spine_joints : {1, 2, 3}
        Trunk joints between the pelvis and the neck (:data:`SPINE_NAMES`):
        ``chest`` at the middle of the trunk path (arc length), ``spine`` a
        quarter of the way up it, ``upper_chest`` three quarters; 1: the
        chest; 2: spine and chest; 3: all three. The shoulders hang from
        the last of them.
    head : {"none", "narrowing"}
        ``"none"``: the head is one link from the neck to ``head_end``;
        ``"narrowing"``: a ``head`` joint splits it where the level sets of
        the head branch narrow (the neck; :func:`wrist_arc` within
        :data:`HEAD_REACH_M` of the head's end node, median over the frames;
        :data:`HEAD_SHARE` of the link where no frame shows it).
    refine : bool
        Move each frame's joints together onto its branch polylines
        (:func:`reebkin.kin.refine.refine_frame`), keeping the link lengths
        and the shapes of the pelvis (hips, chest) and thorax (neck,
        shoulders), then smooth them in time (`smooth_window`) and restore
        the exact lengths.
    surfaces : sequence of (n_f, 3) float64, optional
        Per frame the body's surface vertices, for ``missing_arm="surface"``.
    end_weight : float
        With `refine`: the weight of a branch's end node against one branch
        point (:attr:`reebkin.kin.refine.RefineWeights.ends`).

    Returns
    -------
    ChainStructure
        Joints ``pelvis``, the spine joints, ``neck``, (``head``,) ``head_end``
        and per limb its root joint, bends and end (arms: ``<side>_shoulder, _elbow, _wrist, <side>_arm_end``;
        legs: ``<side>_hip, _knee, _ankle, <side>_leg_end``; fewer with fewer
        links; with a `wrist`, arms of n links get ``<side>_wrist`` (or
        ``_hand`` after a third link) before the end), at most 25.

    Notes
    -----
    A five-ended graph is labelled after the deformed model's end-points and
    its neighbouring frames' labels together (:data:`NEIGHBOUR_LABEL_WEIGHT`),
    which keeps the labels through the model's drift at an interval's far
    end. Each branch of each frame comes from the frame's own graph when its end
    node is found there (:func:`frame_branches`), else from the deformed
    model (Sec 2.4: the model keeps the five branches through osculations),
    else it is interpolated in time from the frames that have it; with
    ``missing_arm="surface"`` a lost arm that hangs where it is last and next
    seen is traced on the frame's surface instead, once the frame's first
    fit has placed its shoulders (Sec 2.4's osculation, read off the hull).
    Trunk frame per frame: origin halfway between the pelvis node (where the
    legs meet the path to the head) and the neck node (where the arms meet
    it), up along them, forward from `facing`; in a frame that lost an arm on
    the torso the neck node is the head branch's usual path length below the
    head end, and the arms' labels are swapped first when their left-right
    spread disagrees with the legs' in most frames. The fixed places below are
    learnt from the frames that show both arms. Hips and shoulders: fixed in
    the trunk frame at the point nearest to the lines of the limb's first
    straight piece over all frames (:func:`nearest_point_to_lines`), pulled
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
    link (two with a head joint) from the neck towards the head end node.
    Lengths are thus exactly constant. The paper's conclusion asks
    for links kept inside the body: the corners lie on the medial axis.

    References
    ----------
    Sec 2.4, 2.5 and 4 of the paper.
    """
    for option, value, allowed in (("placement", placement, _PLACEMENTS), ("trunk", trunk, _TRUNKS),
                                   ("wrist", wrist, _WRISTS),
                                   ("missing_arm", missing_arm, _MISSING_ARMS),
                                   ("spine_joints", spine_joints, tuple(SPINE_NAMES)),
                                   ("head", head, _HEADS)):
        if value not in allowed:
            raise ValueError(f"{option} must be one of {allowed}, not {value!r}")
    spine_names = SPINE_NAMES[spine_joints]
    spine_share = _SPINE_SHARES[spine_joints]
    n_links = dict(LIMB_LINKS if n_links is None else n_links)
    for b in _LIMBS:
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
    if missing_arm == "surface" and (surfaces is None or len(surfaces) != n_frames
                                     or not refine):
        raise ValueError(f"missing_arm='surface' needs refine=True and the surfaces of all "
                         f"{n_frames} frames, not "
                         f"{'none' if surfaces is None else len(surfaces)}")
    notes = []
    end_targets, relabelled = _neighbour_labels(graphs, end_targets, label_distance)
    if relabelled:
        notes.append(f"{len(relabelled)} frame(s) labelled after their neighbours rather than the "
                     f"deformed model: {', '.join(map(str, relabelled))}")
    agree, disagree = _chirality_votes(graphs, end_targets)
    if disagree > agree:
        end_targets = end_targets[:, [0, 2, 1, 3, 4]]
        notes.append(f"arms' left and right swapped to agree with the legs': their left-right "
                     f"spreads disagreed in {disagree} of {agree + disagree} five-ended frame(s)")
    valid = np.zeros(n_frames, dtype=bool)
    have = {b: np.zeros(n_frames, dtype=bool) for b in ("trunk",) + _FIVE}
    from_model = {b: 0 for b in ("trunk",) + _FIVE}
    low, high = np.zeros((n_frames, 3)), np.zeros((n_frames, 3))
    on_trunk = np.zeros((n_frames, spine_joints, 3))      # the spine joints' path points
    halves = np.zeros((n_frames, 2, 3))          # axis of the trunk path's lower, upper half
    polylines = [dict() for _ in range(n_frames)]
    hand_arcs = {b: [] for b in ("left_arm", "right_arm")}
    head_arcs = []
    shows_arms = np.zeros(n_frames, dtype=bool)   # own trunk, head and both arms
    lost_arm, head_paths = [None] * n_frames, []
    own_ends = np.full((n_frames, 5, 3), np.nan)
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        # A five-ended tree labels itself by the count; any other graph only where its ends
        # lie near the model's, each branch checked against the model's.
        own = frame_branches(nodes, edges, end_targets[f]) if _is_five_tree(nodes, edges) else None
        tree = own is not None
        if own is None:
            own = frame_branches(nodes, edges, end_targets[f], max_distance=label_distance) or {}
        model = {}
        if fallback is not None and len(own) < 6:
            model = frame_branches(*fallback[f], end_targets[f]) or {}
        for b in ("trunk",) + _FIVE:
            poly = own.get(b)
            if (not tree and b != "trunk" and poly is not None and b in model
                    and not BRANCH_RATIO[0] <= _arc_length(poly) / max(_arc_length(model[b]), _TINY)
                    <= BRANCH_RATIO[1]):
                poly = None           # a short cut through a loop, not the limb
            if poly is None and b in model and not (missing_arm != "model"
                                                    and b.endswith("arm")):
                poly = model[b]
                from_model[b] += 1
            if poly is not None:
                polylines[f][b] = poly
                have[b][f] = True
                if b != "trunk" and poly is own.get(b):
                    own_ends[f, _FIVE.index(b)] = poly[-1]
        valid[f] = len(own) == 6 and all(b in polylines[f] and b in own for b in _FIVE)
        if wrist == "area":
            if len(graph) < 3:
                raise ValueError("wrist='area' needs each graph's node areas (nodes, edges, areas)")
            for b in hand_arcs:
                if b in own and polylines[f].get(b) is own[b]:
                    hand_arcs[b].append(_own_wrist_arc(own[b], nodes, graph[2]))
        if head == "narrowing":
            if len(graph) < 3:
                raise ValueError("head='narrowing' needs each graph's node areas (nodes, edges, areas)")
            if "head" in own and polylines[f].get("head") is own["head"]:
                head_arcs.append(_own_wrist_arc(own["head"], nodes, graph[2], reach=HEAD_REACH_M))
        if "head" in own and polylines[f].get("trunk") is own.get("trunk"):
            shows_arms[f] = "left_arm" in own and "right_arm" in own
            if not shows_arms[f]:
                lost_arm[f] = np.vstack([own["trunk"], own["head"][1:]])
            else:
                head_paths.append(_arc_length(own["head"]))
    # An arm lost on the torso leaves no junction where it leaves the trunk: the neck node
    # found with its stand-in lies wherever the hand does, often at the waist. Such a
    # frame's neck node is put the head branch's usual path length (over the frames that
    # show both arms) below its head end instead.
    for f, path in enumerate(lost_arm):
        if path is not None and head_paths:
            keep = _arc_length(path) - float(np.median(head_paths))
            if keep > RESAMPLE_M:
                polylines[f]["trunk"] = _cut(path, keep)
    for f in np.flatnonzero(have["trunk"]):
        spine = polylines[f]["trunk"]
        low[f], high[f] = spine[0], spine[-1]
        on_trunk[f] = [_arc_point(spine, a * _arc_length(spine)) for a in spine_share]
        halves[f] = _half_axes(spine)
    if not np.any(have["trunk"]) or not all(np.any(have[b]) for b in _FIVE):
        raise ReebkinError("no frame's own Reeb graph (nor the deformed model) shows the trunk "
                           "and all five branches; use another integrate.chain_level, or "
                           "method 'paper'")
    if not np.all(valid):
        notes.append(f"{int((~valid).sum())} frame(s) without all five branches in their own "
                     "graph: " + ", ".join(f"{b} {n} from the model" for b, n in
                                          from_model.items() if n) + "; the rest interpolated")
    tv = have["trunk"]
    low, high, on_trunk, halves = (_interp_invalid(x, tv) for x in (low, high, on_trunk, halves))
    if facing is None:
        pairs = (("left_leg", "right_leg"), ("left_arm", "right_arm"))
        facing = facing_from_branches(
            low, high, [[polylines[f].get(lb) for f in range(n_frames)] for lb, _ in pairs],
            [[polylines[f].get(rb) for f in range(n_frames)] for _, rb in pairs])
        known = np.all(np.isfinite(facing), axis=1)
        if not np.any(known):
            raise ReebkinError("no frame shows both legs or both arms: the body's facing is "
                               "unknown; use method 'paper'")
        facing = _unit(_interp_invalid(facing, known))
        if smooth_window:
            facing = _unit(smooth_tracks(facing, window=smooth_window))
    if smooth_window:
        low, high, on_trunk, halves = (smooth_tracks(x, window=smooth_window)
                                       for x in (low, high, on_trunk, halves))
    chest_at = spine_names.index("chest")
    mid_trunk = on_trunk[:, chest_at]              # the chest sits at the trunk path's middle
    if trunk == "split":
        rot_low = trunk_frames(mid_trunk - halves[:, 0], mid_trunk, facing)
        org_low = mid_trunk
    else:
        rot_low = trunk_frames(low, high, facing)
        org_low = 0.5 * (low + high)
    # The trunk path's middle is fixed in the pelvis frame and is the thorax frame's origin:
    # the trunk links keep their lengths.
    # The fixed places in the trunk frame (spine joints, neck, limb roots) are learnt
    # from the frames whose own graph shows both arms, when there are a few: elsewhere
    # the neck node, and with it the trunk frame, is an estimate.
    fit = tv & shows_arms if np.count_nonzero(tv & shows_arms) >= MIN_FIT_FRAMES else tv
    middle_local = np.median(_to_local(rot_low, org_low, mid_trunk)[fit], axis=0)
    middle = _to_world(rot_low, org_low, middle_local)
    if trunk == "rigid":
        rot_high, org_high = rot_low, org_low
    else:
        rot_high = trunk_frames(middle, middle + halves[:, 1], facing, lateral=rot_low[:, :, 0])
        org_high = middle
    frame_of = {b: (rot_low, org_low) if b.endswith("leg") else (rot_high, org_high)
                for b in _LIMBS}
    # Each spine joint is fixed in the frame of its half of the trunk.
    spine_tracks = []
    for k, share in enumerate(spine_share):
        if k == chest_at:
            spine_tracks.append(middle)
            continue
        rot, origin = (rot_low, org_low) if share < 0.5 else (rot_high, org_high)
        local = np.median(_to_local(rot, origin, on_trunk[:, k])[fit], axis=0)
        spine_tracks.append(_to_world(rot, origin, local))
    ok = np.flatnonzero(fit)
    # Pass 1: the limb's first straight piece per frame, from its first own node.
    roots = {}
    for b in _LIMBS:
        rot, origin = frame_of[b]
        pts, dirs, firsts = [], [], []
        for f in np.flatnonzero(have[b] & fit):
            poly = polylines[f][b][1:]
            if len(poly) < 2:
                continue
            firsts.append(rot[f].T @ (poly[0] - origin[f]))
            cs = corners(poly, n_links[b])
            q = _resample(poly, RESAMPLE_M)
            near = int(np.argmin(np.linalg.norm(q - cs[1], axis=1)))
            c, d = _line_of(q[:max(near + 1, 2)])
            pts.append(rot[f].T @ (c - origin[f]))
            dirs.append(rot[f].T @ d)
        anchor = low if b.endswith("leg") else high
        level = np.median(_to_local(rot, origin, anchor)[ok, 1])
        pts, dirs = np.array(pts).reshape(-1, 3), np.array(dirs).reshape(-1, 3)
        if len(pts) == 0:
            raise ReebkinError(f"chains: branch {b} has no usable polyline in any frame; use "
                               "another integrate.chain_level, or method 'paper'")
        # Prior: where the mean proximal line crosses the anchor node's trunk level. A limb held
        # out (its lines run more across than up the trunk) or swung every way (they hardly
        # agree) leaves that crossing, and its own place along them, to chance: there the prior
        # takes the lateral and forward place of the limb's first node past the anchor (where
        # its level sets leave the trunk's).
        c0, d0 = pts.mean(axis=0), dirs.mean(axis=0)
        if not (abs(d0[1]) > np.hypot(d0[0], d0[2]) and np.linalg.norm(d0) > LINE_COHERENCE):
            first = np.median(np.array(firsts), axis=0)
            prior = np.array([first[0], level, first[2]])
        else:
            prior = c0 + (level - c0[1]) / d0[1] * d0
        roots[b] = nearest_point_to_lines(pts, dirs, prior=prior,
                                          weight=LINE_PRIOR_WEIGHT[b.split("_")[1]])
    if symmetric:
        # Mirror pairs about the trunk frame's sagittal plane (x is the left axis).
        mirror = np.array([-1.0, 1.0, 1.0])
        for lb, rb in (("left_arm", "right_arm"), ("left_leg", "right_leg")):
            mean = 0.5 * (roots[lb] + mirror * roots[rb])
            roots[lb], roots[rb] = mean, mirror * mean
    neck_local = np.median(_to_local(rot_high, org_high, high)[ok], axis=0)
    pelvis_local = 0.5 * (roots["left_leg"] + roots["right_leg"])
    root_world = {b: _to_world(*frame_of[b], roots[b]) for b in _LIMBS}
    # Pass 2: corners of each limb from its root joint; per-frame free joints.
    free, polys = {}, {}
    for b in _LIMBS:
        track = np.full((n_frames, n_links[b] + 1, 3), np.nan)
        polys[b] = [None] * n_frames
        for f in np.flatnonzero(have[b]):
            polys[b][f] = np.vstack([root_world[b][f], polylines[f][b][1:]])
            track[f] = corners(polys[b][f], n_links[b])
        track[:, 0] = root_world[b]
        free[b] = _interp_invalid(track, have[b])
    hv = have["head"]
    head_end = _interp_invalid(np.array([polylines[f]["head"][-1] if hv[f] else np.zeros(3)
                                         for f in range(n_frames)]), hv)
    if smooth_window:
        head_end = smooth_tracks(head_end, window=smooth_window)
    names = ["pelvis", *spine_names, "neck"]
    branches = ["trunk"] * len(names)
    parents = list(range(-1, len(names) - 1))
    pelvis = _to_world(rot_low, org_low, pelvis_local)
    neck = _to_world(rot_high, org_high, neck_local)
    head_len = float(np.median(np.linalg.norm(head_end[hv] - neck[hv], axis=1)))
    head_dir = _unit(head_end - neck)
    tracks = [pelvis, *spine_tracks, neck]
    if head == "narrowing":
        found = np.asarray(head_arcs, dtype=np.float64)
        found = found[np.isfinite(found)]
        top = float(np.median(found)) if len(found) else (1.0 - HEAD_SHARE) * head_len
        top = min(max(top, _TINY), head_len - _TINY)
        notes.append(f"head joint {1000 * top:.0f} mm below the head end "
                     f"({len(found)} frame(s) show the narrowing)")
        names.append("head")
        branches.append("head")
        parents.append(len(names) - 2)
        tracks.append(neck + (head_len - top) * head_dir)
    names.append("head_end")
    branches.append("head")
    parents.append(len(names) - 2)
    tracks.append(neck + head_len * head_dir)
    shoulder_parent = len(spine_names)
    chains = {}
    for b in _LIMBS:
        kind = b.split("_")[1]
        labels = _LIMB_NAMES[kind]
        fr = free[b]
        if kind == "arm" and wrist != "none":
            hand, length, fr = _hand_link(fr, polys[b], have[b], n_links[b],
                                          hand_arcs.get(b, []), wrist)
            labels = ("shoulder", "elbow")[:len(length) - 1] + ("wrist",)
            notes.append(f"{b}: hand link {1000 * hand:.0f} mm ({wrist})")
        else:
            length = _pooled_lengths([polys[b][f] for f in np.flatnonzero(have[b])], n_links[b])
        if arm_split and kind == "arm" and len(length) >= 2:
            ratio = length[0] / max(length[1], _TINY)
            if not ARM_RATIO_RANGE[0] <= ratio <= ARM_RATIO_RANGE[1]:
                total = length[0] + length[1]
                length = np.r_[total * ARM_RATIO / (1.0 + ARM_RATIO), total / (1.0 + ARM_RATIO),
                               length[2:]]
                notes.append(f"{b}: upper arm / forearm {ratio:.2f} outside {ARM_RATIO_RANGE}; "
                             f"split {ARM_RATIO:.2f}")
        chains[b] = [labels, fr, length]
    if symmetric:
        for lb, rb in (("left_arm", "right_arm"), ("left_leg", "right_leg")):
            if len(chains[lb][2]) == len(chains[rb][2]):
                mean = 0.5 * (chains[lb][2] + chains[rb][2])
                chains[lb][2], chains[rb][2] = mean, mean.copy()
    for b in _LIMBS:
        side, kind = b.split("_")
        labels, fr, length = chains[b]
        if placement == "ik":
            joints = _ik_chain(fr, length)
        else:
            joints = np.array([compass_walk(polys[b][f], fr[f, 0], length) if have[b][f]
                               else np.full((len(length) + 1, 3), np.nan)
                               for f in range(n_frames)])
            joints = _interp_invalid(joints, have[b])
        if smooth_window:
            joints = _rechain(smooth_tracks(joints, window=smooth_window), fr[:, 0], length)
        parent = 0 if kind == "leg" else shoulder_parent
        for k in range(joints.shape[1]):
            names.append(f"{side}_{labels[k]}" if k < joints.shape[1] - 1 else f"{side}_{kind}_end")
            branches.append(b)
            parents.append(parent)
            parent = len(names) - 1
            tracks.append(joints[:, k])
    positions = np.stack(tracks, axis=1)
    parents = np.array(parents, dtype=np.int64)
    if refine:
        positions, traced = _refine(positions, parents, names, branches, polylines, have,
                                    smooth_window, spine_names,
                                    surfaces=surfaces if missing_arm == "surface" else None,
                                    weights=RefineWeights(ends=end_weight))
        for b, count in traced.items():
            notes.append(f"{b}: {count} of {int((~have[b]).sum())} frame(s) without it traced "
                         "on the surface")
    lengths = _median_lengths(positions, parents)
    for note in notes:
        log.info("chains: %s", note)
    return ChainStructure(names=tuple(names), branches=tuple(branches), parents=parents,
                          positions=positions, lengths=lengths, valid=valid, notes=tuple(notes),
                          own_ends=own_ends)


def _chirality_votes(graphs, end_targets):
    """Five-ended frames whose arms' left-right spread agrees, and disagrees, with the legs'.

    The arms and the legs are labelled left and right each pair on its own
    (by the facing of :func:`reebkin.kin.cluster.label_branches`); where that
    facing is poor (a dancer who turns or hardly travels) one pair can come
    out mirrored, and a body whose left arm is on its right leg's side has
    no consistent trunk frame. Near the trunk, shoulders and hips lie left
    and right of it whatever the limbs do, so the spreads at
    :data:`LATERAL_ARC_M` along the branches tell.
    """
    agree = disagree = 0
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        if not (np.all(np.isfinite(end_targets[f])) and _is_five_tree(nodes, edges)):
            continue
        own = frame_branches(nodes, edges, end_targets[f])
        if own is None or len(own) < 6:
            continue
        up = _unit(own["trunk"][-1] - own["trunk"][0])
        spread = []
        for lb, rb in (("left_leg", "right_leg"), ("left_arm", "right_arm")):
            d = _arc_point(own[lb], LATERAL_ARC_M) - _arc_point(own[rb], LATERAL_ARC_M)
            spread.append(d - (d @ up) * up)
        dot = float(spread[0] @ spread[1])
        agree += dot > 0
        disagree += dot < 0
    return agree, disagree


def _neighbour_labels(graphs, end_targets, label_distance):
    """End targets of the five-ended graphs relabelled with their neighbouring frames.

    Each five-ended tree's end nodes are first matched to the deformed
    model's end-points (:func:`label_ends`), any other graph's within
    `label_distance`. Then, pass after pass, every five-ended tree is matched
    again (least total cost) with the cost of an end node for a label being
    its distance to the model's end-point plus, weighted by
    :data:`NEIGHBOUR_LABEL_WEIGHT`, its distances to the previous and next
    frames' end nodes of that label. Returns the targets (a relabelled tree's
    own end nodes, so that :func:`frame_branches` finds its labels again) and
    the frames whose labels changed.
    """
    from scipy.optimize import linear_sum_assignment

    n = len(graphs)
    ends, labelled = [None] * n, [None] * n
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        if not np.all(np.isfinite(end_targets[f])):
            continue
        tree = _is_five_tree(nodes, edges)
        lab = label_ends(nodes, edges, dict(zip(_FIVE, end_targets[f])),
                         max_distance=None if tree else label_distance)
        labelled[f] = np.array([nodes[lab[b]] if b in lab else np.full(3, np.nan) for b in _FIVE])
        if tree:
            ends[f] = labelled[f]         # a tree's five ends, each matched to a label
    first = list(labelled)
    for _ in range(_LABEL_PASSES):
        current, changed = list(labelled), False
        for f in (f for f in range(n) if ends[f] is not None):
            cost = np.linalg.norm(end_targets[f][:, None] - ends[f][None], axis=2)
            for g in (f - 1, f + 1):
                if 0 <= g < n and current[g] is not None:
                    d = np.linalg.norm(current[g][:, None] - ends[f][None], axis=2)
                    cost = cost + NEIGHBOUR_LABEL_WEIGHT * np.where(np.isfinite(d), d, 0.0)
            rows, cols = linear_sum_assignment(cost)
            new = ends[f][cols[np.argsort(rows)]]
            changed |= not np.array_equal(new, labelled[f])
            labelled[f] = new
        if not changed:
            break
    targets = np.array(end_targets, dtype=np.float64)
    relabelled = []
    for f in (f for f in range(n) if ends[f] is not None):
        if not np.array_equal(labelled[f], first[f]):
            targets[f] = labelled[f]
            relabelled.append(f)
    return targets, relabelled


def _refine(positions, parents, names, branches, polylines, have, smooth_window, spine_names,
            *, surfaces=None, weights=None):
    """Every frame's joints fitted to its polylines (:mod:`reebkin.kin.refine`), smoothed.

    The pelvis (with the first spine joint and the hips) and the thorax (the
    last spine joint, neck and shoulders) keep their shapes; the spine bends
    at the joints between them. A frame without either arm (interpolated
    there, or missing) is fitted to its head, legs and the arm it shows. With
    `surfaces`, a frame whose missing arm hangs in the nearest frames that
    show it is fitted again with that arm's centre line on the surface's
    side (:func:`_side_arms`). Returns the joints and, per arm, the number
    of frames so traced (empty without `surfaces`).
    """
    index = {n: j for j, n in enumerate(names)}
    lengths = _median_lengths(positions, parents)
    rigid = []
    for group in (("pelvis", spine_names[0], "left_hip", "right_hip"),
                  (spine_names[-1], "neck", "left_shoulder", "right_shoulder")):
        members = [index[n] for n in group if n in index]
        for i, a in enumerate(members):
            for b in members[i + 1:]:
                d = np.linalg.norm(positions[:, a] - positions[:, b], axis=1)
                rigid.append((a, b, float(np.median(d))))
    # A limb's root hangs from the trunk by a link inside the body: no branch point lies on it.
    roots = {j for j, n in enumerate(names) if n.endswith(("_shoulder", "_hip"))}
    bones = {"trunk": [index[n] for n in (*spine_names, "neck")]}
    for b in _FIVE:
        bones[b] = [j for j, br in enumerate(branches) if br == b and j not in roots]
    out = positions.copy()
    fitted = []
    for f in range(len(positions)):
        points, ends = {}, {}
        # An arm lying on the torso merges with its level sets and pulls their centroids aside:
        # a frame that lacks an arm has a trunk path drawn towards it, not along the spine.
        lost_arm = not have["left_arm"][f] or not have["right_arm"][f]
        for b in ("trunk",) + _FIVE:
            if not have[b][f] or b not in polylines[f] or (b == "trunk" and lost_arm):
                continue
            poly = polylines[f][b]
            # A limb's polyline starts at its trunk anchor node, inside the torso.
            body = poly if b in ("trunk", "head") else poly[1:]
            if len(body) >= 2:
                points[b] = _resample(body, RESAMPLE_M)
            if b != "trunk":
                ends[max(bones[b])] = poly[-1]
        out[f] = refine_frame(positions[f], parents, lengths, branch_points=points, bones=bones,
                              end_points=ends, rigid_pairs=rigid, weights=weights)
        fitted.append((points, ends))
    traced = {}
    if surfaces is not None:
        traced = _side_arms(out, fitted, surfaces, names, branches, parents, lengths, have, bones,
                            rigid, weights)
    if smooth_window:
        out = smooth_tracks(out, window=smooth_window)
    return impose_lengths(out, parents, lengths), traced


def _side_arms(out, fitted, surfaces, names, branches, parents, lengths, have, bones, rigid,
               weights):
    """Frames with a hanging arm the graph lost, fitted again with it on the surface (in place).

    `fitted` holds each frame's branch points and end points of the first
    fit. The trunk frame (up from the pelvis to the neck, left from the right
    to the left shoulder, square to it; :func:`trunk_frames`) and the
    shoulders come from that fit; the arm's joints start stepped along the traced centre line.
    Returns per arm the number of frames traced.
    """
    index = {n: j for j, n in enumerate(names)}
    ls, rs, neck, pelvis = (index[n] for n in ("left_shoulder", "right_shoulder", "neck",
                                               "pelvis"))
    arms = {b: [j for j, br in enumerate(branches) if br == b] for b in ("left_arm", "right_arm")}
    shown = {b: np.flatnonzero(have[b]) for b in arms}
    first = out.copy()          # the refits below must not change which arms hang
    traced = {b: 0 for b in arms}
    rotations = trunk_frames(first[:, pelvis], first[:, neck], None,
                             lateral=first[:, ls] - first[:, rs])
    for f in range(len(out)):
        points, ends = dict(fitted[f][0]), fitted[f][1]
        start = out[f].copy()
        found = False
        for b, arm in arms.items():
            if have[b][f]:
                continue
            before, after = shown[b][shown[b] < f], shown[b][shown[b] > f]
            near = [g[k] for g, k in ((before, -1), (after, 0)) if len(g)]
            if not near or not all(is_hanging(first[g, arm[0]], first[g, arm[-1]], rotations[g])
                                   for g in near):
                continue
            reach = float(np.sum(lengths[arm[1:]]))
            line = side_arm(surfaces[f], rotations[f], start[arm[0]],
                            side=b.split("_")[0], reach=reach)
            if len(line) == 0:
                continue
            points[b] = _resample(line[1:], RESAMPLE_M)
            start[arm] = compass_walk(line, start[arm[0]], lengths[arm[1:]])
            traced[b] += 1
            found = True
        if found:
            out[f] = refine_frame(start, parents, lengths, branch_points=points, bones=bones,
                                  end_points=ends, rigid_pairs=rigid, weights=weights)
    return {b: n for b, n in traced.items() if not np.all(have[b])}


def _median_lengths(positions, parents):
    """(J,) median link length to each joint's parent over the frames (0 for the root)."""
    out = np.zeros(len(parents))
    for j in np.flatnonzero(parents >= 0):
        out[j] = float(np.median(np.linalg.norm(positions[:, j] - positions[:, parents[j]],
                                                axis=1)))
    return out


def _own_wrist_arc(polyline, nodes, areas, *, reach=HAND_REACH_M):
    """:func:`wrist_arc` of a branch polyline made of a graph's nodes."""
    idx = np.argmin(np.linalg.norm(polyline[:, None] - nodes[None], axis=2), axis=1)
    return wrist_arc(polyline, np.asarray(areas, dtype=np.float64)[idx], reach=reach)


def _half_axes(spine):
    """(2, 3) main directions (upwards) of the lower and upper halves of a trunk path."""
    q = _resample(spine, RESAMPLE_M) if len(spine) > 1 else spine
    if len(q) < 3:
        d = _unit(spine[-1] - spine[0])
        return np.stack([d, d])
    half = len(q) // 2
    return np.stack([_line_of(q[:half + 1])[1], _line_of(q[half:])[1]])


def _cut(polyline, arc):
    """The polyline from its start up to arc length `arc`."""
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    keep = polyline[cum < arc]
    return np.vstack([keep, _arc_point(polyline, arc)])


def _hand_link(free, polys, have, n_links, arcs, wrist):
    """Arm chain with a hand link: (hand length, link lengths, per-frame corners with the end).

    The arm proper (root to wrist, `n_links` links) is each frame's polyline
    cut at the wrist, the wrist sitting the hand's median arc length before
    the end node; its link lengths come from :func:`_pooled_lengths` over
    those cut polylines, its per-frame corners from :func:`corners`.
    """
    total = np.array([_arc_length(polys[f]) for f in np.flatnonzero(have)])
    found = np.asarray(arcs, dtype=np.float64)
    found = found[np.isfinite(found)]
    hand_arc = float(np.median(found)) if wrist == "area" and len(found) else \
        HAND_SHARE * float(np.median(total))
    track = np.full((len(free), n_links + 2, 3), np.nan)
    arms = []
    for f in np.flatnonzero(have):
        poly = polys[f]
        arms.append(_cut(poly, max(_arc_length(poly) - hand_arc, _TINY)))
        track[f, :-1] = corners(arms[-1], n_links) if len(arms[-1]) > 1 else arms[-1][0]
        track[f, -1] = poly[-1]
    track = _interp_invalid(track, have)
    arm_lengths = _pooled_lengths(arms, n_links)
    hand = float(np.median(np.linalg.norm(track[have, -1] - track[have, -2], axis=1)))
    return hand, np.r_[arm_lengths, max(hand, _TINY)], track


def _pooled_lengths(polylines, n_links):
    """Link lengths of a limb from inner corners at arc-length shares common to all frames.

    Parameters
    ----------
    polylines : sequence of (k_f, 3) float64
        Per frame the limb's polyline from its root joint.
    n_links : {1, 2, 3}

    Returns
    -------
    (n_links,) float64
        Per link the median over the frames of the distance between its
        corners.

    Notes
    -----
    The corners split each frame's resampled polyline at the same shares of
    its arc length (a grid of :data:`POOLED_SHARES` steps), chosen for the
    least squared distance of the points to the links summed over all
    frames. A frame whose limb is nearly straight costs about the same
    wherever its corner sits, so the bent frames decide; per-frame corners
    (:func:`corners`) on a straight limb are placed by noise, and their
    medians drift with the data.
    """
    grid = np.linspace(0.0, 1.0, POOLED_SHARES + 1)
    total, kept = 0.0, []
    for poly in polylines:
        if len(poly) < 2:
            continue
        q = _resample(poly, max(RESAMPLE_M, _arc_length(poly) / (MAX_CORNER_SAMPLES - 1)))
        n = len(q)
        if n < n_links + 2:
            continue
        idx = np.round(grid * (n - 1)).astype(np.int64)
        kept.append((q, idx))
        if n_links == 1:
            continue
        # Degenerate splits (a corner on an end or on the other corner) cost the most
        # any split can, so they never win.
        cost = _segment_costs(q)
        worst = float(np.max(cost[np.isfinite(cost)]))
        cost = np.where(np.isfinite(cost), cost, 2.0 * worst + 1.0)
        if n_links == 2:
            total = total + cost[0, idx] + cost[idx, n - 1]
        else:
            total = total + (cost[0, idx][:, None] + cost[idx[:, None], idx[None, :]]
                             + cost[idx, n - 1][None, :])
    if not kept:
        return np.full(n_links, _TINY)
    inner = () if n_links == 1 else np.unravel_index(int(np.argmin(total)), np.shape(total))
    lengths = []
    for q, idx in kept:
        pts = np.vstack([q[:1], q[[idx[k] for k in inner]], q[-1:]])
        lengths.append(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    return np.maximum(np.median(np.array(lengths), axis=0), _TINY)


def _ik_chain(free, length):
    """Joints by two-link IK towards the second corner, the last link at the end point."""
    joints = [free[:, 0]]
    if len(length) == 1:
        joints.append(free[:, 0] + length[0] * _unit(free[:, 1] - free[:, 0]))
    else:
        bend, end = two_link_ik(free[:, 0], free[:, 2], length[0], length[1], free[:, 1])
        joints += [bend, end]
        if len(length) == 3:
            joints.append(end + length[2] * _unit(free[:, 3] - end))
    return np.stack(joints, axis=1)


def _rechain(joints, root, length):
    """Root kept, each link its fixed length along its (smoothed) direction."""
    out = joints.copy()
    out[:, 0] = root
    for k, ell in enumerate(length):
        out[:, k + 1] = out[:, k] + ell * _unit(joints[:, k + 1] - joints[:, k])
    return out


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > _TINY, v / np.maximum(n, _TINY), [0.0, -1.0, 0.0])
