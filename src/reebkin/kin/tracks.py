"""Joint and point tracks over the frames: gaps filled, smoothing, constant lengths."""

import numpy as np

__all__ = ['smooth_tracks', 'smooth_observed', 'interp_invalid', 'median_lengths']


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


def smooth_observed(tracks, observed, *, window, order=2):
    """:func:`smooth_tracks` of a track seen only in some frames; the others stay NaN.

    Parameters
    ----------
    tracks : (F, ...) float64
        NaN (or anything) in the frames not observed.
    observed : (F,) bool
    window : int
    order : int

    Returns
    -------
    (F, ...) float64
        Smoothed in the observed frames, NaN in the others. The gaps are
        filled by linear interpolation for the smoothing only; with fewer
        than two observed frames the observed ones are returned unchanged.

    Examples
    --------
    >>> t = 2.0 * np.arange(7.0)[:, None]
    >>> seen = np.array([1, 1, 0, 1, 1, 1, 1], bool)
    >>> (smooth_observed(np.where(seen[:, None], t, np.nan), seen, window=5).ravel().round(6) + 0.0).tolist()
    [0.0, 2.0, nan, 6.0, 8.0, 10.0, 12.0]
    """
    tracks = np.asarray(tracks, dtype=np.float64)
    observed = np.asarray(observed, dtype=bool)
    shape = (len(tracks),) + (1,) * (tracks.ndim - 1)
    if np.count_nonzero(observed) < 2:
        return np.where(observed.reshape(shape), tracks, np.nan)
    filled = interp_invalid(tracks, observed)
    return np.where(observed.reshape(shape), smooth_tracks(filled, window=window, order=order), np.nan)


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
