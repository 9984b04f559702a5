"""Where an arm's level sets narrow: the wrist before the hand.

Going back from an arm's end node the level sets widen over the hand, then
narrow to the wrist: :func:`wrist_arc` finds that narrowing in one frame from
the nodes' area shares (Sec 2.1), and the median over the frames places the
joint (:func:`hand_link`).
"""

import numpy as np

from .linklengths import longer_half, pooled_lengths
from .polyline import Resampled, arc_length, corners, cut
from .tracks import interp_invalid

__all__ = ['HAND_REACH_M', 'HAND_SHARE', 'wrist_arc', 'own_wrist_arc', 'hand_link']

# Arc length (m) back from an arm's end node within which the wrist's narrowing is sought (a
# hand is ~0.11 of the body height long, its end node about halfway along it).
HAND_REACH_M = 0.15
# Hand link (wrist to the end node) as a share of the arm's arc length (shoulder to end node),
# from the anthropometric segment lengths (upper arm 0.186 H, forearm 0.146 H, half hand
# 0.054 H; Winter 2009, Fig 4.1): 0.054 / (0.186 + 0.146 + 0.054).
HAND_SHARE = 0.14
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


def own_wrist_arc(polyline, nodes, areas):
    """:func:`wrist_arc` of an arm polyline made of a graph's nodes."""
    idx = np.argmin(np.linalg.norm(polyline[:, None] - nodes[None], axis=2), axis=1)
    return wrist_arc(polyline, np.asarray(areas, dtype=np.float64)[idx])


def hand_link(free, polys, have, n_links, arcs, wrist):
    """Arm chain with a hand link: (hand length, link lengths, per-frame corners with the end).

    The arm proper (root to wrist, `n_links` links) is each frame's polyline
    cut at the wrist, the wrist sitting the hand's median arc length before
    the end node; its link lengths come from :func:`pooled_lengths` over
    those cut polylines, measured in their longer half (:func:`longer_half`:
    a forearm against the torso cuts the branch short), its per-frame corners
    from :func:`corners`.
    """
    total = np.array([arc_length(polys[f]) for f in np.flatnonzero(have)])
    found = np.asarray(arcs, dtype=np.float64)
    found = found[np.isfinite(found)]
    hand_arc = float(np.median(found)) if wrist == "area" and len(found) else \
        HAND_SHARE * float(np.median(total))
    track = np.full((len(free), n_links + 2, 3), np.nan)
    arms, searches = [], []
    for f in np.flatnonzero(have):
        poly = polys[f]
        arms.append(cut(poly, max(arc_length(poly) - hand_arc, _TINY)))
        # The corners and the pooled lengths search the same resampled arm: its costs once.
        searches.append(Resampled(arms[-1]) if len(arms[-1]) > 1 else None)
        track[f, :-1] = corners(arms[-1], n_links, resampled=searches[-1]) if len(arms[-1]) > 1 \
            else arms[-1][0]
        track[f, -1] = poly[-1]
    track = interp_invalid(track, have)
    arm_lengths = pooled_lengths(arms, n_links, resampled=searches, measure=longer_half(arms))
    hand = float(np.median(np.linalg.norm(track[have, -1] - track[have, -2], axis=1)))
    return hand, np.r_[arm_lengths, max(hand, _TINY)], track

