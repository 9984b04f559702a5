"""``reebkin check``: pre-flight check of a studio or dataset directory.

Prints one aligned table of problems (severity, file, camera, frame, problem, fix), logs each one
(warnings too), optionally writes the table as TSV, and fails with exit status 2 when any problem
is an error, so that the workflow's first rule stops a run that cannot succeed.
"""

import logging
import sys
import time
from pathlib import Path

from ..atomic import write_text
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..studio.check import check_studio
from ..studio.problem import format_table

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("directory", type=Path, nargs="?", help="studio or dataset directory")
    parser.add_argument("--dataset", type=Path, default=None, help="the directory, as the stages name it")
    parser.add_argument("--manifest", "--studio-manifest", dest="studio_manifest", type=Path, default=None,
                        help="manifest file (default DIR/dataset.yaml, else DIR/dataset.json)")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="check only these frames of the manifest, e.g. 0-9,12 (default all)")
    parser.add_argument("--hull", type=json_arg, default={},
                        help="JSON object of the config section 'hull' (bounds, missing_silhouette)")
    parser.add_argument("--report", type=Path, default=None,
                        help="also write the problems as TSV (written even when there are none)")


def run(args):
    """Check the directory; raise a one-line ReebkinError naming the first error."""
    start = time.perf_counter()
    directory = args.directory or args.dataset
    if directory is None:
        raise ReebkinError("reebkin check: no directory; give the studio's directory, e.g. reebkin check DIR")
    args.directory = directory
    bounds = args.hull.get("bounds")
    empty_is_error = (args.hull.get("missing_silhouette") or "error") == "error"
    problems = check_studio(directory, manifest=args.studio_manifest, frames=args.frames, bounds=bounds,
                            empty_is_error=empty_is_error)
    errors = [p for p in problems if p.severity == "error"]
    for p in problems:
        (log.error if p.severity == "error" else log.warning)("%s", p.line())
    if problems:
        print(format_table(problems), file=sys.stdout)
    else:
        print(f"{args.directory}: no problems", file=sys.stdout)
    if args.report is not None:
        rows = ["severity\tfile\tcamera\tframe\tproblem\tfix"] + [
            "\t".join([p.severity, p.file, p.camera, "" if p.frame is None else str(p.frame), p.message, p.fix])
            for p in problems]
        write_text(args.report, "\n".join(rows) + "\n")
    log.info("%s: %d errors, %d warnings, %.2f s", args.directory, len(errors), len(problems) - len(errors),
             time.perf_counter() - start)
    if errors:
        more = f" (and {len(errors) - 1} more errors, listed above)" if len(errors) > 1 else ""
        raise ReebkinError(errors[0].line() + more)
