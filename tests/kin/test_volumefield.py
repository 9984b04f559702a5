"""Tests of reebkin.kin.volumefield: signed distance of points from a frame's hull."""

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.volumefield import VolumeField, inside_distance

VOXEL = 0.02
# A box of 20 x 10 x 10 voxels (0.4 x 0.2 x 0.2 m) from voxel 5 on, in a 30-voxel grid.
_OCC = np.zeros((30, 30, 30), bool)
_OCC[5:25, 5:15, 5:15] = True


def _field():
    return VolumeField(_OCC, np.zeros(3), VOXEL)


def test_signed_distance_and_gradient_of_a_box():
    # Voxel centres 5..24 along x: the surface lies half a voxel outside them, at 0.09 and 0.49 m.
    d, g = _field()(np.array([[0.29, 0.19, 0.19], [0.29, 0.19, 0.39], [0.29, 0.19, 0.29]]))
    np.testing.assert_allclose(d, [-0.10, 0.10, 0.0], atol=0.011)
    np.testing.assert_allclose(g[1], [0, 0, 1], atol=0.05)


def test_outside_the_grid_adds_the_way_to_it():
    d, g = _field()(np.array([[0.29, 0.19, 2.0]]))
    assert d[0] > 2.0 - 0.29 - 0.05
    np.testing.assert_allclose(g[0], [0, 0, 1], atol=1e-9)


def test_distance_alone_equals_the_distance_with_gradient():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.2, 0.8, (200, 3))
    before = pts.copy()
    field = _field()
    np.testing.assert_array_equal(field.distance(pts), field(pts)[0])
    np.testing.assert_array_equal(pts, before)


@pytest.mark.parametrize("occupancy", [np.zeros((4, 4, 4), bool), np.ones((4, 4), bool)])
def test_an_empty_or_flat_hull_is_refused(occupancy):
    with pytest.raises(ReebkinError, match="no occupied voxel"):
        VolumeField(occupancy, np.zeros(3), VOXEL)


@pytest.mark.parametrize("pad", [0, 1, 4])
def test_inside_distance_equals_the_whole_arrays_transform(pad):
    # Computed on the occupied box grown by a voxel; the values must be the whole array's,
    # bit for bit, also where the body touches the array's edge (pad 0).
    from scipy.ndimage import distance_transform_edt

    rng = np.random.default_rng(pad)
    occ = np.pad(rng.random((12, 20, 9)) < 0.8, pad)
    np.testing.assert_array_equal(inside_distance(occ).view(np.int64),
                                  distance_transform_edt(occ).view(np.int64))
    assert not inside_distance(np.zeros((3, 4, 5), bool)).any()
