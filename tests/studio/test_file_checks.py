"""reebkin.studio.file_checks: masks, videos, volumes and meshes, each broken one way."""

import numpy as np
import pytest

from _tiny_studio import cameras, write_video
from reebkin.studio.file_checks import (ALL_WHITE_SHARE, AREA_MIN_CAMERAS, check_mask, check_mask_areas, check_mesh,
                                       check_video, check_volume)


@pytest.mark.parametrize("mask, messages", [
    (None, ["cannot be read as an image"]),
    (np.zeros((120, 160, 3), np.uint8), ["the mask is empty"]),
    (np.dstack([np.zeros((120, 160), np.uint8)] * 2 + [np.full((120, 160), 255, np.uint8)]),
     ["the mask is all white (the subject fills the view, or the mask is inverted)"]),
    (np.zeros((120,), np.uint8), ["mask has shape (120,), not an image"]),
    (np.zeros((120, 160), np.uint8), ["the mask is empty"]),
    (np.full((120, 160), 255, np.uint8), ["the mask is all white (the subject fills the view, or the mask is "
                                          "inverted)"]),
    (np.pad(np.full((10, 10), 255, np.uint8), 20), ["image is 50x50 but the calibration says 160x120"]),
])
def test_check_mask(mask, messages):
    assert [p.message for p in check_mask(mask, camera="c", frame=1, file="m.png", width=160, height=120)] == messages



def test_a_mask_just_below_all_white_is_no_problem():
    mask = np.zeros((100, 100), np.uint8)
    mask.ravel()[:int(ALL_WHITE_SHARE * mask.size) - 1] = 255
    assert check_mask(mask, camera="c", frame=0, file="m.png") == []


def test_an_empty_mask_is_an_error_only_when_the_hull_would_fail_on_it():
    empty = np.zeros((4, 4), np.uint8)
    assert [p.severity for p in check_mask(empty, camera="c", frame=0, file="m", empty_is_error=True)] == ["error"]
    assert [p.severity for p in check_mask(empty, camera="c", frame=0, file="m")] == ["warning"]


@pytest.mark.parametrize("n_written, first_frame, frames, expected", [
    (5, 0, [0, 1, 4], []),
    (5, 0, [0, 5], [(5, "video has 5 frames but the manifest needs 6")]),
    (5, 10, [12, 14], []),
    (5, 10, [12, 16], [(16, "video has 5 frames but the manifest needs 7")]),
])
def test_check_video_counts_frames_from_the_first_frame(tmp_path, n_written, first_frame, frames, expected):
    path = tmp_path / "c.avi"
    write_video(path, cameras()[0], n_written)
    problems = check_video(path, camera="c00", frames=frames, first_frame=first_frame)
    assert [(p.frame, p.message) for p in problems] == expected


def test_check_video_missing_and_wrong_size(tmp_path):
    assert check_video(tmp_path / "none.avi", camera="c", frames=[0])[0].message == "video not found"
    write_video(tmp_path / "c.avi", cameras()[0], 2)
    problems = check_video(tmp_path / "c.avi", camera="c", frames=[0, 1], width=320, height=240)
    assert [p.message for p in problems] == ["video is 160x120 but the calibration says 320x240"]


def test_check_volume_reads_mat_files_too(tmp_path):
    from scipy.io import savemat

    savemat(tmp_path / "v.mat", {"occupancy": np.ones((2, 2, 2), np.uint8), "origin": np.zeros(3),
                                 "voxel_size": 0.1})
    assert check_volume(tmp_path / "v.mat", frame=0) == []
    savemat(tmp_path / "w.mat", {"occupancy": np.ones((2, 2, 2), np.uint8), "origin": np.zeros(3)})
    assert [p.message for p in check_volume(tmp_path / "w.mat", frame=0)] == ["has no 'voxel_size' array"]


def test_check_mesh_of_an_unreadable_file(tmp_path):
    (tmp_path / "m.obj").write_text("not a mesh")
    assert [p.message.split(" (")[0] for p in check_mesh(tmp_path / "m.obj", frame=2)] == ["mesh has no triangles"]


def _areas(n_cameras=6, n_frames=5):
    # Cameras at different distances (different usual areas), a subject that grows over the frames.
    return {(f"c{c}", f): (100 + 50 * c) * (1 + 0.3 * f) for c in range(n_cameras) for f in range(n_frames)}


@pytest.mark.parametrize("factor, flagged", [(1.0, []), (0.7, []), (0.4, [("c3", 2)]), (2.5, [("c3", 2)])])
def test_check_mask_areas_flags_one_mask_that_disagrees_with_the_others(factor, flagged):
    areas = _areas()
    areas[("c3", 2)] *= factor
    problems = check_mask_areas(areas, files={("c3", 2): "c3/2.png"})
    assert [(p.camera, p.frame) for p in problems] == flagged
    assert all(p.severity == "warning" and p.file == "c3/2.png" for p in problems)


def test_check_mask_areas_needs_enough_cameras_for_a_consensus():
    areas = _areas(n_cameras=AREA_MIN_CAMERAS - 1)
    areas[("c1", 2)] *= 0.1
    assert check_mask_areas(areas) == []
    assert check_mask_areas({}) == []
