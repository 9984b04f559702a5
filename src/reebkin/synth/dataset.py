"""One synthetic dataset: motion capture on the CG body, filmed by the virtual studio.

This reproduces the data of the paper's CG experiment (Sec 3.2): a motion
capture clip (DeepMimic or BVH) is looped and resampled, placed in the middle
of the studio, applied to the CG body of :mod:`reebkin.synth.body`, and
rendered by the camera ring of :mod:`reebkin.synth.studio`. The directory
written is the dataset layout of ``docs/ARCHITECTURE.md``, with the motion
capture kept as ground truth for the evaluation of Eq 12-14.
"""

import dataclasses
import logging
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir
from ..errors import ReebkinError
from ..params import from_mapping, param
from ..progress import FrameProgress

__all__ = ["SynthParams", "synthesise_dataset", "load_source_motion", "place_motion", "VIDEO_EXTENSIONS"]

log = logging.getLogger(__name__)

#: File extension of the videos written by each codec.
VIDEO_EXTENSIONS = {"mjpg": ".avi", "mp4v": ".mp4", "ffv1": ".mkv"}
_FOURCC = {"mjpg": "MJPG", "mp4v": "mp4v", "ffv1": "FFV1"}


@dataclasses.dataclass(frozen=True)
class SynthParams:
    """Synthetic dataset: CG body, virtual camera ring, rendering and video encoding."""

    n_cameras: int = param(15, "Number of virtual cameras (the paper's CG experiment uses 15).", minimum=1)
    width: int = param(640, "Image width, pixels.", minimum=16)
    height: int = param(480, "Image height, pixels.", minimum=16)
    ring_heights: tuple[float, ...] = param((0.5, 1.5, 2.5), "Heights of the camera rings above the floor, "
                                            "metres; the cameras are split evenly over them.", minimum=0.05)
    ring_radius: float = param(4.5, "Radius of the camera rings around the capture volume centre, metres.",
                               exclusive_minimum=0.0)
    fov_deg: float | None = param(None, "Horizontal field of view, degrees; null fits every camera's focal "
                                  "length to the capture volume.", exclusive_minimum=0.0, maximum=170.0)
    view_margin: float = param(0.08, "Fraction of the half image kept free around the capture volume when "
                               "fitting the focal length.", minimum=0.0, maximum=0.9)
    distortion_k1: float = param(0.0, "Radial distortion k1 of every camera (0: ideal pinhole); small "
                                 "values such as -0.05 exercise the distortion path.", minimum=-0.5, maximum=0.5)
    volume_margin: float = param(0.1, "Margin added around everything the body reaches to make the capture "
                                 "volume, metres.", minimum=0.0)
    body_voxel_size: float = param(0.009, "Grid step of the CG body's distance field, metres.",
                                   exclusive_minimum=0.0, maximum=0.05)
    body_blend: float = param(0.015, "Smooth-union radius joining the body's parts, metres.", minimum=0.0)
    body_girth: float = param(1.0, "Scale of all limb and neck radii of the CG body.", exclusive_minimum=0.0)
    room_margin: float = param(2.5, "Distance from the camera ring to the room walls, metres.",
                               exclusive_minimum=0.0)
    room_height: float = param(4.5, "Ceiling height of the room, metres.", exclusive_minimum=0.0)
    shadow_strength: float = param(0.55, "Darkening of the floor in the subject's full shadow (0: no shadow).",
                                   minimum=0.0, maximum=1.0)
    noise: float = param(0.0, "Standard deviation of the sensor noise added to every image, 8-bit levels.",
                         minimum=0.0)
    video_codec: str = param("mjpg", "Video codec: 'mjpg' (Motion JPEG, videos/{cam}.avi, lossy, quality "
                             "set by video_quality, about 70 kB per 640x480 frame at 75), 'mp4v' "
                             "(MPEG-4 part 2, videos/{cam}.mp4, about 8 kB per frame, blocky) or 'ffv1' "
                             "(lossless, videos/{cam}.mkv, about 175 kB per frame).",
                             choices=tuple(VIDEO_EXTENSIONS))
    video_quality: int = param(75, "JPEG quality of 'mjpg' videos and plates (the other codecs have no "
                               "quality setting in OpenCV).", minimum=1, maximum=100)


def load_source_motion(source):
    """The motion of a dataset source, looped, resampled and cut as it asks.

    Parameters
    ----------
    source : dict
        ``{"kind": "deepmimic", "clip": "walk"}`` or ``{"kind": "bvh", "path": ..., "unit_scale": ...}``
        plus optional ``loops``, ``fps``, ``start``, ``max_frames`` (see
        :class:`reebkin.config.DatasetSource`).

    Returns
    -------
    motion : reebkin.mocap.Motion
    resolved : dict
        The source with every key filled in.

    Raises
    ------
    ReebkinError
        For an unknown kind, a missing clip or path, a BVH file that does
        not exist, or a cut that leaves no frame.
    """
    from ..config import DatasetSource
    from ..mocap import Motion, loop_motion, resample_motion

    if not isinstance(source, dict):
        raise ReebkinError(f"synth --source: expected a JSON object, got {type(source).__name__}")
    src = from_mapping(DatasetSource, source, where="synth --source")
    if src.kind == "deepmimic":
        if not src.clip:
            raise ReebkinError("synth --source: kind 'deepmimic' needs a 'clip' (e.g. \"walk\")")
        from ..mocap import load_deepmimic

        motion = load_deepmimic(src.clip)
    elif src.kind == "bvh":
        if not src.path:
            raise ReebkinError("synth --source: kind 'bvh' needs a 'path' to a .bvh file")
        if not Path(src.path).is_file():
            raise ReebkinError(f"synth --source: BVH file {src.path} not found; fix 'path'")
        from ..mocap.bvh import read_bvh

        motion = read_bvh(src.path, unit_scale=src.unit_scale)
    else:
        raise ReebkinError(f"synth --source: kind '{src.kind}' cannot be synthesised; use 'deepmimic' or 'bvh'")
    if src.loops > 1:
        motion = loop_motion(motion, n_loops=src.loops)
    if abs(src.fps - motion.fps) > 1e-9:
        motion = resample_motion(motion, fps=src.fps)
    stop = motion.n_frames if src.max_frames == 0 else min(motion.n_frames, src.start + src.max_frames)
    if src.start >= stop:
        raise ReebkinError(f"synth --source: start {src.start} leaves no frame of the clip's "
                           f"{motion.n_frames}; lower 'start'")
    keep = slice(src.start, stop)
    motion = Motion(motion.skeleton, motion.positions[keep], motion.rotations[keep], motion.fps)
    return motion, dataclasses.asdict(src)


def place_motion(motion, model):
    """Translate a motion so that its root travel is centred at the origin and the floor is y = 0.

    Parameters
    ----------
    motion : reebkin.mocap.Motion
    model : reebkin.synth.body.BodyModel
        Gives the sole: the lowest point of the body over the clip.

    Returns
    -------
    reebkin.mocap.Motion
        Positions moved; rotations unchanged.
    """
    from ..mocap import Motion

    root = motion.positions[:, 0]
    centre = 0.5 * (root.min(axis=0) + root.max(axis=0))
    sole = min(model.bounds(p)[0, 1] for p in motion.positions)
    shift = np.array([-centre[0], -sole, -centre[2]])
    return Motion(motion.skeleton, motion.positions + shift, motion.rotations, motion.fps)


def _reach(model, motion):
    """Box (lo, hi) of everything the body's primitives reach over the clip."""
    boxes = np.stack([model.bounds(p) for p in motion.positions])
    return boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)


def _studio(motion, params, seed, body):
    """The CG body, the placed motion, the cameras and the renderer of a dataset.

    Returns
    -------
    motion : reebkin.mocap.Motion
        `motion` as `body` performs it (:func:`reebkin.synth.builds.body_motion`),
        placed by :func:`place_motion`.
    model : reebkin.synth.body.BodyModel
    rest : (J, 3) float64
        Rest joint positions of the skeleton.
    cameras : tuple of reebkin.camera.Camera
    renderer : reebkin.synth.render.Renderer
    """
    from ..mocap import rest_positions
    from ..mocap.groundtruth import body_parts
    from .body import BodyModel
    from .builds import body_motion
    from .render import Renderer
    from .studio import make_studio

    motion = body_motion(motion, body)
    rest = rest_positions(motion.skeleton)
    model = BodyModel(rest, body_parts(motion.skeleton), voxel_size=params.body_voxel_size,
                      blend=params.body_blend, girth=params.body_girth, build=body)
    motion = place_motion(motion, model)
    lo, hi = _reach(model, motion)
    lo, hi = lo - params.volume_margin, hi + params.volume_margin
    lo[1] = 0.0
    cameras = make_studio(lo, hi, n_cameras=params.n_cameras, heights=params.ring_heights,
                          radius=params.ring_radius, width=params.width, height=params.height,
                          fov_deg=params.fov_deg, margin=params.view_margin, k1=params.distortion_k1)
    centre = 0.5 * (lo + hi)
    renderer = Renderer(cameras, room_half_size=params.ring_radius + params.room_margin,
                        room_height=params.room_height, centre=(centre[0], centre[2]),
                        shadow_strength=params.shadow_strength, noise=params.noise, seed=seed)
    return motion, model, rest, cameras, renderer


def synthesise_dataset(out_dir, *, name, source, params, seed):
    """Write a complete synthetic dataset directory.

    Parameters
    ----------
    out_dir : str or Path
        The dataset directory (``resources/datasets/{name}``); replaced only
        once the new one is complete.
    name : str
        Dataset name, recorded in ``dataset.json``.
    source : dict
        Motion source, see :func:`load_source_motion`.
    params : SynthParams
    seed : int
        Seed of the room textures and sensor noise.

    Returns
    -------
    Path
        `out_dir`.

    Notes
    -----
    The files written are those of the dataset layout in
    ``docs/ARCHITECTURE.md``: ``dataset.json``, ``calibration.json``,
    ``videos/{cam}.avi`` (``.mp4``, ``.mkv`` by codec), ``backgrounds/{cam}.png``,
    ``groundtruth/{joints.parquet, skeleton.json, subject.json, masks/{cam}/{frame}.png}``.
    The background plates are passed through the video codec like the takes.
    The subject's height (head top to sole, Sec 3.2 quotes 1800 mm for the
    paper's subject) is measured on the rest-pose CG body. The source's
    ``body`` chooses the body variant (:mod:`reebkin.synth.builds`); the
    ground truth is the skeleton that body is posed on.

    Examples
    --------
    >>> import tempfile, json, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "tiny"
    >>> p = SynthParams(n_cameras=2, width=40, height=30, ring_heights=(1.5,), body_voxel_size=0.025)
    >>> _ = synthesise_dataset(d, name="tiny", source={"kind": "deepmimic", "clip": "walk", "max_frames": 2},
    ...                        params=p, seed=0)
    >>> json.loads((d / "dataset.json").read_text())["cameras"]
    ['c00', 'c01']
    """
    from ..atomic import write_json
    from ..camera import save_calibration
    from ..mocap.groundtruth import joints_table

    if not isinstance(params, SynthParams):
        params = from_mapping(SynthParams, params, where="synth --params")
    out_dir = Path(out_dir)
    motion, resolved = load_source_motion(source)
    motion, model, rest, cameras, renderer = _studio(motion, params, seed, resolved["body"])
    skeleton = motion.skeleton
    rest_surface = model.pose(rest)
    height_mm = 1000.0 * float(rest_surface.vertices[:, 1].max() - rest_surface.vertices[:, 1].min())
    sole = rest_surface.vertices[:, 1].min()
    cam_ids = [c.id for c in cameras]
    frames = list(range(motion.n_frames))
    ext = VIDEO_EXTENSIONS[params.video_codec]
    with atomic_dir(out_dir) as tmp:
        save_calibration(tmp / "calibration.json", cameras)
        (tmp / "backgrounds").mkdir()
        (tmp / "videos").mkdir()
        for cid, plate in zip(cam_ids, renderer.plates):
            _imwrite(tmp / "backgrounds" / f"{cid}.png", _through_codec(plate, tmp / f".plate{ext}", params))
            (tmp / "groundtruth" / "masks" / cid).mkdir(parents=True)
        writers = []
        try:
            for cid in cam_ids:
                writers.append(_video_writer(tmp / "videos" / f"{cid}{ext}", params, float(motion.fps)))
            progress = FrameProgress(f"synth {name}", len(frames), logger=log)
            for f in frames:
                out = renderer.render(model.pose(motion.positions[f]), frame=f)
                for cid, w, image, mask in zip(cam_ids, writers, out.images, out.masks):
                    w.write(image)
                    _imwrite(tmp / "groundtruth" / "masks" / cid / f"{f:06d}.png", mask)
                progress.frame(f, "%d views, %d person pixels", len(cam_ids),
                               sum(int(np.count_nonzero(m)) for m in out.masks))
            progress.done("%d cameras of %dx%d, subject %.0f mm", len(cam_ids), params.width,
                          params.height, height_mm)
        finally:
            for w in writers:
                w.release()
        joints_table(motion).to_parquet(tmp / "groundtruth" / "joints.parquet", index=False)
        write_json(tmp / "groundtruth" / "skeleton.json", {
            "names": list(skeleton.names), "parents": skeleton.parents, "offsets_m": skeleton.offsets})
        write_json(tmp / "groundtruth" / "subject.json", {
            "height_mm": height_mm,
            "skeleton_height_mm": 1000.0 * float(rest[:, 1].max() - rest[:, 1].min()),
            "rest_joints": {n: [1000.0 * (x - (0.0, sole, 0.0)[i]) for i, x in enumerate(p)]
                            for n, p in zip(skeleton.names, rest)},
            "source": resolved,
            "body": {"build": resolved["body"], "voxel_size_m": params.body_voxel_size,
                     "blend_m": params.body_blend, "girth": params.body_girth},
        })
        write_json(tmp / "dataset.json", {
            "name": name, "fps": float(motion.fps), "frames": frames, "cameras": cam_ids, "source": resolved,
            "videos": {cid: f"videos/{cid}{ext}" for cid in cam_ids}, "seed": int(seed)})
    return out_dir


def _video_writer(path, params, fps):
    """An open OpenCV writer of `params.video_codec` at `params.video_quality`."""
    import cv2

    fourcc = cv2.VideoWriter_fourcc(*_FOURCC[params.video_codec])
    # OpenCV's own MJPEG encoder honours the quality property; its FFmpeg writers ignore it.
    api = cv2.CAP_OPENCV_MJPEG if params.video_codec == "mjpg" else cv2.CAP_FFMPEG
    writer = cv2.VideoWriter(str(path), api, fourcc, fps, (params.width, params.height))
    if not writer.isOpened():
        raise ReebkinError(f"synth: OpenCV cannot write {params.video_codec} videos here; "
                           f"choose another 'video_codec'")
    if params.video_codec == "mjpg":
        writer.set(cv2.VIDEOWRITER_PROP_QUALITY, float(params.video_quality))
    return writer


def _through_codec(image, path, params):
    """`image` after a round trip through the video codec.

    A real studio records its background plate with the same camera and
    codec as the take, so the plate carries the codec's artefacts on the
    static background; a pristine plate would make every artefact look like
    foreground.
    """
    import cv2

    writer = _video_writer(path, params, 30.0)
    writer.write(image)
    writer.release()
    ok, decoded = cv2.VideoCapture(str(path)).read()
    path.unlink()
    if not ok:
        raise ReebkinError(f"{path}: OpenCV cannot read back the video it wrote; choose another 'video_codec'")
    return decoded


def _imwrite(path, image):
    import cv2

    if not cv2.imwrite(str(path), image):
        raise ReebkinError(f"{path}: cannot write the image; check the disk and permissions")
