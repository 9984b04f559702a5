"""Pictures of a structure over what the cameras saw: its hull and its silhouettes.

A dataset without motion capture is judged by eye against its own images, so
every dataset gets

- :func:`plot_overlay`: for chosen frames, the structure over the hull's voxels
  (front and side views) and reprojected onto a few cameras' silhouettes;
- :func:`animate_overlay`: a GIF of the structure reprojected onto two cameras'
  silhouettes, frame after frame.

Bones are coloured by branch: left limbs red, right limbs blue, trunk and head
green, so a left/right swap shows as a change of colour. The reprojected
pictures are drawn with OpenCV at the cameras' own resolution, then cropped to
the person. matplotlib (Agg backend) is imported here only; files are written
atomically.
"""

import cv2
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from ..atomic import atomic_path  # noqa: E402
from ..camera import camera_center, project  # noqa: E402

__all__ = ["branch_colors", "spread_cameras", "mask_picture", "draw_structure", "crop_box", "plot_overlay",
           "animate_overlay"]

# RGB of the branches: left red, right blue, the rest (trunk, head) green; no label: orange.
_LEFT, _RIGHT, _MIDDLE, _UNLABELLED = (220, 40, 40), (40, 100, 235), (20, 150, 60), (235, 150, 0)
# Grey levels of background and silhouette pixels.
_BACKGROUND, _SILHOUETTE = 35, 175
# Margin around the person in a cropped picture, as a share of the box's larger side.
_CROP_MARGIN = 0.12
# Views of the hull: (horizontal axis, vertical axis, title); Y is up.
_VIEWS = ((0, 1, "hull, x-y"), (2, 1, "hull, z-y"))
# Height (pixels) of each camera's picture in the animation.
_GIF_HEIGHT_PX = 300


def branch_colors(branches):
    """RGB colour of each joint (and of the bone to its parent) from its branch label.

    Examples
    --------
    >>> branch_colors(["trunk", "left_arm", "right_leg", None]).tolist()
    [[20, 150, 60], [220, 40, 40], [40, 100, 235], [235, 150, 0]]
    """
    colors = []
    for b in branches:
        if not isinstance(b, str):
            colors.append(_UNLABELLED)
        elif b.startswith("left"):
            colors.append(_LEFT)
        elif b.startswith("right"):
            colors.append(_RIGHT)
        else:
            colors.append(_MIDDLE)
    return np.asarray(colors, dtype=np.uint8).reshape(-1, 3)


def spread_cameras(cameras, n):
    """Indices of `n` cameras spread evenly in azimuth around their common centre (Y up).

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cams = [Camera(str(k), 2, 2, np.eye(3), np.zeros(5), np.eye(3),
    ...                -np.array([np.cos(a), 0.0, np.sin(a)])) for k, a in enumerate(np.arange(8) * np.pi / 4)]
    >>> spread_cameras(cams, 4)
    [0, 2, 4, 6]
    """
    cameras = list(cameras)
    if n >= len(cameras):
        return list(range(len(cameras)))
    centres = np.array([camera_center(c) for c in cameras])
    rel = centres - centres.mean(axis=0)
    order = np.argsort(np.mod(np.arctan2(rel[:, 2], rel[:, 0]), 2 * np.pi), kind="stable")
    picks = order[np.floor(np.arange(n) * len(cameras) / n).astype(np.int64)]
    return sorted(int(p) for p in picks)


def mask_picture(mask):
    """A silhouette as an RGB picture: dark background, light person; (H, W, 3) uint8."""
    grey = np.where(np.asarray(mask) != 0, _SILHOUETTE, _BACKGROUND).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2)


def draw_structure(picture, camera, positions, parents, colors, *, thickness=2):
    """Draw a structure reprojected into one camera onto its picture (in place).

    Parameters
    ----------
    picture : (H, W, 3) uint8
        The camera's picture (full resolution).
    camera : Camera
    positions : (J, 3) float64
        World metres (NaN rows are skipped).
    parents : (J,) int64
    colors : (J, 3) uint8
        Colour of each joint and of the bone to its parent.
    thickness : int
        Line width in pixels; joints are dots of twice this radius.

    Returns
    -------
    picture : (H, W, 3) uint8
    """
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    uv = np.full((len(positions), 2), np.nan)
    finite = np.isfinite(positions).all(axis=1)
    if finite.any():
        uv[finite] = project(camera, positions[finite])[0]
    ok = np.isfinite(uv).all(axis=1) & (np.abs(uv) < 1e6).all(axis=1)
    pts = np.where(ok[:, None], uv, 0.0).round().astype(np.int64)
    for j, p in enumerate(np.asarray(parents, dtype=np.int64)):
        if p >= 0 and ok[j] and ok[p]:
            cv2.line(picture, tuple(pts[p].tolist()), tuple(pts[j].tolist()),
                     tuple(int(c) for c in colors[j]), thickness, cv2.LINE_AA)
    for j in np.flatnonzero(ok):
        cv2.circle(picture, tuple(pts[j].tolist()), 2 * thickness, tuple(int(c) for c in colors[j]), -1,
                   cv2.LINE_AA)
    return picture


def crop_box(masks, pixels, shape):
    """A box holding every silhouette pixel and pixel point, with a margin, inside the image.

    Parameters
    ----------
    masks : sequence of (H, W) array or None
    pixels : (n, 2) float64
        Extra points (u, v) to hold (reprojected joints); NaN rows ignored.
    shape : (H, W)

    Returns
    -------
    (row0, row1, col0, col1) int
        Half-open bounds; the whole image when there is nothing to hold.

    Examples
    --------
    >>> m = np.zeros((100, 100), np.uint8); m[40:60, 45:55] = 1
    >>> crop_box([m], np.zeros((0, 2)), (100, 100))
    (37, 63, 37, 63)
    """
    h, w = shape
    rows, cols = [], []
    for m in masks:
        if m is None:
            continue
        r = np.flatnonzero(np.asarray(m).any(axis=1))
        c = np.flatnonzero(np.asarray(m).any(axis=0))
        if r.size:
            rows += [r[0], r[-1]]
            cols += [c[0], c[-1]]
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    pixels = pixels[np.isfinite(pixels).all(axis=1)]
    rows += pixels[:, 1].tolist()
    cols += pixels[:, 0].tolist()
    if not rows:
        return 0, h, 0, w
    r0, r1, c0, c1 = min(rows), max(rows) + 1, min(cols), max(cols) + 1
    # A square box: the person keeps its proportions whatever the camera's image shape.
    side = max(r1 - r0, c1 - c0) * (1 + 2 * _CROP_MARGIN)
    rc, cc = 0.5 * (r0 + r1), 0.5 * (c0 + c1)
    box = (int(np.floor(rc - side / 2)), int(np.ceil(rc + side / 2)),
           int(np.floor(cc - side / 2)), int(np.ceil(cc + side / 2)))
    return max(box[0], 0), min(box[1], h), max(box[2], 0), min(box[3], w)


def _projected(camera, positions):
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    finite = np.isfinite(positions).all(axis=1)
    uv = np.full((len(positions), 2), np.nan)
    if finite.any():
        uv[finite] = project(camera, positions[finite])[0]
    return uv


def _voxel_points(occupancy, origin, voxel_size, max_points):
    idx = np.argwhere(np.asarray(occupancy, dtype=bool))
    if len(idx) > max_points:
        # A regular thinning, not a random one: the figure is the same every run.
        idx = idx[np.linspace(0, len(idx) - 1, max_points).astype(np.int64)]
    return np.asarray(origin, dtype=np.float64) + idx * voxel_size


def _camera_panels(cameras, masks, structures, colors, thickness):
    """Per camera, the pictures of every frame cropped to one common box."""
    panels = []
    for c, cam in enumerate(cameras):
        frame_masks = [m[c] for m in masks]
        pixels = np.concatenate([_projected(cam, p) for p, _ in structures] + [np.zeros((0, 2))])
        r0, r1, c0, c1 = crop_box(frame_masks, pixels, (cam.height, cam.width))
        pictures = []
        for mask, (positions, parents) in zip(frame_masks, structures):
            base = (mask_picture(mask) if mask is not None
                    else np.full((cam.height, cam.width, 3), _BACKGROUND, np.uint8))
            pictures.append(draw_structure(base, cam, positions, parents, colors, thickness=thickness)[r0:r1, c0:c1])
        panels.append(pictures)
    return panels


def _thickness(cameras):
    return max(2, int(round(max(c.height for c in cameras) / 400)))


def plot_overlay(path, cameras, masks, hulls, structures, *, frames, branches, dpi=100, max_points=4000):
    """The structure over its hull and over a few cameras' silhouettes, one row per frame.

    Parameters
    ----------
    path : str or Path
        PNG to write.
    cameras : sequence of Camera
        The cameras pictured (see :func:`spread_cameras`).
    masks : sequence of sequences of (H, W) array or None
        Per shown frame, one silhouette per camera.
    hulls : sequence of (occupancy (nx,ny,nz) bool, origin (3,), voxel_size)
        Per shown frame.
    structures : sequence of ((J, 3) float64, (J,) int64)
        Per shown frame, world positions (metres) and parents.
    frames : sequence of int
        Frame numbers (titles).
    branches : sequence of str or None
        Branch label of each joint (colours).
    dpi : int
    max_points : int
        At most this many voxel centres drawn per hull view.
    """
    cameras = list(cameras)
    colors = branch_colors(branches)
    # Each frame cropped to its own box: the person as large as the panel allows.
    panels = [_camera_panels(cameras, [m], [st], colors, _thickness(cameras)) if cameras else []
              for m, st in zip(masks, structures)]
    n, ncol = len(frames), len(_VIEWS) + len(cameras)
    fig, axes = plt.subplots(max(n, 1), ncol, figsize=(2.6 * ncol, 3.0 * max(n, 1)), squeeze=False,
                             layout="constrained")
    for row, frame in enumerate(frames):
        occupancy, origin, voxel_size = hulls[row]
        pts = _voxel_points(occupancy, origin, voxel_size, max_points) * 1000.0
        positions, parents = structures[row]
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3) * 1000.0
        parents = np.asarray(parents, dtype=np.int64)
        child = np.flatnonzero(parents >= 0)
        for col, (h, v, name) in enumerate(_VIEWS):
            ax = axes[row, col]
            ax.scatter(pts[:, h], pts[:, v], s=2, color="0.8", linewidths=0)
            segs = np.stack([positions[parents[child]][:, [h, v]], positions[child][:, [h, v]]], axis=1)
            ax.add_collection(LineCollection(segs, colors=colors[child] / 255.0, linewidths=1.8, zorder=2))
            ax.scatter(positions[:, h], positions[:, v], s=8, c=colors / 255.0, zorder=3)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"frame {frame}, {name}", fontsize=8)
            ax.tick_params(labelsize=6)
        for c, cam in enumerate(cameras):
            ax = axes[row, len(_VIEWS) + c]
            ax.imshow(panels[row][c][0], interpolation="antialiased")
            ax.set_title(f"frame {frame}, camera {cam.id}", fontsize=8)
            ax.axis("off")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)


def animate_overlay(path, cameras, masks, structures, *, frames, branches, fps=10.0):
    """A GIF of the structure reprojected onto a few cameras' silhouettes.

    Parameters
    ----------
    path : str or Path
        GIF to write.
    cameras : sequence of Camera
    masks : sequence of sequences of (H, W) array or None
        Per animated frame, one silhouette per camera.
    structures : sequence of ((J, 3) float64, (J,) int64)
        Per animated frame, world positions (metres) and parents.
    frames : sequence of int
        Frame numbers (written in the picture).
    branches : sequence of str or None
    fps : float
        Frame rate of the GIF.
    """
    cameras = list(cameras)
    if not frames:
        raise ValueError("animate_overlay needs at least one frame")
    panels = _camera_panels(cameras, masks, structures, branch_colors(branches), _thickness(cameras))
    images = []
    for k, frame in enumerate(frames):
        tiles = []
        for pictures in panels:
            pic = pictures[k]
            width = max(1, int(round(pic.shape[1] * _GIF_HEIGHT_PX / pic.shape[0])))
            tiles.append(cv2.resize(pic, (width, _GIF_HEIGHT_PX), interpolation=cv2.INTER_AREA))
        image = np.ascontiguousarray(np.concatenate(tiles, axis=1))
        cv2.putText(image, f"frame {frame}", (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        images.append(Image.fromarray(image))
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000.0 / fps)), loop=0)
