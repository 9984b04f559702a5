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

