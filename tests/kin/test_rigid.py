"""Tests of reebkin.kin.rigid: least rotations, Kabsch fits, velocities, frame changes."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reebkin.errors import ReebkinError
from reebkin.kin.rigid import (COLLINEAR, kabsch, minimal_rotation, node_velocities, to_local,
                               to_world, unit)


def test_minimal_rotation_known_answers():
    u = np.array([[1.0, 0, 0], [0, 1, 0]])
    v = np.array([[0.0, 1, 0], [0, 0, 3]])
    r = minimal_rotation(u, v)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", r, u), [[0, 1, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r), 1.0)
    flip = minimal_rotation(np.array([0, 0, 1.0]), np.array([0, 0, -1.0]))
    np.testing.assert_allclose(flip @ [0, 0, 1.0], [0, 0, -1.0], atol=1e-12)
    np.testing.assert_allclose(minimal_rotation(u[:1], u[:1])[0], np.eye(3), atol=1e-12)


def test_kabsch_recovers_known_motions():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(6, 3))
    rot = Rotation.from_rotvec(rng.normal(size=(4, 3))).as_matrix()
    shift = rng.normal(size=(4, 3))
    dst = np.einsum("tij,mj->tmi", rot, src) + shift[:, None]
    got_rot, got_shift = kabsch(src, dst)
    np.testing.assert_allclose(got_rot, rot, atol=1e-10)
    np.testing.assert_allclose(got_shift, shift, atol=1e-10)


def test_kabsch_of_collinear_points_turns_the_line_least():
    src = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    dst = np.array([[[0.0, 0, 0], [0, 1, 0], [0, 2, 0]]])        # the line turned onto y
    rot, shift = kabsch(src, dst)
    np.testing.assert_allclose(rot[0], minimal_rotation(np.array([1.0, 0, 0]),
                                                        np.array([0.0, 1, 0])), atol=1e-12)
    np.testing.assert_allclose(rot[0] @ src.T + shift[0][:, None], dst[0].T, atol=1e-12)
    assert 0 < COLLINEAR < 1


def test_node_velocities_divide_by_the_frame_step_and_reject_unordered_frames():
    p = np.zeros((3, 2, 3))
    p[:, 1, 2] = [0.0, 2.0, 8.0]
    v = node_velocities(np.array([4, 5, 7]), p)
    np.testing.assert_allclose(v[:, 1, 2], [2.0, 3.0])
    assert v.shape == (2, 2, 3)
    with pytest.raises(ReebkinError, match="increasing"):
        node_velocities(np.array([0, 2, 2]), p)


def test_to_local_and_to_world_round_trip():
    rng = np.random.default_rng(1)
    rot = Rotation.from_rotvec(rng.normal(size=(5, 3))).as_matrix()
    origin, pts = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(to_world(rot, origin, to_local(rot, origin, pts)), pts, atol=1e-12)
    fixed = to_world(rot, origin, np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(np.linalg.norm(fixed - origin, axis=1), 1.0)


def test_unit_of_a_zero_vector_points_down():
    np.testing.assert_allclose(unit(np.array([[2.0, 0, 0], [0, 0, 0]])), [[1, 0, 0], [0, -1, 0]])
