"""Tests of reebkin.kin.tracks: gaps filled, smoothing, median lengths over the frames."""

import numpy as np
import pytest

from reebkin.kin.tracks import interp_invalid, median_lengths, smooth_observed, smooth_tracks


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


@pytest.mark.parametrize("seen", [[1, 1, 1, 1, 1, 1, 1, 1, 1], [1, 0, 1, 1, 0, 0, 1, 1, 1],
                                  [0, 0, 0, 0, 1, 0, 0, 0, 0], [0] * 9])
def test_smooth_observed_keeps_a_parabola_and_its_gaps(seen):
    # A quadratic track is a Savitzky-Golay fixed point, its gaps filled by lines or not (the
    # filled values lie off the parabola, so only the full track is kept exactly).
    seen = np.array(seen, dtype=bool)
    truth = np.stack([np.arange(9.0) ** 2, 3.0 - np.arange(9.0)], axis=1)
    track = np.where(seen[:, None], truth, np.nan)
    before = track.copy()
    out = smooth_observed(track, seen, window=5)
    assert out.shape == truth.shape
    np.testing.assert_array_equal(np.isnan(out).any(axis=1), ~seen)
    if seen.all() or seen.sum() < 2:
        np.testing.assert_allclose(out[seen], truth[seen], atol=1e-9)
    np.testing.assert_array_equal(track, before)


def test_smooth_observed_lowers_the_jitter_of_a_noisy_track():
    rng = np.random.default_rng(0)
    seen = rng.random(60) > 0.2
    truth = np.stack([np.sin(np.linspace(0, 3, 60)), np.zeros(60)], axis=1)
    noisy = truth + 0.02 * rng.standard_normal(truth.shape)
    out = smooth_observed(np.where(seen[:, None], noisy, np.nan), seen, window=7)
    error = np.sqrt(np.mean((out[seen] - truth[seen]) ** 2))
    assert error < 0.7 * np.sqrt(np.mean((noisy[seen] - truth[seen]) ** 2))
