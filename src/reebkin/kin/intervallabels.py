"""The five end labels of the intervals made to agree, and the facing they imply (Sec 2.5).

Each interval labels its head, arms and legs on its own
(:func:`reebkin.kin.branchlabels.label_branches`); method 'chains' relabels
them by proximity where intervals meet (:func:`consistent_labels`) and takes
the facing from their travel when they walk straight (:func:`travel_facing`).
"""

import numpy as np

from .bodyparts import FIVE, end_joint
from .carry import _reference
from .laterality import is_mirrored

__all__ = ["TRAVEL_AGREEMENT_DEG", "end_tracks", "consistent_labels", "certain_parts",
           "travel_facing"]

# Intervals whose travel directions agree within this angle (deg) walk straight: their travel
# gives the facing of method 'chains'; otherwise the body's own left-right spread does.
TRAVEL_AGREEMENT_DEG = 30.0


def end_tracks(structures):
    """Per interval the (T_k, 5, 3) end-points in the order of :data:`FIVE` (NaN if absent).

    Parameters
    ----------
    structures : sequence of PiecewiseStructure

    Returns
    -------
    list of (T_k, 5, 3) float64
        The tracks of each interval's end sites (``<branch>_end``).
    """
    out = []
    for s in structures:
        t = np.full((len(s.frames), 5, 3), np.nan)
        for i, b in enumerate(FIVE):
            if end_joint(b) in s.joint_names:
                t[:, i] = s.joint_positions[:, s.joint_names.index(end_joint(b))]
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
    Proximity does not rename a part whose name the interval's own heights
    prove (:func:`certain_parts`): a head that is the highest end in every
    frame stays the head, legs below both hands in every frame stay legs.
    The deformed models drift most at the intervals' ends, where they
    overlap: on a real capture in loose clothes proximity renamed such a head
    an arm, and every later interval followed.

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
        head, legs = certain_parts(tracks[k])
        # Forbidden pairs cost more than any allowed assignment (identity stays allowed).
        forbid = 10.0 * (cost.sum() + 1.0)
        if head:
            cost[0, 1:] = cost[1:, 0] = forbid
        if legs:
            cost[np.ix_([3, 4], [0, 1, 2])] = cost[np.ix_([0, 1, 2], [3, 4])] = forbid
        rows, cols = linear_sum_assignment(cost)
        perm = np.empty(5, dtype=np.int64)
        perm[rows] = cols
        perms.append(perm)
    return perms


def certain_parts(track):
    """Whether an interval's own heights prove its head and its legs.

    Parameters
    ----------
    track : (T, 5, 3) float64
        The interval's end-points in the order of :data:`FIVE` (NaN: absent).

    Returns
    -------
    head, legs : bool
        The head end is higher (Y) than the other four in every frame that
        shows all five; the two leg ends are lower than both hand ends in
        every such frame. Both False when no frame shows all five.

    Examples
    --------
    >>> t = np.zeros((2, 5, 3)); t[:, :, 1] = [1.7, 1.2, 1.3, 0.1, 0.0]
    >>> certain_parts(t)
    (True, True)
    >>> t[1, 1, 1] = 1.9    # a hand raised over the head in one frame
    >>> certain_parts(t)
    (False, True)
    """
    y = np.asarray(track, dtype=np.float64)[:, :, 1]
    y = y[np.all(np.isfinite(y), axis=1)]
    if len(y) == 0:
        return False, False
    head = bool(np.all(y[:, 0] > y[:, 1:].max(axis=1)))
    legs = bool(np.all(y[:, 3:].max(axis=1) < y[:, 1:3].min(axis=1)))
    return head, legs


def travel_facing(structures, perms, frames):
    """Per-frame facing from the intervals' travel when they agree (a straight walk), else None.

    Parameters
    ----------
    structures : sequence of PiecewiseStructure
    perms : sequence of (5,) int64
        From :func:`consistent_labels`.
    frames : (F,) int64

    Returns
    -------
    (F, 3) float64 or None
        Each frame takes the facing of the interval whose centre is nearest.

    Notes
    -----
    An interval whose labels were swapped left for right (`perms`) faces the
    other way in the first interval's convention. A turning or standing
    subject (intervals disagree, or one has no travel) gets None: the facing
    then comes from the body's own left-right spread.
    """
    # A left-right swap of an interval swaps both pairs (its facing was reversed); anything
    # else (an arm taken for a leg) leaves its travel meaningless here.
    mirrored = [is_mirrored(p) for p in perms]
    if any(m is None for m in mirrored):
        return None
    facing = np.array([(-1.0 if m else 1.0) * np.asarray(s.facing, dtype=np.float64)
                       for s, m in zip(structures, mirrored)])
    if any(any("facing" in n and "assumed" in n for n in s.notes) for s in structures):
        return None
    if np.min(facing @ facing.T) < np.cos(np.radians(TRAVEL_AGREEMENT_DEG)):
        return None
    centre = np.array([0.5 * (s.frames[0] + s.frames[-1]) for s in structures])
    return facing[np.argmin(np.abs(np.asarray(frames)[:, None] - centre[None]), axis=1)]
