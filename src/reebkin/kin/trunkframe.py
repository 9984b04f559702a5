"""The trunk frame of each frame: pelvis, thorax, and the fixed places the limbs hang from."""

import numpy as np

from .polyline import RESAMPLE_M, arc_length, cut, line_of, resample
from .rigid import unit

__all__ = ['MIN_FIT_FRAMES', 'TRUNKS', 'trunk_frames', 'half_axes', 'neck_below_head', 'fit_frames']

# Fewest frames showing both arms from which the trunk frame's fixed places are learnt;
# with fewer, every frame with a trunk counts.
MIN_FIT_FRAMES = 3
#: How the trunk frames are built (see :func:`reebkin.kin.chains.chain_structure`).
TRUNKS = ("rigid", "split", "thorax")
# Below this length (m) a vector has no direction.
_TINY = 1e-9


def trunk_frames(low, high, facing, *, lateral=None):
    """Orthonormal trunk frames: columns (left, up the trunk, forward).

    Parameters
    ----------
    low, high : (F, 3) float64
        Lower (pelvis) and upper (neck) trunk points.
    facing : (F, 3) float64
        Forward direction (projected perpendicular to the trunk here).
    lateral : (F, 3) float64, optional
        Left direction; when given it fixes the frame instead of `facing`
        (projected perpendicular to the trunk, forward is then ``left x up``):
        a thorax bent far forward points its up axis along the facing, but
        stays square to the pelvis's left.

    Returns
    -------
    (F, 3, 3) float64
        ``R[f] @ local + origin`` maps trunk coordinates to world.

    Examples
    --------
    >>> R = trunk_frames(np.zeros((1, 3)), np.array([[0.0, 2, 0]]), np.array([[0.0, 0, 1]]))
    >>> R[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    >>> R = trunk_frames(np.zeros((1, 3)), np.array([[0.0, 0, 2]]), np.array([[0.0, 0, 1]]),
    ...                  lateral=np.array([[1.0, 0, 0]]))
    >>> R[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    """
    y = np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)
    y /= np.maximum(np.linalg.norm(y, axis=1, keepdims=True), _TINY)
    if lateral is not None:
        x = np.asarray(lateral, dtype=np.float64)
        x = x - np.sum(x * y, axis=1, keepdims=True) * y
        x /= np.maximum(np.linalg.norm(x, axis=1, keepdims=True), _TINY)
        return np.stack([x, y, np.cross(x, y)], axis=2)
    z = np.asarray(facing, dtype=np.float64)
    z = z - np.sum(z * y, axis=1, keepdims=True) * y
    z /= np.maximum(np.linalg.norm(z, axis=1, keepdims=True), _TINY)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=2)


def half_axes(spine):
    """(2, 3) main directions (upwards) of the lower and upper halves of a trunk path."""
    q = resample(spine, RESAMPLE_M) if len(spine) > 1 else spine
    if len(q) < 3:
        d = unit(spine[-1] - spine[0])
        return np.stack([d, d])
    half = len(q) // 2
    return np.stack([line_of(q[:half + 1])[1], line_of(q[half:])[1]])


def neck_below_head(polylines, lost_arm, head_paths):
    """Trunk paths of frames that lost an arm, cut at the head branch's usual length below its end.

    Parameters
    ----------
    polylines : list of dict str -> (k, 3) float64
        Per frame its branch polylines; ``"trunk"`` (pelvis node to neck
        node) is replaced in place.
    lost_arm : sequence of (k, 3) float64 or None
        Per frame that shows its own trunk and head but not both arms, the
        path from the pelvis node through the neck node to the head end.
    head_paths : sequence of float
        Head branch path lengths (m) of the frames that show both arms.

    Returns
    -------
    list of int
        The frames whose trunk was cut.

    Notes
    -----
    An arm lost on the torso leaves no junction where it leaves the trunk:
    the neck node found with its stand-in lies wherever the hand does, often
    at the waist. Such a frame's neck node is put the head branch's median
    path length (over the frames that show both arms) below its head end
    instead; a cut within :data:`reebkin.kin.polyline.RESAMPLE_M` of the
    pelvis is not made. Added for CMU 131_01, whose frames with an arm glued to
    the torso gave 135-290 mm trunks against ~400 mm (commit d6dad06).

    Examples
    --------
    >>> path = np.c_[np.zeros(11), np.linspace(0.0, 1.0, 11), np.zeros(11)]
    >>> polylines = [{"trunk": path[:3]}]
    >>> neck_below_head(polylines, [path], [0.25]), np.round(polylines[0]["trunk"][-1], 6).tolist()
    ([0], [0.0, 0.75, 0.0])
    """
    done = []
    for f, path in enumerate(lost_arm):
        if path is not None and head_paths:
            keep = arc_length(path) - float(np.median(head_paths))
            if keep > RESAMPLE_M:
                polylines[f]["trunk"] = cut(path, keep)
                done.append(f)
    return done


def fit_frames(has_trunk, shows_arms):
    """(F,) bool: the frames the trunk frame's fixed places are learnt from.

    Those whose own graph shows the trunk and both arms when there are at
    least :data:`MIN_FIT_FRAMES`, else every frame with a trunk: elsewhere the
    neck node, and with it the trunk frame, is an estimate. Added with
    :func:`neck_below_head` for CMU 131_01's glued arms (commit d6dad06).

    Examples
    --------
    >>> fit_frames(np.array([True, True, True, True]), np.array([True, False, True, True])).tolist()
    [True, False, True, True]
    >>> fit_frames(np.array([True, True]), np.array([True, False])).tolist()
    [True, True]
    """
    both = has_trunk & shows_arms
    return both if np.count_nonzero(both) >= MIN_FIT_FRAMES else has_trunk
