"""Tests of reebkin.kin.silhouettefield: distance of points from a frame's silhouettes."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.camera import project
from reebkin.kin.silhouettefield import SilhouetteField

sys.path.insert(0, str(Path(__file__).parent))
from _cameras import look_at  # noqa: E402

SIZE = 101


def _camera(eye, centre=(0.0, 0.0, 0.0), focal=100.0, cid="c"):
    return look_at(eye, centre, size=SIZE, focal=focal, principal=SIZE // 2, cid=cid)


def _disc_mask(camera, centre, radius_px):
    """A round silhouette of `radius_px` pixels around the projection of `centre`."""
    (u, v), = project(camera, np.asarray(centre, float)[None])[0]
    rows, cols = np.mgrid[:SIZE, :SIZE]
    return (np.hypot(cols - u, rows - v) <= radius_px).astype(np.uint8) * 255


def test_inside_is_zero_and_outside_is_the_gap_in_metres_at_the_depth():
    cam = _camera([0, 0, -2.0])
    field = SilhouetteField([cam], [_disc_mask(cam, [0, 0, 0], 10)])
    # 10 px at 2 m with f = 100 is 0.2 m; a point 0.5 m off axis lies 0.3 m outside.
    d, _ = field(np.array([[0.05, 0.0, 0.0], [0.5, 0.0, 0.0]]))
    np.testing.assert_allclose(d[:, 0], [0.0, 0.3], atol=0.012)


def test_gradient_matches_finite_differences_outside():
    cams = [_camera([0, 0, -2.0], cid="a"), _camera([2.0, 0.3, 0.0], cid="b")]
    field = SilhouetteField(cams, [_disc_mask(c, [0, 0, 0], 8) for c in cams])
    p = np.array([[0.31, 0.27, 0.18]])
    _, g = field(p)
    h = 1e-3
    num = np.stack([(field(p + h * e)[0] - field(p - h * e)[0])[0] / (2 * h)
                    for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(g[0], num, atol=0.05)
    assert np.all(np.linalg.norm(g[0], axis=1) > 0.5)


def test_off_the_image_the_distance_keeps_growing():
    cam = _camera([0, 0, -2.0])
    field = SilhouetteField([cam], [_disc_mask(cam, [0, 0, 0], 5)])
    d, g = field(np.array([[2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]))
    assert d[1, 0] > d[0, 0] > 1.0
    assert g[1, 0] @ np.array([1.0, 0, 0]) > 0.5


@pytest.mark.parametrize("mask", [None, np.zeros((SIZE, SIZE), np.uint8)])
def test_a_camera_without_silhouette_says_nothing(mask):
    cam = _camera([0, 0, -2.0])
    field = SilhouetteField([cam], [mask])
    assert len(field) == 0
    d, g = field(np.zeros((4, 3)))
    assert d.shape == (4, 0) and g.shape == (4, 0, 3)


def test_a_point_behind_the_camera_is_not_judged_by_it():
    cam = _camera([0, 0, -2.0])
    field = SilhouetteField([cam], [_disc_mask(cam, [0, 0, 0], 5)])
    d, g = field(np.array([[0.0, 0.0, -3.0]]))
    assert d[0, 0] == 0.0 and np.all(g == 0.0)


def test_wrong_mask_size_and_count_are_value_errors():
    cam = _camera([0, 0, -2.0])
    with pytest.raises(ValueError, match="mask"):
        SilhouetteField([cam], [np.zeros((5, 5), np.uint8)])
    with pytest.raises(ValueError, match="masks"):
        SilhouetteField([cam], [])


def test_distance_alone_equals_the_distance_with_gradient():
    # Inside, outside, off the window's table and behind a camera: the same distances.
    cams = [_camera([0, 0, -2.0], cid="a"), _camera([2.0, 0, 0], cid="b"), _camera([0, 0, 0.5], cid="c")]
    masks = [_disc_mask(c, [0.0, 0, 0], 6) for c in cams[:2]] + [np.zeros((SIZE, SIZE), np.uint8)]
    masks[2][50, 50] = 255
    field = SilhouetteField(cams, masks)
    pts = np.array([[0.0, 0, 0], [0.3, 0.1, 0.0], [0.0, 3.0, 0.2], [0.0, 0.0, 1.0]])
    before = pts.copy()
    d, _ = field(pts)
    np.testing.assert_array_equal(field.distance(pts), d)
    np.testing.assert_array_equal(pts, before)
    assert field.distance(np.zeros((0, 3))).shape == (0, 3)
