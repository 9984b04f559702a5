"""``reebkin reeb``: geodesic mu and multiresolution Reeb graph of mesh frames (paper Sec 2.1 step 3)."""

import dataclasses
import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..mesh.plyio import read_ply
from ..params import from_mapping
from ..progress import FrameProgress
from ..reeb.geodesic import GeodesicIntegral, GeodesicParams, normalize_mu
from ..reeb.graph import ReebParams, build_reeb_graph, save_reeb_graph, topology

__all__ = ["add_arguments", "run", "MANIFEST_KEYS"]

# The per-frame files this stage writes (listed in its --manifest).
MANIFEST_KEYS = ("output", "mu")

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--mesh", required=True, help="mesh .ply path pattern with {frame} (6 digits)")
    parser.add_argument("--frames", required=True, type=parse_frames, help="frame list, e.g. 0-9,12")
    parser.add_argument("--geodesic", type=json_arg, default={}, help="JSON object of GeodesicParams")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of ReebParams")
    parser.add_argument("--mu", required=True, help="output mu_n .npy path pattern with {frame}")
    parser.add_argument("--output", required=True, help="output Reeb graph .json path pattern with {frame}")


def run(args):
    """Compute mu_n (Eq 1, normalised) and the Reeb graph of each frame; write both."""
    geo = from_mapping(GeodesicParams, args.geodesic, where="config key 'geodesic'")
    params = from_mapping(ReebParams, args.params, where="config key 'reeb'")
    progress = FrameProgress("reeb", len(args.frames), logger=log)
    nodes = []
    for frame in args.frames:
        tag = f"{frame:06d}"
        path = args.mesh.format(frame=tag)
        if not Path(path).exists():
            raise ReebkinError(f"{path}: mesh of frame {frame} not found; run 'reebkin mesh' first")
        vertices, faces = read_ply(path)
        if len(faces) == 0:
            raise ReebkinError(f"{path}: mesh of frame {frame} has no faces; check the hull of this frame")
        where = f"{path} (frame {frame})"
        mu = GeodesicIntegral(vertices, faces, **dataclasses.asdict(geo), where=where).compute()
        mu_n = normalize_mu(mu)
        graph = build_reeb_graph(vertices, faces, mu_n, params=params, frame=frame)
        with atomic_path(args.mu.format(frame=tag)) as tmp:
            np.save(tmp, mu_n)
        save_reeb_graph(args.output.format(frame=tag), graph)
        t = topology(graph.levels[-1])
        nodes.append(graph.levels[-1].n_nodes)
        progress.frame(frame, "%d vertices, %d nodes at R=%d, %d end-points, branches %s, %d loops",
                       len(vertices), nodes[-1], params.resolution, t.n_end, list(t.branch_degrees),
                       t.n_loops)
    progress.done("%d-%d nodes at R=%d", min(nodes, default=0), max(nodes, default=0),
                  params.resolution)
