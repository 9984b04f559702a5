"""Rigid-motion helpers: least rotations, Kabsch fits, velocities and frame changes.

The kinematic modules move points with rigid bodies (a segment of deformed
model nodes, a trunk frame, a link); the few operations they share live here,
free of any body vocabulary, so that the modules using them (``cluster``,
``integrate``, ``chains``) need not import each other.
"""

import numpy as np

from ..errors import ReebkinError

__all__ = ["COLLINEAR", "minimal_rotation", "kabsch", "node_velocities", "to_local", "to_world",
           "unit"]

# Below this length (m) a vector has no direction.
_TINY = 1e-9
#: Nodes whose second principal spread is below this share of the first lie on a line.
COLLINEAR = 1e-2


def minimal_rotation(u, v):
    """Rotation of least angle taking direction `u` onto direction `v`.

    Parameters
    ----------
    u, v : (..., 3) float64
        Non-zero vectors (normalised here).

    Returns
    -------
    (..., 3, 3) float64
        ``R @ u/|u| == v/|v|``; for opposite vectors a half turn about an axis
        perpendicular to `u`.

    Examples
    --------
    >>> R = minimal_rotation(np.array([1.0, 0, 0]), np.array([0.0, 2, 0]))
    >>> np.round(R @ [1.0, 0, 0], 12) + 0.0
    array([0., 1., 0.])
    """
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), _TINY)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _TINY)
    k = np.cross(u, v)
    c = np.sum(u * v, axis=-1)
    kx = np.zeros(k.shape[:-1] + (3, 3))
    kx[..., 0, 1], kx[..., 0, 2], kx[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    kx[..., 1, 0], kx[..., 2, 0], kx[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    opposite = c < -1.0 + 1e-9
    scale = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    rot = np.eye(3) + kx + (kx @ kx) * scale[..., None, None]
    if np.any(opposite):
        uo = u[opposite]
        helper = np.eye(3)[np.argmin(np.abs(uo), axis=-1)]
        axis = np.cross(uo, helper)
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        rot[opposite] = 2.0 * axis[..., :, None] * axis[..., None, :] - np.eye(3)
    return rot


def kabsch(src, dst):
    """Least-squares rigid motions taking one frame's points onto each frame's.

    Parameters
    ----------
    src : (m, 3) float64
        The points in one frame.
    dst : (T, m, 3) float64
        The same points in each frame.

    Returns
    -------
    rot : (T, 3, 3) float64
    shift : (T, 3) float64
        ``dst[t] ~ rot[t] @ src + shift[t]``.

    Notes
    -----
    Kabsch's SVD solution with the reflection fixed. Points on one line
    (fewer than three, or a second spread below :data:`COLLINEAR` of the
    first) leave the twist about the line unobservable: the least rotation
    turning the line is taken (a limb keeps its parent's twist).

    Examples
    --------
    >>> src = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> turn = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    >>> rot, shift = kabsch(src, (src @ turn.T + [1.0, 2, 3])[None])
    >>> bool(np.allclose(rot[0], turn)), np.round(shift[0], 9).tolist()
    (True, [1.0, 2.0, 3.0])
    """
    cs, cd = src.mean(axis=0), dst.mean(axis=1)
    _, spread, axes = np.linalg.svd(src - cs)
    if len(src) < 3 or spread[1] <= COLLINEAR * spread[0]:
        line = axes[0]
        centred = dst - cd[:, None]
        moved = np.linalg.svd(centred)[2][:, 0]                     # (T, 3)
        along = np.einsum("tmk,m->tk", centred, (src - cs) @ line)
        moved *= np.where(np.sum(moved * along, axis=1) >= 0, 1.0, -1.0)[:, None]
        rot = minimal_rotation(np.broadcast_to(line, moved.shape), moved)
    else:
        u, _, vt = np.linalg.svd(np.einsum("mi,tmj->tij", src - cs, dst - cd[:, None]))
        v = np.swapaxes(vt, 1, 2)
        d = np.sign(np.linalg.det(v @ np.swapaxes(u, 1, 2)))
        d[d == 0] = 1.0
        fix = np.tile(np.eye(3), (len(dst), 1, 1))
        fix[:, 2, 2] = d
        rot = v @ fix @ np.swapaxes(u, 1, 2)
    return rot, cd - rot @ cs


def node_velocities(frames, positions):
    """Finite-difference velocities of the nodes.

    Parameters
    ----------
    frames : (T,) int64
    positions : (T, n, 3) float64

    Returns
    -------
    (T-1, n, 3) float64
        Forward differences divided by the frame step (metres per frame).

    Examples
    --------
    >>> p = np.zeros((3, 1, 3)); p[:, 0, 0] = [0.0, 1.0, 3.0]
    >>> node_velocities(np.array([0, 1, 3]), p)[:, 0, 0]
    array([1., 1.])
    """
    frames = np.asarray(frames, dtype=np.float64)
    step = np.diff(frames)
    if np.any(step <= 0):
        raise ReebkinError("fit frames are not strictly increasing; re-run the fit stage")
    return np.diff(np.asarray(positions, dtype=np.float64), axis=0) / step[:, None, None]


def to_local(rot, origin, world):
    """(F, 3) world points in per-frame frames (columns of `rot` (F, 3, 3), origins (F, 3)).

    Examples
    --------
    >>> to_local(np.eye(3)[None], np.ones((1, 3)), np.array([[1.0, 2, 3]])).tolist()
    [[0.0, 1.0, 2.0]]
    """
    return np.einsum("fji,fj->fi", rot, world - origin)


def to_world(rot, origin, local):
    """(F, 3) world points of local ones, the inverse of :func:`to_local` (`local` may be (3,)).

    Examples
    --------
    >>> to_world(np.eye(3)[None], np.ones((1, 3)), np.array([0.0, 1, 2])).tolist()
    [[1.0, 2.0, 3.0]]
    """
    return np.einsum("fij,fj->fi", rot, np.broadcast_to(local, origin.shape)) + origin


def unit(v):
    """Unit vectors along the last axis; a vector shorter than 1e-9 m becomes straight down.

    Examples
    --------
    >>> unit(np.array([[0.0, 3, 4], [0, 0, 0]])).tolist()
    [[0.0, 0.6, 0.8], [0.0, -1.0, 0.0]]
    """
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > _TINY, v / np.maximum(n, _TINY), [0.0, -1.0, 0.0])
