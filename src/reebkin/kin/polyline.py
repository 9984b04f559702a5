"""Polylines of a branch: resampling, arc lengths, straight links, fixed-length steps.

A branch of a frame's Reeb graph is a polyline of level-set centroids on the
medial axis. The structure's links are straight pieces of it:
:func:`corners` finds the best ``n`` straight links of one polyline,
:func:`compass_walk` steps links of given lengths along it.
"""

import numpy as np

from .rigid import unit

__all__ = ['RESAMPLE_M', 'MAX_CORNER_SAMPLES', 'WALK_STEP_M', 'resample', 'segment_costs', 'Resampled', 'corners', 'compass_walk', 'arc_point', 'arc_length', 'cut', 'line_of']

# Spacing (m) at which a branch polyline is resampled before its corners are chosen (the
# corner search is cubic in the samples), and the most samples it takes: a polyline longer
# than a limb (2.4 m) is resampled more coarsely, which keeps the search's memory near 50 MB.
RESAMPLE_M = 0.02
MAX_CORNER_SAMPLES = 121
# Spacing (m) of the polyline samples a compass walk steps over (exact crossing between them).
WALK_STEP_M = 0.005
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def resample(polyline, step):
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    arc = np.r_[0.0, np.cumsum(seg)]
    if arc[-1] < _TINY:
        return polyline[:1].copy()
    s = np.linspace(0.0, arc[-1], max(2, int(np.ceil(arc[-1] / step)) + 1))
    return np.stack([np.interp(s, arc, polyline[:, k]) for k in range(3)], axis=1)


def segment_costs(q):
    """cost[i, j]: summed squared distance of q[i..j] to the segment q[i] q[j] (i < j)."""
    n = len(q)
    r = q[None, :] - q[:, None]                                # (i, k, 3): q[k] from q[i]
    # The segment vectors from q[i] are those same vectors: one Gram matrix per start serves
    # the projections of every point on every segment, gram[i, k, j] = r[i, k] . r[i, j].
    gram = r @ r.transpose(0, 2, 1)
    sq = np.einsum("ikk->ik", gram)                            # |q[k] - q[i]|^2
    dd = np.maximum(sq, _TINY ** 2)[:, None, :]
    lam = np.clip(gram / dd, 0.0, 1.0)
    dist2 = sq[:, :, None] - lam * (2.0 * gram - lam * dd)
    idx = np.arange(n)
    # Only points between the segment's ends count: i <= k <= j.
    dist2 *= (idx[None, :, None] >= idx[:, None, None]) & (idx[None, :, None] <= idx[None, None, :])
    cost = np.maximum(dist2, 0.0).sum(axis=1)
    return np.where(idx[:, None] < idx[None, :], cost, np.inf)


class Resampled:
    """A polyline resampled for the corner search, with its segment costs computed on first use.

    :func:`corners` and :func:`reebkin.kin.linklengths.pooled_lengths` search
    the same resampled points of a limb's polyline: one of these serves both,
    and the costs (cubic in the points) are computed once.

    Parameters
    ----------
    polyline : (k, 3) float64
    step : float
        As :func:`corners`'s.

    Attributes
    ----------
    points : (n, 3) float64
        The polyline resampled at `step`, coarser where it would give more
        than :data:`MAX_CORNER_SAMPLES` points.

    Examples
    --------
    >>> r = Resampled(np.array([[0.0, 0, 0], [1, 0, 0]]), step=0.5)
    >>> len(r.points), r.cost.shape
    (3, (3, 3))
    """

    def __init__(self, polyline, *, step=RESAMPLE_M):
        polyline = np.asarray(polyline, dtype=np.float64)
        self.points = resample(polyline, max(step, arc_length(polyline) / (MAX_CORNER_SAMPLES - 1)))
        self._cost = None

    @property
    def cost(self):
        """(n, n) float64: :func:`segment_costs` of the points."""
        if self._cost is None:
            self._cost = segment_costs(self.points)
        return self._cost


def corners(polyline, n_links, *, step=RESAMPLE_M, resampled=None):
    """Best piecewise-linear approximation of a polyline by `n_links` straight links.

    Parameters
    ----------
    polyline : (k, 3) float64
        k >= 2 points, from the chain's root to its end.
    n_links : int
        >= 1.
    step : float
        Resampling spacing (m): the inner corners lie on the resampled polyline;
        coarser where it would give more than :data:`MAX_CORNER_SAMPLES` points.
    resampled : Resampled, optional
        `polyline` already resampled at `step` (its costs shared with another search).

    Returns
    -------
    (n_links + 1, 3) float64
        The first and last points of `polyline` and the inner corners.

    Notes
    -----
    Exact by dynamic programming over the resampled points: least summed
    squared distance of the points to the links. A rigid limb piece is a
    straight stretch of the medial axis; its ends are where the axis bends.

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [0.5, 0, 0], [1, 0, 0], [1, 0.5, 0], [1, 1, 0]])
    >>> np.round(corners(p, 2, step=0.1), 6).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    polyline = np.asarray(polyline, dtype=np.float64)
    if polyline.ndim != 2 or polyline.shape[1] != 3 or len(polyline) < 2:
        raise ValueError(f"polyline must be (k>=2, 3), not {polyline.shape}")
    if n_links < 1:
        raise ValueError(f"n_links must be >= 1, not {n_links}")
    search = Resampled(polyline, step=step) if resampled is None else resampled
    q = search.points
    n = len(q)
    if n < n_links + 1:
        s = np.linspace(0.0, 1.0, n_links + 1)
        return polyline[0] + s[:, None] * (polyline[-1] - polyline[0])
    cost = search.cost
    best = np.full((n_links + 1, n), np.inf)
    back = np.zeros((n_links + 1, n), dtype=np.int64)
    best[0, 0] = 0.0
    for k in range(1, n_links + 1):
        total = best[k - 1][:, None] + cost                    # (i, j)
        back[k] = np.argmin(total, axis=0)
        best[k] = total[back[k], np.arange(n)]
    idx = [n - 1]
    for k in range(n_links, 0, -1):
        idx.append(int(back[k, idx[-1]]))
    return q[idx[::-1]]


def compass_walk(polyline, start, lengths):
    """Joints of fixed link lengths stepped along a polyline from a start point.

    Parameters
    ----------
    polyline : (k, 3) float64
        The branch from its root side to its end.
    start : (3,) float64
        The chain's root joint (near the polyline's start).
    lengths : (L,) float64
        Link lengths (> 0).

    Returns
    -------
    (L + 1, 3) float64
        `start`, then each joint the first point of the polyline (after the
        previous joint's foot on it) at its link's length from the previous
        joint; past the polyline's end the chain goes on straight towards
        the end point.

    Notes
    -----
    On a nearly straight limb the bends are invisible in one frame, so the
    joints are placed at the lengths measured where the limb bends (over the
    frames) and follow the medial axis between them: every link's end lies
    on the axis, the link inside the body.

    Examples
    --------
    >>> p = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    >>> np.round(compass_walk(p, p[0], [1.0, 1.0]), 9).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    q = resample(np.asarray(polyline, dtype=np.float64), WALK_STEP_M)
    x = np.asarray(start, dtype=np.float64)
    out = [x]
    lo = 0
    for length in np.asarray(lengths, dtype=np.float64):
        dist = np.linalg.norm(q[lo:] - x, axis=1)
        beyond = np.flatnonzero(dist >= length)
        if len(beyond) == 0:
            x = x + length * unit(q[-1] - x)
            lo = len(q) - 1
        else:
            i = lo + int(beyond[0])
            if i == lo:
                x = x + length * unit(q[i] - x)
            else:
                # The sphere about x crosses the sample step q[i-1] -> q[i]: solve for it.
                a, d = q[i - 1], q[i] - q[i - 1]
                r = a - x
                qa, qb, qc = d @ d, 2 * r @ d, r @ r - length ** 2
                t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * max(qa, _TINY))
                x = a + np.clip(t, 0.0, 1.0) * d
            lo = i
        out.append(x)
    return np.array(out)


def arc_point(polyline, arc):
    """The point at arc length `arc` along a polyline (its end when shorter)."""
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    return np.stack([np.interp(min(arc, cum[-1]), cum, polyline[:, k]) for k in range(3)])


def arc_length(polyline):
    return float(np.sum(np.linalg.norm(np.diff(polyline, axis=0), axis=1)))


def cut(polyline, arc):
    """The polyline from its start up to arc length `arc`."""
    seg = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    keep = polyline[cum < arc]
    return np.vstack([keep, arc_point(polyline, arc)])


def line_of(points):
    """Centroid and main direction of a set of points (direction from first to last)."""
    c = points.mean(axis=0)
    if len(points) < 2:
        return c, np.zeros(3)
    d = np.linalg.svd(points - c)[2][0]
    if d @ (points[-1] - points[0]) < 0:
        d = -d
    return c, d
