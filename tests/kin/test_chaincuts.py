"""Tests of reebkin.kin.chaincuts: a rigid trunk and a budget of rigid pieces per end chain (Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.branchlabels import label_branches
from reebkin.kin.chaincuts import segment_chains
from reebkin.kin.rigidsegments import cluster_segments

sys.path.insert(0, str(Path(__file__).parent))

from _walker import walker  # noqa: E402


def test_segment_chains_cuts_each_limb_at_its_hinge_and_keeps_a_rigid_trunk():
    frames, positions, edges, ends = walker()
    labels, _, _ = cluster_segments(frames, positions, edges)
    node_branch, found = label_branches(positions, edges, facing=np.array([0.0, 0.0, 1.0]))
    out = segment_chains(positions, labels, edges, node_branch, found, trunk="rigid",
                         branch_segments=2)
    trunk = [i for i, b in enumerate(node_branch) if b == "trunk"]
    assert len(set(out[trunk].tolist())) == 1
    for name in ("left_arm", "right_arm", "left_leg", "right_leg"):
        chain = [i for i, b in enumerate(node_branch) if b == name]     # built trunk-outwards
        assert len(chain) == 8
        # The walker's elbow sits on node chain[3], rigid with both links: either side will do.
        upper, lower = out[chain[:3]], out[chain[4:]]
        assert len(set(upper.tolist())) == 1 and len(set(lower.tolist())) == 1
        assert upper[0] != lower[0] and upper[0] != out[trunk[0]]
        assert out[chain[3]] in (upper[0], lower[0])


@pytest.mark.parametrize("budget", [0, 1, 2, 5])
def test_segment_chains_budget_and_invariants(budget):
    frames, positions, edges, _ = walker()
    labels, _, _ = cluster_segments(frames, positions, edges)
    node_branch, found = label_branches(positions, edges, facing=np.array([0.0, 0.0, 1.0]))
    before = positions.copy(), labels.copy()
    out = segment_chains(positions, labels, edges, node_branch, found, branch_segments=budget)
    again = segment_chains(positions, labels, edges, node_branch, found, branch_segments=budget)
    np.testing.assert_array_equal(out, again)
    np.testing.assert_array_equal(positions, before[0])
    np.testing.assert_array_equal(labels, before[1])
    if budget:
        for name in found:
            chain = [i for i, b in enumerate(node_branch) if b == name]
            pieces = set(out[chain].tolist()) - set(out[[i for i, b in enumerate(node_branch)
                                                           if b == "trunk"]].tolist())
            assert len(pieces) <= budget

