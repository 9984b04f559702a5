"""Articulated fit of a constant-length structure to each frame's branch polylines.

The compact structure of :mod:`reebkin.kin.chains` places each limb's root
joint (hip, shoulder) fixed in a trunk frame built from two graph nodes, so
a trunk that bends sideways or twists (a dance) carries the shoulders off
the arms. Here every frame's joints are moved together, by nonlinear least
squares, so that each branch's bones pass through that branch's medial
points, while the link lengths and the shape of the pelvis and thorax stay
those of the structure.
"""

import dataclasses

import numpy as np
from scipy.optimize import least_squares

__all__ = ["RefineWeights", "refine_frame", "impose_lengths"]

# Below this length (m) a vector has no direction.
_TINY = 1e-9


@dataclasses.dataclass(frozen=True)
class RefineWeights:
    """Square roots of the weights of the residuals of :func:`refine_frame` (per metre).

    Attributes
    ----------
    points : float
        Gap of a branch point to the nearest bone of its branch.
    ends : float
        Gap of a branch's end joint to the branch's end point.
    lengths : float
        Link length against the structure's.
    rigid : float
        Distance between two joints of one rigid group against the structure's.
    prior : float
        Joint against its starting position (keeps joints no data sees in place).
    """

    points: float = 1.0
    ends: float = 2.0
    lengths: float = 30.0
    rigid: float = 30.0
    prior: float = 0.05


def _nearest(points, starts, ends):
    """Nearest of the segments (starts[k], ends[k]) to each point: (index, clamped t, gap)."""
    d = ends - starts                                           # (s, 3)
    r = points[:, None] - starts[None]                          # (p, s, 3)
    t = np.clip(np.einsum("psc,sc->ps", r, d) / np.maximum(np.sum(d * d, axis=1), _TINY ** 2),
                0.0, 1.0)
    gap = r - t[..., None] * d[None]
    k = np.argmin(np.sum(gap * gap, axis=2), axis=1)
    rows = np.arange(len(points))
    return k, t[rows, k], gap[rows, k]


def _gap_jacobians(points, a, b, t):
    """d gap / d a and d gap / d b, (p, 3, 3) each, for gap = p - a - t (b - a), t clamped."""
    d = b - a
    dd = np.maximum(np.sum(d * d, axis=1), _TINY ** 2)[:, None]
    r = points - a
    eye = np.eye(3)[None]
    inside = ((t > 0.0) & (t < 1.0))[:, None]
    ds_da = np.where(inside, (-d - r) / dd + 2.0 * t[:, None] * d / dd, 0.0)
    ds_db = np.where(inside, r / dd - 2.0 * t[:, None] * d / dd, 0.0)
    ja = (t - 1.0)[:, None, None] * eye - d[:, :, None] * ds_da[:, None, :]
    jb = -t[:, None, None] * eye - d[:, :, None] * ds_db[:, None, :]
    return ja, jb


def refine_frame(joints, parents, lengths, *, branch_points, bones, end_points=None,
                 rigid_pairs=None, weights=None):
    """Joints of one frame moved so that each branch's bones pass through its points.

    Parameters
    ----------
    joints : (J, 3) float64
        Starting joints (metres).
    parents : (J,) int64
        -1 for the root.
    lengths : (J,) float64
        Link length to each joint's parent (the root's is unused).
    branch_points : dict str -> (p, 3) float64
        Medial points of each branch in this frame.
    bones : dict str -> sequence of int
        Per branch the joints whose links (to their parents) the branch's
        points may lie on.
    end_points : dict int -> (3,) float64, optional
        Joint index -> the point it should reach (a branch's end node).
    rigid_pairs : sequence of (int, int, float), optional
        Joint pairs whose distance is kept (the pelvis and thorax shapes).
    weights : RefineWeights, optional

    Returns
    -------
    (J, 3) float64
        The fitted joints; the input is not modified.

    Notes
    -----
    One trust-region least-squares problem per frame over all joint
    positions: a branch point's residual is its vector to the nearest of its
    branch's bones, links keep their lengths and rigid groups their shape as
    weighted penalties, and a weak prior holds the joints to their starting
    places. A branch's points that lie before the start of its first bone
    at the starting pose are left out: they belong to the body the branch
    hangs from. Exact lengths are restored afterwards with
    :func:`impose_lengths`.

    Examples
    --------
    A two-link chain pulled onto an L-shaped set of points:

    >>> j = np.array([[0.0, 0, 0], [0.7, 0.3, 0], [1.4, 0.0, 0]])
    >>> pts = np.array([[x, 0, 0] for x in np.linspace(0, 1, 11)] + [[1, y, 0] for y in np.linspace(0, 1, 11)])
    >>> out = refine_frame(j, np.array([-1, 0, 1]), np.array([0, 1.0, 1.0]),
    ...                    branch_points={"a": pts}, bones={"a": [1, 2]},
    ...                    end_points={2: np.array([1.0, 1, 0])})
    >>> (np.round(out, 2) + 0.0).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    w = weights or RefineWeights()
    x0 = np.array(joints, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.float64)
    links = np.flatnonzero(parents >= 0)
    groups = []
    for b, pts in branch_points.items():
        idx = np.asarray(bones.get(b, ()), dtype=np.int64)
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        if not len(idx) or not len(pts):
            continue
        # Points before the start of the branch's first bone belong to the body it hangs
        # from (the crotch below the hips, the torso inside a shoulder): they would pull the
        # chain's root out along it.
        first = ~np.isin(parents[idx], idx)
        k, t, _ = _nearest(pts, x0[parents[idx]], x0[idx])
        pts = pts[~(first[k] & (t <= 0.0))]
        if len(pts):
            groups.append((pts, idx))
    ends = sorted((end_points or {}).items())
    end_idx = np.array([k for k, _ in ends], dtype=np.int64)
    end_xyz = np.array([p for _, p in ends], dtype=np.float64).reshape(-1, 3)
    pairs = list(rigid_pairs or [])
    pa = np.array([a for a, _, _ in pairs], dtype=np.int64)
    pb = np.array([b for _, b, _ in pairs], dtype=np.int64)
    pd = np.array([d for _, _, d in pairs], dtype=np.float64)

    n_var = 3 * len(x0)

    def evaluate(flat):
        x = flat.reshape(-1, 3)
        res, jac = [w.prior * (x - x0).ravel()], [w.prior * np.eye(n_var)]
        for pts, idx in groups:
            a, b = x[parents[idx]], x[idx]
            k, t, gap = _nearest(pts, a, b)
            ja, jb = _gap_jacobians(pts, a[k], b[k], t)
            block = np.zeros((len(pts), 3, len(x), 3))
            rows = np.arange(len(pts))
            block[rows, :, parents[idx][k]] += ja
            block[rows, :, idx[k]] += jb
            res.append(w.points * gap.ravel())
            jac.append(w.points * block.reshape(3 * len(pts), n_var))
        if len(end_idx):
            res.append(w.ends * (x[end_idx] - end_xyz).ravel())
            block = np.zeros((len(end_idx), 3, len(x), 3))
            block[np.arange(len(end_idx)), :, end_idx] = np.eye(3)
            jac.append(w.ends * block.reshape(-1, n_var))
        for weight, i, j, target in ((w.lengths, links, parents[links], lengths[links]),
                                     (w.rigid, pa, pb, pd)):
            if not len(i):
                continue
            v = x[i] - x[j]
            n = np.linalg.norm(v, axis=1)
            u = v / np.maximum(n, _TINY)[:, None]
            res.append(weight * (n - target))
            block = np.zeros((len(i), len(x), 3))
            rows = np.arange(len(i))
            block[rows, i] += u
            block[rows, j] -= u
            jac.append(weight * block.reshape(len(i), n_var))
        return np.concatenate(res), np.vstack(jac)

    cache = {}

    def residuals(flat):
        cache["x"] = flat.copy()
        cache["rj"] = evaluate(flat)
        return cache["rj"][0]

    def jacobian(flat):
        if "x" not in cache or not np.array_equal(cache["x"], flat):
            residuals(flat)
        return cache["rj"][1]

    fit = least_squares(residuals, x0.ravel(), jac=jacobian, method="trf", x_scale=0.1)
    return fit.x.reshape(-1, 3)


def impose_lengths(positions, parents, lengths):
    """Each link set to its length along its own direction, from the root outwards.

    Parameters
    ----------
    positions : (..., J, 3) float64
    parents : (J,) int64
        ``parents[j] < j``; -1 for the root.
    lengths : (J,) float64

    Returns
    -------
    (..., J, 3) float64
        New array; the root is kept.

    Examples
    --------
    >>> impose_lengths(np.array([[0.0, 0, 0], [2, 0, 0], [2, 3, 0]]), np.array([-1, 0, 1]),
    ...                np.array([0, 1.0, 1.0])).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    src = np.asarray(positions, dtype=np.float64)
    out = src.copy()
    for j, p in enumerate(np.asarray(parents, dtype=np.int64)):
        if p < 0:
            continue
        d = src[..., j, :] - src[..., p, :]
        n = np.linalg.norm(d, axis=-1, keepdims=True)
        out[..., j, :] = out[..., p, :] + lengths[j] * np.where(n > _TINY, d / np.maximum(n, _TINY), 0.0)
    return out
