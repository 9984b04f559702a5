"""``reebkin cluster``: piecewise kinematic structure of one fitting interval (Sec 2.5)."""

import dataclasses
import logging
import time
import zipfile

import numpy as np

from ..cli import json_arg
from ..errors import ReebkinError
from ..params import from_mapping

__all__ = ["add_arguments", "run", "load_fit"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--fit", required=True, help=".fit.npz written by 'reebkin fit'")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of ClusterParams")
    parser.add_argument("--output", required=True, help="output .kin.json")


def load_fit(path):
    """Frames (T,) int64, positions (T,n,3) float64, edges (e,2) int64, model frame and samples of a fit.

    The samples (T,) int64 are the frames' indices in the dataset's frame list
    (:mod:`reebkin.stages.samples`); a fit written without them counts its frame numbers.
    Raises ReebkinError naming the file when it is missing or malformed.
    """
    try:
        with np.load(path) as npz:
            frames = np.asarray(npz["frames"], dtype=np.int64).ravel()
            positions = np.asarray(npz["positions"], dtype=np.float64)
            edges = np.asarray(npz["edges"], dtype=np.int64).reshape(-1, 2)
            model = int(npz["model_frame"]) if "model_frame" in npz.files else -1
            samples = (np.asarray(npz["samples"], dtype=np.int64).ravel() if "samples" in npz.files
                       else frames.copy())
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ReebkinError(f"{path}: not a readable .fit.npz ({exc}); re-run 'reebkin fit'")
    if samples.shape != frames.shape:
        raise ReebkinError(f"{path}: {len(samples)} samples for {len(frames)} frames; re-run 'reebkin fit'")
    return frames, positions, edges, model, samples


def run(args):
    """Cluster the fit's nodes and write the .kin.json (under the fit's frame numbers)."""
    # Here, not at the top: the segments and integrate stages import this module for load_fit
    # alone, and kin.cluster brings scipy.sparse (0.2 s of each segments job's start).
    from ..kin.cluster import ClusterParams, piecewise_structure, save_structure

    start = time.perf_counter()
    params = from_mapping(ClusterParams, args.params, where="config key 'cluster'")
    frames, positions, edges, model, samples = load_fit(args.fit)
    try:
        # Velocities (Eq 10) per sample: a gap in the studio's numbering is one step.
        structure = piecewise_structure(samples, positions, edges, params=params)
    except ReebkinError as exc:
        raise ReebkinError(f"{args.fit}: {exc}") from None
    structure = dataclasses.replace(structure, frames=frames.copy())
    save_structure(args.output, structure,
                   extra={"model_frame": model, "fit": str(args.fit),
                          "params": dataclasses.asdict(params)})
    log.info("cluster %s: %d frames, %d nodes -> %d segments, %d joints, %.2f s", args.fit,
             len(frames), positions.shape[1], int(structure.node_segment.max()) + 1,
             len(structure.joint_names), time.perf_counter() - start)
