import json

import numpy as np
import pytest

from reebkin.camera import (Camera, camera_center, load_calibration, project, project_stacked,
                            save_calibration, stack_cameras)
from reebkin.errors import ReebkinError


def _look_at(eye, target):
    """World-to-camera R, t of a camera at `eye` looking at `target` (OpenCV: y down)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ eye


def _camera(dist=(0, 0, 0, 0, 0)):
    R, t = _look_at([0, 1, 4], [0, 1, 0])
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    return Camera("c00", 640, 480, K, np.array(dist, float), R, t)


def test_target_projects_to_principal_point():
    uv, z = project(_camera(), np.array([[0.0, 1.0, 0.0]]))
    np.testing.assert_allclose(uv, [[320.0, 240.0]], atol=1e-9)
    np.testing.assert_allclose(z, [4.0])


def test_known_offsets_project_by_focal_over_depth():
    # A point 0.4 m up at depth 4 m lies 500 * 0.4 / 4 = 50 px above the centre (v decreases).
    uv, _ = project(_camera(), np.array([[0.0, 1.4, 0.0], [0.4, 1.0, 0.0]]))
    np.testing.assert_allclose(uv[0], [320.0, 190.0], atol=1e-9)
    assert abs(abs(uv[1, 0] - 320.0) - 50.0) < 1e-9


def test_point_behind_camera_is_nan():
    uv, z = project(_camera(), np.array([[0.0, 1.0, 8.0]]))
    assert z[0] < 0 and np.isnan(uv).all()


def test_radial_distortion_pushes_points_outward():
    p = np.array([[0.8, 1.0, 0.0]])
    plain, _ = project(_camera(), p)
    barrel, _ = project(_camera(dist=(0.1, 0, 0, 0, 0)), p)
    assert abs(barrel[0, 0] - 320) > abs(plain[0, 0] - 320)


def test_stacked_projection_is_each_camera_s_own():
    # Three cameras, one with lens distortion, one seeing a point behind it (NaN, negative z).
    cams = [_camera(), _camera(dist=(0.1, -0.02, 0.001, 0.002, 0.01)),
            Camera("c02", 640, 480, _camera().K, np.zeros(5), np.diag([1.0, -1.0, -1.0]),
                   np.array([0.0, 0.0, 0.5]))]
    pts = np.array([[0.0, 1.0, 0.0], [0.3, 1.2, -0.4], [-0.5, 0.4, 2.0]])
    uv, z = project_stacked(np.stack([c.K for c in cams]), np.stack([c.dist for c in cams]),
                            np.stack([c.R for c in cams]), np.stack([c.t for c in cams]), pts)
    assert uv.shape == (3, 3, 2) and z.shape == (3, 3)
    for k, cam in enumerate(cams):
        one_uv, one_z = project(cam, pts)
        np.testing.assert_array_equal(uv[k], one_uv)
        np.testing.assert_array_equal(z[k], one_z)
    assert np.isnan(uv[2, 2]).all() and z[2, 2] < 0


def test_center_matches_eye():
    np.testing.assert_allclose(camera_center(_camera()), [0, 1, 4], atol=1e-12)


def test_calibration_round_trip(tmp_path):
    cams = (_camera(), _camera(dist=(0.01, -0.002, 0.0, 0.0, 0.0)))
    cams = (cams[0], Camera("c01", *[getattr(cams[1], f) for f in ("width", "height", "K", "dist", "R", "t")]))
    save_calibration(tmp_path / "calibration.json", cams)
    back = load_calibration(tmp_path / "calibration.json")
    assert [c.id for c in back] == ["c00", "c01"]
    for a, b in zip(cams, back):
        for f in ("K", "dist", "R", "t"):
            np.testing.assert_allclose(getattr(a, f), getattr(b, f))


def test_input_points_not_modified():
    p = np.array([[0.1, 1.2, 0.3]])
    before = p.copy()
    project(_camera(), p)
    np.testing.assert_array_equal(p, before)


@pytest.mark.parametrize("mutate, message", [
    (lambda c: c.pop("K"), "has no 'K'"),
    (lambda c: c.update(R=[[1, 0], [0, 1]]), "field 'R'"),
    (lambda c: c.update(t=["a", 0, 0]), "not numeric"),
    (lambda c: c.update(width=0), "positive integer 'width'"),
    (lambda c: c.update(R=[[2, 0, 0], [0, 1, 0], [0, 0, 1]]), "not a rotation"),
    (lambda c: c.update(R=[[1, 0.2, 0], [0, 1, 0], [0, 0, 1]]), r"not a rotation \(\|R\^T R - I\| = 0.2: sheared"),
    (lambda c: c.update(R=[[1, 0, 0], [0, 1, 0], [0, 0, -1]]), r"not a rotation \(det -1"),
    (lambda c: c["K"][0].__setitem__(0, 0.0), "fx = 0, fy = .*set positive focal lengths"),
    (lambda c: c["K"][1].__setitem__(1, -5.0), "fy = -5; set positive"),
])
def test_malformed_camera_names_file_and_camera(tmp_path, mutate, message):
    save_calibration(tmp_path / "cal.json", (_camera(),))
    data = json.loads((tmp_path / "cal.json").read_text())
    mutate(data["cameras"][0])
    (tmp_path / "cal.json").write_text(json.dumps(data))
    with pytest.raises(ReebkinError, match=message) as info:
        load_calibration(tmp_path / "cal.json")
    assert "cal.json" in str(info.value) and "c00" in str(info.value)


@pytest.mark.parametrize("text", ["", "{", "[]", '{"cameras": []}'])
def test_unusable_calibration_file(tmp_path, text):
    (tmp_path / "cal.json").write_text(text)
    with pytest.raises(ReebkinError, match="cal.json"):
        load_calibration(tmp_path / "cal.json")


def test_missing_calibration_file(tmp_path):
    with pytest.raises(ReebkinError, match="not found"):
        load_calibration(tmp_path / "nope.json")


def test_project_without_distortion_is_the_polynomials_bits():
    # Zero coefficients skip the distortion polynomial: it would return x and y unchanged.
    rng = np.random.default_rng(0)
    K = np.array([[[500.0, 0.0, 320.0], [0.0, 510.0, 240.0], [0.0, 0.0, 1.0]]] * 2)
    R = np.stack([np.eye(3), np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])])
    t = np.array([[0.1, 0.2, 3.0], [0.0, -0.1, 4.0]])
    points = np.vstack([rng.uniform(-2, 2, size=(500, 3)), [[0.0, 0.0, 0.0], [0.0, 0.0, -9.0]]])
    uv, z = project_stacked(K, np.zeros((2, 5)), R, t, points)
    xc = points @ np.swapaxes(R, 1, 2) + t[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(xc[..., 2] > 0, xc[..., 0] / xc[..., 2], np.nan)
        y = np.where(xc[..., 2] > 0, xc[..., 1] / xc[..., 2], np.nan)
    r2, zero = x * x + y * y, np.zeros((2, 1))
    radial = 1.0 + r2 * (zero + r2 * (zero + r2 * zero))
    xd = x * radial + 2 * zero * x * y + zero * (r2 + 2 * x * x)
    yd = y * radial + zero * (r2 + 2 * y * y) + 2 * zero * x * y
    want = np.stack([K[:, 0, 0, None] * xd + K[:, 0, 1, None] * yd + K[:, 0, 2, None],
                     K[:, 1, 1, None] * yd + K[:, 1, 2, None]], axis=-1)
    np.testing.assert_array_equal(uv.view(np.int64), want.view(np.int64))
    np.testing.assert_array_equal(z, xc[..., 2])


@pytest.mark.parametrize("n", [0, 1, 3])
def test_stack_cameras_shapes_and_values(n):
    cams = [Camera(f"c{k}", 4, 4, np.eye(3) * (k + 1), np.full(5, 0.1 * k), np.eye(3),
                   np.array([0.0, 0.0, k])) for k in range(n)]
    K, dist, R, t = stack_cameras(cams)
    assert (K.shape, dist.shape, R.shape, t.shape) == ((n, 3, 3), (n, 5), (n, 3, 3), (n, 3))
    for k, c in enumerate(cams):
        np.testing.assert_array_equal(K[k], c.K)
        np.testing.assert_array_equal(dist[k], c.dist)
        np.testing.assert_array_equal(t[k], c.t)
