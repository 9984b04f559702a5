"""Rigid segments of a deformed model by the motion of its nodes (Sec 2.5, Eq 10-11).

Neighbouring nodes whose velocities correlate (r of Eq 10, with the mean
velocity of Eq 11), or whose distance stays constant, are merged into one
rigid segment, most rigid edge first (union-find).
"""

import numpy as np

from .cluster_params import ClusterParams
from .rigid import node_velocities

__all__ = ["STILL_VARIANCE", "velocity_correlation", "distance_variation", "cluster_segments"]

# A node whose velocity sum of squared deviations per sample is below this
# ((m/frame)^2) has no motion to correlate: r of Eq 10 is undefined for it.
STILL_VARIANCE = 1e-12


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
