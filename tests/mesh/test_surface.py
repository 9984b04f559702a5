"""Tests of reebkin.mesh.surface: marching cubes, components, checks, smoothing, decimation."""

import logging

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.mesh.surface import (MeshParams, SurfaceCheck, _closed_twins, _compact, _count_defects, _face_areas,
                                  _largest_component, _mean_operator, _repair, _signed_volume, check_surface,
                                  extract_surface, taubin_smooth)

# Voxel ball of radius 12 voxels: its marching-cubes volume is within this of the ball's.
VOLUME_RTOL = 0.03
RAW = MeshParams(smoothing_iterations=0, target_vertices=0)
SMOOTH = MeshParams(target_vertices=0)
TET = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])


def ball(radius, centre, shape):
    idx = np.indices(shape).transpose(1, 2, 3, 0)
    return np.linalg.norm(idx - np.asarray(centre), axis=-1) <= radius


def volume(v, f):
    t = v[f]
    return np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0


def n_components(f, n):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    return connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)))[0]


@pytest.mark.parametrize("params", [RAW, SMOOTH])
def test_ball_is_one_closed_manifold_of_the_right_volume_and_place(params):
    vs, r = 0.01, 12
    origin = np.array([1.0, -2.0, 0.5])
    v, f = extract_surface(ball(r, (15, 16, 17), (31, 33, 35)), origin, vs, params=params)
    assert v.dtype == np.float64 and f.dtype == np.int64 and f.shape[1] == 3
    assert check_surface(f).ok and n_components(f, len(v)) == 1
    assert len(np.unique(f)) == len(v)
    # Outward winding gives a positive signed volume.
    np.testing.assert_allclose(volume(v, f), 4 / 3 * np.pi * (r * vs) ** 3, rtol=VOLUME_RTOL)
    np.testing.assert_allclose(v.mean(axis=0), origin + vs * np.array([15, 16, 17]), atol=0.2 * vs)
    radii = np.linalg.norm(v - (origin + vs * np.array([15, 16, 17])), axis=1)
    assert np.abs(radii - r * vs).max() < 1.0 * vs


def test_smoothing_makes_the_ball_rounder_without_shrinking():
    occ = ball(12, (15, 15, 15), (31, 31, 31))
    raw_v, raw_f = extract_surface(occ, np.zeros(3), 0.01, params=RAW)
    v, f = extract_surface(occ, np.zeros(3), 0.01, params=SMOOTH)
    np.testing.assert_array_equal(f, raw_f)
    spread = lambda x: np.linalg.norm(x - 0.15, axis=1).std()
    assert spread(v) < 0.7 * spread(raw_v)
    np.testing.assert_allclose(volume(v, f), volume(raw_v, raw_f), rtol=0.01)


def test_largest_of_two_blobs_is_kept_and_the_other_logged(caplog):
    occ = ball(8, (10, 10, 10), (40, 21, 21)) | ball(4, (30, 10, 10), (40, 21, 21))
    with caplog.at_level(logging.INFO, logger="reebkin.mesh.surface"):
        v, f = extract_surface(occ, np.zeros(3), 1.0, params=RAW, where="h.npz frame 7")
    assert v[:, 0].max() < 20 and check_surface(f).ok
    assert "h.npz frame 7" in caplog.text and "1 dropped" in caplog.text


def test_surface_is_closed_at_the_grid_border():
    v, f = extract_surface(np.ones((4, 5, 6), bool), np.zeros(3), 1.0, params=RAW)
    assert check_surface(f).ok
    np.testing.assert_allclose(v.min(axis=0), [-0.5, -0.5, -0.5])
    np.testing.assert_allclose(v.max(axis=0), [3.5, 4.5, 5.5])
    np.testing.assert_allclose(volume(v, f), 4 * 5 * 6, rtol=0.08)


@pytest.mark.parametrize("seed", range(6))
def test_noisy_grids_give_closed_manifolds(seed):
    rng = np.random.default_rng(seed)
    occ = rng.random((14, 12, 10)) < rng.uniform(0.3, 0.7)
    _, f = extract_surface(occ, np.zeros(3), 1.0, params=MeshParams(target_vertices=0, defects="error"))
    assert check_surface(f).ok


def test_empty_occupancy_names_the_frame():
    with pytest.raises(ReebkinError, match="^h.npz frame 3: .*empty"):
        extract_surface(np.zeros((3, 3, 3), bool), np.zeros(3), 0.01, params=RAW, where="h.npz frame 3")


@pytest.mark.parametrize("occ, origin, vs", [
    (np.ones((3, 3), bool), np.zeros(3), 0.01),
    (np.ones((3, 3, 3), np.uint8), np.zeros(3), 0.01),
    (np.ones((3, 3, 3), bool), np.zeros(2), 0.01),
    (np.ones((3, 3, 3), bool), np.zeros(3), 0.0),
])
def test_wrong_inputs(occ, origin, vs):
    with pytest.raises(ValueError):
        extract_surface(occ, origin, vs, params=RAW)


def test_input_not_modified_and_deterministic():
    occ = ball(6, (8, 8, 8), (17, 17, 17))
    occ0, origin = occ.copy(), np.array([0.1, 0.2, 0.3])
    a = extract_surface(occ, origin, 0.02, params=SMOOTH)
    b = extract_surface(occ, origin, 0.02, params=SMOOTH)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(occ, occ0)
    np.testing.assert_array_equal(origin, [0.1, 0.2, 0.3])


def test_decimation_reaches_the_target_and_stays_closed():
    occ = ball(14, (16, 16, 16), (33, 33, 33))
    v, f = extract_surface(occ, np.zeros(3), 0.01, params=MeshParams(target_vertices=400))
    assert 300 <= len(v) <= 420 and check_surface(f).ok
    np.testing.assert_allclose(volume(v, f), 4 / 3 * np.pi * 0.14 ** 3, rtol=0.05)


def test_check_surface_counts_each_defect():
    assert check_surface(TET).ok
    assert check_surface(TET[:3]).n_boundary_edges == 3
    flipped = TET.copy()
    flipped[0] = flipped[0, ::-1]
    assert check_surface(flipped).n_misoriented_edges == 3
    bowtie = np.vstack([TET, TET + 3])          # two tetrahedra pinched at vertex 3
    report = check_surface(bowtie)
    assert report.n_nonmanifold_vertices == 1 and report.n_boundary_edges == 0
    fin = np.vstack([TET, [[0, 1, 4]], [[1, 0, 4]]])
    assert check_surface(fin).n_nonmanifold_edges == 1


def test_repair_splits_a_pinched_vertex_and_drops_a_membrane():
    v = np.random.default_rng(0).random((7, 3))
    bowtie = np.vstack([TET, TET + 3, [[0, 1, 2]]])   # plus a duplicate of face 0 reversed
    rv, rf = _repair(v, bowtie)
    assert len(rv) == 8 and check_surface(rf).n_nonmanifold_vertices == 0
    np.testing.assert_array_equal(rv[rf], v[np.vstack([TET[1:], TET + 3])])


def test_taubin_does_not_modify_its_input():
    v = np.eye(4, 3)
    v0 = v.copy()
    out = taubin_smooth(v, TET, iterations=3, lam=0.5, mu=-0.53)
    np.testing.assert_array_equal(v, v0)
    assert out.shape == (4, 3) and not np.allclose(out, v)


# Unit right tetrahedron, outward winding with TET: volume 1/6.
TET_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
FLIPPED = np.vstack([TET[:1, ::-1], TET[1:]])
DEFECTIVE = {
    "closed": (TET, SurfaceCheck(0, 0, 0, 0)),
    "missing face": (TET[:3], SurfaceCheck(3, 0, 0, 0)),
    "duplicated face": (np.vstack([TET, TET[:1]]), SurfaceCheck(0, 3, 3, 0)),
    "flipped face": (FLIPPED, SurfaceCheck(0, 0, 3, 0)),
    "pinched vertex": (np.vstack([TET, TET + 3]), SurfaceCheck(0, 0, 0, 1)),
    # Edge 0-1 used four times, twice in each direction.
    "fin": (np.vstack([TET, [[0, 1, 4]], [[1, 0, 4]]]), SurfaceCheck(0, 1, 2, 0)),
    # Edge 0-0 used once; edge 0-1 four times, twice in each direction.
    "degenerate face": (np.vstack([TET, [[0, 0, 1]]]), SurfaceCheck(1, 1, 2, 0)),
    "no faces": (np.zeros((0, 3), np.int64), SurfaceCheck(0, 0, 0, 0)),
}


@pytest.mark.parametrize("name", DEFECTIVE)
def test_check_surface_known_answers_on_both_paths(name):
    faces, expected = DEFECTIVE[name]
    assert check_surface(faces) == expected
    assert _count_defects(faces, int(faces.max()) + 1 if faces.size else 0) == expected


@pytest.mark.parametrize("name", DEFECTIVE)
def test_closed_twins_only_for_closed_oriented_meshes(name):
    faces, expected = DEFECTIVE[name]
    twin = _closed_twins(faces, int(faces.max()) + 1 if faces.size else 0)
    edge_ok = not (expected.n_boundary_edges or expected.n_nonmanifold_edges or expected.n_misoriented_edges)
    assert (twin is not None) == edge_ok
    if twin is not None:
        # An involution without fixed points; the twin owns the reverse half-edge.
        corners = np.arange(len(twin))
        np.testing.assert_array_equal(twin[twin], corners)
        assert not (twin == corners).any()
        tail, head = faces.ravel(), faces[:, [1, 2, 0]].ravel()
        np.testing.assert_array_equal(tail[twin], head)
        np.testing.assert_array_equal(head[twin], tail)


def _closed_pieces(rng, k):
    """k small closed meshes (marching cubes of random grids), vertex ids one after another."""
    pieces, offset = [], 0
    for _ in range(k):
        occ = rng.random(tuple(rng.integers(2, 5, size=3))) < 0.6
        occ[0, 0, 0] = True
        v, f = extract_surface(occ, np.zeros(3), 1.0, params=RAW)
        pieces.append(f + offset)
        offset += len(v)
    return pieces, offset


def _random_mesh(seed):
    """Closed pieces glued at random vertices (pinches), with random other defects on some seeds."""
    rng = np.random.default_rng(seed)
    pieces, n = _closed_pieces(rng, int(rng.integers(1, 4)))
    faces = np.vstack(pieces)
    relabel = np.arange(n)
    for _ in range(int(rng.integers(0, 4))):
        i, j = rng.integers(0, n, size=2)
        relabel[relabel == relabel[j]] = relabel[i]
    faces = relabel[faces]
    defect = rng.integers(0, 6)
    if defect == 1:
        faces = np.delete(faces, rng.integers(0, len(faces), size=int(rng.integers(1, 3))), axis=0)
    elif defect == 2:
        flip = rng.integers(0, len(faces), size=int(rng.integers(1, 3)))
        faces[flip] = faces[flip, ::-1]
    elif defect == 3:
        faces = np.vstack([faces, faces[rng.integers(0, len(faces), size=1)]])
    return faces


def test_fast_and_slow_checks_agree_on_random_meshes():
    fast_pinched = slow = 0
    for seed in range(60):
        faces = _random_mesh(seed)
        n = int(faces.max()) + 1
        report = check_surface(faces)
        assert report == _count_defects(faces, n), seed
        fast = _closed_twins(faces, n) is not None
        fast_pinched += fast and report.n_nonmanifold_vertices > 0
        slow += not fast
    # Both paths ran, the fast one also on pinched surfaces.
    assert fast_pinched >= 5 and slow >= 5


def _mean_operator_by_sparse_product(faces, n):
    """The umbrella operator built the textbook way (unique edges, sparse product)."""
    import scipy.sparse as sp
    half = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(half, axis=1), axis=0)
    adj = sp.coo_matrix((np.ones(2 * len(edges)), (edges.ravel(), edges[:, ::-1].ravel())), shape=(n, n)).tocsr()
    degree = np.asarray(adj.sum(axis=1)).ravel()
    return sp.diags(1.0 / np.maximum(degree, 1.0)) @ adj


@pytest.mark.parametrize("seed", range(8))
def test_mean_operator_is_the_sparse_product_to_the_bit(seed):
    rng = np.random.default_rng(seed)
    faces = _random_mesh(seed)
    if seed % 2:
        faces = np.vstack([faces, [[0, 0, 1]]])         # a degenerate face: self-loop
    n = int(faces.max()) + 3                             # and two unreferenced vertices
    fast, ref = _mean_operator(faces, n), _mean_operator_by_sparse_product(faces, n)
    np.testing.assert_array_equal(fast.indptr, ref.indptr)
    np.testing.assert_array_equal(fast.indices, ref.indices)
    np.testing.assert_array_equal(fast.data, ref.data)
    v = rng.normal(size=(n, 3))
    out = taubin_smooth(v, faces, iterations=3, lam=0.5, mu=-0.53)
    expected = v.copy()
    for _ in range(3):
        expected += 0.5 * (ref @ expected - expected)
        expected += -0.53 * (ref @ expected - expected)
    np.testing.assert_array_equal(out, expected)


def test_largest_component_keeps_the_vertex_order_and_returns_a_connected_mesh_as_is():
    v = np.random.default_rng(1).random((11, 3))
    big = TET * 2 + 1                       # the tetrahedron on vertices 1, 3, 5, 7
    small = np.array([[2, 4, 6]])           # a small triangle; vertices 0, 8, 9, 10 unused
    v[[2, 4, 6]] = [[0, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]]
    v[[1, 3, 5, 7]] = TET_V
    faces = np.vstack([small, big])
    rv, rf = _largest_component(v, faces, "x")
    np.testing.assert_array_equal(rv, v[[1, 3, 5, 7]])
    np.testing.assert_array_equal(rf, TET)
    assert rf.dtype == np.int64
    sv, sf = _largest_component(TET_V, TET, "x")
    assert sv is TET_V and sf is TET


def test_compact_keeps_the_vertex_order():
    v = np.arange(30.0).reshape(10, 3)
    faces = np.array([[7, 2, 5], [5, 2, 9]])
    cv, cf = _compact(v, faces)
    used, inverse = np.unique(faces, return_inverse=True)
    np.testing.assert_array_equal(cv, v[used])
    np.testing.assert_array_equal(cf, inverse.reshape(faces.shape))


def test_face_areas_and_signed_volume_known_answers():
    areas = _face_areas(TET_V, TET)
    np.testing.assert_allclose(areas, [0.5, 0.5, np.sqrt(3) / 2, 0.5])
    assert _signed_volume(TET_V, TET) == pytest.approx(1 / 6)
    assert _signed_volume(TET_V, TET[:, ::-1]) == pytest.approx(-1 / 6)
    # The same arithmetic as the numpy cross-product form.
    v = np.random.default_rng(0).normal(size=(50, 3))
    f = np.random.default_rng(1).integers(0, 50, size=(200, 3))
    tri = v[f]
    np.testing.assert_array_equal(_face_areas(v, f),
                                  0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1))
