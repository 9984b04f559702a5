"""Tests of reebkin.kin.humantrunk: the trunk of method 'paper' (Sec 2.5, Sec 2.3 (ii))."""

import numpy as np

from reebkin.evaluate.criteria import topology
from reebkin.kin.humantrunk import human_trunk, prune_trunk_leaves


def _star_human(n_frames=4):
    """Trunk root + chest; hips, shoulders, neck as each chain's first joint."""
    names = ["root", "trunk_1", "left_leg_1", "left_leg_end", "right_leg_1", "right_leg_end",
             "left_arm_1", "left_arm_end", "right_arm_1", "right_arm_end", "head_1", "head_end"]
    branches = ["trunk", "trunk", "left_leg", "left_leg", "right_leg", "right_leg", "left_arm",
                "left_arm", "right_arm", "right_arm", "head", "head"]
    parents = np.array([-1, 0, 0, 2, 0, 4, 1, 6, 1, 8, 1, 10])
    rest = np.array([[0, 1.0, 0], [0, 1.3, 0], [0.1, 0.9, 0], [0.1, 0.0, 0], [-0.1, 0.9, 0],
                     [-0.1, 0.0, 0], [0.2, 1.4, 0], [0.3, 0.8, 0], [-0.2, 1.4, 0], [-0.3, 0.8, 0],
                     [0, 1.45, 0], [0, 1.65, 0]])
    positions = rest[None] + np.arange(n_frames)[:, None, None] * [0.0, 0.0, 0.05]
    return names, parents, branches, [0] * len(names), positions


def test_human_trunk_has_pelvis_and_thorax_branch_points():
    names, parents, branches, source, positions = _star_human()
    before = positions.copy()
    out_names, out_parents, out_branches, _, out_pos = human_trunk(names, parents, branches,
                                                                   source, positions)
    np.testing.assert_array_equal(positions, before)
    assert out_names[:3] == ("pelvis", "spine", "thorax")
    assert np.all(out_parents[1:] < np.arange(1, len(out_parents)))
    np.testing.assert_allclose(out_pos[:, 0], positions[:, [2, 4]].mean(axis=1))     # hips' mean
    np.testing.assert_allclose(out_pos[:, 2], positions[:, [6, 8]].mean(axis=1))     # shoulders'
    np.testing.assert_allclose(out_pos[:, 1], 0.5 * (out_pos[:, 0] + out_pos[:, 2]))
    t = topology(out_parents)
    assert (t.n_end, t.branch_degrees) == (5, (4, 3))
    assert out_parents[out_names.index("left_leg_1")] == 0
    assert out_parents[out_names.index("head_1")] == 2


def test_human_trunk_without_arms_keeps_the_piecewise_trunk():
    names, parents, branches, source, positions = _star_human()
    keep = [j for j, b in enumerate(branches) if "arm" not in b]
    sub_parents = np.array([keep.index(parents[j]) if parents[j] >= 0 else -1 for j in keep])
    notes = []
    out = human_trunk([names[j] for j in keep], sub_parents, [branches[j] for j in keep],
                      [0] * len(keep), positions[:, keep], notes)
    assert out[0] == tuple(names[j] for j in keep) and notes


def test_trunk_leaves_are_pruned_and_indices_remapped():
    names = ["root", "trunk_1", "trunk_2", "arm_1", "arm_end"]
    parents = np.array([-1, 0, 1, 0, 3])
    branches = ["trunk", "trunk", "trunk", "left_arm", "left_arm"]
    positions = np.arange(2 * 5 * 3, dtype=float).reshape(2, 5, 3)
    notes = []
    n, p, b, s, pos = prune_trunk_leaves(names, parents, branches, [0] * 5, positions, notes)
    assert n == ["root", "arm_1", "arm_end"]
    assert p.tolist() == [-1, 0, 1]
    np.testing.assert_array_equal(pos, positions[:, [0, 3, 4]])
    assert "trunk_1" in notes[0] and "trunk_2" in notes[0]


def test_trunk_with_children_is_kept():
    names, parents = ["root", "trunk_1", "arm_end"], np.array([-1, 0, 1])
    out = prune_trunk_leaves(names, parents, ["trunk", "trunk", "left_arm"], [0] * 3,
                             np.zeros((1, 3, 3)), [])
    assert out[0] == names and out[1].tolist() == [-1, 0, 1]

