"""Calibration formats -> internal cameras: P-matrix, OpenCV (JSON, FileStorage YAML), CMU Panoptic.

Each test writes a known rig (the synthetic studio's ring, re-expressed Z up in centimetres) in
one format and checks that the cameras read back project every point as the rig does.
"""

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from reebkin.camera import Camera, project, save_calibration
from reebkin.errors import ReebkinError
from reebkin.studio import Axes, decompose_pmatrix, load_cameras, load_studio, read_pmatrix
from reebkin.synth.studio import make_studio

SHARED = Path(__file__).resolve().parents[3] / "shared"
CHILD_ROPE = SHARED / "data" / "real" / "child_rope"
W, H = 160, 120


def _rig(k1=0.0):
    """Six cameras around a person-sized volume, internal frame; and the same rig Z-up in cm."""
    cams = make_studio(np.array([-0.5, 0.0, -0.5]), np.array([0.5, 1.8, 0.5]), n_cameras=6,
                       heights=(1.0, 2.0), radius=3.0, width=W, height=H, fov_deg=None, margin=0.1, k1=k1)
    studio_axes = Axes(up="z", unit=0.01)
    R = studio_axes.rotation
    # X_i = unit R X_s, so a studio camera is R_c' = R_c R, t' = t / unit.
    own = [Camera(c.id, c.width, c.height, c.K, c.dist, c.R @ R, c.t / 0.01) for c in cams]
    return cams, own


def _points():
    rng = np.random.default_rng(0)
    return rng.uniform([-0.4, 0.1, -0.4], [0.4, 1.7, 0.4], size=(50, 3))


def _assert_same_projection(got, want):
    pts = _points()
    assert [c.id for c in got] == [c.id for c in want]
    for g, w in zip(got, want):
        assert (g.width, g.height) == (w.width, w.height)
        np.testing.assert_allclose(project(g, pts)[0], project(w, pts)[0], atol=1e-6)
        assert abs(np.linalg.det(g.R) - 1.0) < 1e-9 and np.all(np.diag(g.K) > 0)


def _manifest(root, calibration, **extra):
    root.mkdir(parents=True, exist_ok=True)
    doc = {"fps": 25, "frames": [0], "cameras": [f"c{i:02d}" for i in range(6)], "up": "z", "unit": 0.01,
           "calibration": calibration, "silhouettes": "{camera}/{frame}.png", **extra}
    (root / "dataset.yaml").write_text(yaml.safe_dump(doc))
    for i in range(6):
        (root / f"c{i:02d}").mkdir(exist_ok=True)
        cv2.imwrite(str(root / f"c{i:02d}" / "0.png"), np.zeros((H, W), np.uint8))
    return load_studio(root)


@pytest.mark.parametrize("scale", [1.0, -2.5, 1e-3])
def test_pmatrix_studio(tmp_path, scale):
    cams, own = _rig()
    for c in own:
        P = scale * c.K @ np.hstack([c.R, c.t[:, None]])
        (tmp_path / c.id).mkdir()
        (tmp_path / c.id / "cam_par.txt").write_text(c.id + " " + " ".join(f"{x:.17g}" for x in P.ravel()) + "\n")
    studio = _manifest(tmp_path, {"format": "pmatrix", "path": "{camera}/cam_par.txt"})
    got = load_cameras(studio)
    _assert_same_projection(got, cams)
    for g, c in zip(got, cams):
        np.testing.assert_allclose(g.K, c.K, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(g.R, c.R, atol=1e-9)
        np.testing.assert_allclose(g.t, c.t, atol=1e-9)


@pytest.mark.parametrize("text, message", [
    ("cam 1 2 3", "needs 12 numbers"),
    ("1 2 3 4 5 6 7 8 9 10 11 x", "incl. 'x'"),
    ("0 0 0 0 0 0 0 0 0 0 0 1", "singular"),
])
def test_bad_pmatrix_file(tmp_path, text, message):
    path = tmp_path / "P.txt"
    path.write_text(text)
    with pytest.raises(ReebkinError, match=message):
        read_pmatrix(path)


def test_pmatrix_sign_flips_are_undone():
    K = np.array([[500.0, 0.5, 80], [0, 510, 60], [0, 0, 1]])
    R = cv2.Rodrigues(np.array([0.2, -0.3, 0.1]))[0]
    t = np.array([0.1, -0.2, 3.0])
    P = K @ np.hstack([R, t[:, None]])
    for sign in (1.0, -1.0):
        cam = decompose_pmatrix(sign * P, camera="c", size=(W, H))
        np.testing.assert_allclose(cam.K, K, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(cam.R, R, atol=1e-9)
        np.testing.assert_allclose(cam.t, t, atol=1e-9)


def test_opencv_json(tmp_path):
    cams, own = _rig(k1=-0.05)
    save_calibration(tmp_path / "calibration.json", own[::-1])       # file order is not manifest order
    studio = _manifest(tmp_path, {"format": "opencv", "path": "calibration.json"})
    _assert_same_projection(load_cameras(studio), cams)


def _write_fs(path, cams, *, per_camera, rvec):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for c in cams:
        if not per_camera:
            fs.startWriteStruct(c.id, cv2.FILE_NODE_MAP)
        fs.write("camera_matrix" if rvec else "K", c.K)
        fs.write("distortion_coefficients" if rvec else "dist", c.dist.reshape(1, 5))
        if rvec:
            fs.write("rvec", cv2.Rodrigues(c.R)[0])
            fs.write("tvec", c.t.reshape(3, 1))
        else:
            fs.write("R", c.R)
            fs.write("t", c.t.reshape(3, 1))
            fs.write("width", int(c.width))
            fs.write("height", int(c.height))
        if not per_camera:
            fs.endWriteStruct()
    fs.release()


@pytest.mark.parametrize("per_camera, rvec", [(False, False), (True, True), (False, True)])
def test_opencv_filestorage_yaml(tmp_path, per_camera, rvec):
    cams, own = _rig(k1=-0.05)
    if per_camera:
        (tmp_path / "calib").mkdir()
        for c in own:
            _write_fs(tmp_path / "calib" / f"{c.id}.yml", [c], per_camera=True, rvec=rvec)
        path = "calib/{camera}.yml"
    else:
        _write_fs(tmp_path / "cameras.yml", own, per_camera=False, rvec=rvec)
        path = "cameras.yml"
    studio = _manifest(tmp_path, {"format": "opencv", "path": path})
    _assert_same_projection(load_cameras(studio), cams)


def test_opencv_yaml_missing_camera(tmp_path):
    _, own = _rig()
    _write_fs(tmp_path / "cameras.yml", own[:5], per_camera=False, rvec=False)
    studio = _manifest(tmp_path, {"format": "opencv", "path": "cameras.yml"})
    with pytest.raises(ReebkinError, match="no map node 'c05' for camera 'c05'"):
        load_cameras(studio)


def test_panoptic(tmp_path):
    cams, own = _rig(k1=-0.05)
    entries = [{"name": "99_99", "type": "kinect-color", "resolution": [1920, 1080], "K": np.eye(3).tolist(),
                "distCoef": [0] * 5, "R": np.eye(3).tolist(), "t": [[0], [0], [0]]}]
    entries += [{"name": c.id, "type": "hd", "resolution": [c.width, c.height], "K": c.K.tolist(),
                 "distCoef": c.dist.tolist(), "R": c.R.tolist(), "t": c.t.reshape(3, 1).tolist()} for c in own]
    (tmp_path / "calibration_take.json").write_text(json.dumps({"calibDataSource": "x", "cameras": entries}))
    studio = _manifest(tmp_path, {"format": "panoptic", "path": "calibration_take.json"})
    _assert_same_projection(load_cameras(studio), cams)
    doc = yaml.safe_load((tmp_path / "dataset.yaml").read_text())
    doc["cameras"].append("00_07")
    (tmp_path / "dataset.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ReebkinError, match="no camera named '00_07'"):
        load_cameras(load_studio(tmp_path))


@pytest.mark.parametrize("fmt", ["panoptic", "opencv_yaml"])
@pytest.mark.parametrize("bad, message", [
    ({"R": [[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, "sheared or scaled"),
    ({"R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]}, "a reflection"),
    ({"K": [[0.0, 0.0, 40.0], [0.0, 100.0, 30.0], [0.0, 0.0, 1.0]]}, "focal lengths fx = 0"),
])
def test_every_format_checks_the_camera_alike(tmp_path, fmt, bad, message):
    """A sheared R with det 1, a reflection and a zero focal length fail in each format as in JSON."""
    _, own = _rig()
    broken = dataclasses.replace(own[2], **{k: np.asarray(v) for k, v in bad.items()})
    cams = [*own[:2], broken, *own[3:]]
    if fmt == "panoptic":
        entries = [{"name": c.id, "resolution": [c.width, c.height], "K": c.K.tolist(), "distCoef": c.dist.tolist(),
                    "R": c.R.tolist(), "t": c.t.reshape(3, 1).tolist()} for c in cams]
        (tmp_path / "calibration_take.json").write_text(json.dumps({"cameras": entries}))
        studio = _manifest(tmp_path, {"format": "panoptic", "path": "calibration_take.json"})
    else:
        _write_fs(tmp_path / "cameras.yml", cams, per_camera=False, rvec=False)
        studio = _manifest(tmp_path, {"format": "opencv", "path": "cameras.yml"})
    with pytest.raises(ReebkinError, match=f"camera 'c02' .*{message}"):
        load_cameras(studio)


def test_image_size_comes_from_the_masks(tmp_path):
    cams, own = _rig()
    for c in own:
        (tmp_path / c.id).mkdir()
        P = c.K @ np.hstack([c.R, c.t[:, None]])
        (tmp_path / c.id / "P.txt").write_text(" ".join(map(str, P.ravel())))
    studio = _manifest(tmp_path, {"format": "pmatrix", "path": "{camera}/P.txt"})
    (tmp_path / "c03" / "0.png").unlink()
    with pytest.raises(ReebkinError, match="camera 'c03': image size unknown"):
        load_cameras(studio)


@pytest.mark.skipif(not CHILD_ROPE.is_dir(), reason="../shared/data/real/child_rope is absent")
def test_child_rope_as_published():
    """The real P-matrix studio: a coarse hull of frame 0 lies on the floor, child-sized, in the masks."""
    from reebkin.hull.carve import HullCarver, HullParams
    from reebkin.studio.inputs import read_mask

    root = Path(__file__).resolve().parents[2]
    studio = load_studio(CHILD_ROPE, manifest=root / "config" / "studios" / "child_rope.yaml")
    assert studio.frames == tuple(range(160)) and len(studio.cameras) == 10 and studio.axes.up == "z"
    cams = load_cameras(studio)
    assert all((c.width, c.height) == (1624, 1224) for c in cams)
    carver = HullCarver(cams, params=HullParams(voxel_mm=40.0, max_rejections=1))
    masks = {c.id: read_mask(studio, c.id, 0) for c in cams}
    hull = carver.carve(masks, frame=0)
    idx = np.argwhere(hull.occupancy)
    assert len(idx) > 100
    centres = hull.origin + hull.voxel_size * idx
    height = centres[:, 1].max() - centres[:, 1].min()
    assert 0.7 < height < 1.8 and abs(centres[:, 1].min()) < 0.15        # a child standing on z = 0
    inside = np.zeros(len(centres), int)
    for c in cams:
        uv, z = project(c, centres)
        u, v = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
        ok = (z > 0) & (u >= 0) & (u < c.width) & (v >= 0) & (v < c.height)
        inside[ok] += masks[c.id][v[ok], u[ok]] > 0
    assert inside.min() >= 9                                            # max_rejections = 1
