"""Piecewise kinematic structure of one fitting interval (Sec 2.5, Eq 10-11).

The deformed initial model of an interval gives every graph node a
trajectory. Neighbouring nodes whose motions agree are merged into rigid
segments; joints are placed where two segments meet; links join the joints;
and the five branches (head, arms, legs) and the trunk are labelled from the
structure's own geometry.
"""

import dataclasses
import json
import logging

import numpy as np

from ..atomic import write_json
from ..errors import ReebkinError
from ..params import param
from .bodyparts import BRANCHES
from .laterality import left_axis, order_left_right
from .rigid import kabsch, node_velocities

__all__ = ["ClusterParams", "PiecewiseStructure", "node_velocities", "velocity_correlation",
           "distance_variation", "cluster_segments", "label_branches", "piecewise_structure",
           "save_structure", "load_structure", "segment_chains", "BRANCHES"]

log = logging.getLogger(__name__)

# A node whose velocity sum of squared deviations per sample is below this
# ((m/frame)^2) has no motion to correlate: r of Eq 10 is undefined for it.
STILL_VARIANCE = 1e-12
# Horizontal travel (m) of the body over an interval below which the walking
# direction is too uncertain to tell left from right.
MIN_TRAVEL_M = 0.05
# Weight of the pull towards the boundary point in the rotation-centre least
# squares: fixes the component along a hinge axis, which the motion cannot.
CENTRE_REGULARISATION = 1e-3
_MIN_FRAMES = 3
_JOINTS = ("boundary", "rotation_centre", "cut_midpoint")
_FACINGS = ("motion", "+x", "-x", "+z", "-z")
_FACING_VECTORS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
                   "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}


@dataclasses.dataclass(frozen=True)
class ClusterParams:
    """Clustering of model nodes into rigid segments (Sec 2.5, Eq 10-11)."""

    rigidity: str = param("correlation", "Rigidity measure between neighbouring nodes: "
                          "'correlation' is the velocity cross-correlation r of Eq 10 (paper); "
                          "'distance' is the standard deviation of their distance over the "
                          "interval.", choices=("correlation", "distance"))
    threshold: float = param(0.9, "Neighbours with cross-correlation r (Eq 10) at least this "
                             "merge into one rigid segment (rigidity 'correlation').",
                             minimum=-1.0, maximum=1.0)
    distance_tolerance: float = param(0.005, "Neighbours whose distance varies by at most this "
                                      "standard deviation (m) merge (rigidity 'distance').",
                                      minimum=0.0)
    rigidity_check: float = param(0.0, "If > 0, refuse a merge when two nodes of the two "
                                  "clusters change their distance by more than this standard "
                                  "deviation (m); 0 merges on the edge measure alone (paper). "
                                  "Rigidity 'distance' always checks with distance_tolerance.",
                                  minimum=0.0)
    still_speed: float = param(0.0, "Nodes whose velocity varies by at most this RMS (m per "
                               "frame) count as still, like nodes without any velocity variance "
                               "(r undefined); > 0 keeps noise-dominated nodes out of Eq 10. "
                               "0: only exactly steady nodes (paper).", minimum=0.0)
    joints: str = param("boundary", "Joint placement: 'boundary' takes the boundary node that "
                        "moves most rigidly with both segments (paper); 'rotation_centre' the "
                        "least-squares point fixed in both segments; 'cut_midpoint' the mean of "
                        "the midpoints of the graph edges cut between the two segments (where "
                        "their level-set pieces meet).",
                        choices=_JOINTS)
    facing: str = param("motion", "Facing direction that tells left from right: 'motion' is "
                        "the horizontal travel over the interval (falling back to +z when the "
                        "body does not travel), or a fixed world axis.", choices=_FACINGS)
    trunk: str = param("threshold", "Trunk segments: 'threshold' clusters trunk nodes like any "
                       "other (paper); 'rigid' makes every trunk node (off the five end chains) "
                       "one rigid segment, the frame the limbs turn in.",
                       choices=("threshold", "rigid"))
    branch_segments: int = param(0, "If > 0, cut each end chain (head, arms, legs) into this "
                                 "many contiguous pieces of least summed variance of their node "
                                 "distances (its first nodes may join the trunk); 0 keeps the "
                                 "segments of the threshold (paper).", minimum=0)


@dataclasses.dataclass(frozen=True, eq=False)
class PiecewiseStructure:
    """The kinematic structure of one fitting interval.

    Attributes
    ----------
    frames : (T,) int64
    node_segment : (n,) int64
        Segment of each model node.
    node_branch : tuple of str, length n
        Branch of each model node (``"trunk"`` off the end chains).
    segment_branch : tuple of str, length S
    joint_names, joint_branches : tuple of str, length J
    joint_parents : (J,) int64
        Parent joint, -1 for the root; ``joint_parents[j] < j``.
    joint_kinds : tuple of str, length J
        ``"root"``, ``"joint"`` (between two segments) or ``"end"`` (graph end-point).
    joint_segment : (J,) int64
        Segment that a joint leads into (its children lie in it); end sites: their own.
    joint_positions : (T, J, 3) float64
        World metres.
    edge_rigidity : (e,) float64
        The edge measure (r of Eq 10, or distance std); NaN where undefined.
    facing : (3,) float64
        Unit horizontal facing direction used for left/right.
    notes : tuple of str
        What was degenerate and how it was handled.
    """

    frames: np.ndarray
    node_segment: np.ndarray
    node_branch: tuple
    segment_branch: tuple
    joint_names: tuple
    joint_parents: np.ndarray
    joint_branches: tuple
    joint_kinds: tuple
    joint_segment: np.ndarray
    joint_positions: np.ndarray
    edge_rigidity: np.ndarray
    facing: np.ndarray
    notes: tuple = ()

    def link_lengths(self):
        """Per-frame length of the link to each joint's parent.

        Returns
        -------
        (T, J) float64
            NaN in the root's column.
        """
        lengths = np.full(self.joint_positions.shape[:2], np.nan)
        for j, p in enumerate(self.joint_parents):
            if p >= 0:
                lengths[:, j] = np.linalg.norm(self.joint_positions[:, j] - self.joint_positions[:, p],
                                               axis=1)
        return lengths


def velocity_correlation(velocities, edges):
    """Cross-correlation r(i, j) of Eq 10 for each edge, components pooled.

    Parameters
    ----------
    velocities : (S, n, 3) float64
        NaN samples are left out, pairwise.
    edges : (e, 2) int64

    Returns
    -------
    (e,) float64
        In [-1, 1]; NaN where a node of the edge has no velocity variance.

    Notes
    -----
    Eq 10 is written for scalar velocities. For 3-D velocities the deviations
    from the mean velocity (Eq 11, taken per component) are pooled over the
    three components::

        r = sum_k (v_i^k - m_i) . (v_j^k - m_j) / (||v_i - m_i|| ||v_j - m_j||)

    with the norms over all samples and components. It is the cosine between
    the two nodes' centred velocity histories, so r = 1 for nodes of one body
    in pure rotation about a fixed point on the line through them, and it is
    blind to a common constant velocity.

    Examples
    --------
    >>> v = np.zeros((4, 2, 3)); v[:, 0, 0] = [1, -1, 2, 0]; v[:, 1, 0] = [2, -2, 4, 0]
    >>> velocity_correlation(v, np.array([[0, 1]]))
    array([1.])
    """
    velocities = np.asarray(velocities, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    r = np.full(len(edges), np.nan)
    finite = np.all(np.isfinite(velocities), axis=2)             # (S, n)
    for k, (i, j) in enumerate(edges):
        ok = finite[:, i] & finite[:, j]
        if ok.sum() < 2:
            continue
        a = velocities[ok, i] - velocities[ok, i].mean(axis=0)
        b = velocities[ok, j] - velocities[ok, j].mean(axis=0)
        na, nb = np.sum(a * a), np.sum(b * b)
        if na <= STILL_VARIANCE * ok.sum() or nb <= STILL_VARIANCE * ok.sum():
            continue
        r[k] = np.clip(np.sum(a * b) / np.sqrt(na * nb), -1.0, 1.0)
    return r


def distance_variation(positions, pairs):
    """Standard deviation over time of the distance between node pairs.

    Parameters
    ----------
    positions : (T, n, 3) float64
    pairs : (e, 2) int64

    Returns
    -------
    (e,) float64
        Metres; 0 for a rigid pair, NaN when fewer than two frames are finite.

    Examples
    --------
    >>> p = np.zeros((2, 2, 3)); p[:, 1, 0] = [1.0, 3.0]
    >>> distance_variation(p, np.array([[0, 1]]))
    array([1.])
    """
    positions = np.asarray(positions, dtype=np.float64)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    d = np.linalg.norm(positions[:, pairs[:, 0]] - positions[:, pairs[:, 1]], axis=2)
    ok = np.isfinite(d)
    count = ok.sum(axis=0)
    dz = np.where(ok, d, 0.0)
    mean = dz.sum(axis=0) / np.maximum(count, 1)
    var = np.where(ok, (d - mean) ** 2, 0.0).sum(axis=0) / np.maximum(count, 1)
    out = np.where(count >= 2, np.sqrt(var), np.nan)
    return out


def _still_nodes(velocities, still_speed=0.0):
    ok = np.all(np.isfinite(velocities), axis=2)[:, :, None]      # (S, n, 1)
    count = np.maximum(ok.sum(axis=0), 1)
    v = np.where(ok, velocities, 0.0)
    dev = np.where(ok, v - v.sum(axis=0) / count, 0.0)
    limit = max(STILL_VARIANCE, still_speed ** 2)
    return np.sum(dev * dev, axis=(0, 2)) <= limit * count[:, 0]


class _UnionFind:
    def __init__(self, n):
        self.parent = np.arange(n)

    def find(self, i):
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i, j):
        ri, rj = self.find(i), self.find(j)
        if ri != rj:
            self.parent[max(ri, rj)] = min(ri, rj)


def _relabel(roots):
    """Labels 0..S-1 in order of each segment's lowest node index."""
    _, first, inverse = np.unique(roots, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse].astype(np.int64)


def cluster_segments(frames, positions, edges, *, params=None):
    """Cluster model nodes into rigid segments.

    Parameters
    ----------
    frames : (T,) int64
    positions : (T, n, 3) float64
        NaN samples are left out of every measure.
    edges : (e, 2) int64
    params : ClusterParams, optional

    Returns
    -------
    labels : (n,) int64
        Segment of each node, numbered by their lowest node.
    rigidity : (e,) float64
        The edge measure: r of Eq 10 (NaN where undefined) or distance std (m).
    notes : tuple of str

    Notes
    -----
    Union-find over graph edges, most rigid first (Sec 2.5, Fig 2): an edge
    merges its two clusters when its measure passes the threshold and, with
    ``rigidity_check > 0`` (always for ``rigidity="distance"``, with
    ``distance_tolerance``), when no pair of nodes across the clusters changes
    its distance by more than that. A node without velocity variance has no r
    (Eq 10 divides by zero): two such neighbours are rigid together, and a
    lone one joins the neighbour whose distance to it varies least (the pivot
    of a rotating link stays on it).

    Examples
    --------
    >>> t = np.arange(5.0)
    >>> p = np.zeros((5, 3, 3)); p[:, 1, 0] = 1; p[:, 2, 0] = 2 + 0.1 * t ** 2
    >>> labels, r, _ = cluster_segments(t.astype(int), p, np.array([[0, 1], [1, 2]]),
    ...                                 params=ClusterParams(rigidity="distance"))
    >>> labels.tolist()
    [0, 0, 1]
    """
    params = params or ClusterParams()
    if params.rigidity not in ("correlation", "distance"):
        raise ValueError(f"rigidity must be 'correlation' or 'distance', not {params.rigidity!r}")
    positions = np.asarray(positions, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = positions.shape[1]
    notes = []
    dist_std = distance_variation(positions, edges)
    velocities = node_velocities(frames, positions)
    still = _still_nodes(velocities, params.still_speed)
    if params.rigidity == "correlation":
        rigidity = velocity_correlation(velocities, edges)
        score = rigidity.copy()
        limit = params.threshold
    else:
        rigidity = dist_std
        score = -dist_std
        limit = -params.distance_tolerance
    # The distance measure is checked between whole clusters: nodes beside a joint keep
    # their distance nearly constant even though their segments turn.
    check = params.distance_tolerance if params.rigidity == "distance" else params.rigidity_check
    both_still = still[edges[:, 0]] & still[edges[:, 1]]
    score[both_still] = np.inf
    if np.any(still):
        notes.append(f"{int(still.sum())} node(s) without velocity variance (r undefined): "
                     "rigid with still neighbours, else joined to the steadiest neighbour")
    usable = np.isfinite(score) | both_still
    order = np.argsort(-np.where(usable, score, -np.inf), kind="stable")
    uf = _UnionFind(n)
    members = {i: [i] for i in range(n)}
    for k in order:
        if not usable[k] or score[k] < limit:
            break
        i, j = uf.find(edges[k, 0]), uf.find(edges[k, 1])
        if i == j:
            continue
        if check > 0 and not both_still[k]:
            pairs = np.array([(a, b) for a in members[i] for b in members[j]], dtype=np.int64)
            if np.nanmax(distance_variation(positions, pairs)) > check:
                continue
        uf.union(i, j)
        root, other = (i, j) if i < j else (j, i)
        members[root] = members[root] + members.pop(other)
    for node in np.flatnonzero(still):
        if len(members.get(uf.find(node), ())) > 1:
            continue
        touching = np.flatnonzero((edges[:, 0] == node) | (edges[:, 1] == node))
        if len(touching) == 0:
            continue
        best = touching[np.argmin(np.where(np.isfinite(dist_std[touching]),
                                           dist_std[touching], np.inf))]
        other = edges[best, 1] if edges[best, 0] == node else edges[best, 0]
        uf.union(node, other)
    roots = np.array([uf.find(i) for i in range(n)])
    return _relabel(roots), rigidity, tuple(notes)


def _degrees(n, edges):
    return np.bincount(edges.ravel(), minlength=n)


def _neighbours(n, edges):
    nb = [[] for _ in range(n)]
    for i, j in edges:
        nb[i].append(int(j))
        nb[j].append(int(i))
    return [sorted(x) for x in nb]


def _facing(positions, params, notes):
    if params.facing != "motion":
        return np.array(_FACING_VECTORS[params.facing])
    centre = positions.mean(axis=1)
    travel = centre[-1] - centre[0]
    travel[1] = 0.0
    length = np.linalg.norm(travel)
    if length < MIN_TRAVEL_M:
        notes.append(f"body travels {1000 * length:.0f} mm over the interval: facing +z assumed "
                     "for left/right")
        return np.array([0.0, 0.0, 1.0])
    return travel / length


def label_branches(positions, edges, *, facing):
    """Label the end chains head, arms, legs from the structure's geometry.

    Parameters
    ----------
    positions : (T, n, 3) float64
    edges : (e, 2) int64
    facing : (3,) float64
        Horizontal facing direction of the body.

    Returns
    -------
    node_branch : tuple of str, length n
    end_nodes : dict str -> int
        The graph end-point of each labelled branch.

    Notes
    -----
    End-points are the degree-1 nodes. Over the interval the highest one is
    the head, the two lowest are the feet, the next two below the head the
    hands; left is ``up x facing`` (Y up, right-handed;
    :func:`reebkin.kin.laterality.left_axis`). A branch is the chain
    from its end-point up to (not including) the first branch node.

    Examples
    --------
    >>> p = np.array([[[0, 1, 0], [0, 2, 0], [1, 1, 0], [-1, 1, 0],
    ...                [0.3, 0, 0], [-0.3, 0, 0]]], dtype=float)
    >>> e = np.array([[0, 1], [0, 2], [0, 3], [0, 4], [0, 5]])
    >>> label_branches(p, e, facing=np.array([0, 0, 1.0]))[0]
    ('trunk', 'head', 'left_arm', 'right_arm', 'left_leg', 'right_leg')
    """
    n = positions.shape[1]
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    deg = _degrees(n, edges)
    ends = np.flatnonzero(deg == 1)
    mean = np.nanmean(positions, axis=0)
    left = left_axis(facing)
    by_height = ends[np.argsort(-mean[ends, 1], kind="stable")].tolist()
    names = {}
    if len(by_height) >= 2:
        feet = by_height[-2:]
        by_height = by_height[:-2]
        names.update(zip(("left_leg", "right_leg"), order_left_right(mean, feet, left)))
    if len(by_height) % 2 == 1 or len(by_height) >= 3:
        names["head"] = by_height.pop(0)
    if len(by_height) >= 2:
        hands = by_height[:2]
        names.update(zip(("left_arm", "right_arm"), order_left_right(mean, hands, left)))
        by_height = by_height[2:]
    for k, e in enumerate(by_height):
        names[f"extra_{k + 1}"] = e
    nb = _neighbours(n, edges)
    label = ["trunk"] * n
    for name, end in names.items():
        prev, node = -1, end
        while True:
            label[node] = name
            nxt = [m for m in nb[node] if m != prev]
            if len(nxt) != 1 or deg[nxt[0]] != 2 or label[nxt[0]] != "trunk":
                break
            prev, node = node, nxt[0]
    return tuple(label), {k: int(v) for k, v in names.items()}


def _components(labels, edges):
    """Split every label into its connected pieces; labels 0..S-1 by lowest node."""
    n = len(labels)
    uf = _UnionFind(n)
    for i, j in edges:
        if labels[i] == labels[j]:
            uf.union(i, j)
    return _relabel(np.array([uf.find(i) for i in range(n)]))


def _chain_order(name, end, node_branch, nb):
    """Nodes of one end chain from its end-point inwards."""
    order, prev, node = [], -1, end
    while node is not None:
        order.append(node)
        nxt = [m for m in nb[node] if m != prev and node_branch[m] == name and m not in order]
        prev, node = node, (nxt[0] if len(nxt) == 1 else None)
    return order


def _best_cuts(var, head, chain, pieces):
    """Cut `chain` (inward order reversed: trunk side first) after `head` into rigid pieces.

    Returns the piece index of each chain node (0: with `head`, the segment it hangs from).
    """
    m = len(chain)
    idx = list(head) + list(chain)
    sub = var[np.ix_(idx, idx)]
    h = len(head)

    def cost(lo, hi):                         # chain[lo:hi], plus the head when lo == 0 and joined
        return float(np.triu(sub[lo + h:hi + h, lo + h:hi + h], 1).sum())

    def head_cost(hi):
        return float(np.triu(sub[:hi + h, :hi + h], 1).sum())

    pieces = min(pieces, m)
    inf = np.inf
    # best[k][i]: least cost of chain[:i] in the head piece plus k further pieces.
    best = np.full((pieces + 1, m + 1), inf)
    back = np.zeros((pieces + 1, m + 1), dtype=np.int64)
    for i in range(m + 1):
        best[0, i] = head_cost(i)
    for k in range(1, pieces + 1):
        for i in range(k, m + 1):
            for j in range(k - 1, i):
                c = best[k - 1, j] + cost(j, i)
                if c < best[k, i] - 1e-18:
                    best[k, i], back[k, i] = c, j
    out = np.zeros(m, dtype=np.int64)
    i = m
    for k in range(pieces, 0, -1):
        j = back[k, i]
        out[j:i] = k
        i = j
    return out


def segment_chains(positions, labels, edges, node_branch, ends, *, trunk="threshold",
                   branch_segments=0):
    """Rigid trunk and a fixed number of rigid pieces along each end chain.

    Parameters
    ----------
    positions : (T, n, 3) float64
        Finite node tracks.
    labels : (n,) int64
        Segments from :func:`cluster_segments`.
    edges : (e, 2) int64
    node_branch : sequence of str, length n
        From :func:`label_branches`.
    ends : dict str -> int
        End-point node of each labelled chain (from :func:`label_branches`).
    trunk : {"threshold", "rigid"}
        ``"rigid"``: all trunk nodes form one segment.
    branch_segments : int
        Pieces per chain beyond the segment it hangs from; 0 keeps `labels`.

    Returns
    -------
    (n,) int64
        Segments, each connected, numbered by their lowest node.

    Notes
    -----
    A rigid body keeps every pairwise distance of its points. Each chain,
    ordered from the trunk outwards, is cut into ``branch_segments``
    contiguous pieces minimising the summed variance over the interval of the
    distances between the nodes of each piece (exact, by dynamic
    programming); its first nodes may instead join the segment the chain
    hangs from when they move rigidly with it. This replaces the threshold
    of Eq 10 inside the chains by a budget of segments, the human body's
    "certain number of branches" (Sec 1) made explicit per limb.

    Examples
    --------
    >>> a = 0.3 * np.arange(6.0)
    >>> x = np.zeros((6, 5, 3)); x[:, :3, 0] = [0, 1, 2]
    >>> for k, r in ((3, 0.5), (4, 1.5)):          # a link turning about (2.5, 0, 0)
    ...     x[:, k, 0], x[:, k, 1] = 2.5 + r * np.cos(a), r * np.sin(a)
    >>> e = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    >>> segment_chains(x, np.arange(5), e, ("trunk",) + ("arm",) * 4, {"arm": 4},
    ...                branch_segments=1).tolist()
    [0, 0, 0, 1, 1]
    """
    labels = np.asarray(labels, dtype=np.int64).copy()
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = len(labels)
    branch = np.array(node_branch, dtype=object)
    if trunk == "rigid" and np.any(branch == "trunk"):
        labels[branch == "trunk"] = labels.max() + 1
    same = branch[edges[:, 0]] == branch[edges[:, 1]]
    if branch_segments > 0:
        nb = _neighbours(n, edges)
        fresh = labels.max() + 1
        ii, jj = np.triu_indices(n, 1)
        var = np.zeros((n, n))
        var[ii, jj] = distance_variation(positions, np.stack([ii, jj], axis=1)) ** 2
        var = np.nan_to_num(var + var.T)
        for name, end in sorted(ends.items()):
            chain = _chain_order(name, end, node_branch, nb)[::-1]
            attach = [m for m in nb[chain[0]] if node_branch[m] != name]
            if not attach:
                continue
            head = np.flatnonzero(labels == labels[attach[0]]).tolist()
            piece = _best_cuts(var, head, chain, branch_segments)
            for node, k in zip(chain, piece):
                labels[node] = labels[attach[0]] if k == 0 else fresh + k
            fresh += branch_segments + 1
        # A chain's first nodes may now share the trunk's segment.
        same = np.ones(len(edges), dtype=bool)
    return _components(labels, edges[same])


def _segment_branch(nodes, node_branch):
    limbs = sorted({node_branch[i] for i in nodes} - {"trunk"})
    if len(limbs) != 1:
        return "trunk"
    n_limb = sum(node_branch[i] == limbs[0] for i in nodes)
    return limbs[0] if 2 * n_limb > len(nodes) else "trunk"


def _boundary_joint(positions, seg_a, seg_b, cut):
    """Boundary node of the cut edges that moves most rigidly with both segments."""
    candidates = sorted({int(c) for c in cut.ravel()})
    best, best_score = candidates[0], np.inf
    for c in candidates:
        others = [m for m in seg_a + seg_b if m != c]
        pairs = np.array([(c, m) for m in others], dtype=np.int64)
        score = np.mean(distance_variation(positions, pairs)) if len(pairs) else 0.0
        if score < best_score - 1e-12:
            best, best_score = c, score
    return positions[:, best].copy(), best


def _cut_midpoint(positions, cut):
    """Mean over the cut edges of their midpoints, per frame: (T, 3).

    Adjacent Reeb nodes span neighbouring mu intervals of one width, so the
    level set between their pieces lies halfway between their centroids.
    """
    return 0.5 * (positions[:, cut[:, 0]] + positions[:, cut[:, 1]]).mean(axis=1)


def _rotation_centre(positions, seg_a, seg_b, guess):
    """Least-squares point fixed in both segments over the interval, per frame."""
    pa, pb = positions[:, seg_a], positions[:, seg_b]
    if len(seg_a) < 2 or len(seg_b) < 2:
        return None
    ra, ta = kabsch(pa[0], pa)
    rb, tb = kabsch(pb[0], pb)
    lam = CENTRE_REGULARISATION
    a = np.vstack([(ra - rb).reshape(-1, 3), lam * np.eye(3)])
    b = np.concatenate([(tb - ta).ravel(), lam * guess])
    x = np.linalg.lstsq(a, b, rcond=None)[0]
    return 0.5 * (ra @ x + ta + rb @ x + tb)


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


def save_structure(path, structure, *, extra=None):
    """Write a piecewise structure as kin.json (atomically).

    Parameters
    ----------
    path : str or Path
    structure : PiecewiseStructure
    extra : dict, optional
        More top-level keys (model_frame, params, source file).
    """
    s = structure
    lengths = s.link_lengths()
    segments = []
    for k, branch in enumerate(s.segment_branch):
        into = [s.joint_names[j] for j in range(len(s.joint_names))
                if s.joint_segment[j] == k and s.joint_kinds[j] != "end"]
        segments.append({"id": k, "branch": branch,
                         "nodes": np.flatnonzero(s.node_segment == k).tolist(),
                         "joint": into[0] if into else None})
    joints = [{"name": s.joint_names[j],
               "parent": s.joint_names[p] if p >= 0 else None,
               "branch": s.joint_branches[j], "kind": s.joint_kinds[j],
               "segment": int(s.joint_segment[j]),
               "positions_m": np.round(s.joint_positions[:, j], 9).tolist()}
              for j, p in enumerate(s.joint_parents)]
    links = [{"parent": s.joint_names[p], "child": s.joint_names[j],
              "length_m": float(np.mean(lengths[:, j])), "length_std_m": float(np.std(lengths[:, j]))}
             for j, p in enumerate(s.joint_parents) if p >= 0]
    doc = {"frames": s.frames.tolist(), "node_segment": s.node_segment.tolist(),
           "node_branch": list(s.node_branch), "segments": segments, "joints": joints,
           "links": links, "edge_rigidity": [None if not np.isfinite(v) else float(v)
                                             for v in s.edge_rigidity],
           "facing": s.facing.tolist(), "notes": list(s.notes)}
    doc.update(extra or {})
    write_json(path, doc)


def load_structure(path):
    """Read a kin.json written by :func:`save_structure`.

    Returns
    -------
    PiecewiseStructure
    """
    try:
        with open(path) as fh:
            doc = json.load(fh)
        joints = doc["joints"]
        index = {j["name"]: k for k, j in enumerate(joints)}
        positions = np.array([j["positions_m"] for j in joints], dtype=np.float64)
        return PiecewiseStructure(
            frames=np.array(doc["frames"], dtype=np.int64),
            node_segment=np.array(doc["node_segment"], dtype=np.int64),
            node_branch=tuple(doc["node_branch"]),
            segment_branch=tuple(seg["branch"] for seg in doc["segments"]),
            joint_names=tuple(j["name"] for j in joints),
            joint_parents=np.array([index[j["parent"]] if j["parent"] is not None else -1
                                    for j in joints], dtype=np.int64),
            joint_branches=tuple(j["branch"] for j in joints),
            joint_kinds=tuple(j["kind"] for j in joints),
            joint_segment=np.array([j["segment"] for j in joints], dtype=np.int64),
            joint_positions=positions.transpose(1, 0, 2).reshape(len(doc["frames"]), len(joints), 3),
            edge_rigidity=np.array([np.nan if v is None else v for v in doc["edge_rigidity"]],
                                   dtype=np.float64),
            facing=np.array(doc["facing"], dtype=np.float64), notes=tuple(doc["notes"]))
    except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
        raise ReebkinError(f"{path}: not a readable kin.json ({exc}); re-run the cluster stage")
