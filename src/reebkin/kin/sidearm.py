"""An arm lying along the torso, found on the side of the body's surface.

An arm that touches the torso merges with it in the visual hull, so the
frame's Reeb graph has no arm branch (the paper's osculation, Sec 2.4). A
hanging arm then still shapes the hull: at every height between the shoulder
and the hand it is the body's outermost part on its side. This module traces
its centre line there.
"""

import numpy as np

__all__ = ["SIDE_STEP_M", "SIDE_RADIUS_SHARE", "HANGING_COS", "side_arm", "is_hanging"]

#: Height (m) of the slices the side of the surface is cut into.
SIDE_STEP_M = 0.02
#: Radius of the arm as a share of its length, shoulder to end (upper arm and forearm radii
#: are ~0.03-0.045 m on an arm of ~0.55 m; Winter 2009, Table 4.1 girths).
SIDE_RADIUS_SHARE = 0.07
#: An arm hangs when its shoulder-to-end direction is within 45 degrees of the trunk's down.
HANGING_COS = float(np.cos(np.radians(45.0)))
# Fewest surface vertices in a slice that mark the arm's side there.
_MIN_SLICE_POINTS = 3
# The trace stops this many arm lengths below the shoulder even if the arm's arc is not met
# (an arm bent forwards descends less than its length).
_MAX_DESCENT = 1.5


def side_arm(vertices, rotation, shoulder, *, side, reach, radius=None, step=SIDE_STEP_M):
    """Centre line of a hanging arm traced down the side of a body surface.

    Parameters
    ----------
    vertices : (n, 3) float64
        Surface vertices of the frame (metres).
    rotation : (3, 3) float64
        Trunk frame: columns left, up, forward (world), orthonormal.
    shoulder : (3,) float64
        The arm's shoulder joint (world).
    side : {"left", "right"}
    reach : float
        Arm length (m) from the shoulder to its end: the trace stops there.
    radius : float, optional
        Arm radius (m); default ``SIDE_RADIUS_SHARE * reach``.
    step : float
        Slice height (m).

    Returns
    -------
    (k, 3) float64
        The shoulder, then one centre point per slice downwards; (0, 3) when
        fewer than two slices show the arm's side.

    Notes
    -----
    In the trunk frame, starting one slice below the shoulder:

    1. the slice's vertices lateral of the shoulder by more than ``-2 radius``
       (the arm's side of the body) are taken; fewer than three end the trace;
    2. the arm's centre lies one radius inside the outermost of them
       (laterally), at the median forward place of those within one radius
       of the outermost;
    3. the trace stops when the centre is `reach` from the shoulder,
       ``1.5 reach`` below it, or where the outermost vertex falls back by
       more than a radius from the slice above (the arm has ended, what is
       left is the torso's side).

    References
    ----------
    Sec 2.4 of the paper (osculations of the limbs and the torso).

    Examples
    --------
    >>> import numpy as np
    >>> z = np.linspace(-0.05, 0.05, 5)
    >>> y = np.arange(0.0, 1.0, 0.01)
    >>> arm = np.array([[0.25 + dx, yy, zz] for yy in y for zz in z for dx in (-0.04, 0.04)])
    >>> line = side_arm(arm, np.eye(3), np.array([0.25, 1.0, 0.0]), side="left", reach=0.5,
    ...                 radius=0.04)
    >>> bool(np.allclose(line[1:, 0], 0.25)), round(float(line[-1, 1]), 2)
    (True, 0.5)
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be one of ('left', 'right'), not {side!r}")
    vertices = np.asarray(vertices, dtype=np.float64)
    rotation = np.asarray(rotation, dtype=np.float64)
    shoulder = np.asarray(shoulder, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or rotation.shape != (3, 3) \
            or shoulder.shape != (3,):
        raise ValueError(f"vertices (n, 3), rotation (3, 3) and shoulder (3,) expected, not "
                         f"{vertices.shape}, {rotation.shape}, {shoulder.shape}")
    if not reach > 0:
        raise ValueError(f"reach must be positive, not {reach}")
    radius = SIDE_RADIUS_SHARE * reach if radius is None else float(radius)
    sign = 1.0 if side == "left" else -1.0
    local = (vertices - shoulder) @ rotation
    lateral = sign * local[:, 0]
    beside = lateral > -2.0 * radius
    centres = [shoulder]
    height = -step
    previous = None
    while height > -_MAX_DESCENT * reach:
        band = beside & (np.abs(local[:, 1] - height) <= 0.5 * step)
        if np.count_nonzero(band) < _MIN_SLICE_POINTS:
            break
        outermost = lateral[band].max()
        if previous is not None and outermost < previous - radius:
            break
        previous = outermost
        outer = band & (lateral > outermost - radius)
        centre = np.array([sign * (outermost - radius), height, np.median(local[outer, 2])])
        centres.append(shoulder + rotation @ centre)
        if np.linalg.norm(centre) >= reach:
            break
        height -= step
    if len(centres) < 3:
        return np.zeros((0, 3))
    return np.array(centres)


def is_hanging(shoulder, end, rotation):
    """Whether an arm points down the trunk (within 45 degrees, :data:`HANGING_COS`).

    Parameters
    ----------
    shoulder, end : (3,) float64
    rotation : (3, 3) float64
        Trunk frame: columns left, up, forward.

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> is_hanging(np.zeros(3), np.array([0.1, -0.5, 0.1]), np.eye(3))
    True
    >>> is_hanging(np.zeros(3), np.array([0.0, -0.2, 0.5]), np.eye(3))
    False
    """
    d = np.asarray(end, dtype=np.float64) - np.asarray(shoulder, dtype=np.float64)
    n = float(np.linalg.norm(d))
    return bool(n > 0 and -(d @ np.asarray(rotation)[:, 1]) / n >= HANGING_COS)
