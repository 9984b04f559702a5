"""Surface points of analytic shapes (tests of reebkin.kin.sidearm and the chains' surface arms)."""

import numpy as np


def cylinder_points(a, b, radius, *, step=0.01, n_around=24):
    """Surface points of a cylinder from a to b."""
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length
    e1 = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    t = np.arange(0.0, length + 1e-9, step)
    ang = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)
    ring = radius * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
    return (a + t[:, None, None] * u + ring[None]).reshape(-1, 3)


def box_points(lo, hi, step=0.02):
    """Surface points of an axis-aligned box."""
    axes = [np.arange(l, h + 1e-9, step) for l, h in zip(lo, hi)]
    pts = []
    for k in range(3):
        others = [axes[i] for i in range(3) if i != k]
        g = np.stack(np.meshgrid(*others, indexing="ij"), -1).reshape(-1, 2)
        for v in (lo[k], hi[k]):
            p = np.insert(g, k, v, axis=1)
            pts.append(p)
    return np.vstack(pts)
