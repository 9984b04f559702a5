"""Link lengths of a limb chain, common to all frames.

Each limb is cut into its rigid pieces at arc-length shares common to all
frames (:func:`pooled_lengths`), an arm's over the frames that show it longer
(:func:`longer_half`); an arm whose bend was seldom seen is split at the human
ratio (:func:`split_arm`), and a symmetric body shares its lengths left and
right (:func:`share_sides`).
"""

import numpy as np

from .bodyparts import PAIRS
from .polyline import Resampled, arc_length

__all__ = ['POOLED_SHARES', 'ARM_RATIO', 'ARM_RATIO_RANGE', 'pooled_lengths', 'longer_half',
           'split_arm', 'share_sides']

# Steps of the arc-length shares at which a limb's inner corners are sought in every frame.
POOLED_SHARES = 60
# Upper arm / forearm length ratio of humans (Winter 2009, Fig 4.1: 0.186 H / 0.146 H), and
# the range of ratios taken from the data as they are; outside it, the bend that would place
# the elbow was hardly ever seen.
ARM_RATIO = 0.186 / 0.146
ARM_RATIO_RANGE = (0.8, 1.6)
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def pooled_lengths(polylines, n_links, *, resampled=None, measure=None):
    """Link lengths of a limb from inner corners at arc-length shares common to all frames.

    Parameters
    ----------
    polylines : sequence of (k_f, 3) float64
        Per frame the limb's polyline from its root joint.
    n_links : {1, 2, 3}
    resampled : sequence of reebkin.kin.polyline.Resampled, optional
        The polylines already resampled (as :func:`reebkin.kin.polyline.corners`
        does, which computed their costs), same order.
    measure : (m,) int64, optional
        The frames (indices into `polylines`) whose corner distances give the
        lengths (:func:`longer_half`); default every frame. The corners'
        shares are chosen over every frame either way.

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
    for i, poly in enumerate(polylines):
        if len(poly) < 2:
            continue
        search = Resampled(poly) if resampled is None else resampled[i]
        q = search.points
        n = len(q)
        if n < n_links + 2:
            continue
        idx = np.round(grid * (n - 1)).astype(np.int64)
        kept.append((i, q, idx))
        if n_links == 1:
            continue
        # Degenerate splits (a corner on an end or on the other corner) cost the most
        # any split can, so they never win.
        cost = search.cost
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
    chosen = None if measure is None else set(np.asarray(measure, dtype=np.int64).tolist())
    lengths = []
    for i, q, idx in kept:
        if chosen is None or i in chosen:
            pts = np.vstack([q[:1], q[[idx[k] for k in inner]], q[-1:]])
            lengths.append(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    if not lengths:
        return np.full(n_links, _TINY)
    return np.maximum(np.median(np.array(lengths), axis=0), _TINY)


def longer_half(polylines):
    """The frames whose limb polyline is at least as long as the median one.

    Parameters
    ----------
    polylines : sequence of (k_f, 3) float64
        Per frame the limb's polyline from its root joint.

    Returns
    -------
    (n,) int64
        Indices into `polylines`, increasing; empty for no polylines.

    Notes
    -----
    A limb's links keep their lengths, but its branch in a frame's Reeb graph
    can be cut short: a forearm lying against the torso leaves the arm's
    branch ending at the elbow, in a third of CMU 131_01's frames and two
    fifths of dance_a's. Pooled over every frame, those frames shorten the
    arm (dance_a's forearm 202 mm against 259). A branch is seldom made longer
    than its limb (a path round a loop is left to the deformed model,
    :data:`reebkin.kin.framegraph.BRANCH_RATIO`), so an arm's lengths are
    measured in the longer half of its frames (:func:`pooled_lengths`'
    `measure`), where its corners lie at the shares chosen over every frame:
    a bent frame's polyline cuts the elbow's corner, is a little shorter and
    must still place the elbow. No constant: the median.
    Chosen on the nine development datasets with ground truth (the walks,
    dance_a, CMU 131_01, the body variants) by leave-one-clip-out: on in all
    nine folds, and the share left out (0, 1/4, 1/2, tried with the shares
    from the kept frames) 1/2 in all nine; child_rope and the regression
    clips only measured it. The legs, whose feet are always end-points, are
    pooled over every frame: measured in the longer half too (that first
    form), the dress's merged legs gave 51.1 mm Edist against 44.5 with the
    arms alone.

    Examples
    --------
    >>> line = lambda n: np.c_[np.zeros(n), -0.1 * np.arange(n), np.zeros(n)]
    >>> longer_half([line(6), line(3), line(6), line(5)]).tolist()
    [0, 2]
    """
    if len(polylines) == 0:
        return np.zeros(0, dtype=np.int64)
    arcs = np.array([arc_length(p) if len(p) > 1 else 0.0 for p in polylines])
    return np.flatnonzero(arcs >= np.median(arcs)).astype(np.int64)


def split_arm(length):
    """An arm's link lengths split at :data:`ARM_RATIO` when their ratio is not human.

    Parameters
    ----------
    length : (L,) float64
        Upper arm, forearm (and hand) lengths, L >= 2.

    Returns
    -------
    length : (L,) float64
        Unchanged when upper arm / forearm is inside :data:`ARM_RATIO_RANGE`,
        else the first two links' sum split at :data:`ARM_RATIO`.
    note : str
        What was done ("" when nothing).

    Notes
    -----
    An arm held nearly straight in most frames (the walk's) shows its elbow
    too seldom for :func:`pooled_lengths` to place it, or a misplaced
    shoulder shifts it. The ratio is anthropometric (Winter 2009); the range
    0.8-1.6 lets any arm whose bend was seen keep its own lengths, and the
    history (commit 162a1ca) records no clip it was tuned on.

    Examples
    --------
    >>> length, note = split_arm(np.array([0.5, 0.1]))
    >>> length.round(4).tolist(), note
    ([0.3361, 0.2639], 'upper arm / forearm 5.00 outside (0.8, 1.6); split 1.27')
    >>> split_arm(np.array([0.3, 0.25, 0.1]))
    (array([0.3 , 0.25, 0.1 ]), '')
    """
    ratio = length[0] / max(length[1], _TINY)
    if ARM_RATIO_RANGE[0] <= ratio <= ARM_RATIO_RANGE[1]:
        return length, ""
    total = length[0] + length[1]
    return (np.r_[total * ARM_RATIO / (1.0 + ARM_RATIO), total / (1.0 + ARM_RATIO), length[2:]],
            f"upper arm / forearm {ratio:.2f} outside {ARM_RATIO_RANGE}; split {ARM_RATIO:.2f}")


def share_sides(lengths):
    """Left and right limbs given the mean of their link lengths (a symmetric body), in place.

    Parameters
    ----------
    lengths : dict str -> (L,) float64
        Link lengths of each limb; a pair of unequal link counts is left alone.

    Notes
    -----
    A person's left and right limbs match to a few per cent; each side's
    lengths come from the frames that show it, so the mean halves the noise
    of either. An anatomical assumption (commit 162a1ca), no tuned constant.

    Examples
    --------
    >>> ls = {"left_arm": np.array([0.3, 0.2]), "right_arm": np.array([0.5, 0.4]),
    ...       "left_leg": np.array([0.4]), "right_leg": np.array([0.4, 0.1])}
    >>> share_sides(ls); ls["right_arm"].tolist(), ls["left_leg"].tolist()
    ([0.4, 0.30000000000000004], [0.4])
    """
    for lb, rb in PAIRS:
        if len(lengths[lb]) == len(lengths[rb]):
            mean = 0.5 * (lengths[lb] + lengths[rb])
            lengths[lb], lengths[rb] = mean, mean.copy()
