"""Tests of the quality and overlay stages on a sphere studio with a known structure in it."""

import json
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from reebkin.atomic import save_npz
from reebkin.camera import save_calibration
from reebkin.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "hull"))
from _sphere_studio import SPHERE_CENTRE, SPHERE_RADIUS, look_at, sphere_mask  # noqa: E402

N_FRAMES, FPS, STEP_RAD, ARM_M, OUT_M, VOXEL = 6, 10.0, 0.3, 0.2, 0.44, 0.02
NAMES = ["root", "l", "r", "out"]
PARENTS = [None, "root", "root", "root"]
BRANCHES = ["trunk", "left_arm", "right_arm", "head"]


def _positions(k):
    """Root at the sphere's centre, two arms turning about Y, a head 0.14 m out of the sphere."""
    a = STEP_RAD * k
    arm = ARM_M * np.array([np.cos(a), 0.0, np.sin(a)])
    return np.stack([SPHERE_CENTRE, SPHERE_CENTRE + arm, SPHERE_CENTRE - arm,
                     SPHERE_CENTRE + [0.0, OUT_M, 0.0]])


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    root = tmp_path_factory.mktemp("studio")
    cams = []
    for i in range(6):
        elevation, azimuth = np.radians(25 if i % 2 == 0 else -25), np.radians(60 * i)
        direction = np.array([np.cos(elevation) * np.cos(azimuth), np.sin(elevation),
                              np.cos(elevation) * np.sin(azimuth)])
        cams.append(look_at(f"c{i:02d}", SPHERE_CENTRE + 2.5 * direction, SPHERE_CENTRE, width=480, height=360,
                            focal=600.0))
    data = root / "dataset"
    data.mkdir()
    save_calibration(data / "calibration.json", cams)
    (data / "dataset.json").write_text(json.dumps({"name": "s", "fps": FPS, "frames": list(range(N_FRAMES)),
                                                   "cameras": [c.id for c in cams]}))
    for cam in cams:
        (root / "sil" / cam.id).mkdir(parents=True)
        mask = sphere_mask(cam)
        for f in range(N_FRAMES):
            cv2.imwrite(str(root / "sil" / cam.id / f"{f:06d}.png"), mask)
    # Voxel centres on a grid through the sphere's centre, kept within the radius (+1 mm: the
    # centre 0.30 m up the axis is in).
    n = int(np.ceil(SPHERE_RADIUS / VOXEL)) + 2
    idx = np.stack(np.meshgrid(*[np.arange(2 * n + 1)] * 3, indexing="ij"), axis=-1)
    origin = SPHERE_CENTRE - n * VOXEL
    occupancy = np.linalg.norm(origin + idx * VOXEL - SPHERE_CENTRE, axis=-1) <= SPHERE_RADIUS + 0.001
    (root / "hull").mkdir()
    for f in range(N_FRAMES):
        save_npz(root / "hull" / f"{f:06d}.hull.npz", occupancy=occupancy, origin=origin, voxel_size=np.float64(VOXEL))
    xyz = np.concatenate([_positions(k) for k in range(N_FRAMES)]) * 1000.0
    pd.DataFrame({"frame": np.repeat(np.arange(N_FRAMES), 4), "joint": NAMES * N_FRAMES,
                  "x_mm": xyz[:, 0], "y_mm": xyz[:, 1], "z_mm": xyz[:, 2]}).to_parquet(root / "joints.parquet")
    (root / "structure.json").write_text(json.dumps({"joints": [
        {"name": n, "parent": p, "branch": b} for n, p, b in zip(NAMES, PARENTS, BRANCHES)]}))
    return root


def _quality(root, out, *extra, hulls="hull/{frame}.hull.npz"):
    return main(["quality", "--dataset", str(root / "dataset"), "--silhouettes", str(root / "sil/{camera}/{frame}.png"),
                 "--hulls", str(root / hulls), "--methods", "reebkin", "--joints", str(root / "joints.parquet"),
                 "--structures", str(root / "structure.json"),
                 "--frames-tables", str(out / "q.tsv"), "--summaries", str(out / "s.tsv"),
                 "--joints-tables", str(out / "j.tsv"), *extra])


def test_quality_tables_have_the_known_answers(studio, tmp_path):
    assert _quality(studio, tmp_path) == 0
    s = pd.read_csv(tmp_path / "s.tsv", sep="\t").iloc[0]
    # Three joints in the sphere, the head 0.14 m out of it.
    assert s["inside_silhouettes_pct"] == pytest.approx(75.0)
    assert s["frames_all_inside_pct"] == 0.0
    # Two bones inside; the head's samples at 0.044 m steps are within 20 mm of a voxel up to 0.308 m.
    assert s["bone_inside_hull_pct"] == pytest.approx(100.0 * (2 + 8 / 11) / 3)
    assert s["bone_length_cv_pct"] == pytest.approx(0.0, abs=1e-9)
    # The arms turn 0.3 rad a frame on a 200 mm circle: 2 (1 - cos 0.3) r fps^2; the others keep still.
    arm = 2 * (1 - np.cos(STEP_RAD)) * 1000.0 * ARM_M * FPS ** 2
    assert s["jitter_rms_mm_s2"] == pytest.approx(arm * np.sqrt(2 / 4), rel=1e-5)  # tables keep 6 digits
    assert s["lr_swaps"] == 0
    assert s["n_frames"] == N_FRAMES and s["n_joints"] == 4 and s["absent_joints_pct"] == 0.0
    frames = pd.read_csv(tmp_path / "q.tsv", sep="\t")
    assert frames["frame"].tolist() == list(range(N_FRAMES))
    assert frames["inside_silhouettes_pct"].tolist() == [75.0] * N_FRAMES
    assert np.isnan(frames["jitter_rms_mm_s2"].iloc[[0, -1]]).all()
    # The head is ~0.14 m beyond the outline in the cameras that see it side on.
    assert frames["silhouette_distance_max_mm"].between(80, 160).all()
    joints = pd.read_csv(tmp_path / "j.tsv", sep="\t").set_index("joint")
    assert joints["inside_silhouettes_pct"].to_dict() == {"root": 100.0, "l": 100.0, "r": 100.0, "out": 0.0}
    assert joints.loc["l", "branch"] == "left_arm"


def test_a_camera_the_hull_dropped_does_not_judge_its_frame(studio, tmp_path):
    # Frame 2 of camera c00 shows a blob in a corner, not the sphere; the hull stage dropped it.
    import shutil

    root = tmp_path / "studio"
    shutil.copytree(studio, root)
    wrong = np.zeros((360, 480), np.uint8)
    wrong[:20, :20] = 255
    cv2.imwrite(str(root / "sil" / "c00" / "000002.png"), wrong)
    with np.load(root / "hull" / "000002.hull.npz") as h:
        hull = dict(h)
    out = tmp_path / "out"
    out.mkdir()
    assert _quality(root, out) == 0
    counted = pd.read_csv(out / "q.tsv", sep="\t")["inside_silhouettes_pct"].tolist()
    assert counted[2] == 0.0 and counted[:2] == [75.0, 75.0]
    save_npz(root / "hull" / "000002.hull.npz", **hull, dropped=np.array(["c00"]),
             dropped_share=np.array([1.0]))
    assert _quality(root, out) == 0
    assert pd.read_csv(out / "q.tsv", sep="\t")["inside_silhouettes_pct"].tolist() == [75.0] * N_FRAMES


def test_swapped_arms_in_one_frame_count_two_swaps(studio, tmp_path):
    table = pd.read_parquet(studio / "joints.parquet")
    l, r = (table["frame"] == 3) & (table["joint"] == "l"), (table["frame"] == 3) & (table["joint"] == "r")
    table.loc[l, "joint"], table.loc[r, "joint"] = "r", "l"
    table.to_parquet(tmp_path / "joints.parquet")
    root = tmp_path / "swapped"
    root.mkdir()
    for name in ("dataset", "sil", "hull", "structure.json"):
        (root / name).symlink_to(studio / name)
    (root / "joints.parquet").symlink_to(tmp_path / "joints.parquet")
    assert _quality(root, tmp_path) == 0
    assert pd.read_csv(tmp_path / "s.tsv", sep="\t")["lr_swaps"].iloc[0] == 2
    assert pd.read_csv(tmp_path / "q.tsv", sep="\t")["lr_swaps"].tolist() == [0, 0, 0, 1, 1, 0]


def test_quality_on_chosen_frames_and_one_line_errors(studio, tmp_path, capsys):
    assert _quality(studio, tmp_path, "--frames", "2-3") == 0
    s = pd.read_csv(tmp_path / "s.tsv", sep="\t").iloc[0]
    assert s["n_frames"] == 2 and np.isnan(s["jitter_rms_mm_s2"])
    assert _quality(studio, tmp_path, "--frames", "7") == 2
    err = capsys.readouterr().err
    assert "lacks frame(s) [7]" in err and err.count("\n") == 1
    assert _quality(studio, tmp_path, hulls="nohull/{frame}.hull.npz") == 2
    assert "000000.hull.npz" in capsys.readouterr().err


def test_methods_judged_together_match_each_judged_alone(studio, tmp_path):
    files = []
    for m in ("a", "b"):
        files += [str(tmp_path / f"{m}.{kind}.tsv") for kind in ("q", "s", "j")]
    assert main(["quality", "--dataset", str(studio / "dataset"), "--silhouettes", str(studio / "sil/{camera}/{frame}.png"),
                 "--hulls", str(studio / "hull/{frame}.hull.npz"), "--methods", "a", "b",
                 "--joints", *[str(studio / "joints.parquet")] * 2, "--structures", *[str(studio / "structure.json")] * 2,
                 "--frames-tables", files[0], files[3], "--summaries", files[1], files[4],
                 "--joints-tables", files[2], files[5]]) == 0
    assert _quality(studio, tmp_path) == 0
    for kind in ("q", "s", "j"):
        alone = pd.read_csv(tmp_path / f"{kind}.tsv", sep="\t").drop(columns="method")
        for m in ("a", "b"):
            together = pd.read_csv(tmp_path / f"{m}.{kind}.tsv", sep="\t")
            assert set(together["method"]) == {m}
            pd.testing.assert_frame_equal(together.drop(columns="method"), alone)


def test_one_file_per_method_or_a_one_line_error(studio, tmp_path, capsys):
    assert _quality(studio, tmp_path, "--methods", "a", "b") == 2
    err = capsys.readouterr().err
    assert "--joints lists 1 files for 2 --methods" in err and err.count("\n") == 1


def test_overlay_writes_the_figure_and_the_animation(studio, tmp_path):
    png, gif = tmp_path / "overlay.png", tmp_path / "overlay.gif"
    assert main(["overlay", "--dataset", str(studio / "dataset"), "--silhouettes", str(studio / "sil/{camera}/{frame}.png"),
                 "--hulls", str(studio / "hull/{frame}.hull.npz"), "--joints", str(studio / "joints.parquet"),
                 "--structure", str(studio / "structure.json"), "--params", json.dumps({"animation_stride": 2}),
                 "--png", str(png), "--gif", str(gif)]) == 0
    image = Image.open(png)
    # Three shown frames (first, middle, last): three rows of two hull views and three cameras.
    assert image.width > image.height > 0
    with Image.open(gif) as anim:
        assert anim.n_frames == 3
        frame = np.asarray(anim.convert("RGB"))
    # The left arm is drawn red and the right arm blue on the silhouettes.
    red = (frame[..., 0] > 180) & (frame[..., 1] < 90) & (frame[..., 2] < 90)
    blue = (frame[..., 2] > 180) & (frame[..., 0] < 90)
    assert red.sum() > 20 and blue.sum() > 20
