"""``reebkin silhouettes``: background subtraction of one camera's video or images."""

import logging
from pathlib import Path

import cv2
import numpy as np

from ..atomic import atomic_path
from ..cli import json_arg, parse_frames
from ..errors import ReebkinError
from ..hull.silhouette import SilhouetteExtractor, SilhouetteParams, read_image
from ..params import from_mapping
from ..progress import FrameProgress
from ..studio import load_studio
from ..studio.inputs import read_camera_frames

__all__ = ["add_arguments", "run", "add_studio_arguments", "studio_of"]

log = logging.getLogger(__name__)

# Each mask is written once and read three times (hull, the integration's silhouette term,
# quality). zlib level 1 without PNG row filters decodes a 640x480 mask in 0.26 ms against
# 1.4 ms for OpenCV's default (RLE strategy, sub filter), and encodes no slower (0.5 ms
# against 0.7; OpenCV 5.1). PNG is lossless: the pixels read back are the same. An OpenCV
# without the filter flag keeps its defaults (a level alone encodes 3x slower).
_PNG_PARAMS = ([cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_NONE]
               if hasattr(cv2, "IMWRITE_PNG_FILTER") else [])


def add_studio_arguments(parser, *, required=True):
    """Register ``--dataset DIR`` and ``--studio-manifest FILE`` (how every stage names a studio)."""
    parser.add_argument("--dataset", required=required, type=Path, default=None,
                        help="studio or dataset directory (dataset.yaml or dataset.json)")
    parser.add_argument("--studio-manifest", type=Path, default=None,
                        help="the studio's manifest when it is kept outside the directory")


def studio_of(args):
    """The :class:`~reebkin.studio.Studio` that ``--dataset``/``--studio-manifest`` name, or None."""
    if args.dataset is None and args.studio_manifest is None:
        return None
    return load_studio(args.dataset, manifest=args.studio_manifest)


def add_arguments(parser):
    """Register the command-line arguments."""
    add_studio_arguments(parser)
    parser.add_argument("--camera", required=True, help="camera id, e.g. c00")
    parser.add_argument("--frames", type=parse_frames, default=None,
                        help="frames to extract, e.g. 0-9,12 (default: all of the manifest's)")
    parser.add_argument("--params", type=json_arg, default={}, help="JSON object of SilhouetteParams")
    parser.add_argument("--output", required=True,
                        help="mask path pattern with {frame} (6 digits) and optionally {camera}")


def run(args):
    """Write one 0/255 mask per frame for one camera."""
    params = from_mapping(SilhouetteParams, args.params, where="config key 'silhouettes'")
    studio = studio_of(args)
    if args.camera not in studio.cameras:
        raise ReebkinError(f"{studio.manifest}: camera '{args.camera}' is not listed "
                           f"(cameras: {list(studio.cameras)}); pass one of them to --camera")
    frames = list(studio.frames) if args.frames is None else args.frames
    background = read_image(studio.background_path(args.camera),
                            what=f"background plate of camera '{args.camera}'")
    extractor = SilhouetteExtractor(background, params=params)
    n_empty = 0
    progress = FrameProgress(f"silhouettes of camera '{args.camera}'", len(frames), logger=log)
    for frame, image in read_camera_frames(studio, args.camera, frames):
        if image.shape != background.shape:
            raise ReebkinError(f"{studio.root}: camera '{args.camera}' frame {frame} is "
                               f"{image.shape[1]}x{image.shape[0]} but its background plate is "
                               f"{background.shape[1]}x{background.shape[0]}; re-shoot or resize the plate")
        mask = extractor.extract(image)
        if not mask.any():
            n_empty += 1
            log.warning("camera '%s' frame %d: empty silhouette (the hull's missing_silhouette policy "
                        "decides)", args.camera, frame)
        out = Path(args.output.format(frame=f"{frame:06d}", camera=args.camera))
        with atomic_path(out) as tmp:
            if not cv2.imwrite(str(tmp), mask, _PNG_PARAMS):
                raise ReebkinError(f"{out}: cannot be written; check the output directory")
        progress.frame(frame, "%d foreground pixels", int(np.count_nonzero(mask)))
    progress.done("%d silhouettes written, %d empty", progress.count, n_empty)
