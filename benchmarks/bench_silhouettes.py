"""Silhouette accuracy: background subtraction against a synthesised dataset's exact masks.

For every camera of the dataset (and every ``--stride``-th frame of
dataset.json), the video frame (or image) is segmented against the camera's
background plate with :class:`reebkin.hull.SilhouetteExtractor` and compared
with ``groundtruth/masks/{cam}/{frame}.png``. Prints the IoU per camera
(mean, min) and over all, and the time per frame; writes
``benchmarks/out/bench_silhouettes.csv`` (one row per camera and frame).

Usage: ``python benchmarks/bench_silhouettes.py resources/datasets/walk [--stride 5] [--params '{...}']``.
"""

import argparse
import io
import json
import logging
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from reebkin.atomic import write_text
from reebkin.errors import ReebkinError
from reebkin.hull import SilhouetteExtractor, SilhouetteParams, read_camera_frames, read_image
from reebkin.params import from_mapping
from reebkin.studio import load_studio

OUT = Path(__file__).parent / "out" / "bench_silhouettes.csv"
TARGET_IOU = 0.98


def _iou(mask, truth):
    m, t = mask > 0, truth > 0
    union = np.count_nonzero(m | t)
    return 1.0 if union == 0 else np.count_nonzero(m & t) / union


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", type=Path, help="dataset directory with groundtruth/masks")
    parser.add_argument("--stride", type=int, default=1, help="score every n-th frame")
    parser.add_argument("--cameras", default=None, help="comma-separated camera ids (default all)")
    parser.add_argument("--params", default="{}", help="JSON object of SilhouetteParams")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    try:
        params = from_mapping(SilhouetteParams, json.loads(args.params), where="--params")
        studio = load_studio(args.dataset)
        cameras = args.cameras.split(",") if args.cameras else list(studio.cameras)
        rows = []
        for cam in cameras:
            background = read_image(studio.background_path(cam), what=f"plate of '{cam}'")
            extractor = SilhouetteExtractor(background, params=params)
            scored = set(studio.frames[::args.stride])
            for frame, image in read_camera_frames(studio, cam, studio.frames):
                if frame not in scored:
                    continue
                truth_path = args.dataset / "groundtruth" / "masks" / cam / f"{frame:06d}.png"
                truth = cv2.imread(str(truth_path), cv2.IMREAD_GRAYSCALE)
                if truth is None:
                    raise ReebkinError(f"{truth_path}: ground-truth mask missing; synthesise the dataset again")
                start = time.perf_counter()
                mask = extractor.extract(image)
                seconds = time.perf_counter() - start
                rows.append((cam, frame, _iou(mask, truth), seconds,
                             int(np.count_nonzero(truth)), int(np.count_nonzero(mask))))
    except ReebkinError as exc:
        print(f"bench_silhouettes: error: {exc}", file=sys.stderr)
        return 2

    ious = np.array([r[2] for r in rows])
    print(f"## Silhouette IoU against exact masks: {args.dataset} ({len(rows)} camera-frames)\n")
    print("| camera | frames | mean IoU | min IoU | median ms/frame |")
    print("|---|---:|---:|---:|---:|")
    for cam in cameras:
        r = [x for x in rows if x[0] == cam]
        print(f"| {cam} | {len(r)} | {np.mean([x[2] for x in r]):.4f} | {np.min([x[2] for x in r]):.4f} | "
              f"{1000 * np.median([x[3] for x in r]):.1f} |")
    print(f"| **all** | {len(rows)} | **{ious.mean():.4f}** | {ious.min():.4f} | "
          f"{1000 * np.median([x[3] for x in rows]):.1f} |\n")
    print(f"target mean IoU >= {TARGET_IOU}: {'met' if ious.mean() >= TARGET_IOU else 'NOT met'}")
    buf = io.StringIO()
    buf.write("camera,frame,iou,seconds,truth_px,mask_px\n")
    for cam, frame, iou, seconds, tp, mp in rows:
        buf.write(f"{cam},{frame},{iou:.6f},{seconds:.6f},{tp},{mp}\n")
    write_text(args.out, buf.getvalue())
    print(f"\nwritten {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
