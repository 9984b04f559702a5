"""A problem found in a studio: what the pre-flight check reports, one line each."""

import dataclasses

__all__ = ["Problem", "format_table", "SEVERITIES"]

SEVERITIES = ("error", "warning")
_FIELDS = ("severity", "file", "camera", "frame", "problem", "fix")


@dataclasses.dataclass(frozen=True)
class Problem:
    """One problem found in a studio.

    Attributes
    ----------
    severity : {"error", "warning"}
        An error means a run cannot succeed.
    file : str
        The file it comes from ("" when none).
    camera : str
        The camera id ("" when it concerns no one camera).
    frame : int or None
        The frame (None when it concerns no one frame).
    message : str
        What is wrong.
    fix : str
        What to do.

    Examples
    --------
    >>> p = Problem("error", "calibration.json", "c01", None, "K has fx = 0", "set the focal length")
    >>> p.line()
    "calibration.json: camera 'c01': K has fx = 0; set the focal length"
    """

    severity: str
    file: str
    camera: str
    frame: int | None
    message: str
    fix: str

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity must be one of {SEVERITIES}, got {self.severity!r}")

    def line(self):
        """The problem as one line: file, camera, frame, message; fix."""
        where = [self.file] if self.file else []
        if self.camera:
            where.append(f"camera '{self.camera}'")
        if self.frame is not None:
            where.append(f"frame {self.frame}")
        return ": ".join(where + [f"{self.message}; {self.fix}"])

    @classmethod
    def error(cls, file, camera, frame, message, fix):
        """An error (a run cannot succeed); None file or camera become ""."""
        return cls("error", str(file or ""), str(camera or ""), frame, message, fix)

    @classmethod
    def warning(cls, file, camera, frame, message, fix):
        """A warning (the run survives it); None file or camera become ""."""
        return cls("warning", str(file or ""), str(camera or ""), frame, message, fix)


def format_table(problems):
    """The problems as one aligned text table (severity, file, camera, frame, problem, fix).

    Examples
    --------
    >>> print(format_table([Problem("warning", "a.png", "c0", 3, "all white", "check it")]))
    severity  file   camera  frame  problem    fix
    warning   a.png  c0      3      all white  check it
    """
    rows = [_FIELDS] + [(p.severity, p.file, p.camera, "" if p.frame is None else str(p.frame),
                         p.message, p.fix) for p in problems]
    widths = [max(len(r[i]) for r in rows) for i in range(len(_FIELDS))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)
