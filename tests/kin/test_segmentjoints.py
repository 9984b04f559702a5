"""Tests of reebkin.kin.segmentjoints: where two rigid segments meet (Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np

from reebkin.kin.cluster import piecewise_structure
from reebkin.kin.cluster_params import ClusterParams

sys.path.insert(0, str(Path(__file__).parent))

from _walker import GAP, two_link_arm  # noqa: E402


def test_cut_midpoint_joint_is_halfway_across_the_hinge():
    frames, positions, edges, hinge = two_link_arm()
    s = piecewise_structure(frames, positions, edges, params=ClusterParams(joints="cut_midpoint"))
    inner = [j for j, k in enumerate(s.joint_kinds) if k == "joint"]
    assert len(inner) == 1
    np.testing.assert_allclose(s.joint_positions[:, inner[0]],
                               0.5 * (positions[:, 0] + positions[:, 5]), atol=1e-12)
    # Both first nodes lie GAP from the hinge on nearly opposite sides: the midpoint is closer.
    err = np.linalg.norm(s.joint_positions[:, inner[0]] - hinge, axis=1)
    assert err.max() < 0.5 * GAP

