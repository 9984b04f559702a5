"""reebkin.studio.camera_checks: rotations, intrinsics, camera sets and views on analytic cameras."""

import numpy as np
import pytest

from _tiny_studio import cameras, look_at
from reebkin.camera import Camera
from reebkin.studio.camera_checks import check_camera, check_camera_sets, check_views


def _rotation_about_y(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _turned(camera, degrees):
    """The camera at the same place, its view turned `degrees` about the vertical."""
    centre = -camera.R.T @ camera.t
    return look_at(camera.id, centre, centre + _rotation_about_y(degrees) @ (np.array([0.0, 1, 0]) - centre))


def test_a_rotation_passes_and_a_sheared_one_with_det_one_fails():
    cam = cameras()[0]
    assert check_camera(cam, file="c.json") == []
    sheared = Camera("s", cam.width, cam.height, cam.K, cam.dist, cam.R @ [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]],
                     cam.t)
    assert np.isclose(np.linalg.det(sheared.R), 1.0)
    assert [p.camera for p in check_camera(sheared, file="c.json")] == ["s"]


def test_camera_sets_compare_both_ways():
    problems = check_camera_sets(["a", "b"], ["b", "c"], manifest_file="m.yaml", calibration_file="c.json")
    assert [(p.severity, p.camera) for p in problems] == [("error", "a"), ("warning", "c")]
    assert check_camera_sets(["a"], ["a"], manifest_file="m", calibration_file="c") == []


def test_check_views_finds_two_bad_cameras_and_blames_no_good_one():
    cams = cameras() + [look_at("c04", [1.8, 1.5, 1.8]), look_at("c05", [-1.8, 1.5, -1.8])]
    for i, degrees in ((1, 80), (4, -80)):
        cams[i] = _turned(cams[i], degrees)
    assert sorted(p.camera for p in check_views(cams, file="c")) == ["c01", "c04"]


def test_check_views_with_one_or_no_camera_is_silent():
    assert check_views([], file="c") == []
    assert check_views(cameras()[:1], file="c") == []



@pytest.mark.parametrize("degrees, how", [(0, None), (20, None), (80, "sees no point of"), (120, "points away from")])
def test_a_camera_turned_away_from_the_others_is_found(degrees, how):
    cams = cameras()
    cams[2] = _turned(cams[2], degrees)
    problems = check_views(cams, file="calibration.json")
    assert [(p.camera, p.message.startswith(how)) for p in problems] == ([] if how is None else [("c02", True)])


@pytest.mark.parametrize("K, words", [
    ([[0.0, 0, 80], [0, 150, 60], [0, 0, 1]], ["K has fx = 0"]),
    ([[150.0, 0, 80], [0, -1, 60], [0, 0, 1]], ["K has fy = -1"]),
    ([[150.0, 0, -100], [0, 150, 60], [0, 0, 1]], ["principal point (-100, 60)"]),
    ([[150.0, 0, 80], [0, 150, 200], [0, 0, 1]], ["principal point (80, 200)"]),
    ([[150.0, 0, 80], [0, 150, 60], [0, 0, 1]], []),
])
def test_intrinsics(K, words):
    cam = cameras()[0]
    cam = Camera(cam.id, cam.width, cam.height, np.array(K), cam.dist, cam.R, cam.t)
    problems = check_camera(cam, file="c.json")
    assert [p.message[:len(w)] for p, w in zip(problems, words)] == words and len(problems) == len(words)
    assert all((p.camera, p.file, p.frame) == ("c00", "c.json", None) for p in problems)


@pytest.mark.parametrize("R, words", [
    (np.eye(3) * 1.01, "not a rotation (|R^T R - I| = 0.02: sheared or scaled)"),
    (np.diag([1.0, 1.0, -1.0]), "not a rotation (det -1: a reflection)"),
])
def test_scaled_and_reflected_rotations(R, words):
    cam = cameras()[0]
    bad = Camera(cam.id, cam.width, cam.height, cam.K, cam.dist, R, cam.t)
    assert [p.message for p in check_camera(bad, file="c.json")] == ["R is " + words]
