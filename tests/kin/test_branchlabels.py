"""Tests of reebkin.kin.branchlabels: head, arms and legs from the structure's geometry (Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np

from reebkin.kin.cluster import piecewise_structure

sys.path.insert(0, str(Path(__file__).parent))

from _walker import rot_x, walker  # noqa: E402


def test_walking_backwards_swaps_left_and_right():
    frames, positions, edges, ends = walker(speed=-0.02)
    s = piecewise_structure(frames, positions, edges)
    assert s.node_branch[ends["left_arm"]] == "right_arm"
    assert s.node_branch[ends["left_leg"]] == "right_leg"
    assert s.node_branch[ends["head"]] == "head"


def test_five_chain_star_waving_gives_five_labelled_branches():
    t = np.arange(20)
    dirs = {"head": [0, 1, 0], "left_arm": [1, 0.2, 0], "right_arm": [-1, 0.2, 0],
            "left_leg": [0.3, -1, 0], "right_leg": [-0.3, -1, 0]}
    pos, edges, ends = [np.zeros((20, 3))], [], {}
    for k, (name, d) in enumerate(dirs.items()):
        d = np.asarray(d, float) / np.linalg.norm(d)
        swing = 0.3 * np.sin((0.2 + 0.1 * k) * t + k)
        for i in range(1, 6):
            pos.append(np.stack([rot_x(a) @ (0.1 * i * d) for a in swing]))
            edges.append([0 if i == 1 else len(pos) - 2, len(pos) - 1])
        ends[name] = len(pos) - 1
    positions = np.stack(pos, axis=1) + (0.03 * t)[:, None, None] * np.array([0, 0, 1.0])
    s = piecewise_structure(t, positions, np.array(edges))
    for name, node in ends.items():
        assert s.node_branch[node] == name
        assert s.joint_branches[s.joint_names.index(f"{name}_end")] == name
    assert s.node_segment.max() + 1 == 5

