"""Visual hull speed: octree carving per frame, and octree against dense carving.

A 15-camera 640x480 studio (three staggered rings, ``reebkin.synth.studio``)
films a walking capsule person (torso, head, two-segment arms and legs, feet)
whose silhouettes are splatted from a dense volume sampling. Two tables:

1. per-frame ``HullCarver.carve`` time at the default parameters
   (17 mm voxels, the studio's common view as bounds), over several poses;
2. octree against dense carving of the same 256^3 grid around the person,
   checking that both occupancies are identical;
3. the cost of the per-frame consistency check (``inconsistent_camera: drop``,
   the default) against plain carving (``keep``), same frames, same run, and
   with one camera's mask shifted (a drop and a second pass).

Usage: ``python benchmarks/bench_hull.py [--frames 5] [--repeats 3]``.
Writes ``benchmarks/out/bench_hull.csv``.
"""

import argparse
import dataclasses
import io
import logging
import time
from pathlib import Path

import cv2
import numpy as np

from _common import median_time
from reebkin.atomic import write_text
from reebkin.camera import project
from reebkin.hull import HullCarver, HullParams
from reebkin.synth.studio import make_studio

log = logging.getLogger("bench_hull")

OUT = Path(__file__).parent / "out" / "bench_hull.csv"
# Capture volume of the walk (metres) and the studio around it.
VOLUME_LO, VOLUME_HI = np.array([-1.2, 0.0, -0.8]), np.array([1.2, 2.0, 0.8])
STUDIO = dict(n_cameras=15, heights=(0.6, 1.6, 2.6), radius=4.5, width=640, height=480, fov_deg=None,
              margin=0.05, k1=0.0)
SAMPLE_STEP = 0.006        # volume sampling of the capsules, finer than a pixel at 4 m


def _capsules(phase, x):
    """(a, b, radius) segments of a capsule person walking along +x at `x`."""
    swing, arm = 0.45 * np.sin(phase), -0.35 * np.sin(phase)
    caps = [((0, 0.92, 0), (0, 1.45, 0), 0.15), ((0, 1.66, 0), (0, 1.66, 0), 0.11),
            ((0, 1.45, 0), (0, 1.56, 0), 0.06)]
    for side, s in ((-1, 1), (1, -1)):
        hip = np.array([0, 0.92, 0.1 * side])
        knee = hip + 0.44 * np.array([np.sin(s * swing), -np.cos(s * swing), 0])
        ankle = knee + 0.42 * np.array([np.sin(s * swing - 0.2 * abs(swing)), -np.cos(s * swing), 0])
        caps += [(hip, knee, 0.075), (knee, ankle, 0.055), (ankle, ankle + [0.15, -0.03, 0], 0.04)]
        shoulder = np.array([0, 1.42, 0.2 * side])
        elbow = shoulder + 0.28 * np.array([np.sin(s * arm), -np.cos(s * arm), 0.1 * side])
        wrist = elbow + 0.26 * np.array([np.sin(s * arm + 0.3), -np.cos(s * arm + 0.3), 0])
        caps += [(shoulder, elbow, 0.045), (elbow, wrist, 0.038)]
    offset = np.array([x, 0.0, 0.0])
    return [(np.asarray(a, float) + offset, np.asarray(b, float) + offset, r) for a, b, r in caps]


def _sample(capsules, step):
    points = []
    for a, b, r in capsules:
        lo, hi = np.minimum(a, b) - r, np.maximum(a, b) + r
        grid = np.stack(np.meshgrid(*[np.arange(lo[i], hi[i] + step, step) for i in range(3)],
                                    indexing="ij"), -1).reshape(-1, 3)
        ab = b - a
        t = np.clip((grid - a) @ ab / max(ab @ ab, 1e-12), 0, 1)
        points.append(grid[np.linalg.norm(grid - (a + t[:, None] * ab), axis=1) <= r])
    return np.concatenate(points)


def person_masks(cameras, phase, x):
    """Silhouettes (uint8 0/255) of the capsule person in every camera."""
    points = _sample(_capsules(phase, x), SAMPLE_STEP)
    masks = {}
    for cam in cameras:
        uv, _ = project(cam, points)
        iu, iv = np.floor(uv + 0.5).astype(np.int64).T
        ok = (iu >= 0) & (iu < cam.width) & (iv >= 0) & (iv < cam.height)
        mask = np.zeros((cam.height, cam.width), np.uint8)
        mask[iv[ok], iu[ok]] = 255
        masks[cam.id] = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    return masks


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5, help="poses of the walk to carve")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per frame (median)")
    parser.add_argument("--dense-repeats", type=int, default=1)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    cameras = make_studio(VOLUME_LO, VOLUME_HI, **STUDIO)
    setup_start = time.perf_counter()
    carver = HullCarver(cameras, params=HullParams())
    setup = time.perf_counter() - setup_start
    rows = []
    frame_times, frame_voxels = [], []
    poses = [(2 * np.pi * i / args.frames, -0.8 + 1.6 * i / max(args.frames - 1, 1)) for i in range(args.frames)]
    all_masks = [person_masks(cameras, phase, x) for phase, x in poses]
    for i, masks in enumerate(all_masks):
        (seconds, _), hull = median_time(lambda: carver.carve(masks, frame=i), args.repeats)
        frame_times.append(seconds)
        frame_voxels.append(int(hull.occupancy.sum()))
        rows.append(("default", f"frame {i}", "octree", carver.shape, seconds, hull.occupancy.sum()))

    print("## Visual hull per frame (15 cameras 640x480, capsule person, default HullParams)\n")
    print(f"grid {carver.shape[0]}x{carver.shape[1]}x{carver.shape[2]} voxels of 17 mm over the common view "
          f"{np.round(carver.bounds, 2).tolist()} m; studio set-up {setup:.3f} s (once per job)\n")
    print("| frames | median s/frame | max s/frame | occupied voxels (median) |")
    print("|---:|---:|---:|---:|")
    print(f"| {args.frames} | {np.median(frame_times):.4f} | {np.max(frame_times):.4f} | "
          f"{int(np.median(frame_voxels))} |\n")

    print("## Consistency check against plain carving (same frames, CPU s per frame, median)\n")
    print("| masks | keep (plain) | drop (checked) | drop / keep | cameras dropped |")
    print("|---|---:|---:|---:|---:|")
    plain = HullCarver(cameras, params=HullParams(inconsistent_camera="keep"))
    shifted = [dict(m, **{cameras[3].id: np.roll(m[cameras[3].id], 40, axis=1)}) for m in all_masks]
    for label, frames in (("exact", all_masks), ("one shifted 40 px", shifted)):
        keep_s, drop_s, n_dropped = [], [], 0
        for i, masks in enumerate(frames):
            (_, cpu_keep), _ = median_time(lambda: plain.carve(masks, frame=i), args.repeats)
            (_, cpu_drop), hull = median_time(lambda: carver.carve(masks, frame=i), args.repeats)
            keep_s.append(cpu_keep)
            drop_s.append(cpu_drop)
            n_dropped += len(hull.dropped)
            rows.append(("consistency", f"{label} frame {i}", "keep", carver.shape, cpu_keep, 0))
            rows.append(("consistency", f"{label} frame {i}", "drop", carver.shape, cpu_drop, len(hull.dropped)))
        print(f"| {label} | {np.median(keep_s):.4f} | {np.median(drop_s):.4f} | "
              f"{np.median(drop_s) / np.median(keep_s):.2f} | {n_dropped} in {len(frames)} frames |")
    print()

    # Same 256^3 grid for both methods: 2.4 m cube around the mid-walk pose (9.4 mm voxels).
    lo = np.array([-1.2, -0.2, -1.2])
    voxel_mm = 2400.0 / 256
    bounds = tuple(lo) + tuple(lo + 256 * voxel_mm / 1000)
    masks = person_masks(cameras, 0.6, 0.0)
    print("## Octree against dense carving, same 256^3 grid (9.4 mm voxels)\n")
    print("| coarse_levels | octree median s | dense median s | dense / octree | identical |")
    print("|---:|---:|---:|---:|:--:|")
    params = HullParams(voxel_mm=voxel_mm, bounds=bounds)
    grid_carver = HullCarver(cameras, params=params)
    assert grid_carver.shape == (256, 256, 256), grid_carver.shape
    (dense_s, _), dense = median_time(lambda: grid_carver.carve(masks, method="dense"), args.dense_repeats)
    rows.append(("256^3", "pose 0.6", "dense", grid_carver.shape, dense_s, dense.occupancy.sum()))
    for levels in (4, 6):
        lc = HullCarver(cameras, params=dataclasses.replace(params, coarse_levels=levels))
        (octree_s, _), octree = median_time(lambda: lc.carve(masks), args.repeats)
        same = (octree.occupancy.shape == dense.occupancy.shape
                and bool(np.array_equal(octree.occupancy, dense.occupancy))
                and bool(np.array_equal(octree.origin, dense.origin)))
        rows.append(("256^3", f"levels {levels}", "octree", lc.shape, octree_s, octree.occupancy.sum()))
        print(f"| {levels} | {octree_s:.4f} | {dense_s:.3f} | {dense_s / octree_s:.1f}x | {'yes' if same else 'NO'} |")

    buf = io.StringIO()
    buf.write("case,item,method,grid,seconds,occupied_voxels\n")
    for case, item, method, shape, seconds, voxels in rows:
        buf.write(f"{case},{item},{method},{'x'.join(map(str, shape))},{seconds:.6f},{int(voxels)}\n")
    write_text(OUT, buf.getvalue())
    print(f"\nwritten {OUT}")


if __name__ == "__main__":
    main()
