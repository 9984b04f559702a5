"""Articulated fit of a constant-length structure to each frame's branch polylines.

The compact structure of :mod:`reebkin.kin.chains` places each limb's root
joint (hip, shoulder) fixed in a trunk frame built from two graph nodes, so
a trunk that bends sideways or twists (a dance) carries the shoulders off
the arms. Here every frame's joints are moved together, by nonlinear least
squares over the structure's articulated degrees of freedom (a translation
of the root and a rotation per link or rigid group of links), so that each
branch's bones pass through that branch's medial points while the link
lengths and the shape of the pelvis and thorax stay those of the structure.
"""

import dataclasses
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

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
# Damping of the first step, in Marquardt's scaling (the diagonal of J^T J, which weighs the
# root's metres against the rotations' radians), and the damping past which no descent is
# left to find: the fit sits at a minimum to working precision.
_DAMPING_START = 1e-3
_DAMPING_MAX = 1e10
# Damping never drops below this, so that a step stays defined where the Hessian is singular
# (a link's twist about its own axis moves nothing but the subtree its children could turn).
_DAMPING_MIN = 1e-9
# A rigid group's starting shape is turned onto its pairs' distances until they are off by no
# more than this (m) in all, far below the exactness the structure needs...
_SHAPE_TOL_M = 1e-12
# ... or, for distances that no shape meets, once a step gains less than this share of the
# cost, or after this many steps (a least-squares shape is then as good as any).
_SHAPE_COST_RTOL = 1e-10
_SHAPE_STEPS = 100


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


class _Tree(NamedTuple):
    """The articulation of a joint tree: which rotation moves which joints."""

    parents: np.ndarray     # (J,) int64, -1 for a root
    roots: np.ndarray       # (R,) int64
    group_of: np.ndarray    # (J,) int64: rotation group of the link to each joint, -1 for roots
    pivots: np.ndarray      # (G,) int64: the joint each group's links hang from
    up: np.ndarray          # (G,) int64: the group of the link to the pivot, -1 at a root
    ancestry: np.ndarray    # (J, J) float64: 1 where column j is row k or an ancestor of it
    moved: np.ndarray       # (J, G) bool: joint k hangs from one of group g's links
    above: np.ndarray       # (G, G) float64: 1 where group i is above group j (row j, column i)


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


def _tree(parents, pairs):
    """The articulation of a tree under rigid pairs, and the pairs it cannot hold exactly.

    Links to siblings that a pair ties form one group, rotating as one body
    about their shared parent; every other link is a group of its own. A
    pair of parent and child is that link, whose length holds anyway.

    Returns
    -------
    _Tree
    shape_pairs : list of (int, int, float)
        The sibling pairs: they fix their group's shape.
    rest : list of (int, int, float)
        All other pairs, left to penalties.
    """
    n = len(parents)
    label = np.arange(n)

    def find(j):
        while label[j] != j:
            j = label[j]
        return j

    shape_pairs, rest = [], []
    for a, b, d in pairs:
        a, b, d = int(a), int(b), float(d)
        if a != b and (parents[a] == b or parents[b] == a):
            continue
        if a != b and parents[a] >= 0 and parents[a] == parents[b]:
            ra, rb = find(a), find(b)
            label[max(ra, rb)] = min(ra, rb)
            shape_pairs.append((a, b, d))
        else:
            rest.append((a, b, d))
    links = np.flatnonzero(parents >= 0)
    # A group is named by its lowest joint, and as parents[j] < j, a group's parent group has a
    # lower name: groups sorted by name come from the root out.
    names = np.array([find(j) for j in links], dtype=np.int64)
    order = np.unique(names)
    group_of = np.full(n, -1, dtype=np.int64)
    group_of[links] = np.searchsorted(order, names)
    pivots = parents[order] if len(order) else np.zeros(0, dtype=np.int64)
    up = group_of[pivots]
    ancestry = np.zeros((n, n))
    for k in range(n):
        if parents[k] >= 0:
            ancestry[k] = ancestry[parents[k]]
        ancestry[k, k] = 1.0
    member = np.zeros((n, len(order)))
    member[links, group_of[links]] = 1.0
    above = np.zeros((len(order), len(order)))
    for g, u in enumerate(up):
        if u >= 0:
            above[g] = above[u]
            above[g, u] = 1.0
    tree = _Tree(parents=parents, roots=np.flatnonzero(parents < 0), group_of=group_of,
                 pivots=pivots, up=up, ancestry=ancestry, moved=ancestry @ member > 0,
                 above=above)
    return tree, shape_pairs, rest


def _start_offsets(joints, lengths, tree, shape_pairs):
    """(J, 3) each joint's offset from its parent (a root: its place) at the starting pose.

    Each link along its starting direction with its given length, as
    :func:`impose_lengths`; then each group's links turned (by damped
    Gauss-Newton steps from there, so the least) to give its sibling pairs
    their distances.
    """
    parents = tree.parents
    links = np.flatnonzero(parents >= 0)
    out = impose_lengths(joints, parents, lengths)
    out[links] -= out[parents[links]]
    by_group = {}
    for a, b, dist in shape_pairs:
        by_group.setdefault(tree.group_of[a], []).append((a, b, dist))
    for g, pairs in sorted(by_group.items()):
        members = np.flatnonzero(tree.group_of == g)
        out[members] = _meet_distances(out[members], members, pairs)
    return out


def _meet_distances(offsets, members, pairs):
    """(n, 3) one group's link offsets, each turned about the pivot, to give the pairs' distances.

    Turning keeps each link's length; distances that no shape meets (the
    medians of a near-flat group can break the triangle inequality) are
    met in the least-squares sense, nearest the start.
    """
    at = {int(j): i for i, j in enumerate(members)}
    ia = np.array([at[a] for a, _, _ in pairs])
    ib = np.array([at[b] for _, b, _ in pairs])
    target = np.array([d for _, _, d in pairs])
    rows = np.arange(len(pairs))

    def evaluate(o):
        v = o[ia] - o[ib]
        norm = np.linalg.norm(v, axis=1)
        u = v / np.maximum(norm, _TINY)[:, None]
        jac = np.zeros((len(pairs), len(o), 3))
        jac[rows, ia] += np.cross(o[ia], u)
        jac[rows, ib] -= np.cross(o[ib], u)
        return o, norm - target, jac.reshape(len(pairs), -1), None

    def advance(o, step):
        return np.einsum("nab,nb->na", Rotation.from_rotvec(step.reshape(-1, 3)).as_matrix(), o)

    out, _ = _levenberg_marquardt(evaluate, advance, offsets, step_tol=0.0,
                                  cost_rtol=_SHAPE_COST_RTOL, max_steps=_SHAPE_STEPS,
                                  cost_tol=_SHAPE_TOL_M ** 2)
    return out


def _pose(root_xyz, rotations, offsets, tree):
    """(J, 3) joints of the articulation: each link's offset turned by its group's rotation."""
    world = offsets.copy()
    links = np.flatnonzero(tree.group_of >= 0)
    world[links] = np.einsum("jab,jb->ja", rotations[tree.group_of[links]], offsets[links])
    world[tree.roots] = root_xyz
    return tree.ancestry @ world


def _advance(root_xyz, rotations, step, tree):
    """The articulation after a step: root translations, then per group a rotation vector.

    A group's rotation turns the subtree hanging from its links about its
    pivot, in the world frame; the subtree of a parent group turns with it.
    """
    n_roots = len(tree.roots)
    turn = Rotation.from_rotvec(step[3 * n_roots:].reshape(-1, 3)).as_matrix()
    for g, u in enumerate(tree.up):
        if u >= 0:
            turn[g] = turn[u] @ turn[g]
    return root_xyz + step[:3 * n_roots].reshape(-1, 3), turn @ rotations


def _motion(x, tree):
    """(3J, 3R + 3G) d joints / d step of :func:`_advance` at step 0, joints `x`.

    A root's translation moves its whole tree; group g's rotation vector w
    moves every joint k hanging from its links by w x (x_k - x_pivot).
    """
    n, n_roots, n_groups = len(x), len(tree.roots), len(tree.pivots)
    out = np.zeros((n, 3, n_roots + n_groups, 3))
    out[:, :, :n_roots] = np.einsum("kr,ab->karb", tree.ancestry[:, tree.roots], np.eye(3))
    arm = x[tree.pivots][None] - x[:, None]                         # (J, G, 3)
    skew = np.zeros((n, n_groups, 3, 3))
    skew[..., 0, 1], skew[..., 0, 2], skew[..., 1, 2] = -arm[..., 2], arm[..., 1], -arm[..., 0]
    skew[..., 1, 0], skew[..., 2, 0], skew[..., 2, 1] = arm[..., 2], -arm[..., 1], arm[..., 0]
    out[:, :, n_roots:] = np.where(tree.moved[..., None, None], skew, 0.0).transpose(0, 2, 1, 3)
    return out.reshape(3 * n, 3 * (n_roots + n_groups))


def _curvature(x, pull, tree):
    """(3R + 3G, 3R + 3G) Hessian in the step of :func:`_advance` of ``sum_k pull_k . x_k``.

    The second-order part of the Hessian of the residuals that are linear
    in the joints (prior, ends), ``pull`` being their residuals times
    their weights: without it, Gauss-Newton crawls when a joint that no
    data sees is held to a place its links cannot reach (a missing arm's
    interpolated shoulder). Turning group g by w and a group above it by
    v moves joint k by ``v x (w x (x_k - x_pivot(g)))`` to second order.
    """
    n_roots, n_groups = len(tree.roots), len(tree.pivots)
    arm = np.where(tree.moved[..., None], x[:, None] - x[tree.pivots][None], 0.0)  # (J, G, 3)
    # pull . (v x (w x arm)) = v^T (arm pull^T - (pull . arm) I) w
    c = (np.einsum("kga,kb->gab", arm, pull)
         - np.einsum("kga,ka->g", arm, pull)[:, None, None] * np.eye(3))
    out = np.zeros((n_roots + n_groups, 3, n_roots + n_groups, 3))
    cross = np.einsum("ji,jab->iajb", tree.above, c)
    out[n_roots:, :, n_roots:] = cross + cross.transpose(2, 3, 0, 1)
    rows = n_roots + np.arange(n_groups)
    out[rows, :, rows] += 0.5 * (c + c.transpose(0, 2, 1))
    return out.reshape(3 * (n_roots + n_groups), -1)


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


def _levenberg_marquardt(evaluate, advance, state, *, step_tol, cost_rtol, max_steps,
                         cost_tol=0.0):
    """The state that minimises ``|r|^2`` by damped Newton steps from `state`.

    ``evaluate(state)`` gives (points, residuals r, Jacobian J of r in the
    step, second-order part S of the Hessian or None) and
    ``advance(state, step)`` the state after a step. The model Hessian
    ``J^T J + S`` (Gauss-Newton where S is None) is taken with its
    eigenvalues by magnitude, in Marquardt's scaling, plus the damping: a
    saddle-free Newton step (Dauphin et al. 2014), which leaves a saddle
    along its negative curvature instead of crawling from it. The damping
    follows the gain ratio of each step (Nielsen 1999), which keeps it from
    swinging between accepted and rejected steps. Stops once a step moves
    no point by more than `step_tol`, lowers the cost by less than
    `cost_rtol` of it, or brings it to `cost_tol`; or after `max_steps`.
    """
    x, r, jac, curv = evaluate(state)
    cost = r @ r
    damping, grow = _DAMPING_START, 2.0
    for _ in range(max_steps):
        grad = jac.T @ r
        if cost <= cost_tol or not np.any(grad):
            break
        gauss = jac.T @ jac
        hess = gauss if curv is None else gauss + curv
        diag = np.diag(gauss)
        scale = np.sqrt(np.maximum(diag, _TINY * max(np.max(diag), _TINY)))
        eig, vec = np.linalg.eigh(hess / np.outer(scale, scale))
        along = vec.T @ (grad / scale)
        while damping <= _DAMPING_MAX:
            step = -(vec @ (along / (np.abs(eig) + damping))) / scale
            new = advance(state, step)
            x_new, r_new, jac_new, curv_new = evaluate(new)
            cost_new = r_new @ r_new
            predicted = -(2.0 * grad @ step + step @ hess @ step)
            if cost_new < cost and predicted > 0.0:
                break
            damping *= grow
            grow *= 2.0
        else:
            break
        gain = (cost - cost_new) / predicted
        damping = max(damping * max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3), _DAMPING_MIN)
        grow = 2.0
        moved = np.max(np.abs(x_new - x))
        drop = cost - cost_new
        state, x, r, jac, curv, cost = new, x_new, r_new, jac_new, curv_new, cost_new
        if moved <= step_tol or drop <= cost_rtol * (cost + drop):
            break
    return state, x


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
