"""Residual transforms for :func:`scipy.optimize.least_squares`: a soft-L1 loss as residuals,
and a problem's residuals compressed to its least-squares model (:mod:`reebkin.kin.shapefit`)."""

import numpy as np

__all__ = ["soft_l1", "soft_l1_jacobian", "compress_residuals"]


def soft_l1(r, scale):
    """Residuals whose squares are the soft-L1 loss ``2 f^2 (sqrt(1 + (r/f)^2) - 1)``."""
    u = r / scale
    return scale * np.sign(u) * np.sqrt(2.0 * (np.sqrt(1.0 + u * u) - 1.0))


def soft_l1_jacobian(r, jac, scale):
    """The Jacobian of :func:`soft_l1`'s residuals from the raw residuals' `jac`."""
    u = r / scale
    s = np.sqrt(1.0 + u * u)
    root = np.sqrt(2.0 * (s - 1.0))
    # d r~/d r = |u| / (s sqrt(2 (s - 1))), which tends to 1 at u = 0.
    small = np.abs(u) < 1e-6
    gain = np.where(small, 1.0, np.abs(u) / (s * np.where(small, 1.0, root)))
    return gain[:, None] * jac


def compress_residuals(res, jac):
    """Residuals (P+1,) and a Jacobian (P+1, P) with the least-squares model of `res`, `jac`.

    Parameters
    ----------
    res : (k,) float64
        Residuals (the ones that are zero with a zero row of `jac` may be left out).
    jac : (k, P) float64

    Returns
    -------
    res : (P + 1,) float64
    jac : (P + 1, P) float64
        ``jac.T @ jac``, ``jac.T @ res`` and ``res @ res`` equal the input's.

    Notes
    -----
    With ``jac = Q R`` (the reduced QR decomposition) the residuals become
    ``Q^T res``, padded with zeros to P, and the norm of the part of `res`
    that ``Q`` does not span; the Jacobian becomes ``R``, padded with zero rows.
    The trust-region steps, the cost, the gradient and the column scales of a
    least-squares solver depend on these alone, so the steps are those of the
    full problem while the solver's SVD is of a (P+1) x P matrix.

    Examples
    --------
    >>> r, j = np.array([1.0, 2.0, 2.0]), np.array([[1.0], [0.0], [0.0]])
    >>> rc, jc = compress_residuals(r, j)
    >>> j0 = jc[:, 0]
    >>> rc.shape, jc.shape, [round(float(v), 9) for v in (rc @ rc, rc @ j0, j0 @ j0)]
    ((2,), (2, 1), [9.0, 1.0, 1.0])
    """
    n = jac.shape[1]
    q, r = np.linalg.qr(jac)
    proj = q.T @ res
    out = np.zeros(n + 1)
    out[:len(proj)] = proj
    out[n] = np.linalg.norm(res - q @ proj)
    jc = np.zeros((n + 1, n))
    jc[:len(r)] = r
    return out, jc
