"""Tests of reebkin.kin.laterality: left and right, the facing, mirrored labels."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.laterality import (SWAP_ARMS, chirality_votes, is_mirrored, lateral, left_axis,
                                    order_left_right)

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import FIVE, star_graph  # noqa: E402

UP = np.array([0.0, 1.0, 0.0])


def test_lateral_drops_the_up_component():
    got = lateral(np.array([0.3, 2.0, -0.1]), np.array([-0.1, 0.5, 0.1]), UP)
    np.testing.assert_allclose(got, [0.4, 0.0, -0.2])
    assert got @ UP == pytest.approx(0.0)


@pytest.mark.parametrize("facing,left", [((0, 0, 1), (1, 0, 0)), ((1, 0, 0), (0, 0, -1)),
                                         ((0, 0, -2), (-1, 0, 0))])
def test_left_axis_is_up_cross_facing(facing, left):
    np.testing.assert_allclose(left_axis(np.array(facing, dtype=float)), left, atol=1e-12)


def test_left_axis_of_a_vertical_facing_is_zero_not_nan():
    assert np.all(left_axis(np.array([0.0, 1.0, 0.0])) == 0.0)


def test_order_left_right_puts_the_leftmost_first_and_keeps_ties():
    points = np.array([[-0.2, 0, 0], [0.3, 0, 0], [0.3, 1, 0]])
    left = np.array([1.0, 0, 0])
    assert order_left_right(points, [0, 1], left) == [1, 0]
    assert order_left_right(points, [1, 2], left) == [1, 2]       # a tie keeps its order
    assert order_left_right(points, [2, 1], left) == [2, 1]
    assert order_left_right(points, [], left) == []


def _five_tree(arms_left=1.0, legs_left=1.0):
    """A five-ended star: left limbs at +x (scaled by the signs), facing +z."""
    ends = {"head": [np.array([0.0, 2.0, 0]), np.array([0.0, 2.2, 0])]}
    for b in FIVE[1:]:
        sign = (arms_left if b.endswith("arm") else legs_left) * (1 if b.startswith("left") else -1)
        y = 1.0 if b.endswith("arm") else 0.0
        ends[b] = [np.array([0.15 * sign, y - 0.1, 0]), np.array([0.3 * sign, y - 0.5, 0])]
    nodes, edges, end_index = star_graph(np.zeros(3), np.array([0.0, 1.0, 0]), ends)
    return nodes, edges, nodes[[end_index[b] for b in FIVE]]


def test_chirality_votes_count_frames_whose_arms_agree_with_the_legs():
    nodes, edges, targets = _five_tree()
    mirrored = targets[list(SWAP_ARMS)]
    graphs = [(nodes, edges)] * 3
    assert chirality_votes(graphs, np.stack([targets, targets, mirrored])) == (2, 1)
    # NaN targets and graphs that are not five-ended trees do not vote.
    bad = np.stack([targets, np.full((5, 3), np.nan), targets])
    looped = (nodes, np.vstack([edges, [[2, 4]]]))
    assert chirality_votes([(nodes, edges), (nodes, edges), looped], bad) == (1, 0)
    assert chirality_votes([], np.zeros((0, 5, 3))) == (0, 0)


@pytest.mark.parametrize("perm,expected", [([0, 1, 2, 3, 4], False), ([0, 2, 1, 4, 3], True),
                                           ([0, 2, 1, 3, 4], None), ([0, 3, 4, 1, 2], None),
                                           ([1, 0, 2, 3, 4], None)])
def test_is_mirrored(perm, expected):
    assert is_mirrored(np.array(perm)) is expected
