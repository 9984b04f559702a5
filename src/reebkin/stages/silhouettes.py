"""``reebkin silhouettes``: background subtraction of one camera's video."""

import json
import logging
from pathlib import Path

import cv2
import numpy as np

from ..atomic import atomic_path
from ..cli import json_arg
from ..errors import ReebkinError
from ..hull.silhouette import SilhouetteExtractor, SilhouetteParams, read_camera_frames, read_image
from ..params import from_mapping
from ..progress import FrameProgress

__all__ = ["add_arguments", "run", "load_dataset_info"]

log = logging.getLogger(__name__)


def add_arguments(parser):
    """Register the command-line arguments."""
    parser.add_argument("--dataset", required=True, type=Path, help="dataset directory (with dataset.json)")
    parser.add_argument("--camera", required=True, help="camera id, e.g. c00")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of SilhouetteParams")
    parser.add_argument("--output", required=True,
                        help="mask path pattern with {frame} (6 digits) and optionally {camera}")


def load_dataset_info(dataset):
    """The parsed ``dataset.json`` of a dataset directory, with ``frames`` as ints.

    Raises
    ------
    ReebkinError
        When the file is missing, malformed or has no frame list.
    """
    path = Path(dataset) / "dataset.json"
    try:
        info = json.loads(path.read_text())
    except FileNotFoundError:
        raise ReebkinError(f"{path}: not found; give --dataset a dataset directory written by 'reebkin synth'")
    except json.JSONDecodeError as exc:
        raise ReebkinError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}); fix the file")
    frames = info.get("frames") if isinstance(info, dict) else None
    if not isinstance(frames, list) or not frames:
        raise ReebkinError(f"{path}: needs a non-empty 'frames' list of integers")
    try:
        info["frames"] = [int(f) for f in frames]
    except (TypeError, ValueError):
        raise ReebkinError(f"{path}: 'frames' must be integers")
    return info


def run(args):
    """Write one 0/255 mask per frame of dataset.json for one camera."""
    params = from_mapping(SilhouetteParams, args.params, where="config key 'silhouettes'")
    info = load_dataset_info(args.dataset)
    cameras = info.get("cameras")
    if cameras is not None and args.camera not in cameras:
        raise ReebkinError(f"{args.dataset / 'dataset.json'}: camera '{args.camera}' is not listed "
                           f"(cameras: {cameras}); pass one of them to --camera")
    background = read_image(args.dataset / "backgrounds" / f"{args.camera}.png",
                            what=f"background plate of camera '{args.camera}'")
    extractor = SilhouetteExtractor(background, params=params)
    n_empty = 0
    progress = FrameProgress(f"silhouettes of camera '{args.camera}'", len(info["frames"]), logger=log)
    for frame, image in read_camera_frames(args.dataset, args.camera, info["frames"]):
        if image.shape != background.shape:
            raise ReebkinError(f"{args.dataset}: camera '{args.camera}' frame {frame} is "
                               f"{image.shape[1]}x{image.shape[0]} but its background plate is "
                               f"{background.shape[1]}x{background.shape[0]}; re-shoot or resize the plate")
        mask = extractor.extract(image)
        if not mask.any():
            n_empty += 1
            log.warning("camera '%s' frame %d: empty silhouette (the hull's missing_silhouette policy "
                        "decides)", args.camera, frame)
        out = Path(args.output.format(frame=f"{frame:06d}", camera=args.camera))
        with atomic_path(out) as tmp:
            if not cv2.imwrite(str(tmp), mask):
                raise ReebkinError(f"{out}: cannot be written; check the output directory")
        progress.frame(frame, "%d foreground pixels", int(np.count_nonzero(mask)))
    progress.done("%d silhouettes written, %d empty", progress.count, n_empty)
