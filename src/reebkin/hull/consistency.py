"""Silhouette consistency per frame: which camera disagrees with the others.

A real capture has the odd bad mask: one camera in one frame misses most of
the subject, and carving with it empties or far shrinks the hull that the
other cameras agree on. With ``k`` tolerated rejections, the hull of all
cameras but camera ``i`` is the hull of all of them plus the voxels rejected
by exactly ``k + 1`` cameras, ``i`` among them: those are what camera ``i``
alone removes (:meth:`reebkin.hull.HullCarver.carve` counts them in its
carving pass). Their *share* of the others' hull measures how far camera
``i`` disagrees. A correct silhouette only trims the phantom volume the
others leave, about as much as any other camera in the frame; a wrong one
cuts into the body the others see. So a camera is inconsistent when its
share exceeds the median share of the frame's cameras by more than
``INCONSISTENT_SHARE`` (:func:`most_inconsistent`).

Two masks that each alone empty the hull hide each other from this
leave-one-out test (the hull of all but either one is empty too); the empty
hull is then reported with no camera to blame.

The drop itself, one camera at a time and re-testing the rest, is in
:meth:`reebkin.hull.HullCarver.carve` (``hull.inconsistent_camera: drop``).

References
----------
.. [1] J. L. Landabaso, M. Pardas, J. R. Casas, "Shape from inconsistent
   silhouette", Computer Vision and Image Understanding 112(2), 2008.
"""

import numpy as np

__all__ = ["INCONSISTENT_SHARE", "removed_shares", "most_inconsistent", "blame_empty_hull"]

# A camera is inconsistent in a frame when the share of the other cameras' hull that it
# alone removes exceeds the frame's median share by more than this. Measured on the
# development set at 17-25 mm voxels (exact or real masks): a correct camera exceeds the
# median by at most 0.18 on child_rope frames 0-159 (10 cameras), 0.07 on the synthetic
# walk with 8 or 15 cameras and 0.35 with 4 (each of 4 cameras trims a third of what 3
# leave); a limb-sized notch (8-15 px) adds about 0.03. Wrong masks exceed it by 0.37-0.54
# (the mask shifted 20 px, 8 and 15 cameras), up to 0.99 (another frame's), and the bad
# mask of child_rope frame 47 by 1.0 (it empties the hull). 0.4 sits above every correct
# camera measured, so 4-camera studios drop only masks that are far off.
INCONSISTENT_SHARE = 0.4
# Cameras named in the message of an empty hull.
BLAMED_CAMERAS = 3


def removed_shares(kept, removed):
    """Share of the other cameras' hull that each camera alone removes.

    Parameters
    ----------
    kept : int
        Voxels of the hull of all cameras.
    removed : (n,) int64
        Voxels each camera alone removes from the hull of the others: the
        others' hull has ``kept + removed[i]`` voxels.

    Returns
    -------
    shares : (n,) float64
        ``removed / (kept + removed)``, 0 where the others' hull is empty too.

    Examples
    --------
    >>> removed_shares(90, np.array([10, 0, 910])).tolist()
    [0.1, 0.0, 0.91]
    >>> removed_shares(0, np.array([0, 5])).tolist()
    [0.0, 1.0]
    """
    removed = np.asarray(removed, np.int64).reshape(-1)
    total = int(kept) + removed
    return np.divide(removed, total, out=np.zeros(len(removed)), where=total > 0)


def most_inconsistent(kept, removed, *, threshold=INCONSISTENT_SHARE):
    """The camera to drop first: the largest share, when it exceeds the median share by `threshold`.

    Parameters
    ----------
    kept : int
    removed : (n,) int64
        As in :func:`removed_shares`.
    threshold : float
        Excess over the median camera's share above which a camera is inconsistent.

    Returns
    -------
    index : int
        Of the camera with the largest share (the first on ties) when its
        excess exceeds `threshold`, else -1.
    share : float
        Its share (rounded to 4 digits; 0 for no camera).

    Notes
    -----
    Every correct camera trims the phantom volume the others leave, and each
    about as much as the next: few cameras leave much (a quarter to a half of
    the others' hull with 4 cameras), many leave little. The median share is
    that level in the frame; a wrong mask cuts into the body the others see,
    far beyond it. A uniform degradation of every mask (noise, erosion) lifts
    all shares together and drops nothing.

    Examples
    --------
    >>> most_inconsistent(100, np.array([4, 300, 2]))
    (1, 0.75)
    >>> most_inconsistent(100, np.array([4, 9, 2]))
    (-1, 0.0826)
    >>> most_inconsistent(100, np.array([60, 80, 100]))      # all loose alike: nothing dropped
    (-1, 0.5)
    """
    shares = removed_shares(kept, removed)
    if len(shares) == 0:
        return -1, 0.0
    worst = int(np.argmax(shares))
    share = round(float(shares[worst]), 4)
    return (worst if shares[worst] - np.median(shares) > threshold else -1), share


def blame_empty_hull(camera_ids, removed):
    """The second half of an empty-hull message: which cameras alone empty it, and the fix.

    Parameters
    ----------
    camera_ids : sequence of str
    removed : (n,) int64
        Voxels each camera alone removes (the hull of all is empty, so these
        are the sizes of the others' hulls).

    Returns
    -------
    str

    Examples
    --------
    >>> blame_empty_hull(["a", "b", "c"], np.array([0, 120, 0]))[:49]
    "camera 'b' alone empties the hull of the others; "
    """
    removed = np.asarray(removed, np.int64).reshape(-1)
    order = [j for j in np.argsort(-removed, kind="stable") if removed[j] > 0][:BLAMED_CAMERAS]
    if not order:
        return ("no single camera is to blame (the hull of all but any one of them is empty too); check "
                "the silhouettes and the calibration, or raise hull.max_rejections")
    names = ", ".join(f"'{camera_ids[j]}'" for j in order)
    what = "camera" if len(order) == 1 else "each of cameras"
    return (f"{what} {names} alone empties the hull of the others; fix that silhouette, set "
            "hull.inconsistent_camera: drop, or raise hull.max_rejections")
