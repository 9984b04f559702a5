"""A pinhole camera aimed at a point, for the kin tests that project shapes into views."""

import numpy as np

from reebkin.camera import Camera


def look_at(eye, centre, *, size, focal, principal=None, cid="c"):
    """A square `size` pixel camera at `eye` looking at `centre` (OpenCV axes, det R = +1)."""
    eye, centre = np.asarray(eye, float), np.asarray(centre, float)
    z = (centre - eye) / np.linalg.norm(centre - eye)
    up = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    c = size / 2 if principal is None else principal
    K = np.array([[focal, 0, c], [0, focal, c], [0, 0, 1.0]])
    return Camera(cid, size, size, K, np.zeros(5), R, -R @ eye)
