"""Tests of reebkin.evaluate.plausibility: criteria without ground truth, on known answers."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.evaluate.plausibility import (BONE_SAMPLES, HULL_TOLERANCE_M, SILHOUETTE_TOLERANCE_M, HullDistance,
                                           SilhouetteDistance, acceleration_magnitude, bone_inside_hull,
                                           bone_samples, jitter_rms_acceleration, left_right_pairs,
                                           left_right_swaps, silhouette_distance, silhouette_inside)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "hull"))
from _sphere_studio import SPHERE_CENTRE, SPHERE_RADIUS, look_at, sphere_mask  # noqa: E402

# Fine enough that the 20 mm tolerance is several pixels wide (6.4 px at the 2.5 m distance).
FOCAL, WIDTH, HEIGHT, DISTANCE = 800.0, 640, 480, 2.5


@pytest.fixture(scope="module")
def studio():
    """8 cameras around the analytic sphere (4 at +30 deg, 4 at -30 deg) and their exact masks."""
    cams = []
    for i in range(8):
        elevation, azimuth = np.radians(30 if i % 2 == 0 else -30), np.radians(45 * i)
        direction = np.array([np.cos(elevation) * np.cos(azimuth), np.sin(elevation),
                              np.cos(elevation) * np.sin(azimuth)])
        cams.append(look_at(f"c{i:02d}", SPHERE_CENTRE + DISTANCE * direction, SPHERE_CENTRE,
                            width=WIDTH, height=HEIGHT, focal=FOCAL))
    return cams, [sphere_mask(c) for c in cams]


def _at(direction, radius):
    d = np.asarray(direction, float)
    return SPHERE_CENTRE + radius * d / np.linalg.norm(d)


def test_the_sphere_centre_is_inside_every_silhouette(studio):
    cams, masks = studio
    d = SilhouetteDistance(cams, masks).distance_m(SPHERE_CENTRE[None])
    assert d.shape == (1, 8)
    np.testing.assert_array_equal(d, 0.0)
    assert silhouette_inside(SPHERE_CENTRE[None, None], cams, [masks]).tolist() == [[True]]


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 1, 0), (0, 0, -1), (1, -1, 1)])
def test_a_point_10_cm_outside_the_sphere_is_outside(studio, direction):
    cams, masks = studio
    point = _at(direction, SPHERE_RADIUS + 0.10)
    assert not SilhouetteDistance(cams, masks).inside(point[None])[0]
    assert silhouette_distance(point[None, None], cams, [masks])[0, 0] > 0.05


@pytest.mark.parametrize("direction", [(0, 0, 1), (1, 0, 0), (0, 1, 0), (-1, -1, 0)])
def test_15_mm_outside_the_surface_counts_as_inside(studio, direction):
    cams, masks = studio
    point = _at(direction, SPHERE_RADIUS + 0.015)
    assert SilhouetteDistance(cams, masks).inside(point[None])[0]


def test_30_mm_outside_the_surface_does_not(studio):
    # Across camera c00's axis: it sees the point ~28 mm beyond the sphere's outline.
    cams, masks = studio
    point = _at((0, 0, 1), SPHERE_RADIUS + 0.030)
    d = SilhouetteDistance(cams, masks).distance_m(point[None])[0]
    assert d.max() == pytest.approx(0.028, abs=0.005)  # pixels of 3.1 mm at 2.5 m
    assert not SilhouetteDistance(cams, masks).inside(point[None])[0]
    assert SilhouetteDistance(cams, masks).inside(point[None], tolerance_m=0.035)[0]


def test_the_tolerance_in_pixels_shrinks_with_depth():
    from reebkin.camera import Camera

    cam = Camera("c", 101, 101, np.array([[100.0, 0, 50], [0, 100.0, 50], [0, 0, 1]]), np.zeros(5), np.eye(3),
                 np.zeros(3))
    mask = np.zeros((101, 101), np.uint8)
    mask[50, 50] = 255
    # 4 pixels off the silhouette pixel: 40 mm at 1 m, 20 mm at 0.5 m, 80 mm at 2 m.
    points = np.array([[0.04, 0, 1.0], [0.02, 0, 0.5], [0.08, 0, 2.0]])
    np.testing.assert_allclose(SilhouetteDistance([cam], [mask]).distance_m(points)[:, 0], [0.04, 0.02, 0.08],
                               atol=1e-9)
    assert SilhouetteDistance([cam], [mask]).inside(points).tolist() == [False, True, False]


def test_cameras_without_a_mask_are_ignored_and_empty_masks_reject(studio):
    cams, masks = studio
    outside = _at((1, 0, 0), SPHERE_RADIUS + 0.10)[None]
    none = SilhouetteDistance(cams, [None] * 8)
    assert np.isnan(none.distance_m(outside)).all()
    assert none.inside(outside)[0]
    empty = SilhouetteDistance(cams, [np.zeros_like(masks[0])] + list(masks[1:]))
    d = empty.distance_m(SPHERE_CENTRE[None])[0]
    assert d[0] == np.inf and not empty.inside(SPHERE_CENTRE[None])[0]


def test_points_behind_a_camera_and_off_the_image(studio):
    cams, masks = studio
    eye = -cams[0].R.T @ cams[0].t
    behind = eye + (eye - SPHERE_CENTRE)
    d = SilhouetteDistance(cams[:1], masks[:1]).distance_m(behind[None])
    assert d[0, 0] == np.inf
    # Far to the side: off camera c00's image, still a finite distance (edge plus the way to it).
    side = SPHERE_CENTRE + 5.0 * np.cross(SPHERE_CENTRE - eye, [0, 1, 0])
    d = SilhouetteDistance(cams[:1], masks[:1]).distance_m(side[None])
    assert np.isfinite(d[0, 0]) and d[0, 0] > 1.0


def test_tables_windowed_on_the_points_give_the_whole_images_distances(studio):
    # Inside, just outside, far outside, off the image, behind a camera, absent: all as before.
    cams, masks = studio
    eye = -cams[0].R.T @ cams[0].t
    pts = np.array([SPHERE_CENTRE, _at([1, 0, 0], SPHERE_RADIUS + 0.03), _at([0, 1, 1], 1.5),
                    SPHERE_CENTRE + 5.0 * np.cross(SPHERE_CENTRE - eye, [0, 1, 0]),
                    eye + (eye - SPHERE_CENTRE), [np.nan, 0.0, 0.0]])
    before = pts.copy()
    whole = SilhouetteDistance(cams, masks).distance_m(pts)
    windowed = SilhouetteDistance(cams, masks, points=pts)
    np.testing.assert_array_equal(windowed.distance_m(pts), whole)
    np.testing.assert_array_equal(pts, before)
    # A point it was not told of, beyond the windows: an upper bound of its distance.
    other = _at([0, -1, 0.3], 1.2)[None]
    assert np.all(windowed.distance_m(other) >= SilhouetteDistance(cams, masks).distance_m(other) - 1e-12)


def test_absent_joints_are_not_inside_and_have_no_distance(studio):
    cams, masks = studio
    joints = np.array([[SPHERE_CENTRE, [np.nan] * 3]])
    assert silhouette_inside(joints, cams, [masks]).tolist() == [[True, False]]
    assert np.isnan(silhouette_distance(joints, cams, [masks])[0, 1])


@pytest.mark.parametrize("n_frames", [0, 1, 3])
def test_silhouette_inside_shapes_and_lazy_masks(studio, n_frames):
    cams, masks = studio
    joints = np.repeat(SPHERE_CENTRE[None, None], n_frames, axis=0).repeat(2, axis=1)
    got = silhouette_inside(joints, cams, (masks for _ in range(n_frames)))
    assert got.shape == (n_frames, 2) and got.dtype == bool and got.all()


def test_silhouette_inside_rejects_bad_input(studio):
    cams, masks = studio
    with pytest.raises(ValueError, match="shape"):
        silhouette_inside(np.zeros((2, 3)), cams, [masks])
    with pytest.raises(ValueError, match="frames"):
        silhouette_inside(np.zeros((2, 1, 3)), cams, [masks])
    with pytest.raises(ValueError, match="masks"):
        SilhouetteDistance(cams, masks[:3])
    with pytest.raises(ValueError, match="height, width"):
        SilhouetteDistance(cams[:1], [np.zeros((3, 3), np.uint8)])


def test_masks_are_not_modified(studio):
    cams, masks = studio
    before = [m.copy() for m in masks]
    SilhouetteDistance(cams, masks).distance_m(SPHERE_CENTRE[None])
    for a, b in zip(before, masks):
        np.testing.assert_array_equal(a, b)


def _rod(n=10, voxel=0.1):
    """A row of n occupied voxels along x at y = z = 0."""
    occ = np.zeros((n + 4, 3, 3), bool)
    occ[2:2 + n, 1, 1] = True
    return occ, np.array([-2 * voxel, -voxel, -voxel]), voxel


def test_hull_distance_to_the_nearest_voxel_centre():
    hull = HullDistance(*_rod())
    d = hull.distance_m(np.array([[0.0, 0, 0], [0.45, 0, 0], [0.3, 0.04, 0], [1.2, 0, 0], [np.nan, 0, 0]]))
    np.testing.assert_allclose(d[:4], [0.0, 0.05, 0.04, 0.3], atol=1e-12)
    assert np.isnan(d[4])


@pytest.mark.parametrize("offset, expected", [(0.0, 1.0), (0.015, 1.0), (0.05, 0.0)])
def test_a_bone_along_a_rod_of_voxels(offset, expected):
    # The rod's voxel centres run from x=0 to 0.9; a bone on it (or within the tolerance) is inside.
    hull = HullDistance(*_rod())
    positions = np.array([[0.0, offset, 0], [0.9, offset, 0]])
    np.testing.assert_allclose(bone_inside_hull(positions, np.array([-1, 0]), hull, samples=10), [expected])


def test_a_bone_half_out_of_the_hull():
    # Samples at x = 0, 0.2, ..., 2.0: those up to 0.8 lie on voxel centres, the rest >= 0.1 away.
    hull = HullDistance(*_rod())
    positions = np.array([[0.0, 0, 0], [2.0, 0, 0]])
    np.testing.assert_allclose(bone_inside_hull(positions, np.array([-1, 0]), hull, samples=11), [5 / 11])


def test_bones_with_an_absent_end_and_a_lone_joint():
    hull = HullDistance(*_rod())
    got = bone_inside_hull(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), np.array([-1, 0]), hull)
    assert np.isnan(got).tolist() == [True]
    assert bone_inside_hull(np.zeros((1, 3)), np.array([-1]), hull).shape == (0,)


def test_an_empty_hull_holds_nothing():
    hull = HullDistance(np.zeros((3, 3, 3), bool), np.zeros(3), 0.1)
    assert hull.distance_m(np.zeros((1, 3)))[0] == np.inf
    assert bone_inside_hull(np.array([[0.0, 0, 0], [0.1, 0, 0]]), np.array([-1, 0]), hull).tolist() == [0.0]


def test_bone_samples_shape_and_ends():
    pos = np.array([[0.0, 0, 0], [1, 0, 0], [1, 2, 0]])
    s = bone_samples(pos, np.array([-1, 0, 1]))
    assert s.shape == (2, BONE_SAMPLES, 3)
    np.testing.assert_allclose(s[:, 0], pos[:2])
    np.testing.assert_allclose(s[:, -1], pos[1:])
    with pytest.raises(ValueError, match="samples"):
        bone_samples(pos, np.array([-1, 0, 1]), samples=1)
    with pytest.raises(ValueError, match="parents"):
        bone_samples(pos, np.array([-1, 0]))


def test_the_tolerances_are_about_one_hull_voxel():
    assert SILHOUETTE_TOLERANCE_M == HULL_TOLERANCE_M == 0.02


def test_constant_velocity_has_no_jitter():
    t = np.arange(12)
    p = np.zeros((12, 3, 3))
    p[:, :, 0] = 0.4 * t[:, None] + np.arange(3)
    p[:, :, 2] = -0.1 * t[:, None]
    a = acceleration_magnitude(p, t + 100, fps=25.0)
    assert np.isnan(a[[0, -1]]).all()
    np.testing.assert_allclose(a[1:-1], 0.0, atol=1e-9)
    assert jitter_rms_acceleration(p, t, fps=25.0) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("frames", [np.arange(6), np.array([0, 1, 3, 4, 7, 8])])
def test_a_parabola_has_its_acceleration(frames):
    # y = 0.5 g t^2 with g = 9810 mm/s^2, sampled at 30 fps (with gaps: exact on a parabola too).
    t = frames / 30.0
    p = np.zeros((len(frames), 2, 3))
    p[:, 0, 1] = 0.5 * 9810.0 * t ** 2
    p[:, 1, 1] = 5.0
    a = acceleration_magnitude(p, frames, fps=30.0)
    np.testing.assert_allclose(a[1:-1, 0], 9810.0, rtol=1e-9)
    np.testing.assert_allclose(a[1:-1, 1], 0.0, atol=1e-9)
    assert jitter_rms_acceleration(p, frames, fps=30.0) == pytest.approx(9810.0 / np.sqrt(2), rel=1e-9)


@pytest.mark.parametrize("n", [0, 1, 2])
def test_jitter_needs_three_frames(n):
    p = np.zeros((n, 2, 3))
    assert acceleration_magnitude(p, np.arange(n), fps=10.0).shape == (n, 2)
    assert np.isnan(acceleration_magnitude(p, np.arange(n), fps=10.0)).all()
    assert np.isnan(jitter_rms_acceleration(p, np.arange(n), fps=10.0))


def test_an_absent_joint_leaves_its_neighbours_without_acceleration():
    p = np.zeros((5, 1, 3))
    p[2, 0] = np.nan
    a = acceleration_magnitude(p, np.arange(5), fps=10.0)[:, 0]
    assert np.isnan(a).tolist() == [True, True, True, True, True]
    p = np.zeros((6, 1, 3))
    p[0, 0] = np.nan
    a = acceleration_magnitude(p, np.arange(6), fps=10.0)[:, 0]
    assert np.isnan(a).tolist() == [True, True, False, False, False, True]


def test_jitter_rejects_bad_frames():
    p = np.zeros((3, 1, 3))
    with pytest.raises(ValueError, match="increase"):
        acceleration_magnitude(p, np.array([0, 2, 1]), fps=10.0)
    with pytest.raises(ValueError, match="shape"):
        acceleration_magnitude(p, np.arange(4), fps=10.0)
    with pytest.raises(ValueError, match="fps"):
        acceleration_magnitude(p, np.arange(3), fps=0.0)


BRANCHES = ["trunk", "left_arm", "left_arm", "right_arm", "right_arm", "left_leg", "right_leg", "head"]


def test_left_right_pairs_follow_the_branch_ranks():
    pairs, limbs = left_right_pairs(BRANCHES)
    assert pairs.tolist() == [[1, 3], [2, 4], [5, 6]]
    assert limbs == ("arm", "arm", "leg")
    pairs, limbs = left_right_pairs(["trunk", None, "head"])
    assert pairs.shape == (0, 2) and pairs.dtype == np.int64 and limbs == ()


def _walking_limbs(n_frames):
    """Joints of BRANCHES walking along +z: left at x = +0.15, right at x = -0.15, legs swinging."""
    p = np.zeros((n_frames, len(BRANCHES), 3))
    side = np.array([0, 1, 1, -1, -1, 1, -1, 0]) * 0.15
    height = np.array([1.0, 1.4, 1.2, 1.4, 1.2, 0.1, 0.1, 1.7])
    for k in range(n_frames):
        swing = 0.3 * np.sin(2 * np.pi * k / 10) * np.array([0, -1, -1, 1, 1, 1, -1, 0])
        p[k] = np.stack([side, height, 0.04 * k + swing], axis=1)
    return p


def test_a_clean_walk_has_no_swaps():
    p = _walking_limbs(30)
    pairs, limbs = left_right_pairs(BRANCHES)
    assert left_right_swaps(p, pairs, limbs).tolist() == [0] * 30


def test_a_limb_swapped_in_one_frame_counts_twice():
    p = _walking_limbs(10)
    p[4, [5, 6]] = p[4, [6, 5]]
    pairs, limbs = left_right_pairs(BRANCHES)
    got = left_right_swaps(p, pairs, limbs)
    assert got.tolist() == [0, 0, 0, 0, 1, 1, 0, 0, 0, 0]
    assert got.sum() == 2


def test_a_limb_relabelled_for_good_counts_once_and_both_limbs_count_apart():
    p = _walking_limbs(10)
    p[6:, [1, 2, 3, 4]] = p[6:, [3, 4, 1, 2]]
    p[6:, [5, 6]] = p[6:, [6, 5]]
    pairs, limbs = left_right_pairs(BRANCHES)
    assert left_right_swaps(p, pairs, limbs).tolist() == [0, 0, 0, 0, 0, 0, 2, 0, 0, 0]


def test_swaps_of_edge_cases():
    pairs, limbs = left_right_pairs(BRANCHES)
    assert left_right_swaps(np.zeros((0, 8, 3)), pairs, limbs).tolist() == []
    assert left_right_swaps(_walking_limbs(1), pairs, limbs).tolist() == [0]
    assert left_right_swaps(_walking_limbs(4), np.zeros((0, 2)), []).tolist() == [0, 0, 0, 0]
    p = _walking_limbs(3)
    p[1, 5] = np.nan
    p[1, 6] = p[0, 5]
    assert left_right_swaps(p, pairs, limbs).tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match="limbs"):
        left_right_swaps(p, pairs, limbs[:1])
