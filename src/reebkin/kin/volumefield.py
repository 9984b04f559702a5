"""Signed distance of world points from one frame's visual hull, with its gradient.

The hull's counterpart of :mod:`reebkin.kin.silhouettefield`: the volume fit
(:func:`reebkin.kin.shapefit.fit_frame`) asks it how far each bone sample lies
inside or outside the body and which way is in.
"""

import numpy as np
from scipy.ndimage import distance_transform_edt, map_coordinates

from ..errors import ReebkinError

__all__ = ["FIELD_MARGIN_VOXELS", "VolumeField", "inside_distance"]

#: Empty voxels kept around the hull's occupied box, so the field's outside part and its
#: gradient are defined wherever a bone may stray during a fit.
FIELD_MARGIN_VOXELS = 4


def inside_distance(occupancy):
    """Each occupied voxel's distance (voxels) to the nearest empty one; 0 on the empty ones.

    :func:`scipy.ndimage.distance_transform_edt` of `occupancy`, the same values,
    computed on the occupied box grown by one voxel (clipped to the array) only:
    the nearest empty voxel of an occupied one lies in that box, since moving
    any other onto the box keeps it outside the occupied box (so empty) and
    brings it no farther. A hull's field box has empty margins several voxels
    wide, which the transform then skips (a third of its voxels on the walk).

    Parameters
    ----------
    occupancy : (nx, ny, nz) bool

    Returns
    -------
    (nx, ny, nz) float64

    Examples
    --------
    >>> occ = np.zeros((9, 9, 9), bool); occ[2:7, 2:7, 2:7] = True
    >>> bool(np.array_equal(inside_distance(occ), distance_transform_edt(occ)))
    True
    """
    occ = np.asarray(occupancy, dtype=bool)
    out = np.zeros(occ.shape)
    idx = np.argwhere(occ)
    if not len(idx):
        return out
    box = tuple(slice(max(a - 1, 0), b + 2) for a, b in zip(idx.min(axis=0), idx.max(axis=0)))
    out[box] = distance_transform_edt(occ[box])
    return out


class VolumeField:
    """Signed distance (m, positive outside) of one frame's hull and its gradient.

    Parameters
    ----------
    occupancy : (nx, ny, nz) bool
        Hull occupancy, indexed [x, y, z].
    origin : (3,) float64
        Centre of voxel (0, 0, 0), metres.
    voxel_size : float
        Metres.

    Notes
    -----
    The occupancy is cropped to its occupied box plus
    :data:`FIELD_MARGIN_VOXELS`; the Euclidean distance transforms of the
    occupied and of the empty voxels (:func:`scipy.ndimage.distance_transform_edt`)
    give the signed distance, with the surface half a voxel from the
    centres. It and its central-difference gradient are interpolated
    trilinearly; beyond the cropped box the distance to the box is added.

    Examples
    --------
    >>> occ = np.zeros((9, 9, 9), bool); occ[2:7, 2:7, 2:7] = True
    >>> field = VolumeField(occ, np.zeros(3), 1.0)
    >>> d, g = field(np.array([[4.0, 4, 4], [4.0, 4, 9.5]]))
    >>> d.round(2).tolist(), g[1].round(2).tolist()
    ([-2.5, 3.0], [0.0, 0.0, 1.0])
    """

    def __init__(self, occupancy, origin, voxel_size):
        occ = np.asarray(occupancy, dtype=bool)
        if occ.ndim != 3 or not occ.any():
            raise ReebkinError(f"hull of shape {occ.shape} has no occupied voxel; check the "
                               "hull stage's output for this frame")
        vs = float(voxel_size)
        idx = np.argwhere(occ)
        lo = idx.min(axis=0) - FIELD_MARGIN_VOXELS
        hi = idx.max(axis=0) + FIELD_MARGIN_VOXELS + 1
        crop = np.zeros(hi - lo, dtype=bool)
        src_lo, src_hi = np.maximum(lo, 0), np.minimum(hi, occ.shape)
        crop[tuple(slice(a - b, c - b) for a, b, c in zip(src_lo, lo, src_hi))] = \
            occ[tuple(slice(a, c) for a, c in zip(src_lo, src_hi))]
        inside = inside_distance(crop)
        outside = distance_transform_edt(~crop)
        self.sdf = vs * np.where(crop, 0.5 - inside, outside - 0.5)
        self.grad = np.stack(np.gradient(self.sdf, vs), axis=0)
        self.origin = np.asarray(origin, dtype=np.float64).reshape(3) + vs * lo
        self.voxel_size = vs
        self.occupied = self.origin + vs * np.argwhere(crop)

    def _located(self, points):
        """Grid coordinates (3, n) of `points` clamped to the box, and the way (n, 3) m beyond it."""
        g = (np.asarray(points, dtype=np.float64).reshape(-1, 3) - self.origin) / self.voxel_size
        inner = np.clip(g, 0.0, np.array(self.sdf.shape, dtype=np.float64) - 1.0)
        return inner.T, (g - inner) * self.voxel_size

    def distance(self, points):
        """Signed distance (n,) at `points` (n, 3): :meth:`__call__`'s without the gradient."""
        coords, beyond = self._located(points)
        return map_coordinates(self.sdf, coords, order=1, mode="nearest") \
            + np.linalg.norm(beyond, axis=1)

    def __call__(self, points):
        """Signed distance (n,) and gradient (n, 3) at `points` (n, 3)."""
        coords, beyond = self._located(points)
        d = map_coordinates(self.sdf, coords, order=1, mode="nearest")
        grad = np.stack([map_coordinates(self.grad[k], coords, order=1, mode="nearest")
                         for k in range(3)], axis=1)
        far = np.linalg.norm(beyond, axis=1)
        out = far > 0.0
        if np.any(out):
            d = d + far
            grad[out] = beyond[out] / far[out, None]
        return d, grad

    def samples(self, count):
        """About `count` occupied voxel centres (k, 3), a fixed stride over them."""
        step = max(1, int(np.ceil(len(self.occupied) / max(count, 1))))
        return self.occupied[::step]
