"""Articulated fit of a constant-length structure to each frame's branch polylines.

The compact structure of :mod:`reebkin.kin.chains` places each limb's root
joint (hip, shoulder) fixed in a trunk frame built from two graph nodes, so
a trunk that bends sideways or twists (a dance) carries the shoulders off
the arms. Here every frame's joints are moved together, by nonlinear least
squares over the structure's articulated degrees of freedom (a translation
of the root and a rotation per link or rigid group of links;
:mod:`reebkin.kin.articulation`), so that each
branch's bones pass through that branch's medial points while the link
lengths and the shape of the pelvis and thorax stay those of the structure.
"""

import dataclasses
from typing import NamedTuple

import numpy as np

from .articulation import advance as _advance
from .articulation import curvature as _curvature
from .articulation import impose_lengths
from .articulation import motion as _motion
from .articulation import pose as _pose
from .articulation import start_offsets as _start_offsets
from .articulation import tree as _tree
from .solver import levenberg_marquardt as _levenberg_marquardt

__all__ = ["RefineWeights", "refine_frame", "impose_lengths"]

# Below this length (m) a vector has no direction.
_TINY = 1e-9
# The fit stops once an accepted step moves no joint by more than this (m): a micrometre is
# three orders below the millimetres the medial points resolve...
_STEP_TOL_M = 1e-6
# ... or once a step lowers the cost by less than this share of it: the nearest-bone residuals
# are only piecewise smooth, and past this the steps trade points between bones (on the walk,
# dance_a and cmu_walk clips, 1e-10 gives the same mean cost to 1e-4 for about twice the steps)...
_COST_RTOL = 1e-6
# ... or after this many steps, a guard only: the slowest fit on those clips (a frame whose arms
# no data sees, sliding off a saddle) took about 540 trials, rejected ones included.
_MAX_STEPS = 1000


@dataclasses.dataclass(frozen=True)
class RefineWeights:
    """Square roots of the weights of the residuals of :func:`refine_frame` (per metre).

    Attributes
    ----------
    points : float
        Gap of a branch point to the nearest bone of its branch.
    ends : float
        Gap of a branch's end joint to the branch's end point.
    rigid : float
        Distance between two joints of a rigid pair against the pair's, for
        the pairs that do not tie links of one parent (see
        :func:`refine_frame`); the others hold exactly by construction.
    prior : float
        Joint against its starting position (keeps joints no data sees in place).
    """

    points: float = 1.0
    ends: float = 2.0
    rigid: float = 30.0
    prior: float = 0.05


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


class _Data(NamedTuple):
    """What one frame's joints are fitted to."""

    prior: np.ndarray       # (J, 3) the given starting joints
    points: np.ndarray      # (P, 3) branch points
    bones: np.ndarray       # (P, S) joints whose links each point may lie on, -1 past the last
    end_idx: np.ndarray     # (E,) int64 joints with an end point
    end_xyz: np.ndarray     # (E, 3) their end points
    pairs: np.ndarray       # (Q, 2) int64 rigid pairs left to penalties
    distances: np.ndarray   # (Q,) their distances


def _nearest_bones(points, bones, x, parents):
    """Per point the nearest of its own links: (joint ending the link, clamped t, gap)."""
    have = bones >= 0
    b = np.where(have, bones, 0)
    a = np.where(have, parents[b], 0)
    d = x[b] - x[a]                                             # (P, S, 3)
    r = points[:, None] - x[a]
    t = np.clip(np.einsum("psc,psc->ps", r, d) / np.maximum(np.sum(d * d, axis=2), _TINY ** 2),
                0.0, 1.0)
    gap = r - t[..., None] * d
    k = np.argmin(np.where(have, np.sum(gap * gap, axis=2), np.inf), axis=1)
    rows = np.arange(len(points))
    return b[rows, k], t[rows, k], gap[rows, k]


def _terms(x, motion, data, parents, w):
    """Residuals of the fit at joints `x`, and their Jacobian in the step given `motion`.

    `motion` is :func:`_motion` at `x`: each residual's Jacobian in the
    joints (sparse: one or two joints per residual) is carried through it.
    """
    per_joint = motion.reshape(len(x), 3, -1)
    res, jac = [w.prior * (x - data.prior).ravel()], [w.prior * motion]
    if len(data.points):
        b, t, gap = _nearest_bones(data.points, data.bones, x, parents)
        a = parents[b]
        ja, jb = _gap_jacobians(data.points, x[a], x[b], t)
        block = (np.einsum("pij,pjn->pin", ja, per_joint[a])
                 + np.einsum("pij,pjn->pin", jb, per_joint[b]))
        res.append(w.points * gap.ravel())
        jac.append(w.points * block.reshape(-1, motion.shape[1]))
    if len(data.end_idx):
        res.append(w.ends * (x[data.end_idx] - data.end_xyz).ravel())
        jac.append(w.ends * per_joint[data.end_idx].reshape(-1, motion.shape[1]))
    if len(data.pairs):
        i, j = data.pairs.T
        v = x[i] - x[j]
        n = np.linalg.norm(v, axis=1)
        u = v / np.maximum(n, _TINY)[:, None]
        res.append(w.rigid * (n - data.distances))
        jac.append(w.rigid * np.einsum("qc,qcn->qn", u, per_joint[i] - per_joint[j]))
    return np.concatenate(res), np.vstack(jac)


def refine_frame(joints, parents, lengths, *, branch_points, bones, end_points=None,
                 rigid_pairs=None, weights=None):
    """Joints of one frame moved so that each branch's bones pass through its points.

    Parameters
    ----------
    joints : (J, 3) float64
        Starting joints (metres).
    parents : (J,) int64
        ``parents[j] < j``; -1 for the root.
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
        Pairs of siblings, and of a parent and its child, hold exactly; any
        other pair is held by a penalty weighted by ``weights.rigid``.
    weights : RefineWeights, optional

    Returns
    -------
    (J, 3) float64
        The fitted joints; the input is not modified.

    Notes
    -----
    The joints move only along the structure's articulated degrees of
    freedom, so that the link lengths and the rigid groups' shapes hold by
    construction:

    1. Links from one parent that rigid pairs of siblings tie together (the
       hips and the first spine joint below the pelvis; the neck and the
       shoulders below the last spine joint) form a group that turns as one
       body about that parent; every other link is a group of its own. A
       pair of a parent and its child is that link, which keeps its given
       length (``lengths`` wins over the pair's distance). A pair of other
       joints (not siblings, nor parent and child) fits no group and stays
       a penalty on its distance.
    2. The starting pose is the given one with each link set to its length
       along its given direction (as :func:`impose_lengths`), and each
       group's links turned about their parent, the least, to give its
       sibling pairs their distances (in the least-squares sense where no
       shape meets them all).
    3. The unknowns are the root's translation and one rotation per group: a
       joint is its parent plus its starting offset turned by its group's
       rotation, from the root out. A step turns a group's subtree about its
       parent (``R <- exp([w]x) R``), so the Jacobian of a joint in a
       group's rotation is ``-[x_joint - x_parent]x`` for every joint that
       hangs from the group.
    4. The residuals are those of a fit over the free joint positions: a
       branch point's vector to the nearest of its branch's bones, a
       branch's end joint's vector to its end point, and a weak prior
       holding each joint to its given place. A branch's points that lie
       before the start of its first bone at the given pose are left out:
       they belong to the body the branch hangs from.
    5. Damped Newton steps (:func:`_levenberg_marquardt`) minimise the sum
       of squares, with the Jacobian by the chain rule through the joint
       positions and the exact second-order terms of the prior and the ends
       (which are linear in the joints), until a step moves no joint by a
       micrometre or gains less than ``1e-6`` of the cost.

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
    x_prior = np.array(joints, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.float64)
    tree, shape_pairs, rest = _tree(parents, list(rigid_pairs or []))
    offsets = _start_offsets(x_prior, lengths, tree, shape_pairs)
    points, candidates = [], []
    for b, pts in branch_points.items():
        idx = np.asarray(bones.get(b, ()), dtype=np.int64)
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        if not len(idx) or not len(pts):
            continue
        # Points before the start of the branch's first bone belong to the body it hangs
        # from (the crotch below the hips, the torso inside a shoulder): they would pull the
        # chain's root out along it.
        end, t, _ = _nearest_bones(pts, np.broadcast_to(idx, (len(pts), len(idx))), x_prior,
                                   parents)
        pts = pts[~(~np.isin(parents[end], idx) & (t <= 0.0))]
        points.append(pts)
        candidates.append(np.broadcast_to(idx, (len(pts), len(idx))))
    width = max((c.shape[1] for c in candidates), default=0)
    ends = sorted((end_points or {}).items())
    data = _Data(prior=x_prior, points=np.vstack(points) if points else np.zeros((0, 3)),
                 bones=np.vstack([np.pad(c, ((0, 0), (0, width - c.shape[1])), constant_values=-1)
                                  for c in candidates]) if candidates
                 else np.zeros((0, 0), dtype=np.int64),
                 end_idx=np.array([k for k, _ in ends], dtype=np.int64),
                 end_xyz=np.array([p for _, p in ends], dtype=np.float64).reshape(-1, 3),
                 pairs=np.array([(a, b) for a, b, _ in rest], dtype=np.int64).reshape(-1, 2),
                 distances=np.array([d for _, _, d in rest], dtype=np.float64))

    def evaluate(state):
        x = _pose(*state, offsets, tree)
        r, jac = _terms(x, _motion(x, tree), data, parents, w)
        # The prior and the ends are linear in the joints: their residuals times their
        # weights give the exact second-order part of their share of the Hessian.
        pull = w.prior ** 2 * (x - x_prior)
        np.add.at(pull, data.end_idx, w.ends ** 2 * (x[data.end_idx] - data.end_xyz))
        return x, r, jac, _curvature(x, pull, tree)

    start = (offsets[tree.roots], np.tile(np.eye(3), (len(tree.pivots), 1, 1)))
    _, x = _levenberg_marquardt(evaluate, lambda s, step: _advance(*s, step, tree), start,
                                step_tol=_STEP_TOL_M, cost_rtol=_COST_RTOL, max_steps=_MAX_STEPS)
    return x


