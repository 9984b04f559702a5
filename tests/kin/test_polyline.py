"""Tests of reebkin.kin.polyline: corners and fixed-length steps along a branch."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.polyline import MAX_CORNER_SAMPLES, Resampled, compass_walk, corners, segment_costs

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import bent, sliding_nodes  # noqa: E402


def test_corners_recover_elbow_ofsliding_nodes():
    for angle, offset in ((0.8, 0.0), (1.1, 0.013), (0.6, 0.027)):
        root, elbow, end = bent(angle)
        nodes = sliding_nodes(np.array([root, elbow, end]), 0.04, offset)
        got = corners(np.vstack([root, nodes[1:]]), 2, step=0.005)
        assert np.linalg.norm(got[1] - elbow) < 0.01
        np.testing.assert_allclose(got[[0, -1]], [root, end])


@pytest.mark.parametrize("bad", [np.zeros((1, 3)), np.zeros((4, 2)), np.zeros(3)])
def test_corners_reject_bad_polyline(bad):
    with pytest.raises(ValueError):
        corners(bad, 2)


def test_corners_of_a_polyline_far_longer_than_a_limb_stay_exact():
    """A 20 m polyline (a root misplaced far off) is resampled coarsely, not into 1000 points
    whose cubic corner search would need gigabytes."""
    p = np.array([[0.0, 0, 0], [10.0, 0, 0], [10.0, 10.0, 0]])
    np.testing.assert_allclose(corners(p, 2), p, atol=1e-9)
    assert MAX_CORNER_SAMPLES ** 3 * 8 < 100e6


def test_corners_of_short_polyline_interpolate():
    p = np.array([[0.0, 0, 0], [0.001, 0, 0]])
    got = corners(p, 3)
    assert got.shape == (4, 3)
    np.testing.assert_allclose(got[[0, -1]], p)


def test_compass_walk_steps_exact_lengths_and_goes_on_straight():
    p = np.array([[0.0, 0, 0], [0.0, -0.5, 0], [0.3, -0.9, 0]])
    got = compass_walk(p, p[0], [0.3, 0.4, 0.5])
    np.testing.assert_allclose(np.linalg.norm(np.diff(got, axis=0), axis=1), [0.3, 0.4, 0.5])
    np.testing.assert_allclose(got[1], [0, -0.3, 0], atol=1e-9)
    # The last joint lies beyond the polyline's end, on the line from the previous joint.
    d1, d2 = p[-1] - got[2], got[3] - got[2]
    assert np.linalg.norm(np.cross(d1, d2)) < 1e-9 and d1 @ d2 > 0


def _segment_cost(q, i, j):
    """Summed squared distance of q[i..j] to the segment q[i] q[j], one point at a time."""
    a, b = q[i], q[j]
    total = 0.0
    for p in q[i:j + 1]:
        lam = np.clip(np.dot(p - a, b - a) / max(np.dot(b - a, b - a), 1e-18), 0.0, 1.0)
        total += float(np.sum((p - a - lam * (b - a)) ** 2))
    return total


@pytest.mark.parametrize("n", [1, 2, 3, 9])
def test_segment_costs_match_point_by_point(n):
    # A zigzag (points projecting before, within and past their segment) and a repeated point.
    q = np.stack([np.arange(n) * 0.1, 0.05 * (np.arange(n) % 2), np.zeros(n)], axis=1)
    if n > 3:
        q[4] = q[3]
    before = q.copy()
    cost = segment_costs(q)
    assert cost.shape == (n, n)
    for i in range(n):
        for j in range(n):
            if i < j:
                assert cost[i, j] == pytest.approx(_segment_cost(q, i, j), abs=1e-15)
            else:
                assert cost[i, j] == np.inf
    np.testing.assert_array_equal(q, before)


def test_a_shared_resampling_gives_the_same_corners_and_costs_once():
    # chains and hand_link hand corners() the Resampled that pooled_lengths searches again.
    from reebkin.kin.linklengths import pooled_lengths

    rng = np.random.default_rng(3)
    polys = [np.cumsum(rng.normal(scale=0.05, size=(30, 3)), axis=0) for _ in range(4)]
    searches = [Resampled(p) for p in polys]
    for p, r in zip(polys, searches):
        np.testing.assert_array_equal(corners(p, 2, resampled=r), corners(p, 2))
        assert r.cost is r.cost
    np.testing.assert_array_equal(pooled_lengths(polys, 2, resampled=searches), pooled_lengths(polys, 2))
