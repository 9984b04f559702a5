"""Plausibility of acquired joints without ground truth: do they fit the person's own images?

A user's studio has no motion capture, so a result is judged against what the
pipeline itself saw and against what a body can do:

- :class:`SilhouetteDistance` / :func:`silhouette_distance`: how far each joint,
  reprojected into every camera, lies from that camera's silhouette, in metres
  at the joint's depth; :func:`silhouette_inside` says whether it lies within
  ``SILHOUETTE_TOLERANCE_M`` of a silhouette pixel in every camera;
- :class:`HullDistance` / :func:`bone_inside_hull`: the share of points sampled
  along each bone that lie within ``HULL_TOLERANCE_M`` of an occupied voxel of
  the frame's visual hull;
- :func:`acceleration_magnitude` / :func:`jitter_rms_acceleration`: the temporal
  jitter, rms acceleration from second differences over the frame times;
- :func:`left_right_pairs` / :func:`left_right_swaps`: left/right limbs whose
  labels are cheaper exchanged between consecutive frames.

The bone-length constancy is :func:`reebkin.evaluate.criteria.link_length_cv`.

Positions are metres for the silhouette and hull tests (the cameras' and the
hull's unit); the jitter is in the unit of the positions given per second
squared (the quality stage passes millimetres: mm/s^2).
"""

import numpy as np
from scipy.spatial import cKDTree

from ..camera import project_stacked, stack_cameras
from ..hull.silhouette import distance_to_silhouette

__all__ = ["SILHOUETTE_TOLERANCE_M", "HULL_TOLERANCE_M", "BONE_SAMPLES", "SilhouetteDistance",
           "silhouette_distance", "silhouette_inside", "HullDistance", "bone_samples", "bone_inside_hull",
           "acceleration_magnitude", "jitter_rms_acceleration", "left_right_pairs", "left_right_swaps"]

#: A joint is inside a silhouette when it projects within this distance (metres, at the joint's
#: depth) of a silhouette pixel: about one hull voxel, the resolution the joints were found at.
SILHOUETTE_TOLERANCE_M = 0.02
#: A bone sample is inside the hull when an occupied voxel centre lies within this distance
#: (metres). A point inside an occupied voxel of up to 23 mm is within it of the voxel's centre.
HULL_TOLERANCE_M = 0.02
#: Points sampled along each bone, both joints included (every tenth of its length).
BONE_SAMPLES = 11


def _points(points):
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    return points


def _lookup(table, rows, cols):
    """``table`` at the nearest cell of (rows, cols), plus the distance from a cell off the table.

    A point beyond the table's edge is at most this far from the nearest
    silhouette pixel: the edge cell's distance plus the way to that cell.
    """
    h, w = table.shape
    r, c = np.rint(rows), np.rint(cols)
    rc, cc = np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)
    off = np.hypot(r - rc, c - cc)
    return table[rc.astype(np.int64), cc.astype(np.int64)] + off


def _cells(camera, uv, z):
    """(k, 2) image (row, column) cells at which the points ahead of `camera` are looked up,
    from their pixels `uv` (n, 2) and depths `z` (n,) in it."""
    ahead = z > 0
    rows = np.clip(np.rint(uv[ahead, 1]), 0, camera.height - 1)
    cols = np.clip(np.rint(uv[ahead, 0]), 0, camera.width - 1)
    return np.stack([rows, cols], axis=1).astype(np.int64)


def _project_all(cameras, points):
    """Pixels (C, n, 2) and depths (C, n) of `points` in every camera, in one stacked projection.

    Each camera's rows are what :func:`reebkin.camera.project` gives alone (the same
    operations per camera); one call for all spares fifteen calls' overhead per frame
    and method, most of a projection of a frame's few joints.
    """
    return project_stacked(*stack_cameras(cameras), points)


class SilhouetteDistance:
    """Distance from points to the silhouettes of one frame, camera by camera.

    The distance transform of each mask's background is computed once here,
    then any number of points (joints, bones, several methods) are looked up.

    Parameters
    ----------
    cameras : sequence of reebkin.camera.Camera
    masks : sequence of (H, W) array or None
        One per camera, same order; non-zero pixels are the person (the hull
        stage's convention). None: the camera has no silhouette this frame
        and constrains nothing.
    points : (n, 3) float64, optional
        Every point that will be looked up (e.g. the joints of all methods):
        each table then covers only the window that holds the silhouette and
        these points, a fraction of the image, with the same distances at
        them. Another point beyond the window reads its edge plus the way
        there, an upper bound (as off the image). None: whole images.

    Notes
    -----
    A pixel distance ``d`` at camera depth ``z`` is ``d z / f`` metres across
    the viewing ray (``f`` the mean focal length in pixels), so the tolerance
    of a joint shrinks in pixels as it moves away from the camera. The point is
    looked up at its nearest pixel, as the hull carves voxel centres.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cam = Camera("c", 9, 9, np.array([[10., 0, 4], [0, 10., 4], [0, 0, 1]]), np.zeros(5),
    ...              np.eye(3), np.zeros(3))
    >>> mask = np.zeros((9, 9), np.uint8); mask[4, 4] = 255
    >>> d = SilhouetteDistance([cam], [mask]).distance_m(np.array([[0.0, 0, 1], [0.3, 0, 1]]))
    >>> np.round(d, 6).tolist()
    [[0.0], [0.3]]
    """

    def __init__(self, cameras, masks, *, points=None):
        cameras, masks = list(cameras), list(masks)
        if len(cameras) != len(masks):
            raise ValueError(f"{len(cameras)} cameras but {len(masks)} masks")
        if points is not None:
            points = _points(points)
            points = points[np.isfinite(points).all(axis=1)]
        self.cameras = tuple(cameras)
        self._tables, self._corners = [], []
        seen = _project_all(cameras, points) if points is not None and cameras else None
        for k, (cam, mask) in enumerate(zip(cameras, masks)):
            corner = np.zeros(2, dtype=np.int64)
            if mask is None:
                table = None
            else:
                cover = None if seen is None else _cells(cam, seen[0][k], seen[1][k])
                table, corner = distance_to_silhouette(cam, mask, cover=cover)
                if table is None:
                    # No silhouette pixel anywhere: every point is infinitely far from one.
                    table = np.full((cam.height, cam.width), np.inf, np.float32)
            self._tables.append(table)
            self._corners.append(corner)

    def distance_m(self, points):
        """Distance of each point from each camera's silhouette, metres at the point's depth.

        Parameters
        ----------
        points : (n, 3) float64
            World points, metres.

        Returns
        -------
        (n, C) float64
            0 inside the silhouette; ``inf`` for a point at or behind a camera
            or a camera with an empty mask; NaN for a camera without mask and
            for a non-finite point.
        """
        points = _points(points)
        out = np.full((len(points), len(self.cameras)), np.nan)
        finite = np.isfinite(points).all(axis=1)
        if not finite.any() or not self.cameras:
            return out
        pixels, depths = _project_all(self.cameras, points[finite])
        for k, (cam, table, (row, col)) in enumerate(zip(self.cameras, self._tables, self._corners)):
            if table is None:
                continue
            uv, z = pixels[k], depths[k]
            ahead = z > 0
            d = np.full(len(z), np.inf)
            focal = 0.5 * (cam.K[0, 0] + cam.K[1, 1])
            d[ahead] = _lookup(table, uv[ahead, 1] - row, uv[ahead, 0] - col) * z[ahead] / focal
            out[finite, k] = d
        return out

    def inside(self, points, *, tolerance_m=SILHOUETTE_TOLERANCE_M):
        """Whether each point is within `tolerance_m` of the silhouette in every camera.

        Returns
        -------
        (n,) bool
            False for a non-finite point; cameras without a mask are ignored.
        """
        d = self.distance_m(points)
        finite = np.isfinite(_points(points)).all(axis=1)
        return finite & np.all(np.isnan(d) | (d <= tolerance_m), axis=1)


def silhouette_distance(joints, cameras, masks):
    """Largest distance over the cameras of each joint from the silhouettes, per frame.

    Parameters
    ----------
    joints : (F, J, 3) float64
        World positions, metres (NaN: joint absent).
    cameras : sequence of Camera
    masks : iterable of length F
        Per frame, a sequence of one mask (or None) per camera; read lazily,
        one frame at a time.

    Returns
    -------
    (F, J) float64
        Metres at the joint's depth in its worst camera; NaN for an absent
        joint or a frame without any mask.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cam = Camera("c", 9, 9, np.array([[10., 0, 4], [0, 10., 4], [0, 0, 1]]), np.zeros(5),
    ...              np.eye(3), np.zeros(3))
    >>> mask = np.zeros((9, 9), np.uint8); mask[4, 4] = 255
    >>> j = np.array([[[0.0, 0, 1], [0.1, 0.1, 1]]])
    >>> np.round(silhouette_distance(j, [cam], [[mask]]), 4).tolist()
    [[0.0, 0.1414]]
    """
    joints = np.asarray(joints, dtype=np.float64)
    if joints.ndim != 3 or joints.shape[2] != 3:
        raise ValueError(f"joints must have shape (F, J, 3), got {joints.shape}")
    out = np.full(joints.shape[:2], np.nan)
    cameras = list(cameras)
    n = 0
    for k, frame_masks in enumerate(masks):
        if k >= len(joints):
            raise ValueError(f"masks give more than the {len(joints)} frames of joints")
        d = SilhouetteDistance(cameras, frame_masks).distance_m(joints[k])
        known = ~np.isnan(d)
        worst = np.where(known, d, -np.inf).max(axis=1, initial=-np.inf)
        out[k] = np.where(known.any(axis=1), worst, np.nan)
        n += 1
    if n != len(joints):
        raise ValueError(f"masks give {n} frames but joints {len(joints)}")
    return out


def silhouette_inside(joints, cameras, masks, *, tolerance_m=SILHOUETTE_TOLERANCE_M):
    """Whether each joint projects within `tolerance_m` of every camera's silhouette.

    Parameters
    ----------
    joints : (F, J, 3) float64
        World positions, metres.
    cameras : sequence of Camera
    masks : iterable of length F of per-camera masks (see :func:`silhouette_distance`)
    tolerance_m : float

    Returns
    -------
    (F, J) bool
        False for an absent joint.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cam = Camera("c", 9, 9, np.array([[10., 0, 4], [0, 10., 4], [0, 0, 1]]), np.zeros(5),
    ...              np.eye(3), np.zeros(3))
    >>> mask = np.zeros((9, 9), np.uint8); mask[4, 4] = 255
    >>> silhouette_inside(np.array([[[0.0, 0, 1], [0.3, 0, 1]]]), [cam], [[mask]]).tolist()
    [[True, False]]
    """
    d = silhouette_distance(joints, cameras, masks)
    return np.isfinite(d) & (d <= tolerance_m)


class HullDistance:
    """Distance from points to the nearest occupied voxel centre of one hull.

    Parameters
    ----------
    occupancy : (nx, ny, nz) bool
    origin : (3,) float64
        Centre of voxel ``[0, 0, 0]``, metres.
    voxel_size : float
        Metres.

    Examples
    --------
    >>> occ = np.zeros((3, 3, 3), bool); occ[1, 1, 1] = True
    >>> HullDistance(occ, np.zeros(3), 0.1).distance_m(np.array([[0.1, 0.1, 0.1], [0.1, 0.4, 0.1]]))
    array([0. , 0.3])
    """

    def __init__(self, occupancy, origin, voxel_size):
        occupancy = np.asarray(occupancy, dtype=bool)
        if occupancy.ndim != 3:
            raise ValueError(f"occupancy must be 3-D, got shape {occupancy.shape}")
        centres = np.asarray(origin, np.float64).reshape(1, 3) + np.argwhere(occupancy) * float(voxel_size)
        self._tree = cKDTree(centres) if len(centres) else None

    def distance_m(self, points):
        """(n,) float64 distances; ``inf`` for an empty hull, NaN for a non-finite point."""
        points = _points(points)
        out = np.full(len(points), np.nan)
        finite = np.isfinite(points).all(axis=1)
        if self._tree is None:
            out[finite] = np.inf
        elif finite.any():
            out[finite] = self._tree.query(points[finite])[0]
        return out


def bone_samples(positions, parents, *, samples=BONE_SAMPLES):
    """Points evenly spaced along each bone, from the parent joint to the child.

    Parameters
    ----------
    positions : (J, 3) float64
    parents : (J,) int64
        -1 for a root.
    samples : int
        Points per bone, at least 2 (both ends included).

    Returns
    -------
    (B, samples, 3) float64
        One row per joint with a parent, in joint order.

    Examples
    --------
    >>> bone_samples(np.array([[0.0, 0, 0], [1, 0, 0]]), np.array([-1, 0]), samples=3)[0, :, 0].tolist()
    [0.0, 0.5, 1.0]
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must have shape (J, 3), got {positions.shape}")
    parents = np.asarray(parents, dtype=np.int64)
    if parents.shape != (len(positions),) or np.any((parents < -1) | (parents >= len(positions))):
        raise ValueError(f"parents must have shape ({len(positions)},) with -1 or joint indices")
    if samples < 2:
        raise ValueError(f"samples must be at least 2, got {samples}")
    child = np.flatnonzero(parents >= 0)
    t = np.linspace(0.0, 1.0, samples)[None, :, None]
    start, end = positions[parents[child]][:, None, :], positions[child][:, None, :]
    return start + t * (end - start)


def bone_inside_hull(positions, parents, hull, *, tolerance_m=HULL_TOLERANCE_M, samples=BONE_SAMPLES):
    """Share of each bone's samples within `tolerance_m` of the hull.

    Parameters
    ----------
    positions : (J, 3) float64
        One frame's joints, metres.
    parents : (J,) int64
    hull : HullDistance
        The same frame's hull.
    tolerance_m : float
    samples : int

    Returns
    -------
    (B,) float64
        In [0, 1] per bone (joint with a parent, joint order); NaN for a bone
        with an absent end.

    Examples
    --------
    >>> occ = np.zeros((10, 1, 1), bool); occ[:5] = True
    >>> hull = HullDistance(occ, np.zeros(3), 0.1)
    >>> bone_inside_hull(np.array([[0.0, 0, 0], [0.9, 0, 0]]), np.array([-1, 0]), hull, samples=10).tolist()
    [0.5]
    """
    pts = bone_samples(positions, parents, samples=samples)
    if len(pts) == 0:
        return np.zeros(0)
    d = hull.distance_m(pts.reshape(-1, 3)).reshape(pts.shape[:2])
    share = (d <= tolerance_m).mean(axis=1)
    return np.where(np.isnan(d).any(axis=1), np.nan, share)


def _frame_times(frames, fps, n):
    frames = np.asarray(frames, dtype=np.int64)
    if frames.shape != (n,):
        raise ValueError(f"frames must have shape ({n},), got {frames.shape}")
    if np.any(np.diff(frames) <= 0):
        raise ValueError("frames must increase strictly")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    return frames / float(fps)


def acceleration_magnitude(positions, frames, *, fps):
    """Acceleration of each joint at each frame from second differences over time.

    Parameters
    ----------
    positions : (F, J, 3) float64
        Any length unit (NaN: joint absent).
    frames : (F,) int64
        Strictly increasing frame numbers (gaps allowed: the times are
        ``frames / fps``).
    fps : float

    Returns
    -------
    (F, J) float64
        Length unit per second squared; NaN at the first and last frame and
        where a joint is absent in the frame or a neighbour.

    Notes
    -----
    With ``h1 = t_k - t_{k-1}`` and ``h2 = t_{k+1} - t_k``,
    ``a_k = 2 ((p_{k+1} - p_k) / h2 - (p_k - p_{k-1}) / h1) / (h1 + h2)``, exact
    for a parabola.

    Examples
    --------
    >>> p = np.zeros((4, 1, 3)); p[:, 0, 0] = 0.5 * 3.0 * (np.arange(4) / 10.0) ** 2
    >>> np.round(acceleration_magnitude(p, np.arange(4), fps=10.0), 9).ravel().tolist()
    [nan, 3.0, 3.0, nan]
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[2] != 3:
        raise ValueError(f"positions must have shape (F, J, 3), got {positions.shape}")
    t = _frame_times(frames, fps, len(positions))
    out = np.full(positions.shape[:2], np.nan)
    if len(positions) < 3:
        return out
    h1 = (t[1:-1] - t[:-2])[:, None, None]
    h2 = (t[2:] - t[1:-1])[:, None, None]
    acc = 2.0 * ((positions[2:] - positions[1:-1]) / h2 - (positions[1:-1] - positions[:-2]) / h1) / (h1 + h2)
    out[1:-1] = np.linalg.norm(acc, axis=2)
    return out


def jitter_rms_acceleration(positions, frames, *, fps):
    """Root mean square of the joints' accelerations over the sequence.

    Returns
    -------
    float
        Length unit per second squared (mm/s^2 for millimetres); NaN when no
        joint has a finite acceleration (fewer than three frames).

    Examples
    --------
    One joint falling under gravity (9810 mm/s^2), one at rest:

    >>> p = np.zeros((5, 2, 3)); p[:, 0, 1] = -0.5 * 9810.0 * (np.arange(5) / 25.0) ** 2
    >>> round(jitter_rms_acceleration(p, np.arange(5), fps=25.0) * 2 ** 0.5, 6)
    9810.0
    """
    a = acceleration_magnitude(positions, frames, fps=fps)
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if a.size else float("nan")


def left_right_pairs(branches):
    """Left/right joint pairs from branch labels, in the order of each branch.

    A joint on branch ``left_<limb>`` pairs with the joint of the same rank on
    ``right_<limb>`` (ranks by joint order, which runs from the trunk out).

    Parameters
    ----------
    branches : sequence of str or None
        Branch label of each joint.

    Returns
    -------
    pairs : (P, 2) int64
        Joint indices (left, right).
    limbs : tuple of str
        The limb of each pair (``arm``, ``leg``, ...).

    Examples
    --------
    >>> pairs, limbs = left_right_pairs(["trunk", "left_arm", "left_arm", "right_arm", "right_arm", "left_leg"])
    >>> pairs.tolist(), limbs
    ([[1, 3], [2, 4]], ('arm', 'arm'))
    """
    ranks = {}
    for j, b in enumerate(branches):
        if isinstance(b, str):
            ranks.setdefault(b, []).append(j)
    pairs, limbs = [], []
    for label in sorted(ranks):
        if not label.startswith("left_"):
            continue
        limb = label[len("left_"):]
        for left, right in zip(ranks[label], ranks.get(f"right_{limb}", [])):
            pairs.append((left, right))
            limbs.append(limb)
    return np.asarray(pairs, dtype=np.int64).reshape(-1, 2), tuple(limbs)


def left_right_swaps(positions, pairs, limbs):
    """Left/right limbs whose labels fit the previous frame better exchanged.

    Parameters
    ----------
    positions : (F, J, 3) float64
    pairs : (P, 2) int64
        (left, right) joint indices (:func:`left_right_pairs`).
    limbs : sequence of str, length P
        The limb of each pair; a limb's pairs are judged together.

    Returns
    -------
    (F,) int64
        Per frame, the number of limbs swapped between the previous frame and
        this one (0 at the first frame).

    Notes
    -----
    A limb is swapped at frame t when, summed over its pairs present in both
    frames, ``|L_t - R_{t-1}| + |R_t - L_{t-1}| < |L_t - L_{t-1}| + |R_t - R_{t-1}|``.
    A swap is a transition, so a limb mislabelled in one frame only counts
    twice (into that frame and out of it), and one relabelled for good once.

    Examples
    --------
    >>> p = np.zeros((3, 2, 3)); p[:, 0, 0], p[:, 1, 0] = 1.0, -1.0
    >>> p[1] = p[1, ::-1]
    >>> left_right_swaps(p, np.array([[0, 1]]), ["arm"]).tolist()
    [0, 1, 1]
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[2] != 3:
        raise ValueError(f"positions must have shape (F, J, 3), got {positions.shape}")
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    limbs = list(limbs)
    if len(limbs) != len(pairs):
        raise ValueError(f"{len(pairs)} pairs but {len(limbs)} limbs")
    out = np.zeros(len(positions), dtype=np.int64)
    if len(positions) < 2 or len(pairs) == 0:
        return out
    left, right = positions[:, pairs[:, 0]], positions[:, pairs[:, 1]]
    prev_l, prev_r, cur_l, cur_r = left[:-1], right[:-1], left[1:], right[1:]
    straight = np.linalg.norm(cur_l - prev_l, axis=2) + np.linalg.norm(cur_r - prev_r, axis=2)
    crossed = np.linalg.norm(cur_l - prev_r, axis=2) + np.linalg.norm(cur_r - prev_l, axis=2)
    known = np.isfinite(straight) & np.isfinite(crossed)
    straight, crossed = np.where(known, straight, 0.0), np.where(known, crossed, 0.0)
    for limb in dict.fromkeys(limbs):
        cols = np.array([k for k, name in enumerate(limbs) if name == limb])
        seen = known[:, cols].any(axis=1)
        out[1:] += seen & (crossed[:, cols].sum(axis=1) < straight[:, cols].sum(axis=1))
    return out
