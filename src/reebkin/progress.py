"""Progress of a per-frame stage: a log line per frame, a live ``frame k/n`` line on a terminal.

Every per-frame stage (silhouettes, hull, mesh, reeb, the baselines) reports through one
:class:`FrameProgress`: each frame's line names the frame, its place in the job (``3/20``) and
what the frame gave (voxels, vertices, nodes); the last line sums the job up. The workflow's
rules send a stage's stderr to its log, so these are plain log lines there; when stderr is a
terminal (a stage run by hand) a status line ``hull: frame 3/20, 0.41 s per frame, 7 s left`` is
kept below the log lines and rewritten in place.
"""

import logging
import sys
import time

__all__ = ["FrameProgress"]

# Erase the terminal line the cursor is on (carriage return, then ANSI "erase in line").
_CLEAR = "\r\033[K"


class FrameProgress:
    """Counts the frames of one stage job and reports each one.

    Parameters
    ----------
    stage : str
        What is counted, as shown (``"hull"``, ``"camera 'c03'"``).
    total : int
        Frames the job processes.
    logger : logging.Logger
        Where the frame and summary lines go.
    stream : file, optional
        Where the live status line goes when it is a terminal (default ``sys.stderr``).

    Examples
    --------
    >>> import io, logging
    >>> progress = FrameProgress("hull", 2, logger=logging.getLogger("doc"), stream=io.StringIO())
    >>> progress.frame(7, "%d voxels", 120)
    >>> progress.frame(8, "%d voxels", 130)
    >>> progress.done("%d voxels in all", 250)
    >>> progress.count
    2
    """

    def __init__(self, stage, total, *, logger, stream=None):
        self.stage = stage
        self.total = int(total)
        self.count = 0
        self._log = logger
        self._stream = sys.stderr if stream is None else stream
        self._live = _is_terminal(self._stream)
        self._shown = False
        self._start = time.perf_counter()
        self._last = self._start
        # Any module's log line (a stage's library logs too) first erases the status line.
        self._filter = _ClearFirst(self)
        self._handlers = list(logging.getLogger().handlers) if self._live else []
        for handler in self._handlers:
            handler.addFilter(self._filter)

    def frame(self, frame, message, *args):
        """Report one finished frame: `message % args` says what it gave."""
        now = time.perf_counter()
        self.count += 1
        self._clear()
        self._log.info("frame %d (%d/%d): " + message + ", %.3f s", frame, self.count, self.total,
                       *args, now - self._last)
        self._last = now
        if self._live:
            per = (now - self._start) / self.count
            left = per * max(self.total - self.count, 0)
            self._stream.write(f"{self.stage}: frame {self.count}/{self.total}, {per:.2f} s per frame, "
                               f"{left:.0f} s left")
            self._stream.flush()
            self._shown = True

    def done(self, message, *args):
        """The job's summary line: frames, time, and `message % args`."""
        self._clear()
        for handler in self._handlers:
            handler.removeFilter(self._filter)
        self._handlers = []
        seconds = time.perf_counter() - self._start
        self._log.info("%s: %d/%d frames in %.1f s (%.3f s per frame); " + message, self.stage,
                       self.count, self.total, seconds, seconds / max(self.count, 1), *args)

    def _clear(self):
        if self._shown:
            self._stream.write(_CLEAR)
            self._stream.flush()
            self._shown = False


class _ClearFirst(logging.Filter):
    """Handler filter: erase the live status line before the record is written."""

    def __init__(self, progress):
        super().__init__()
        self._progress = progress

    def filter(self, record):
        self._progress._clear()
        return True


def _is_terminal(stream):
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
