"""Tests of reebkin.kin.trunkframe: pelvis and thorax frames, the neck of a frame that lost an arm."""

import numpy as np
import pytest

from reebkin.kin.trunkframe import MIN_FIT_FRAMES, fit_frames, half_axes, neck_below_head, trunk_frames
from reebkin.kin.tracks import smooth_tracks


def test_trunk_frames_orthonormal_and_smooth_keeps_quadratic():
    rng = np.random.default_rng(3)
    rot = trunk_frames(rng.normal(size=(6, 3)), rng.normal(size=(6, 3)), rng.normal(size=(6, 3)))
    np.testing.assert_allclose(np.einsum("fji,fjk->fik", rot, rot), np.tile(np.eye(3), (6, 1, 1)),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0)
    t = np.arange(9.0)
    np.testing.assert_allclose(smooth_tracks(t ** 2, window=7), t ** 2, atol=1e-9)
    np.testing.assert_array_equal(smooth_tracks(t, window=1), t)


def test_trunk_frames_from_lateral_are_right_handed_and_square_to_it():
    rng = np.random.default_rng(4)
    low, high, lat = (rng.normal(size=(5, 3)) for _ in range(3))
    rot = trunk_frames(low, high, np.zeros((5, 3)), lateral=lat)
    np.testing.assert_allclose(rot @ np.transpose(rot, (0, 2, 1)), np.broadcast_to(np.eye(3),
                                                                                 (5, 3, 3)),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0)
    up = (high - low) / np.linalg.norm(high - low, axis=1, keepdims=True)
    np.testing.assert_allclose(rot[:, :, 1], up)
    # The left axis is the lateral hint made square to the trunk.
    assert np.all(np.sum(rot[:, :, 0] * lat, axis=1) > 0)
    np.testing.assert_allclose(np.sum(rot[:, :, 0] * up, axis=1), 0.0, atol=1e-12)


def _path(top=1.0, n=11):
    return np.c_[np.zeros(n), np.linspace(0.0, top, n), np.zeros(n)]


def test_neck_below_head_cuts_the_path_of_a_frame_that_lost_an_arm():
    polylines = [{"trunk": _path(0.3, 4)}, {"trunk": _path(0.6, 7)}, {"trunk": _path(0.2, 3)}]
    lost = [_path(1.0), None, _path(0.26, 3)]
    done = neck_below_head(polylines, lost, [0.2, 0.3, 0.25])
    assert done == [0]
    np.testing.assert_allclose(polylines[0]["trunk"][-1], [0, 0.75, 0], atol=1e-12)
    np.testing.assert_allclose(polylines[1]["trunk"], _path(0.6, 7))      # shows both arms
    np.testing.assert_allclose(polylines[2]["trunk"], _path(0.2, 3))      # cut too near the pelvis
    assert neck_below_head([{"trunk": _path(0.3, 4)}], [_path(1.0)], []) == []


def test_fit_frames_needs_enough_frames_showing_both_arms():
    has = np.ones(5, dtype=bool)
    shows = np.zeros(5, dtype=bool)
    shows[:MIN_FIT_FRAMES] = True
    np.testing.assert_array_equal(fit_frames(has, shows), shows)
    shows[0] = False
    np.testing.assert_array_equal(fit_frames(has, shows), has)
    np.testing.assert_array_equal(fit_frames(has & shows, np.ones(5, dtype=bool)), has & shows)


def test_half_axes_of_a_bent_trunk_and_of_a_two_node_one():
    spine = np.array([[0.0, 0, 0], [0, 0.5, 0], [0.5, 1.0, 0]])
    low, high = half_axes(spine)
    assert low[1] > 0.99 and high[0] > 0.3 and high[1] > 0.3
    both = half_axes(np.array([[0.0, 0, 0], [0, 0.01, 0]]))
    np.testing.assert_allclose(both, [[0, 1, 0], [0, 1, 0]])
