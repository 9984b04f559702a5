"""Tests of reebkin.kin.endlabels: end labels kept through the deformed model's drift."""

import sys
from pathlib import Path

import numpy as np

from reebkin.kin.endlabels import LABEL_DISTANCE_M, neighbour_labels

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import FIVE, star_graph  # noqa: E402


def _frames(n=3):
    ends = {"head": [np.array([0.0, 2.0, 0]), np.array([0.0, 2.4, 0])]}
    for b in FIVE[1:]:
        x = 0.4 if b.startswith("left") else -0.4
        y = 1.0 if b.endswith("arm") else -0.5
        ends[b] = [np.array([x / 2, y, 0]), np.array([x, y - 0.3, 0])]
    nodes, edges, end_index = star_graph(np.zeros(3), np.array([0.0, 1.0, 0]), ends)
    targets = np.stack([nodes[[end_index[b] for b in FIVE]]] * n)
    return [(nodes, edges)] * n, targets


def test_neighbour_labels_keep_the_right_labels_and_change_nothing():
    graphs, targets = _frames()
    got, relabelled = neighbour_labels(graphs, targets + 0.01, LABEL_DISTANCE_M)
    assert relabelled == []
    np.testing.assert_array_equal(got, targets + 0.01)


def test_neighbour_labels_undo_a_drifted_frame_between_two_good_ones():
    """The middle frame's model has the head's and the left hand's end-points swapped (and
    drifted): its neighbours' labels win, and its targets become its own end nodes."""
    graphs, targets = _frames()
    drifted = targets.copy()
    drifted[1, 0], drifted[1, 1] = targets[1, 1] + 0.05, targets[1, 0] - 0.05
    got, relabelled = neighbour_labels(graphs, drifted, LABEL_DISTANCE_M)
    assert relabelled == [1]
    np.testing.assert_allclose(got[1], targets[1])
    np.testing.assert_array_equal(got[[0, 2]], drifted[[0, 2]])


def test_neighbour_labels_skip_frames_without_targets():
    graphs, targets = _frames(2)
    targets[0] = np.nan
    got, relabelled = neighbour_labels(graphs, targets, LABEL_DISTANCE_M)
    assert relabelled == [] and np.all(np.isnan(got[0]))
