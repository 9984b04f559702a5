"""The trunk of the integrated structure, method 'paper' (Sec 2.5, Sec 2.3 (ii)).

The most detailed interval's trunk joints, less those no branch hangs from
(:func:`prune_trunk_leaves`); with ``integrate.trunk: human`` they are
replaced by a pelvis, a spine and a thorax at the legs' and arms' first
joints (:func:`human_trunk`).
"""

import numpy as np

from .bodyparts import PELVIS_BRANCHES, THORAX_BRANCHES

__all__ = ["prune_trunk_leaves", "human_trunk"]


def prune_trunk_leaves(names, parents, branches, source, positions, notes):
    """Drop trunk joints (other than the root) that no branch hangs from.

    Parameters
    ----------
    names, branches : sequence of str, length J
    parents : (J,) int64
        ``parents[j] < j``.
    source : sequence of int, length J
    positions : (F, J, 3) float64
    notes : list
        Receives a line naming the joints dropped.

    Returns
    -------
    names, parents, branches, source, positions
        The arguments themselves when nothing is dropped, else lists (names,
        branches, source) and arrays with the parents renumbered.

    Notes
    -----
    The five branches are the body's only end-points (Sec 2.3); a trunk piece beyond the
    joints where the limbs attach would be a sixth, spurious one.
    """
    keep = np.ones(len(names), dtype=bool)
    while True:
        has_child = np.zeros(len(names), dtype=bool)
        has_child[parents[keep & (parents >= 0)]] = True
        drop = keep & ~has_child & (np.array(branches) == "trunk") & (parents >= 0)
        if not drop.any():
            break
        keep &= ~drop
    if keep.all():
        return names, parents, branches, source, positions
    dropped = [n for n, k in zip(names, keep) if not k]
    notes.append(f"trunk: dropped leaf trunk joint(s) {dropped} (no branch hangs from them)")
    index = np.cumsum(keep) - 1
    new_parents = np.where(parents[keep] >= 0, index[np.maximum(parents[keep], 0)], -1)
    return ([n for n, k in zip(names, keep) if k], new_parents.astype(np.int64),
            [b for b, k in zip(branches, keep) if k], [x for x, k in zip(source, keep) if k],
            positions[:, keep])


def human_trunk(names, parents, branches, source, positions, notes=None):
    """Replace the trunk joints by pelvis, spine and thorax branch points.

    Parameters
    ----------
    names, branches : sequence of str, length J
    parents : (J,) int64
        ``parents[j] < j``; trunk joints (branch ``"trunk"``) first.
    source : sequence of int, length J
    positions : (F, J, 3) float64
    notes : list, optional
        Receives a line when the trunk is kept for want of legs or arms.

    Returns
    -------
    names, parents, branches, source, positions
        Same types; the trunk is ``pelvis`` (root), ``spine``, ``thorax``.

    Notes
    -----
    The hips and the shoulders are the first joints of the leg and arm
    chains; the pelvis is their legs' mean, the thorax the arms' mean, the
    spine halfway. Legs hang from the pelvis, arms and head from the thorax,
    other branches from the nearest of the three. This gives the branch
    points of Sec 2.3 condition (ii): a three-way one (pelvis) and a
    four-way one (thorax).

    Examples
    --------
    >>> p = np.array([[[0, 1, 0], [-1, 0, 0], [1, 0, 0], [-1, 2, 0], [1, 2, 0], [0, 3, 0.]]])
    >>> out = human_trunk(["root", "lh", "rh", "ls", "rs", "neck"], np.array([-1, 0, 0, 0, 0, 0]),
    ...                   ["trunk", "left_leg", "right_leg", "left_arm", "right_arm", "head"],
    ...                   [0] * 6, p)
    >>> out[0], out[1].tolist()
    (('pelvis', 'spine', 'thorax', 'lh', 'rh', 'ls', 'rs', 'neck'), [-1, 0, 1, 0, 0, 2, 2, 2])
    >>> out[4][0, :3].tolist()
    [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    """
    parents = np.asarray(parents, dtype=np.int64)
    trunk = {j for j, b in enumerate(branches) if b == "trunk"}
    first = {}
    for j, b in enumerate(branches):
        if b != "trunk" and (parents[j] < 0 or branches[parents[j]] != b):
            first.setdefault(b, j)
    if not all(b in first for b in PELVIS_BRANCHES + THORAX_BRANCHES):
        if notes is not None:
            notes.append(f"trunk 'human' needs both legs and both arms, found {sorted(first)}: "
                         "piecewise trunk kept")
        return tuple(names), parents, tuple(branches), np.asarray(source), positions
    pelvis = positions[:, [first[b] for b in PELVIS_BRANCHES]].mean(axis=1)
    thorax = positions[:, [first[b] for b in THORAX_BRANCHES]].mean(axis=1)
    core = [pelvis, 0.5 * (pelvis + thorax), thorax]
    keep = [j for j in range(len(names)) if j not in trunk]
    index = {j: 3 + i for i, j in enumerate(keep)}
    new_parents = [-1, 0, 1]
    for j in keep:
        b = branches[j]
        if j != first.get(b):
            new_parents.append(index[int(parents[j])])
        elif b in PELVIS_BRANCHES:
            new_parents.append(0)
        elif b in THORAX_BRANCHES or b == "head":
            new_parents.append(2)
        else:
            gap = [np.linalg.norm(c - positions[:, j], axis=1).mean() for c in core]
            new_parents.append(int(np.argmin(gap)))
    src = np.asarray(source)
    trunk_src = int(src[sorted(trunk)[0]]) if trunk else int(src[first[PELVIS_BRANCHES[0]]])
    return (("pelvis", "spine", "thorax") + tuple(names[j] for j in keep),
            np.array(new_parents, dtype=np.int64),
            ("trunk",) * 3 + tuple(branches[j] for j in keep),
            np.r_[[trunk_src] * 3, src[keep]].astype(np.int64),
            np.concatenate([np.stack(core, axis=1), positions[:, keep]], axis=1))
