"""Joint and point tracks over the frames: gaps filled, smoothing, constant lengths."""

import numpy as np

__all__ = ['smooth_tracks', 'interp_invalid', 'median_lengths']


def smooth_tracks(tracks, *, window, order=2):
    """Savitzky-Golay smoothing of tracks over frames (axis 0).

    Parameters
    ----------
    tracks : (F, ...) float64
    window : int
        Odd number of frames; < 3 (or more than F) returns a copy.
    order : int

    Returns
    -------
    (F, ...) float64

    Examples
    --------
    >>> t = np.arange(7.0)[:, None] ** 2
    >>> np.allclose(smooth_tracks(t, window=5), t)
    True
    """
    from scipy.signal import savgol_filter

    tracks = np.asarray(tracks, dtype=np.float64)
    window = int(window) - (1 - int(window) % 2)
    if window < 3 or window > len(tracks) or order >= window:
        return tracks.copy()
    return savgol_filter(tracks, window, order, axis=0, mode="interp")


def interp_invalid(x, valid):
    """Fill the rows of invalid frames by linear interpolation over frame index."""
    if np.all(valid):
        return x
    idx = np.arange(len(x))
    flat = x.reshape(len(x), -1).copy()
    for c in range(flat.shape[1]):
        flat[~valid, c] = np.interp(idx[~valid], idx[valid], flat[valid, c])
    return flat.reshape(x.shape)


def median_lengths(positions, parents):
    """(J,) median link length to each joint's parent over the frames (0 for the root)."""
    out = np.zeros(len(parents))
    for j in np.flatnonzero(parents >= 0):
        out[j] = float(np.median(np.linalg.norm(positions[:, j] - positions[:, parents[j]],
                                                axis=1)))
    return out
