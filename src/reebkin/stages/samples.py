"""A dataset's frame numbers as the samples of its sequence.

A studio lists its own frame numbers, gaps allowed (``frames: [240, 241, 243]``).
The kinematic stages take those frames as the sequence's consecutive samples:
node velocities (Eq 10), interpolation over frames an interval lacks, temporal
smoothing and every "nearest frame in time" count samples, not frame numbers,
so a gap in the numbering changes nothing but the labels. The stages map the
frame numbers to sample indices ``0..n-1`` before calling :mod:`reebkin.kin`
and map them back when they write a file, so every output keeps the studio's
own numbers.
"""

import dataclasses

import numpy as np

from ..errors import ReebkinError

__all__ = ["FrameSamples"]


@dataclasses.dataclass(frozen=True, eq=False)
class FrameSamples:
    """The frame numbers of a sequence, in order; sample ``i`` is ``frames[i]``.

    Attributes
    ----------
    frames : (n,) int64
        Strictly increasing frame numbers.

    Examples
    --------
    >>> s = FrameSamples.of([243, 240, 241, 241])
    >>> s.frames.tolist(), s.index([240, 243]).tolist(), s.frame([2]).tolist()
    ([240, 241, 243], [0, 2], [243])
    """

    frames: np.ndarray

    @classmethod
    def of(cls, *frame_lists):
        """The samples of every frame in `frame_lists` (sequences of int), sorted, repeats merged."""
        merged = [np.asarray(f, dtype=np.int64).ravel() for f in frame_lists]
        return cls(np.unique(np.concatenate(merged)) if merged else np.zeros(0, np.int64))

    def __len__(self):
        return len(self.frames)

    def index(self, frames, *, where="frames"):
        """Sample index (k,) int64 of each of `frames`.

        Raises
        ------
        ReebkinError
            A frame that is not one of the samples, naming `where` (the file it came from).
        """
        frames = np.asarray(frames, dtype=np.int64).ravel()
        idx = np.searchsorted(self.frames, frames)
        ok = np.zeros(len(frames), dtype=bool)
        inside = idx < len(self.frames)
        ok[inside] = self.frames[idx[inside]] == frames[inside]
        if not ok.all():
            bad = frames[~ok]
            raise ReebkinError(f"{where}: frame(s) {bad[:5].tolist()} are not among the dataset's "
                               f"frames; pass the dataset's whole frame list with --frames")
        return idx.astype(np.int64)

    def frame(self, index):
        """Frame number (k,) int64 of each sample index."""
        return self.frames[np.asarray(index, dtype=np.int64).ravel()]
