"""Where two rigid segments meet: a joint's track over the interval (Sec 2.5).

The three placements of the cluster stage's ``joints`` option: the boundary
node that moves most rigidly with both segments (paper), the least-squares
point fixed in both (``rotation_centre``), and the mean midpoint of the graph
edges cut between them (``cut_midpoint``).
"""

import numpy as np

from .rigid import kabsch
from .rigidsegments import distance_variation

__all__ = ["CENTRE_REGULARISATION", "boundary_joint", "cut_midpoint", "rotation_centre"]

# Weight of the pull towards the boundary point in the rotation-centre least
# squares: fixes the component along a hinge axis, which the motion cannot.
CENTRE_REGULARISATION = 1e-3


def boundary_joint(positions, seg_a, seg_b, cut):
    """Boundary node of the cut edges that moves most rigidly with both segments.

    Parameters
    ----------
    positions : (T, n, 3) float64
        Finite node tracks.
    seg_a, seg_b : list of int
        Nodes of the two segments.
    cut : (c, 2) int64
        The graph edges between them.

    Returns
    -------
    track : (T, 3) float64
        The chosen node's positions (a copy).
    node : int
        The node of least mean distance variation to the other nodes of both
        segments; ties go to the lowest node.
    """
    candidates = sorted({int(c) for c in cut.ravel()})
    best, best_score = candidates[0], np.inf
    for c in candidates:
        others = [m for m in seg_a + seg_b if m != c]
        pairs = np.array([(c, m) for m in others], dtype=np.int64)
        score = np.mean(distance_variation(positions, pairs)) if len(pairs) else 0.0
        if score < best_score - 1e-12:
            best, best_score = c, score
    return positions[:, best].copy(), best


def cut_midpoint(positions, cut):
    """Mean over the cut edges of their midpoints, per frame.

    Parameters
    ----------
    positions : (T, n, 3) float64
    cut : (c, 2) int64
        The graph edges between the two segments.

    Returns
    -------
    (T, 3) float64

    Notes
    -----
    Adjacent Reeb nodes span neighbouring mu intervals of one width, so the
    level set between their pieces lies halfway between their centroids.
    """
    return 0.5 * (positions[:, cut[:, 0]] + positions[:, cut[:, 1]]).mean(axis=1)


def rotation_centre(positions, seg_a, seg_b, guess):
    """Least-squares point fixed in both segments over the interval, per frame.

    Parameters
    ----------
    positions : (T, n, 3) float64
    seg_a, seg_b : list of int
        Nodes of the two segments.
    guess : (3,) float64
        The boundary point at the first frame, which the solution is pulled
        towards (by :data:`CENTRE_REGULARISATION`) along a hinge axis.

    Returns
    -------
    (T, 3) float64 or None
        The point carried by both segments' rigid motions (their mean);
        None when a segment has fewer than two nodes.
    """
    pa, pb = positions[:, seg_a], positions[:, seg_b]
    if len(seg_a) < 2 or len(seg_b) < 2:
        return None
    ra, ta = kabsch(pa[0], pa)
    rb, tb = kabsch(pb[0], pb)
    lam = CENTRE_REGULARISATION
    a = np.vstack([(ra - rb).reshape(-1, 3), lam * np.eye(3)])
    b = np.concatenate([(tb - ta).ravel(), lam * guess])
    x = np.linalg.lstsq(a, b, rcond=None)[0]
    return 0.5 * (ra @ x + ta + rb @ x + tb)
