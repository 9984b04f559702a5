"""Where a branch's level sets narrow: the wrist before the hand, the neck below the head.

Going back from a branch's end node the level sets widen over the hand (or
the head), then narrow to the wrist (the neck): :func:`wrist_arc` finds that
narrowing in one frame from the nodes' area shares (Sec 2.1), and the median
over the frames places the joint (:func:`hand_link`, :func:`head_joint_depth`).
"""

import numpy as np

from .linklengths import pooled_lengths
from .polyline import arc_length, corners, cut
from .tracks import interp_invalid

__all__ = ['HAND_REACH_M', 'HAND_SHARE', 'HEAD_REACH_M', 'HEAD_SHARE', 'wrist_arc', 'own_wrist_arc', 'hand_link', 'head_joint_depth']

# Arc length (m) back from an arm's end node within which the wrist's narrowing is sought (a
# hand is ~0.11 of the body height long, its end node about halfway along it).
HAND_REACH_M = 0.15
# Hand link (wrist to the end node) as a share of the arm's arc length (shoulder to end node),
# from the anthropometric segment lengths (upper arm 0.186 H, forearm 0.146 H, half hand
# 0.054 H; Winter 2009, Fig 4.1): 0.054 / (0.186 + 0.146 + 0.054).
HAND_SHARE = 0.14
# Arc length (m) back from the head's end node within which the neck's narrowing is sought (a
# head is ~0.13 of the body height tall; Winter 2009, Fig 4.1).
HEAD_REACH_M = 0.3
# Head joint's share of the neck-to-head-end link where no frame shows the narrowing.
HEAD_SHARE = 0.5
# Below this length (m) a vector has no direction.
_TINY = 1e-9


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


def own_wrist_arc(polyline, nodes, areas, *, reach=HAND_REACH_M):
    """:func:`wrist_arc` of a branch polyline made of a graph's nodes."""
    idx = np.argmin(np.linalg.norm(polyline[:, None] - nodes[None], axis=2), axis=1)
    return wrist_arc(polyline, np.asarray(areas, dtype=np.float64)[idx], reach=reach)


def hand_link(free, polys, have, n_links, arcs, wrist):
    """Arm chain with a hand link: (hand length, link lengths, per-frame corners with the end).

    The arm proper (root to wrist, `n_links` links) is each frame's polyline
    cut at the wrist, the wrist sitting the hand's median arc length before
    the end node; its link lengths come from :func:`pooled_lengths` over
    those cut polylines, its per-frame corners from :func:`corners`.
    """
    total = np.array([arc_length(polys[f]) for f in np.flatnonzero(have)])
    found = np.asarray(arcs, dtype=np.float64)
    found = found[np.isfinite(found)]
    hand_arc = float(np.median(found)) if wrist == "area" and len(found) else \
        HAND_SHARE * float(np.median(total))
    track = np.full((len(free), n_links + 2, 3), np.nan)
    arms = []
    for f in np.flatnonzero(have):
        poly = polys[f]
        arms.append(cut(poly, max(arc_length(poly) - hand_arc, _TINY)))
        track[f, :-1] = corners(arms[-1], n_links) if len(arms[-1]) > 1 else arms[-1][0]
        track[f, -1] = poly[-1]
    track = interp_invalid(track, have)
    arm_lengths = pooled_lengths(arms, n_links)
    hand = float(np.median(np.linalg.norm(track[have, -1] - track[have, -2], axis=1)))
    return hand, np.r_[arm_lengths, max(hand, _TINY)], track


def head_joint_depth(arcs, head_len):
    """Depth (m) of the head joint below the head end, from the frames' neck narrowings.

    Parameters
    ----------
    arcs : sequence of float
        Per frame showing its own head branch, :func:`wrist_arc` within
        :data:`HEAD_REACH_M` of the head's end node (NaN: no narrowing).
    head_len : float
        The neck-to-head-end link length (m).

    Returns
    -------
    depth : float
        The median of the narrowings found, else :data:`HEAD_SHARE` of the
        link; kept strictly inside the link.
    found : int
        Frames that show the narrowing.

    Notes
    -----
    The head's level sets narrow at the neck as a hand's do at the wrist;
    without any narrowing the joint splits the link (:data:`HEAD_SHARE`, a
    default, not a value tuned on a clip; commit acd33fc).

    Examples
    --------
    >>> head_joint_depth([0.2, float("nan"), 0.22, 0.21], 0.3)
    (0.21, 3)
    >>> head_joint_depth([], 0.3)
    (0.15, 0)
    """
    found = np.asarray(arcs, dtype=np.float64)
    found = found[np.isfinite(found)]
    top = float(np.median(found)) if len(found) else (1.0 - HEAD_SHARE) * head_len
    return min(max(top, _TINY), head_len - _TINY), len(found)
