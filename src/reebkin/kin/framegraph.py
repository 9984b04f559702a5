"""A frame's own Reeb graph read as a trunk and five labelled branches.

The end nodes of a frame's graph are matched to labelled end-points
(:func:`label_ends`), the pelvis and neck nodes found where the legs and the
arms meet the path to the head, and each branch is the path from its anchor
to its end (:func:`branch_paths`, :func:`frame_branches`).
"""

import numpy as np

from .bodyparts import FIVE
from .polyline import arc_length

__all__ = ["BRANCH_RATIO", "own_branches", "pick_polylines", 'tree_paths', 'branch_paths', 'label_ends', 'is_five_tree', 'frame_branches']

# Below this length (m) a vector has no direction.
_TINY = 1e-9
#: Own branch arc length over the model's outside this range: a path cut short or led round a
#: loop (an arm touching the torso), not the limb.
BRANCH_RATIO = (0.6, 1.6)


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
    for b in FIVE:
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


def is_five_tree(nodes, edges):
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = len(nodes)
    if n == 0 or len(edges) != n - 1:
        return False
    deg = np.bincount(edges.ravel(), minlength=n)
    # Connected: every node reached from node 0 (a breadth-first walk, not all-pairs paths).
    return int(np.sum(deg == 1)) == 5 and int(np.count_nonzero(tree_paths(n, edges, 0) >= 0)) == n - 1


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
        that is not a found end, to find the trunk's nodes, its branch left
        out.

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
    ends = label_ends(nodes, edges, dict(zip(FIVE, targets)), max_distance=max_distance)
    if ends is None:
        return None
    full = dict(ends)
    # A stand-in is never a found branch's end node: two branches meeting at that end (merged
    # legs ending in one foot) would leave the found branch without length and run the trunk
    # down to the foot.
    free = np.ones(len(nodes), dtype=bool)
    free[list(ends.values())] = False
    if len(ends) < len(FIVE) and not np.any(free):
        return None
    for k, b in enumerate(FIVE):
        if b not in full:
            d = np.linalg.norm(nodes - targets[k], axis=1)
            full[b] = int(np.argmin(np.where(free, d, np.inf)))
    paths = branch_paths(len(nodes), edges, full, nodes=nodes)
    if paths is None:
        return None
    out = {"trunk": nodes[paths["trunk"]]}
    for b in ends:
        out[b] = nodes[paths[b]]
    return out


def own_branches(nodes, edges, targets, *, label_distance):
    """A frame's own trunk and branches, and whether its graph is a five-ended tree.

    Parameters
    ----------
    nodes : (m, 3) float64
    edges : (e, 2) int64
    targets : (5, 3) float64
        The labelled end-points (:data:`reebkin.kin.bodyparts.FIVE` order).
    label_distance : float
        Largest distance (m) of an end node from its target in a graph that
        is not a five-ended tree.

    Returns
    -------
    own : dict str -> (k, 3) float64
        :func:`frame_branches` (empty when it finds no trunk).
    tree : bool
        A five-ended tree, labelled by the count of its ends.

    Examples
    --------
    >>> nodes = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0], [-1, 1, 0], [1, 1, 0],
    ...                   [-1, -1, 0], [1, -1, 0]])
    >>> e = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    >>> own, tree = own_branches(nodes, e, nodes[[2, 3, 4, 5, 6]], label_distance=0.15)
    >>> len(own), tree
    (6, True)
    >>> own, tree = own_branches(nodes[:6], e[:-1], nodes[[2, 3, 4, 5, 6]], label_distance=0.15)
    >>> sorted(own), tree
    (['head', 'left_arm', 'left_leg', 'right_arm', 'trunk'], False)
    """
    own = frame_branches(nodes, edges, targets) if is_five_tree(nodes, edges) else None
    tree = own is not None
    if own is None:
        own = frame_branches(nodes, edges, targets, max_distance=label_distance) or {}
    return own, tree


def pick_polylines(own, model, *, tree, model_arms):
    """Each part's polyline for one frame: its own graph's, else the deformed model's.

    Parameters
    ----------
    own, model : dict str -> (k, 3) float64
        The frame's own branches (:func:`own_branches`) and the deformed
        model's (:func:`frame_branches` of the model; may be empty).
    tree : bool
        `own` comes from a five-ended tree: its branches are taken as they are.
    model_arms : bool
        An arm the own graph lacks is read off the model (else it is left
        out, to be interpolated or traced).

    Returns
    -------
    dict str -> (polyline, bool)
        Per part found (``trunk`` and the five branches) its polyline and
        whether it came from the model.

    Notes
    -----
    A graph that is not a five-ended tree can give a branch through a loop
    (an arm touching the torso) or cut short: a branch whose arc length is
    outside :data:`BRANCH_RATIO` of the model's is taken from the model.
    From commit 976e55e (robustness to loops and missing ends); the range is
    wide, as a limb's path varies with its bend, and the history records no
    clip it was tuned on.

    Examples
    --------
    >>> line = lambda n: np.c_[np.zeros(n), np.arange(n) * 0.1, np.zeros(n)]
    >>> own, model = {"trunk": line(3), "head": line(2)}, {"head": line(5), "left_arm": line(4)}
    >>> got = pick_polylines(own, model, tree=False, model_arms=True)
    >>> {b: (len(p), m) for b, (p, m) in got.items()}
    {'trunk': (3, False), 'head': (5, True), 'left_arm': (4, True)}
    >>> sorted(pick_polylines(own, model, tree=False, model_arms=False))
    ['head', 'trunk']
    """
    out = {}
    for b in ("trunk",) + FIVE:
        poly = own.get(b)
        if (not tree and b != "trunk" and poly is not None and b in model
                and not BRANCH_RATIO[0] <= arc_length(poly) / max(arc_length(model[b]), _TINY)
                <= BRANCH_RATIO[1]):
            poly = None           # a short cut through a loop, not the limb
        if poly is None and b in model and (model_arms or not b.endswith("arm")):
            out[b] = (model[b], True)
        elif poly is not None:
            out[b] = (poly, False)
    return out
