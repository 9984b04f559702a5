"""A tiny valid studio (4 analytic cameras around a sphere, 3 frames, 160x120 masks) to break in tests.

A module of its own, not conftest.py, so test modules import it by name.
"""

import json

import cv2
import numpy as np
import yaml

from reebkin.camera import Camera, save_calibration

CENTRE = np.array([0.0, 1.0, 0.0])
RADIUS = 0.3
WIDTH, HEIGHT, FOCAL = 160, 120, 150.0
FRAMES = [10, 11, 13]           # a gap on purpose: gaps are allowed
VIDEO_FRAMES = [0, 1, 2]
CAMERAS = ["c00", "c01", "c02", "c03"]


def look_at(cid, eye, target=CENTRE):
    """An OpenCV camera at `eye` looking at `target`, world Y up."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    R = np.stack([right, down, forward])
    K = np.array([[FOCAL, 0, WIDTH / 2], [0, FOCAL, HEIGHT / 2], [0, 0, 1.0]])
    return Camera(cid, WIDTH, HEIGHT, K, np.zeros(5), R, -R @ eye)


def cameras():
    """Four cameras on a ring of radius 2.5 m at 1.5 m height, 90 degrees apart."""
    return [look_at(cid, CENTRE + [2.5 * np.cos(a), 0.5, 2.5 * np.sin(a)])
            for cid, a in zip(CAMERAS, np.radians([0, 90, 180, 270]))]


def sphere_mask(camera):
    """Exact 0/255 silhouette of the sphere (no distortion)."""
    v, u = np.mgrid[0:camera.height, 0:camera.width].astype(np.float64)
    pixels = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], axis=1)
    rays = pixels @ np.linalg.inv(camera.K).T @ camera.R
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    to_centre = CENTRE - (-camera.R.T @ camera.t)
    along = rays @ to_centre
    inside = (along > 0) & (to_centre @ to_centre - along ** 2 <= RADIUS ** 2)
    return (inside.reshape(camera.height, camera.width) * 255).astype(np.uint8)


def make_studio(root, *, layout="yaml"):
    """Write a valid studio into `root` and return its manifest path.

    layout: "yaml" (dataset.yaml, masks at {camera}/{frame}.png), "legacy" (dataset.json +
    calibration.json + silhouettes/{camera}/{frame:06d}.png), "videos" (legacy with MJPG videos and
    background plates), "volumes" (dataset.yaml with per-frame volumes).
    """
    root.mkdir(parents=True, exist_ok=True)
    cams = cameras()
    save_calibration(root / "calibration.json", cams)
    if layout in ("legacy", "videos"):
        # A video holds consecutive frames from frame 0 on (video frame i is frame i).
        frames = VIDEO_FRAMES if layout == "videos" else FRAMES
        (root / "dataset.json").write_text(json.dumps({"name": "tiny", "fps": 25.0, "frames": frames,
                                                       "cameras": CAMERAS, "source": {"kind": "test"}}))
    if layout == "legacy":
        for cam in cams:
            (root / "silhouettes" / cam.id).mkdir(parents=True)
            for f in FRAMES:
                cv2.imwrite(str(root / "silhouettes" / cam.id / f"{f:06d}.png"), sphere_mask(cam))
        return root / "dataset.json"
    if layout == "videos":
        (root / "videos").mkdir()
        (root / "backgrounds").mkdir()
        for cam in cams:
            background = np.full((HEIGHT, WIDTH, 3), 40, np.uint8)
            cv2.imwrite(str(root / "backgrounds" / f"{cam.id}.png"), background)
            write_video(root / "videos" / f"{cam.id}.avi", cam, len(VIDEO_FRAMES))
        return root / "dataset.json"
    manifest = {"fps": 25, "frames": FRAMES, "cameras": CAMERAS, "up": "y", "unit": 1.0,
                "calibration": {"format": "opencv", "path": "calibration.json"}}
    if layout == "volumes":
        manifest["volumes"] = "vol/{frame:06d}.npz"
        (root / "vol").mkdir()
        for f in FRAMES:
            occupancy = np.zeros((5, 5, 5), bool)
            occupancy[1:4, 1:4, 1:4] = True
            np.savez(root / "vol" / f"{f:06d}.npz", occupancy=occupancy, origin=np.array([-0.2, 0.8, -0.2]),
                     voxel_size=np.float64(0.1))
    else:
        manifest["silhouettes"] = "{camera}/{frame}.png"
        for cam in cams:
            (root / cam.id).mkdir()
            for f in FRAMES:
                cv2.imwrite(str(root / cam.id / f"{f}.png"), sphere_mask(cam))
    (root / "dataset.yaml").write_text(yaml.safe_dump(manifest, sort_keys=False))
    return root / "dataset.yaml"


def write_video(path, camera, n_frames):
    """An MJPG video of `n_frames` frames: the sphere's mask painted on the background."""
    writer = cv2.VideoWriter(str(path), cv2.CAP_OPENCV_MJPEG, cv2.VideoWriter_fourcc(*"MJPG"), 25.0,
                             (camera.width, camera.height))
    mask = sphere_mask(camera)
    for _ in range(n_frames):
        image = np.full((camera.height, camera.width, 3), 40, np.uint8)
        image[mask > 0] = 200
        writer.write(image)
    writer.release()
