"""Tests of reebkin.kin.refine: articulated fit of a constant-length structure to points."""

import sys
from pathlib import Path

import numpy as np
import pytest

from scipy.spatial.transform import Rotation

from reebkin.kin.articulation import advance, motion, pose, start_offsets, tree
from reebkin.kin.refine import RefineWeights, refine_frame
from reebkin.kin.refine import _Data, _gap_jacobians, _nearest_bones, _terms

sys.path.insert(0, str(Path(__file__).parent))

from _smallbody import BODY, BODY_PARENTS, along, body_lengths, body_pairs  # noqa: E402

PARENTS = np.array([-1, 0, 1])
LENGTHS = np.array([0.0, 1.0, 1.0])
PARENTS_FORK = np.array([-1, 0, 0])


def _ell(n=11):
    """Points along the L from (0,0,0) to (1,0,0) to (1,1,0)."""
    s = np.linspace(0.0, 1.0, n)
    return np.vstack([np.stack([s, 0 * s, 0 * s], 1), np.stack([0 * s + 1, s, 0 * s], 1)])


def test_refine_frame_pulls_chain_onto_its_points():
    start = np.array([[0.0, 0, 0], [0.7, 0.3, 0.1], [1.4, 0.0, -0.1]])
    out = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": _ell()}, bones={"a": [1, 2]},
                       end_points={2: np.array([1.0, 1.0, 0.0])})
    np.testing.assert_allclose(out, [[0, 0, 0], [1, 0, 0], [1, 1, 0]], atol=5e-3)


def test_refine_frame_without_data_keeps_a_consistentpose():
    start = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    for points in ({}, {"a": np.zeros((0, 3))}, {"other": _ell()}):
        out = refine_frame(start, PARENTS, LENGTHS, branch_points=points, bones={"a": [1, 2]})
        np.testing.assert_allclose(out, start, atol=1e-9)


def test_refine_frame_single_point_and_rigid_pair_kept():
    start = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    point = np.array([[1.5, 0.3, 0.0]])
    out = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": point}, bones={"a": [2]},
                       rigid_pairs=[(0, 2, 2.0)])
    # The pair (0, 2) (not siblings, nor parent and child) stays a penalty: with both links of
    # length 1 (exactly) the chain stays nearly straight.
    assert abs(np.linalg.norm(out[2] - out[0]) - 2.0) < 0.05
    np.testing.assert_allclose(np.linalg.norm(np.diff(out, axis=0), axis=1), 1.0, atol=1e-9)
    free = refine_frame(start, PARENTS, LENGTHS, branch_points={"a": point}, bones={"a": [2]})
    assert np.linalg.norm(free[2] - free[0]) < np.linalg.norm(out[2] - out[0]) - 0.01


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
    # Links 0 -> 1 along y = 0 and 2 -> 3 along y = 5, both open to each point.
    x = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 5, 0], [1.0, 5, 0]])
    end, t, gap = _nearest_bones(np.array([[0.5, 1.0, 0], [2.0, 4.0, 0]]), np.array([[1, 3], [1, 3]]),
                                 x, np.array([-1, 0, -1, 2]))
    assert end.tolist() == [1, 3]
    np.testing.assert_allclose(t, [0.5, 1.0])
    np.testing.assert_allclose(gap, [[0, 1, 0], [1, -1, 0]])


def test_refine_frame_keeps_lengths_and_rigid_groups_exactly():
    rng = np.random.default_rng(5)
    lengths, pairs = body_lengths(BODY), body_pairs(BODY)
    turn = Rotation.from_rotvec([0.1, 0.4, -0.2]).as_matrix()
    target = (BODY - BODY[0]) @ turn.T + [0.05, 0.0, 0.03]
    # A start whose lengths and group shapes are both off.
    start = BODY + 0.02 * rng.normal(size=BODY.shape)
    points = {"legs": along(target, [4, 5]), "trunk": along(target, [6]),
              "arms": along(target, [10, 11]) + 0.005 * rng.normal(size=(16, 3))}
    bones = {"legs": [4, 5], "trunk": [1, 6], "arms": [10, 11]}
    out = refine_frame(start, BODY_PARENTS, lengths, branch_points=points, bones=bones,
                       end_points={4: target[4], 5: target[5]}, rigid_pairs=pairs)
    np.testing.assert_allclose(np.linalg.norm(out[1:] - out[BODY_PARENTS[1:]], axis=1),
                               lengths[1:], atol=1e-9)
    for a, b, d in pairs:
        assert abs(np.linalg.norm(out[a] - out[b]) - d) < 1e-9
    assert np.max(np.linalg.norm(out - target, axis=1)) < 0.03


def test_refine_frame_recovers_a_rigid_group_turned_as_a_whole():
    """Pelvis and hips turned together by a known rotation: the fit finds it."""
    parents = BODY_PARENTS[:6]
    pose = BODY[:6]
    lengths, pairs = body_lengths(BODY)[:6], body_pairs(BODY)[:6]
    turn = Rotation.from_rotvec([0.3, -0.5, 0.2]).as_matrix()
    target = pose[0] + (pose - pose[0]) @ turn.T
    s = np.linspace(0.1, 1.0, 6)[:, None]
    points = {f"link{j}": target[parents[j]] + s * (target[j] - target[parents[j]])
              for j in range(1, 6)}
    out = refine_frame(pose, parents, lengths, branch_points=points,
                       bones={f"link{j}": [j] for j in range(1, 6)}, rigid_pairs=pairs,
                       weights=RefineWeights(prior=0.0))
    np.testing.assert_allclose(out, target, atol=1e-6)



def test_refine_frame_single_joint():
    start = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(refine_frame(start, np.array([-1]), np.zeros(1),
                                               branch_points={}, bones={}), start)
    # The root alone meets its end point against the prior: a weighted mean.
    out = refine_frame(start, np.array([-1]), np.zeros(1), branch_points={"a": np.ones((3, 3))},
                       bones={}, end_points={0: np.zeros(3)})
    w = RefineWeights()
    np.testing.assert_allclose(out, start * w.prior ** 2 / (w.prior ** 2 + w.ends ** 2), atol=1e-9)


def _body_problem(seed):
    rng = np.random.default_rng(seed)
    lengths, pairs = body_lengths(BODY), body_pairs(BODY)
    art, shape, rest = tree(BODY_PARENTS, pairs + [(4, 5, 0.3)])
    offsets = start_offsets(BODY, lengths, art, shape)
    rot = Rotation.from_rotvec(0.3 * rng.normal(size=(len(art.pivots), 3))).as_matrix()
    state = (offsets[art.roots] + 0.01, rot)
    pts = along(BODY, [4, 5, 10, 11]) + 0.05 * rng.normal(size=(32, 3))
    data = _Data(prior=BODY, points=pts, bones=np.repeat([[4, 10, -1], [5, 11, 6]], 16, axis=0),
                 end_idx=np.array([4, 11]), end_xyz=BODY[[4, 11]] + 0.1,
                 pairs=np.array([[4, 5]]), distances=np.array([0.3]))
    return art, offsets, state, data


def test_articulated_jacobian_matches_finite_differences():
    art, offsets, state, data = _body_problem(0)
    w = RefineWeights()

    def residuals(step):
        x = pose(*advance(*state, step, art), offsets, art)
        return _terms(x, motion(x, art), data, BODY_PARENTS, w)[0]

    x = pose(*state, offsets, art)
    jac_motion = motion(x, art)
    _, jac = _terms(x, jac_motion, data, BODY_PARENTS, w)
    eps = 1e-6
    fd = np.stack([(residuals(e) - residuals(-e)) / (2 * eps)
                   for e in eps * np.eye(jac_motion.shape[1])], axis=1)
    np.testing.assert_allclose(jac, fd, atol=1e-6)


