"""The virtual studio: calibrated pinhole cameras on rings around the capture volume.

Sec 3.2 of the paper shoots the CG scene with 15 virtual cameras
circumnavigating the subject. Here they stand on horizontal rings at several
heights, staggered in azimuth so that no two share a vertical plane, and all
look at the centre of the capture volume. The focal length of each camera is
chosen so that the whole volume projects inside its image with a margin.
"""

import numpy as np

from ..camera import Camera, project
from ..errors import ReebkinError

__all__ = ["look_at", "ring_positions", "fit_focal", "make_studio"]

_UP = np.array([0.0, 1.0, 0.0])
_MIN_CLEARANCE = 0.5   # metres between a camera and the capture volume


def look_at(centre, target):
    """World-to-camera rotation and translation of a camera at `centre` looking at `target`.

    Parameters
    ----------
    centre, target : (3,) float64
        World points, metres (Y up).

    Returns
    -------
    R : (3, 3) float64
        Rows are the camera x (right), y (down) and z (forward) axes in the world.
    t : (3,) float64
        ``t = -R @ centre``.

    Examples
    --------
    >>> R, t = look_at(np.array([0., 1., 5.]), np.array([0., 1., 0.]))
    >>> np.round(R @ (np.array([0., 1., 0.]) - np.array([0., 1., 5.])), 6)
    array([0., 0., 5.])
    """
    centre = np.asarray(centre, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - centre
    z = z / np.linalg.norm(z)
    x = np.cross(z, _UP)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the viewing direction is vertical; the camera roll is undefined")
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ centre


def ring_positions(n_cameras, *, heights, radius, centre):
    """Camera centres on horizontal rings, staggered in azimuth.

    Parameters
    ----------
    n_cameras : int
        Split as evenly as possible over the rings (the lower rings take the remainder).
    heights : tuple of float
        Ring heights above the floor (y), metres.
    radius : float
        Ring radius, metres.
    centre : (3,) float64
        The rings are centred on ``centre[0], centre[2]``.

    Returns
    -------
    positions : (n_cameras, 3) float64

    Examples
    --------
    >>> p = ring_positions(15, heights=(0.5, 1.5, 2.5), radius=4.0, centre=np.zeros(3))
    >>> p.shape, np.unique(np.round(p[:, 1], 3)).tolist()
    ((15, 3), [0.5, 1.5, 2.5])
    """
    heights = tuple(heights)
    if n_cameras < 1 or not heights:
        raise ValueError("need at least one camera and one ring height")
    per_ring = [n_cameras // len(heights) + (i < n_cameras % len(heights)) for i in range(len(heights))]
    out = []
    for ring, (h, n) in enumerate(zip(heights, per_ring)):
        if n == 0:
            continue
        # Offsetting each ring by a fraction of its spacing avoids vertical camera pairs.
        phase = 2 * np.pi * ring / (n * len(heights))
        az = phase + 2 * np.pi * np.arange(n) / n
        out.append(np.stack([centre[0] + radius * np.cos(az), np.full(n, h), centre[2] + radius * np.sin(az)], axis=1))
    return np.concatenate(out)


def fit_focal(R, t, width, height, corners, *, margin):
    """The largest focal length (pixels) that keeps `corners` inside the image.

    Parameters
    ----------
    R : (3, 3) float64
    t : (3,) float64
    width, height : int
    corners : (k, 3) float64
        World points that must be visible (e.g. the 8 corners of the volume).
    margin : float
        Fraction of the half image kept free at each border, in [0, 1).

    Returns
    -------
    float
        ``fx = fy``, principal point at the image centre.

    Examples
    --------
    >>> R, t = np.eye(3), np.array([0., 0., 2.])
    >>> fit_focal(R, t, 100, 100, np.array([[1., 0., 0.]]), margin=0.0)
    100.0
    """
    xc = np.asarray(corners, dtype=np.float64) @ R.T + t
    if np.any(xc[:, 2] <= 0):
        raise ValueError("fit_focal: a corner is behind the camera")
    fx = 0.5 * width * (1 - margin) / np.maximum(np.abs(xc[:, 0] / xc[:, 2]), 1e-12)
    fy = 0.5 * height * (1 - margin) / np.maximum(np.abs(xc[:, 1] / xc[:, 2]), 1e-12)
    return float(min(fx.min(), fy.min()))


def make_studio(volume_lo, volume_hi, *, n_cameras, heights, radius, width, height, fov_deg,
                margin, k1):
    """The camera ring around a capture volume.

    Parameters
    ----------
    volume_lo, volume_hi : (3,) float64
        Opposite corners of the capture volume (everything the subject reaches), metres.
    n_cameras : int
    heights : tuple of float
        Ring heights, metres.
    radius : float
        Ring radius, metres, around the volume centre.
    width, height : int
        Image size, pixels.
    fov_deg : float or None
        Horizontal field of view of every camera; None fits each camera's
        focal length to the volume with `margin`.
    margin : float
        Image border fraction kept free when fitting the focal length.
    k1 : float
        Radial distortion of every camera (0 = ideal pinhole).

    Returns
    -------
    cameras : tuple of Camera
        Ids ``c00, c01, ...``.

    Raises
    ------
    ReebkinError
        If a camera would stand inside or too near the capture volume, or
        the volume does not fit a fixed `fov_deg`.

    Examples
    --------
    >>> cams = make_studio(np.array([-1., 0, -0.5]), np.array([1., 1.8, 0.5]), n_cameras=3,
    ...                    heights=(1.5,), radius=4.0, width=64, height=48, fov_deg=None,
    ...                    margin=0.1, k1=0.0)
    >>> [c.id for c in cams]
    ['c00', 'c01', 'c02']
    """
    lo, hi = np.asarray(volume_lo, dtype=np.float64), np.asarray(volume_hi, dtype=np.float64)
    centre = 0.5 * (lo + hi)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    reach = float(np.hypot(*(0.5 * (hi - lo))[[0, 2]]))
    if radius < reach + _MIN_CLEARANCE:
        raise ReebkinError(f"synth params: ring_radius {radius:g} m is inside the capture volume "
                           f"(needs >= {reach + _MIN_CLEARANCE:.2f} m); increase 'ring_radius'")
    cameras = []
    for i, c in enumerate(ring_positions(n_cameras, heights=heights, radius=radius, centre=centre)):
        R, t = look_at(c, centre)
        if fov_deg is None:
            f = fit_focal(R, t, width, height, corners, margin=margin)
        else:
            f = 0.5 * width / np.tan(0.5 * np.radians(fov_deg))
        K = np.array([[f, 0, 0.5 * (width - 1)], [0, f, 0.5 * (height - 1)], [0, 0, 1.0]])
        cam = Camera(f"c{i:02d}", int(width), int(height), K, np.array([k1, 0, 0, 0, 0.0]), R, t)
        if fov_deg is not None:
            uv, _ = project(cam, corners)
            if not np.all((uv >= 0) & (uv <= [width - 1, height - 1])):
                raise ReebkinError(f"synth params: fov_deg {fov_deg:g} does not show the whole capture "
                                   f"volume in camera {cam.id}; increase 'fov_deg' or set it to null")
        cameras.append(cam)
    return tuple(cameras)
