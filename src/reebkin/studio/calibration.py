"""A studio's calibration in its own format -> :class:`reebkin.camera.Camera` in internal axes.

Formats (the manifest's ``calibration: {format, path}``; calibrations are
in the studio's world axes and unit, converted by the studio's
:class:`~reebkin.studio.axes.Axes`):

``pmatrix``
    One text file per camera (``path`` holds ``{camera}``): an optional
    label, then the 12 numbers of the 3x4 projection matrix row by row,
    ``pixel ~ P [X, 1]`` with u to the right and v down. ``P`` is split into
    ``K [R | t]`` with ``cv2.decomposeProjectionMatrix`` (sign fixed so
    that ``R`` is a proper rotation and ``K`` has a positive diagonal); no
    lens distortion. The image size is read from the camera's first image
    (silhouette, image, video or background plate).
``opencv``
    Either reebkin's ``calibration.json`` (``{"cameras": [{"id", "width",
    "height", "K", "dist", "R", "t"}]}``, see :mod:`reebkin.camera`) or an
    OpenCV FileStorage YAML/XML file read with ``cv2.FileStorage``: with
    ``{camera}`` in ``path`` one file per camera whose top-level nodes are
    the camera's; otherwise one file with a top-level map node per camera
    id. Node names (first found wins): ``K`` or ``camera_matrix`` (3x3);
    ``dist``, ``D`` or ``distortion_coefficients`` (4, 5 or more numbers,
    ``k1 k2 p1 p2 [k3 ...]``; optional, terms past k3 must be 0); ``R``
    (3x3) or ``rvec`` (Rodrigues, 3); ``t``, ``T`` or ``tvec`` (3);
    ``width``/``image_width`` and ``height``/``image_height`` (optional:
    else from the images).
``panoptic``
    CMU Panoptic's ``calibration_<seq>.json``: ``{"cameras": [{"name",
    "type", "resolution": [w, h], "K", "distCoef", "R", "t"}]}``; the
    manifest's cameras are picked by ``name`` (``"00_03"``). Its world unit
    is the centimetre and its y axis points down: such a manifest says
    ``unit: 0.01`` and ``up: -y``.
"""

import re
from pathlib import Path

import numpy as np

from ..camera import ROTATION_TOL, Camera, camera_from_entry, read_camera_entries
from ..errors import ReebkinError

__all__ = ["load_cameras", "read_pmatrix", "decompose_pmatrix", "read_opencv", "read_panoptic",
           "image_size"]

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_NODES = {"K": ("K", "camera_matrix"), "dist": ("dist", "D", "distortion_coefficients"),
          "R": ("R",), "rvec": ("rvec",), "t": ("t", "T", "tvec"),
          "width": ("width", "image_width"), "height": ("height", "image_height")}


def load_cameras(studio):
    """The studio's cameras in the internal frame (Y up, metres), in manifest order.

    Parameters
    ----------
    studio : Studio

    Returns
    -------
    tuple of Camera

    Raises
    ------
    ReebkinError
        Naming the file and camera of a missing or malformed entry.
    """
    cal = studio.calibration
    if cal is None:
        raise ReebkinError(f"{studio.manifest}: no 'calibration'; the '{studio.input_form}' input "
                           "is carved from the cameras, add one")
    if cal.format == "pmatrix":
        cams = [decompose_pmatrix(read_pmatrix(studio.path(cal.path, camera=c)), camera=c,
                                  size=image_size(studio, c)) for c in studio.cameras]
    elif cal.format == "opencv":
        cams = read_opencv(studio, cal)
    else:
        cams = read_panoptic(studio.path(cal.path), studio.cameras)
    return tuple(studio.axes.camera_to_internal(c) for c in cams)


def read_pmatrix(path):
    """The 3x4 projection matrix in a text file: an optional label, then 12 numbers.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "cam_par.txt"
    >>> _ = p.write_text("cam07 1 0 0 0  0 1 0 0  0 0 1 2\\n")
    >>> read_pmatrix(p)[2].tolist()
    [0.0, 0.0, 1.0, 2.0]
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ReebkinError(f"{path}: projection matrix file not found; check 'calibration.path'")
    tokens = text.split()
    if tokens and not _NUMBER.fullmatch(tokens[0]):
        tokens = tokens[1:]
    bad = next((t for t in tokens if not _NUMBER.fullmatch(t)), None)
    if bad is not None or len(tokens) != 12:
        raise ReebkinError(f"{path}: needs 12 numbers (a 3x4 projection matrix row by row) after an "
                           f"optional label, got {len(tokens)} token(s){f' incl. {bad!r}' if bad else ''}")
    P = np.array([float(t) for t in tokens], dtype=np.float64).reshape(3, 4)
    if not np.all(np.isfinite(P)) or np.linalg.matrix_rank(P[:, :3]) < 3:
        raise ReebkinError(f"{path}: the projection matrix's left 3x3 block is singular; check the file")
    return P


def decompose_pmatrix(P, *, camera, size):
    """Split a projection matrix into an OpenCV pinhole camera without distortion.

    Parameters
    ----------
    P : (3, 4) float64
        ``pixel ~ P [X, 1]``, any scale and sign.
    camera : str
        Camera id.
    size : (int, int)
        Image ``(width, height)``.

    Returns
    -------
    Camera
        ``K`` upper triangular with a positive diagonal and ``K[2, 2] = 1``,
        ``R`` a proper rotation, ``P ~ K [R | t]``.

    Examples
    --------
    >>> K = np.array([[100., 0, 40], [0, 110, 30], [0, 0, 1]])
    >>> P = -3.0 * K @ np.hstack([np.eye(3), [[0.1], [0.2], [2.0]]])
    >>> c = decompose_pmatrix(P, camera="c", size=(80, 60))
    >>> np.allclose(c.K, K), np.allclose(c.R, np.eye(3)), np.allclose(c.t, [0.1, 0.2, 2.0])
    (True, True, True)
    """
    import cv2

    P = np.asarray(P, dtype=np.float64)
    # P and -P are the same camera; choose the sign that makes det(K R) > 0.
    if np.linalg.det(P[:, :3]) < 0:
        P = -P
    K, R = cv2.decomposeProjectionMatrix(P)[:2]
    signs = np.sign(np.diag(K))
    signs[signs == 0] = 1.0
    K, R = K * signs, signs[:, None] * R
    t = np.linalg.solve(K, P[:, 3])
    K = K / K[2, 2]
    if abs(np.linalg.det(R) - 1.0) > ROTATION_TOL:
        raise ReebkinError(f"camera '{camera}': its projection matrix gives no proper rotation; check it")
    return Camera(camera, int(size[0]), int(size[1]), K, np.zeros(5), R, t)


def read_opencv(studio, cal):
    """The cameras of an ``opencv`` calibration (reebkin JSON or OpenCV FileStorage)."""
    if not cal.per_camera and Path(cal.path).suffix == ".json":
        from ..camera import load_calibration

        path = studio.path(cal.path)
        by_id = {c.id: c for c in load_calibration(path)}
        missing = [c for c in studio.cameras if c not in by_id]
        if missing:
            raise ReebkinError(f"{path}: no camera '{missing[0]}' of the manifest's 'cameras'; add it "
                               "or drop it from the manifest")
        return [by_id[c] for c in studio.cameras]
    import cv2

    cams = []
    opened = {}
    for cid in studio.cameras:
        path = studio.path(cal.path, camera=cid)
        if path not in opened:
            if not path.is_file():
                raise ReebkinError(f"{path}: calibration file of camera '{cid}' not found; check "
                                   "'calibration.path'")
            fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
            if not fs.isOpened():
                raise ReebkinError(f"{path}: OpenCV cannot read it as FileStorage YAML/XML; fix the file")
            opened[path] = fs
        fs = opened[path]
        node = fs.root() if cal.per_camera else fs.getNode(cid)
        if node.empty() or not node.isMap():
            raise ReebkinError(f"{path}: no map node '{cid}' for camera '{cid}'; add one per camera")
        cams.append(_fs_camera(studio, path, cid, node))
    for fs in opened.values():
        fs.release()
    return cams


def _fs_node(node, key):
    for name in _NODES[key]:
        sub = node.getNode(name)
        if not sub.empty():
            return sub
    return None


def _fs_array(path, cid, node, key, size):
    sub = _fs_node(node, key)
    if sub is None:
        return None
    arr = sub.mat() if sub.isMap() or sub.mat() is not None else None
    if arr is None and sub.isSeq():
        arr = np.array([sub.at(i).real() for i in range(sub.size())])
    if arr is None:
        raise ReebkinError(f"{path}: camera '{cid}' node '{key}' is not a matrix; write it as an "
                           "OpenCV matrix or a list")
    arr = np.asarray(arr, dtype=np.float64).ravel()
    if size is not None and arr.size != size:
        raise ReebkinError(f"{path}: camera '{cid}' node '{key}' has {arr.size} numbers, needs {size}")
    return arr


def _fs_camera(studio, path, cid, node):
    K = _fs_array(path, cid, node, "K", 9)
    if K is None:
        raise ReebkinError(f"{path}: camera '{cid}' has no 'K' (or 'camera_matrix'); add its 3x3 intrinsics")
    dist = _fs_array(path, cid, node, "dist", None)
    dist = np.zeros(5) if dist is None else dist
    if dist.size < 4 or np.any(dist[5:] != 0):
        raise ReebkinError(f"{path}: camera '{cid}' distortion has {dist.size} terms; reebkin takes "
                           "k1 k2 p1 p2 [k3] (later terms must be 0)")
    dist = np.concatenate([dist[:5], np.zeros(5 - min(dist.size, 5))])
    R = _fs_array(path, cid, node, "R", 9)
    if R is None:
        import cv2

        rvec = _fs_array(path, cid, node, "rvec", 3)
        if rvec is None:
            raise ReebkinError(f"{path}: camera '{cid}' has neither 'R' nor 'rvec'; add its rotation")
        R = cv2.Rodrigues(rvec)[0].ravel()
    t = _fs_array(path, cid, node, "t", 3)
    if t is None:
        raise ReebkinError(f"{path}: camera '{cid}' has no 't' (or 'T', 'tvec'); add its translation")
    width, height = _fs_node(node, "width"), _fs_node(node, "height")
    if width is not None and height is not None:
        size = (int(width.real()), int(height.real()))
    else:
        size = image_size(studio, cid)
    entry = {"K": K.reshape(3, 3), "dist": dist, "R": R.reshape(3, 3), "t": t, "width": size[0], "height": size[1]}
    return camera_from_entry(path, cid, entry)


def read_panoptic(path, cameras):
    """The named cameras of a CMU Panoptic ``calibration_*.json`` (world units: cm).

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "calibration_x.json"
    >>> _ = p.write_text(json.dumps({"cameras": [{"name": "00_01", "type": "hd", "resolution": [64, 48],
    ...     "K": np.eye(3).tolist(), "distCoef": [0] * 5, "R": np.eye(3).tolist(), "t": [[1], [2], [300]]}]}))
    >>> read_panoptic(p, ["00_01"])[0].t.tolist()
    [1.0, 2.0, 300.0]
    """
    path = Path(path)
    entries = read_camera_entries(path, missing="check 'calibration.path'")
    by_name = {str(e.get("name")): e for e in entries}
    out = []
    for cid in cameras:
        e = by_name.get(cid)
        if e is None:
            raise ReebkinError(f"{path}: no camera named '{cid}' (of the manifest's 'cameras'); names "
                               f"look like {sorted(by_name)[:3]}")
        try:
            width, height = (int(x) for x in e["resolution"])
            entry = {"K": e["K"], "dist": list(np.ravel(e.get("distCoef", [])))[:5], "R": e["R"],
                     "t": np.ravel(e["t"]).tolist(), "width": width, "height": height}
        except (KeyError, TypeError, ValueError) as exc:
            raise ReebkinError(f"{path}: camera '{cid}' lacks or mangles {exc}; it needs resolution, K, "
                               "distCoef, R, t")
        out.append(camera_from_entry(path, cid, entry))
    return out


def image_size(studio, camera):
    """``(width, height)`` of a camera's images: its first silhouette or image, video or plate.

    Raises
    ------
    ReebkinError
        When none of them can be read.
    """
    import cv2

    candidates = []
    if studio.input_form in ("silhouettes", "images"):
        candidates.append(studio.input_path(camera=camera, frame=studio.frames[0]))
    if studio.backgrounds is not None:
        candidates.append(studio.background_path(camera))
    for path in candidates:
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is not None:
            return int(image.shape[1]), int(image.shape[0])
    if studio.input_form == "videos":
        path = studio.input_path(camera=camera)
        cap = cv2.VideoCapture(str(path))
        try:
            if cap.isOpened():
                w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
                if w > 0 and h > 0:
                    return w, h
        finally:
            cap.release()
        candidates.append(path)
    raise ReebkinError(f"camera '{camera}': image size unknown, none of {[str(p) for p in candidates]} "
                       "can be read; add the files (or width/height to an opencv calibration)")
