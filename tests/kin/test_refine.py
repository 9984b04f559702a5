"""Tests of reebkin.kin.refine: articulated fit of a constant-length structure to points."""

import numpy as np
import pytest

from scipy.spatial.transform import Rotation

from reebkin.kin.refine import RefineWeights, impose_lengths, refine_frame
from reebkin.kin.refine import (_Data, _advance, _curvature, _gap_jacobians, _motion,
                                _nearest_bones, _pose, _start_offsets, _terms, _tree)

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


# A small body: pelvis 0 with spine 1 and hips 2, 3; knees 4, 5; chest 6 with neck 7 and
# shoulders 8, 9; elbows 10, 11.
BODY_PARENTS = np.array([-1, 0, 0, 0, 2, 3, 1, 6, 6, 6, 8, 9])
BODY = np.array([[0.0, 1.0, 0], [0, 1.1, 0], [0.1, 0.95, 0], [-0.1, 0.95, 0], [0.1, 0.5, 0.05],
                 [-0.1, 0.5, -0.05], [0, 1.4, 0.02], [0, 1.5, 0], [0.18, 1.45, 0],
                 [-0.18, 1.45, 0], [0.22, 1.15, 0.05], [-0.2, 1.15, -0.05]])


def _body_pairs(pose):
    pairs = []
    for group in ((0, 1, 2, 3), (6, 7, 8, 9)):
        for i, a in enumerate(group):
            for b in group[i + 1:]:
                pairs.append((a, b, float(np.linalg.norm(pose[a] - pose[b]))))
    return pairs


def _body_lengths(pose):
    out = np.zeros(len(BODY_PARENTS))
    out[1:] = np.linalg.norm(pose[1:] - pose[BODY_PARENTS[1:]], axis=1)
    return out


def _along(pose, joints, n=8):
    """Points along the links to `joints` (none at their starts)."""
    s = np.linspace(0.1, 1.0, n)[:, None]
    starts = pose[BODY_PARENTS[joints]]
    return np.vstack([a + s * (b - a) for a, b in zip(starts, pose[joints])])


def test_tree_groups_siblings_that_pairs_tie():
    tree, shape, rest = _tree(BODY_PARENTS, _body_pairs(BODY) + [(4, 5, 0.2)])
    g = tree.group_of
    assert g[1] == g[2] == g[3] and g[7] == g[8] == g[9]
    assert len({g[1], g[4], g[5], g[6], g[7], g[10], g[11]}) == 7
    assert tree.pivots[g[1]] == 0 and tree.pivots[g[7]] == 6
    assert sorted((a, b) for a, b, _ in shape) == [(1, 2), (1, 3), (2, 3), (7, 8), (7, 9), (8, 9)]
    assert rest == [(4, 5, 0.2)]


def test_refine_frame_keeps_lengths_and_rigid_groups_exactly():
    rng = np.random.default_rng(5)
    lengths, pairs = _body_lengths(BODY), _body_pairs(BODY)
    turn = Rotation.from_rotvec([0.1, 0.4, -0.2]).as_matrix()
    target = (BODY - BODY[0]) @ turn.T + [0.05, 0.0, 0.03]
    # A start whose lengths and group shapes are both off.
    start = BODY + 0.02 * rng.normal(size=BODY.shape)
    points = {"legs": _along(target, [4, 5]), "trunk": _along(target, [6]),
              "arms": _along(target, [10, 11]) + 0.005 * rng.normal(size=(16, 3))}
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
    lengths, pairs = _body_lengths(BODY)[:6], _body_pairs(BODY)[:6]
    turn = Rotation.from_rotvec([0.3, -0.5, 0.2]).as_matrix()
    target = pose[0] + (pose - pose[0]) @ turn.T
    s = np.linspace(0.1, 1.0, 6)[:, None]
    points = {f"link{j}": target[parents[j]] + s * (target[j] - target[parents[j]])
              for j in range(1, 6)}
    out = refine_frame(pose, parents, lengths, branch_points=points,
                       bones={f"link{j}": [j] for j in range(1, 6)}, rigid_pairs=pairs,
                       weights=RefineWeights(prior=0.0))
    np.testing.assert_allclose(out, target, atol=1e-6)


def test_start_meets_pair_distances_or_keeps_lengths():
    rng = np.random.default_rng(2)
    lengths, pairs = _body_lengths(BODY), _body_pairs(BODY)
    start = BODY + 0.03 * rng.normal(size=BODY.shape)
    tree, shape, _ = _tree(BODY_PARENTS, pairs)
    offsets = _start_offsets(start, lengths, tree, shape)
    x = _pose(offsets[tree.roots], np.tile(np.eye(3), (len(tree.pivots), 1, 1)), offsets, tree)
    for a, b, d in pairs:
        assert abs(np.linalg.norm(x[a] - x[b]) - d) < 1e-9
    # Sibling distances no shape meets (0.1 + 0.1 < 0.25): the lengths still hold.
    tree, shape, _ = _tree(PARENTS_FORK, [(1, 2, 0.25)])
    offsets = _start_offsets(np.array([[0.0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]),
                             np.array([0.0, 0.1, 0.1]), tree, shape)
    np.testing.assert_allclose(np.linalg.norm(offsets[1:], axis=1), 0.1, atol=1e-12)
    assert np.linalg.norm(offsets[1] - offsets[2]) > 0.19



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
    lengths, pairs = _body_lengths(BODY), _body_pairs(BODY)
    tree, shape, rest = _tree(BODY_PARENTS, pairs + [(4, 5, 0.3)])
    offsets = _start_offsets(BODY, lengths, tree, shape)
    rot = Rotation.from_rotvec(0.3 * rng.normal(size=(len(tree.pivots), 3))).as_matrix()
    state = (offsets[tree.roots] + 0.01, rot)
    pts = _along(BODY, [4, 5, 10, 11]) + 0.05 * rng.normal(size=(32, 3))
    data = _Data(prior=BODY, points=pts, bones=np.repeat([[4, 10, -1], [5, 11, 6]], 16, axis=0),
                 end_idx=np.array([4, 11]), end_xyz=BODY[[4, 11]] + 0.1,
                 pairs=np.array([[4, 5]]), distances=np.array([0.3]))
    return tree, offsets, state, data


def test_articulated_jacobian_matches_finite_differences():
    tree, offsets, state, data = _body_problem(0)
    w = RefineWeights()

    def residuals(step):
        x = _pose(*_advance(*state, step, tree), offsets, tree)
        return _terms(x, _motion(x, tree), data, BODY_PARENTS, w)[0]

    x = _pose(*state, offsets, tree)
    motion = _motion(x, tree)
    _, jac = _terms(x, motion, data, BODY_PARENTS, w)
    eps = 1e-6
    fd = np.stack([(residuals(e) - residuals(-e)) / (2 * eps)
                   for e in eps * np.eye(motion.shape[1])], axis=1)
    np.testing.assert_allclose(jac, fd, atol=1e-6)


def test_curvature_matches_finite_differences():
    tree, offsets, state, _ = _body_problem(1)
    pull = np.random.default_rng(4).normal(size=BODY.shape)

    def value(step):
        return np.sum(pull * _pose(*_advance(*state, step, tree), offsets, tree))

    curv = _curvature(_pose(*state, offsets, tree), pull, tree)
    n, eps = curv.shape[0], 1e-4
    steps = eps * np.eye(n)
    fd = np.array([[(value(a + b) - value(a - b) - value(b - a) + value(-a - b)) / (4 * eps ** 2)
                    for b in steps] for a in steps])
    np.testing.assert_allclose(curv, fd, atol=1e-6)
