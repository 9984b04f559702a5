"""The studio manifest: what a dataset directory holds and in which layout.

A studio (a user's recording or a synthesised dataset) is described by
``DIR/dataset.yaml``; a directory with only the older ``dataset.json`` (what
``reebkin synth`` writes) is read as the same manifest with the layout that
file implies. Every path is relative to the studio's root and is a Python
format pattern over ``{camera}`` (a camera id) and ``{frame}`` (the studio's
own integer frame number; format specs allowed, e.g. ``{frame:06d}``)::

    fps: 25
    frames: [240, 241, 242]          # or {first: 240, last: 242}; increasing, gaps allowed
    cameras: [cam00, cam01]
    up: z                            # x, y, z, -x, -y, -z (default y)
    unit: 1.0                        # metres per world unit (default 1.0)
    calibration: {format: pmatrix, path: "{camera}/cam_par.txt"}   # or opencv / panoptic
    silhouettes: "{camera}/{frame}.png"                            # exactly one input form:
    # videos: "videos/{camera}.avi"  + backgrounds: "backgrounds/{camera}.png"
    # images: "images/{camera}/{frame:06d}.png" + backgrounds: ...
    # volumes: "vol/{frame:06d}.npz"   (or .mat)      meshes: "mesh/{frame:04d}.obj" (or .ply)
    video_first_frame: 0             # videos: frame n is video frame index n - video_first_frame
    groundtruth: groundtruth         # optional directory: joints.parquet, skeleton.json, subject.json
    root: ../data/my_studio          # optional: the studio's root, relative to this file

Keys are checked when the manifest is read and a mistake raises
:class:`~reebkin.errors.ReebkinError` with one line naming the file and the
key; files the patterns name are *not* opened here (``reebkin check`` and
the stages report a missing one with its camera and frame).

Frames and videos: a video holds consecutive frames, and the frame number
``n`` is its frame index ``n - video_first_frame``, so listing frames 10-25
of a full video reads video frames 10-25. Images, silhouettes, volumes and
meshes are addressed by their pattern. The listed frames are the
sequence's samples, taken as consecutive: with ``frames: [0, 1, 2, 4, 5]``
the kinematic stages step from 2 to 4 as from 1 to 2 (node velocities, Eq
10; interpolation and smoothing over frames; the jitter criterion at
``fps``), so a gap changes no result, only the labels, and every output
keeps the studio's frame numbers (:mod:`reebkin.stages.samples`). List
every frame, or give ``fps`` as the rate of the listed frames, when time
matters. World coordinates (calibration,
volumes, meshes, ground truth) are in the studio's own axes and unit and
are converted to the library's (Y up, metres) on the way in, see
:mod:`reebkin.studio.axes`.
"""

import dataclasses
import json
import math
import string
from pathlib import Path

from ..errors import ReebkinError
from .axes import UP_AXES, Axes

__all__ = ["Studio", "CalibrationSource", "load_studio", "INPUT_FORMS", "CALIBRATION_FORMATS",
           "MANIFEST_NAMES", "VIDEO_SUFFIXES", "GROUNDTRUTH_FILES"]

#: Manifest file names looked for in a studio directory, in order.
MANIFEST_NAMES = ("dataset.yaml", "dataset.json")
#: The input forms, in the order of the pipeline stage each one enters at.
INPUT_FORMS = ("videos", "images", "silhouettes", "volumes", "meshes")
#: Calibration formats, see :mod:`reebkin.studio.calibration`.
CALIBRATION_FORMATS = ("pmatrix", "opencv", "panoptic")
#: Video containers a legacy ``dataset.json`` directory is searched for.
VIDEO_SUFFIXES = (".avi", ".mp4", ".mkv", ".mov")
#: The files a ground-truth directory must hold to be evaluated against.
GROUNDTRUTH_FILES = ("joints.parquet", "skeleton.json", "subject.json")

_KEYS = ("name", "fps", "frames", "cameras", "up", "unit", "calibration", *INPUT_FORMS, "backgrounds",
         "video_first_frame", "groundtruth", "root")
# What dataset.json written by `reebkin synth` carries besides the manifest keys.
_LEGACY_EXTRA = ("source", "seed", "videos")
# Which placeholders each pattern needs (+) and must not have (-).
_NEEDS = {"videos": ({"camera"}, {"frame"}), "images": ({"camera", "frame"}, set()),
          "silhouettes": ({"camera", "frame"}, set()), "volumes": ({"frame"}, {"camera"}),
          "meshes": ({"frame"}, {"camera"}), "backgrounds": ({"camera"}, {"frame"})}


@dataclasses.dataclass(frozen=True)
class CalibrationSource:
    """Where a studio's calibration is and how it is written.

    Attributes
    ----------
    format : str
        One of :data:`CALIBRATION_FORMATS`.
    path : str
        Pattern relative to the studio root; with ``{camera}`` one file per
        camera (``pmatrix`` needs it; ``opencv`` YAML may use it), else one
        file for all cameras.
    """

    format: str
    path: str

    @property
    def per_camera(self):
        """Whether the path names one file per camera."""
        return "camera" in _fields(self.path)


@dataclasses.dataclass(frozen=True, eq=False)
class Studio:
    """A studio as its manifest describes it.

    Attributes
    ----------
    root : Path
        Directory the patterns are relative to.
    manifest : Path
        The manifest file read (``dataset.yaml``, ``dataset.json`` or one
        kept elsewhere).
    name : str
    fps : float
    frames : tuple of int
        The studio's own frame numbers, increasing (gaps allowed).
    cameras : tuple of str
        Empty only for a ``volumes`` or ``meshes`` studio without cameras.
    axes : Axes
        The studio's up axis and unit.
    calibration : CalibrationSource or None
        None only for ``volumes`` and ``meshes`` studios without cameras.
    input_form : str
        One of :data:`INPUT_FORMS`.
    input_pattern : str
        The pattern of that input.
    backgrounds : str or None
        Background plate pattern (``videos`` and ``images``).
    video_first_frame : int
        Frame number of a video's first frame.
    groundtruth : str or None
        Ground-truth directory relative to the root, or None.
    """

    root: Path
    manifest: Path
    name: str
    fps: float
    frames: tuple
    cameras: tuple
    axes: Axes
    calibration: CalibrationSource | None
    input_form: str
    input_pattern: str
    backgrounds: str | None = None
    video_first_frame: int = 0
    groundtruth: str | None = None

    def path(self, pattern, *, camera=None, frame=None):
        """The file a `pattern` names for one camera and frame, under the root.

        Examples
        --------
        >>> s = Studio(Path("/d"), Path("/d/dataset.yaml"), "s", 25.0, (7,), ("c0",), Axes(), None,
        ...            "silhouettes", "{camera}/{frame:04d}.png")
        >>> str(s.input_path(camera="c0", frame=7))
        '/d/c0/0007.png'
        """
        return self.root / pattern.format(camera=camera, frame=frame)

    def input_path(self, *, camera=None, frame=None):
        """The input file of one camera (videos) or frame (volumes, meshes) or both."""
        return self.path(self.input_pattern, camera=camera, frame=frame)

    def background_path(self, camera):
        """The background plate of `camera`."""
        if self.backgrounds is None:
            raise ReebkinError(f"{self.manifest}: no 'backgrounds' pattern; add one for "
                               f"'{self.input_form}' input")
        return self.path(self.backgrounds, camera=camera)

    @property
    def groundtruth_dir(self):
        """The ground-truth directory, or None."""
        return None if self.groundtruth is None else self.root / self.groundtruth

    @property
    def needs_cameras(self):
        """Whether the pipeline projects into the cameras (every form but volumes and meshes)."""
        return self.input_form in ("videos", "images", "silhouettes")

    def video_index(self, frame):
        """The index in a camera's video of frame number `frame`.

        Examples
        --------
        >>> s = Studio(Path("/d"), Path("/d/dataset.yaml"), "s", 25.0, (12, 13), ("c0",), Axes(), None,
        ...            "videos", "{camera}.avi", "{camera}.png", video_first_frame=10)
        >>> s.video_index(12)
        2
        """
        return int(frame) - self.video_first_frame

    def subset(self, *, start=0, max_frames=0):
        """The studio restricted to ``frames[start:start + max_frames]`` (0: to the end).

        Examples
        --------
        >>> s = Studio(Path("/d"), Path("/d/dataset.yaml"), "s", 25.0, (3, 5, 6, 9), ("c0",), Axes(),
        ...            None, "meshes", "{frame}.ply")
        >>> s.subset(start=1, max_frames=2).frames
        (5, 6)
        """
        stop = None if not max_frames else start + max_frames
        frames = self.frames[start:stop]
        if not frames:
            raise ReebkinError(f"{self.manifest}: 'start' {start} leaves none of its {len(self.frames)} "
                               "frames; lower 'start' in the dataset's config entry")
        return dataclasses.replace(self, frames=frames)

    def calibration_files(self):
        """The calibration file(s), one per camera for a per-camera pattern."""
        if self.calibration is None:
            return []
        if self.calibration.per_camera:
            return [self.path(self.calibration.path, camera=c) for c in self.cameras]
        return [self.path(self.calibration.path)]

    def input_files(self, *, frames=None, cameras=None):
        """Every input file the stage entered at reads for these frames and cameras.

        Parameters
        ----------
        frames, cameras : sequence, optional
            Default: all of the studio's.

        Returns
        -------
        list of Path
            Videos and background plates per camera (``videos``); images per
            camera and frame and the plates (``images``); masks per camera
            and frame (``silhouettes``); one file per frame (``volumes``,
            ``meshes``). Calibration files are not included.
        """
        frames = self.frames if frames is None else frames
        cameras = self.cameras if cameras is None else cameras
        form = self.input_form
        if form in ("volumes", "meshes"):
            return [self.input_path(frame=f) for f in frames]
        if form == "videos":
            files = [self.input_path(camera=c) for c in cameras]
        else:
            files = [self.input_path(camera=c, frame=f) for c in cameras for f in frames]
        if form in ("videos", "images"):
            files += [self.background_path(c) for c in cameras]
        return files

    def groundtruth_files(self):
        """The ground-truth files, or [] without ground truth."""
        d = self.groundtruth_dir
        return [] if d is None else [d / n for n in GROUNDTRUTH_FILES]


def load_studio(directory=None, *, manifest=None):
    """Read a studio's manifest.

    Parameters
    ----------
    directory : str or Path, optional
        The studio directory: the root of its patterns. Default: the
        manifest's ``root`` key (relative to the manifest file), else the
        manifest's own directory.
    manifest : str or Path, optional
        A manifest kept outside the data directory (e.g. in the repository
        beside a read-only dataset). Default: ``directory/dataset.yaml``, else
        ``directory/dataset.json``.

    Returns
    -------
    Studio

    Raises
    ------
    ReebkinError
        One line naming the manifest and the key: missing file, unknown key,
        wrong type, float or string frames, bad pattern, bad up axis, ...

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "dataset.yaml").write_text(
    ...     "fps: 25\\nframes: [0, 2]\\ncameras: [a, b]\\nup: z\\n"
    ...     "calibration: {format: pmatrix, path: '{camera}/P.txt'}\\nsilhouettes: '{camera}/{frame}.png'\\n")
    >>> s = load_studio(d)
    >>> s.frames, s.cameras, s.axes.up, s.input_form, s.input_path(camera="b", frame=2).name
    ((0, 2), ('a', 'b'), 'z', 'silhouettes', '2.png')
    """
    if directory is None and manifest is None:
        raise ReebkinError("a studio needs a directory or a manifest; set 'path' (or 'manifest') "
                           "in the dataset's config entry")
    if manifest is None:
        directory = Path(directory)
        for name in MANIFEST_NAMES:
            if (directory / name).is_file():
                manifest = directory / name
                break
        else:
            if not directory.is_dir():
                raise ReebkinError(f"{directory}: studio directory not found; fix 'path' in the "
                                   "dataset's config entry")
            raise ReebkinError(f"{directory}: no dataset.yaml (or dataset.json); write one as in "
                               "README.md, 'Bring your own studio'")
    manifest = Path(manifest)
    doc = _read(manifest)
    legacy = manifest.suffix == ".json"
    if directory is None:
        root = doc.get("root")
        if root is not None and not isinstance(root, str):
            raise ReebkinError(f"{manifest}: 'root' must be a directory path (a string)")
        directory = manifest.parent / root if root else manifest.parent
    root = Path(directory)
    allowed = _KEYS + (_LEGACY_EXTRA if legacy else ())
    unknown = sorted(set(doc) - set(allowed))
    if unknown:
        raise ReebkinError(f"{manifest}: unknown key(s) {unknown}; allowed: {list(_KEYS)}")
    if legacy:
        doc = _legacy_layout(root, doc)
    return _build(root, manifest, doc)


def _read(manifest):
    try:
        text = manifest.read_text()
    except FileNotFoundError:
        raise ReebkinError(f"{manifest}: manifest not found; fix 'manifest' or 'path' in the dataset's "
                           "config entry")
    except OSError as exc:
        raise ReebkinError(f"{manifest}: cannot be read ({exc.strerror}); check its permissions")
    if manifest.suffix == ".json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ReebkinError(f"{manifest}: not valid JSON ({exc.msg} at line {exc.lineno}); fix the file")
    else:
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise ReebkinError(f"{manifest}: not valid YAML{where}; fix the file")
    if not isinstance(doc, dict):
        raise ReebkinError(f"{manifest}: must be a mapping of keys (fps, frames, cameras, ...)")
    return doc


def _legacy_layout(root, doc):
    """The manifest keys a ``dataset.json`` directory implies (its fixed layout)."""
    doc = {k: v for k, v in doc.items() if k not in _LEGACY_EXTRA}
    doc.setdefault("calibration", {"format": "opencv", "path": "calibration.json"})
    if not any(k in doc for k in INPUT_FORMS):
        if (root / "silhouettes").is_dir():
            doc["silhouettes"] = "silhouettes/{camera}/{frame:06d}.png"
        elif (root / "images").is_dir():
            doc["images"] = "images/{camera}/{frame:06d}.png"
        else:
            cameras = doc.get("cameras") or []
            first = str(cameras[0]) if isinstance(cameras, list) and cameras else ""
            suffix = next((s for s in VIDEO_SUFFIXES if (root / "videos" / f"{first}{s}").is_file()),
                          VIDEO_SUFFIXES[0])
            doc["videos"] = "videos/{camera}" + suffix
    if any(k in doc for k in ("videos", "images")):
        doc.setdefault("backgrounds", "backgrounds/{camera}.png")
    return doc


def _build(root, manifest, doc):
    where = str(manifest)
    fps = doc.get("fps")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps) or fps <= 0:
        raise ReebkinError(f"{where}: 'fps' must be a positive number (frames per second), got {fps!r}")
    frames = _frames(where, doc.get("frames"))
    geometry = any(k in doc for k in ("volumes", "meshes"))
    cameras = _cameras(where, doc.get("cameras", [] if geometry else None), optional=geometry)
    up = doc.get("up", "y")
    if up not in UP_AXES:
        raise ReebkinError(f"{where}: 'up' is {up!r}; allowed: {list(UP_AXES)}")
    unit = doc.get("unit", 1.0)
    if isinstance(unit, bool) or not isinstance(unit, (int, float)) or not math.isfinite(unit) or unit <= 0:
        raise ReebkinError(f"{where}: 'unit' must be a positive number of metres per world unit, got {unit!r}")
    forms = [k for k in INPUT_FORMS if k in doc]
    if len(forms) != 1:
        raise ReebkinError(f"{where}: give exactly one input of {list(INPUT_FORMS)}, got "
                           f"{forms or 'none'}")
    form = forms[0]
    pattern = _pattern(where, form, doc[form], len(cameras))
    backgrounds = doc.get("backgrounds")
    if form in ("videos", "images"):
        if backgrounds is None:
            raise ReebkinError(f"{where}: '{form}' input needs 'backgrounds' (a plate per camera, e.g. "
                               "'backgrounds/{camera}.png')")
        backgrounds = _pattern(where, "backgrounds", backgrounds, len(cameras))
    elif backgrounds is not None:
        raise ReebkinError(f"{where}: 'backgrounds' is only for videos or images input; remove it")
    first = doc.get("video_first_frame", 0)
    if isinstance(first, bool) or not isinstance(first, int) or first < 0:
        raise ReebkinError(f"{where}: 'video_first_frame' must be a non-negative integer, got {first!r}")
    if form == "videos" and frames[0] < first:
        raise ReebkinError(f"{where}: frame {frames[0]} comes before 'video_first_frame' {first}; "
                           "list frames from the video's first frame on")
    calibration = _calibration(where, doc.get("calibration"), needed=form in ("videos", "images",
                                                                              "silhouettes"))
    groundtruth = doc.get("groundtruth")
    if groundtruth is None:
        if all((root / "groundtruth" / n).is_file() for n in GROUNDTRUTH_FILES):
            groundtruth = "groundtruth"
    elif not isinstance(groundtruth, str):
        raise ReebkinError(f"{where}: 'groundtruth' must be a directory path (a string)")
    name = doc.get("name", root.resolve().name)
    return Studio(root=root, manifest=manifest, name=str(name), fps=float(fps), frames=frames,
                  cameras=cameras, axes=Axes(up=up, unit=float(unit)), calibration=calibration,
                  input_form=form, input_pattern=pattern, backgrounds=backgrounds,
                  video_first_frame=first, groundtruth=groundtruth)


def _frames(where, frames):
    if isinstance(frames, dict):
        unknown = sorted(set(frames) - {"first", "last", "step"})
        if unknown or not {"first", "last"} <= set(frames):
            raise ReebkinError(f"{where}: 'frames' as a mapping needs 'first' and 'last' (and "
                               "optionally 'step'), e.g. {first: 0, last: 159}")
        parts = {k: frames.get(k, 1) for k in ("first", "last", "step")}
        for key, value in parts.items():
            if isinstance(value, bool) or not isinstance(value, int):
                raise ReebkinError(f"{where}: 'frames.{key}' must be an integer, got {value!r}")
        if parts["step"] < 1:
            raise ReebkinError(f"{where}: 'frames.step' must be at least 1")
        frames = list(range(parts["first"], parts["last"] + 1, parts["step"]))
    if not isinstance(frames, list) or not frames:
        raise ReebkinError(f"{where}: 'frames' must be a non-empty list of integer frame numbers "
                           "(or {first: .., last: ..})")
    for i, f in enumerate(frames):
        if isinstance(f, bool) or not isinstance(f, int):
            raise ReebkinError(f"{where}: 'frames[{i}]' is {f!r} ({type(f).__name__}); frame numbers "
                               "are integers")
        if f < 0:
            raise ReebkinError(f"{where}: 'frames[{i}]' is {f}; frame numbers are >= 0")
    bad = next((i for i in range(1, len(frames)) if frames[i] <= frames[i - 1]), None)
    if bad is not None:
        raise ReebkinError(f"{where}: 'frames' must increase; 'frames[{bad}]' = {frames[bad]} follows "
                           f"{frames[bad - 1]}")
    return tuple(frames)


def _cameras(where, cameras, *, optional=False):
    if optional and cameras == []:
        return ()
    if not isinstance(cameras, list) or not cameras:
        raise ReebkinError(f"{where}: 'cameras' must be a non-empty list of camera ids")
    ids = []
    for i, c in enumerate(cameras):
        if isinstance(c, bool) or not isinstance(c, (str, int)) or not str(c) or "/" in str(c):
            raise ReebkinError(f"{where}: 'cameras[{i}]' is {c!r}; camera ids are names without '/'")
        ids.append(str(c))
    dup = next((c for c in ids if ids.count(c) > 1), None)
    if dup is not None:
        raise ReebkinError(f"{where}: camera '{dup}' is listed twice in 'cameras'; make ids unique")
    return tuple(ids)


def _fields(pattern):
    return {name for _, name, _, _ in string.Formatter().parse(pattern) if name is not None}


def _pattern(where, key, pattern, n_cameras):
    if not isinstance(pattern, str) or not pattern:
        raise ReebkinError(f"{where}: '{key}' must be a path pattern (a string)")
    try:
        fields = _fields(pattern)
    except ValueError as exc:
        raise ReebkinError(f"{where}: '{key}' pattern {pattern!r} is not a format pattern ({exc})")
    extra = sorted(fields - {"camera", "frame"})
    if extra:
        raise ReebkinError(f"{where}: '{key}' pattern {pattern!r} uses {extra}; only {{camera}} and "
                           "{frame} are filled in")
    try:
        pattern.format(camera="c", frame=0)
    except (ValueError, KeyError, IndexError) as exc:
        raise ReebkinError(f"{where}: '{key}' pattern {pattern!r} is not a format pattern over "
                           f"{{camera}} and {{frame}} ({exc})")
    need, forbid = _NEEDS[key]
    if n_cameras == 1:
        need = need - {"camera"}
    missing, banned = sorted(need - fields), sorted(forbid & fields)
    if missing:
        raise ReebkinError(f"{where}: '{key}' pattern {pattern!r} lacks {{{missing[0]}}}; every "
                           f"{missing[0]} needs its own file")
    if banned:
        raise ReebkinError(f"{where}: '{key}' pattern {pattern!r} must not use {{{banned[0]}}}")
    return pattern


def _calibration(where, calibration, *, needed):
    if calibration is None:
        if needed:
            raise ReebkinError(f"{where}: no 'calibration'; add {{format: pmatrix|opencv|panoptic, "
                               "path: ...}")
        return None
    if isinstance(calibration, str):
        calibration = {"format": "opencv", "path": calibration}
    if not isinstance(calibration, dict) or set(calibration) != {"format", "path"}:
        raise ReebkinError(f"{where}: 'calibration' must be {{format: ..., path: ...}}")
    fmt, path = calibration["format"], calibration["path"]
    if fmt not in CALIBRATION_FORMATS:
        raise ReebkinError(f"{where}: 'calibration.format' is {fmt!r}; allowed: {list(CALIBRATION_FORMATS)}")
    if not isinstance(path, str) or not path:
        raise ReebkinError(f"{where}: 'calibration.path' must be a path pattern (a string)")
    try:
        fields = _fields(path)
        path.format(camera="c")
    except (ValueError, KeyError, IndexError) as exc:
        raise ReebkinError(f"{where}: 'calibration.path' {path!r} is not a pattern over {{camera}} ({exc})")
    if fields - {"camera"}:
        raise ReebkinError(f"{where}: 'calibration.path' {path!r} may only use {{camera}}")
    if fmt == "pmatrix" and "camera" not in fields:
        raise ReebkinError(f"{where}: 'calibration.path' {path!r} lacks {{camera}}; a pmatrix file holds "
                           "one camera")
    if fmt == "panoptic" and "camera" in fields:
        raise ReebkinError(f"{where}: 'calibration.path' {path!r}: a panoptic file lists every camera; "
                           "drop {camera}")
    return CalibrationSource(format=fmt, path=path)
