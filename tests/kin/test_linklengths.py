"""Tests of reebkin.kin.linklengths: link lengths common to all frames."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.linklengths import (ARM_RATIO, ARM_RATIO_RANGE, longer_half, pooled_lengths, share_sides,
                                     split_arm)

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import bent, sliding_nodes  # noqa: E402


def _arm_frames(n_cut, seed):
    """Nine bent two-link arms (0.3 + 0.25 m) and `n_cut` whose branch ends at the elbow."""
    rng = np.random.default_rng(seed)
    polys = []
    for angle in np.linspace(0.3, 1.2, 9):
        root, elbow, end = bent(angle)
        nodes = sliding_nodes(np.array([root, elbow, end]), 0.04, rng.uniform(0, 0.04))
        polys.append(np.vstack([root, nodes[1:]]))
    for k in range(n_cut):
        root, elbow, _ = bent(0.5)
        stub = elbow + np.array([0.01 * k, -0.02, 0.0])    # the forearm against the torso
        polys.append(np.vstack([root, sliding_nodes(np.array([root, elbow, stub]), 0.04, 0.02)[1:]]))
    return polys


def test_chain_lengths_from_sliding_frames_are_true():
    np.testing.assert_allclose(pooled_lengths(_arm_frames(0, seed=0), 2), [0.3, 0.25], atol=0.01)


def test_lengths_measured_in_the_longer_half_ignore_branches_cut_short():
    # Ten of nineteen frames end at the elbow: over every frame the forearm is lost.
    polys = _arm_frames(10, seed=2)
    assert pooled_lengths(polys, 2)[1] < 0.15
    keep = longer_half(polys)
    assert set(range(9)) <= set(keep.tolist()) and len(keep) == 10    # the median: the longest cut one
    # Within 2 cm: the corners' shares are still chosen over every frame, the cut ones too.
    np.testing.assert_allclose(pooled_lengths(polys, 2, measure=keep), [0.3, 0.25], atol=0.02)
    # Measuring every frame is the default; measuring none gives the degenerate lengths.
    np.testing.assert_array_equal(pooled_lengths(polys, 2, measure=np.arange(len(polys))),
                                  pooled_lengths(polys, 2))
    assert np.all(pooled_lengths(polys, 2, measure=np.zeros(0, dtype=np.int64)) < 1e-6)


@pytest.mark.parametrize("polys, expected", [
    ([], []),
    ([np.zeros((1, 3))], [0]),
    ([np.zeros((1, 3)), np.array([[0.0, 0, 0], [0, 1, 0]])], [1]),
    ([np.array([[0.0, 0, 0], [0, 1, 0]])] * 3, [0, 1, 2]),
])
def test_longer_half_edge_cases(polys, expected):
    got = longer_half(polys)
    assert got.dtype == np.int64 and got.tolist() == expected


def test_pooled_lengths_let_the_bent_frames_decide():
    # Twelve frames of a nearly straight, noisy arm and three bent ones: the straight
    # frames cannot place the elbow, and pooling their costs with the bent frames'
    # leaves it where the bent frames put it.
    rng = np.random.default_rng(1)
    polys = []
    for angle in [0.05] * 12 + [0.9, 1.0, 1.1]:
        root, elbow, end = bent(angle)
        nodes = sliding_nodes(np.array([root, elbow, end]), 0.04, rng.uniform(0, 0.04))
        nodes[1:-1] += rng.normal(0.0, 0.004, size=nodes[1:-1].shape)
        polys.append(np.vstack([root, nodes[1:]]))
    np.testing.assert_allclose(pooled_lengths(polys, 2), [0.3, 0.25], atol=0.015)


def test_pooled_lengths_of_a_three_link_leg_and_degenerate_input():
    polys = []
    for knee, ankle in ((0.4, 0.7), (0.9, 0.2), (0.6, 1.0)):
        hip = np.zeros(3)
        k = hip + 0.42 * np.array([np.sin(knee), -np.cos(knee), 0.0])
        a = k + 0.40 * np.array([np.sin(knee - ankle), -np.cos(knee - ankle), 0.0])
        toe = a + 0.14 * np.array([np.cos(knee - ankle), np.sin(knee - ankle), 0.0])
        polys.append(sliding_nodes(np.array([hip, k, a, toe]), 0.03, 0.0))
    np.testing.assert_allclose(pooled_lengths(polys, 3), [0.42, 0.40, 0.14], atol=0.015)
    np.testing.assert_allclose(pooled_lengths(polys, 1),
                               np.median([np.linalg.norm(p[-1] - p[0]) for p in polys]))
    assert np.all(pooled_lengths([], 2) > 0) and np.all(pooled_lengths([np.zeros((1, 3))], 2) < 1e-6)


def test_split_arm_outside_the_human_range_keeps_the_sum():
    length, note = split_arm(np.array([0.5, 0.1, 0.07]))
    assert length[0] / length[1] == pytest.approx(ARM_RATIO)
    assert length[0] + length[1] == pytest.approx(0.6) and length[2] == 0.07
    assert "5.00 outside" in note


@pytest.mark.parametrize("ratio", [ARM_RATIO_RANGE[0], 1.0, ARM_RATIO_RANGE[1]])
def test_split_arm_inside_the_range_is_left_alone(ratio):
    arm = np.array([0.25 * ratio, 0.25])
    length, note = split_arm(arm)
    np.testing.assert_array_equal(length, arm)
    assert note == ""


def test_split_arm_of_a_zero_forearm_is_split():
    length, note = split_arm(np.array([0.5, 0.0]))
    np.testing.assert_allclose(length.sum(), 0.5)
    assert note


def test_share_sides_takes_the_means_of_matching_pairs_only():
    lengths = {"left_arm": np.array([0.3, 0.2]), "right_arm": np.array([0.5, 0.4]),
               "left_leg": np.array([0.4, 0.4, 0.1]), "right_leg": np.array([0.4, 0.1])}
    share_sides(lengths)
    np.testing.assert_allclose(lengths["left_arm"], [0.4, 0.3])
    np.testing.assert_array_equal(lengths["left_arm"], lengths["right_arm"])
    assert lengths["left_arm"] is not lengths["right_arm"]
    np.testing.assert_array_equal(lengths["left_leg"], [0.4, 0.4, 0.1])
