"""Tests of reebkin.kin.refine: articulated fit of a constant-length structure to points."""

import numpy as np
import pytest

from reebkin.kin.refine import RefineWeights, impose_lengths, refine_frame
from reebkin.kin.refine import _gap_jacobians, _nearest

PARENTS = np.array([-1, 0, 1])
LENGTHS = np.array([0.0, 1.0, 1.0])


def _ell(n=11):
    """Points along the L from (0,0,0) to (1,0,0) to (1,1,0)."""
    s = np.linspace(0.0, 1.0, n)
    return np.vstack([np.stack([s, 0 * s, 0 * s], 1), np.stack([0 * s + 1, s, 0 * s], 1)])


def test_refine_frame_pulls_chain_onto_its_points():
    start = np.array([[0.0, 0, 0], [0.7, 0.3, 0.1], [1.4, 0.0, -0.1]])
    out = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": _ell()}, bones={"a": [1, 2]},
                       end_points={2: np.array([1.0, 1.0, 0.0])})
    np.testing.assert_allclose(out, [[0, 0, 0], [1, 0, 0], [1, 1, 0]], atol=5e-3)


def test_refine_frame_without_data_keeps_a_consistent_pose():
    start = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    for points in ({}, {"a": np.zeros((0, 3))}, {"other": _ell()}):
        out = refine_frame(start, PARENTS, LENGTHS, branch_points=points, bones={"a": [1, 2]})
        np.testing.assert_allclose(out, start, atol=1e-9)


def test_refine_frame_single_point_and_rigid_pair_kept():
    start = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    point = np.array([[1.5, 0.3, 0.0]])
    out = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": point}, bones={"a": [2]},
                       rigid_pairs=[(0, 2, 2.0)])
    # The pair (0, 2) keeps its distance 2 with both links of length 1: the chain stays straight.
    assert abs(np.linalg.norm(out[2] - out[0]) - 2.0) < 0.05
    assert np.all(np.abs(np.linalg.norm(np.diff(out, axis=0), axis=1) - 1.0) < 0.05)


def test_refine_frame_ignores_points_before_the_first_bone():
    """Points behind a chain's root (the crotch below the hips) do not drag the root."""
    start = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    pts = np.vstack([np.stack([np.linspace(-0.5, -0.1, 5), np.zeros(5), np.zeros(5)], 1),
                     np.stack([np.linspace(0, 2, 9), np.zeros(9), np.zeros(9)], 1)])
    out = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": pts}, bones={"a": [1, 2]},
                       weights=RefineWeights(prior=0.01))
    np.testing.assert_allclose(out, start, atol=1e-6)


def test_refine_frame_deterministic_and_input_unchanged():
    rng = np.random.default_rng(3)
    start = np.array([[0.0, 0, 0], [0.7, 0.3, 0.1], [1.4, 0.0, -0.1]])
    pts = _ell() + 0.01 * rng.normal(size=(22, 3))
    before, pts_before = start.copy(), pts.copy()
    a = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": pts}, bones={"a": [1, 2]})
    b = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": pts}, bones={"a": [1, 2]})
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(start, before)
    np.testing.assert_array_equal(pts, pts_before)


def test_gap_jacobians_match_finite_differences():
    rng = np.random.default_rng(0)
    pts, a, b = (rng.normal(size=(40, 3)) for _ in range(3))

    def gap(a_, b_):
        d = b_ - a_
        r = pts - a_
        t = np.clip(np.sum(r * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
        return r - t[:, None] * d

    d = b - a
    t = np.clip(np.sum((pts - a) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
    ja, jb = _gap_jacobians(pts, a, b, t)
    eps = 1e-6
    for c in range(3):
        step = np.zeros_like(a)
        step[:, c] = eps
        np.testing.assert_allclose((gap(a + step, b) - gap(a - step, b)) / (2 * eps), ja[:, :, c],
                                   atol=1e-6)
        np.testing.assert_allclose((gap(a, b + step) - gap(a, b - step)) / (2 * eps), jb[:, :, c],
                                   atol=1e-6)


def test_nearest_picks_closest_segment():
    starts = np.array([[0.0, 0, 0], [0.0, 5, 0]])
    ends = np.array([[1.0, 0, 0], [1.0, 5, 0]])
    k, t, gap = _nearest(np.array([[0.5, 1.0, 0], [2.0, 4.0, 0]]), starts, ends)
    assert k.tolist() == [0, 1]
    np.testing.assert_allclose(t, [0.5, 1.0])
    np.testing.assert_allclose(gap, [[0, 1, 0], [1, -1, 0]])


@pytest.mark.parametrize("shape", [(3, 3), (4, 3, 3)])
def test_impose_lengths_sets_every_link_and_keeps_root(shape):
    rng = np.random.default_rng(1)
    pos = rng.normal(size=shape)
    before = pos.copy()
    out = impose_lengths(pos, PARENTS, np.array([0.0, 0.5, 2.0]))
    np.testing.assert_array_equal(pos, before)
    np.testing.assert_array_equal(out[..., 0, :], pos[..., 0, :])
    np.testing.assert_allclose(np.linalg.norm(out[..., 1, :] - out[..., 0, :], axis=-1), 0.5)
    np.testing.assert_allclose(np.linalg.norm(out[..., 2, :] - out[..., 1, :], axis=-1), 2.0)


def test_impose_lengths_single_joint():
    np.testing.assert_array_equal(impose_lengths(np.ones((1, 3)), np.array([-1]), np.zeros(1)),
                                  np.ones((1, 3)))
