"""Branch labels of a piecewise structure from its own geometry (Sec 2.5).

The model graph's end-points are named head, arms and legs by their height
over the interval, left from right by the facing (the body's horizontal
travel, or a fixed axis); each end chain, up to the first branch node, takes
its end-point's name, the rest is the trunk; a segment takes the branch most
of its nodes lie on.
"""

import numpy as np

from .laterality import left_axis, order_left_right

__all__ = ["MIN_TRAVEL_M", "interval_facing", "label_branches", "segment_branch"]

# Horizontal travel (m) of the body over an interval below which the walking
# direction is too uncertain to tell left from right.
MIN_TRAVEL_M = 0.05
_FACING_VECTORS = {"+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
                   "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0)}


def _degrees(n, edges):
    return np.bincount(edges.ravel(), minlength=n)


def _neighbours(n, edges):
    nb = [[] for _ in range(n)]
    for i, j in edges:
        nb[i].append(int(j))
        nb[j].append(int(i))
    return [sorted(x) for x in nb]


def interval_facing(positions, params, notes):
    """Horizontal facing direction of the body over an interval.

    Parameters
    ----------
    positions : (T, n, 3) float64
        Finite node tracks.
    params : ClusterParams
        Its ``facing``: ``"motion"`` or a fixed world axis.
    notes : list
        Receives a line when the body travels less than :data:`MIN_TRAVEL_M`.

    Returns
    -------
    (3,) float64
        Unit vector: the horizontal travel of the nodes' centroid from the
        first frame to the last, +z when it is too short, or the fixed axis.
    """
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


def segment_branch(nodes, node_branch):
    """The branch of a segment: its one limb if that holds most of its nodes, else the trunk.

    Examples
    --------
    >>> segment_branch([0, 1, 2], ("trunk", "head", "head"))
    'head'
    >>> segment_branch([0, 1], ("trunk", "head"))
    'trunk'
    """
    limbs = sorted({node_branch[i] for i in nodes} - {"trunk"})
    if len(limbs) != 1:
        return "trunk"
    n_limb = sum(node_branch[i] == limbs[0] for i in nodes)
    return limbs[0] if 2 * n_limb > len(nodes) else "trunk"
