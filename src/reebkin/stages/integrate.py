"""``reebkin integrate``: one kinematic structure from the piecewise ones; joints and BVH (Sec 2.5).

The structure is found in the internal frame (Y up, metres); the joints
table and the BVH are written in the studio's own axes (``--dataset``), the
table in millimetres. The frames are the sequence's consecutive samples
(:mod:`reebkin.stages.samples`): integration runs on sample indices, and the
outputs carry the studio's frame numbers.
"""

import collections.abc
import dataclasses
import logging
import time

from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..kin.integrate import (IntegrateParams, export_bvh, integrate_structures,
                             write_joints_table, write_structure_json)
from ..kin.piecewise import load_structure
from ..params import from_mapping
from .cluster import load_fit
from .samples import FrameSamples
from .silhouettes import add_studio_arguments, studio_of

__all__ = ["add_arguments", "run"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--kin", nargs="+", required=True,
                        help=".kin.json files of 'reebkin cluster', in interval order")
    parser.add_argument("--fits", nargs="+", required=True,
                        help=".fit.npz files of 'reebkin fit', same order as --kin")
    parser.add_argument("--graphs", default=None,
                        help="Reeb graph JSON path pattern with {frame}; read only with "
                             "integrate.snap or integrate.method 'chains' (the fits already "
                             "carry the deformed graphs)")
    parser.add_argument("--hulls", default=None,
                        help="visual hull npz path pattern with {frame}; read only with "
                             "integrate.chain_pose_fit 'volume'")
    parser.add_argument("--silhouettes", default=None,
                        help="silhouette path pattern with {camera} and {frame} (those the hull "
                             "was carved from; default: the studio's own silhouettes, if it has "
                             "them); read only with integrate.chain_pose_fit 'volume'")
    parser.add_argument("--frames", type=parse_frames, required=True, help="all frames, e.g. 0-79")
    parser.add_argument("--workers", type=int, default=1,
                        help="processes for the per-frame fits, onto the branches and into the "
                             "volume (the job's threads; the result does not depend on it)")
    parser.add_argument("--fps", type=float, default=None,
                        help="frame rate written to the BVH (default: the studio manifest's fps)")
    add_studio_arguments(parser, required=False)
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of IntegrateParams")
    parser.add_argument("--structure", required=True, help="output kinematic_structure.json")
    parser.add_argument("--joints", required=True, help="output joints.parquet")
    parser.add_argument("--bvh", required=True, help="output skeleton.bvh")


def _own_graphs(pattern, fit_path, frames, level=None):
    """Each frame's Reeb graph (node centroids, edges, area shares) at `level` (default: the fits')."""
    import numpy as np

    from ..reeb.graph import load_reeb_graph

    if not pattern:
        raise ReebkinError("integrate.snap and integrate.method 'chains' need --graphs (the reeb "
                           "stage's {frame} pattern)")
    if level is None:
        with np.load(fit_path) as npz:
            if "level" not in npz.files:
                raise ReebkinError(f"{fit_path}: no 'level' in the fit; re-run 'reebkin fit'")
            level = int(npz["level"])
    out = []
    for f in frames:
        levels = load_reeb_graph(pattern.format(frame=f"{f:06d}")).levels
        lv = levels[min(level, len(levels) - 1)]
        out.append((np.asarray(lv.centroid, dtype=np.float64),
                    np.asarray(lv.edges, dtype=np.int64).reshape(-1, 2),
                    np.asarray(lv.area, dtype=np.float64)))
    return out


class _Hulls:
    """Each frame's hull and silhouettes (a :class:`reebkin.kin.shapefit.FrameShape`), read when asked for.

    The silhouettes are those the hull was carved from: the silhouettes
    stage's masks (`silhouettes`, a pattern), or a silhouettes studio's own;
    a camera the hull stage dropped from a frame is left out of it there. A
    studio of volumes or meshes gives the hull alone.
    """

    def __init__(self, pattern, frames, *, studio=None, silhouettes=None):
        if not pattern:
            raise ReebkinError("integrate.chain_pose_fit 'volume' needs --hulls (the hull "
                               "stage's {frame} pattern)")
        self.frames = list(frames)
        self.paths = [pattern.format(frame=f"{f:06d}") for f in self.frames]
        self.studio, self.silhouettes, self.cameras = studio, silhouettes, ()
        if studio is not None and (silhouettes or studio.input_form == "silhouettes"):
            from .quality import load_views

            self.cameras = tuple(load_views(studio)[0])

    def __len__(self):
        return len(self.paths)

    def __getitem__(self, i):
        from ..hull.carve import load_hull
        from ..kin.shapefit import FrameShape
        from .quality import read_masks

        hull = load_hull(self.paths[i])
        masks = ()
        if self.cameras:
            masks = _FrameMasks(lambda: read_masks(self.silhouettes, self.cameras, self.frames[i],
                                                   self.studio),
                                [c.id in hull.dropped for c in self.cameras])
        return FrameShape(occupancy=hull.occupancy, origin=hull.origin,
                          voxel_size=hull.voxel_size, cameras=self.cameras, masks=masks)


class _FrameMasks(collections.abc.Sequence):
    """One frame's masks, read on first use (the link thicknesses need the hulls alone).

    A camera the hull stage dropped from the frame gives None.
    """

    def __init__(self, read, dropped):
        self._read, self._dropped, self._masks = read, list(dropped), None

    def __len__(self):
        return len(self._dropped)

    def __getitem__(self, k):
        if self._masks is None:
            self._masks = tuple(None if gone else m for gone, m in zip(self._dropped, self._read()))
        return self._masks[k]


def run(args):
    """Integrate, then write the structure, the joint table and the BVH."""
    start = time.perf_counter()
    params = from_mapping(IntegrateParams, args.params, where="config key 'integrate'")
    studio = studio_of(args)
    if args.fps is None:
        if studio is None:
            raise ReebkinError("--fps or --dataset (whose manifest gives the fps) is needed")
        args.fps = studio.fps
    if not args.fps > 0:
        raise ReebkinError(f"--fps {args.fps}: the frame rate must be positive (dataset.json fps)")
    if len(args.kin) != len(args.fits):
        raise ReebkinError(f"{len(args.kin)} --kin file(s) but {len(args.fits)} --fits; pass one "
                           "of each per interval, in the same order")
    structures = [load_structure(p) for p in args.kin]
    fits = [load_fit(p)[:3] for p in args.fits]
    frames = sorted(set(args.frames))
    samples = FrameSamples.of(frames, *[fit[0] for fit in fits])
    # Interpolation, smoothing and nearest-in-time choices count samples, not frame numbers.
    structures = [dataclasses.replace(s, frames=samples.index(s.frames, where=path))
                  for s, path in zip(structures, args.kin)]
    fits = [(samples.index(f, where=path), positions, edges)
            for (f, positions, edges), path in zip(fits, args.fits)]
    if params.method == "chains":
        graphs = _own_graphs(args.graphs, args.fits[0], frames, level=params.chain_level)
    else:
        graphs = _own_graphs(args.graphs, args.fits[0], frames) if params.snap else None
    volumes = (_Hulls(args.hulls, frames, studio=studio, silhouettes=args.silhouettes)
               if params.method == "chains" and params.chain_pose_fit == "volume" else None)
    structure = integrate_structures(structures, fits, samples.index(frames), params=params,
                                     graphs=graphs, volumes=volumes,
                                     workers=max(1, args.workers))
    structure = dataclasses.replace(structure, frames=samples.frame(structure.frames))
    if studio is not None and not studio.axes.is_identity:
        # Out in the studio's own axes: a rotation only (the table says mm, the BVH its unit_scale).
        own = structure.positions @ studio.axes.rotation
        structure = dataclasses.replace(structure, positions=own)
    fk_dev, trip = export_bvh(args.bvh, structure, fps=args.fps, order=params.bvh_order,
                              unit_scale=params.bvh_unit_scale)
    write_joints_table(args.joints, structure)
    write_structure_json(args.structure, structure, extra={
        "kin_files": [str(p) for p in args.kin], "fit_files": [str(p) for p in args.fits],
        "bvh": {"path": str(args.bvh), "fk_deviation_mm": 1000 * fk_dev,
                "roundtrip_deviation_mm": 1000 * trip}})
    log.info("integrate: %d intervals, %d joints, %d frames; BVH FK %.4f mm, read back %.4f mm; "
             "%.2f s", len(structures), len(structure.names), len(structure.frames),
             1000 * fk_dev, 1000 * trip, time.perf_counter() - start)
