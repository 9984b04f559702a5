"""Limb roots (hips, shoulders): fixed places in the trunk frame where no graph node lies."""

import numpy as np

from .bodyparts import FIVE, PAIRS
from .polyline import RESAMPLE_M, corners, line_of, resample

__all__ = ['LINE_PRIOR_WEIGHT', 'LINE_COHERENCE', 'MIN_ROOT_FRAMES', 'pairs_shown', 'root_frames',
           'nearest_point_to_lines', 'proximal_lines', 'root_prior', 'mirror_roots']

# Weight of the prior point in the line intersection, per frame, relative to one line: a
# walking thigh swings widely (its lines meet well), an arm hardly (its lines are nearly
# parallel, the crossing along them ill-posed, so the neck node's level decides).
LINE_PRIOR_WEIGHT = {"leg": 0.01, "arm": 0.3}
# Length of the mean of a limb's unit line directions below which they disagree too much (more
# than ~60 degrees about their mean) for the mean line's crossing to place the limb's root.
LINE_COHERENCE = 0.5
#: Fewest frames whose own graph shows both limbs of a pair from which the pair's roots are
#: placed; with fewer, every frame that has the limb counts.
MIN_ROOT_FRAMES = 3
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def pairs_shown(own_ends):
    """Per limb the (F,) frames whose own graph shows both limbs of its pair.

    Parameters
    ----------
    own_ends : (F, 5, 3) float64
        Each frame's end node of each of :data:`~reebkin.kin.bodyparts.FIVE`
        where its own graph shows the branch (NaN: not shown).

    Returns
    -------
    dict str -> (F,) bool
        One entry per limb (``left_arm`` ... ``right_leg``).

    Examples
    --------
    >>> ends = np.zeros((2, 5, 3)); ends[1, 4] = np.nan     # frame 1 lost its right leg
    >>> {b: v.tolist() for b, v in pairs_shown(ends).items()}["left_leg"]
    [True, False]
    """
    ends = np.asarray(own_ends, dtype=np.float64)
    out = {}
    for pair in PAIRS:
        shown = np.all(np.isfinite(ends[:, [FIVE.index(b) for b in pair], 0]), axis=1)
        out.update({b: shown for b in pair})
    return out


def root_frames(have, fit, both):
    """Frames a limb's root is placed from: those showing both limbs of its pair, if enough.

    Parameters
    ----------
    have : (F,) bool
        Frames with a polyline of the limb (its own graph's or the deformed model's).
    fit : (F,) bool
        Frames whose trunk frame is known.
    both : (F,) bool
        Frames whose own graph shows both limbs of the pair (:func:`pairs_shown`).

    Returns
    -------
    (k,) int64
        ``have & fit & both`` when :data:`MIN_ROOT_FRAMES` frames hold it, else ``have & fit``.

    Notes
    -----
    Where loose clothes merge the legs, either leg's polyline is the merged
    column or the deformed model's, and both hips would come to lie on the
    body's mid-line (child_rope: 9 mm apart, the near-coincident legs swapping
    labels in 8 frames; from the frames that show both legs, 38 mm and 3).

    Examples
    --------
    >>> have, fit = np.ones(6, bool), np.array([1, 1, 1, 1, 1, 0], bool)
    >>> root_frames(have, fit, np.array([1, 0, 1, 0, 1, 1], bool)).tolist()
    [0, 2, 4]
    >>> root_frames(have, fit, np.array([1, 0, 0, 0, 1, 1], bool)).tolist()
    [0, 1, 2, 3, 4]
    """
    use = np.asarray(have, dtype=bool) & np.asarray(fit, dtype=bool)
    shown = use & np.asarray(both, dtype=bool)
    return np.flatnonzero(shown if np.count_nonzero(shown) >= MIN_ROOT_FRAMES else use)


def nearest_point_to_lines(points, directions, *, prior=None, weight=0.0):
    """Point of least summed squared distance to a set of lines.

    Parameters
    ----------
    points : (L, 3) float64
        A point on each line.
    directions : (L, 3) float64
        Each line's direction (normalised here; zero rows are left out).
    prior : (3,) float64, optional
        Point pulled towards with `weight` (per line): fixes the directions
        the lines leave free (parallel lines).
    weight : float

    Returns
    -------
    (3,) float64

    Notes
    -----
    Solves ``sum_l (I - d_l d_l^T)(x - a_l) + w L (x - prior) = 0``. A limb
    node sliding along its limb stays on the limb's axis line, so the point
    where the axis lines of all frames meet (in the trunk's frame) is the
    limb's centre of rotation whatever the sliding.

    Examples
    --------
    >>> a = np.array([[1.0, 0, 0], [0, 2, 0]]); d = np.array([[1.0, 0, 0], [0, 1, 0]])
    >>> np.round(nearest_point_to_lines(a, d), 9).tolist()
    [0.0, 0.0, 0.0]
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(directions, axis=1)
    ok = (norm > _TINY) & np.all(np.isfinite(points), axis=1) & np.isfinite(norm)
    d = directions[ok] / norm[ok, None]
    proj = np.eye(3)[None] - d[:, :, None] * d[:, None, :]
    a = proj.sum(axis=0)
    b = np.einsum("lij,lj->i", proj, points[ok])
    if prior is not None and weight > 0:
        w = weight * max(int(ok.sum()), 1)
        a = a + w * np.eye(3)
        b = b + w * np.asarray(prior, dtype=np.float64)
    return np.linalg.lstsq(a, b, rcond=None)[0]


def proximal_lines(polylines, rotations, origins, n_links):
    """Per frame the line of a limb's first straight piece, in the trunk frame.

    Parameters
    ----------
    polylines : sequence of (k_f, 3) float64
        Per frame the limb's branch past its trunk anchor node (world).
    rotations : (F, 3, 3) float64
    origins : (F, 3) float64
        The trunk frame of each of those frames.
    n_links : int
        Links of the limb chain (its first corner ends the first piece).

    Returns
    -------
    points, directions : (L, 3) float64
        A point (centroid) and the direction of each frame's line; frames
        whose polyline has fewer than two points are left out.
    firsts : (L, 3) float64
        Each frame's first branch node past the anchor.

    Examples
    --------
    >>> poly = np.array([[0.0, 0, 0], [0, -0.2, 0], [0, -0.4, 0], [0.3, -0.4, 0]])
    >>> p, d, first = proximal_lines([poly], np.eye(3)[None], np.zeros((1, 3)), 2)
    >>> np.round(d, 6).tolist(), first.tolist()
    ([[0.0, -1.0, 0.0]], [[0.0, 0.0, 0.0]])
    """
    pts, dirs, firsts = [], [], []
    for poly, rot, origin in zip(polylines, rotations, origins):
        if len(poly) < 2:
            continue
        firsts.append(rot.T @ (poly[0] - origin))
        cs = corners(poly, n_links)
        q = resample(poly, RESAMPLE_M)
        near = int(np.argmin(np.linalg.norm(q - cs[1], axis=1)))
        c, d = line_of(q[:max(near + 1, 2)])
        pts.append(rot.T @ (c - origin))
        dirs.append(rot.T @ d)
    return (np.array(pts).reshape(-1, 3), np.array(dirs).reshape(-1, 3),
            np.array(firsts).reshape(-1, 3))


def root_prior(points, directions, firsts, level):
    """The point a limb's root is weakly pulled to, in the trunk frame.

    Parameters
    ----------
    points, directions, firsts : (L, 3) float64
        From :func:`proximal_lines` (L >= 1).
    level : float
        Height in the trunk frame of the limb's anchor node (pelvis node for
        legs, neck node for arms).

    Returns
    -------
    (3,) float64
        Where the mean proximal line crosses `level`; for a limb held out
        (its lines run more across than up the trunk) or swung every way (the
        mean direction is shorter than :data:`LINE_COHERENCE`), the lateral
        and forward place of the limb's median first node at `level`.

    Notes
    -----
    Those two cases leave the crossing, and the root's place along the
    lines, to chance; the first node past the anchor is where the limb's
    level sets leave the trunk's. Added for arms held out or forwards (the
    synthetic bending-body tests, commit e4207f2); the history records no clip
    that :data:`LINE_COHERENCE` was tuned on.

    Examples
    --------
    >>> p = np.array([[0.2, -0.3, 0.0]]); d = np.array([[0.0, -1.0, 0.0]])
    >>> np.round(root_prior(p, d, np.array([[0.1, 0.0, 0.05]]), 0.1), 9).tolist()
    [0.2, 0.1, 0.0]
    >>> np.round(root_prior(p, np.array([[1.0, 0.0, 0.0]]), np.array([[0.1, 0.0, 0.05]]), 0.1), 9).tolist()
    [0.1, 0.1, 0.05]
    """
    c0, d0 = points.mean(axis=0), directions.mean(axis=0)
    if not (abs(d0[1]) > np.hypot(d0[0], d0[2]) and np.linalg.norm(d0) > LINE_COHERENCE):
        first = np.median(np.array(firsts), axis=0)
        return np.array([first[0], level, first[2]])
    return c0 + (level - c0[1]) / d0[1] * d0


def mirror_roots(roots):
    """Hips and shoulders mirrored about the trunk frame's sagittal plane (in place).

    Parameters
    ----------
    roots : dict str -> (3,) float64
        Each limb's root in the trunk frame (x is the left axis).

    Notes
    -----
    A symmetric body's left root is its right one mirrored; the mean of the
    two sides halves the noise of each. An anatomical assumption (commit
    162a1ca), no tuned constant.

    Examples
    --------
    >>> r = {"left_arm": np.array([0.2, 1.0, 0.0]), "right_arm": np.array([-0.1, 1.0, 0.2]),
    ...      "left_leg": np.array([0.1, 0, 0]), "right_leg": np.array([-0.1, 0, 0])}
    >>> mirror_roots(r); np.round(r["right_arm"], 6).tolist()
    [-0.15, 1.0, 0.1]
    """
    mirror = np.array([-1.0, 1.0, 1.0])
    for lb, rb in (("left_arm", "right_arm"), ("left_leg", "right_leg")):
        mean = 0.5 * (roots[lb] + mirror * roots[rb])
        roots[lb], roots[rb] = mean, mirror * mean
