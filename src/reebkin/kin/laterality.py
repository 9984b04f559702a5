"""Left and right: which limb of a pair is the body's left one, and which way it faces.

Three steps of the kinematic pipeline tell left from right, all through
:func:`lateral` (the left-minus-right offset across the up axis) and
:func:`left_axis` (up x facing):

- an interval's piecewise structure names its end chains
  (:func:`reebkin.kin.branchlabels.label_branches`: :func:`order_left_right` along
  the left axis of its travel);
- method 'chains' takes the body's facing from its own left-right spread
  (:func:`facing_from_branches`) and puts back an arm pair labelled against
  the legs (:func:`chirality_votes`, :data:`SWAP_ARMS`);
- the integration finds the intervals whose labels came out mirrored
  (:func:`is_mirrored`).
"""

import numpy as np

from .framegraph import frame_branches, is_five_tree
from .polyline import arc_point
from .rigid import unit

__all__ = ["UP", "LATERAL_ARC_M", "SWAP_ARMS", "lateral", "left_axis", "order_left_right",
           "facing_from_branches", "chirality_votes", "is_mirrored"]

#: The world's up axis (Y up).
UP = (0.0, 1.0, 0.0)
#: Arc length (m) down each branch at which left and right are compared for the facing.
LATERAL_ARC_M = 0.1
#: Permutation of the five end-points (head, left_arm, right_arm, left_leg, right_leg) that
#: swaps the arms' left and right.
SWAP_ARMS = (0, 2, 1, 3, 4)
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def lateral(left, right, up):
    """The offset of a left point from its right partner across the up axis.

    Parameters
    ----------
    left, right : (3,) float64
    up : (3,) float64
        Unit up direction.

    Returns
    -------
    (3,) float64
        ``left - right`` less its component along `up`: points to the body's
        left when the labels are right.

    Examples
    --------
    >>> lateral(np.array([1.0, 5, 0]), np.array([-1.0, 0, 0]), np.array([0.0, 1, 0])).tolist()
    [2.0, 0.0, 0.0]
    """
    d = left - right
    return d - (d @ up) * up


def left_axis(facing, up=UP):
    """Unit left direction ``up x facing`` (right-handed, Y up).

    Examples
    --------
    >>> left_axis(np.array([0.0, 0, 1])).tolist()
    [1.0, 0.0, 0.0]
    """
    left = np.cross(up, facing)
    left /= max(np.linalg.norm(left), 1e-12)
    return left


def order_left_right(points, indices, left):
    """`indices` sorted from the leftmost point to the rightmost (ties keep their order).

    Parameters
    ----------
    points : (n, 3) float64
    indices : sequence of int
    left : (3,) float64
        Left direction (:func:`left_axis`).

    Examples
    --------
    >>> order_left_right(np.array([[-1.0, 0, 0], [1.0, 0, 0]]), [0, 1], np.array([1.0, 0, 0]))
    [1, 0]
    """
    return sorted(indices, key=lambda e: -points[e] @ left)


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
    up = unit(np.asarray(high, dtype=np.float64) - low)
    across = np.zeros_like(low)
    for lp, rp in zip(lefts, rights):
        for f in range(len(low)):
            if lp[f] is None or rp[f] is None:
                continue
            d = lateral(arc_point(lp[f], arc), arc_point(rp[f], arc), up[f])
            n = np.linalg.norm(d)
            if n > _TINY:
                across[f] += d / n
    forward = np.cross(across, up)
    n = np.linalg.norm(forward, axis=1, keepdims=True)
    return np.where(n > _TINY, forward / np.maximum(n, _TINY), np.nan)


def chirality_votes(graphs, end_targets):
    """Five-ended frames whose arms' left-right spread agrees, and disagrees, with the legs'.

    Parameters
    ----------
    graphs : sequence of (nodes (m, 3) float64, edges (e, 2) int64, ...)
    end_targets : (F, 5, 3) float64
        Labelled end-points per frame (:data:`reebkin.kin.bodyparts.FIVE` order).

    Returns
    -------
    agree, disagree : int

    Notes
    -----
    The arms and the legs are labelled left and right each pair on its own
    (by the facing of :func:`reebkin.kin.branchlabels.label_branches`); where that
    facing is poor (a dancer who turns or hardly travels) one pair can come
    out mirrored, and a body whose left arm is on its right leg's side has
    no consistent trunk frame. Near the trunk, shoulders and hips lie left
    and right of it whatever the limbs do, so the spreads at
    :data:`LATERAL_ARC_M` along the branches tell. Added for dance_a, where a
    mirrored arm pair collapsed the hips (commit deb647f); it tunes no
    constant beyond :data:`LATERAL_ARC_M`.

    Examples
    --------
    >>> nodes = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0], [1, 1, 0], [-1, 1, 0],
    ...                   [1, -1, 0], [-1, -1, 0]])
    >>> e = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    >>> chirality_votes([(nodes, e)], nodes[[2, 3, 4, 5, 6]][None])
    (1, 0)
    >>> chirality_votes([(nodes, e)], nodes[[2, 4, 3, 5, 6]][None])
    (0, 1)
    """
    agree = disagree = 0
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        if not (np.all(np.isfinite(end_targets[f])) and is_five_tree(nodes, edges)):
            continue
        own = frame_branches(nodes, edges, end_targets[f])
        if own is None or len(own) < 6:
            continue
        up = unit(own["trunk"][-1] - own["trunk"][0])
        spread = [lateral(arc_point(own[lb], LATERAL_ARC_M), arc_point(own[rb], LATERAL_ARC_M), up)
                  for lb, rb in (("left_leg", "right_leg"), ("left_arm", "right_arm"))]
        dot = float(spread[0] @ spread[1])
        agree += dot > 0
        disagree += dot < 0
    return agree, disagree


def is_mirrored(perm):
    """Whether a permutation of the five end-points swaps both pairs left for right.

    Returns True for a mirror image (both pairs swapped), False when both
    pairs keep their sides, and None for any other permutation (one pair
    swapped alone, an arm taken for a leg), which says nothing of the
    interval's facing.

    Examples
    --------
    >>> is_mirrored([0, 2, 1, 4, 3]), is_mirrored([0, 1, 2, 3, 4]), is_mirrored([0, 3, 2, 1, 4])
    (True, False, None)
    """
    if perm[1] not in (1, 2) or perm[3] not in (3, 4) or (perm[1] == 2) != (perm[3] == 4):
        return None
    return bool(perm[1] == 2)
