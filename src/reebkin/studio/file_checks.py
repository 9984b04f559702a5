"""Checks of per-frame files: masks, videos, volumes and meshes."""

from pathlib import Path

import numpy as np

from .problem import Problem

__all__ = ["check_mask", "check_mask_areas", "check_video", "check_volume", "check_mesh", "ALL_WHITE_SHARE",
           "AREA_OUTLIER_RATIO", "AREA_MIN_CAMERAS"]

# A mask with at least this share of its pixels set is "all white": it constrains nothing.
ALL_WHITE_SHARE = 0.99
# A mask whose area, relative to its camera's usual area, is this many times smaller or larger than
# the other cameras' in the same frame disagrees with them (a bad segmentation, not the motion).
AREA_OUTLIER_RATIO = 2.0
# Fewer cameras than this give no reliable consensus for a frame.
AREA_MIN_CAMERAS = 4

_error, _warning = Problem.error, Problem.warning


def check_mask(mask, *, camera, frame, file, width=None, height=None, empty_is_error=False):
    """Problems of one silhouette: wrong size, empty, all white.

    Parameters
    ----------
    mask : (h, w) or (h, w, c) array, or None
        The decoded mask (non-zero = subject; a colour mask counts a pixel set in any channel, as
        :func:`reebkin.studio.read_mask` reads it); None when the file cannot be read.
    camera : str
    frame : int
    file : str
    width, height : int, optional
        The calibrated image size.
    empty_is_error : bool
        Whether an empty mask stops the run (``hull.missing_silhouette: error``).

    Examples
    --------
    >>> [p.message for p in check_mask(np.full((4, 4), 255, np.uint8), camera="c", frame=0, file="m.png")]
    ['the mask is all white (the subject fills the view, or the mask is inverted)']
    """
    if mask is None:
        return [_error(file, camera, frame, "cannot be read as an image", "re-export it as an 8-bit PNG")]
    mask = np.asarray(mask)
    if mask.ndim == 3:
        mask = mask.max(axis=2)
    if mask.ndim != 2:
        return [_error(file, camera, frame, f"mask has shape {mask.shape}, not an image",
                       "save masks as 0/255 images")]
    problems = []
    if width is not None and mask.shape != (height, width):
        problems.append(_error(file, camera, frame, f"image is {mask.shape[1]}x{mask.shape[0]} but the "
                               f"calibration says {width}x{height}", "fix the images or the calibration"))
    share = np.count_nonzero(mask) / max(mask.size, 1)
    if share == 0:
        fix = ("supply the mask or set hull.missing_silhouette: skip_camera" if empty_is_error
               else "the hull carves this frame without this camera")
        problems.append(Problem("error" if empty_is_error else "warning", str(file), str(camera), frame,
                                "the mask is empty", fix))
    elif share >= ALL_WHITE_SHARE:
        problems.append(_warning(file, camera, frame, "the mask is all white (the subject fills the view, "
                                 "or the mask is inverted)", "it constrains nothing: check it"))
    return problems


def check_mask_areas(areas, *, files=None):
    """Warnings for masks whose area disagrees with the other cameras' in the same frame.

    Parameters
    ----------
    areas : mapping of (camera, frame) to int
        Silhouette pixels of each non-empty mask.
    files : mapping of (camera, frame) to str, optional
        The mask files, named in the warnings.

    Returns
    -------
    problems : list of Problem
        A warning per outlying mask, in camera then frame order.

    Notes
    -----
    Each camera's areas are divided by their median over the frames (a camera near the subject sees
    it larger); in each frame the median of those ratios over the cameras is the consensus, and a
    mask whose ratio differs from it by more than ``AREA_OUTLIER_RATIO`` times is an outlier. The
    subject's motion changes every camera's area together, so it does not move the ratios apart.

    Examples
    --------
    >>> areas = {(c, f): 100 for c in "abcde" for f in range(4)}
    >>> areas[("c", 2)] = 30
    >>> [(p.camera, p.frame) for p in check_mask_areas(areas)]
    [('c', 2)]
    """
    files = files or {}
    cameras = sorted({c for c, _ in areas})
    frames = sorted({f for _, f in areas})
    usual = {c: float(np.median([a for (cc, _), a in areas.items() if cc == c])) for c in cameras}
    problems = []
    for frame in frames:
        ratios = {c: areas[(c, frame)] / usual[c] for c in cameras if (c, frame) in areas and usual[c] > 0}
        if len(ratios) < AREA_MIN_CAMERAS:
            continue
        consensus = float(np.median(list(ratios.values())))
        for c, r in ratios.items():
            if r > 0 and consensus > 0 and max(r / consensus, consensus / r) > AREA_OUTLIER_RATIO:
                what = "smaller" if r < consensus else "larger"
                problems.append(_warning(files.get((c, frame), ""), c, frame,
                                         f"the mask is {max(r / consensus, consensus / r):.1f} times {what} than "
                                         "the other cameras' masks of this frame suggest",
                                         "check it (hull.max_rejections tolerates a bad mask)"))
    return sorted(problems, key=lambda p: (p.camera, p.frame))


def check_video(path, *, camera, frames, first_frame=0, width=None, height=None):
    """Problems of one camera's video: unreadable, too short, wrong size.

    The frame count OpenCV reports is checked, then the last frame needed is read (a truncated file
    may report more frames than it holds).

    Parameters
    ----------
    path : str or Path
    camera : str
    frames : sequence of int
        The listed frames, increasing; frame ``n`` is the video's frame ``n - first_frame``.
    first_frame : int
        The frame number of the video's first frame (the manifest's ``video_first_frame``).
    width, height : int, optional

    Returns
    -------
    problems : list of Problem
    """
    import cv2

    path, frames = Path(path), list(frames)
    n = frames[-1] - first_frame + 1 if frames else 0
    if n <= 0:
        return []

    def first_missing(count):
        return next(f for f in frames if f - first_frame >= count)

    if not path.is_file():
        return [_error(path, camera, None, "video not found", "add the camera's video or fix the path")]
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            return [_error(path, camera, None, "video cannot be opened", "re-encode it (MJPG .avi or H.264 .mp4)")]
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        if 0 < count < n:
            return [_error(path, camera, first_missing(count), f"video has {count} frames but the manifest "
                           f"needs {n}", "re-export the video or shorten 'frames'")]
        capture.set(cv2.CAP_PROP_POS_FRAMES, n - 1)
        ok, image = capture.read()
        if not ok:
            # Seeking may fail on some codecs: read through to be sure.
            capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            read = 0
            while read < n and capture.grab():
                read += 1
            if read < n:
                return [_error(path, camera, first_missing(read), f"video holds only {read} readable frames but "
                               f"the manifest needs {n} (truncated?)", "re-export the video or shorten 'frames'")]
            ok, image = capture.retrieve()
    finally:
        capture.release()
    if ok and width is not None and image.shape[:2] != (height, width):
        return [_error(path, camera, None, f"video is {image.shape[1]}x{image.shape[0]} but the calibration "
                       f"says {width}x{height}", "fix the video or the calibration")]
    return []


def check_volume(path, *, frame):
    """Problems of one per-frame volume ``.npz`` (occupancy, origin, voxel_size).

    Examples
    --------
    >>> check_volume("/nonexistent.npz", frame=3)[0].message
    'volume file not found'
    """
    path = Path(path)
    if not path.is_file():
        return [_error(path, None, frame, "volume file not found", "add it or remove the frame from 'frames'")]
    try:
        if path.suffix == ".mat":
            from scipy.io import loadmat

            fields = {k: np.asarray(v) for k, v in loadmat(str(path)).items() if not k.startswith("__")}
            fields = {k: v.ravel() if k != "occupancy" else v for k, v in fields.items()}
        else:
            with np.load(path) as data:
                fields = {k: np.asarray(data[k]) for k in data.files}
    except Exception as exc:  # noqa: BLE001 - numpy and scipy raise several types for a bad file
        return [_error(path, None, frame, f"cannot be read ({type(exc).__name__})",
                       "write .npz (numpy.savez) or .mat with occupancy, origin, voxel_size")]
    problems = []
    for key in ("occupancy", "origin", "voxel_size"):
        if key not in fields:
            problems.append(_error(path, None, frame, f"has no '{key}' array",
                                   "save occupancy (nx,ny,nz) bool, origin (3,) and voxel_size () metres"))
    if problems:
        return problems
    occ, origin, voxel = fields["occupancy"], fields["origin"], fields["voxel_size"]
    if occ.ndim != 3 or occ.dtype.kind not in "biu":
        problems.append(_error(path, None, frame, f"occupancy is {occ.dtype} of shape {occ.shape}",
                               "make it a 3-D bool (or 0/1 integer) grid indexed [x, y, z]"))
    elif not occ.any():
        problems.append(_error(path, None, frame, "occupancy is empty", "check the volume or drop the frame"))
    if origin.shape != (3,) or not np.all(np.isfinite(origin)) or origin.dtype.kind not in "fiu":
        problems.append(_error(path, None, frame, f"origin has shape {origin.shape}",
                               "make it the (3,) world centre of voxel [0, 0, 0], metres"))
    if voxel.size != 1 or voxel.dtype.kind not in "fiu" or not float(voxel.reshape(-1)[0]) > 0:
        problems.append(_error(path, None, frame, f"voxel_size is {voxel.reshape(-1)[:3].tolist()}",
                               "make it one positive number, metres"))
    return problems


def check_mesh(path, *, frame):
    """Problems of one per-frame mesh (read with Open3D, as the mesh stage reads it): missing or empty."""
    path = Path(path)
    if not path.is_file():
        return [_error(path, None, frame, "mesh file not found", "add it or remove the frame from 'frames'")]
    import open3d as o3d

    mesh = o3d.io.read_triangle_mesh(str(path))
    if len(mesh.vertices) == 0 or len(mesh.triangles) == 0:
        return [_error(path, None, frame, "mesh has no triangles (unreadable or empty)",
                       "re-export it as a triangle mesh (.ply or .obj)")]
    return []
