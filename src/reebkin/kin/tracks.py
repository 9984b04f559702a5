"""Joint and point tracks over the frames: gaps filled, smoothing, constant lengths."""

import numpy as np

__all__ = ['smooth_tracks', 'interp_invalid', 'median_lengths', 'median_pair_distances']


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


def median_pair_distances(positions, groups):
    """Every pair of joints within each group and their median distance over the frames.

    Parameters
    ----------
    positions : (F, J, 3) float64
    groups : sequence of sequence of int
        Joints kept at fixed mutual distances (a rigid group: the pelvis's,
        the thorax's joints).

    Returns
    -------
    list of (int, int, float)
        ``(a, b, d)`` for each pair ``a`` before ``b`` in a group, in order.

    Examples
    --------
    >>> x = np.zeros((3, 3, 3)); x[:, 1, 0] = [1.0, 2.0, 4.0]; x[:, 2, 1] = 1.0
    >>> [(a, b, round(d, 3)) for a, b, d in median_pair_distances(x, [[0, 1, 2]])]
    [(0, 1, 2.0), (0, 2, 1.0), (1, 2, 2.236)]
    """
    pairs = []
    for group in groups:
        group = list(group)
        for i, a in enumerate(group):
            for b in group[i + 1:]:
                d = np.linalg.norm(positions[:, a] - positions[:, b], axis=1)
                pairs.append((a, b, float(np.median(d))))
    return pairs
