"""The ``reebkin`` command line: one subcommand per pipeline stage.

The Snakemake rules call these. Each subcommand lives in
``reebkin.stages.<name>`` (``add_arguments(parser)`` and ``run(args)``) and is
imported only when it runs, so that a job pays only for the libraries its own
stage needs.
"""

import argparse
import importlib
import json
import logging
import os
import sys

from .errors import ReebkinError

__all__ = ["main", "parse_frames", "json_arg", "write_manifest"]

# name -> (module, one-line help). Modules are imported lazily.
_COMMANDS = {
    "check": ("reebkin.stages.check", "check a studio or dataset directory before a run (exit 2 on errors)"),
    "synth": ("reebkin.stages.synth", "synthesise a dataset (mocap -> CG body -> 15 rendered videos)"),
    "silhouettes": ("reebkin.stages.silhouettes", "background subtraction of one camera's video"),
    "hull": ("reebkin.stages.hull", "visual hull of frames by coarse-to-fine carving"),
    "mesh": ("reebkin.stages.mesh", "marching-cubes surface of hull frames"),
    "reeb": ("reebkin.stages.reeb", "geodesic mu and multiresolution Reeb graph of mesh frames"),
    "picture": ("reebkin.stages.picture", "picture of a mesh coloured by mu with its Reeb graph (Fig 4/5)"),
    "select": ("reebkin.stages.select", "initial models and fitting intervals (checkpoint)"),
    "fit": ("reebkin.stages.fit", "deform an initial model over its fitting interval"),
    "segments": ("reebkin.stages.segments", "picture of one interval's nodes coloured by rigid segment (Fig 2)"),
    "cluster": ("reebkin.stages.cluster", "piecewise kinematic structure of one interval"),
    "integrate": ("reebkin.stages.integrate", "integrate the piecewise structures; joints and BVH"),
    "baseline": ("reebkin.stages.baseline", "per-frame baselines: cylinder model, kimimaro skeleton"),
    "evaluate": ("reebkin.stages.evaluate", "Edist, Vdist and companions against motion capture"),
    "figures": ("reebkin.stages.figures", "figures of the report"),
    "quality": ("reebkin.stages.quality", "criteria without ground truth: silhouettes, hull, bones, jitter, swaps"),
    "overlay": ("reebkin.stages.overlay", "a structure over its hull and silhouettes: figure and animation"),
    "gather": ("reebkin.stages.gather", "gather tables across datasets, sweeps and benchmarks"),
    "config": ("reebkin.stages.config", "write the config schema or config/README.md from the parameters"),
}


def parse_frames(text):
    """Parse a frame list such as ``"0-3,7,9-10"``.

    Examples
    --------
    >>> parse_frames("0-3,7,9-10")
    [0, 1, 2, 3, 7, 9, 10]
    """
    frames = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = part.split("-")
                frames.extend(range(int(lo), int(hi) + 1))
            else:
                frames.append(int(part))
        except ValueError:
            raise argparse.ArgumentTypeError(f"bad frame list {text!r}; use e.g. 0-9,12")
    return frames


def json_arg(text):
    """Parse a JSON command-line argument (stage parameters)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc.msg}): {text[:60]!r}")


def _build_parser(argv):
    parser = argparse.ArgumentParser(prog="reebkin", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = next((a for a in argv if a in _COMMANDS), None)
    modules = {}
    for name, (modname, help_) in _COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == wanted:
            modules[name] = importlib.import_module(modname)
            modules[name].add_arguments(p)
            # A stage may own --manifest for another meaning (check: the studio's manifest file).
            if "--manifest" not in p._option_string_actions:
                p.add_argument("--manifest", help="after success, write a TSV listing the per-frame "
                               "files written (what a Snakemake rule declares as its output)")
    return parser, modules


def write_manifest(path, args, *, keys=("output",)):
    """List the per-frame files a stage wrote, one row per frame and kind.

    The files named by the ``{frame}`` patterns of the arguments `keys` (a stage module
    names its own in ``MANIFEST_KEYS``; default ``--output``) are listed with their size; a
    missing one is an error, so a manifest exists only when every frame's file does.
    """
    import glob
    import re

    from .atomic import write_text

    rows = []
    patterns = [(k, getattr(args, k)) for k in keys
                if isinstance(getattr(args, k, None), str) and "{frame}" in getattr(args, k)]
    for key, pattern in patterns:
        if getattr(args, "frames", None):
            files = [(f, pattern.format(frame=f"{f:06d}")) for f in args.frames]
        else:
            regex = re.compile(re.escape(pattern).replace(re.escape("{frame}"), r"(\d{6})") + "$")
            files = sorted((int(m.group(1)), m.group(0)) for m in
                           (regex.match(g) for g in glob.glob(pattern.replace("{frame}", "[0-9]" * 6))) if m)
        for frame, file in files:
            try:
                size = os.path.getsize(file)
            except OSError:
                raise ReebkinError(f"frame {frame}: {key} file {file} was not written; see the log")
            rows.append(f"{frame}\t{key}\t{file}\t{size}")
    write_text(path, "frame\tkind\tpath\tbytes\n" + "".join(r + "\n" for r in rows))


def main(argv=None):
    """Entry point of the ``reebkin`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser, modules = _build_parser(argv)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s", stream=sys.stderr)
    try:
        modules[args.command].run(args)
        if getattr(args, "manifest", None):
            write_manifest(args.manifest, args,
                           keys=getattr(modules[args.command], "MANIFEST_KEYS", ("output",)))
    except ReebkinError as exc:
        print(f"reebkin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
