"""The integrated structure written out: kinematic_structure.json, joints.parquet, skeleton.bvh.

:func:`bvh_pose` turns per-frame joint positions into a skeleton and local
rotations whose forward kinematics reproduces them; :func:`export_bvh` writes
it and checks the file by reading it back.
"""

import logging

import numpy as np

from ..atomic import atomic_path, write_json
from ..errors import ReebkinError
from .rigid import minimal_rotation

__all__ = ["bvh_pose", "fk_deviation", "export_bvh", "write_structure_json", "write_joints_table"]

log = logging.getLogger(__name__)

# Below this length (m) a link has no usable direction.
_TINY = 1e-9
# Offset of the cosmetic BVH end site after a leaf joint, as a share of its link.
END_SITE_SHARE = 0.1
# BVH round-trip tolerance the export promises (m).
BVH_TOLERANCE = 1e-3


def bvh_pose(names, parents, positions):
    """A skeleton and per-frame local rotations whose forward kinematics gives `positions`.

    Parameters
    ----------
    names : sequence of str, length J
    parents : (J,) int64
        ``parents[j] < j``, -1 for the root.
    positions : (F, J, 3) float64

    Returns
    -------
    skeleton : reebkin.mocap.skeleton.Skeleton
        The joints (in depth-first order), a zero-offset ``<child>_base`` joint
        before the second and later children of a joint, and an end site
        ``<leaf>_end`` after each leaf.
    root_positions : (F, 3) float64
    local_rotations : (F, K, 3, 3) float64
    index : (J,) int64
        Skeleton index of each input joint.

    Notes
    -----
    Offsets are the mean link lengths along the first frame's directions, so
    the first frame is the rest pose. Each joint turns by the minimal rotation
    taking its child's rest direction onto the child's current direction in
    the parent's frame, so the twist is inherited from the parent. A joint
    with several children can aim only one; each further child hangs from a
    zero-offset joint of its own. Forward kinematics is then exact when the
    link lengths are constant.

    Examples
    --------
    >>> p = np.array([[[0, 0, 0], [1, 0, 0.]], [[0, 0, 0], [0, 1, 0.]]])
    >>> sk, root, rot, idx = bvh_pose(["a", "b"], np.array([-1, 0]), p)
    >>> sk.names
    ('a', 'b', 'b_end')
    >>> from reebkin.mocap.skeleton import forward_kinematics
    >>> np.allclose(forward_kinematics(sk, root, rot)[0][:, idx], p)
    True
    """
    from ..mocap.skeleton import Skeleton

    positions = np.asarray(positions, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    n_frames, n = positions.shape[:2]
    children = [[c for c in range(n) if parents[c] == j] for j in range(n)]
    lengths = np.zeros(n)
    rest_dir = np.zeros((n, 3))
    for j in range(1, n):
        d = positions[:, j] - positions[:, parents[j]]
        lengths[j] = np.linalg.norm(d, axis=1).mean()
        rest_dir[j] = _direction(d)
    sk_names, sk_parents, sk_offsets, driver, index = [], [], [], [], np.zeros(n, dtype=np.int64)

    def emit(name, parent, offset, drive):
        sk_names.append(name)
        sk_parents.append(parent)
        sk_offsets.append(offset)
        driver.append(drive)
        return len(sk_names) - 1

    def visit(j, parent_slot):
        offset = positions[0, 0] if parent_slot < 0 else lengths[j] * rest_dir[j]
        kids = children[j]
        slot = emit(names[j], parent_slot, offset, (j, kids[0]) if kids else None)
        index[j] = slot
        if not kids:
            emit(f"{names[j]}_end", slot, END_SITE_SHARE * lengths[j] * rest_dir[j], None)
            return
        visit(kids[0], slot)
        for c in kids[1:]:
            base = emit(f"{names[c]}_base", slot, np.zeros(3), (j, c))
            visit(c, base)

    visit(0, -1)
    k = len(sk_names)
    local = np.tile(np.eye(3), (n_frames, k, 1, 1))
    world = np.tile(np.eye(3), (n_frames, k, 1, 1))
    for slot in range(k):
        parent = sk_parents[slot]
        g_parent = world[:, parent] if parent >= 0 else np.tile(np.eye(3), (n_frames, 1, 1))
        if driver[slot] is not None:
            j, c = driver[slot]
            d = positions[:, c] - positions[:, j]
            moving = np.linalg.norm(d, axis=1) > _TINY
            if lengths[c] > _TINY and np.any(moving):
                target = np.einsum("fba,fb->fa", g_parent, d)      # into the parent's frame
                rot = minimal_rotation(np.broadcast_to(rest_dir[c], target.shape), target)
                rot[~moving] = np.eye(3)
                local[:, slot] = rot
        world[:, slot] = g_parent @ local[:, slot]
    skeleton = Skeleton(tuple(sk_names), np.array(sk_parents, dtype=np.int64),
                        np.array(sk_offsets, dtype=np.float64))
    return skeleton, positions[:, 0].copy(), local, index


def _direction(d):
    """Rest direction of a link: the first frame where it has one."""
    norm = np.linalg.norm(d, axis=1)
    ok = np.flatnonzero(norm > _TINY)
    if len(ok) == 0:
        return np.array([0.0, 1.0, 0.0])
    return d[ok[0]] / norm[ok[0]]


def fk_deviation(structure):
    """Largest distance (m) between the structure's joints and the FK of its BVH pose."""
    sk, root, rot, index = bvh_pose(structure.names, structure.parents, structure.positions)
    return _fk_gap(sk, root, rot, index, structure.positions)


def _fk_gap(sk, root, rot, index, positions):
    from ..mocap.skeleton import forward_kinematics

    fk = forward_kinematics(sk, root, rot)[0][:, index]
    return float(np.max(np.linalg.norm(fk - positions, axis=2)))


def export_bvh(path, structure, *, fps, order, unit_scale):
    """Write `structure` as a BVH file and check it by reading it back.

    Parameters
    ----------
    path : str or Path
    structure : KinematicStructure
    fps : float
    order : str
        Euler order of the rotation channels.
    unit_scale : float
        Metres per file unit.

    Returns
    -------
    fk_deviation_m : float
        Largest distance between the joints and the forward kinematics of the pose.
    roundtrip_m : float
        Largest distance between the joints and those read back from the file.
    """
    from ..mocap.bvh import read_bvh, write_bvh

    sk, root, rot, index = bvh_pose(structure.names, structure.parents, structure.positions)
    fk_dev = _fk_gap(sk, root, rot, index, structure.positions)
    write_bvh(path, sk, root, rot, fps, order=order, unit_scale=unit_scale)
    back = read_bvh(path, unit_scale=unit_scale)
    names = list(back.skeleton.names)
    try:
        cols = [names.index(n) for n in structure.names]
    except ValueError:
        raise ReebkinError(f"{path}: joints missing when read back; check reebkin.mocap.bvh")
    trip = float(np.max(np.linalg.norm(back.positions[:, cols] - structure.positions, axis=2)))
    if trip > BVH_TOLERANCE:
        log.warning("%s: joints read back within %.2f mm only (FK %.3f mm)", path, 1000 * trip,
                    1000 * fk_dev)
    return fk_dev, trip


def write_structure_json(path, structure, *, extra=None):
    """Write kinematic_structure.json (atomically): joints, links (mm), choices, notes."""
    s = structure
    lengths = s.link_lengths()
    doc = {"joints": [{"name": s.names[j], "parent": s.names[p] if p >= 0 else None,
                       "branch": s.branches[j], "source_interval": int(s.source[j])}
                      for j, p in enumerate(s.parents)],
           "links": [{"parent": s.names[p], "child": s.names[j],
                      "length_mm": float(1000 * lengths[:, j].mean()),
                      "length_std_mm": float(1000 * lengths[:, j].std())}
                     for j, p in enumerate(s.parents) if p >= 0],
           "frames": [int(s.frames[0]), int(s.frames[-1])],
           "n_frames": int(len(s.frames)),
           "chosen_interval": {k: int(v) for k, v in s.chosen.items()},
           "notes": list(s.notes)}
    doc.update(extra or {})
    write_json(path, doc)


def write_joints_table(path, structure):
    """Write joints.parquet (atomically): frame, joint, x_mm, y_mm, z_mm, frame-major."""
    import pandas as pd

    s = structure
    n_frames, n = s.positions.shape[:2]
    mm = 1000.0 * s.positions.reshape(-1, 3)
    table = pd.DataFrame({"frame": np.repeat(s.frames, n).astype(np.int64),
                          "joint": np.tile(np.array(s.names, dtype=object), n_frames),
                          "x_mm": mm[:, 0], "y_mm": mm[:, 1], "z_mm": mm[:, 2]})
    with atomic_path(path) as tmp:
        table.to_parquet(tmp, index=False)
