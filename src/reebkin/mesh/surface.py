"""Closed surface mesh of a visual hull: marching cubes, cleanup, smoothing, decimation.

Step (2) of the paper (Sec 2.1): the occupancy grid of one frame becomes one
closed, consistently oriented, manifold triangle mesh in world metres, on
which the geodesic function of Eq 1 is computed.
"""

import dataclasses
import logging

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph
from skimage import measure

from ..errors import ReebkinError
from ..params import param

__all__ = ["MeshParams", "SurfaceCheck", "extract_surface", "check_surface", "taubin_smooth", "prepare_surface"]

log = logging.getLogger(__name__)

# Marching-cubes variant. scikit-image's Lewiner tables resolve ambiguous cubes
# with internal faces that can share an edge four times on noisy hulls; the
# Lorensen tables gave closed manifold meshes on every random grid tried.
_MC_METHOD = "lorensen"
# Rounds of vertex splitting / duplicate-face removal before giving up.
_REPAIR_ROUNDS = 3


@dataclasses.dataclass(frozen=True)
class MeshParams:
    """Surface mesh of each hull frame (marching cubes, Taubin smoothing, decimation)."""

    level: float = param(0.5, "Marching-cubes iso level on the 0/1 occupancy (0.5 = halfway between voxel centres).",
                         exclusive_minimum=0.0, maximum=0.999)
    smoothing_iterations: int = param(5, "Taubin smoothing iterations (lambda then mu step each); 0 = off.",
                                      minimum=0)
    taubin_lambda: float = param(0.5, "Taubin shrinking step factor lambda.", exclusive_minimum=0.0, maximum=1.0)
    taubin_mu: float = param(-0.53, "Taubin inflating step factor mu (negative, |mu| slightly > lambda: no shrinking).",
                             minimum=-1.0, maximum=0.0)
    target_vertices: int = param(5000, "Quadric decimation (Open3D) to about this many vertices, bounding the "
                                 "cost of the geodesic integral; 0 = off. Undecimated 17 mm meshes (about 7000 "
                                 "vertices) cost as much CPU over a run (no Open3D import, slower mu) and gave "
                                 "the walk a mean Edist of 53 mm instead of 44 mm.", minimum=0)
    defects: str = param("repair", "An open or non-manifold surface: 'repair' (split pinched vertices, drop "
                         "duplicate faces, undo a bad decimation) or 'error'.", choices=("repair", "error"))


@dataclasses.dataclass(frozen=True)
class SurfaceCheck:
    """Defect counts of a triangle mesh (all zero for a closed oriented 2-manifold).

    Attributes
    ----------
    n_boundary_edges : int
        Undirected edges used by one face only (holes).
    n_nonmanifold_edges : int
        Undirected edges used by more than two faces.
    n_misoriented_edges : int
        Edges used twice in the same direction (inconsistent winding).
    n_nonmanifold_vertices : int
        Vertices whose faces form more than one fan (pinch points).
    """

    n_boundary_edges: int
    n_nonmanifold_edges: int
    n_misoriented_edges: int
    n_nonmanifold_vertices: int

    @property
    def ok(self):
        """True for a closed, consistently oriented, manifold mesh."""
        return not (self.n_boundary_edges or self.n_nonmanifold_edges
                    or self.n_misoriented_edges or self.n_nonmanifold_vertices)


def extract_surface(occupancy, origin, voxel_size, *, params, where="occupancy"):
    """One closed manifold surface of an occupancy grid, in world metres.

    Parameters
    ----------
    occupancy : (nx, ny, nz) bool ndarray
        Voxel occupancy indexed [x, y, z].
    origin : (3,) float
        World position (metres) of the centre of voxel (0, 0, 0).
    voxel_size : float
        Voxel edge length in metres.
    params : MeshParams
    where : str
        What to name in an error message (file and frame).

    Returns
    -------
    vertices : (n, 3) float64 ndarray
        World metres.
    faces : (m, 3) int64 ndarray
        Counter-clockwise seen from outside (outward normals).

    Raises
    ------
    ReebkinError
        Empty occupancy, or a defective surface under ``defects='error'``.

    Notes
    -----
    Step (2) of Sec 2.1 [1]_: marching cubes [2]_ of the occupancy padded with one
    empty voxel, so the surface closes at the grid border. Only the largest
    connected component (by area) is kept; the others are counted in the log.
    Taubin's lambda/mu smoothing [3]_ removes the voxel staircase without
    shrinking; optional quadric decimation bounds the vertex count for Eq 1.

    References
    ----------
    .. [1] The paper, Sec 2.1, step (2).
    .. [2] W. E. Lorensen, H. E. Cline, "Marching cubes", SIGGRAPH 1987.
    .. [3] G. Taubin, "A signal processing approach to fair surface design",
       SIGGRAPH 1995.

    Examples
    --------
    >>> occ = np.zeros((3, 3, 3), bool); occ[1, 1, 1] = True
    >>> v, f = extract_surface(occ, np.zeros(3), 0.01, params=MeshParams(smoothing_iterations=0))
    >>> v.shape, f.shape, check_surface(f).ok
    ((6, 3), (8, 3), True)
    """
    occupancy = np.asarray(occupancy)
    if occupancy.ndim != 3 or occupancy.dtype != bool:
        raise ValueError(f"occupancy must be a 3-d bool array, got {occupancy.dtype} {occupancy.shape}")
    origin = np.asarray(origin, dtype=np.float64)
    if origin.shape != (3,):
        raise ValueError(f"origin must have shape (3,), got {origin.shape}")
    if not np.isfinite(voxel_size) or voxel_size <= 0:
        raise ValueError(f"voxel_size must be positive, got {voxel_size}")
    if not occupancy.any():
        raise ReebkinError(f"{where}: the occupancy is empty (no voxel set); check this frame's silhouettes and hull")

    padded = np.pad(occupancy, 1).astype(np.float32)
    verts, faces, _, _ = measure.marching_cubes(padded, params.level, method=_MC_METHOD, allow_degenerate=False)
    # Padding shifts voxel (0,0,0) to index 1.
    vertices = origin + (verts.astype(np.float64) - 1.0) * float(voxel_size)
    faces = faces.astype(np.int64)
    if _signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1].copy()

    vertices, faces = _largest_component(vertices, faces, where)
    vertices, faces = _ensure_manifold(vertices, faces, params, where, "marching cubes")
    if params.smoothing_iterations:
        vertices = taubin_smooth(vertices, faces, iterations=params.smoothing_iterations,
                                 lam=params.taubin_lambda, mu=params.taubin_mu)
    if params.target_vertices and len(vertices) > params.target_vertices:
        vertices, faces = _decimate(vertices, faces, params, where)
    return np.ascontiguousarray(vertices, dtype=np.float64), np.ascontiguousarray(faces, dtype=np.int64)


def prepare_surface(vertices, faces, *, params, where="mesh"):
    """A ready-made triangle mesh (a studio's own) made fit for the Reeb stage like a hull's surface.

    Parameters
    ----------
    vertices : (n, 3) float64
        World metres.
    faces : (m, 3) int64
    params : MeshParams
        ``defects`` and ``target_vertices`` apply; no smoothing (the mesh has no voxel staircase).
    where : str

    Returns
    -------
    vertices : (n', 3) float64
    faces : (m', 3) int64
        The largest connected component, outward oriented, closed and manifold (or repaired), and
        decimated to ``target_vertices``.

    Examples
    --------
    >>> import open3d as o3d
    >>> box = o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 1.0)
    >>> v, f = prepare_surface(np.asarray(box.vertices), np.asarray(box.triangles)[:, ::-1],
    ...                        params=MeshParams())
    >>> v.shape, f.shape, bool(_signed_volume(v, f) > 0)
    ((8, 3), (12, 3), True)
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    vertices, faces = _largest_component(vertices, faces, where)
    if _signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1].copy()
    vertices, faces = _ensure_manifold(vertices, faces, params, where, "reading")
    if params.target_vertices and len(vertices) > params.target_vertices:
        vertices, faces = _decimate(vertices, faces, params, where)
    return np.ascontiguousarray(vertices, dtype=np.float64), np.ascontiguousarray(faces, dtype=np.int64)


def check_surface(faces):
    """Count the defects that keep a triangle mesh from being a closed oriented manifold.

    Parameters
    ----------
    faces : (m, 3) int ndarray

    Returns
    -------
    SurfaceCheck

    Notes
    -----
    A closed, consistently oriented mesh (every undirected edge used once in
    each direction) is recognised with one sort and then only needs its
    pinched vertices counted; any other mesh is counted edge by edge.

    Examples
    --------
    >>> tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    >>> check_surface(tet).ok, check_surface(tet[:3]).n_boundary_edges
    (True, 3)
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n = int(faces.max()) + 1 if faces.size else 0
    twin = _closed_twins(faces, n)
    if twin is None:
        return _count_defects(faces, n)
    return SurfaceCheck(n_boundary_edges=0, n_nonmanifold_edges=0, n_misoriented_edges=0,
                        n_nonmanifold_vertices=_n_pinched(faces, twin, n))


def taubin_smooth(vertices, faces, *, iterations, lam, mu):
    """Taubin lambda/mu smoothing with the uniform (umbrella) Laplacian.

    Parameters
    ----------
    vertices : (n, 3) float64 ndarray
    faces : (m, 3) int ndarray
    iterations : int
        Number of (lambda, mu) step pairs.
    lam, mu : float
        Step factors, ``0 < lam < -mu``.

    Returns
    -------
    (n, 3) float64 ndarray
        New array; the input is not modified.

    References
    ----------
    .. [1] G. Taubin, "A signal processing approach to fair surface design",
       SIGGRAPH 1995.

    Examples
    --------
    >>> tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    >>> v = np.eye(4, 3)
    >>> taubin_smooth(v, tet, iterations=1, lam=0.5, mu=-0.53).shape
    (4, 3)
    """
    vertices = np.array(vertices, dtype=np.float64)
    mean = _mean_operator(np.asarray(faces, dtype=np.int64), len(vertices))
    for _ in range(iterations):
        vertices += lam * (mean @ vertices - vertices)
        vertices += mu * (mean @ vertices - vertices)
    return vertices


def _half_edges(faces):
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def _key(pairs, n):
    # One int64 per index pair: 1-d unique is many times faster than unique(axis=0).
    return pairs[:, 0] * n + pairs[:, 1]


def _closed_twins(faces, n):
    """Twin of every corner of a closed, consistently oriented mesh; None for any other mesh.

    Corner ``i = 3 * face + slot`` sits at vertex ``faces.flat[i]`` and owns the
    half-edge to the next vertex of its face; its twin owns the reverse
    half-edge. Sorted by (undirected edge, direction), the half-edges of such a
    mesh come in pairs (edge, forward), (edge, backward), each edge once: a
    hole, a repeated direction, a third face on an edge or a degenerate edge
    breaks the pairing.
    """
    a = faces.ravel()
    b = faces[:, [1, 2, 0]].ravel()
    key = 2 * (np.minimum(a, b) * n + np.maximum(a, b)) + (a > b)
    order = np.argsort(key)
    key = key[order]
    if len(key) % 2 or (key[0::2] & 1).any() or not np.array_equal(key[1::2], key[0::2] + 1):
        return None
    twin = np.empty_like(order)
    twin[order[0::2]] = order[1::2]
    twin[order[1::2]] = order[0::2]
    return twin


def _n_pinched(faces, twin, n):
    """Number of vertices of a closed oriented mesh whose corners form more than one fan.

    Corner (f, s) at vertex a is followed around a by the twin of corner
    (f, s - 1), which owns the edge into a: a permutation of the corners whose
    cycles are the fans. One walk from one corner of each vertex measures its
    fan; the vertex is pinched if that fan misses some of its corners.
    """
    a = faces.ravel()
    nxt = twin.reshape(-1, 3)[:, [2, 0, 1]].ravel()
    count = np.bincount(a, minlength=n)
    start = np.zeros(n, dtype=np.int64)
    start[a] = np.arange(len(a))
    used = count > 0
    start, count = start[used], count[used]
    length = np.ones(len(start), dtype=np.int64)
    corner = nxt[start]
    open_ = corner != start
    # Terminates: nxt is a permutation, so every walk comes back to its start.
    while open_.any():
        length += open_
        corner = np.where(open_, nxt[corner], corner)
        open_ = corner != start
    return int((length < count).sum())


def _count_defects(faces, n):
    """`check_surface` of any mesh, counting every edge and direction."""
    half = _half_edges(faces)
    _, edge_count = np.unique(_key(np.sort(half, axis=1), n), return_counts=True)
    _, directed_count = np.unique(_key(half, n), return_counts=True)
    n_pinched = 0
    if not (directed_count > 1).any():
        n_pinched = int((np.bincount(_fan_labels(faces)[0]) > 1).sum())
    return SurfaceCheck(
        n_boundary_edges=int((edge_count == 1).sum()),
        n_nonmanifold_edges=int((edge_count > 2).sum()),
        n_misoriented_edges=int((directed_count > 1).sum()),
        n_nonmanifold_vertices=n_pinched,
    )


def _mean_operator(faces, n):
    """(n, n) CSR matrix averaging each vertex's edge neighbours (the umbrella operator).

    Built directly as scipy's ``diags(1 / degree) @ adjacency`` stores it: each
    row's neighbours in descending order, weight 1 / degree, a self-loop
    (degenerate face) counting twice. The products of ``mean @ vertices`` are
    then summed in the same order, so the smoothing matches that construction
    to the last bit without its sorts and sparse product.
    """
    a = faces.ravel()
    b = faces[:, [1, 2, 0]].ravel()
    # Both directions of every half-edge, keyed (row, descending column), then deduplicated.
    key = np.concatenate([a * n + (n - 1 - b), b * n + (n - 1 - a)])
    key.sort()
    key = key[np.concatenate([[True], key[1:] != key[:-1]])] if len(key) else key
    row = key // max(n, 1)
    col = n - 1 - key % max(n, 1)
    weight = np.where(row == col, 2.0, 1.0)
    degree = np.bincount(row, weights=weight, minlength=n)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(row, minlength=n))])
    data = (1.0 / np.maximum(degree, 1.0))[row] * weight
    return sp.csr_matrix((data, col, indptr), shape=(n, n))


def _fan_labels(faces):
    """Vertex and fan id of every corner (face-major); fans are cycles of the vertex link.

    Needs each directed edge at most once. Corner (face, slot) at vertex a has
    the link edge b -> c; the next corner around a is the one whose link starts at c.
    """
    a = faces.ravel()
    b = np.roll(faces, -1, axis=1).ravel()
    c = np.roll(faces, -2, axis=1).ravel()
    n = int(a.max()) + 1 if len(a) else 0
    key = a * n + b
    order = np.argsort(key)
    want = a * n + c
    pos = np.minimum(np.searchsorted(key[order], want), len(key) - 1)
    nxt = order[pos]
    hit = key[nxt] == want
    corners = np.arange(len(a))
    link = sp.coo_matrix((np.ones(hit.sum()), (corners[hit], nxt[hit])), shape=(len(a), len(a)))
    _, fan = csgraph.connected_components(link, directed=False)
    # Count fans per vertex: unique (vertex, fan) pairs.
    pairs = np.unique(_key(np.stack([a, fan], axis=1), len(a)))
    return pairs // max(len(a), 1), a, fan


def _corner_coordinates(vertices, faces):
    # (m, 3) x, y and z of the corners: gathering single columns is several
    # times faster than vertices[faces] and its (m, 3, 3) cross products.
    return vertices[:, 0][faces], vertices[:, 1][faces], vertices[:, 2][faces]


def _signed_volume(vertices, faces):
    # Enclosed volume, sum of p0 . (p1 x p2) / 6; the caller needs only its sign (the winding).
    x, y, z = _corner_coordinates(vertices, faces)
    cx = y[:, 1] * z[:, 2] - z[:, 1] * y[:, 2]
    cy = z[:, 1] * x[:, 2] - x[:, 1] * z[:, 2]
    cz = x[:, 1] * y[:, 2] - y[:, 1] * x[:, 2]
    return float((x[:, 0] * cx + y[:, 0] * cy + z[:, 0] * cz).sum() / 6.0)


def _face_areas(vertices, faces):
    # 0.5 * norm(cross(p1 - p0, p2 - p0)) with the same products and sums in the same
    # order, so the areas, and the component kept by area, are those of the numpy calls.
    x, y, z = _corner_coordinates(vertices, faces)
    ux, uy, uz = x[:, 1] - x[:, 0], y[:, 1] - y[:, 0], z[:, 1] - z[:, 0]
    wx, wy, wz = x[:, 2] - x[:, 0], y[:, 2] - y[:, 0], z[:, 2] - z[:, 0]
    cx = uy * wz - uz * wy
    cy = uz * wx - ux * wz
    cz = ux * wy - uy * wx
    return 0.5 * np.sqrt(cx * cx + cy * cy + cz * cz)


def _largest_component(vertices, faces, where):
    if not len(faces):
        raise ReebkinError(f"{where}: no surface faces left; check the hull of this frame")
    n, m = len(vertices), len(faces)
    # Vertex-face incidence graph (vertex nodes first, then one node per face):
    # its CSR needs no sorting, and components are numbered by their lowest
    # vertex as in the vertex graph.
    indptr = np.concatenate([np.zeros(n, dtype=np.int64), np.arange(0, 3 * m + 1, 3)])
    graph = sp.csr_matrix((np.ones(3 * m), faces.ravel(), indptr), shape=(n + m, n + m))
    n_comp, label = csgraph.connected_components(graph, directed=False)
    if n_comp == 1:
        # Connected, so every vertex is used: nothing to drop or renumber.
        return vertices, faces
    face_label = label[n:]
    used = np.bincount(face_label, minlength=n_comp) > 0
    n_dropped = int(used.sum()) - 1
    if n_dropped:
        area = np.bincount(face_label, weights=_face_areas(vertices, faces), minlength=n_comp)
        log.info("%s: kept the largest of %d surface components (%d dropped, %.1f%% of the area)",
                 where, n_dropped + 1, n_dropped, 100.0 * (1.0 - area.max() / area.sum()))
        faces = faces[face_label == np.argmax(area)]
    return _compact(vertices, faces)


def _compact(vertices, faces):
    """Drop unreferenced vertices and renumber the faces, keeping the vertex order."""
    keep = np.zeros(len(vertices), dtype=bool)
    keep[faces.ravel()] = True
    new_index = np.cumsum(keep) - 1
    return vertices[keep], new_index[faces].astype(np.int64)


def _ensure_manifold(vertices, faces, params, where, step):
    report = check_surface(faces)
    if report.ok:
        return vertices, faces
    if params.defects == "error":
        raise ReebkinError(f"{where}: the surface after {step} is not a closed manifold ({report}); "
                           "set mesh defects: repair or check the hull")
    for _ in range(_REPAIR_ROUNDS):
        vertices, faces = _repair(vertices, faces)
        vertices, faces = _largest_component(vertices, faces, where)
        report = check_surface(faces)
        if report.ok:
            log.info("%s: repaired the surface after %s", where, step)
            return vertices, faces
    raise ReebkinError(f"{where}: the surface after {step} is not a closed manifold even after repair "
                       f"({report}); check the hull (voxel size, noise)")


def _repair(vertices, faces):
    """Drop duplicated faces (internal membranes) and split pinched vertices into one per fan."""
    n = len(vertices)
    tri = np.sort(faces, axis=1)
    _, inverse, count = np.unique((tri[:, 0] * n + tri[:, 1]) * n + tri[:, 2], return_inverse=True,
                                  return_counts=True)
    faces = faces[count[inverse.ravel()] == 1]
    _, directed_count = np.unique(_key(_half_edges(faces), n), return_counts=True)
    if (directed_count > 1).any() or not len(faces):
        return vertices, faces
    _, corner_vertex, fan = _fan_labels(faces)
    pairs, new_index = np.unique(_key(np.stack([corner_vertex, fan], axis=1), 3 * len(faces)),
                                 return_inverse=True)
    return vertices[pairs // (3 * len(faces))], new_index.reshape(faces.shape).astype(np.int64)


def _decimate(vertices, faces, params, where):
    # Open3D costs about a second to import; only the mesh stage with decimation pays it.
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(vertices),
                                     o3d.utility.Vector3iVector(faces.astype(np.int32)))
    # A closed genus-0 mesh has F = 2V - 4 faces.
    mesh = mesh.simplify_quadric_decimation(target_number_of_triangles=max(4, 2 * params.target_vertices - 4))
    mesh.remove_degenerate_triangles()
    mesh.remove_duplicated_triangles()
    mesh.remove_unreferenced_vertices()
    # Copies: the mesh may come back unchanged, and must not share Open3D's memory.
    dec_v = np.array(mesh.vertices, dtype=np.float64)
    dec_f = np.array(mesh.triangles, dtype=np.int64)
    try:
        dec_v, dec_f = _largest_component(dec_v, dec_f, where)
        return _ensure_manifold(dec_v, dec_f, params, where, "decimation")
    except ReebkinError:
        if params.defects == "error":
            raise
        log.warning("%s: decimation gave a defective surface; keeping the %d-vertex mesh", where, len(vertices))
        return vertices, faces
