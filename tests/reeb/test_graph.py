"""Multiresolution Reeb graph: known topologies of analytic shapes, invariants, JSON round trip."""

import dataclasses

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.reeb.graph import (ReebParams, build_reeb_graph, collapse_chains, load_reeb_graph,
                                save_reeb_graph, smooth_mu, topology, _toy_level)

#: Options under test: the default, and the naive construction for contrast.
CUT = ReebParams(resolution=6, smooth_iterations=5)


def _topologies(graph, first=1):
    return [topology(lv) for lv in graph.levels[first:]]


def _first_level(mu_n, occupied):
    """Coarsest level at which mu_n (in [0, 1 - min/max]) occupies at least `occupied` intervals."""
    return int(np.floor(np.log2((occupied - 1) / mu_n.max()))) + 1


@pytest.mark.parametrize("params", [CUT, ReebParams(resolution=6)], ids=["smooth", "default"])
def test_capsule_is_a_path_at_every_level(capsule_mesh, params):
    g = build_reeb_graph(*capsule_mesh, params=params)
    first = _first_level(capsule_mesh[2], 2)
    assert g.levels[first - 1].n_nodes == 1 and len(np.unique(g.levels[first].interval)) == 2
    for r, t in enumerate(_topologies(g, first=first), start=first):
        assert (t.n_end, t.branch_degrees, t.n_loops, t.n_components) == (2, (), 0, 1), r


def test_capsule_naive_labelling_fragments(capsule_mesh):
    naive = build_reeb_graph(*capsule_mesh, params=dataclasses.replace(CUT, method="label"))
    cut = build_reeb_graph(*capsule_mesh, params=CUT)
    assert topology(naive.levels[-1]).n_loops > 10
    assert naive.levels[-1].n_nodes > 3 * cut.levels[-1].n_nodes


@pytest.mark.parametrize("params", [CUT, ReebParams(resolution=6)], ids=["smooth", "default"])
def test_star_has_five_end_points_and_sec23_branches(star_mesh, params):
    g = build_reeb_graph(*star_mesh, params=params)
    for t in _topologies(g, first=_first_level(star_mesh[2], 2)):
        assert t.n_end == 5 and t.n_loops == 0
        assert t.branch_degrees in ((5,), (4, 3), (3, 3, 3))
    fine = topology(g.levels[-1])
    assert fine.branch_degrees in ((4, 3), (3, 3, 3))
    c = collapse_chains(g.levels[-1])
    assert len(c.nodes) == 5 + len(fine.branch_degrees)
    assert len(c.edges) == len(c.nodes) - 1


@pytest.mark.parametrize("params", [CUT, ReebParams(resolution=6)], ids=["smooth", "default"])
def test_torus_has_one_loop(torus_mesh, params):
    g = build_reeb_graph(*torus_mesh, params=params)
    # mu_n spans [0, 1 - min/max]: the cycle shows once three intervals are occupied.
    first = _first_level(torus_mesh[2], 3)
    assert 1 < first < len(g.levels)
    assert [t.n_loops for t in _topologies(g, first=first)] == [1] * (len(g.levels) - first)


def test_pruning_removes_end_points(capsule_mesh):
    raw = build_reeb_graph(*capsule_mesh, params=dataclasses.replace(CUT, prune_span=0.0,
                                                                     smooth_iterations=0))
    pruned = build_reeb_graph(*capsule_mesh, params=CUT)
    assert topology(raw.levels[-1]).n_end > 2
    assert topology(pruned.levels[-1]).n_end == 2


@pytest.mark.parametrize("method", ["cut", "label"])
def test_level_invariants(star_mesh, method):
    params = dataclasses.replace(CUT, method=method)
    g = build_reeb_graph(*star_mesh, params=params)
    assert len(g.levels) == params.resolution + 1
    for r, lv in enumerate(g.levels):
        n = lv.n_nodes
        assert lv.interval.dtype == np.int64 and lv.edges.dtype == np.int64
        assert np.all((lv.interval >= 0) & (lv.interval < 2 ** r))
        assert lv.area.sum() == pytest.approx(1.0, abs=1e-12)
        assert lv.mu_length.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(lv.edges[:, 0] < lv.edges[:, 1])
        assert len(np.unique(lv.edges, axis=0)) == len(lv.edges)
        for k, a in lv.attributes.items():
            assert a.shape[0] == n and a.dtype == np.float64 and np.all(np.isfinite(a)), k
        if r == 0:
            assert np.all(lv.parent == -1)
        else:
            coarse = g.levels[r - 1]
            assert np.all((lv.parent >= 0) & (lv.parent < coarse.n_nodes))
            # The parent's interval contains the child's; every coarse node has a child.
            assert np.array_equal(coarse.interval[lv.parent], lv.interval // 2)
            assert set(lv.parent.tolist()) == set(range(coarse.n_nodes))
            assert np.allclose(np.bincount(lv.parent, weights=lv.area, minlength=coarse.n_nodes),
                               coarse.area)


def test_cut_pieces_lie_inside_their_interval(capsule_mesh):
    g = build_reeb_graph(*capsule_mesh, params=dataclasses.replace(CUT, prune_span=0.0))
    for r, lv in enumerate(g.levels):
        k = 2 ** r
        assert np.all(lv.mu_range[:, 0] >= lv.interval / k - 1e-8)
        assert np.all(lv.mu_range[:, 1] <= (lv.interval + 1) / k + 1e-8)


def test_cut_areas_are_exact_on_a_flat_strip():
    # A unit square in two triangles with mu = x: each of 4 slabs has area 1/4, centroid x at its middle.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.]])
    f = np.array([[0, 1, 2], [1, 3, 2]])
    g = build_reeb_graph(v, f, v[:, 0].copy(), params=ReebParams(resolution=2, prune_span=0.0))
    fine = g.levels[2]
    assert np.allclose(fine.area, 0.25)
    assert np.allclose(fine.centroid[:, 0], [0.125, 0.375, 0.625, 0.875])
    assert np.allclose(fine.centroid[:, 1], 0.5)
    assert fine.edges.tolist() == [[0, 1], [1, 2], [2, 3]]
    assert np.allclose(fine.mu_length, 0.25)


def test_centroids_of_a_symmetric_capsule(capsule_mesh):
    g = build_reeb_graph(*capsule_mesh, params=CUT)
    assert np.allclose(g.levels[0].centroid, capsule_mesh[0].mean(axis=0), atol=0.01)
    ext = g.levels[0].attributes["extent"][0]
    assert ext[0] > ext[1] >= ext[2] > 0


def test_inputs_not_modified_and_deterministic(star_mesh):
    v, f, mu = (a.copy() for a in star_mesh)
    g1 = build_reeb_graph(v, f, mu, params=CUT)
    g2 = build_reeb_graph(v, f, mu, params=CUT)
    for a, b, orig in zip((v, f, mu), star_mesh, star_mesh):
        assert np.array_equal(a, orig)
    for l1, l2 in zip(g1.levels, g2.levels):
        assert np.array_equal(l1.edges, l2.edges) and np.array_equal(l1.centroid, l2.centroid)


@pytest.mark.parametrize("bad", [
    dict(vertices=np.zeros((3, 2))),
    dict(faces=np.zeros((0, 3), dtype=np.int64)),
    dict(faces=np.array([[0, 1, 7]])),
    dict(faces=np.array([[0.0, 1.0, 2.0]])),
    dict(mu_n=np.zeros(2)),
    dict(mu_n=np.array([0.0, np.nan, 1.0])),
])
def test_bad_inputs_raise(bad):
    args = dict(vertices=np.eye(3), faces=np.array([[0, 1, 2]]), mu_n=np.array([0.0, 0.5, 1.0]))
    args.update(bad)
    with pytest.raises(ValueError):
        build_reeb_graph(args["vertices"], args["faces"], args["mu_n"])


def test_unknown_method_raises():
    with pytest.raises(ValueError, match="cut"):
        build_reeb_graph(np.eye(3), np.array([[0, 1, 2]]), np.zeros(3),
                         params=ReebParams(method="voxel"))


def test_single_triangle_and_constant_mu():
    g = build_reeb_graph(np.eye(3), np.array([[0, 1, 2]]), np.full(3, 0.5),
                         params=ReebParams(resolution=3))
    assert [lv.n_nodes for lv in g.levels] == [1, 1, 1, 1]
    assert g.levels[3].interval.tolist() == [4]
    assert g.levels[3].area.tolist() == [1.0]


def test_mu_exactly_on_a_cut_level():
    # Vertices on the boundary 1/2 must neither split the strip nor lose the link.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.], [2, 0, 0], [2, 1, 0]])
    f = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3], [4, 5, 3]])
    mu = np.array([0.0, 0.5, 0.0, 0.5, 1.0, 1.0])
    g = build_reeb_graph(v, f, mu, params=ReebParams(resolution=1, prune_span=0.0))
    t = topology(g.levels[1])
    assert (t.n_nodes, t.n_end, t.n_components) == (2, 2, 1)
    assert g.levels[1].area == pytest.approx([0.5, 0.5], abs=1e-6)


def test_smooth_mu_keeps_range_and_input():
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    mu = np.array([0.0, 0.9, 0.1, 1.0])
    out = smooth_mu(faces, mu, iterations=3)
    assert out.min() == pytest.approx(0.0) and out.max() == pytest.approx(1.0)
    assert mu.tolist() == [0.0, 0.9, 0.1, 1.0]
    assert np.array_equal(smooth_mu(faces, mu, iterations=0), mu)


@pytest.mark.parametrize("edges, expected", [
    ([], (0, (), 0, 3)),
    ([[0, 1]], (2, (), 0, 2)),
    ([[0, 1], [1, 2], [0, 2]], (0, (), 1, 1)),
    ([[0, 1], [0, 2]], (2, (), 0, 1)),
])
def test_topology_known_answers(edges, expected):
    t = topology(_toy_level(3, edges))
    assert (t.n_end, t.branch_degrees, t.n_loops, t.n_components) == expected


def test_collapse_chains_loop_and_cycle():
    # Two branch points joined by two chains (a loop), plus a separate pure 3-cycle.
    lv = _toy_level(9, [[0, 1], [1, 2], [0, 3], [3, 2], [0, 4], [2, 5], [6, 7], [7, 8], [6, 8]])
    c = collapse_chains(lv)
    assert c.nodes.tolist() == [0, 2, 4, 5, 6]
    assert c.edges.tolist() == [[0, 2], [0, 2], [0, 4], [2, 5], [6, 6]]
    assert len(c.edges) - len(c.nodes) + 2 == topology(lv).n_loops == 2
    assert [p.tolist() for p in c.paths][:2] == [[0, 1, 2], [0, 3, 2]]


def test_json_round_trip(tmp_path, star_mesh):
    g = build_reeb_graph(*star_mesh, params=CUT, frame=12)
    path = tmp_path / "000012.reeb.json"
    save_reeb_graph(path, g)
    h = load_reeb_graph(path)
    assert h.frame == 12 and len(h.levels) == len(g.levels)
    for a, b in zip(g.levels, h.levels):
        for name in ("interval", "mu_range", "centroid", "area", "mu_length", "parent", "edges"):
            x, y = getattr(a, name), getattr(b, name)
            assert x.dtype == y.dtype and np.array_equal(x, y), name
        assert a.attributes.keys() == b.attributes.keys()
        assert all(np.array_equal(a.attributes[k], b.attributes[k]) for k in a.attributes)


def test_json_round_trip_of_empty_edges(tmp_path):
    g = build_reeb_graph(np.eye(3), np.array([[0, 1, 2]]), np.zeros(3), params=ReebParams(resolution=1))
    save_reeb_graph(tmp_path / "g.json", g)
    h = load_reeb_graph(tmp_path / "g.json")
    assert h.levels[1].edges.shape == (0, 2) and h.levels[1].attributes["extent"].shape == (1, 3)


@pytest.mark.parametrize("text", ["{", '{"format": "other"}', '{"format": "reebkin.reeb_graph"}'])
def test_load_malformed_raises_reebkin_error(tmp_path, text):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(ReebkinError, match="bad.json"):
        load_reeb_graph(p)


def test_load_missing_raises_reebkin_error(tmp_path):
    with pytest.raises(ReebkinError, match="missing.json"):
        load_reeb_graph(tmp_path / "missing.json")
