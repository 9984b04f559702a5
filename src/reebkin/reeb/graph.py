"""Multiresolution Reeb graph of a surface mesh and a normalised mu (paper Sec 2.2).

The range [0, 1] of ``mu_n`` is split into ``2**R`` intervals at the finest
level. A node is a connected piece of the surface inside one interval; two
nodes are linked when their pieces touch across an interval boundary. Coarser
levels merge pairs of neighbouring intervals, so every node has a parent in
the next coarser level (Hilaga et al. 2001).

The default construction (``method="cut"``) cuts the surface along the level
sets ``mu_n = k / 2**R``: every triangle is split into the slabs it crosses,
and the components are taken over the cut pieces, with exact areas and
area-weighted centroids of the pieces. ``method="label"`` is the naive
construction (vertices labelled by interval, components over mesh edges),
kept for comparison: it fragments thin slabs into many nodes and bogus loops.
Spurious end-points from staircase noise are removed by two options measured
side by side in ``benchmarks/bench_reeb.py``: Laplacian smoothing of ``mu_n``
(:func:`smooth_mu`) and persistence-style pruning of short leaf branches.
"""

import dataclasses
import json
import logging

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..atomic import write_json
from ..errors import ReebkinError
from ..params import param

__all__ = ["ReebParams", "ReebLevel", "ReebGraph", "Topology", "CollapsedGraph",
           "build_reeb_graph", "smooth_mu", "topology", "collapse_chains",
           "save_reeb_graph", "load_reeb_graph", "graph_to_dict", "graph_from_dict"]

log = logging.getLogger(__name__)

METHODS = ("cut", "label")
#: Values of mu_n lying exactly on a cut level are moved up by this much, a
#: symbolic perturbation that keeps every triangle piece non-degenerate.
MU_NUDGE = 1e-9
#: Pieces smaller than this share of a triangle's area are numerical dust.
AREA_EPS = 1e-14
#: Pruning passes at most; each pass removes one leaf branch.
MAX_PRUNE_PASSES = 200
#: JSON format tag and version of :func:`save_reeb_graph`.
JSON_FORMAT = "reebkin.reeb_graph"
JSON_VERSION = 1
#: Names of the aMRG attributes and their widths.
ATTRIBUTE_WIDTHS = {"extent": 3, "radius": 1, "cord_cv": 1}


@dataclasses.dataclass(frozen=True)
class ReebParams:
    """Multiresolution Reeb graph construction (Sec 2.2)."""

    resolution: int = param(5, "Finest level R: mu_n in [0, 1] is split into 2**R intervals.",
                            minimum=0, maximum=10)
    method: str = param("cut", "Node construction: 'cut' splits triangles at the interval "
                               "boundaries (robust); 'label' labels vertices by interval (naive).",
                        choices=METHODS)
    smooth_iterations: int = param(0, "Laplacian smoothing passes over mu_n before the graph is "
                                      "built (0 = off).", minimum=0)
    smooth_weight: float = param(0.5, "Step of one smoothing pass: mu <- (1-w) mu + w mean(neighbours).",
                                 minimum=0.0, maximum=1.0)
    prune_span: float = param(0.1, "Leaf branches reaching less than this share of the mu_n range "
                                   "beyond their branch node are merged into it (0 = off).",
                              minimum=0.0, maximum=1.0)
    prune_area: float = param(0.0, "Leaf branches with less than this area share are merged into "
                                   "their branch node (0 = off).", minimum=0.0, maximum=1.0)


_DEFAULT = ReebParams()


@dataclasses.dataclass(frozen=True, eq=False)
class ReebLevel:
    """One resolution level of a multiresolution Reeb graph.

    Attributes
    ----------
    interval : ndarray of int64, shape (n,)
        Index of the mu_n interval of each node (``2**r`` intervals at level r).
    mu_range : ndarray of float64, shape (n, 2)
        mu_n span covered by the node's surface piece.
    centroid : ndarray of float64, shape (n, 3)
        Area-weighted centroid, metres.
    area : ndarray of float64, shape (n,)
        Area share a(m): node area / total area (sums to 1 per level).
    mu_length : ndarray of float64, shape (n,)
        l(m): the node's mu_n span / the sum of spans of the level (sums to 1).
    parent : ndarray of int64, shape (n,)
        Node index in the next coarser level; -1 at level 0.
    edges : ndarray of int64, shape (e, 2)
        Undirected links, each once, ``edges[:, 0] < edges[:, 1]``, rows sorted.
    attributes : dict of str to ndarray of float64, shape (n, k)
        aMRG extras: ``extent`` (n, 3) principal standard deviations of the
        piece (metres, descending), ``radius`` (n, 1) mean cord length from
        the centroid (metres), ``cord_cv`` (n, 1) coefficient of variation of
        the cord lengths.
    """

    interval: np.ndarray
    mu_range: np.ndarray
    centroid: np.ndarray
    area: np.ndarray
    mu_length: np.ndarray
    parent: np.ndarray
    edges: np.ndarray
    attributes: dict

    @property
    def n_nodes(self):
        """Number of nodes."""
        return int(self.interval.shape[0])


@dataclasses.dataclass(frozen=True, eq=False)
class ReebGraph:
    """Multiresolution Reeb graph: ``levels[r]`` has ``2**r`` intervals, ``levels[0]`` coarsest."""

    levels: tuple
    frame: int = 0


@dataclasses.dataclass(frozen=True, eq=False)
class Topology:
    """Topology of one level (Sec 2.3 conditions).

    Attributes
    ----------
    n_nodes : int
    n_edges : int
    n_end : int
        End-points: nodes of degree 1.
    branch_degrees : tuple of int
        Degrees of the branch points (degree >= 3), descending. Collapsing
        degree-2 chains does not change them.
    n_loops : int
        Independent cycles ``e - n + c``.
    n_components : int
    """

    n_nodes: int
    n_edges: int
    n_end: int
    branch_degrees: tuple
    n_loops: int
    n_components: int


@dataclasses.dataclass(frozen=True, eq=False)
class CollapsedGraph:
    """A level with its chains of degree-2 nodes collapsed.

    Attributes
    ----------
    nodes : ndarray of int64, shape (k,)
        Kept nodes (degree != 2, plus the smallest node of each pure cycle), ascending.
    edges : ndarray of int64, shape (q, 2)
        One row per chain, as original node ids, ``edges[:, 0] <= edges[:, 1]``;
        parallel chains give repeated rows and a pure cycle a self edge, so that
        ``q - k + components`` is still the number of loops.
    paths : tuple of ndarray of int64
        The nodes along each chain, both ends included, from ``edges[i, 0]``.
    """

    nodes: np.ndarray
    edges: np.ndarray
    paths: tuple


def smooth_mu(faces, mu_n, *, iterations, weight=_DEFAULT.smooth_weight):
    """Laplacian smoothing of a vertex function over the mesh, range preserved.

    Parameters
    ----------
    faces : ndarray of int64, shape (m, 3)
    mu_n : ndarray of float64, shape (n,)
    iterations : int
        Passes of ``mu <- (1 - weight) mu + weight * mean(neighbours)``.
    weight : float

    Returns
    -------
    ndarray of float64, shape (n,)
        Smoothed values, affinely rescaled to the input's min and max so the
        interval split still spans the same range.

    Examples
    --------
    >>> faces = np.array([[0, 1, 2], [1, 3, 2]])
    >>> smooth_mu(faces, np.array([0.0, 0.5, 0.5, 1.0]), iterations=2).round(3)
    array([0. , 0.5, 0.5, 1. ])
    """
    mu = np.asarray(mu_n, dtype=np.float64).copy()
    faces = np.asarray(faces, dtype=np.int64)
    if iterations <= 0 or mu.size == 0 or faces.size == 0:
        return mu
    n = mu.shape[0]
    e = _unique_edges(faces)
    adj = coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                     shape=(n, n)).tocsr()
    deg = np.asarray(adj.sum(axis=1)).ravel()
    lo, hi = mu.min(), mu.max()
    has = deg > 0
    for _ in range(iterations):
        avg = np.where(has, adj @ mu / np.where(has, deg, 1.0), mu)
        mu = (1.0 - weight) * mu + weight * avg
    slo, shi = mu.min(), mu.max()
    if shi > slo:
        mu = lo + (mu - slo) * ((hi - lo) / (shi - slo))
    return mu


def build_reeb_graph(vertices, faces, mu_n, *, params=None, frame=0):
    """Multiresolution Reeb graph of a mesh for a normalised function (Sec 2.2).

    Parameters
    ----------
    vertices : ndarray of float64, shape (n, 3)
    faces : ndarray of int64, shape (m, 3)
    mu_n : ndarray of float64, shape (n,)
        Normalised mu (Eq 1 through ``normalize_mu``); values are clipped to [0, 1].
    params : ReebParams, optional
    frame : int
        Stored in the result.

    Returns
    -------
    ReebGraph
        ``params.resolution + 1`` levels.

    Notes
    -----
    mu is the geodesic integral of Eq 1. A node groups surface points whose mu
    lies in one interval and which are connected there, which is the
    condition of Eq 5 with mu_span the interval width ``2**-R``.

    Pruning runs on the finest level before the coarser levels are made from
    it, so all levels agree: a leaf branch (the chain from a degree-1 node to
    the first node of degree >= 3) whose mu_n reaches less than
    ``prune_span`` times the mu_n range beyond that branch node, or whose area
    share is below ``prune_area``, is merged into the branch node, shortest
    first. A merged node keeps its interval; its ``mu_range`` then extends
    past the interval. Leaves of a graph that is a single path are never
    pruned.

    References
    ----------
    .. [1] M. Hilaga, Y. Shinagawa, T. Kohmura, T. L. Kunii, "Topology matching
       for fully automatic similarity estimation of 3D shapes", SIGGRAPH 2001.
    .. [2] T. Tung, F. Schmitt, "The augmented multiresolution Reeb graph
       approach for content-based retrieval of 3D shapes", IJSM 2005.

    Examples
    --------
    A strip of two triangles with mu rising along x is a path of two nodes at R = 1:

    >>> v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.]])
    >>> f = np.array([[0, 1, 2], [1, 3, 2]])
    >>> g = build_reeb_graph(v, f, np.array([0, 1, 0, 1.]), params=ReebParams(resolution=1))
    >>> [lv.n_nodes for lv in g.levels], g.levels[1].edges.tolist()
    ([1, 2], [[0, 1]])
    """
    params = ReebParams() if params is None else params
    if params.method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {params.method!r}")
    vertices, faces, mu = _check_inputs(vertices, faces, mu_n)
    if params.smooth_iterations > 0:
        mu = smooth_mu(faces, mu, iterations=params.smooth_iterations, weight=params.smooth_weight)
    n_int = 2 ** params.resolution
    if params.method == "cut":
        elems = _cut_pieces(vertices, faces, mu, n_int)
    else:
        elems = _vertex_elements(vertices, faces, mu, n_int)
    label, interval, edges = elems["label"], elems["interval"], elems["edges"]
    if params.prune_span > 0 or params.prune_area > 0:
        label, interval, edges = _prune(label, interval, edges, elems, params)
    levels = []
    parent_of = []
    labels_per_level = [label]
    intervals_per_level = [interval]
    edges_per_level = [edges]
    for _ in range(params.resolution):
        par, iv, ed = _coarsen(intervals_per_level[-1], edges_per_level[-1])
        parent_of.append(par)
        labels_per_level.append(par[labels_per_level[-1]])
        intervals_per_level.append(iv)
        edges_per_level.append(ed)
    parent_of.append(None)
    for r in range(params.resolution + 1):
        idx = params.resolution - r
        par = parent_of[idx]
        levels.append(_level(elems, labels_per_level[idx], intervals_per_level[idx],
                             edges_per_level[idx], par))
    return ReebGraph(levels=tuple(levels), frame=int(frame))


def topology(level):
    """End-points, branch points and loops of one level (Sec 2.3).

    Parameters
    ----------
    level : ReebLevel

    Returns
    -------
    Topology

    Examples
    --------
    >>> lv = _toy_level(4, [[0, 1], [1, 2], [1, 3]])
    >>> t = topology(lv)
    >>> t.n_end, t.branch_degrees, t.n_loops
    (3, (3,), 0)
    """
    n = level.n_nodes
    edges = np.asarray(level.edges, dtype=np.int64).reshape(-1, 2)
    deg = np.bincount(edges.ravel(), minlength=n)
    n_comp = _n_components(n, edges)
    return Topology(n_nodes=n, n_edges=int(len(edges)), n_end=int(np.sum(deg == 1)),
                    branch_degrees=tuple(int(d) for d in sorted(deg[deg >= 3], reverse=True)),
                    n_loops=int(len(edges) - n + n_comp), n_components=n_comp)


def collapse_chains(level):
    """Collapse chains of degree-2 nodes into single edges.

    Parameters
    ----------
    level : ReebLevel or ndarray of int64, shape (e, 2)
        A level, or its edge array (nodes are then ``0..max+1``).

    Returns
    -------
    CollapsedGraph

    Examples
    --------
    >>> c = collapse_chains(_toy_level(5, [[0, 1], [1, 2], [2, 3], [2, 4]]))
    >>> c.nodes.tolist(), c.edges.tolist(), [p.tolist() for p in c.paths]
    ([0, 2, 3, 4], [[0, 2], [2, 3], [2, 4]], [[0, 1, 2], [2, 3], [2, 4]])
    """
    if isinstance(level, ReebLevel):
        n, edges = level.n_nodes, np.asarray(level.edges, dtype=np.int64).reshape(-1, 2)
    else:
        edges = np.asarray(level, dtype=np.int64).reshape(-1, 2)
        n = int(edges.max()) + 1 if edges.size else 0
    adj = [[] for _ in range(n)]
    for i, (u, v) in enumerate(edges.tolist()):
        adj[u].append((v, i))
        adj[v].append((u, i))
    deg = np.array([len(a) for a in adj], dtype=np.int64)
    key = deg != 2
    used = np.zeros(len(edges), dtype=bool)
    rows, paths = [], []

    def walk(start, v, e):
        path = [start]
        while True:
            used[e] = True
            path.append(v)
            if key[v]:
                return path
            nxt = [(w, f) for w, f in adj[v] if not used[f]]
            if not nxt:
                return path
            v, e = nxt[0]

    for s in np.flatnonzero(key).tolist():
        for v, e in adj[s]:
            if not used[e]:
                paths.append(walk(s, v, e))
    for s in range(n):
        # Components that are pure cycles have no key node: keep their smallest node.
        if not key[s] and any(not used[e] for _, e in adj[s]):
            key[s] = True
            v, e = next((w, f) for w, f in adj[s] if not used[f])
            paths.append(walk(s, v, e))
    out_paths = []
    for p in paths:
        if p[0] > p[-1]:
            p = p[::-1]
        rows.append((p[0], p[-1]))
        out_paths.append(np.asarray(p, dtype=np.int64))
    order = sorted(range(len(rows)), key=lambda i: (rows[i], out_paths[i].tolist()))
    edges_out = np.asarray([rows[i] for i in order], dtype=np.int64).reshape(-1, 2)
    return CollapsedGraph(nodes=np.flatnonzero(key).astype(np.int64), edges=edges_out,
                          paths=tuple(out_paths[i] for i in order))


def graph_to_dict(graph):
    """JSON-ready dict of a :class:`ReebGraph` (see :func:`save_reeb_graph`)."""
    levels = []
    for lv in graph.levels:
        levels.append({
            "interval": lv.interval.tolist(), "mu_range": lv.mu_range.tolist(),
            "centroid": lv.centroid.tolist(), "area": lv.area.tolist(),
            "mu_length": lv.mu_length.tolist(), "parent": lv.parent.tolist(),
            "edges": lv.edges.tolist(),
            "attributes": {k: {"width": int(a.shape[1]), "values": a.tolist()}
                           for k, a in sorted(lv.attributes.items())},
        })
    return {"format": JSON_FORMAT, "version": JSON_VERSION, "frame": int(graph.frame),
            "levels": levels}


def graph_from_dict(obj, *, where="reeb graph"):
    """Inverse of :func:`graph_to_dict`; malformed input raises ReebkinError naming `where`."""
    try:
        if obj.get("format") != JSON_FORMAT:
            raise ValueError(f"format is {obj.get('format')!r}, expected {JSON_FORMAT!r}")
        levels = []
        for d in obj["levels"]:
            n = len(d["interval"])
            attrs = {k: np.asarray(a["values"], dtype=np.float64).reshape(n, int(a["width"]))
                     for k, a in d["attributes"].items()}
            levels.append(ReebLevel(
                interval=np.asarray(d["interval"], dtype=np.int64).reshape(n),
                mu_range=np.asarray(d["mu_range"], dtype=np.float64).reshape(n, 2),
                centroid=np.asarray(d["centroid"], dtype=np.float64).reshape(n, 3),
                area=np.asarray(d["area"], dtype=np.float64).reshape(n),
                mu_length=np.asarray(d["mu_length"], dtype=np.float64).reshape(n),
                parent=np.asarray(d["parent"], dtype=np.int64).reshape(n),
                edges=np.asarray(d["edges"], dtype=np.int64).reshape(-1, 2),
                attributes=attrs))
        return ReebGraph(levels=tuple(levels), frame=int(obj["frame"]))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ReebkinError(f"{where}: not a reebkin Reeb graph ({exc}); "
                           f"rewrite it with 'reebkin reeb'") from None


def save_reeb_graph(path, graph):
    """Write a :class:`ReebGraph` as JSON, atomically.

    The file is ``{"format", "version", "frame", "levels": [...]}`` with one
    object per level holding the :class:`ReebLevel` arrays as nested lists and
    ``attributes`` as ``{name: {"width": k, "values": (n, k) list}}``.
    Floats are written with ``repr`` precision, so the round trip is exact.
    """
    write_json(path, graph_to_dict(graph))


def load_reeb_graph(path):
    """Read a Reeb graph written by :func:`save_reeb_graph`.

    Raises
    ------
    ReebkinError
        Missing or malformed file (the message names it).
    """
    try:
        with open(path) as fh:
            obj = json.load(fh)
    except FileNotFoundError:
        raise ReebkinError(f"{path}: Reeb graph file not found; run 'reebkin reeb' for this frame") from None
    except json.JSONDecodeError as exc:
        raise ReebkinError(f"{path}: not JSON ({exc.msg}); delete it and rerun 'reebkin reeb'") from None
    return graph_from_dict(obj, where=str(path))


# --------------------------------------------------------------------------- internals


def _check_inputs(vertices, faces, mu_n):
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    mu = np.asarray(mu_n, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices must be (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.shape[0] == 0:
        raise ValueError(f"faces must be (m, 3) with m > 0, got {faces.shape}")
    if not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"faces must be integers, got {faces.dtype}")
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError("faces index outside the vertex array")
    if mu.shape != (len(vertices),):
        raise ValueError(f"mu_n must be ({len(vertices)},), got {mu.shape}")
    if not np.all(np.isfinite(mu)):
        raise ValueError("mu_n has non-finite values")
    return vertices, faces, np.clip(mu, 0.0, 1.0)


def _unique_edges(faces):
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    lo, hi = e.min(axis=1), e.max(axis=1)
    # One int64 key per edge: 1-d unique is far faster than unique(axis=0).
    n = int(faces.max()) + 1
    key = np.unique(lo * n + hi)
    return np.stack([key // n, key % n], axis=1)


def _n_components(n, edges):
    if n == 0:
        return 0
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return int(connected_components(g, directed=False)[0])


def _components(n, a, b):
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    return connected_components(g, directed=False)[1].astype(np.int64)


def _pair_edges(u, v):
    """Unique undirected rows (min, max) without self pairs."""
    keep = u != v
    lo, hi = np.minimum(u[keep], v[keep]).astype(np.int64), np.maximum(u[keep], v[keep]).astype(np.int64)
    if len(lo) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    n = int(hi.max()) + 1
    key = np.unique(lo * n + hi)
    return np.stack([key // n, key % n], axis=1)


def _sorted_labels(label, interval_of_label):
    """Renumber nodes by (interval, old label) so the order is readable and deterministic."""
    order = np.lexsort((np.arange(len(interval_of_label)), interval_of_label))
    new = np.empty_like(order)
    new[order] = np.arange(len(order))
    return new[label], interval_of_label[order]


def _interval_span(lo, hi, n_int):
    """First and last interval touched by a closed value range, with the half-open convention."""
    jlo = np.clip(np.floor(lo * n_int).astype(np.int64), 0, n_int - 1)
    jhi = np.clip(np.ceil(hi * n_int).astype(np.int64) - 1, 0, n_int - 1)
    return jlo, np.maximum(jhi, jlo)


def _below(t, a, b, c, pa, pb, pc, area, cen):
    """Area and first moment of the part of each triangle where the linear mu is <= t."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.where(b > a, (t - a) / np.where(b > a, b - a, 1.0), 1.0)
        s2 = np.where(c > a, (t - a) / np.where(c > a, c - a, 1.0), 1.0)
        u1 = np.where(c > b, (c - t) / np.where(c > b, c - b, 1.0), 0.0)
        u2 = np.where(c > a, (c - t) / np.where(c > a, c - a, 1.0), 0.0)
    low = (t > a) & (t <= b)
    mid = (t > b) & (t < c)
    full = t >= c
    a_low = area * s1 * s2
    g_low = pa + ((pb - pa) * s1[:, None] + (pc - pa) * s2[:, None]) / 3.0
    a_sm = area * u1 * u2
    g_sm = pc + ((pb - pc) * u1[:, None] + (pa - pc) * u2[:, None]) / 3.0
    out_a = np.where(low, a_low, np.where(mid, area - a_sm, np.where(full, area, 0.0)))
    mom = np.where(low[:, None], a_low[:, None] * g_low,
                   np.where(mid[:, None], area[:, None] * cen - a_sm[:, None] * g_sm,
                            np.where(full[:, None], area[:, None] * cen, 0.0)))
    return out_a, mom


def _triangle_pairs(faces):
    """Pairs of triangles sharing an edge, with the edge's vertex ids."""
    m = len(faces)
    he = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    he = np.stack([he.min(axis=1), he.max(axis=1)], axis=1)
    tri = np.tile(np.arange(m), 3)
    key = he[:, 0] * (faces.max() + 1) + he[:, 1]
    order = np.argsort(key, kind="stable")
    key, tri, he = key[order], tri[order], he[order]
    # Chain every half-edge to the previous one of the same edge: non-manifold fans stay connected.
    same = np.flatnonzero(key[1:] == key[:-1])
    return tri[same], tri[same + 1], he[same]


def _cut_pieces(vertices, faces, mu, n_int):
    on_cut = (mu > 0) & (mu < 1) & (np.floor(mu * n_int) == mu * n_int)
    mu = np.where(on_cut, mu + MU_NUDGE, mu)
    fv = mu[faces]
    order = np.argsort(fv, axis=1, kind="stable")
    sf = np.take_along_axis(faces, order, axis=1)
    a, b, c = (mu[sf[:, k]] for k in range(3))
    pa, pb, pc = (vertices[sf[:, k]] for k in range(3))
    tri_area = 0.5 * np.linalg.norm(np.cross(pb - pa, pc - pa), axis=1)
    tri_cen = (pa + pb + pc) / 3.0
    jlo, jhi = _interval_span(a, c, n_int)
    counts = jhi - jlo + 1
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    n_pieces = int(counts.sum())
    ptri = np.repeat(np.arange(len(faces)), counts)
    pint = jlo[ptri] + (np.arange(n_pieces) - offsets[ptri])
    t_lo, t_hi = pint / n_int, (pint + 1) / n_int
    args = (a[ptri], b[ptri], c[ptri], pa[ptri], pb[ptri], pc[ptri], tri_area[ptri], tri_cen[ptri])
    a_hi, m_hi = _below(t_hi, *args)
    a_lo, m_lo = _below(t_lo, *args)
    # The last slab is closed above, so whatever lies at mu = 1 belongs to it.
    last = pint == n_int - 1
    a_hi = np.where(last, tri_area[ptri], a_hi)
    m_hi = np.where(last[:, None], tri_area[ptri][:, None] * tri_cen[ptri], m_hi)
    parea = np.maximum(a_hi - a_lo, 0.0)
    pmom = m_hi - m_lo
    pcen = np.where(parea[:, None] > AREA_EPS * np.maximum(tri_area[ptri], 1e-300)[:, None],
                    pmom / np.where(parea > 0, parea, 1.0)[:, None], tri_cen[ptri])
    plo = np.maximum(a[ptri], t_lo)
    phi = np.minimum(c[ptri], t_hi)
    # Same-slab links between pieces of triangles sharing an edge that crosses the slab.
    t1, t2, ev = _triangle_pairs(faces)
    u, v = mu[ev[:, 0]], mu[ev[:, 1]]
    elo, ehi = _interval_span(np.minimum(u, v), np.maximum(u, v), n_int)
    ecount = ehi - elo + 1
    eidx = np.repeat(np.arange(len(t1)), ecount)
    estart = np.concatenate([[0], np.cumsum(ecount)[:-1]])
    ej = elo[eidx] + (np.arange(int(ecount.sum())) - estart[eidx])
    p1 = offsets[t1[eidx]] + ej - jlo[t1[eidx]]
    p2 = offsets[t2[eidx]] + ej - jlo[t2[eidx]]
    comp = _components(n_pieces, p1, p2)
    n_nodes = int(comp.max()) + 1
    node_int = np.zeros(n_nodes, dtype=np.int64)
    node_int[comp] = pint
    label, node_int = _sorted_labels(comp, node_int)
    # Cross-slab links: consecutive pieces of one triangle share a cut segment.
    inner = np.flatnonzero(ptri[1:] == ptri[:-1])
    edges = _pair_edges(label[inner], label[inner + 1])
    return {"label": label, "interval": node_int, "edges": edges, "area": parea,
            "centroid": pcen, "lo": plo, "hi": phi, "total_area": float(tri_area.sum())}


def _vertex_elements(vertices, faces, mu, n_int):
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    tri_area = 0.5 * np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                             vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1)
    varea = np.bincount(faces.ravel(), weights=np.repeat(tri_area / 3.0, 3), minlength=len(vertices))
    vint = np.clip(np.floor(mu * n_int).astype(np.int64), 0, n_int - 1)
    e = _unique_edges(faces)
    same = vint[e[:, 0]] == vint[e[:, 1]]
    comp = _components(len(vertices), e[same, 0], e[same, 1])
    # Unreferenced vertices are not surface: renumber the components of used ones only.
    keep = np.flatnonzero(used)
    uniq, comp_used = np.unique(comp[keep], return_inverse=True)
    node_int = np.zeros(len(uniq), dtype=np.int64)
    node_int[comp_used] = vint[keep]
    label, node_int = _sorted_labels(comp_used, node_int)
    full = np.full(len(vertices), -1, dtype=np.int64)
    full[keep] = label
    cross = ~same
    edges = _pair_edges(full[e[cross, 0]], full[e[cross, 1]])
    return {"label": label, "interval": node_int, "edges": edges, "area": varea[keep],
            "centroid": vertices[keep], "lo": mu[keep], "hi": mu[keep],
            "total_area": float(tri_area.sum())}


def _coarsen(interval, edges):
    """Merge interval pairs: coarse nodes, their intervals, edges, and the fine->coarse parent map."""
    n = len(interval)
    civ = interval // 2
    same = civ[edges[:, 0]] == civ[edges[:, 1]] if len(edges) else np.zeros(0, dtype=bool)
    comp = _components(n, edges[same, 0], edges[same, 1])
    n_c = int(comp.max()) + 1 if n else 0
    node_int = np.zeros(n_c, dtype=np.int64)
    node_int[comp] = civ
    parent, node_int = _sorted_labels(comp, node_int)
    cedges = _pair_edges(parent[edges[:, 0]], parent[edges[:, 1]]) if len(edges) else \
        np.zeros((0, 2), dtype=np.int64)
    return parent, node_int, cedges


def _level(elems, label, interval, edges, parent):
    n = len(interval)
    w = elems["area"]
    cen = elems["centroid"]
    area = np.bincount(label, weights=w, minlength=n)
    safe = np.where(area > 0, area, 1.0)
    mom = np.stack([np.bincount(label, weights=w * cen[:, k], minlength=n) for k in range(3)], axis=1)
    centroid = mom / safe[:, None]
    # Zero-area nodes (degenerate input) take the plain mean of their elements.
    if np.any(area <= 0):
        cnt = np.maximum(np.bincount(label, minlength=n), 1)
        plain = np.stack([np.bincount(label, weights=cen[:, k], minlength=n) for k in range(3)], 1)
        centroid = np.where(area[:, None] > 0, centroid, plain / cnt[:, None])
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, label, elems["lo"])
    np.maximum.at(hi, label, elems["hi"])
    span = hi - lo
    total_span = span.sum()
    mu_length = span / total_span if total_span > 0 else np.full(n, 1.0 / max(n, 1))
    total = area.sum()
    share = area / total if total > 0 else np.full(n, 1.0 / max(n, 1))
    d = cen - centroid[label]
    second = np.stack([np.bincount(label, weights=w * d[:, i] * d[:, j], minlength=n)
                       for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))], axis=1)
    second /= safe[:, None]
    cov = second[:, [0, 1, 2, 1, 3, 4, 2, 4, 5]].reshape(n, 3, 3)
    extent = np.sqrt(np.clip(np.linalg.eigvalsh(cov)[:, ::-1], 0.0, None))
    r = np.linalg.norm(d, axis=1)
    radius = np.bincount(label, weights=w * r, minlength=n) / safe
    var = np.bincount(label, weights=w * (r - radius[label]) ** 2, minlength=n) / safe
    cord_cv = np.where(radius > 0, np.sqrt(var) / np.where(radius > 0, radius, 1.0), 0.0)
    par = np.full(n, -1, dtype=np.int64) if parent is None else np.asarray(parent, dtype=np.int64)
    return ReebLevel(interval=interval.astype(np.int64), mu_range=np.stack([lo, hi], axis=1),
                     centroid=centroid, area=share, mu_length=mu_length, parent=par,
                     edges=edges.astype(np.int64).reshape(-1, 2),
                     attributes={"extent": extent, "radius": radius[:, None],
                                 "cord_cv": cord_cv[:, None]})


def _prune(label, interval, edges, elems, params):
    """Merge short leaf branches into their branch node, shortest first (persistence order)."""
    n = len(interval)
    w = elems["area"]
    area = np.bincount(label, weights=w, minlength=n) / max(elems["total_area"], 1e-300)
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, label, elems["lo"])
    np.maximum.at(hi, label, elems["hi"])
    mu_range = max(float(hi.max() - lo.min()), 1e-300)
    adj = [set() for _ in range(n)]
    for u, v in edges.tolist():
        adj[u].add(v)
        adj[v].add(u)
    target = np.arange(n)
    alive = np.ones(n, dtype=bool)
    for _ in range(MAX_PRUNE_PASSES):
        best = None
        for leaf in np.flatnonzero(alive).tolist():
            if len(adj[leaf]) != 1:
                continue
            path, prev, cur = [leaf], leaf, next(iter(adj[leaf]))
            while len(adj[cur]) == 2:
                path.append(cur)
                prev, cur = cur, next(x for x in adj[cur] if x != prev)
            if len(adj[cur]) < 3:
                continue  # the component is a path: its ends are genuine
            b = cur
            span = max(max(hi[p] - hi[b], lo[b] - lo[p], 0.0) for p in path) / mu_range
            a = float(area[path].sum())
            short = (params.prune_span > 0 and span < params.prune_span) or \
                    (params.prune_area > 0 and a < params.prune_area)
            if short and (best is None or (span, a) < best[0]):
                best = ((span, a), path, b)
        if best is None:
            break
        _, path, b = best
        for p in path:
            for q in adj[p]:
                adj[q].discard(p)
            adj[p] = set()
            alive[p] = False
            target[p] = b
            lo[b], hi[b] = min(lo[b], lo[p]), max(hi[b], hi[p])
            area[b] += area[p]
    # Resolve merge chains (a branch node may itself be merged later).
    while True:
        nxt = target[target]
        if np.array_equal(nxt, target):
            break
        target = nxt
    keep = np.flatnonzero(alive)
    new = np.full(n, -1, dtype=np.int64)
    new[keep] = np.arange(len(keep))
    relabel = new[target]
    new_edges = _pair_edges(relabel[edges[:, 0]], relabel[edges[:, 1]]) if len(edges) else edges
    return relabel[label], interval[keep], new_edges


def _toy_level(n, edges):
    """A level with `n` equal nodes and the given edges (doctests and tests)."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    return ReebLevel(interval=np.arange(n, dtype=np.int64), mu_range=np.zeros((n, 2)),
                     centroid=np.zeros((n, 3)), area=np.full(n, 1.0 / n),
                     mu_length=np.full(n, 1.0 / n), parent=np.full(n, -1, dtype=np.int64),
                     edges=e, attributes={})
