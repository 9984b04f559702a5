"""Points carried from one fitting interval to every other (Sec 2.5).

A joint of one interval's piecewise structure is known only over that
interval's frames. Where two intervals meet it is handed on to the next
interval's deformed model: moving rigidly with the nodes of its segments, or
anchored on the nearest model edge and turned with it; the intervals'
tracks are then assembled over all frames. The same edge anchor projects a
point onto a frame's own graph (:func:`snap_to_graph`).
"""

import numpy as np

from ..errors import ReebkinError
from .rigid import COLLINEAR, kabsch, minimal_rotation

__all__ = ["DOUBT_TIE", "carry_points", "assemble_frames", "snap_to_graph"]

# Below this length (m) an edge has no usable direction.
_TINY = 1e-9
# Segments whose doubt about a carried point differs by less than this (m) are averaged.
DOUBT_TIE = 1e-3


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
    sub = track[:, nodes]
    centre = sub[ref].mean(axis=0)
    _, spread, axes = np.linalg.svd(sub[ref] - centre)
    doubt = 0.0
    if len(nodes) < 3 or spread[1] <= COLLINEAR * spread[0]:
        off = point - centre
        doubt = float(np.linalg.norm(off - (off @ axes[0]) * axes[0])) if len(nodes) > 1 else \
            float(np.linalg.norm(off))
    rot, shift = kabsch(sub[ref], sub)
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


def assemble_frames(per_interval, fits, source, frames, notes, what):
    """Per-frame positions over `frames` from the interval nearest `source` holding each frame.

    Parameters
    ----------
    per_interval : sequence of (T_k, P, 3) float64
        The points over each interval's frames (:func:`carry_points`).
    fits : sequence of (frames (T_k,) int64, ...)
        The deformed model of each interval; only its frames are read.
    source : int
        The interval the points come from: nearer intervals take precedence.
    frames : (F,) int64
        All frames of the output, sorted.
    notes : list
        Receives a line (naming `what`) when frames outside every interval are
        interpolated in time.
    what : str

    Returns
    -------
    (F, P, 3) float64
    """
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
