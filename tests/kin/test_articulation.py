"""Tests of reebkin.kin.articulation: a joint art's articulated parameterisation."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reebkin.kin.articulation import (advance, curvature, impose_lengths, motion, pose,
                                      start_offsets, tree)

sys.path.insert(0, str(Path(__file__).parent))

from _smallbody import BODY, BODY_PARENTS, body_lengths, body_pairs  # noqa: E402

PARENTS = np.array([-1, 0, 1])
PARENTS_FORK = np.array([-1, 0, 0])


def _state(seed):
    rng = np.random.default_rng(seed)
    art, shape, _ = tree(BODY_PARENTS, body_pairs(BODY))
    offsets = start_offsets(BODY, body_lengths(BODY), art, shape)
    rot = Rotation.from_rotvec(0.3 * rng.normal(size=(len(art.pivots), 3))).as_matrix()
    return art, offsets, (offsets[art.roots] + 0.01, rot)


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


def test_tree_groups_siblings_that_pairs_tie():
    art, shape, rest = tree(BODY_PARENTS, body_pairs(BODY) + [(4, 5, 0.2)])
    g = art.group_of
    assert g[1] == g[2] == g[3] and g[7] == g[8] == g[9]
    assert len({g[1], g[4], g[5], g[6], g[7], g[10], g[11]}) == 7
    assert art.pivots[g[1]] == 0 and art.pivots[g[7]] == 6
    assert sorted((a, b) for a, b, _ in shape) == [(1, 2), (1, 3), (2, 3), (7, 8), (7, 9), (8, 9)]
    assert rest == [(4, 5, 0.2)]


def test_start_meets_pair_distances_or_keeps_lengths():
    rng = np.random.default_rng(2)
    lengths, pairs = body_lengths(BODY), body_pairs(BODY)
    start = BODY + 0.03 * rng.normal(size=BODY.shape)
    art, shape, _ = tree(BODY_PARENTS, pairs)
    offsets = start_offsets(start, lengths, art, shape)
    x = pose(offsets[art.roots], np.tile(np.eye(3), (len(art.pivots), 1, 1)), offsets, art)
    for a, b, d in pairs:
        assert abs(np.linalg.norm(x[a] - x[b]) - d) < 1e-9
    # Sibling distances no shape meets (0.1 + 0.1 < 0.25): the lengths still hold.
    art, shape, _ = tree(PARENTS_FORK, [(1, 2, 0.25)])
    offsets = start_offsets(np.array([[0.0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]),
                             np.array([0.0, 0.1, 0.1]), art, shape)
    np.testing.assert_allclose(np.linalg.norm(offsets[1:], axis=1), 0.1, atol=1e-12)
    assert np.linalg.norm(offsets[1] - offsets[2]) > 0.19


def test_curvature_matches_finite_differences():
    art, offsets, state = _state(1)
    pull = np.random.default_rng(4).normal(size=BODY.shape)

    def value(step):
        return np.sum(pull * pose(*advance(*state, step, art), offsets, art))

    curv = curvature(pose(*state, offsets, art), pull, art)
    n, eps = curv.shape[0], 1e-4
    steps = eps * np.eye(n)
    fd = np.array([[(value(a + b) - value(a - b) - value(b - a) + value(-a - b)) / (4 * eps ** 2)
                    for b in steps] for a in steps])
    np.testing.assert_allclose(curv, fd, atol=1e-6)



def test_motion_matches_finite_differences():
    art, offsets, state = _state(3)
    x = pose(*state, offsets, art)
    jac = motion(x, art)
    eps = 1e-6
    fd = np.stack([(pose(*advance(*state, e, art), offsets, art)
                    - pose(*advance(*state, -e, art), offsets, art)).ravel() / (2 * eps)
                   for e in eps * np.eye(jac.shape[1])], axis=1)
    np.testing.assert_allclose(jac, fd, atol=1e-6)


def test_pose_at_rest_keeps_lengths_and_a_step_turns_a_subtree_about_its_pivot():
    """A chain of two links along x: turning the first link's group by a quarter turn about z
    carries the second link with it about the root."""
    art, shape, rest = tree(PARENTS, [])
    assert shape == [] and rest == [] and art.roots.tolist() == [0]
    start = np.array([[0.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    offsets = start_offsets(start, np.array([0.0, 1.0, 1.0]), art, [])
    x = pose(offsets[art.roots], np.tile(np.eye(3), (len(art.pivots), 1, 1)), offsets, art)
    np.testing.assert_allclose(x, [[0, 0, 0], [1, 0, 0], [2, 0, 0]], atol=1e-12)
    step = np.r_[np.zeros(3), 0, 0, np.pi / 2, np.zeros(3)]
    turned = pose(*advance(offsets[art.roots], np.tile(np.eye(3), (2, 1, 1)), step, art),
                  offsets, art)
    np.testing.assert_allclose(turned, [[0, 0, 0], [0, 1, 0], [0, 2, 0]], atol=1e-12)
