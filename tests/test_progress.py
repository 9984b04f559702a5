"""Tests of reebkin.progress: per-frame log lines, the summary, the live line on a terminal."""

import io
import logging

import pytest

from reebkin.progress import FrameProgress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _run(stream, frames, caplog):
    log = logging.getLogger("test_progress")
    with caplog.at_level(logging.INFO, logger="test_progress"):
        progress = FrameProgress("hull", len(frames), logger=log, stream=stream)
        for f in frames:
            progress.frame(f, "%d voxels", 10 * f)
        progress.done("%d voxels in all", 10 * sum(frames))
    return progress, [r.getMessage() for r in caplog.records]


@pytest.mark.parametrize("frames", [[], [4], [4, 5, 9]])
def test_one_line_per_frame_and_a_summary(frames, caplog):
    stream = io.StringIO()
    progress, lines = _run(stream, frames, caplog)
    assert progress.count == len(frames)
    assert len(lines) == len(frames) + 1
    for k, (f, line) in enumerate(zip(frames, lines), start=1):
        assert line.startswith(f"frame {f} ({k}/{len(frames)}): {10 * f} voxels, ")
        assert line.endswith(" s")
    assert lines[-1].startswith(f"hull: {len(frames)}/{len(frames)} frames in ")
    assert lines[-1].endswith(f"; {10 * sum(frames)} voxels in all")
    # Not a terminal (a rule's log file): nothing but the log lines.
    assert stream.getvalue() == ""


def test_terminal_gets_a_live_line_rewritten_in_place(caplog):
    stream = _Terminal()
    _, lines = _run(stream, [0, 1], caplog)
    text = stream.getvalue()
    assert "hull: frame 1/2, " in text and "hull: frame 2/2, " in text and "s left" in text
    # Cleared before each log line and before the summary: the terminal is left clean.
    assert text.endswith("\r\033[K")
    assert "\n" not in text
    assert len(lines) == 3


def test_stream_without_isatty_is_not_a_terminal(caplog):
    class Closed(io.StringIO):
        def isatty(self):
            raise ValueError("closed")

    stream = Closed()
    _run(stream, [1], caplog)
    assert stream.getvalue() == ""


def test_other_modules_log_lines_erase_the_live_line_first():
    stream = _Terminal()
    handler = logging.StreamHandler(stream)
    handler.setFormatter(logging.Formatter("%(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    old = root.level
    root.setLevel(logging.INFO)
    try:
        progress = FrameProgress("mesh", 2, logger=logging.getLogger("test_progress"), stream=stream)
        progress.frame(0, "%d vertices", 5)
        logging.getLogger("test_progress.other").info("a library line")
        progress.frame(1, "%d vertices", 6)
        progress.done("done")
    finally:
        root.removeHandler(handler)
        root.setLevel(old)
    text = stream.getvalue()
    assert "s left\r\033[Ka library line\n" in text
    # The filter is gone with the job: a later line is written as is.
    assert not handler.filters
