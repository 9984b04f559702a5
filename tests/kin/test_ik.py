"""Tests of reebkin.kin.ik: two-link inverse kinematics."""

import numpy as np
import pytest

from reebkin.kin.ik import ik_chain, rechain, two_link_ik


def test_two_link_ik_keeps_lengths_and_reaches():
    rng = np.random.default_rng(1)
    root = rng.normal(size=(20, 3))
    target = root + rng.normal(size=(20, 3)) * 0.3
    hint = root + rng.normal(size=(20, 3))
    bend, end = two_link_ik(root, target, 0.4, 0.35, hint)
    np.testing.assert_allclose(np.linalg.norm(bend - root, axis=1), 0.4)
    np.testing.assert_allclose(np.linalg.norm(end - bend, axis=1), 0.35)
    reach = np.linalg.norm(target - root, axis=1) < 0.75
    np.testing.assert_allclose(end[reach], target[reach], atol=1e-5)


def test_two_link_ik_rejects_zero_length():
    with pytest.raises(ValueError):
        two_link_ik(np.zeros((1, 3)), np.ones((1, 3)), 0.0, 1.0, np.ones((1, 3)))


def test_ik_chain_of_one_and_three_links_keeps_the_lengths():
    free = np.array([[[0.0, 0, 0], [0.0, -0.4, 0], [0.3, -0.7, 0], [0.5, -0.7, 0]]])
    one = ik_chain(free[:, :2], np.array([0.5]))
    np.testing.assert_allclose(one[0], [[0, 0, 0], [0, -0.5, 0]], atol=1e-12)
    three = ik_chain(free, np.array([0.4, 0.4, 0.1]))
    np.testing.assert_allclose(np.linalg.norm(np.diff(three[0], axis=0), axis=1), [0.4, 0.4, 0.1])
    np.testing.assert_allclose(three[0, 2], free[0, 2], atol=1e-9)   # within reach: reached


def test_rechain_keeps_the_root_and_the_directions():
    joints = np.array([[[0.0, 0, 0], [0.0, -2.0, 0], [1.0, -2.0, 0]]])
    got = rechain(joints, np.array([[0.1, 0.0, 0.0]]), np.array([0.5, 0.25]))
    np.testing.assert_allclose(got[0], [[0.1, 0, 0], [0.1, -0.5, 0], [0.35, -0.5, 0]], atol=1e-12)
