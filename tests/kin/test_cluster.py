"""Tests of reebkin.kin.cluster: segments, joints and branch labels of one interval together
(Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.cluster import ClusterParams, piecewise_structure

sys.path.insert(0, str(Path(__file__).parent))

from _walker import GAP, two_link_arm, walker  # noqa: E402

BOUNDARY_TOL = GAP + 1e-9
CENTRE_TOL = 1e-3


@pytest.mark.parametrize("joints, tol", [("boundary", BOUNDARY_TOL), ("rotation_centre", CENTRE_TOL)])
@pytest.mark.parametrize("rigidity", ["correlation", "distance"])
def test_two_link_arm_gives_two_segments_and_hinge(joints, tol, rigidity):
    frames, positions, edges, hinge = two_link_arm()
    s = piecewise_structure(frames, positions, edges, params=ClusterParams(
        joints=joints, rigidity=rigidity, distance_tolerance=1e-4))
    assert s.node_segment.tolist() == [0] * 5 + [1] * 5
    inner = [j for j, k in enumerate(s.joint_kinds) if k == "joint"]
    assert len(inner) == 1
    err = np.linalg.norm(s.joint_positions[:, inner[0]] - hinge, axis=1)
    assert err.max() <= tol


def test_walker_branches_are_labelled_from_geometry():
    frames, positions, edges, ends = walker()
    s = piecewise_structure(frames, positions, edges)
    for branch, node in ends.items():
        assert s.node_branch[node] == branch
        j = s.joint_names.index(f"{branch}_end")
        assert s.joint_branches[j] == branch
        np.testing.assert_allclose(s.joint_positions[:, j], positions[:, node])
    # Every limb is two segments (upper, lower) besides the trunk+head segment.
    assert s.node_segment.max() + 1 == 9
    for branch in ("left_arm", "right_arm", "left_leg", "right_leg"):
        assert sum(b == branch and k == "joint"
                   for b, k in zip(s.joint_branches, s.joint_kinds)) == 2


def test_static_nodes_are_one_segment():
    frames, positions, edges, _ = walker()
    still = np.repeat(positions[:1], len(frames), axis=0)
    s = piecewise_structure(frames, still, edges)
    assert np.all(s.node_segment == 0)
    assert any("velocity variance" in n for n in s.notes)


@pytest.mark.parametrize("n_frames", [0, 1, 2])
def test_too_short_interval_raises_one_line(n_frames):
    frames, positions, edges, _ = two_link_arm(n_frames=max(n_frames, 1))
    with pytest.raises(ReebkinError, match="too short"):
        piecewise_structure(frames[:n_frames], positions[:n_frames], edges)


def test_nan_positions_are_excluded_and_reported():
    frames, positions, edges, hinge = two_link_arm()
    positions = positions.copy()
    positions[7, 3] = np.nan
    s = piecewise_structure(frames, positions, edges)
    assert s.node_segment.tolist() == [0] * 5 + [1] * 5
    assert np.all(np.isfinite(s.joint_positions))
    assert any("NaN" in n for n in s.notes)


def test_node_never_finite_raises():
    frames, positions, edges, _ = two_link_arm()
    positions = positions.copy()
    positions[:, 2] = np.nan
    with pytest.raises(ReebkinError, match="node 2"):
        piecewise_structure(frames, positions, edges)


def test_wrong_shape_raises():
    frames, positions, edges, _ = two_link_arm()
    with pytest.raises(ReebkinError, match="shape"):
        piecewise_structure(frames, positions[:, :, :2], edges)


def test_unknown_method_raises_value_error():
    frames, positions, edges, _ = two_link_arm()
    with pytest.raises(ValueError, match="boundary"):
        piecewise_structure(frames, positions, edges, params=ClusterParams(joints="middle"))


@pytest.mark.parametrize("params", [ClusterParams(still_speed=1.5e-3),
                                    ClusterParams(still_speed=1.5e-3, threshold=0.5,
                                                  rigidity_check=1.5e-3)],
                         ids=["still_speed", "still_speed+check"])
def test_noisy_walker_keeps_nine_segments_with_noise_aware_options(params):
    # 0.5 mm noise: the still trunk's velocities are pure noise, which Eq 10 alone splits.
    frames, positions, edges, ends = walker(n_frames=30)
    noisy = positions + np.random.default_rng(0).normal(scale=5e-4, size=positions.shape)
    s = piecewise_structure(frames, noisy, edges, params=params)
    assert s.node_segment.max() + 1 == 9
    assert all(s.node_branch[n] == b for b, n in ends.items())


def test_walker_with_rigid_trunk_and_chain_budget_has_one_joint_per_hinge():
    frames, positions, edges, _ = walker()
    s = piecewise_structure(frames, positions, edges, params=ClusterParams(
        trunk="rigid", branch_segments=2, joints="rotation_centre"))
    for side, x in (("left", 1.0), ("right", -1.0)):
        first = s.joint_names.index(f"{side}_arm_1")
        # The shoulder of the walker is its arm's pivot (x 0.15, y 1.4), walking along +z.
        pivot = np.array([x * 0.15, 1.4, 0.0]) + np.stack(
            [np.zeros(len(frames)), np.zeros(len(frames)), 0.02 * frames], axis=1)
        assert np.linalg.norm(s.joint_positions[:, first] - pivot, axis=1).max() < 1e-3
    # Exactly two pieces per chain, the rigid head too: 5 chains x 2 joints.
    assert sum(k == "joint" for k in s.joint_kinds) == 10


@pytest.mark.parametrize("field, value", [("trunk", "soft"), ("joints", "nearest")])
def test_unknown_option_values_raise_naming_the_allowed(field, value):
    frames, positions, edges, _ = two_link_arm()
    with pytest.raises(ValueError, match=field):
        piecewise_structure(frames, positions, edges,
                            params=ClusterParams(**{field: value}))

