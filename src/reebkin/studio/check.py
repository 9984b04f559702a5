"""Pre-flight check of a studio or dataset directory: every problem at once, before a run.

:func:`check_studio` reads a directory's manifest, calibration and per-frame files and returns one
:class:`Problem` per thing that is wrong, each naming its file, camera and frame and saying how to
fix it. A problem of severity ``"error"`` means a run cannot succeed; a ``"warning"`` is something
the run survives but the user should know (a camera whose mask is all white constrains nothing).

The checks are also functions on plain inputs (a :class:`reebkin.camera.Camera`, a mask array, a
file path) so that each can be tested, and used by a loader, on its own:

- :func:`check_manifest`: keys, types and values of the parsed manifest mapping;
- :func:`check_camera`: R a rotation (orthonormal and det +1), K with positive focals and its
  principal point inside the image;
- :func:`check_camera_sets`: cameras of the manifest against those of the calibration;
- :func:`check_mask`: size against the calibration, empty and all-white masks;
- :func:`check_video`: a video that cannot be opened, or has fewer frames than listed;
- :func:`check_views`: cameras whose view misses the capture volume;
- :func:`check_volume`, :func:`check_mesh`: per-frame volumes and meshes.

Two layouts are read: the legacy one (``dataset.json`` + ``calibration.json`` +
``videos/``/``images/``/``silhouettes/``/``backgrounds/``, as ``reebkin synth`` writes it) and a
``dataset.yaml`` manifest (see ``DESIGN.md``) whose paths are format patterns over ``{camera}``
and ``{frame}``.
"""

import dataclasses
import json
import logging
import math
import string
from pathlib import Path

import numpy as np

from ..camera import FOCAL_MIN, ROTATION_TOL, Camera, camera_center, project

__all__ = ["Problem", "check_studio", "check_manifest", "check_camera", "check_camera_sets",
           "check_mask", "check_video", "check_views", "check_volume", "check_mesh", "format_table",
           "SEVERITIES", "MANIFEST_KEYS", "INPUT_KINDS", "UP_AXES", "CALIBRATION_FORMATS"]

log = logging.getLogger(__name__)

SEVERITIES = ("error", "warning")
# Keys of dataset.yaml. INPUT_KINDS are path patterns over {camera} and {frame}.
INPUT_KINDS = ("silhouettes", "videos", "images", "backgrounds", "volumes", "meshes")
MANIFEST_KEYS = ("name", "fps", "frames", "cameras", "up", "unit", "calibration") + INPUT_KINDS
UP_AXES = ("x", "y", "z", "-x", "-y", "-z")
CALIBRATION_FORMATS = ("opencv", "pmatrix", "panoptic")
VIDEO_SUFFIXES = (".avi", ".mp4", ".mkv", ".mov")

# A mask with at least this share of its pixels set is "all white": it constrains nothing.
ALL_WHITE_SHARE = 0.99
# The principal point may lie this share of the image size outside the image before it is an error
# (a cropped sensor puts it off-centre, never far outside).
PRINCIPAL_MARGIN = 0.25
# The search region for the common view: the box of the camera centres widened by this share of its
# largest side on every side.
VIEW_REGION_PAD = 0.25
# Lattice points per axis of the view check.
VIEW_LATTICE = 21
# Missing frames listed by number in a message before "..." .
LISTED_FRAMES = 6

_FIELDS = ("severity", "file", "camera", "frame", "problem", "fix")


@dataclasses.dataclass(frozen=True)
class Problem:
    """One problem found in a studio.

    Attributes
    ----------
    severity : {"error", "warning"}
        An error means a run cannot succeed.
    file : str
        The file it comes from ("" when none).
    camera : str
        The camera id ("" when it concerns no one camera).
    frame : int or None
        The frame (None when it concerns no one frame).
    message : str
        What is wrong.
    fix : str
        What to do.

    Examples
    --------
    >>> p = Problem("error", "calibration.json", "c01", None, "K has fx = 0", "set the focal length")
    >>> p.line()
    "calibration.json: camera 'c01': K has fx = 0; set the focal length"
    """

    severity: str
    file: str
    camera: str
    frame: int | None
    message: str
    fix: str

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity must be one of {SEVERITIES}, got {self.severity!r}")

    def line(self):
        """The problem as one line: file, camera, frame, message; fix."""
        where = [self.file] if self.file else []
        if self.camera:
            where.append(f"camera '{self.camera}'")
        if self.frame is not None:
            where.append(f"frame {self.frame}")
        return ": ".join(where + [f"{self.message}; {self.fix}"])


def _error(file, camera, frame, message, fix):
    return Problem("error", str(file or ""), str(camera or ""), frame, message, fix)


def _warning(file, camera, frame, message, fix):
    return Problem("warning", str(file or ""), str(camera or ""), frame, message, fix)


def format_table(problems):
    """The problems as one aligned text table (severity, file, camera, frame, problem, fix).

    Examples
    --------
    >>> print(format_table([Problem("warning", "a.png", "c0", 3, "all white", "check it")]))
    severity  file   camera  frame  problem    fix
    warning   a.png  c0      3      all white  check it
    """
    rows = [_FIELDS] + [(p.severity, p.file, p.camera, "" if p.frame is None else str(p.frame),
                         p.message, p.fix) for p in problems]
    widths = [max(len(r[i]) for r in rows) for i in range(len(_FIELDS))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


# --------------------------------------------------------------------------- manifest


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _pattern_fields(pattern):
    """The field names of a format pattern, or None when it is not a valid pattern."""
    try:
        return {name.split(".")[0].split("[")[0] for _, name, _, _ in string.Formatter().parse(pattern)
                if name is not None}
    except ValueError:
        return None


def check_manifest(data, *, file, legacy=False):
    """Problems of a parsed manifest mapping (``dataset.yaml`` or ``dataset.json``).

    Parameters
    ----------
    data : object
        What the manifest file parsed to.
    file : str or Path
        Named in the problems.
    legacy : bool
        A ``dataset.json`` (extra keys such as ``source`` or ``seed`` are allowed, paths are fixed).

    Returns
    -------
    problems : list of Problem

    Examples
    --------
    >>> data = {"fps": 25, "frames": [0, 1.5], "cameras": ["a"], "silhouettes": "{camera}/{frame}.png"}
    >>> [p.message for p in check_manifest(data, file="dataset.yaml")]
    ["no 'calibration' key", "'frames' holds 1.5, not an integer"]
    """
    if not isinstance(data, dict):
        return [_error(file, None, None, f"is a {type(data).__name__}, not a mapping of keys",
                       "write 'fps:', 'frames:', 'cameras:' ... at the top level")]
    problems = []
    if not legacy:
        for key in data:
            if key not in MANIFEST_KEYS:
                problems.append(_error(file, None, None, f"unknown key '{key}'",
                                       f"remove it or use one of {list(MANIFEST_KEYS)}"))
    for key in ("fps", "frames", "cameras") + (() if legacy else ("calibration",)):
        if key not in data:
            problems.append(_error(file, None, None, f"no '{key}' key", f"add '{key}' (see README.md)"))
    if "fps" in data and not (_is_number(data["fps"]) and data["fps"] > 0):
        problems.append(_error(file, None, None, f"'fps' is {data['fps']!r}", "make it a positive number"))
    problems += _frame_problems(data.get("frames"), file) if "frames" in data else []
    problems += _camera_list_problems(data.get("cameras"), file) if "cameras" in data else []
    if "up" in data and data["up"] not in UP_AXES:
        problems.append(_error(file, None, None, f"'up' is {data['up']!r}", f"use one of {list(UP_AXES)}"))
    if "unit" in data and not (_is_number(data["unit"]) and data["unit"] > 0):
        problems.append(_error(file, None, None, f"'unit' is {data['unit']!r}",
                               "make it the positive number of metres per world unit"))
    if not legacy:
        problems += _calibration_key_problems(data.get("calibration"), file) if "calibration" in data else []
        problems += _input_problems(data, file)
    return problems


def _frame_problems(frames, file):
    if not isinstance(frames, list) or not frames:
        return [_error(file, None, None, f"'frames' is {frames!r:.40}",
                       "make it a non-empty list of integers, e.g. [0, 1, 2]")]
    problems = []
    for value in frames:
        if not _is_int(value):
            what = f"{value!r}" if not isinstance(value, str) else f"the string {value!r}"
            problems.append(_error(file, None, None, f"'frames' holds {what}, not an integer",
                                   "list integer frame numbers (no quotes, no decimals)"))
    ints = [f for f in frames if _is_int(f)]
    seen, dup = set(), []
    for f in ints:
        if f in seen and f not in dup:
            dup.append(f)
        seen.add(f)
    for f in dup:
        problems.append(_error(file, None, f, "listed more than once in 'frames'", "list each frame once"))
    if any(f < 0 for f in ints):
        problems.append(_error(file, None, min(ints), "negative frame number", "frames must be >= 0"))
    return problems


def _camera_list_problems(cameras, file):
    if not isinstance(cameras, list) or not cameras:
        return [_error(file, None, None, f"'cameras' is {cameras!r:.40}",
                       "make it a non-empty list of camera ids, e.g. [cam00, cam01]")]
    problems, seen = [], set()
    for cid in cameras:
        if not isinstance(cid, (str, int)) or isinstance(cid, bool) or str(cid) == "" or "/" in str(cid):
            problems.append(_error(file, None, None, f"camera id {cid!r} is not a plain name",
                                   "use ids of letters, digits, '_' or '-'"))
        elif str(cid) in seen:
            problems.append(_error(file, cid, None, "listed more than once in 'cameras'", "list each camera once"))
        seen.add(str(cid))
    return problems


def _calibration_key_problems(calibration, file):
    if not isinstance(calibration, dict):
        return [_error(file, None, None, f"'calibration' is {calibration!r:.40}",
                       "write calibration: {format: opencv, path: calibration.json}")]
    problems = []
    for key in calibration:
        if key not in ("format", "path"):
            problems.append(_error(file, None, None, f"unknown key 'calibration.{key}'", "use 'format' and 'path'"))
    if calibration.get("format") not in CALIBRATION_FORMATS:
        problems.append(_error(file, None, None, f"'calibration.format' is {calibration.get('format')!r}",
                               f"use one of {list(CALIBRATION_FORMATS)}"))
    path = calibration.get("path")
    if not isinstance(path, str) or not path:
        problems.append(_error(file, None, None, "no 'calibration.path'", "give the calibration file's path"))
    elif not (_pattern_fields(path) or set()) <= {"camera"}:
        problems.append(_error(file, None, None, f"'calibration.path' {path!r} uses fields other than {{camera}}",
                               "use only {camera} in it"))
    return problems


def _input_problems(data, file):
    problems = []
    allowed = {"videos": {"camera"}, "backgrounds": {"camera"}, "volumes": {"frame"}, "meshes": {"frame"}}
    for kind in INPUT_KINDS:
        if kind not in data:
            continue
        pattern = data[kind]
        fields = _pattern_fields(pattern) if isinstance(pattern, str) else None
        want = allowed.get(kind, {"camera", "frame"})
        if fields is None:
            problems.append(_error(file, None, None, f"'{kind}' is {pattern!r:.40}, not a path pattern",
                                   "write a path such as \"{camera}/{frame:06d}.png\""))
        elif not fields <= want or (kind not in ("videos", "backgrounds") and "frame" not in fields):
            problems.append(_error(file, None, None, f"'{kind}' pattern {pattern!r} has fields {sorted(fields)}",
                                   f"use {sorted(want)} (with 'frame' for a per-frame file)"))
    sources = [k for k in ("silhouettes", "videos", "images", "volumes", "meshes") if k in data]
    if not sources:
        problems.append(_error(file, None, None, "no input given",
                               "add one of 'silhouettes', 'videos', 'images', 'volumes' or 'meshes'"))
    if ("videos" in data or "images" in data) and "silhouettes" not in data and "backgrounds" not in data:
        problems.append(_error(file, None, None, "videos/images without 'backgrounds'",
                               "add a background plate per camera, or give 'silhouettes'"))
    return problems


# --------------------------------------------------------------------------- cameras


def check_camera(camera, *, file):
    """Problems of one calibrated camera: R, K and the image size.

    Examples
    --------
    >>> K = np.array([[0., 0, 2], [0, 2, 2], [0, 0, 1]])
    >>> cam = Camera("c", 4, 4, K, np.zeros(5), np.diag([1., 2, 0.5]), np.zeros(3))
    >>> [p.message[:24] for p in check_camera(cam, file="calib.json")]
    ['R is not a rotation (|R^', 'K has fx = 0 (focal leng']
    """
    problems = []
    R, K = np.asarray(camera.R, np.float64), np.asarray(camera.K, np.float64)
    off = float(np.abs(R.T @ R - np.eye(3)).max())
    if off > ROTATION_TOL:
        problems.append(_error(file, camera.id, None, f"R is not a rotation (|R^T R - I| = {off:.2g}: sheared "
                               "or scaled)", "give a rotation matrix (re-orthonormalise R, e.g. by its SVD)"))
    elif np.linalg.det(R) < 0:
        problems.append(_error(file, camera.id, None, "R is not a rotation (det -1: a reflection)",
                               "flip the sign of one axis consistently in R and t"))
    for name, value in (("fx", K[0, 0]), ("fy", K[1, 1])):
        if not value > FOCAL_MIN:
            problems.append(_error(file, camera.id, None, f"K has {name} = {value:g} (focal length not positive)",
                                   "set the focal length in pixels"))
    w, h = camera.width, camera.height
    cx, cy = K[0, 2], K[1, 2]
    if not (-PRINCIPAL_MARGIN * w <= cx <= (1 + PRINCIPAL_MARGIN) * w
            and -PRINCIPAL_MARGIN * h <= cy <= (1 + PRINCIPAL_MARGIN) * h):
        problems.append(_error(file, camera.id, None, f"principal point ({cx:g}, {cy:g}) lies outside the "
                               f"{w}x{h} image", "check K (cx, cy in pixels) and the image size"))
    return problems


def check_camera_sets(listed, calibrated, *, manifest_file, calibration_file):
    """Cameras listed in the manifest but not calibrated (errors), and the reverse (warnings).

    Examples
    --------
    >>> [(p.severity, p.camera) for p in check_camera_sets(["a", "b"], ["b", "c"],
    ...                                                    manifest_file="m", calibration_file="c")]
    [('error', 'a'), ('warning', 'c')]
    """
    listed, calibrated = [str(c) for c in listed], [str(c) for c in calibrated]
    problems = [_error(calibration_file, c, None, "listed in the manifest but not in the calibration",
                       f"calibrate it or remove it from 'cameras' in {manifest_file}")
                for c in listed if c not in calibrated]
    problems += [_warning(calibration_file, c, None, "calibrated but not listed in the manifest, so unused",
                          f"add it to 'cameras' in {manifest_file} to use it")
                 for c in calibrated if c not in listed]
    return problems


def _view_region(cameras):
    centres = np.array([camera_center(c) for c in cameras])
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    pad = VIEW_REGION_PAD * max(float((hi - lo).max()), 1.0)
    return lo - pad, hi + pad


def _lattice(lo, hi, n):
    axes = [np.linspace(lo[i], hi[i], n) for i in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _sees(camera, points):
    uv, z = project(camera, points)
    with np.errstate(invalid="ignore"):
        return (z > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < camera.width) & (uv[:, 1] >= 0) & (uv[:, 1] < camera.height)


def check_views(cameras, *, bounds=None, file):
    """Cameras whose view misses the capture volume.

    Parameters
    ----------
    cameras : sequence of Camera
        In the library's world frame (Y up, metres).
    bounds : (6,) float, optional
        The capture volume ``[xmin, ymin, zmin, xmax, ymax, zmax]`` (``hull.bounds``). Default: the
        region the other cameras all see (or, when no region is seen by all of them, by the most).
    file : str
        The calibration file, named in the problems.

    Returns
    -------
    problems : list of Problem
        An error for each camera that sees no point of the volume (saying whether it points away).

    Notes
    -----
    Without `bounds`, a bad camera shrinks the others' common view, so that a good camera may miss
    the common view of the rest (which includes the bad one). The culprits are therefore found one at
    a time: of the cameras that see nothing of the others' common view, the one whose removal leaves
    the largest common view is flagged and left out, and the search repeats on the rest.

    Examples
    --------
    >>> K = np.array([[50., 0, 20], [0, 50, 20], [0, 0, 1]])
    >>> good = Camera("a", 40, 40, K, np.zeros(5), np.eye(3), np.array([0., 0, 2]))
    >>> away = Camera("b", 40, 40, K, np.zeros(5), np.diag([-1., 1, -1]), np.array([0., 0, -2]))
    >>> [p.camera for p in check_views([good, away], bounds=(-.1, -.1, -.1, .1, .1, .1), file="c")]
    ['b']
    """
    cameras = list(cameras)
    if bounds is not None:
        b = np.asarray(bounds, np.float64)
        points = _lattice(b[:3], b[3:], 9)
        what = f"hull.bounds {np.round(b, 3).tolist()}"
        return [_miss(file, cam, points, what) for cam in cameras if not _sees(cam, points).any()]
    if len(cameras) < 2:
        return []
    points = _lattice(*_view_region(cameras), VIEW_LATTICE)
    seen = np.array([_sees(c, points) for c in cameras])
    active, problems = list(range(len(cameras))), []
    while len(active) >= 2:
        regions = {}
        for i in active:
            others = seen[[j for j in active if j != i]]
            # Several bad cameras may leave no point that all the others see: take the points most see.
            count = others.sum(axis=0)
            regions[i] = count == count.max() if count.max() > 0 else count > 0
        culprits = [i for i in active if regions[i].any() and not (seen[i] & regions[i]).any()]
        if not culprits:
            break
        worst = max(culprits, key=lambda i: int(regions[i].sum()))
        problems.append(_miss(file, cameras[worst], points[regions[worst]], "the region the other cameras see"))
        active.remove(worst)
    return problems


def _miss(file, camera, volume, what):
    depth = (np.asarray(camera.R) @ volume.mean(axis=0) + np.asarray(camera.t))[2]
    how = "points away from" if depth <= 0 else "sees no point of"
    return _error(file, camera.id, None, f"{how} {what} (its view misses the capture volume)",
                  "fix its R and t (world to camera), or hull.bounds")


# --------------------------------------------------------------------------- per-frame files


def check_mask(mask, *, camera, frame, file, width=None, height=None, empty_is_error=False):
    """Problems of one silhouette: wrong size, empty, all white.

    Parameters
    ----------
    mask : (h, w) array or None
        The decoded mask (non-zero = subject); None when the file cannot be read.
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
    if mask.ndim != 2:
        return [_error(file, camera, frame, f"mask has shape {mask.shape}, not one channel",
                       "save masks as single-channel 0/255 images")]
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


def check_video(path, *, camera, frames, width=None, height=None):
    """Problems of one camera's video: unreadable, too short, wrong size.

    The frame count OpenCV reports is checked, then the last frame needed is read (a truncated file
    may report more frames than it holds).

    Parameters
    ----------
    path : str or Path
    camera : str
    frames : sequence of int
        The listed frames; video frame ``i`` is ``frames[i]``.
    width, height : int, optional

    Returns
    -------
    problems : list of Problem
    """
    import cv2

    path, n = Path(path), len(frames)
    if not path.is_file():
        return [_error(path, camera, None, "video not found", "add the camera's video or fix the path")]
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened():
            return [_error(path, camera, None, "video cannot be opened", "re-encode it (MJPG .avi or H.264 .mp4)")]
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        if 0 < count < n:
            return [_error(path, camera, frames[count], f"video has {count} frames but the manifest lists {n}",
                           "re-export the video or shorten 'frames'")]
        capture.set(cv2.CAP_PROP_POS_FRAMES, n - 1)
        ok, image = capture.read()
        if not ok:
            # Seeking may fail on some codecs: read through to be sure.
            capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            read = 0
            while read < n and capture.grab():
                read += 1
            if read < n:
                return [_error(path, camera, frames[read], f"video holds only {read} readable frames but the "
                               f"manifest lists {n} (truncated?)", "re-export the video or shorten 'frames'")]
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
        with np.load(path) as data:
            fields = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError, EOFError) as exc:
        return [_error(path, None, frame, f"cannot be read as .npz ({exc})", "re-write it with numpy.savez")]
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
    """Problems of one per-frame mesh (PLY, OBJ, OFF or STL): missing, unreadable or empty."""
    path = Path(path)
    if not path.is_file():
        return [_error(path, None, frame, "mesh file not found", "add it or remove the frame from 'frames'")]
    if path.suffix.lower() == ".ply":
        from ..mesh.plyio import read_ply

        try:
            vertices, faces = read_ply(path)
        except Exception as exc:  # noqa: BLE001 - any reader failure is the file's problem
            return [_error(path, None, frame, f"cannot be read as PLY ({str(exc)[:60]})", "re-export the mesh")]
    else:
        import open3d as o3d

        mesh = o3d.io.read_triangle_mesh(str(path))
        vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.triangles)
    if len(vertices) == 0 or len(faces) == 0:
        return [_error(path, None, frame, "mesh has no triangles (unreadable or empty)",
                       "re-export it as a triangle mesh")]
    return []


# --------------------------------------------------------------------------- the whole studio


@dataclasses.dataclass(frozen=True)
class _Layout:
    """What the checks need from a manifest, in either layout."""

    manifest: Path
    directory: Path
    frames: tuple
    cameras: tuple
    calibration_format: str
    calibration_path: str
    patterns: dict


def _read_manifest(directory, manifest):
    """(problems, layout or None) of a directory's manifest."""
    import yaml

    directory = Path(directory)
    if manifest is None:
        candidates = [directory / "dataset.yaml", directory / "dataset.yml", directory / "dataset.json"]
        manifest = next((c for c in candidates if c.is_file()), None)
        if manifest is None:
            if not directory.is_dir():
                return [_error(directory, None, None, "not a directory", "give the studio's directory")], None
            return [_error(directory / "dataset.yaml", None, None, "no manifest (dataset.yaml or dataset.json)",
                           "write dataset.yaml (see README.md, 'Bring your own studio')")], None
    manifest = Path(manifest)
    if not manifest.is_file():
        return [_error(manifest, None, None, "manifest not found", "give an existing dataset.yaml")], None
    legacy = manifest.suffix == ".json"
    try:
        text = manifest.read_text()
        data = json.loads(text) if legacy else yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        return [_error(manifest, None, None, f"not valid JSON ({exc.msg} at line {exc.lineno})",
                       "fix the syntax")], None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        return [_error(manifest, None, None, f"not valid YAML ({getattr(exc, 'problem', None) or exc}{where})",
                       "fix the syntax")], None
    except (OSError, UnicodeDecodeError) as exc:
        return [_error(manifest, None, None, f"cannot be read ({exc})", "make it a readable text file")], None
    problems = check_manifest(data, file=manifest, legacy=legacy)
    if not isinstance(data, dict):
        return problems, None
    frames = data.get("frames") if isinstance(data.get("frames"), list) else []
    cameras = data.get("cameras") if isinstance(data.get("cameras"), list) else []
    layout = _Layout(manifest=manifest, directory=directory,
                     frames=tuple(dict.fromkeys(f for f in frames if _is_int(f))),
                     cameras=tuple(dict.fromkeys(str(c) for c in cameras if isinstance(c, (str, int)))),
                     calibration_format="opencv", calibration_path="calibration.json",
                     patterns=_legacy_patterns(directory, cameras) if legacy else {})
    if not legacy:
        cal = data.get("calibration") if isinstance(data.get("calibration"), dict) else {}
        patterns = {k: data[k] for k in INPUT_KINDS if isinstance(data.get(k), str)
                    and not any(p.message.startswith(f"'{k}'") for p in problems)}
        layout = dataclasses.replace(layout, calibration_format=cal.get("format"),
                                     calibration_path=cal.get("path"), patterns=patterns)
    return problems, layout


def _legacy_patterns(directory, cameras):
    """The input patterns of a dataset.json directory (silhouettes first, as the workflow uses them)."""
    if (directory / "silhouettes").is_dir():
        return {"silhouettes": "silhouettes/{camera}/{frame:06d}.png"}
    patterns = {"backgrounds": "backgrounds/{camera}.png"}
    cam = str(cameras[0]) if cameras else ""
    videos = [s for s in VIDEO_SUFFIXES if (directory / "videos" / f"{cam}{s}").is_file()]
    if videos or not (directory / "images").is_dir():
        patterns["videos"] = "videos/{camera}" + (videos[0] if videos else VIDEO_SUFFIXES[0])
    else:
        patterns["images"] = "images/{camera}/{frame:06d}.png"
    return patterns


def _read_cameras(layout, listed):
    """(problems, cameras) of the calibration; cameras that could not be read are left out."""
    path = layout.directory / layout.calibration_path if layout.calibration_path else None
    if path is None or layout.calibration_format not in CALIBRATION_FORMATS:
        return [], []
    if layout.calibration_format == "opencv" and path.suffix == ".json":
        return _read_opencv_json(path)
    from ..errors import ReebkinError

    try:
        from . import calibration as studio_calibration
    except ImportError:
        return [_error(path, None, None, f"calibration format '{layout.calibration_format}' is not readable "
                       "by this version", "use format opencv with a calibration.json")], []
    try:
        cameras = studio_calibration.load_cameras(path_pattern=str(path), format=layout.calibration_format,
                                                  cameras=listed)
    except ReebkinError as exc:
        return [_error(path, None, None, str(exc), "fix the calibration")], []
    return [], list(cameras)


def _read_opencv_json(path):
    """Cameras of a calibration.json, each malformed camera a problem (not the first one only)."""
    if not path.is_file():
        return [_error(path, None, None, "calibration file not found",
                       "add it, or fix 'calibration.path' in the manifest")], []
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        return [_error(path, None, None, f"not valid JSON ({getattr(exc, 'msg', exc)})", "fix the syntax")], []
    entries = data.get("cameras") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        return [_error(path, None, None, "no 'cameras' list", 'write {"cameras": [{"id", "K", ...}, ...]}')], []
    problems, cameras, seen = [], [], set()
    shapes = {"K": (3, 3), "dist": (5,), "R": (3, 3), "t": (3,)}
    for i, entry in enumerate(entries):
        cid = str(entry.get("id", f"#{i}")) if isinstance(entry, dict) else f"#{i}"
        if not isinstance(entry, dict):
            problems.append(_error(path, cid, None, "camera entry is not a mapping", "write {\"id\": ..., \"K\": ...}"))
            continue
        if cid in seen:
            problems.append(_error(path, cid, None, "camera id appears twice", "make the ids unique"))
            continue
        seen.add(cid)
        arrays, bad = {}, False
        for key, shape in shapes.items():
            try:
                arr = np.asarray(entry[key], dtype=np.float64)
            except KeyError:
                problems.append(_error(path, cid, None, f"no '{key}'", f"add '{key}' with shape {shape}"))
                bad = True
                continue
            except (TypeError, ValueError):
                arr = np.zeros(0)
            if key == "dist" and arr.shape in ((4,), (0,)):
                arr = np.concatenate([arr, np.zeros(5 - arr.size)])
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                problems.append(_error(path, cid, None, f"'{key}' is not finite numbers of shape {shape}",
                                       f"give '{key}' as a {shape} array"))
                bad = True
            arrays[key] = arr
        for key in ("width", "height"):
            if not _is_int(entry.get(key)) or entry[key] <= 0:
                problems.append(_error(path, cid, None, f"'{key}' is {entry.get(key)!r}",
                                       f"give the image {key} in pixels"))
                bad = True
        if not bad:
            cameras.append(Camera(cid, entry["width"], entry["height"], **arrays))
    return problems, cameras


def _format(pattern, camera, frame):
    return pattern.format(camera=camera, frame=frame)


def _frames_text(frames):
    shown = ", ".join(str(f) for f in frames[:LISTED_FRAMES])
    return shown + (", ..." if len(frames) > LISTED_FRAMES else "")


def _check_masks(layout, by_id, kind, empty_is_error):
    """Missing, unreadable, mis-sized, empty and all-white masks (or images) of every camera."""
    import cv2

    pattern = layout.patterns[kind]
    flag = cv2.IMREAD_GRAYSCALE if kind == "silhouettes" else cv2.IMREAD_COLOR
    problems, empty = [], {}
    for cid in layout.cameras:
        cam = by_id.get(cid)
        missing, sized = [], False
        for frame in layout.frames:
            path = layout.directory / _format(pattern, cid, frame)
            if not path.is_file():
                missing.append((frame, path))
                continue
            image = cv2.imread(str(path), flag)
            if image is None:
                problems.append(_error(path, cid, frame, "cannot be read as an image (truncated or not an image)",
                                       "re-export it as PNG"))
                continue
            if kind == "silhouettes":
                found = check_mask(image, camera=cid, frame=frame, file=path, empty_is_error=empty_is_error,
                                   width=None if cam is None or sized else cam.width,
                                   height=None if cam is None or sized else cam.height)
                empty.setdefault(frame, []).append(not image.any())
            elif cam is not None and not sized and image.shape[:2] != (cam.height, cam.width):
                found = [_error(path, cid, frame, f"image is {image.shape[1]}x{image.shape[0]} but the calibration "
                                f"says {cam.width}x{cam.height}", "fix the images or the calibration")]
            else:
                found = []
            # One size problem per camera: the rest of its frames would repeat it.
            sized = sized or any("calibration says" in p.message for p in found)
            problems += found
        if missing:
            frames = [f for f, _ in missing]
            problems.append(_error(missing[0][1], cid, frames[0],
                                   f"{len(missing)} of {len(layout.frames)} listed frames have no {kind[:-1]} "
                                   f"file (frames {_frames_text(frames)})",
                                   f"add the files or remove those frames from 'frames' in {layout.manifest.name}"))
    for frame, flags in empty.items():
        if len(flags) == len(layout.cameras) and all(flags):
            problems.append(_error(layout.manifest, None, frame, "every camera's mask is empty",
                                   f"remove the frame from 'frames' in {layout.manifest.name}"))
    return problems


def _check_video_counts(layout):
    """Videos whose frame count differs from the others' (cameras not synchronised, or cut apart)."""
    import cv2

    counts = {}
    for cid in layout.cameras:
        capture = cv2.VideoCapture(str(layout.directory / _format(layout.patterns["videos"], cid, 0)))
        if capture.isOpened():
            counts[cid] = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        capture.release()
    if len(set(counts.values())) <= 1:
        return []
    usual = max(set(counts.values()), key=list(counts.values()).count)
    return [_warning(layout.directory / _format(layout.patterns["videos"], cid, 0), cid, None,
                     f"video has {n} frames, most cameras' have {usual}",
                     "check that the cameras are synchronised and their videos cut alike")
            for cid, n in counts.items() if n != usual]


def check_studio(directory, *, manifest=None, bounds=None, empty_is_error=True):
    """Every problem of a studio (or synthetic dataset) directory.

    Parameters
    ----------
    directory : str or Path
        The studio directory (paths in the manifest are relative to it).
    manifest : str or Path, optional
        The manifest file; default ``DIR/dataset.yaml``, else ``DIR/dataset.json``.
    bounds : (6,) float, optional
        ``hull.bounds``: the capture volume the view check uses.
    empty_is_error : bool
        Whether an empty mask stops the run (``hull.missing_silhouette: error``, the default).

    Returns
    -------
    problems : list of Problem
        Errors first, then warnings, each group in the order found.
    """
    problems, layout = _read_manifest(directory, manifest)
    if layout is None:
        return problems
    calibration_file = layout.directory / (layout.calibration_path or "")
    found, cameras = _read_cameras(layout, layout.cameras)
    problems += found
    for cam in cameras:
        problems += check_camera(cam, file=calibration_file)
    if cameras and layout.cameras:
        problems += check_camera_sets(layout.cameras, [c.id for c in cameras],
                                      manifest_file=layout.manifest, calibration_file=calibration_file)
    good = [c for c in cameras if not check_camera(c, file="")]
    problems += check_views([c for c in good if c.id in layout.cameras], bounds=bounds, file=calibration_file)
    by_id = {c.id: c for c in cameras}
    per_camera = []
    for kind in ("silhouettes", "images"):
        if kind in layout.patterns and layout.frames:
            per_camera += _check_masks(layout, by_id, kind, empty_is_error)
    if "videos" in layout.patterns and "silhouettes" not in layout.patterns:
        for cid in layout.cameras:
            cam = by_id.get(cid)
            per_camera += check_video(layout.directory / _format(layout.patterns["videos"], cid, 0), camera=cid,
                                      frames=layout.frames, width=cam.width if cam else None,
                                      height=cam.height if cam else None)
        problems += _check_video_counts(layout)
    problems += per_camera
    if "backgrounds" in layout.patterns and "silhouettes" not in layout.patterns:
        problems += _check_backgrounds(layout, by_id)
    for kind, check in (("volumes", check_volume), ("meshes", check_mesh)):
        if kind in layout.patterns:
            for frame in layout.frames:
                problems += check(layout.directory / _format(layout.patterns[kind], "", frame), frame=frame)
    return sorted(problems, key=lambda p: SEVERITIES.index(p.severity))


def _check_backgrounds(layout, by_id):
    import cv2

    problems = []
    for cid in layout.cameras:
        path = layout.directory / _format(layout.patterns["backgrounds"], cid, 0)
        if not path.is_file():
            problems.append(_error(path, cid, None, "background plate not found", "add the camera's empty-studio image"))
            continue
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        cam = by_id.get(cid)
        if image is None:
            problems.append(_error(path, cid, None, "cannot be read as an image", "re-export it as PNG"))
        elif cam is not None and image.shape[:2] != (cam.height, cam.width):
            problems.append(_error(path, cid, None, f"background is {image.shape[1]}x{image.shape[0]} but the "
                                   f"calibration says {cam.width}x{cam.height}", "fix the plate or the calibration"))
    return problems
