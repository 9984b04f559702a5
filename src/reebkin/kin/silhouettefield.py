"""Distance of world points from one frame's silhouettes, camera by camera, with its gradient.

The visual hull is the intersection of the silhouettes' viewing cones at the
hull's voxel size; the silhouettes themselves are sharper (a pixel is a few
millimetres at the subject) and each camera says on its own which way a point
outside its silhouette has to move. :class:`SilhouetteField` turns that into
residuals for a least-squares fit (:func:`reebkin.kin.shapefit.fit_frame`):
per point and camera the distance, in metres at the point's depth, from the
nearest silhouette pixel, zero inside the silhouette, and its derivative with
respect to the point.
"""

import numpy as np
from scipy.ndimage import map_coordinates

from ..camera import project_stacked, stack_cameras
from ..hull.silhouette import distance_to_silhouette

__all__ = ["SilhouetteField"]

#: Pixel step (either side) of the central difference that gives the distance's image gradient.
GRADIENT_STEP_PX = 1.0
#: Pixels kept around each silhouette's bounding box in its distance table: exact within, and
#: beyond it the distance grows along the way back to the window (as off the image), which
#: still points a stray bone home; a tenth of the whole image's pixels on the walk.
TABLE_MARGIN_PX = 32


class SilhouetteField:
    """Distance (m at the point's depth) of points from each camera's silhouette, and gradient.

    Built once per frame (one distance transform per camera), then evaluated
    at any number of points.

    Parameters
    ----------
    cameras : sequence of reebkin.camera.Camera
    masks : sequence of (H, W) array or None
        One per camera; non-zero pixels are the person. None, or an empty
        mask: the camera says nothing this frame (a dropped or missing view).

    Notes
    -----
    Each camera's table is the Euclidean distance transform of its
    background (:func:`cv2.distanceTransform`, exact L2) over the
    silhouette's bounding box grown by :data:`TABLE_MARGIN_PX`, in pixels, sampled
    bilinearly at the projection of the point (:func:`reebkin.camera.project`,
    lens distortion included); a pixel distance ``d`` at depth ``z`` is
    ``d z / f`` metres across the ray (``f`` the mean focal length), as in
    :class:`reebkin.evaluate.plausibility.SilhouetteDistance`. A projection
    off the table is clamped to its border plus the way to it. The gradient
    combines the table's central difference in the image with the pinhole
    derivative of the projection (distortion left out of the derivative
    only: a step direction, not the distance itself).

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cam = Camera("c", 21, 21, np.array([[10., 0, 10], [0, 10., 10], [0, 0, 1]]),
    ...              np.zeros(5), np.eye(3), np.zeros(3))
    >>> mask = np.zeros((21, 21), np.uint8); mask[8:13, 8:13] = 255
    >>> field = SilhouetteField([cam], [mask])
    >>> d, g = field(np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 1.0]]))
    >>> d.round(3).tolist(), g[1, 0].round(2).tolist()
    ([[0.0], [0.4]], [1.0, 0.0, -0.2])
    """

    def __init__(self, cameras, masks):
        cameras, masks = list(cameras), list(masks)
        if len(cameras) != len(masks):
            raise ValueError(f"{len(cameras)} cameras but {len(masks)} masks")
        self.cameras = []
        tables, corners = [], []
        for cam, mask in zip(cameras, masks):
            if mask is None:
                continue
            table, corner = distance_to_silhouette(cam, mask, margin=TABLE_MARGIN_PX)
            if table is not None:
                self.cameras.append(cam)
                tables.append(table)
                corners.append(corner[::-1])
        self._corner = np.array(corners, dtype=np.float64).reshape(-1, 2)     # (u, v) of [0, 0]
        # One stack of the tables, so that a single interpolation serves every camera; a
        # smaller image is padded with its own border, which is what a lookup there reads.
        size = np.array([t.shape for t in tables], dtype=np.int64).reshape(-1, 2)
        top = size.max(axis=0) if len(size) else np.ones(2, dtype=np.int64)
        self._tables = np.stack([np.pad(t, ((0, top[0] - t.shape[0]), (0, top[1] - t.shape[1])),
                                        mode="edge") for t in tables]).astype(np.float64) \
            if tables else np.zeros((0, 1, 1))
        self._size = size
        self._K, self._dist, self._R, self._t = stack_cameras(self.cameras)
        self._f = self._K[:, [0, 1], [0, 1]]                                   # (fx, fy)
        # A pixel distance d at depth z is d z / focal metres across the ray.
        self._focal = 0.5 * (self._f[:, 0] + self._f[:, 1])

    def __len__(self):
        return len(self.cameras)

    def _located(self, points):
        """Each camera's table coordinates of `points`: clipped (u, v), the offsets off the
        table (off_u, off_v), the depth z (1 behind the camera) and whether it is ahead."""
        uv, z = project_stacked(self._K, self._dist, self._R, self._t, points)  # (C, n, 2), (C, n)
        ahead = z > 0
        uv = np.where(ahead[..., None], uv, 0.0)
        z = np.where(ahead, z, 1.0)
        h, w = self._size[:, 0, None], self._size[:, 1, None]
        u, v = uv[..., 0] - self._corner[:, 0, None], uv[..., 1] - self._corner[:, 1, None]
        uc, vc = np.clip(u, 0, w - 1), np.clip(v, 0, h - 1)
        return uc, vc, u - uc, v - vc, z, ahead

    def _lookup(self, us, vs):
        """Bilinear table values (C, m) at each camera's columns `us` and rows `vs` (C, m)."""
        c = len(self.cameras)
        k = np.broadcast_to(np.arange(c, dtype=np.float64)[:, None], us.shape)
        vals = map_coordinates(self._tables, np.stack([k.ravel(), vs.ravel(), us.ravel()]),
                               order=1, mode="nearest")
        return vals.reshape(us.shape)

    def distance(self, points):
        """Distances (n, C) in metres at `points` (n, 3): :meth:`__call__`'s without the gradient."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n, c = len(points), len(self.cameras)
        if c == 0 or n == 0:
            return np.zeros((n, c))
        uc, vc, off_u, off_v, z, ahead = self._located(points)
        d_px = self._lookup(uc, vc) + np.hypot(off_u, off_v)
        return np.where(ahead, d_px * z / self._focal[:, None], 0.0).T

    def __call__(self, points):
        """Distances (n, C) in metres and their gradients (n, C, 3) at `points` (n, 3).

        C counts the cameras with a silhouette. A point at or behind a
        camera gets distance 0 and gradient 0 there (that camera cannot judge it).
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n, c = len(points), len(self.cameras)
        if c == 0 or n == 0:
            return np.zeros((n, c)), np.zeros((n, c, 3))
        uc, vc, off_u, off_v, z, ahead = self._located(points)
        s = GRADIENT_STEP_PX
        vals = self._lookup(np.concatenate([uc, uc - s, uc + s, uc, uc], axis=1),
                            np.concatenate([vc, vc, vc, vc - s, vc + s], axis=1))
        vals = vals.reshape(c, 5, n)
        off = np.hypot(off_u, off_v)
        d_px = vals[:, 0] + off
        du = (vals[:, 2] - vals[:, 1]) / (2 * s)
        dv = (vals[:, 4] - vals[:, 3]) / (2 * s)
        beyond = off > 0
        # Off the table the distance grows along the way back to its border.
        du = np.where(beyond, du + off_u / np.maximum(off, 1e-12), du)
        dv = np.where(beyond, dv + off_v / np.maximum(off, 1e-12), dv)
        fx, fy = self._f[:, 0, None], self._f[:, 1, None]
        focal = self._focal[:, None]
        xc = np.einsum("cij,nj->cni", self._R, points) + self._t[:, None]
        # d(u, v)/d x_cam of the pinhole, then d x_cam / d X = R.
        g_cam = np.zeros((c, n, 3))
        g_cam[..., 0] = du * fx / z
        g_cam[..., 1] = dv * fy / z
        g_cam[..., 2] = -(du * fx * xc[..., 0] + dv * fy * xc[..., 1]) / z ** 2
        g_cam *= (z / focal)[..., None]
        g_cam[..., 2] += d_px / focal
        dist = np.where(ahead, d_px * z / focal, 0.0)
        grad = np.where(ahead[..., None], np.einsum("cni,cij->cnj", g_cam, self._R), 0.0)
        return dist.T, grad.transpose(1, 0, 2)
