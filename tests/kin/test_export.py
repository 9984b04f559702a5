"""Tests of reebkin.kin.export: the BVH pose and the structure's files."""

import json

import numpy as np
import pandas as pd
import pytest

from reebkin.kin.export import bvh_pose, write_joints_table, write_structure_json
from reebkin.kin.integrate import KinematicStructure
from reebkin.mocap.skeleton import forward_kinematics

EXACT = 1e-9


def test_bvh_pose_branching_joint_is_exact_and_length_changes_show():
    rng = np.random.default_rng(0)
    names = ["r", "a", "b", "c"]
    parents = np.array([-1, 0, 0, 1])
    offsets = np.array([[0, 1, 0], [0.3, 0, 0], [-0.2, 0.1, 0], [0, -0.4, 0.0]])
    n_frames = 6
    pos = np.zeros((n_frames, 4, 3))
    for f in range(n_frames):
        pos[f, 0] = rng.normal(size=3)
        for j in (1, 2, 3):
            d = rng.normal(size=3)
            pos[f, j] = pos[f, parents[j]] + np.linalg.norm(offsets[j]) * d / np.linalg.norm(d)
    sk, root, rot, index = bvh_pose(names, parents, pos)
    assert "b_base" in sk.names and "c_end" in sk.names and "b_end" in sk.names
    fk = forward_kinematics(sk, root, rot)[0][:, index]
    np.testing.assert_allclose(fk, pos, atol=EXACT)
    stretched = pos.copy()
    stretched[3, 3] += 0.01 * (pos[3, 3] - pos[3, 1]) / np.linalg.norm(pos[3, 3] - pos[3, 1])
    sk, root, rot, index = bvh_pose(names, parents, stretched)
    gap = np.linalg.norm(forward_kinematics(sk, root, rot)[0][:, index] - stretched, axis=2)
    assert 0.005 < gap.max() < 0.011


def _structure():
    pos = np.zeros((2, 3, 3))
    pos[:, 1] = [0.0, 1.0, 0.0]
    pos[:, 2] = [[0.0, 1.0, 0.5], [0.0, 1.0, 0.7]]
    return KinematicStructure(names=("root", "a", "b"), parents=np.array([-1, 0, 1]),
                              branches=("trunk", "head", "head"), source=np.array([0, 0, 1]),
                              frames=np.array([5, 6]), positions=pos, chosen={"trunk": 0},
                              notes=("n",))


def test_write_joints_table_is_frame_major_in_mm(tmp_path):
    write_joints_table(tmp_path / "j.parquet", _structure())
    table = pd.read_parquet(tmp_path / "j.parquet")
    assert table["frame"].tolist() == [5, 5, 5, 6, 6, 6]
    assert table["joint"].tolist() == ["root", "a", "b"] * 2
    np.testing.assert_allclose(table["z_mm"], [0, 0, 500, 0, 0, 700])


def test_write_structure_json_links_in_mm(tmp_path):
    write_structure_json(tmp_path / "s.json", _structure(), extra={"method": "x"})
    doc = json.loads((tmp_path / "s.json").read_text())
    assert [j["parent"] for j in doc["joints"]] == [None, "root", "a"]
    assert doc["links"][1]["length_mm"] == pytest.approx(600.0)
    assert doc["links"][1]["length_std_mm"] == pytest.approx(100.0)
    assert doc["frames"] == [5, 6] and doc["n_frames"] == 2 and doc["method"] == "x"
