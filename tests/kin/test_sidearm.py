"""Tests of reebkin.kin.sidearm: a hanging arm traced down the side of a body surface."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.kin.sidearm import HANGING_COS, is_hanging, side_arm

sys.path.insert(0, str(Path(__file__).parent))

from _surfaces import box_points, cylinder_points  # noqa: E402


# Torso 0.24 m wide (x is left), arm of radius 0.04 hanging 0.18 m beside its middle.
SHOULDER = np.array([0.18, 1.4, 0.0])
TORSO = box_points((-0.12, 0.8, -0.1), (0.12, 1.45, 0.1))


def _body(arm_dir, length=0.5):
    end = SHOULDER + length * arm_dir / np.linalg.norm(arm_dir)
    return np.vstack([TORSO, cylinder_points(SHOULDER, end, 0.04)]), end


def test_hanging_arm_centre_line_on_the_arm_axis():
    v, end = _body(np.array([0.0, -1.0, 0.0]))
    line = side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5, radius=0.04)
    np.testing.assert_allclose(line[0], SHOULDER)
    np.testing.assert_allclose(line[1:, [0, 2]], np.tile([0.18, 0.0], (len(line) - 1, 1)),
                               atol=0.005)
    assert abs(line[-1, 1] - end[1]) <= 0.02
    assert np.all(np.diff(line[:, 1]) < 0)


def test_arm_swung_forwards_is_followed():
    """Arm 30 degrees forwards (+z) from the vertical: each slice's centre lies on its axis."""
    a = np.radians(30.0)
    v, _ = _body(np.array([0.0, -np.cos(a), np.sin(a)]))
    line = side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5, radius=0.04)
    drop = SHOULDER[1] - line[1:, 1]
    inside = drop < 0.5 * np.cos(a) - 0.04      # slices clear of the arm's cut-off end
    np.testing.assert_allclose(line[1:][inside, 2], drop[inside] * np.tan(a), atol=0.01)
    np.testing.assert_allclose(line[1:][inside, 0], 0.18, atol=0.005)
    assert np.linalg.norm(line[-1] - SHOULDER) == pytest.approx(0.5, abs=0.03)


def test_right_side_mirrors_and_rotated_frame_rotates():
    v, _ = _body(np.array([0.0, -1.0, 0.1]))
    left = side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5)
    mirror = np.array([-1.0, 1.0, 1.0])
    right = side_arm(v * mirror, np.eye(3), SHOULDER * mirror, side="right", reach=0.5)
    np.testing.assert_allclose(right, left * mirror, atol=1e-12)
    th = 0.7
    rot = np.array([[np.cos(th), 0.0, np.sin(th)], [0.0, 1.0, 0.0], [-np.sin(th), 0.0, np.cos(th)]])
    turned = side_arm(v @ rot.T, rot, rot @ SHOULDER, side="left", reach=0.5)
    np.testing.assert_allclose(turned, left @ rot.T, atol=1e-9)


def test_input_not_modified_and_deterministic():
    v, _ = _body(np.array([0.0, -1.0, 0.0]))
    before = v.copy()
    a = side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5)
    b = side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5)
    np.testing.assert_array_equal(v, before)
    np.testing.assert_array_equal(a, b)
    assert a.dtype == np.float64 and a.shape[1] == 3


@pytest.mark.parametrize("vertices", [np.zeros((0, 3)), np.array([[0.18, 1.3, 0.0]]),
                                      np.tile([0.18, 1.35, 0.0], (50, 1))])
def test_no_arm_side_gives_empty(vertices):
    """Empty, a single vertex, and a degenerate cloud (one point repeated in one slice)."""
    line = side_arm(vertices, np.eye(3), SHOULDER, side="left", reach=0.5)
    assert line.shape == (0, 3)


def test_arm_on_the_other_side_is_not_found():
    v = cylinder_points(SHOULDER * [-1, 1, 1], SHOULDER * [-1, 1, 1] - [0.0, 0.5, 0.0], 0.04)
    assert side_arm(v, np.eye(3), SHOULDER, side="left", reach=0.5).shape == (0, 3)


@pytest.mark.parametrize("kwargs,match", [
    (dict(side="up", reach=0.5), "side"),
    (dict(side="left", reach=0.0), "reach"),
])
def test_bad_options_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        side_arm(TORSO, np.eye(3), SHOULDER, **kwargs)


@pytest.mark.parametrize("vertices,rotation,shoulder", [
    (np.zeros((5, 2)), np.eye(3), SHOULDER),
    (TORSO, np.eye(2), SHOULDER),
    (TORSO, np.eye(3), SHOULDER[:2]),
])
def test_wrong_shapes_rejected(vertices, rotation, shoulder):
    with pytest.raises(ValueError, match="expected"):
        side_arm(vertices, rotation, shoulder, side="left", reach=0.5)


@pytest.mark.parametrize("angle,hanging", [(0.0, True), (44.0, True), (46.0, False),
                                           (90.0, False), (180.0, False)])
def test_is_hanging_at_45_degrees(angle, hanging):
    a = np.radians(angle)
    end = np.array([0.0, -np.cos(a), np.sin(a)])
    assert is_hanging(np.zeros(3), end, np.eye(3)) is hanging
    assert HANGING_COS == pytest.approx(np.cos(np.radians(45.0)))


def test_is_hanging_zero_length_arm_is_not():
    assert is_hanging(np.ones(3), np.ones(3), np.eye(3)) is False
