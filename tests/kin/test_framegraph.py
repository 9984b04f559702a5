"""Tests of reebkin.kin.framegraph: a frame's own trunk and labelled branches."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.framegraph import (BRANCH_RATIO, branch_paths, frame_branches, is_five_tree,
                                    label_ends, own_branches, pick_polylines)
from reebkin.kin.laterality import facing_from_branches

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import FIVE, star_graph  # noqa: E402


def test_branch_paths_and_labels_on_star():
    ends = {b: [np.array([k, -1.0, 0]), np.array([k, -2.0, 0])] for k, b in enumerate(FIVE)}
    ends["head"] = [np.array([0.0, 2.0, 0]), np.array([0.0, 3.0, 0])]
    nodes, edges, end_index = star_graph(np.zeros(3), np.array([0.0, 1.0, 0]), ends)
    paths = branch_paths(len(nodes), edges, end_index)
    assert paths["trunk"].tolist() == [0, 1]
    assert paths["left_leg"][0] == 0 and paths["head"][0] == 1
    assert paths["right_leg"][-1] == end_index["right_leg"]
    # A loop (an arm touching a leg): paths are shortest, the ends still reached.
    looped = np.vstack([edges, [[2, 4]]])
    lp = branch_paths(len(nodes), looped, end_index, nodes=nodes)
    assert lp["trunk"].tolist() == [0, 1] and lp["head"][-1] == end_index["head"]
    assert branch_paths(len(nodes) + 1, edges, end_index) is not None
    cut = edges[edges[:, 1] != end_index["head"]]
    assert branch_paths(len(nodes), cut, end_index) is None     # head end unreachable
    labels = label_ends(nodes, edges, {b: nodes[i] + 0.01 for b, i in end_index.items()})
    assert labels == end_index
    assert label_ends(nodes, edges, {"head": nodes[0]}) is None


def test_frame_branches_partial_labels_and_facing_from_spread():
    nodes = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0], [1, 1, 0], [-1, 1, 0],
                      [1, -1, 0], [-1, -1, 0]])
    e = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    targets = nodes[[2, 3, 4, 5, 6]].copy()
    targets[1] += [5.0, 0, 0]                                   # left arm's end far away
    got = frame_branches(nodes, e, targets, max_distance=0.5)
    assert "left_arm" not in got and got["trunk"].tolist() == [[0, 0, 0], [0, 1, 0]]
    assert frame_branches(nodes, e, np.full((5, 3), np.nan)) is None
    low, high = nodes[[0]], nodes[[1]]
    fwd = facing_from_branches(low, high, [[got["left_leg"]]], [[got["right_leg"]]])
    # Left (+x) and up (+y) make forward +z.
    np.testing.assert_allclose(fwd, [[0.0, 0.0, 1.0]], atol=1e-12)
    none = facing_from_branches(low, high, [[None]], [[got["right_leg"]]])
    assert np.all(np.isnan(none))


def _merged_legs():
    """Head, two arms, and one leg column from the pelvis (z 1) down to a single foot."""
    nodes = np.array([[0, 0, 2.0], [0, 0, 1.5], [-0.5, 0, 1.5], [0.5, 0, 1.5], [0, 0, 1.0],
                      [0, 0, 0.5], [0, 0, 0]])
    edges = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [4, 5], [5, 6]])
    targets = np.array([[0, 0, 2.0], [-0.5, 0, 1.5], [0.5, 0, 1.5], [-0.1, 0, 0], [0.1, 0, 0]])
    return nodes, edges, targets


def test_frame_branches_never_stands_a_lost_leg_in_at_the_found_foot():
    nodes, edges, targets = _merged_legs()
    got = frame_branches(nodes, edges, targets, max_distance=0.15)
    # One foot, found by the nearer target; the other leg's stand-in is the nearest node that
    # is not that foot (the knee), so the found leg keeps a link and the trunk stops above it.
    assert sorted(got) == ["head", "left_arm", "left_leg", "right_arm", "trunk"]
    assert got["left_leg"].tolist() == [[0, 0, 0.5], [0, 0, 0]]
    assert got["trunk"].tolist() == [[0, 0, 0.5], [0, 0, 1.0], [0, 0, 1.5]]


def test_frame_branches_of_a_graph_of_found_ends_only_has_no_trunk():
    nodes = np.array([[0.0, 0, 0], [0, 0, 1]])
    targets = np.array([[0, 0, 1.0], [9, 9, 9], [9, 9, 9], [0, 0, 0], [9, 9, 9]])
    assert frame_branches(nodes, np.array([[0, 1]]), targets, max_distance=0.1) is None


def _star():
    nodes = np.array([[0.0, 0, 0], [0, 1, 0], [0, 2, 0], [-1, 1, 0], [1, 1, 0],
                      [-1, -1, 0], [1, -1, 0]])
    return nodes, np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])


def test_own_branches_of_a_five_tree_and_of_a_graph_that_lost_a_leg():
    nodes, e = _star()
    targets = nodes[[2, 3, 4, 5, 6]]
    own, tree = own_branches(nodes, e, targets, label_distance=0.1)
    assert tree and sorted(own) == sorted(FIVE + ("trunk",))
    own, tree = own_branches(nodes[:6], e[:-1], targets, label_distance=0.1)   # no right foot
    assert not tree and "right_leg" not in own and "left_leg" in own
    # No end near its target: the trunk alone, found with the nearest nodes standing in.
    own, tree = own_branches(nodes[:6], e[:-1], targets + 5.0, label_distance=0.1)
    assert sorted(own) == ["trunk"] and not tree


def _line(n):
    return np.c_[np.zeros(n), np.arange(n) * 0.1, np.zeros(n)]


@pytest.mark.parametrize("own_points,kept", [(7, True), (4, True), (3, False), (10, False)])
def test_pick_polylines_takes_the_model_outside_the_branch_ratio(own_points, kept):
    """The model's arm is 0.5 m long; an own arm of 0.6-1.6 of it is kept."""
    own = {"trunk": _line(3), "left_arm": _line(own_points)}
    model = {"left_arm": _line(6)}
    ratio = (own_points - 1) / 5
    assert (BRANCH_RATIO[0] <= ratio <= BRANCH_RATIO[1]) == kept
    got = pick_polylines(own, model, tree=False, model_arms=True)
    assert got["left_arm"][0] is (own["left_arm"] if kept else model["left_arm"])
    assert got["left_arm"][1] is not kept
    # A five-ended tree's branches are taken as they are, whatever their length.
    assert pick_polylines(own, model, tree=True, model_arms=True)["left_arm"][0] is own["left_arm"]


def test_pick_polylines_leaves_a_lost_arm_out_unless_the_model_may_give_it():
    own, model = {"trunk": _line(3)}, {"left_arm": _line(4), "left_leg": _line(4)}
    assert sorted(pick_polylines(own, model, tree=False, model_arms=False)) == ["left_leg",
                                                                                "trunk"]
    assert sorted(pick_polylines(own, {}, tree=False, model_arms=True)) == ["trunk"]


def test_is_five_tree_needs_one_component():
    tree = np.array([[0, 1], [1, 2], [1, 3], [1, 4], [0, 5], [0, 6]])
    assert is_five_tree(np.zeros((7, 3)), tree) is True
    # Five leaves and n - 1 edges, but a loop (0-1-2) and a star (4) apart: not a tree.
    apart = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [4, 5], [4, 6], [4, 7], [4, 8]])
    assert is_five_tree(np.zeros((9, 3)), apart) is False
