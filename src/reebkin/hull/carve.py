"""Visual hull by coarse-to-fine (octree) silhouette carving.

A voxel is kept when its centre, projected into each camera with the lens
model of :func:`reebkin.camera.project`, falls on a silhouette pixel (pixel
``(round(v), round(u))``) in all cameras but at most ``max_rejections``.
A centre that projects outside a camera's image, or behind it, counts as
*rejected* by that camera: the default bounding volume is the region every
camera sees, so outside it a camera has no evidence for the subject.

``method="octree"`` decides whole cells at once. The voxel centres of a cell
lie in a box whose 8 corners project to pixels; the projection of the box
lies in their bounding rectangle (exactly for a pinhole, up to a pixel of
margin with lens distortion). An integral image of each silhouette counts
the silhouette pixels in that rectangle: all of them means every centre is
accepted by that camera, none means every centre is rejected. A cell is
empty once more than ``k`` cameras reject it entirely, full once at least
``n - k`` cameras accept it entirely, and split into 8 otherwise. Only cells
on the hull's surface reach the voxel level, where centres are tested one
by one exactly as ``method="dense"`` tests every voxel, so both methods give
the same occupancy.

Bounding volume (``bounds: null``): the studio's common view, computed once
per studio: the bounding box of the points of a 10 cm lattice that at least
``n - k`` cameras see (in front of them and inside their image), searched
within the floor area (x and z within the cameras' centres, y from the floor
``y = 0`` up to twice the highest camera). Set ``bounds`` when the studio is
not Y-up with its floor at zero.

Inconsistent cameras (``inconsistent_camera: drop``, the default): the
carving pass also counts, per camera, the voxels that it alone removes from
the hull of the other cameras (cells wholly rejected by exactly ``k + 1``
cameras are decided whole, like full cells, so a frame costs one pass). A
camera whose share of that hull exceeds the frame's median share by more than
``INCONSISTENT_SHARE`` (:mod:`reebkin.hull.consistency`) is dropped for the
frame with a warning, and the frame is carved again to test the rest; a drop
that would leave fewer than ``min_cameras`` cameras fails. The hull's
``dropped`` records the drops.

The output occupancy is cropped to the occupied voxels plus one empty voxel
on every side, so that a marching-cubes surface of it is closed; ``origin``
is the world centre of its voxel ``[0, 0, 0]``.
"""

import dataclasses
import logging
import math

import cv2
import numpy as np

from ..atomic import save_npz
from ..camera import project
from ..errors import ReebkinError
from ..params import param
from .consistency import blame_empty_hull, most_inconsistent

__all__ = ["HullParams", "VisualHull", "HullCarver", "carve", "common_view_bounds", "save_hull", "load_hull",
           "load_dropped", "METHODS"]

log = logging.getLogger(__name__)

METHODS = ("octree", "dense")
POLICIES = ("error", "skip_camera")
INCONSISTENT_POLICIES = ("drop", "keep")

# Lattice step (m) of the common-view search, and its margin in steps.
COMMON_VIEW_STEP = 0.1
# The coarse pass of that search uses this many times the step.
COARSE_FACTOR = 3
# Slack (pixels) against float rounding when a rectangle is compared with
# the rounded projection of points inside it.
ROUND_SLACK_PX = 1e-6
# With lens distortion the image of a box edge is a curve that may bulge out
# of the corners' rectangle; widen it by this many pixels.
DISTORTION_MARGIN_PX = 1.0
# Voxel centres per chunk of the dense method (memory bound).
DENSE_CHUNK = 1 << 20


@dataclasses.dataclass(frozen=True)
class HullParams:
    """Visual hull: voxel size, bounding volume, robustness and carving method."""

    voxel_mm: float = param(17.0, "Edge of a voxel, millimetres.", exclusive_minimum=0.0)
    bounds: tuple[float, ...] | None = param(
        None, "Carved volume [xmin, ymin, zmin, xmax, ymax, zmax] in metres; null = the cameras' "
              "common view within the floor area (floor at y = 0, Y up).")
    max_rejections: int = param(0, "A voxel is kept when at most this many cameras reject it "
                                   "(robustness to bad silhouettes; 0 = strict visual hull).", minimum=0)
    coarse_levels: int = param(4, "Octree levels above the voxel: the coarsest cell has "
                                  "2**coarse_levels voxels per edge.", minimum=0, maximum=10)
    missing_silhouette: str = param("error", "What a missing silhouette of one camera in a frame (or an "
                                             "empty one, with inconsistent_camera: keep) does: fail, or "
                                             "carve that frame without the camera.", choices=POLICIES)
    method: str = param("octree", "Carving algorithm: coarse-to-fine cells, or every voxel centre "
                                  "projected (same result, slower).", choices=METHODS)
    inconsistent_camera: str = param(
        "drop", "What a camera whose silhouette disagrees with the others in a frame does (alone it "
                "carves away far more of the hull the other cameras agree on than the frame's median "
                "camera, e.g. an empty, shifted or wrong mask): drop it for that frame with a warning, "
                "or keep it.",
        choices=INCONSISTENT_POLICIES)
    min_cameras: int = param(3, "Fewest cameras a frame may be carved with after dropping inconsistent "
                                "ones; a frame that would need fewer fails.", minimum=1)

    def __post_init__(self):
        if self.bounds is not None:
            b = tuple(float(x) for x in self.bounds)
            if len(b) != 6 or not all(math.isfinite(x) for x in b) or not all(
                    b[i] < b[i + 3] for i in range(3)):
                raise ReebkinError(f"config key 'hull.bounds': {list(self.bounds)} must be "
                                   "[xmin, ymin, zmin, xmax, ymax, zmax] with each min < max, or null")
            object.__setattr__(self, "bounds", b)
        if self.method not in METHODS:
            raise ReebkinError(f"config key 'hull.method': {self.method!r}; allowed: {list(METHODS)}")
        if self.missing_silhouette not in POLICIES:
            raise ReebkinError(f"config key 'hull.missing_silhouette': {self.missing_silhouette!r}; "
                               f"allowed: {list(POLICIES)}")
        if self.inconsistent_camera not in INCONSISTENT_POLICIES:
            raise ReebkinError(f"config key 'hull.inconsistent_camera': {self.inconsistent_camera!r}; "
                               f"allowed: {list(INCONSISTENT_POLICIES)}")


@dataclasses.dataclass(frozen=True, eq=False)
class VisualHull:
    """Occupancy grid of one frame.

    Attributes
    ----------
    occupancy : (nx, ny, nz) bool
        Indexed ``[x, y, z]``.
    origin : (3,) float64
        World centre (metres) of voxel ``[0, 0, 0]``.
    voxel_size : float
        Voxel edge, metres.
    dropped : tuple of str
        Cameras dropped from this frame as inconsistent, in the order dropped.
    dropped_share : tuple of float
        Share of the other cameras' hull that each dropped camera alone removed.
    """

    occupancy: np.ndarray
    origin: np.ndarray
    voxel_size: float
    dropped: tuple[str, ...] = ()
    dropped_share: tuple[float, ...] = ()

    @property
    def volume(self):
        """Occupied volume, cubic metres."""
        return float(np.count_nonzero(self.occupancy)) * self.voxel_size ** 3


def common_view_bounds(cameras, *, min_cameras=None, step=COMMON_VIEW_STEP):
    """Bounding box of the region seen by the cameras, within the floor area.

    Parameters
    ----------
    cameras : sequence of Camera
    min_cameras : int, optional
        How many cameras must see a point; default all.
    step : float
        Lattice step of the search, metres; the box is widened by one step.

    Returns
    -------
    bounds : (6,) float64
        ``[xmin, ymin, zmin, xmax, ymax, zmax]``, metres.

    Raises
    ------
    ReebkinError
        When no lattice point is seen by enough cameras.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> K = np.array([[20., 0, 50], [0, 20, 50], [0, 0, 1]])
    >>> R = np.array([[1., 0, 0], [0, 0, 1], [0, -1, 0]])           # looks down, along -y
    >>> cams = [Camera("a", 100, 100, K, np.zeros(5), R, -R @ [x, 2.0, 0]) for x in (-1, 1)]
    >>> np.round(common_view_bounds(cams), 2).tolist()
    [-1.1, -0.1, -0.1, 1.1, 1.6, 0.1]
    """
    cameras = tuple(cameras)
    need = len(cameras) if min_cameras is None else int(min_cameras)
    centres = np.array([-c.R.T @ c.t for c in cameras])
    top = 2.0 * centres[:, 1].max()
    if top <= 0:
        raise ReebkinError("calibration: every camera is at or below the floor y = 0, so the common "
                           "view cannot be searched; set hull.bounds")
    lo = np.array([centres[:, 0].min(), 0.0, centres[:, 2].min()])
    hi = np.array([centres[:, 0].max(), top, centres[:, 2].max()])
    # A coarse pass finds the region, a fine pass within it refines the box;
    # the fine pass covers the whole search region if the coarse one misses.
    coarse = _seen_box(cameras, lo, hi, COARSE_FACTOR * step, need)
    if coarse is not None:
        lo = np.maximum(lo, coarse[0] - COARSE_FACTOR * step)
        hi = np.minimum(hi, coarse[1] + COARSE_FACTOR * step)
    fine = _seen_box(cameras, lo, hi, step, need)
    if fine is None:
        raise ReebkinError(f"calibration: no point of the floor area is seen by {need} of the "
                           f"{len(cameras)} cameras; check R and t, or set hull.bounds")
    return np.concatenate([fine[0] - step, fine[1] + step])


def _seen_box(cameras, lo, hi, step, need):
    """(min, max) corners of the lattice points in [lo, hi] seen by `need` cameras, or None."""
    axes = [np.arange(lo[i], hi[i] + step / 2, step) for i in range(3)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    seen = np.zeros(len(points), np.int64)
    for cam in cameras:
        seen += _in_image(cam, points)
    inside = points[seen >= need]
    if len(inside) == 0:
        return None
    return inside.min(axis=0), inside.max(axis=0)


def _pixels(camera, points):
    """Rounded pixel (iu, iv) of each point and whether it is in front of `camera` and inside its image."""
    uv, z = project(camera, points)
    with np.errstate(invalid="ignore"):
        iu = np.floor(uv[:, 0] + 0.5)
        iv = np.floor(uv[:, 1] + 0.5)
        ok = (z > 0) & (iu >= 0) & (iu < camera.width) & (iv >= 0) & (iv < camera.height)
    return iu, iv, ok


def _in_image(camera, points):
    return _pixels(camera, points)[2]


class HullCarver:
    """Cameras and voxel grid of one studio, reused to carve every frame.

    Parameters
    ----------
    cameras : sequence of Camera
    params : HullParams, optional

    Attributes
    ----------
    bounds : (6,) float64
        Carved volume, metres.
    origin : (3,) float64
        World centre of voxel ``[0, 0, 0]`` of the full grid.
    shape : tuple of int
        Full grid size ``(nx, ny, nz)``.
    voxel_size : float
        Metres.

    Notes
    -----
    Step (1) of the paper's Sec 2.1: the visual hull [1]_ of each frame. The
    coarse-to-fine cell test follows Szeliski's octree carving [2]_.

    References
    ----------
    .. [1] A. Laurentini, "The visual hull concept for silhouette-based image
       understanding", IEEE TPAMI 16(2), 1994.
    .. [2] R. Szeliski, "Rapid octree construction from image sequences",
       CVGIP: Image Understanding 58(1), 1993.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> K = np.array([[50., 0, 20], [0, 50, 20], [0, 0, 1]])
    >>> cams = [Camera("a", 40, 40, K, np.zeros(5), np.eye(3), np.array([0., 0, 2]))]
    >>> p = HullParams(voxel_mm=100, bounds=(-0.4, -0.4, -0.4, 0.4, 0.4, 0.4), inconsistent_camera="keep")
    >>> carver = HullCarver(cams, params=p)
    >>> mask = np.zeros((40, 40), np.uint8); mask[15:26, 15:26] = 255
    >>> hull = carver.carve({"a": mask})
    >>> hull.occupancy.sum(axis=(0, 1)).tolist()        # a frustum, wider away from the camera
    [0, 16, 16, 16, 16, 16, 16, 16, 36, 0]
    """

    def __init__(self, cameras, *, params=None):
        self.params = HullParams() if params is None else params
        self.cameras = tuple(cameras)
        if not self.cameras:
            raise ReebkinError("calibration: no cameras; the visual hull needs at least one")
        k = self.params.max_rejections
        self.voxel_size = self.params.voxel_mm / 1000.0
        if self.params.bounds is None:
            bounds = common_view_bounds(self.cameras, min_cameras=max(len(self.cameras) - k, 1))
        else:
            bounds = np.asarray(self.params.bounds, np.float64)
        self.bounds = bounds
        lo, hi = bounds[:3], bounds[3:]
        self.shape = tuple(int(max(1, math.ceil((hi[i] - lo[i]) / self.voxel_size - 1e-9)))
                           for i in range(3))
        self.origin = lo + self.voxel_size / 2
        self._distorted = {c.id: bool(np.any(c.dist != 0)) for c in self.cameras}
        self._check_visibility()
        log.debug("hull grid %s voxels of %.4f m from %s", self.shape, self.voxel_size, self.origin)

    def _check_visibility(self):
        axes = [np.linspace(self.bounds[i], self.bounds[i + 3], 9) for i in range(3)]
        points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        for cam in self.cameras:
            if not _in_image(cam, points).any():
                raise ReebkinError(f"calibration: camera '{cam.id}' does not see the hull volume "
                                   f"{np.round(self.bounds, 3).tolist()}; fix its R and t or hull.bounds")

    def carve(self, masks, *, frame=None, method=None):
        """Visual hull of one frame.

        Parameters
        ----------
        masks : mapping of str to (h, w) uint8 or bool, or None
            Silhouette of each camera id (non-zero = subject); ``None`` for a
            missing one. Every calibrated camera must be a key.
        frame : int, optional
            Named in error messages.
        method : {"octree", "dense"}, optional
            Overrides ``params.method`` (the carver's parameters) for this frame.

        Returns
        -------
        VisualHull
            With the cameras dropped as inconsistent (``inconsistent_camera:
            drop``) in ``dropped``; each is also logged as a warning.

        Raises
        ------
        ValueError
            Unknown `method`.
        ReebkinError
            A missing/mis-sized silhouette (policy ``"error"``), too few
            usable cameras, an inconsistent camera that cannot be dropped
            (``min_cameras``), or an empty hull (naming the cameras that
            alone empty it).
        """
        method = self.params.method if method is None else method
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        where = "frame ?" if frame is None else f"frame {frame}"
        views = self._views(masks, where)
        k = self.params.max_rejections
        if k >= len(views):
            raise ReebkinError(f"{where}: max_rejections {k} leaves no constraint with {len(views)} "
                               "usable camera(s); lower hull.max_rejections or supply more silhouettes")
        dropped, shares_dropped = [], []
        if self.params.inconsistent_camera == "drop":
            while True:
                occupancy, offset, removed = self._carve_views(views, k, method, counted=True)
                worst, share = most_inconsistent(int(np.count_nonzero(occupancy)), removed)
                if worst < 0:
                    break
                views, cam = views[:worst] + views[worst + 1:], views[worst][0]
                floor = max(self.params.min_cameras, k + 1)
                if len(views) < floor:
                    raise ReebkinError(
                        f"{where}: camera '{cam.id}' silhouette disagrees with the others (alone it carves "
                        f"away {share:.0%} of their hull) but dropping it leaves {len(views)} camera(s), "
                        f"fewer than {floor} (hull.min_cameras {self.params.min_cameras}, max_rejections "
                        f"{k}); fix the silhouettes or lower hull.min_cameras")
                log.warning("%s: camera '%s' silhouette disagrees with the other %d (alone it carves away "
                            "%.0f%% of their hull); carving this frame without it", where, cam.id, len(views),
                            100 * share)
                dropped.append(cam.id)
                shares_dropped.append(share)
        else:
            occupancy, offset, removed = self._carve_views(views, k, method, counted=False)
        if not occupancy.any():
            if self.params.inconsistent_camera == "keep":
                _, _, removed = self._carve_views(views, k, method, counted=True)
            raise ReebkinError(f"{where}: the visual hull is empty (no voxel inside {len(views) - k} of "
                               f"{len(views)} silhouettes); "
                               + blame_empty_hull([v[0].id for v in views], removed))
        hull = self._crop(occupancy, offset)
        return dataclasses.replace(hull, dropped=tuple(dropped), dropped_share=tuple(shares_dropped))

    def _carve_views(self, views, k, method, *, counted):
        """(occupancy, voxel offset, voxels each view alone removes) by `method`; counts 0 unless `counted`."""
        if method == "octree":
            return self._carve_octree(views, k, counted=counted)
        occupancy, removed = self._carve_dense(views, k, counted=counted)
        return occupancy, np.zeros(3, np.int64), removed

    def _views(self, masks, where):
        """(camera, integral image, silhouette) of each usable camera."""
        policy = self.params.missing_silhouette
        views = []
        for cam in self.cameras:
            mask = masks.get(cam.id) if hasattr(masks, "get") else None
            if mask is not None:
                mask = np.asarray(mask)
                if mask.shape != (cam.height, cam.width):
                    raise ReebkinError(f"{where}: camera '{cam.id}' silhouette is {mask.shape[::-1]} "
                                       f"pixels but the calibration says {cam.width}x{cam.height}; "
                                       "fix the silhouettes or the calibration")
                mask = mask != 0
            problem = ("missing" if mask is None else "empty" if not mask.any() else None)
            if problem == "empty" and self.params.inconsistent_camera == "drop":
                # An empty mask is the extreme inconsistent silhouette: the check drops it
                # when the others see the subject, and keeps it (an empty hull) when not.
                problem = None
            if problem:
                if policy == "error":
                    raise ReebkinError(f"{where}: camera '{cam.id}' silhouette is {problem}; supply it "
                                       "or set hull.missing_silhouette: skip_camera"
                                       + (" or hull.inconsistent_camera: drop" if problem == "empty" else ""))
                log.warning("%s: camera '%s' silhouette is %s; carving without it", where, cam.id, problem)
                continue
            integral = cv2.integral(mask.view(np.uint8))
            views.append((cam, integral, mask))
        if not views:
            raise ReebkinError(f"{where}: no camera has a usable silhouette; check the silhouettes")
        return views

    def _centres(self, index):
        return self.origin + self.voxel_size * index

    def _accept_centres(self, views, index, k, *, counted=False):
        """Voxels `index` (m, 3) rejected by at most `k` cameras (keep mask), and per view the
        voxels it rejects among those rejected by exactly ``k + 1`` (zeros unless `counted`)."""
        limit = k + 1 if counted else k
        alive = np.arange(len(index))
        rejections = np.zeros(len(index), np.int64)
        rejected_by = np.zeros((len(views), len(index)), bool) if counted else None
        points = self._centres(index)
        for j, (cam, _, mask) in enumerate(views):
            iu, iv, ok = _pixels(cam, points[alive])
            hit = np.zeros(len(alive), bool)
            hit[ok] = mask[iv[ok].astype(np.int64), iu[ok].astype(np.int64)]
            rejections[alive[~hit]] += 1
            if counted:
                rejected_by[j, alive[~hit]] = True
            alive = alive[rejections[alive] <= limit]
        removed = np.zeros(len(views), np.int64)
        if counted:
            decisive = alive[rejections[alive] == k + 1]
            removed = rejected_by[:, decisive].sum(axis=1)
            alive = alive[rejections[alive] <= k]
        keep = np.zeros(len(index), bool)
        keep[alive] = True
        return keep, removed

    def _carve_dense(self, views, k, *, counted=False):
        nx, ny, nz = self.shape
        occupancy = np.zeros(self.shape, bool)
        removed = np.zeros(len(views), np.int64)
        slab = max(1, DENSE_CHUNK // (ny * nz))
        yz = np.stack(np.meshgrid(np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 2)
        for x0 in range(0, nx, slab):
            xs = np.arange(x0, min(nx, x0 + slab))
            index = np.concatenate([np.repeat(xs, len(yz))[:, None], np.tile(yz, (len(xs), 1))], axis=1)
            keep, slab_removed = self._accept_centres(views, index, k, counted=counted)
            occupancy[x0:x0 + len(xs)] = keep.reshape(len(xs), ny, nz)
            removed += slab_removed
        return occupancy, removed

    def _classify_cells(self, views, cells, size, k, *, counted=False):
        """Per cell of `size` voxels: -1 empty, 1 full, 0 to split, and 2 (only when `counted`)
        wholly rejected by exactly ``k + 1`` views; and which views wholly reject each cell,
        (n_views, m) bool when `counted` (else (0, m))."""
        n = len(views)
        limit = k + 1 if counted else k
        # Corners first, cells second: reductions over the 8 corners then run
        # along contiguous rows instead of a short inner axis.
        corner_offsets = np.array([[i, j, l] for i in (0, 1) for j in (0, 1) for l in (0, 1)],
                                  np.float64) * (size - 1)
        base = self._centres(cells * size)
        corners = base[None] + self.voxel_size * corner_offsets[:, None, :]
        alive = np.arange(len(cells))
        n_out = np.zeros(len(cells), np.int64)
        n_in = np.zeros(len(cells), np.int64)
        rejected_by = np.zeros((n if counted else 0, len(cells)), bool)
        for j, (cam, integral, _) in enumerate(views):
            m = len(alive)
            if m == 0:
                break
            uv, z = project(cam, corners[:, alive].reshape(-1, 3))
            u, v, z = uv[:, 0].reshape(8, m), uv[:, 1].reshape(8, m), z.reshape(8, m)
            front = z.min(axis=0) > 0
            margin = ROUND_SLACK_PX + (DISTORTION_MARGIN_PX if self._distorted[cam.id] else 0.0)
            with np.errstate(invalid="ignore"):
                u0 = np.floor(u.min(axis=0) + (0.5 - margin))
                u1 = np.floor(u.max(axis=0) + (0.5 + margin))
                v0 = np.floor(v.min(axis=0) + (0.5 - margin))
                v1 = np.floor(v.max(axis=0) + (0.5 + margin))
            for a in (u0, u1, v0, v1):
                a[~front] = 0
            w, h = cam.width, cam.height
            within = front & (u0 >= 0) & (v0 >= 0) & (u1 < w) & (v1 < h)
            disjoint = front & ((u1 < 0) | (v1 < 0) | (u0 >= w) | (v0 >= h))
            a0 = np.clip(u0, 0, w).astype(np.intp)
            a1 = np.clip(u1 + 1, 0, w).astype(np.intp)
            b0 = np.clip(v0, 0, h).astype(np.intp)
            b1 = np.clip(v1 + 1, 0, h).astype(np.intp)
            count = integral[b1, a1] - integral[b0, a1] - integral[b1, a0] + integral[b0, a0]
            outside = disjoint | (front & (count == 0))
            inside = within & (count == (a1 - a0) * (b1 - b0))
            n_out[alive[outside]] += 1
            n_in[alive[inside]] += 1
            if counted:
                rejected_by[j, alive[outside]] = True
            alive = alive[n_out[alive] <= limit]
        status = np.zeros(len(cells), np.int8)
        status[n_out > limit] = -1
        status[(n_out <= k) & (n_in >= n - k)] = 1
        if counted:
            # Every other view wholly accepts the cell: each voxel is rejected by exactly
            # those k + 1, so the cell is decided whole like a full one.
            status[(n_out == k + 1) & (n_in == n - k - 1)] = 2
        return status, rejected_by

    def _carve_octree(self, views, k, *, counted=False):
        """Occupancy of the octree's occupied region, its voxel offset in the grid, and per view
        the voxels it alone removes (:meth:`_accept_centres`; zeros unless `counted`)."""
        levels = self.params.coarse_levels
        top = 1 << levels
        padded = [int(math.ceil(s / top)) * top for s in self.shape]
        cells = np.stack(np.meshgrid(*[np.arange(p // top) for p in padded], indexing="ij"),
                         -1).reshape(-1, 3)
        shape = np.array(self.shape)
        full_cells = []
        removed = np.zeros(len(views), np.int64)
        # A cell of 2 voxels per edge costs 8 corner projections, as many as
        # testing its 8 voxel centres: cells of 4 split straight into voxels.
        for level in range(levels, 1, -1):
            size = 1 << level
            status, rejected_by = self._classify_cells(views, cells, size, k, counted=counted)
            full_cells.append((size, cells[status == 1]))
            if counted:
                decided = status == 2
                # Cells overhanging the grid count only their voxels inside it.
                inside = np.prod(np.minimum(cells[decided] * size + size, shape) - cells[decided] * size, axis=1)
                removed += rejected_by[:, decided].astype(np.int64) @ inside
            split = cells[status == 0]
            cells = _subdivide(split, 2 if level > 2 else 4)
            # Children wholly in the padding beyond the grid are cropped anyway.
            cells = cells[np.all(cells < shape, axis=1)]
            log.debug("octree level %d: %d full, %d split", level, int((status == 1).sum()), len(split))
        if levels == 1:
            cells = _subdivide(cells, 2)
            cells = cells[np.all(cells < shape, axis=1)]
        keep, voxel_removed = self._accept_centres(views, cells, k, counted=counted)
        removed += voxel_removed
        full_cells.append((1, cells[keep]))
        # Fill only the region the kept cells span, aligned to the coarsest cells.
        starts = [c * s for s, c in full_cells if len(c)]
        if not starts:
            return np.zeros((0, 0, 0), bool), np.zeros(3, np.int64), removed
        lo = np.min([c.min(axis=0) for c in starts], axis=0) // top * top
        hi = np.max([(c * s + s).max(axis=0) for s, c in full_cells if len(c)], axis=0)
        hi = -(-hi // top) * top
        occupancy = np.zeros(tuple(hi - lo), bool)
        for size, c in full_cells:
            if len(c) == 0:
                continue
            local = c - lo // size
            blocks = occupancy.reshape(occupancy.shape[0] // size, size, occupancy.shape[1] // size, size,
                                       occupancy.shape[2] // size, size)
            blocks[local[:, 0], :, local[:, 1], :, local[:, 2], :] = True
        end = np.minimum(hi, shape) - lo
        return occupancy[:end[0], :end[1], :end[2]], lo, removed

    def _crop(self, occupancy, offset):
        """Crop to the occupied voxels plus one empty voxel on every side."""
        nonzero = [np.flatnonzero(occupancy.any(axis=tuple(a for a in range(3) if a != i)))
                   for i in range(3)]
        lo = np.array([idx[0] for idx in nonzero])
        hi = np.array([idx[-1] + 1 for idx in nonzero])
        cropped = np.pad(occupancy[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]], 1)
        origin = self.origin + self.voxel_size * (offset + lo - 1)
        return VisualHull(occupancy=cropped, origin=origin, voxel_size=float(self.voxel_size))


def _subdivide(cells, factor):
    """Integer coordinates (m * factor**3, 3) of the sub-cells of `cells` (m, 3)."""
    r = np.arange(factor)
    offsets = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)
    return (cells[:, None, :] * factor + offsets[None]).reshape(-1, 3)


def carve(cameras, masks, *, params=None, frame=None, method=None):
    """One-shot :meth:`HullCarver.carve`.

    Parameters
    ----------
    cameras : sequence of Camera
    masks : mapping of str to (h, w) uint8 or bool, or None
    params : HullParams, optional
    frame : int, optional
    method : {"octree", "dense"}, optional
        Overrides ``params.method``.

    Returns
    -------
    VisualHull
    """
    return HullCarver(cameras, params=params).carve(masks, frame=frame, method=method)


def save_hull(path, hull):
    """Write a :class:`VisualHull` as ``.npz`` atomically.

    Fields: occupancy, origin, voxel_size, and the cameras dropped from the
    frame (``dropped`` (d,) str, ``dropped_share`` (d,) float64).
    """
    save_npz(path, occupancy=np.asarray(hull.occupancy, bool),
             origin=np.asarray(hull.origin, np.float64), voxel_size=np.float64(hull.voxel_size),
             dropped=np.array(hull.dropped, dtype=np.str_).reshape(-1),
             dropped_share=np.array(hull.dropped_share, dtype=np.float64).reshape(-1))


def load_dropped(path):
    """Cameras dropped from a hull file's frame, without reading its occupancy.

    Returns
    -------
    dropped : tuple of str
    dropped_share : tuple of float
        Empty for a hull written before drops were recorded.

    Raises
    ------
    ReebkinError
        When the file is missing or not an ``.npz``.
    """
    try:
        with np.load(path) as data:
            if "dropped" not in data.files:
                return (), ()
            return (tuple(str(c) for c in data["dropped"]),
                    tuple(float(x) for x in data["dropped_share"]))
    except FileNotFoundError:
        raise ReebkinError(f"{path}: hull file not found; run the hull stage first")
    except (KeyError, ValueError, OSError) as exc:
        raise ReebkinError(f"{path}: not a hull file ({exc}); re-run the hull stage")


def load_hull(path):
    """Read a hull ``.npz`` written by :func:`save_hull`.

    Raises
    ------
    ReebkinError
        When the file is missing or lacks a field.
    """
    try:
        with np.load(path) as data:
            occupancy = data["occupancy"].astype(bool)
            origin = data["origin"].astype(np.float64).reshape(3)
            voxel_size = float(data["voxel_size"])
            dropped = tuple(str(c) for c in data["dropped"]) if "dropped" in data.files else ()
            shares = tuple(float(x) for x in data["dropped_share"]) if "dropped" in data.files else ()
    except FileNotFoundError:
        raise ReebkinError(f"{path}: hull file not found; run the hull stage first")
    except (KeyError, ValueError, OSError) as exc:
        raise ReebkinError(f"{path}: not a hull file ({exc}); re-run the hull stage")
    if occupancy.ndim != 3:
        raise ReebkinError(f"{path}: occupancy must be 3-D, got shape {occupancy.shape}; re-run the hull stage")
    return VisualHull(occupancy=occupancy, origin=origin, voxel_size=voxel_size, dropped=dropped,
                      dropped_share=shares)
