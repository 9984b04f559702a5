"""The chains' joints of every frame fitted together onto its branch polylines.

After the constant-length structure is placed limb by limb, each frame's
joints are moved together (:func:`reebkin.kin.refine.refine_frame`), the
pelvis and thorax keeping their shapes; an arm the frame's graph lost that
hangs in the nearest frames showing it is traced down the side of the
surface (:mod:`reebkin.kin.sidearm`) and the frame fitted again.
"""

import numpy as np

from .articulation import impose_lengths
from .bodyparts import FIVE, rigid_groups
from .parallel import map_frames
from .polyline import RESAMPLE_M, compass_walk, resample
from .refine import refine_frame
from .sidearm import is_hanging, side_arm
from .tracks import median_lengths, smooth_tracks
from .trunkframe import trunk_frames

__all__ = ['refine_chains', 'trace_side_arms']


def refine_chains(positions, parents, names, branches, polylines, have, smooth_window, spine_names,
            *, surfaces=None, weights=None, workers=1):
    """Every frame's joints fitted to its polylines (:mod:`reebkin.kin.refine`), smoothed.

    The pelvis (with the first spine joint and the hips) and the thorax (the
    last spine joint, neck and shoulders) keep their shapes; the spine bends
    at the joints between them. A frame without either arm (interpolated
    there, or missing) is fitted to its head, legs and the arm it shows. With
    `surfaces`, a frame whose missing arm hangs in the nearest frames that
    show it is fitted again with that arm's centre line on the surface's
    side (:func:`trace_side_arms`). Returns the joints and, per arm, the number
    of frames so traced (empty without `surfaces`). The frames are fitted in
    `workers` processes (:func:`reebkin.kin.parallel.map_frames`).
    """
    index = {n: j for j, n in enumerate(names)}
    lengths = median_lengths(positions, parents)
    rigid = []
    for group in rigid_groups(spine_names):
        members = [index[n] for n in group if n in index]
        for i, a in enumerate(members):
            for b in members[i + 1:]:
                d = np.linalg.norm(positions[:, a] - positions[:, b], axis=1)
                rigid.append((a, b, float(np.median(d))))
    # A limb's root hangs from the trunk by a link inside the body: no branch point lies on it.
    roots = {j for j, n in enumerate(names) if n.endswith(("_shoulder", "_hip"))}
    bones = {"trunk": [index[n] for n in (*spine_names, "neck")]}
    for b in FIVE:
        bones[b] = [j for j, br in enumerate(branches) if br == b and j not in roots]
    task = (positions, parents, lengths, polylines, have, bones, rigid, weights)
    done = map_frames(_refine_one, task, range(len(positions)), workers=workers)
    out = np.stack([joints for joints, _ in done])
    fitted = [targets for _, targets in done]
    traced = {}
    if surfaces is not None:
        traced = trace_side_arms(out, fitted, surfaces, names, branches, parents, lengths, have, bones,
                            rigid, weights)
    if smooth_window:
        out = smooth_tracks(out, window=smooth_window)
    return impose_lengths(out, parents, lengths), traced


def _refine_one(task, f):
    """Frame `f` of :func:`refine_chains`: its joints and the (points, ends) they were fitted to."""
    positions, parents, lengths, polylines, have, bones, rigid, weights = task
    points, ends = {}, {}
    # An arm lying on the torso merges with its level sets and pulls their centroids aside:
    # a frame that lacks an arm has a trunk path drawn towards it, not along the spine.
    lost_arm = not have["left_arm"][f] or not have["right_arm"][f]
    for b in ("trunk",) + FIVE:
        if not have[b][f] or b not in polylines[f] or (b == "trunk" and lost_arm):
            continue
        poly = polylines[f][b]
        # A limb's polyline starts at its trunk anchor node, inside the torso.
        body = poly if b in ("trunk", "head") else poly[1:]
        if len(body) >= 2:
            points[b] = resample(body, RESAMPLE_M)
        if b != "trunk":
            ends[max(bones[b])] = poly[-1]
    joints = refine_frame(positions[f], parents, lengths, branch_points=points, bones=bones,
                          end_points=ends, rigid_pairs=rigid, weights=weights)
    return joints, (points, ends)


def trace_side_arms(out, fitted, surfaces, names, branches, parents, lengths, have, bones, rigid,
               weights):
    """Frames with a hanging arm the graph lost, fitted again with it on the surface (in place).

    `fitted` holds each frame's branch points and end points of the first
    fit. The trunk frame (up from the pelvis to the neck, left from the right
    to the left shoulder, square to it; :func:`trunk_frames`) and the
    shoulders come from that fit; the arm's joints start stepped along the traced centre line.
    Returns per arm the number of frames traced.
    """
    index = {n: j for j, n in enumerate(names)}
    ls, rs, neck, pelvis = (index[n] for n in ("left_shoulder", "right_shoulder", "neck",
                                               "pelvis"))
    arms = {b: [j for j, br in enumerate(branches) if br == b] for b in ("left_arm", "right_arm")}
    shown = {b: np.flatnonzero(have[b]) for b in arms}
    first = out.copy()          # the refits below must not change which arms hang
    traced = {b: 0 for b in arms}
    rotations = trunk_frames(first[:, pelvis], first[:, neck], None,
                             lateral=first[:, ls] - first[:, rs])
    for f in range(len(out)):
        points, ends = dict(fitted[f][0]), fitted[f][1]
        start = out[f].copy()
        found = False
        for b, arm in arms.items():
            if have[b][f]:
                continue
            before, after = shown[b][shown[b] < f], shown[b][shown[b] > f]
            near = [g[k] for g, k in ((before, -1), (after, 0)) if len(g)]
            if not near or not all(is_hanging(first[g, arm[0]], first[g, arm[-1]], rotations[g])
                                   for g in near):
                continue
            reach = float(np.sum(lengths[arm[1:]]))
            line = side_arm(surfaces[f], rotations[f], start[arm[0]],
                            side=b.split("_")[0], reach=reach)
            if len(line) == 0:
                continue
            points[b] = resample(line[1:], RESAMPLE_M)
            start[arm] = compass_walk(line, start[arm[0]], lengths[arm[1:]])
            traced[b] += 1
            found = True
        if found:
            out[f] = refine_frame(start, parents, lengths, branch_points=points, bones=bones,
                                  end_points=ends, rigid_pairs=rigid, weights=weights)
    return {b: n for b, n in traced.items() if not np.all(have[b])}
