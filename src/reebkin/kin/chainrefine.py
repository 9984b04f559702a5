"""The chains' joints of every frame fitted together onto its branch polylines.

After the constant-length structure is placed limb by limb, each frame's
joints are moved together (:func:`reebkin.kin.refine.refine_frame`), the
pelvis and thorax keeping their shapes.
"""

import numpy as np

from .articulation import impose_lengths
from .bodyparts import FIVE, rigid_groups
from .parallel import map_frames
from .polyline import RESAMPLE_M, resample
from .refine import refine_frame
from .tracks import median_lengths, median_pair_distances, smooth_tracks

__all__ = ['refine_chains']


def refine_chains(positions, parents, names, branches, polylines, have, smooth_window, spine_names,
                  *, weights=None, workers=1):
    """Every frame's joints fitted to its polylines (:mod:`reebkin.kin.refine`), smoothed.

    The pelvis (with the first spine joint and the hips) and the thorax (the
    last spine joint, neck and shoulders) keep their shapes; the spine bends
    at the joints between them. A frame without either arm (interpolated
    there, or missing) is fitted to its head, legs and the arm it shows.
    Returns the joints. The frames are fitted in `workers` processes
    (:func:`reebkin.kin.parallel.map_frames`).
    """
    index = {n: j for j, n in enumerate(names)}
    lengths = median_lengths(positions, parents)
    rigid = median_pair_distances(positions, [[index[n] for n in group if n in index]
                                              for group in rigid_groups(spine_names)])
    # A limb's root hangs from the trunk by a link inside the body: no branch point lies on it.
    roots = {j for j, n in enumerate(names) if n.endswith(("_shoulder", "_hip"))}
    bones = {"trunk": [index[n] for n in (*spine_names, "neck")]}
    for b in FIVE:
        bones[b] = [j for j, br in enumerate(branches) if br == b and j not in roots]
    task = (positions, parents, lengths, polylines, have, bones, rigid, weights)
    done = map_frames(_refine_one, task, range(len(positions)), workers=workers)
    out = np.stack(done)
    if smooth_window:
        out = smooth_tracks(out, window=smooth_window)
    return impose_lengths(out, parents, lengths)


def _refine_one(task, f):
    """Frame `f` of :func:`refine_chains`: its joints fitted to its branch points and ends."""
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
    return refine_frame(positions[f], parents, lengths, branch_points=points, bones=bones,
                        end_points=ends, rigid_pairs=rigid, weights=weights)

