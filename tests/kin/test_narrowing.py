"""Tests of reebkin.kin.narrowing: wrist joints where the level sets narrow."""

import numpy as np
import pytest

from reebkin.kin.narrowing import HAND_SHARE, hand_link, wrist_arc


@pytest.mark.parametrize("spacing,wrist_at", [(0.03, 0.09), (0.04, 0.08), (0.02, 0.04)])
def test_wrist_arc_at_narrowing_before_hand(spacing, wrist_at):
    n = 12
    p = np.c_[np.arange(n) * spacing, 0.1 * np.arange(n) * spacing, np.zeros(n)]
    k = n - 1 - int(round(wrist_at / spacing))
    areas = np.full(n, 6.0)
    areas[k], areas[k + 1:] = 3.0, 5.0
    areas[-1] = 1.0                                     # the end node is a small tip
    back = np.sum(np.linalg.norm(np.diff(p[k:], axis=0), axis=1))
    assert wrist_arc(p, areas) == pytest.approx(back)


@pytest.mark.parametrize("areas", [np.arange(8.0)[::-1],          # widening to the end only
                                   np.full(8, 2.0),                # flat: no strict minimum
                                   np.r_[6, 3, 6, 6, 6, 6, 6, 1.0]])  # narrowing beyond reach
def test_wrist_arc_none(areas):
    p = np.c_[np.arange(8) * 0.04, np.zeros((8, 2))]
    assert np.isnan(wrist_arc(p, areas))


@pytest.mark.parametrize("p,areas", [(np.zeros((3, 3)), np.zeros(2)),
                                     (np.zeros((1, 3)), np.zeros(1))])
def test_wrist_arc_degenerate(p, areas):
    if len(areas) != len(p):
        with pytest.raises(ValueError):
            wrist_arc(p, areas)
    else:
        assert np.isnan(wrist_arc(p, areas))


def _arms(n_frames=3):
    poly = np.c_[np.zeros(11), -np.linspace(0.0, 0.5, 11), np.zeros(11)]    # 0.5 m straight down
    have = np.ones(n_frames, dtype=bool)
    free = np.full((n_frames, 3, 3), np.nan)
    return free, [poly] * n_frames, have


def test_hand_link_takes_the_found_wrist_or_the_anthropometric_share():
    free, polys, have = _arms()
    hand, length, track = hand_link(free, polys, have, 2, [0.08, 0.1, float("nan")], "area")
    assert hand == pytest.approx(0.09) and length[-1] == pytest.approx(0.09)
    assert length[:2].sum() == pytest.approx(0.41, abs=1e-6) and track.shape == (3, 4, 3)
    hand, length, _ = hand_link(free, polys, have, 2, [], "fraction")
    assert hand == pytest.approx(HAND_SHARE * 0.5)
    hand_area_none, _, _ = hand_link(free, polys, have, 2, [float("nan")], "area")
    assert hand_area_none == pytest.approx(HAND_SHARE * 0.5)


def _straight(length, n=11):
    return np.c_[np.zeros(n), -np.linspace(0.0, length, n), np.zeros(n)]


def test_hand_link_lengths_ignore_frames_cut_short_at_the_elbow():
    # Three frames of a 0.5 m straight arm and four (the majority, so that pooling every frame
    # would give their lengths) whose branch stops at 0.18-0.24 m: the arm's links (0.5 m less
    # the 0.09 m hand) come from the longer half only.
    polys = [_straight(0.18), _straight(0.5), _straight(0.2), _straight(0.5), _straight(0.22),
             _straight(0.5), _straight(0.24)]
    free, have = np.full((7, 3, 3), np.nan), np.ones(7, dtype=bool)
    _, length, _ = hand_link(free, polys, have, 2, [0.09] * 4, "area")
    assert length[:2].sum() == pytest.approx(0.41, abs=1e-6)
