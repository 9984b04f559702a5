"""Tests of reebkin.kin.tracks: gaps filled, smoothing, median lengths over the frames."""

import numpy as np
import pytest

from reebkin.kin.tracks import interp_invalid, median_lengths, median_pair_distances, smooth_tracks


def test_interp_invalid_fills_rows_linearly_and_holds_the_ends():
    x = np.array([[0.0, 0], [9, 9], [2, 4], [9, 9]])
    got = interp_invalid(x, np.array([True, False, True, False]))
    np.testing.assert_allclose(got, [[0, 0], [1, 2], [2, 4], [2, 4]])
    assert interp_invalid(x, np.ones(4, dtype=bool)) is x


@pytest.mark.parametrize("window", [0, 1, 2, 9])
def test_smooth_tracks_short_windows_copy(window):
    t = np.random.default_rng(0).normal(size=(7, 2))
    got = smooth_tracks(t, window=window)
    np.testing.assert_array_equal(got, t)
    assert got is not t


def test_smooth_tracks_keeps_a_quadratic_and_evens_round_down():
    t = np.arange(9.0) ** 2
    np.testing.assert_allclose(smooth_tracks(t, window=6), t, atol=1e-9)


def test_median_lengths_per_link():
    p = np.zeros((3, 3, 3))
    p[:, 1, 0] = [1.0, 2.0, 4.0]
    p[:, 2, 0] = p[:, 1, 0] + 0.5
    np.testing.assert_allclose(median_lengths(p, np.array([-1, 0, 1])), [0.0, 2.0, 0.5])


@pytest.mark.parametrize("groups, expected", [([], []), ([[2]], []),
                                              ([[0, 1], [1, 2]], [(0, 1, 1.0), (1, 2, 2.0)])])
def test_median_pair_distances_of_each_group(groups, expected):
    # Joint 1 sits 1 m from joint 0 in two frames of three (the median), joint 2 2 m from 1.
    x = np.zeros((3, 3, 3))
    x[:, 1, 0] = [1.0, 1.0, 5.0]
    x[:, 2, 0] = x[:, 1, 0] + 2.0
    before = x.copy()
    got = median_pair_distances(x, groups)
    assert [(a, b) for a, b, _ in got] == [(a, b) for a, b, _ in expected]
    np.testing.assert_allclose([d for *_, d in got], [d for *_, d in expected], atol=1e-12)
    np.testing.assert_array_equal(x, before)
