"""Calibrated pinhole cameras in OpenCV form and the studio calibration file.

A camera maps a world point ``X`` (metres, Y up) to the camera frame as
``x_cam = R @ X + t``, then to pixels with the OpenCV lens model
(distortion ``k1, k2, p1, p2, k3``) and the intrinsic matrix ``K``.

The calibration file is JSON::

    {"cameras": [{"id": "c00", "width": 640, "height": 480,
                  "K": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
                  "dist": [k1, k2, p1, p2, k3],
                  "R": [[...], [...], [...]], "t": [tx, ty, tz]}, ...]}

It is the same file a user brings for their own studio.
"""

import dataclasses
import json
from pathlib import Path

import numpy as np

from .atomic import write_json
from .errors import ReebkinError

__all__ = ["Camera", "project", "project_stacked", "stack_cameras", "camera_center", "load_calibration", "save_calibration", "read_camera_entries",
           "camera_from_entry", "ROTATION_TOL", "FOCAL_MIN"]

# Largest entry of |R^T R - I| of a rotation (a sheared or scaled R has det 1 but fails this).
ROTATION_TOL = 1e-6
# Focal lengths (pixels) at or below this are not a camera.
FOCAL_MIN = 0.0


@dataclasses.dataclass(frozen=True, eq=False)
class Camera:
    """One calibrated camera.

    Attributes
    ----------
    id : str
    width, height : int
        Image size in pixels.
    K : (3, 3) float64
    dist : (5,) float64
        ``k1, k2, p1, p2, k3``.
    R : (3, 3) float64
        World-to-camera rotation.
    t : (3,) float64
        World-to-camera translation, metres.
    """

    id: str
    width: int
    height: int
    K: np.ndarray
    dist: np.ndarray
    R: np.ndarray
    t: np.ndarray


def camera_center(camera):
    """World position of the camera's optical centre, (3,) float64.

    Examples
    --------
    >>> cam = Camera("c", 4, 4, np.eye(3), np.zeros(5), np.eye(3), np.array([0., 0., 2.]))
    >>> camera_center(cam)
    array([ 0.,  0., -2.])
    """
    return -camera.R.T @ camera.t


def project(camera, points):
    """Project world points to pixels with lens distortion.

    Parameters
    ----------
    camera : Camera
    points : (n, 3) float64
        World points, metres.

    Returns
    -------
    pixels : (n, 2) float64
        ``(u, v)`` pixel coordinates (column, row); NaN for points at or
        behind the camera.
    depth : (n,) float64
        Depth ``z`` in the camera frame.

    Notes
    -----
    The OpenCV model: ``x' = x/z, y' = y/z``, ``r^2 = x'^2 + y'^2``,
    ``x'' = x'(1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x'y' + p2 (r^2 + 2x'^2)``
    and likewise for ``y''``; then ``u = fx x'' + cx``, ``v = fy y'' + cy``.

    Examples
    --------
    >>> cam = Camera("c", 4, 4, np.array([[2., 0, 2], [0, 2, 2], [0, 0, 1]]),
    ...              np.zeros(5), np.eye(3), np.zeros(3))
    >>> uv, z = project(cam, np.array([[0.5, 0.0, 1.0]]))
    >>> uv
    array([[3., 2.]])
    """
    uv, z = project_stacked(*stack_cameras([camera]), points)
    return uv[0], z[0]


def stack_cameras(cameras):
    """The parameters of C cameras stacked for :func:`project_stacked`.

    Parameters
    ----------
    cameras : sequence of Camera

    Returns
    -------
    K : (C, 3, 3) float64
    dist : (C, 5) float64
    R : (C, 3, 3) float64
    t : (C, 3) float64
        C may be 0.

    Examples
    --------
    >>> cam = Camera("c", 4, 4, np.eye(3), np.zeros(5), np.eye(3), np.zeros(3))
    >>> [a.shape for a in stack_cameras([cam, cam])]
    [(2, 3, 3), (2, 5), (2, 3, 3), (2, 3)]
    """
    shapes = {"K": (3, 3), "dist": (5,), "R": (3, 3), "t": (3,)}
    return tuple(np.array([getattr(c, name) for c in cameras], dtype=np.float64).reshape(-1, *shape)
                 for name, shape in shapes.items())


def project_stacked(K, dist, R, t, points):
    """:func:`project` through C cameras at once, given as stacked parameters.

    Parameters
    ----------
    K : (C, 3, 3) float64
    dist : (C, 5) float64
    R : (C, 3, 3) float64
    t : (C, 3) float64
    points : (n, 3) float64

    Returns
    -------
    pixels : (C, n, 2) float64
        NaN for points at or behind a camera.
    depth : (C, n) float64

    Examples
    --------
    >>> K = np.array([[[2., 0, 2], [0, 2, 2], [0, 0, 1]]] * 2)
    >>> t = np.array([[0.0, 0, 0], [0.0, 0, 1]])
    >>> uv, z = project_stacked(K, np.zeros((2, 5)), np.stack([np.eye(3)] * 2), t,
    ...                         np.array([[0.5, 0.0, 1.0]]))
    >>> uv[:, 0].tolist(), z[:, 0].tolist()
    ([[3.0, 2.0], [2.5, 2.0]], [1.0, 2.0])
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    xc = points @ np.swapaxes(R, 1, 2) + t[:, None]
    z = xc[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(z > 0, xc[..., 0] / z, np.nan)
        y = np.where(z > 0, xc[..., 1] / z, np.nan)
    if np.any(dist):
        k1, k2, p1, p2, k3 = (dist[:, k, None] for k in range(5))
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    else:
        # No distortion (a synthetic studio's cameras): the polynomial above would give x and y
        # themselves (radial exactly 1, the other terms exact zeros) for a third of the cost
        # of the projection; the hull stage projects every voxel centre of its octree.
        xd, yd = x, y
    u = K[:, 0, 0, None] * xd + K[:, 0, 1, None] * yd + K[:, 0, 2, None]
    v = K[:, 1, 1, None] * yd + K[:, 1, 2, None]
    return np.stack([u, v], axis=-1), z


def save_calibration(path, cameras):
    """Write cameras to a calibration JSON file (atomically)."""
    write_json(path, {"cameras": [
        {"id": c.id, "width": int(c.width), "height": int(c.height), "K": c.K, "dist": c.dist,
         "R": c.R, "t": c.t} for c in cameras]})


def load_calibration(path):
    """Read a calibration JSON file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    cameras : tuple of Camera
        In file order.

    Raises
    ------
    ReebkinError
        Naming the file and camera when a field is missing or malformed.
    """
    path = Path(path)
    entries = read_camera_entries(path, missing="write one as described in camera.py")
    cameras, seen = [], set()
    for i, entry in enumerate(entries):
        cid = str(entry.get("id", f"#{i}"))
        if cid in seen:
            raise ReebkinError(f"{path}: camera id '{cid}' appears twice; make ids unique")
        seen.add(cid)
        cameras.append(camera_from_entry(path, cid, entry))
    return tuple(cameras)


def read_camera_entries(path, *, missing):
    """The ``"cameras"`` list of a calibration JSON file, as parsed.

    Parameters
    ----------
    path : Path
    missing : str
        The fix the error gives when the file does not exist.

    Returns
    -------
    entries : list of dict

    Raises
    ------
    ReebkinError
        Naming the file when it is missing, not JSON, or has no non-empty ``cameras`` list.
    """
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ReebkinError(f"{path}: calibration file not found; {missing}")
    except json.JSONDecodeError as exc:
        raise ReebkinError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}); fix the file")
    entries = data.get("cameras") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise ReebkinError(f"{path}: no 'cameras' list; the file must be {{\"cameras\": [...]}}")
    if not all(isinstance(entry, dict) for entry in entries):
        raise ReebkinError(f"{path}: every entry of 'cameras' must be an object; fix the file")
    return entries


def camera_from_entry(path, cid, entry):
    """One camera from its calibration entry, checked.

    Parameters
    ----------
    path : Path
        The file the entry comes from (named in errors).
    cid : str
        The camera's id.
    entry : dict
        ``K`` (3, 3), ``dist`` (5,) (or (4,) or (0,), zero-padded), ``R`` (3, 3), ``t`` (3,) and
        positive integers ``width`` and ``height``.

    Returns
    -------
    camera : Camera

    Raises
    ------
    ReebkinError
        Naming the file and camera when a field is missing or malformed, R is not a rotation
        (sheared, scaled or a reflection) or a focal length is not positive.
    """
    shapes = {"K": (3, 3), "dist": (5,), "R": (3, 3), "t": (3,)}
    arrays = {}
    for key, shape in shapes.items():
        if key not in entry:
            raise ReebkinError(f"{path}: camera '{cid}' has no '{key}'; add it with shape {shape}")
        try:
            arr = np.asarray(entry[key], dtype=np.float64)
        except (TypeError, ValueError):
            raise ReebkinError(f"{path}: camera '{cid}' field '{key}' is not numeric; fix it")
        if key == "dist" and arr.shape in ((4,), (0,)):
            arr = np.concatenate([arr, np.zeros(5 - arr.size)])
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            raise ReebkinError(f"{path}: camera '{cid}' field '{key}' must be finite with shape {shape}")
        arrays[key] = arr
    for key in ("width", "height"):
        if not isinstance(entry.get(key), int) or entry[key] <= 0:
            raise ReebkinError(f"{path}: camera '{cid}' needs a positive integer '{key}'")
    R, K = arrays["R"], arrays["K"]
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > ROTATION_TOL:
        raise ReebkinError(f"{path}: camera '{cid}' R is not a rotation (|R^T R - I| = {off:.2g}: sheared or "
                           "scaled); give a rotation matrix (re-orthonormalise R, e.g. by its SVD)")
    if np.linalg.det(R) < 0:
        raise ReebkinError(f"{path}: camera '{cid}' R is not a rotation (det -1: a reflection); flip the sign "
                           "of one axis consistently in R and t")
    if not (K[0, 0] > FOCAL_MIN and K[1, 1] > FOCAL_MIN):
        raise ReebkinError(f"{path}: camera '{cid}' K has focal lengths fx = {K[0, 0]:g}, fy = {K[1, 1]:g}; "
                           "set positive focal lengths in pixels")
    return Camera(cid, entry["width"], entry["height"], **arrays)
