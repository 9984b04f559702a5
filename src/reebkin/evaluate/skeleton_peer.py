"""A peer method: the TEASAR curve skeleton of each hull (kimimaro).

The paper compares with a cylinder model only; a modern reader will ask how a
plain curve skeleton of the same voxels fares. This module computes one per
frame with :func:`kimimaro.skeletonize` (TEASAR: a rolling-ball invalidation
of the shortest paths from a root to the farthest voxels, Sato et al. 2000)
and turns it into joints two ways:

- ``dense``: every skeleton vertex is a joint (Edist rewards this: a joint
  every voxel or two lies near every true joint);
- ``budget``: the same number of joints as the proposed structure: the
  end-points and branch points first, then, along each branch, the sharpest
  bends -- the vertex farthest from the chord of its stretch between already
  kept joints, as in Douglas-Peucker -- until the budget is met.

Parents come from the skeleton's edges, as a tree rooted at the skeleton
vertex nearest the voxel centroid (one root per connected piece).

kimimaro is imported when a skeleton is first computed, not at module import.
"""

import dataclasses
import heapq
from collections import deque

import numpy as np

from ..params import param

__all__ = ["PeerParams", "SkeletonPeer", "skeletonize_hull", "tree_parents", "reduce_to_budget",
           "skeleton_peer"]

_METHODS = ("dense", "budget")
# kimimaro's soma handling is for neurons; a torso must not be taken for one.
_NO_SOMA = 1e12
# Distance below which a vertex is on its chord (metres): no bend there.
_STRAIGHT = 1e-9


@dataclasses.dataclass(frozen=True)
class PeerParams:
    """Parameters of the kimimaro TEASAR skeleton peer."""

    budget: int = param(22, "Joints kept by the 'kimimaro_budget' variant (the proposed structure's "
                        "count: 22 for the default run).",
                        minimum=1)
    scale: float = param(1.5, "TEASAR rolling-ball scale: invalidation radius = scale * boundary distance + const.",
                         exclusive_minimum=0.0)
    const_mm: float = param(60.0, "TEASAR rolling-ball constant, millimetres.", minimum=0.0)
    pdrf_scale: float = param(100000.0, "TEASAR penalty-field scale (weight of the boundary distance).",
                              exclusive_minimum=0.0)
    pdrf_exponent: int = param(4, "TEASAR penalty-field exponent.", minimum=1)
    dust_voxels: int = param(200, "Connected pieces smaller than this many voxels are not skeletonised.",
                             minimum=0)


def skeletonize_hull(occupancy, origin, voxel_size, *, params=None):
    """TEASAR skeleton of a hull's voxels.

    Parameters
    ----------
    occupancy : (nx, ny, nz) bool
    origin : (3,) float64
        Centre of voxel 0, metres.
    voxel_size : float
        Metres (the anisotropy given to kimimaro, isotropic).
    params : PeerParams, optional

    Returns
    -------
    vertices : (n, 3) float64
        Skeleton vertices, world metres.
    edges : (e, 2) int64
        Each undirected edge once, ``edges[:, 0] < edges[:, 1]``.

    References
    ----------
    Sato, Bitter, Kaufman, Wan, "TEASAR: tree-structure extraction algorithm
    for accurate and robust skeletons", Pacific Graphics 2000; kimimaro
    (seung-lab).
    """
    import kimimaro

    params = params or PeerParams()
    occupancy = np.asarray(occupancy)
    if occupancy.ndim != 3:
        raise ValueError(f"occupancy must be 3-D, got shape {occupancy.shape}")
    if not occupancy.any():
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    mm = 1000.0 * float(voxel_size)
    teasar = {"scale": params.scale, "const": params.const_mm, "pdrf_scale": params.pdrf_scale,
              "pdrf_exponent": params.pdrf_exponent, "soma_detection_threshold": _NO_SOMA,
              "soma_acceptance_threshold": _NO_SOMA, "soma_invalidation_const": 0,
              "soma_invalidation_scale": 1}
    skeletons = kimimaro.skeletonize(occupancy.astype(np.uint8), teasar_params=teasar, anisotropy=(mm, mm, mm),
                                     dust_threshold=params.dust_voxels, progress=False, fix_branching=True,
                                     parallel=1)
    if 1 not in skeletons:
        return np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    skel = skeletons[1]
    vertices = np.asarray(origin, dtype=np.float64) + np.asarray(skel.vertices, dtype=np.float64) / 1000.0
    edges = np.sort(np.asarray(skel.edges, dtype=np.int64).reshape(-1, 2), axis=1)
    edges = np.unique(edges[edges[:, 0] != edges[:, 1]], axis=0)
    return vertices, edges


def tree_parents(vertices, edges):
    """Parent links of a skeleton graph, rooted near its centroid.

    Parameters
    ----------
    vertices : (n, 3) float64
    edges : (e, 2) int64

    Returns
    -------
    parents : (n,) int64
        Breadth-first tree of each connected piece from its vertex nearest the
        piece's centroid (-1 for those roots); edges closing a loop are dropped.

    Examples
    --------
    >>> v = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    >>> tree_parents(v, np.array([[0, 1], [1, 2]]))
    array([ 1, -1,  1])
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    n = len(vertices)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    neighbours = [[] for _ in range(n)]
    for a, b in edges:
        neighbours[a].append(b)
        neighbours[b].append(a)
    parents = np.full(n, -1, dtype=np.int64)
    seen = np.zeros(n, dtype=bool)
    for start in range(n):
        if seen[start]:
            continue
        piece, queue = [], deque([start])
        seen[start] = True
        while queue:
            v = queue.popleft()
            piece.append(v)
            for w in neighbours[v]:
                if not seen[w]:
                    seen[w] = True
                    queue.append(w)
        piece = np.array(piece)
        centre = vertices[piece].mean(axis=0)
        root = int(piece[np.argmin(np.linalg.norm(vertices[piece] - centre, axis=1))])
        visited = {root}
        queue = deque([root])
        while queue:
            v = queue.popleft()
            for w in neighbours[v]:
                if w not in visited:
                    visited.add(w)
                    parents[w] = v
                    queue.append(w)
    return parents


def _chord_distance(points, a, b):
    axis = b - a
    length2 = float(axis @ axis)
    if length2 == 0.0:
        return np.linalg.norm(points - a, axis=1)
    t = np.clip((points - a) @ axis / length2, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * axis), axis=1)


def reduce_to_budget(vertices, parents, *, budget):
    """Keep end-points, branch points and the sharpest bends, up to a budget.

    Parameters
    ----------
    vertices : (n, 3) float64
    parents : (n,) int64
        A tree (or forest), -1 for roots.
    budget : int
        Joints to keep. End-points, branch points and roots are always kept,
        even when they alone exceed the budget.

    Returns
    -------
    keep : (k,) int64
        Kept vertex indices, ascending.
    kept_parents : (k,) int64
        Parent of each kept vertex among the kept (-1 for roots).

    Notes
    -----
    Each branch is the path between two key vertices (degree other than 2, or
    a root). Its stretches between kept vertices are split, one at a time and
    over all branches, at the vertex farthest from the stretch's chord; when
    every stretch is straight, the longest is split at its middle.

    Examples
    --------
    >>> v = np.array([[0.0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 0, 0], [4, 0, 0]])
    >>> keep, par = reduce_to_budget(v, np.array([-1, 0, 1, 2, 3]), budget=3)
    >>> keep.tolist(), par.tolist()
    ([0, 2, 4], [-1, 0, 1])
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    n = len(parents)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    has_parent = parents >= 0
    degree = np.bincount(parents[has_parent], minlength=n) + has_parent
    key = (degree != 2) | ~has_parent
    kept = key.copy()
    # Branch paths: from each non-root key vertex up to the next key vertex.
    heap = []
    paths = []
    for v in np.flatnonzero(key & has_parent):
        path = [int(v)]
        w = int(parents[v])
        while not key[w]:
            path.append(w)
            w = int(parents[w])
        path.append(w)
        paths.append(np.array(path))
        _push_split(heap, vertices, len(paths) - 1, paths[-1], 0, len(path) - 1)
    while heap and kept.sum() < budget:
        _, _, pid, lo, hi, mid = heapq.heappop(heap)
        kept[paths[pid][mid]] = True
        _push_split(heap, vertices, pid, paths[pid], lo, mid)
        _push_split(heap, vertices, pid, paths[pid], mid, hi)
    keep = np.flatnonzero(kept)
    index = np.full(n, -1, dtype=np.int64)
    index[keep] = np.arange(len(keep))
    kept_parents = np.empty(len(keep), dtype=np.int64)
    for i, v in enumerate(keep):
        w = parents[v]
        while w >= 0 and not kept[w]:
            w = parents[w]
        kept_parents[i] = index[w] if w >= 0 else -1
    return keep, kept_parents


def _push_split(heap, vertices, pid, path, lo, hi):
    if hi - lo < 2:
        return
    inner = path[lo + 1:hi]
    d = _chord_distance(vertices[inner], vertices[path[lo]], vertices[path[hi]])
    j = int(np.argmax(d))
    if d[j] <= _STRAIGHT:
        # A straight stretch: once no bend is left, split the longest ones in half.
        d[j], j = 0.0, (hi - lo) // 2 - 1
    span = float(np.linalg.norm(vertices[path[hi]] - vertices[path[lo]]))
    heapq.heappush(heap, (-float(d[j]), -span, pid, lo, hi, lo + 1 + j))


class SkeletonPeer:
    """The kimimaro peer, frame by frame.

    Parameters
    ----------
    method : {"dense", "budget"}
    params : PeerParams, optional

    Examples
    --------
    >>> SkeletonPeer(method="budget").method
    'budget'
    """

    def __init__(self, *, method="budget", params=None):
        if method not in _METHODS:
            raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
        self.method = method
        self.params = params or PeerParams()

    def joints(self, occupancy, origin, voxel_size):
        """Joints of one hull.

        Parameters
        ----------
        occupancy : (nx, ny, nz) bool
        origin : (3,) float64
        voxel_size : float

        Returns
        -------
        positions : (k, 3) float64
            World metres; empty for an empty hull.
        parents : (k,) int64
        """
        vertices, edges = skeletonize_hull(occupancy, origin, voxel_size, params=self.params)
        parents = tree_parents(vertices, edges)
        if self.method == "dense":
            return vertices, parents
        keep, kept_parents = reduce_to_budget(vertices, parents, budget=self.params.budget)
        return vertices[keep], kept_parents


def skeleton_peer(occupancy, origin, voxel_size, *, method="budget", params=None):
    """One-shot :meth:`SkeletonPeer.joints`."""
    return SkeletonPeer(method=method, params=params).joints(occupancy, origin, voxel_size)
