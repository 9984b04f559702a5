"""Tests of reebkin.kin.carry: joints carried between intervals and onto a frame's graph (Sec 2.5)."""

import numpy as np

from reebkin.kin.carry import carry_points, snap_to_graph

EXACT = 1e-9


def test_carry_points_follows_a_rotating_edge():
    t = np.arange(5)
    ang = 0.3 * t
    nodes = np.zeros((5, 2, 3))
    nodes[:, 1] = np.stack([np.cos(ang), np.sin(ang), 0 * ang], 1)
    fits = [(t[:3], nodes[:3], np.array([[0, 1]])), (t[2:], nodes[2:], np.array([[0, 1]]))]
    point = 0.5 * nodes[:, 1] + 0.1 * np.stack([-np.sin(ang), np.cos(ang), 0 * ang], 1)
    out = carry_points(point[:3, None], 0, fits)
    np.testing.assert_allclose(out[1][:, 0], point[2:], atol=EXACT)


def test_snap_to_graph_projects_onto_the_nearest_edge():
    nodes = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    edges = np.array([[0, 1], [1, 2]])
    pts = np.array([[0.3, 0.2, 0.0], [1.4, 0.6, 0.0], [-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(snap_to_graph(pts, nodes, edges),
                               [[0.3, 0, 0], [1.0, 0.6, 0], [0.0, 0, 0]], atol=EXACT)
    np.testing.assert_allclose(snap_to_graph(pts, nodes, np.zeros((0, 2), np.int64)),
                               nodes[[0, 2, 0]])

