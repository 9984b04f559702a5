"""Checks of calibrated cameras: a rotation R, a usable K, and a view that meets the capture volume."""

import numpy as np

from ..camera import FOCAL_MIN, ROTATION_TOL, Camera, camera_center, project
from .problem import Problem

__all__ = ["check_camera", "check_camera_sets", "check_views", "PRINCIPAL_MARGIN", "VIEW_REGION_PAD",
           "VIEW_LATTICE"]

# The principal point may lie this share of the image size outside the image before it is an error
# (a cropped sensor puts it off-centre, never far outside).
PRINCIPAL_MARGIN = 0.25
# The search region for the common view: the box of the camera centres widened by this share of its
# largest side (at least 1 m) on every side.
VIEW_REGION_PAD = 0.25
# Lattice points per axis of the view check.
VIEW_LATTICE = 21

_error, _warning = Problem.error, Problem.warning


def check_camera(camera, *, file):
    """Problems of one calibrated camera: R, K and the image size.

    Examples
    --------
    >>> K = np.array([[0., 0, 2], [0, 2, 2], [0, 0, 1]])
    >>> cam = Camera("c", 4, 4, K, np.zeros(5), np.diag([1., 2, 0.5]), np.zeros(3))
    >>> [p.message[:24] for p in check_camera(cam, file="calib.json")]
    ['R is not a rotation (|R^', 'K has fx = 0 (focal leng']
    """
    problems = []
    R, K = np.asarray(camera.R, np.float64), np.asarray(camera.K, np.float64)
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > ROTATION_TOL:
        problems.append(_error(file, camera.id, None, f"R is not a rotation (|R^T R - I| = {off:.2g}: sheared "
                               "or scaled)", "give a rotation matrix (re-orthonormalise R, e.g. by its SVD)"))
    elif np.linalg.det(R) < 0:
        problems.append(_error(file, camera.id, None, "R is not a rotation (det -1: a reflection)",
                               "flip the sign of one axis consistently in R and t"))
    for name, value in (("fx", K[0, 0]), ("fy", K[1, 1])):
        if not value > FOCAL_MIN:
            problems.append(_error(file, camera.id, None, f"K has {name} = {value:g} (focal length not positive)",
                                   "set the focal length in pixels"))
    w, h = camera.width, camera.height
    cx, cy = K[0, 2], K[1, 2]
    if not (-PRINCIPAL_MARGIN * w <= cx <= (1 + PRINCIPAL_MARGIN) * w
            and -PRINCIPAL_MARGIN * h <= cy <= (1 + PRINCIPAL_MARGIN) * h):
        problems.append(_error(file, camera.id, None, f"principal point ({cx:g}, {cy:g}) lies outside the "
                               f"{w}x{h} image", "check K (cx, cy in pixels) and the image size"))
    return problems


def check_camera_sets(listed, calibrated, *, manifest_file, calibration_file):
    """Cameras listed in the manifest but not calibrated (errors), and the reverse (warnings).

    Examples
    --------
    >>> [(p.severity, p.camera) for p in check_camera_sets(["a", "b"], ["b", "c"],
    ...                                                    manifest_file="m", calibration_file="c")]
    [('error', 'a'), ('warning', 'c')]
    """
    listed, calibrated = [str(c) for c in listed], [str(c) for c in calibrated]
    problems = [_error(calibration_file, c, None, "listed in the manifest but not in the calibration",
                       f"calibrate it or remove it from 'cameras' in {manifest_file}")
                for c in listed if c not in calibrated]
    problems += [_warning(calibration_file, c, None, "calibrated but not listed in the manifest, so unused",
                          f"add it to 'cameras' in {manifest_file} to use it")
                 for c in calibrated if c not in listed]
    return problems


def _view_region(cameras):
    centres = np.array([camera_center(c) for c in cameras])
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    pad = VIEW_REGION_PAD * max(float((hi - lo).max()), 1.0)
    return lo - pad, hi + pad


def _lattice(lo, hi, n):
    axes = [np.linspace(lo[i], hi[i], n) for i in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _sees(camera, points):
    uv, z = project(camera, points)
    with np.errstate(invalid="ignore"):
        return (z > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < camera.width) & (uv[:, 1] >= 0) & (uv[:, 1] < camera.height)


def check_views(cameras, *, bounds=None, file):
    """Cameras whose view misses the capture volume.

    Parameters
    ----------
    cameras : sequence of Camera
        In the library's world frame (Y up, metres).
    bounds : (6,) float, optional
        The capture volume ``[xmin, ymin, zmin, xmax, ymax, zmax]`` (``hull.bounds``). Default: the
        region the other cameras all see (or, when no region is seen by all of them, by the most).
    file : str
        The calibration file, named in the problems.

    Returns
    -------
    problems : list of Problem
        An error for each camera that sees no point of the volume (saying whether it points away).

    Notes
    -----
    Without `bounds`, a bad camera shrinks the others' common view, so that a good camera may miss
    the common view of the rest (which includes the bad one). The culprits are therefore found one at
    a time: of the cameras that see nothing of the others' common view, the one whose removal leaves
    the largest common view is flagged and left out, and the search repeats on the rest.

    Examples
    --------
    >>> K = np.array([[50., 0, 20], [0, 50, 20], [0, 0, 1]])
    >>> good = Camera("a", 40, 40, K, np.zeros(5), np.eye(3), np.array([0., 0, 2]))
    >>> away = Camera("b", 40, 40, K, np.zeros(5), np.diag([-1., 1, -1]), np.array([0., 0, -2]))
    >>> [p.camera for p in check_views([good, away], bounds=(-.1, -.1, -.1, .1, .1, .1), file="c")]
    ['b']
    """
    cameras = list(cameras)
    if bounds is not None:
        b = np.asarray(bounds, np.float64)
        points = _lattice(b[:3], b[3:], 9)
        what = f"hull.bounds {np.round(b, 3).tolist()}"
        return [_miss(file, cam, points, what) for cam in cameras if not _sees(cam, points).any()]
    if len(cameras) < 2:
        return []
    points = _lattice(*_view_region(cameras), VIEW_LATTICE)
    seen = np.array([_sees(c, points) for c in cameras])
    active, problems = list(range(len(cameras))), []
    while len(active) >= 2:
        regions = {}
        for i in active:
            others = seen[[j for j in active if j != i]]
            # Several bad cameras may leave no point that all the others see: take the points most see.
            count = others.sum(axis=0)
            regions[i] = count == count.max() if count.max() > 0 else count > 0
        culprits = [i for i in active if regions[i].any() and not (seen[i] & regions[i]).any()]
        if not culprits:
            break
        worst = max(culprits, key=lambda i: int(regions[i].sum()))
        problems.append(_miss(file, cameras[worst], points[regions[worst]], "the region the other cameras see"))
        active.remove(worst)
    return problems


def _miss(file, camera, volume, what):
    depth = (np.asarray(camera.R) @ volume.mean(axis=0) + np.asarray(camera.t))[2]
    how = "points away from" if depth <= 0 else "sees no point of"
    return _error(file, camera.id, None, f"{how} {what} (its view misses the capture volume)",
                  "fix its R and t (world to camera), or hull.bounds")
