"""The articulated parameterisation of a joint tree: a root shift and a rotation per link group.

A constant-length structure is fitted frame by frame (:mod:`reebkin.kin.refine`
to the branch polylines, :mod:`reebkin.kin.shapefit` into the visual hull) over
its articulated degrees of freedom only, so that the link lengths and the
shapes of its rigid groups (pelvis, thorax) hold by construction. This module
builds that articulation (:func:`tree`), its starting offsets
(:func:`start_offsets`), the joints of a state (:func:`pose`), a step
(:func:`advance`), the joints' Jacobian in a step (:func:`motion`) and the
second-order part of linear residuals (:func:`curvature`).
"""

from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from .solver import levenberg_marquardt

__all__ = ["Tree", "tree", "start_offsets", "pose", "advance", "motion", "curvature",
           "impose_lengths"]

# Below this length (m) a vector has no direction.
_TINY = 1e-9
# A rigid group's starting shape is turned onto its pairs' distances until they are off by no
# more than this (m) in all, far below the exactness the structure needs...
_SHAPE_TOL_M = 1e-12
# ... or, for distances that no shape meets, once a step gains less than this share of the
# cost, or after this many steps (a least-squares shape is then as good as any).
_SHAPE_COST_RTOL = 1e-10
_SHAPE_STEPS = 100


class Tree(NamedTuple):
    """The articulation of a joint tree: which rotation moves which joints."""

    parents: np.ndarray     # (J,) int64, -1 for a root
    roots: np.ndarray       # (R,) int64
    group_of: np.ndarray    # (J,) int64: rotation group of the link to each joint, -1 for roots
    pivots: np.ndarray      # (G,) int64: the joint each group's links hang from
    up: np.ndarray          # (G,) int64: the group of the link to the pivot, -1 at a root
    ancestry: np.ndarray    # (J, J) float64: 1 where column j is row k or an ancestor of it
    moved: np.ndarray       # (J, G) bool: joint k hangs from one of group g's links
    above: np.ndarray       # (G, G) float64: 1 where group i is above group j (row j, column i)


def tree(parents, pairs):
    """The articulation of a tree under rigid pairs, and the pairs it cannot hold exactly.

    Links to siblings that a pair ties form one group, rotating as one body
    about their shared parent; every other link is a group of its own. A
    pair of parent and child is that link, whose length holds anyway.

    Returns
    -------
    Tree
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
    art = Tree(parents=parents, roots=np.flatnonzero(parents < 0), group_of=group_of,
                 pivots=pivots, up=up, ancestry=ancestry, moved=ancestry @ member > 0,
                 above=above)
    return art, shape_pairs, rest


def start_offsets(joints, lengths, tree, shape_pairs):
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

    out, _ = levenberg_marquardt(evaluate, advance, offsets, step_tol=0.0,
                                  cost_rtol=_SHAPE_COST_RTOL, max_steps=_SHAPE_STEPS,
                                  cost_tol=_SHAPE_TOL_M ** 2)
    return out


def pose(root_xyz, rotations, offsets, tree):
    """(J, 3) joints of the articulation: each link's offset turned by its group's rotation."""
    world = offsets.copy()
    links = np.flatnonzero(tree.group_of >= 0)
    world[links] = np.einsum("jab,jb->ja", rotations[tree.group_of[links]], offsets[links])
    world[tree.roots] = root_xyz
    return tree.ancestry @ world


def advance(root_xyz, rotations, step, tree):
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


def motion(x, tree):
    """(3J, 3R + 3G) d joints / d step of :func:`advance` at step 0, joints `x`.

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


def curvature(x, pull, tree):
    """(3R + 3G, 3R + 3G) Hessian in the step of :func:`advance` of ``sum_k pull_k . x_k``.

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
