"""Tests of reebkin.kin.rigidsegments: rigid segments by the velocity correlation of Eq 10-11 (Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.cluster_params import ClusterParams
from reebkin.kin.rigidsegments import cluster_segments, velocity_correlation

sys.path.insert(0, str(Path(__file__).parent))

from _walker import two_link_arm  # noqa: E402


def test_correlation_is_one_within_a_rotating_link_and_low_across():
    frames, positions, edges, _ = two_link_arm()
    r = velocity_correlation(np.diff(positions, axis=0), edges)
    np.testing.assert_allclose(r[:-1], 1.0, atol=1e-9)
    assert r[-1] < 0.5


def test_rigidity_check_refuses_a_bridge_through_a_moving_pivot():
    # A translating hinge makes the nodes beside it correlate strongly; the check splits them.
    frames, positions, edges, _ = two_link_arm()
    moving = positions + np.stack([0.3 * np.sin(0.5 * frames), 0 * frames, 0 * frames], 1)[:, None]
    loose = cluster_segments(frames, moving, edges, params=ClusterParams(threshold=0.5))[0]
    strict = cluster_segments(frames, moving, edges,
                              params=ClusterParams(threshold=0.5, rigidity_check=1e-4))[0]
    assert loose.max() == 0
    assert strict.tolist() == [0] * 5 + [1] * 5


def test_unknown_rigidity_raises_value_error():
    frames, positions, edges, _ = two_link_arm()
    with pytest.raises(ValueError, match="correlation"):
        cluster_segments(frames, positions, edges, params=ClusterParams(rigidity="x"))
