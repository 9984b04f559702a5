"""Tests of reebkin.kin.intervallabels: the intervals' end labels made to agree (Sec 2.5)."""

import numpy as np

from reebkin.kin.intervallabels import certain_parts, consistent_labels


def test_consistent_labels_undo_a_left_right_swap_between_intervals():
    rng = np.random.default_rng(5)
    ends = rng.normal(size=(1, 5, 3)) + 0.01 * np.arange(12)[:, None, None]   # slow drift
    fa, fb = np.arange(0, 8), np.arange(5, 12)
    swap = [0, 2, 1, 4, 3]
    perms = consistent_labels([fa, fb], [ends[fa], ends[fb][:, swap]])
    assert perms[0].tolist() == [0, 1, 2, 3, 4] and perms[1].tolist() == swap
    # No shared frame: the closest pair of frames decides.
    perms = consistent_labels([fa[:5], fb[1:]], [ends[:5], (ends[6:] + 0.01)[:, swap]])
    assert perms[1].tolist() == swap


def _drifted_overlap():
    """Two intervals sharing frame 3; the second's head drifted where the first's left hand was."""
    first = np.array([[[0, 1.7, 0], [0.3, 1.2, 0], [-0.3, 1.2, 0], [0.1, 0, 0], [-0.1, 0, 0]]])
    second = first[:, [1, 0, 2, 3, 4]].copy()
    return first, second


def test_a_head_its_interval_proves_is_not_renamed():
    first, second = _drifted_overlap()
    # The second interval's own head (its end 0) is the highest end in its frames: kept.
    second[:, 0, 1] = 1.8
    perms = consistent_labels([np.array([3]), np.array([3])], [first, second])
    assert perms[1][0] == 0


def test_an_unproven_head_is_renamed_by_proximity():
    first, second = _drifted_overlap()
    # Its "head" is lower than a hand (as in a cartwheel): proximity decides, as in Sec 2.5.
    perms = consistent_labels([np.array([3]), np.array([3])], [first, second])
    assert perms[1].tolist() == [1, 0, 2, 3, 4]


def test_certain_parts_edge_cases():
    t = np.full((3, 5, 3), np.nan)
    assert certain_parts(t) == (False, False)
    t[0] = [[0, 1.7, 0], [0, 1.2, 0], [0, 1.3, 0], [0, 0.1, 0], [0, 1.25, 0]]
    assert certain_parts(t) == (True, False)   # a foot above a hand: the legs are unproven
    before = t.copy()
    certain_parts(t)
    assert np.array_equal(t, before, equal_nan=True)
