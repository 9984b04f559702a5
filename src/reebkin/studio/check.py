"""Pre-flight check of a studio or dataset directory: every problem at once, before a run.

:func:`check_studio` reads a directory's manifest (through :func:`reebkin.studio.load_studio`, so
that the check passes exactly what the stages can read), its calibration and its per-frame files,
and returns one :class:`~reebkin.studio.problem.Problem` per thing that is wrong, each naming its
file, camera and frame and saying how to fix it. An ``"error"`` means a run cannot succeed; a
``"warning"`` is something the run survives but the user should know (a camera calibrated but not
used, a mask that is all white).

What is checked:

- the manifest (:func:`check_manifest` lists every bad key and frame at once; then the loader's own
  rules: patterns, input form, calibration source);
- the calibration: readable, every listed camera calibrated and the reverse, each R a rotation
  (orthonormal, det +1) and K with positive focals and its principal point near the image
  (:mod:`reebkin.studio.camera_checks`), and each camera's view meeting the capture volume;
- the per-frame files of the input form (:mod:`reebkin.studio.file_checks`): missing, unreadable or
  truncated masks, images and videos, their size against the calibration, empty and all-white
  masks, frame counts that differ between the cameras' videos, background plates, volumes and
  meshes.
"""

import json
import math
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ..camera import Camera
from ..errors import ReebkinError
from .axes import UP_AXES
from .camera_checks import check_camera, check_camera_sets, check_views
from .file_checks import ALL_WHITE_SHARE, check_mask, check_mask_areas, check_mesh, check_video, check_volume
from .manifest import INPUT_FORMS, MANIFEST_NAMES, load_studio
from .problem import Problem

__all__ = ["check_studio", "check_manifest", "MANIFEST_KEYS", "LEGACY_KEYS", "LISTED_FRAMES"]

#: Keys a dataset.yaml may have (the loader's; a test holds the two lists together).
MANIFEST_KEYS = ("name", "fps", "frames", "cameras", "up", "unit", "calibration", *INPUT_FORMS, "backgrounds",
                 "video_first_frame", "groundtruth", "root")
#: What a dataset.json written by ``reebkin synth`` carries besides those.
LEGACY_KEYS = ("source", "seed")
# Missing frames listed by number in a message before "...".
LISTED_FRAMES = 6
# Threads decoding masks (cv2 releases the GIL), and how many images are decoded ahead at most.
DECODE_THREADS = min(4, os.cpu_count() or 1)
DECODE_WINDOW = 16

_error, _warning = Problem.error, Problem.warning


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_manifest(data, *, file, legacy=False):
    """Problems of a parsed manifest mapping: keys, fps, frames, cameras, up and unit, all at once.

    The input patterns and the calibration source are left to :func:`reebkin.studio.load_studio`
    (which :func:`check_studio` calls once these pass).

    Parameters
    ----------
    data : object
        What the manifest file parsed to.
    file : str or Path
        Named in the problems.
    legacy : bool
        A ``dataset.json`` (which may also carry ``source`` and ``seed``).

    Returns
    -------
    problems : list of Problem

    Examples
    --------
    >>> data = {"fps": 25, "frames": [0, 1.5, "2"], "cameras": ["a"], "up": "w"}
    >>> [p.message for p in check_manifest(data, file="dataset.yaml")]
    ["'frames' holds 1.5, not an integer", "'frames' holds the string '2', not an integer", "'up' is 'w'"]
    """
    if not isinstance(data, dict):
        return [_error(file, None, None, f"is a {type(data).__name__}, not a mapping of keys",
                       "write 'fps:', 'frames:', 'cameras:' ... at the top level")]
    problems = []
    allowed = MANIFEST_KEYS + (LEGACY_KEYS if legacy else ())
    for key in data:
        if key not in allowed:
            problems.append(_error(file, None, None, f"unknown key '{key}'", f"remove it or use one of {list(allowed)}"))
    # Volumes and meshes are not carved from cameras: such a studio may list none.
    geometry = any(k in data for k in ("volumes", "meshes"))
    for key in ("fps", "frames") + (() if geometry else ("cameras",)):
        if key not in data:
            problems.append(_error(file, None, None, f"no '{key}' key", f"add '{key}' (see README.md)"))
    if "fps" in data and not (_is_number(data["fps"]) and data["fps"] > 0):
        problems.append(_error(file, None, None, f"'fps' is {data['fps']!r}", "make it a positive number"))
    if "frames" in data and not isinstance(data["frames"], dict):      # {first, last}: the loader's
        problems += _frame_problems(data["frames"], file)
    if "cameras" in data and not (geometry and data["cameras"] == []):
        problems += _camera_list_problems(data["cameras"], file)
    if "up" in data and data["up"] not in UP_AXES:
        problems.append(_error(file, None, None, f"'up' is {data['up']!r}", f"use one of {list(UP_AXES)}"))
    if "unit" in data and not (_is_number(data["unit"]) and data["unit"] > 0):
        problems.append(_error(file, None, None, f"'unit' is {data['unit']!r}",
                               "make it the positive number of metres per world unit"))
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
    order = next((i for i in range(1, len(ints)) if ints[i] < ints[i - 1]), None)
    if order is not None:
        problems.append(_error(file, None, ints[order], f"listed after frame {ints[order - 1]} in 'frames'",
                               "list the frames in increasing order"))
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


# --------------------------------------------------------------------------- the whole studio


def _from_error(exc, file):
    """A loader's one-line ReebkinError ("file: what; fix") as a Problem."""
    text = str(exc)
    for prefix in (f"{file}: ", f"dataset '{file}': "):
        if text.startswith(prefix):
            text = text[len(prefix):]
    message, _, fix = text.rpartition("; ")
    return _error(file, None, None, message or fix, fix if message else "see README.md, 'Bring your own studio'")


def _find_manifest(directory, manifest):
    directory = Path(directory)
    if manifest is not None:
        return Path(manifest), None
    for name in MANIFEST_NAMES:
        if (directory / name).is_file():
            return directory / name, None
    if not directory.is_dir():
        return None, _error(directory, None, None, "studio directory not found", "give the studio's directory")
    return None, _error(directory / MANIFEST_NAMES[0], None, None, "no manifest (dataset.yaml or dataset.json)",
                        "write dataset.yaml (see README.md, 'Bring your own studio')")


def _load(directory, manifest):
    """(problems, studio or None): the manifest checked, then read by the loader."""
    import yaml

    manifest, missing = _find_manifest(directory, manifest)
    if missing is not None:
        return [missing], None
    if not manifest.is_file():
        return [_error(manifest, None, None, "manifest not found", "give an existing dataset.yaml")], None
    legacy = manifest.suffix == ".json"
    try:
        text = manifest.read_text()
        data = json.loads(text) if legacy else yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        return [_error(manifest, None, None, f"not valid JSON ({exc.msg} at line {exc.lineno})", "fix the syntax")], None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        return [_error(manifest, None, None, f"not valid YAML ({getattr(exc, 'problem', None) or 'syntax'}{where})",
                       "fix the syntax")], None
    except (OSError, UnicodeDecodeError) as exc:
        return [_error(manifest, None, None, f"cannot be read ({type(exc).__name__})",
                       "make it a readable text file")], None
    problems = check_manifest(data, file=manifest, legacy=legacy)
    if problems:
        return problems, None
    try:
        return [], load_studio(directory, manifest=manifest)
    except ReebkinError as exc:
        return [_from_error(exc, manifest)], None


def _read_cameras(studio):
    """(problems, cameras in the library's frame) of a studio's calibration.

    A reebkin ``calibration.json`` is read camera by camera first, so that every malformed camera
    is reported (the loader stops at the first); then the loader reads it.
    """
    from .calibration import load_cameras

    cal = studio.calibration
    if cal is None:
        return [], []
    files = studio.calibration_files()
    problems = []
    if cal.format == "opencv" and not cal.per_camera and Path(cal.path).suffix == ".json":
        problems, raw = _read_opencv_json(files[0])
        for cam in raw:
            problems += check_camera(cam, file=files[0])
        if raw:
            problems += check_camera_sets(studio.cameras, [c.id for c in raw], manifest_file=studio.manifest,
                                          calibration_file=files[0])
        if any(p.severity == "error" for p in problems):
            return problems, [c for c in raw if c.id in studio.cameras]
    try:
        cameras = list(load_cameras(studio))
    except ReebkinError as exc:
        file = next((f for f in files if str(exc).startswith(f"{f}: ")), files[0] if files else studio.manifest)
        return problems + [_from_error(exc, file)], []
    if not problems:        # the formats the loader decomposes: check what it made of them
        by_file = dict(zip(studio.cameras, files)) if cal.per_camera else {}
        for cam in cameras:
            problems += check_camera(cam, file=by_file.get(cam.id, files[0]))
    return problems, cameras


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


def _frames_text(frames):
    shown = ", ".join(str(f) for f in frames[:LISTED_FRAMES])
    return shown + (", ..." if len(frames) > LISTED_FRAMES else "")


def _size_problem(path, camera, frame, image, cam, what="image"):
    if cam is None or image.shape[:2] == (cam.height, cam.width):
        return []
    return [_error(path, camera, frame, f"{what} is {image.shape[1]}x{image.shape[0]} but the calibration says "
                   f"{cam.width}x{cam.height}", f"fix the {what}s or the calibration")]


_MISSING = object()


def _decoded(paths, flag):
    """The images of `paths` in order (``_MISSING`` for a missing file, None for an unreadable one).

    OpenCV decodes outside the GIL, so a few threads decode a camera's PNGs side by side; a bounded
    window of them is in memory at a time.
    """
    import cv2

    def read(path):
        return cv2.imread(str(path), flag) if path.is_file() else _MISSING

    with ThreadPoolExecutor(max_workers=DECODE_THREADS) as pool:
        for start in range(0, len(paths), DECODE_WINDOW):
            yield from pool.map(read, paths[start:start + DECODE_WINDOW])


def _check_per_camera_frames(studio, frames, by_id, empty_is_error):
    """Missing, unreadable and mis-sized masks or images of every camera; empty and all-white masks."""
    import cv2

    masks = studio.input_form == "silhouettes"
    kind = "silhouette" if masks else "image"
    flag = cv2.IMREAD_UNCHANGED if masks else cv2.IMREAD_COLOR
    problems, empty, areas, files = [], {}, {}, {}
    for cid in studio.cameras:
        cam = by_id.get(cid)
        missing, sized = [], False
        paths = [studio.input_path(camera=cid, frame=frame) for frame in frames]
        for frame, path, image in zip(frames, paths, _decoded(paths, flag)):
            if image is _MISSING:
                missing.append((frame, path))
                continue
            if image is None:
                problems.append(_error(path, cid, frame, "cannot be read as an image (truncated, or not an image)",
                                       "re-export it as PNG"))
                continue
            # One size problem per camera: its other frames would repeat it.
            found = [] if sized else _size_problem(path, cid, frame, image, cam)
            sized = sized or bool(found)
            if masks:
                found += check_mask(image, camera=cid, frame=frame, file=path, empty_is_error=empty_is_error)
                area = int(np.count_nonzero(image.max(axis=2) if image.ndim == 3 else image))
                empty.setdefault(frame, []).append(area == 0)
                # An all-white mask is reported as such, not again as an area outlier.
                if 0 < area < ALL_WHITE_SHARE * image.shape[0] * image.shape[1]:
                    areas[(cid, frame)], files[(cid, frame)] = area, str(path)
            problems += found
        if missing:
            numbers = [f for f, _ in missing]
            problems.append(_error(missing[0][1], cid, numbers[0],
                                   f"{len(missing)} of {len(frames)} listed frames have no {kind} file "
                                   f"(frames {_frames_text(numbers)})",
                                   f"add the files or remove those frames from 'frames' in {studio.manifest.name}"))
    problems += check_mask_areas(areas, files=files)
    for frame, flags in empty.items():
        if len(flags) == len(studio.cameras) and all(flags):
            problems.append(_error(studio.manifest, None, frame, "every camera's mask is empty",
                                   f"remove the frame from 'frames' in {studio.manifest.name}"))
    return problems


def _check_videos(studio, frames, by_id):
    """Each camera's video (opened, long enough, of its calibrated size), then their frame counts."""
    import cv2

    problems, counts = [], {}
    for cid in studio.cameras:
        cam = by_id.get(cid)
        path = studio.input_path(camera=cid)
        problems += check_video(path, camera=cid, frames=frames, first_frame=studio.video_first_frame,
                                width=cam.width if cam else None, height=cam.height if cam else None)
        capture = cv2.VideoCapture(str(path))
        if capture.isOpened():
            counts[cid] = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        capture.release()
    if len(set(counts.values())) > 1:
        usual = max(set(counts.values()), key=list(counts.values()).count)
        problems += [_warning(studio.input_path(camera=cid), cid, None, f"video has {n} frames, most cameras' have "
                              f"{usual}", "check that the cameras are synchronised and their videos cut alike")
                     for cid, n in counts.items() if n != usual]
    return problems


def _check_backgrounds(studio, by_id):
    import cv2

    problems = []
    for cid in studio.cameras:
        path = studio.background_path(cid)
        if not path.is_file():
            problems.append(_error(path, cid, None, "background plate not found", "add the camera's empty-studio image"))
            continue
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            problems.append(_error(path, cid, None, "cannot be read as an image", "re-export it as PNG"))
        else:
            problems += _size_problem(path, cid, None, image, by_id.get(cid), what="background")
    return problems


def check_studio(directory, *, manifest=None, frames=None, bounds=None, empty_is_error=True):
    """Every problem of a studio (or synthetic dataset) directory.

    Parameters
    ----------
    directory : str or Path
        The studio directory (the root its manifest's patterns are relative to).
    manifest : str or Path, optional
        The manifest file; default ``DIR/dataset.yaml``, else ``DIR/dataset.json``.
    frames : sequence of int, optional
        Check only these of the manifest's frames (a run's ``start``/``max_frames``); default all.
    bounds : (6,) float, optional
        ``hull.bounds`` (Y up, metres): the capture volume of the view check.
    empty_is_error : bool
        Whether an empty mask stops the run (``hull.missing_silhouette: error``, the default).

    Returns
    -------
    problems : list of Problem
        Errors first, then warnings, each group in the order found.

    Examples
    --------
    >>> print(check_studio("/nonexistent")[0].line())
    /nonexistent: studio directory not found; give the studio's directory
    """
    problems, studio = _load(directory, manifest)
    if studio is None:
        return problems
    listed = studio.frames
    if frames is not None:
        unknown = [f for f in frames if f not in set(listed)]
        problems += [_error(studio.manifest, None, f, "not among the manifest's frames",
                            "ask only for frames the manifest lists") for f in unknown]
        listed = tuple(f for f in listed if f in set(frames))
    found, cameras = _read_cameras(studio)
    problems += found
    usable = [c for c in cameras if c.id in studio.cameras and not check_camera(c, file="")]
    if studio.needs_cameras:
        problems += check_views(usable, bounds=bounds, file=(studio.calibration_files() or [""])[0])
    by_id = {c.id: c for c in cameras}
    form = studio.input_form
    if form in ("silhouettes", "images") and listed:
        problems += _check_per_camera_frames(studio, listed, by_id, empty_is_error)
    if form == "videos" and listed:
        problems += _check_videos(studio, listed, by_id)
    if form in ("videos", "images"):
        problems += _check_backgrounds(studio, by_id)
    for kind, check in (("volumes", check_volume), ("meshes", check_mesh)):
        if form == kind:
            for frame in listed:
                problems += check(studio.input_path(frame=frame), frame=frame)
    return sorted(problems, key=lambda p: p.severity != "error")
