"""Placing a limb chain of fixed link lengths: two-link inverse kinematics."""

import numpy as np

from .rigid import unit

__all__ = ['REACH_MARGIN', 'two_link_ik', 'ik_chain', 'rechain']

# Reach of a two-link chain is kept this share inside its singular (straight or folded) poses.
REACH_MARGIN = 1e-6
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def two_link_ik(root, target, upper, lower, hint):
    """Bend and end points of a two-link chain of fixed lengths reaching for a target.

    Parameters
    ----------
    root, target, hint : (F, 3) float64
        Chain root, wanted end, and a point the bend should be near.
    upper, lower : float
        Link lengths (> 0).

    Returns
    -------
    bend, end : (F, 3) float64
        ``|bend - root| = upper`` and ``|end - bend| = lower``; `end` is the
        target when it is within reach, else the nearest reachable point on
        the line from the root to it. The bend is the point of the circle of
        possible bends nearest to `hint`.

    Examples
    --------
    >>> b, e = two_link_ik(np.zeros((1, 3)), np.array([[1.0, 1, 0]]), 1.0, 1.0,
    ...                    np.array([[1.0, 0, 0]]))
    >>> np.round(b, 9).tolist(), np.round(e, 9).tolist()
    ([[1.0, 0.0, 0.0]], [[1.0, 1.0, 0.0]])
    """
    root = np.asarray(root, dtype=np.float64).reshape(-1, 3)
    target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    hint = np.asarray(hint, dtype=np.float64).reshape(-1, 3)
    if not (upper > 0 and lower > 0):
        raise ValueError(f"link lengths must be positive, got {upper}, {lower}")
    v = target - root
    dist = np.linalg.norm(v, axis=1)
    u = np.where(dist[:, None] > _TINY, v / np.maximum(dist, _TINY)[:, None], [0.0, -1.0, 0.0])
    lo = abs(upper - lower) * (1 + REACH_MARGIN) + _TINY
    hi = (upper + lower) * (1 - REACH_MARGIN)
    d = np.clip(dist, lo, hi)
    end = root + d[:, None] * u
    x = (upper ** 2 - lower ** 2 + d ** 2) / (2 * d)
    rho = np.sqrt(np.maximum(upper ** 2 - x ** 2, 0.0))
    centre = root + x[:, None] * u
    w = hint - centre
    w -= np.sum(w * u, axis=1, keepdims=True) * u
    wn = np.linalg.norm(w, axis=1)
    # A hint on the chain's axis leaves the bend free: take any perpendicular.
    helper = np.eye(3)[np.argmin(np.abs(u), axis=1)]
    alt = np.cross(u, helper)
    w = np.where(wn[:, None] > _TINY, w / np.maximum(wn, _TINY)[:, None],
                 alt / np.linalg.norm(alt, axis=1, keepdims=True))
    return centre + rho[:, None] * w, end


def ik_chain(free, length):
    """Joints by two-link IK towards the second corner, the last link at the end point."""
    joints = [free[:, 0]]
    if len(length) == 1:
        joints.append(free[:, 0] + length[0] * unit(free[:, 1] - free[:, 0]))
    else:
        bend, end = two_link_ik(free[:, 0], free[:, 2], length[0], length[1], free[:, 1])
        joints += [bend, end]
        if len(length) == 3:
            joints.append(end + length[2] * unit(free[:, 3] - end))
    return np.stack(joints, axis=1)


def rechain(joints, root, length):
    """Root kept, each link its fixed length along its (smoothed) direction."""
    out = joints.copy()
    out[:, 0] = root
    for k, ell in enumerate(length):
        out[:, k + 1] = out[:, k] + ell * unit(joints[:, k + 1] - joints[:, k])
    return out
