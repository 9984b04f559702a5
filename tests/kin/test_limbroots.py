"""Tests of reebkin.kin.limbroots: hips and shoulders fixed in the trunk frame."""

import numpy as np
import pytest

from reebkin.kin.limbroots import (LINE_COHERENCE, mirror_roots, nearest_point_to_lines,
                                   pairs_shown, proximal_lines, root_frames, root_prior)


def test_nearest_point_to_lines_recovers_hip():
    hip = np.array([0.1, 0.9, 0.02])
    angles = np.linspace(-0.5, 0.5, 7)
    dirs = np.stack([np.zeros(7), -np.cos(angles), np.sin(angles)], axis=1)
    # Points slid along each line by different amounts: the crossing does not care.
    pts = hip + dirs * np.linspace(0.1, 0.3, 7)[:, None]
    np.testing.assert_allclose(nearest_point_to_lines(pts, dirs), hip, atol=1e-9)
    np.testing.assert_allclose(nearest_point_to_lines(pts, dirs, prior=hip + 0.05, weight=1e-6),
                               hip, atol=1e-5)


def test_nearest_point_to_parallel_lines_takes_prior_along_them():
    pts = np.array([[0.0, 0, 0], [0.0, 1, 0]])
    dirs = np.array([[0.0, 1, 0], [0.0, 1, 0]])
    got = nearest_point_to_lines(pts, dirs, prior=np.array([0.3, 0.5, 0.0]), weight=1e-3)
    assert got[1] == pytest.approx(0.5, abs=1e-6)
    assert abs(got[0]) < 0.01


def test_proximal_lines_of_an_l_shaped_arm_in_a_turned_frame():
    """An arm straight down 0.4 m, then across: its first piece's line runs down; the frame
    (turned a quarter about y, shifted) is undone."""
    poly = np.array([[0.0, 0, 0], [0, -0.2, 0], [0, -0.4, 0], [0.2, -0.4, 0], [0.3, -0.4, 0]])
    rot = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])
    origin = np.array([1.0, 2.0, 3.0])
    world = poly @ rot.T + origin
    pts, dirs, firsts = proximal_lines([world, world[:1]], np.stack([rot, rot]),
                                       np.stack([origin, origin]), 2)
    assert pts.shape == dirs.shape == firsts.shape == (1, 3)      # one-point polyline left out
    np.testing.assert_allclose(dirs[0], [0, -1, 0], atol=1e-9)
    np.testing.assert_allclose(pts[0, [0, 2]], [0, 0], atol=1e-9)
    np.testing.assert_allclose(firsts[0], [0, 0, 0], atol=1e-12)


def test_root_prior_crosses_the_anchor_level_of_coherent_lines():
    pts = np.array([[0.2, -0.3, 0.0], [0.2, -0.5, 0.1]])
    dirs = np.array([[0.0, -1.0, 0.0], [0.0, -0.8, 0.6]])
    got = root_prior(pts, dirs, np.zeros((2, 3)), 0.1)
    mean_d = dirs.mean(axis=0)
    assert got[1] == pytest.approx(0.1)
    np.testing.assert_allclose(np.cross(got - pts.mean(axis=0), mean_d), 0.0, atol=1e-12)


@pytest.mark.parametrize("dirs", [np.array([[1.0, 0.1, 0.0], [1.0, -0.1, 0.0]]),     # held out
                                  np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])])    # disagree
def test_root_prior_takes_the_first_node_when_the_lines_do_not_tell(dirs):
    assert np.linalg.norm(dirs.mean(axis=0)) < LINE_COHERENCE or \
        abs(dirs.mean(axis=0)[1]) < np.hypot(*dirs.mean(axis=0)[[0, 2]])
    firsts = np.array([[0.1, 0.0, 0.05], [0.3, 0.2, 0.15]])
    got = root_prior(np.zeros((2, 3)), dirs, firsts, 0.4)
    np.testing.assert_allclose(got, [0.2, 0.4, 0.1])


def test_mirror_roots_averages_each_pair_across_the_sagittal_plane():
    roots = {"left_arm": np.array([0.2, 1.0, 0.0]), "right_arm": np.array([-0.1, 1.2, 0.2]),
             "left_leg": np.array([0.1, 0.0, 0.0]), "right_leg": np.array([-0.1, 0.0, 0.0])}
    mirror_roots(roots)
    np.testing.assert_allclose(roots["left_arm"], [0.15, 1.1, 0.1])
    np.testing.assert_allclose(roots["right_arm"], [-0.15, 1.1, 0.1])
    np.testing.assert_allclose(roots["right_leg"], [-0.1, 0.0, 0.0])


@pytest.mark.parametrize("both, expected", [
    ([1, 0, 1, 0, 1, 1], [0, 2, 4]),          # three frames show both legs: those only
    ([1, 0, 0, 0, 1, 1], [0, 1, 2, 3, 4]),    # two: too few, every frame with the limb
    ([0, 0, 0, 0, 0, 0], [0, 1, 2, 3, 4]),
])
def test_roots_placed_from_frames_that_show_both_limbs(both, expected):
    # Frame 5 is not fitted (trunk unknown) and never counts.
    have, fit = np.ones(6, bool), np.array([1, 1, 1, 1, 1, 0], bool)
    assert root_frames(have, fit, np.array(both, bool)).tolist() == expected


def test_pairs_shown_needs_both_limbs_of_the_pair():
    ends = np.zeros((3, 5, 3))
    ends[1, 4] = np.nan        # frame 1: the right leg not shown
    ends[2, 1] = np.nan        # frame 2: the left arm not shown
    before = ends.copy()
    shown = pairs_shown(ends)
    assert sorted(shown) == ["left_arm", "left_leg", "right_arm", "right_leg"]
    assert shown["left_leg"].tolist() == shown["right_leg"].tolist() == [True, False, True]
    assert shown["left_arm"].tolist() == shown["right_arm"].tolist() == [True, True, False]
    np.testing.assert_array_equal(ends, before, strict=True)
