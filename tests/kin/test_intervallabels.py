"""Tests of reebkin.kin.intervallabels: the intervals' end labels made to agree (Sec 2.5)."""

import numpy as np

from reebkin.kin.intervallabels import consistent_labels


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



def test_consistent_labels_never_rename_a_part():
    # The second interval's head sits where the first interval's left hand was (its deformed
    # model drifted): the closest relabelling would call that head an arm. Parts keep their
    # names; only a side swap is chosen, here of the legs, which do match by proximity.
    first = np.array([[[0, 1.7, 0], [0.3, 1.2, 0], [-0.3, 1.2, 0], [0.1, 0, 0], [-0.1, 0, 0]]])
    second = first[:, [1, 0, 2, 4, 3]].copy()
    perms = consistent_labels([np.array([3]), np.array([3])], [first, second])
    assert perms[1].tolist() == [0, 1, 2, 4, 3]


def test_consistent_labels_inputs_unmodified_and_missing_ends_keep_labels():
    first = np.arange(15.0).reshape(1, 5, 3)
    second = first.copy()
    second[0, 2] = np.nan
    before = [first.copy(), second.copy()]
    perms = consistent_labels([np.array([0]), np.array([0])], [first, second])
    assert perms[1].tolist() == [0, 1, 2, 3, 4]
    assert np.array_equal(first, before[0]) and np.array_equal(second, before[1], equal_nan=True)
