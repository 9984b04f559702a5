"""Studio axes: up axis and unit to the internal frame (Y up, metres) and back."""

import numpy as np
import pytest

from reebkin.camera import Camera, project
from reebkin.studio import UP_AXES, Axes, up_rotation

RNG = np.random.default_rng(3)
UNIT_OF = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


def _axis(name):
    return -UNIT_OF[name[1]] if name.startswith("-") else UNIT_OF[name]


@pytest.mark.parametrize("up", UP_AXES)
def test_rotation_is_proper_and_carries_up_to_y(up):
    R = up_rotation(up)
    np.testing.assert_array_equal(R @ R.T, np.eye(3))
    assert np.linalg.det(R) == 1.0
    np.testing.assert_array_equal(R @ _axis(up), [0.0, 1.0, 0.0])


@pytest.mark.parametrize("up", UP_AXES)
@pytest.mark.parametrize("unit", [1.0, 0.01, 0.001])
def test_points_round_trip(up, unit):
    axes = Axes(up=up, unit=unit)
    p = RNG.normal(size=(7, 3)) * 100
    np.testing.assert_allclose(axes.to_studio(axes.to_internal(p)), p, rtol=1e-12)
    inner = axes.to_internal(p)
    np.testing.assert_allclose(axes.from_studio_mm(axes.to_studio_mm(inner)), inner, atol=1e-12)
    # Heights: the studio's up component becomes internal y, in metres.
    np.testing.assert_allclose(inner[:, 1], unit * (p @ _axis(up)))
    # The output tables: studio axes, mm (unit only matters on the way in).
    np.testing.assert_allclose(axes.to_studio_mm(inner), 1000.0 * unit * p, rtol=1e-12)


@pytest.mark.parametrize("up", UP_AXES)
def test_camera_to_internal_keeps_every_pixel(up):
    axes = Axes(up=up, unit=0.01)
    K = np.array([[300.0, 0, 80], [0, 310, 60], [0, 0, 1]])
    angle = 0.4
    R = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    cam = Camera("c", 160, 120, K, np.array([-0.05, 0.01, 0, 0, 0]), R, np.array([10.0, -20.0, 400.0]))
    points = RNG.normal(size=(20, 3)) * 30
    inner = axes.camera_to_internal(cam)
    np.testing.assert_allclose(project(inner, axes.to_internal(points))[0], project(cam, points)[0], atol=1e-9)
    assert abs(np.linalg.det(inner.R) - 1.0) < 1e-12


@pytest.mark.parametrize("up", UP_AXES)
def test_volume_is_carried_exactly(up):
    axes = Axes(up=up, unit=0.5)
    occ = RNG.random((3, 4, 5)) > 0.6
    origin, voxel = np.array([1.0, -2.0, 3.0]), 0.2
    out, out_origin, out_voxel = axes.volume_to_internal(occ, origin, voxel)
    assert out_voxel == pytest.approx(0.1) and out.sum() == occ.sum()
    before = axes.to_internal(origin + voxel * np.argwhere(occ))
    after = out_origin + out_voxel * np.argwhere(out)
    key = lambda a: a[np.lexsort(np.round(a, 9).T)]  # noqa: E731
    np.testing.assert_allclose(key(after), key(before), atol=1e-12)


@pytest.mark.parametrize("up, unit", [("w", 1.0), ("y", 0.0), ("y", -1.0), ("z", float("nan"))])
def test_bad_axes(up, unit):
    with pytest.raises(ValueError):
        Axes(up=up, unit=unit)


def test_identity_and_matrix():
    assert Axes().is_identity and not Axes(up="z").is_identity and not Axes(unit=0.01).is_identity
    m = Axes(up="z", unit=0.01).matrix()
    np.testing.assert_allclose(m @ [0, 0, 100, 1], [0, 1, 0, 1])
