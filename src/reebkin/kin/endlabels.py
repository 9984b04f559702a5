"""Which end node of a frame's graph is which branch: labels kept through the model's drift."""

import numpy as np

from .bodyparts import FIVE
from .framegraph import is_five_tree, label_ends

__all__ = ['LABEL_DISTANCE_M', 'NEIGHBOUR_LABEL_WEIGHT', 'neighbour_labels']

# Largest distance (m) of a frame's own end node from the deformed model's end-point: farther,
# the end is another (spurious) tip and the branch is taken from the model.
LABEL_DISTANCE_M = 0.15
# Weight of each neighbouring frame's labelled end-points, against the deformed model's, in
# the labelling of a five-ended graph: at an interval's far end the model may have drifted
# far (an arm's end left at the knee), while the body moves little from one frame to the next.
NEIGHBOUR_LABEL_WEIGHT = 1.0
# Passes of the neighbour-aware labelling (it stops earlier once no label changes).
_LABEL_PASSES = 5


def neighbour_labels(graphs, end_targets, label_distance):
    """End targets of the five-ended graphs relabelled with their neighbouring frames.

    Each five-ended tree's end nodes are first matched to the deformed
    model's end-points (:func:`label_ends`), any other graph's within
    `label_distance`. Then, pass after pass, every five-ended tree is matched
    again (least total cost) with the cost of an end node for a label being
    its distance to the model's end-point plus, weighted by
    :data:`NEIGHBOUR_LABEL_WEIGHT`, its distances to the previous and next
    frames' end nodes of that label. Returns the targets (a relabelled tree's
    own end nodes, so that :func:`frame_branches` finds its labels again) and
    the frames whose labels changed. Added for dance_a, whose frame 0 the
    drifted model swapped (83 -> 46 mm there; commit 64b71c4).
    """
    n = len(graphs)
    ends, labelled = [None] * n, [None] * n
    for f, graph in enumerate(graphs):
        nodes, edges = graph[0], graph[1]
        if not np.all(np.isfinite(end_targets[f])):
            continue
        tree = is_five_tree(nodes, edges)
        lab = label_ends(nodes, edges, dict(zip(FIVE, end_targets[f])),
                         max_distance=None if tree else label_distance)
        labelled[f] = np.array([nodes[lab[b]] if b in lab else np.full(3, np.nan) for b in FIVE])
        if tree:
            ends[f] = labelled[f]         # a tree's five ends, each matched to a label
    first = list(labelled)
    for _ in range(_LABEL_PASSES):
        current, changed = list(labelled), False
        for f in (f for f in range(n) if ends[f] is not None):
            cost = np.linalg.norm(end_targets[f][:, None] - ends[f][None], axis=2)
            for g in (f - 1, f + 1):
                if 0 <= g < n and current[g] is not None:
                    d = np.linalg.norm(current[g][:, None] - ends[f][None], axis=2)
                    cost = cost + NEIGHBOUR_LABEL_WEIGHT * np.where(np.isfinite(d), d, 0.0)
            rows, cols = _assignment(cost)
            new = ends[f][cols[np.argsort(rows)]]
            changed |= not np.array_equal(new, labelled[f])
            labelled[f] = new
        if not changed:
            break
    targets = np.array(end_targets, dtype=np.float64)
    relabelled = []
    for f in (f for f in range(n) if ends[f] is not None):
        if not np.array_equal(labelled[f], first[f]):
            targets[f] = labelled[f]
            relabelled.append(f)
    return targets, relabelled


def _assignment(cost):
    # scipy.optimize costs 0.4 s to import: only the frames that need it pay.
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment(cost)
