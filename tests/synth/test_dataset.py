import json

import cv2
import numpy as np
import pandas as pd
import pytest

from reebkin.camera import load_calibration
from reebkin.errors import ReebkinError
from reebkin.params import from_mapping
from reebkin.synth import render as render_module
from reebkin.synth.dataset import VIDEO_EXTENSIONS, SynthParams, load_source_motion, synthesise_dataset

SOURCE = {"kind": "deepmimic", "clip": "walk", "max_frames": 3}
TINY = {"n_cameras": 2, "width": 160, "height": 120, "ring_heights": [1.5], "body_voxel_size": 0.02}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "tiny"
    synthesise_dataset(out, name="tiny", source=SOURCE, params=from_mapping(SynthParams, TINY, where="t"), seed=1)
    return out


def test_layout(tiny):
    for rel in ("dataset.json", "calibration.json", "videos/c00.avi", "videos/c01.avi", "backgrounds/c00.png",
                "backgrounds/c01.png", "groundtruth/joints.parquet", "groundtruth/skeleton.json",
                "groundtruth/subject.json", "groundtruth/masks/c01/000002.png"):
        assert (tiny / rel).is_file(), rel
    meta = json.loads((tiny / "dataset.json").read_text())
    assert meta["name"] == "tiny" and meta["fps"] == 30.0
    assert meta["frames"] == [0, 1, 2] and meta["cameras"] == ["c00", "c01"]
    assert meta["source"]["kind"] == "deepmimic" and meta["source"]["clip"] == "walk"
    assert [c.id for c in load_calibration(tiny / "calibration.json")] == ["c00", "c01"]
    assert not list(tiny.parent.glob(".tiny.*"))


def test_videos_masks_and_plates(tiny):
    for cid in ("c00", "c01"):
        cap = cv2.VideoCapture(str(tiny / "videos" / f"{cid}.avi"))
        frames = []
        while True:
            ok, image = cap.read()
            if not ok:
                break
            frames.append(image)
        assert len(frames) == 3 and frames[0].shape == (120, 160, 3)
        plate = cv2.imread(str(tiny / "backgrounds" / f"{cid}.png"))
        assert plate.shape == (120, 160, 3)
        for f, image in enumerate(frames):
            mask = cv2.imread(str(tiny / "groundtruth" / "masks" / cid / f"{f:06d}.png"), cv2.IMREAD_UNCHANGED)
            assert mask.dtype == np.uint8 and set(np.unique(mask)) == {0, 255}
            diff = np.abs(image.astype(int) - plate).max(axis=2)
            assert diff[mask > 0].mean() > 3 * diff[mask == 0].mean()   # the subject is where the mask says


@pytest.mark.parametrize("codec", ["mp4v", "ffv1"])
def test_other_codecs(tmp_path, codec):
    out = tmp_path / codec
    synthesise_dataset(out, name="c", source={**SOURCE, "max_frames": 1},
                       params={**TINY, "n_cameras": 1, "video_codec": codec}, seed=1)
    video = out / "videos" / f"c00{VIDEO_EXTENSIONS[codec]}"
    assert json.loads((out / "dataset.json").read_text())["videos"] == {"c00": f"videos/{video.name}"}
    ok, image = cv2.VideoCapture(str(video)).read()
    plate = cv2.imread(str(out / "backgrounds" / "c00.png"))
    assert ok and image.shape == plate.shape
    if codec == "ffv1":     # lossless: the background of the take is the plate, bit for bit
        mask = cv2.imread(str(out / "groundtruth" / "masks" / "c00" / "000000.png"), cv2.IMREAD_GRAYSCALE)
        far = cv2.dilate(mask, np.ones((5, 5), np.uint8)) == 0
        same = np.abs(image.astype(int) - plate).max(axis=2) == 0
        assert same[far].mean() > 0.5


def test_video_quality_trades_size(tmp_path):
    sizes = []
    for q in (30, 95):
        out = tmp_path / f"q{q}"
        synthesise_dataset(out, name="q", source={**SOURCE, "max_frames": 1},
                           params={**TINY, "n_cameras": 1, "video_quality": q}, seed=1)
        sizes.append((out / "videos" / "c00.avi").stat().st_size)
    assert sizes[0] < 0.8 * sizes[1]


def test_groundtruth(tiny):
    skeleton = json.loads((tiny / "groundtruth" / "skeleton.json").read_text())
    names = skeleton["names"]
    assert len(skeleton["parents"]) == len(names) == len(skeleton["offsets_m"])
    table = pd.read_parquet(tiny / "groundtruth" / "joints.parquet")
    assert list(table.columns) == ["frame", "joint", "parent", "x_mm", "y_mm", "z_mm"]
    assert len(table) == 3 * len(names) and sorted(table.frame.unique()) == [0, 1, 2]
    subject = json.loads((tiny / "groundtruth" / "subject.json").read_text())
    assert 1500 < subject["height_mm"] < 1800
    assert subject["height_mm"] == pytest.approx(subject["skeleton_height_mm"], rel=0.03)
    # Placement: floor at y = 0 under the feet, root travel centred on the origin.
    root = table[table.joint == names[0]]
    assert abs(root.x_mm.min() + root.x_mm.max()) < 1e-6 and abs(root.z_mm.min() + root.z_mm.max()) < 1e-6
    assert 0 <= table.y_mm.min() < 120


def test_failure_midway_leaves_nothing(tmp_path, monkeypatch):
    calls = {"n": 0}
    real = render_module.Renderer.render

    def flaky(self, surface, *, frame=0):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("killed")
        return real(self, surface, frame=frame)

    monkeypatch.setattr(render_module.Renderer, "render", flaky)
    out = tmp_path / "broken"
    with pytest.raises(RuntimeError, match="killed"):
        synthesise_dataset(out, name="broken", source=SOURCE, params=TINY, seed=0)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("source, match", [
    ({"kind": "nope"}, "kind"),
    ({"kind": "studio", "path": "x"}, "cannot be synthesised"),
    ({"kind": "deepmimic", "clip": ""}, "clip"),
    ({"kind": "bvh"}, "path"),
    ({"kind": "bvh", "path": "/no/such/file.bvh"}, "not found"),
    ({"kind": "deepmimic", "clip": "walk", "colour": 3}, "unknown key"),
    ({"kind": "deepmimic", "clip": "walk", "start": 500}, "start"),
    ("walk", "JSON object"),
])
def test_bad_sources(source, match):
    with pytest.raises(ReebkinError, match=match) as err:
        load_source_motion(source)
    assert "\n" not in str(err.value)


def test_loops_and_resampling():
    one, _ = load_source_motion({"kind": "deepmimic", "clip": "walk"})
    two, resolved = load_source_motion({"kind": "deepmimic", "clip": "walk", "loops": 2, "fps": 15})
    assert resolved["loops"] == 2 and two.fps == 15
    travel = lambda m: np.ptp(m.positions[:, 0, [0, 2]], axis=0).max()  # noqa: E731
    assert travel(two) == pytest.approx(2 * travel(one), rel=0.1)
    assert two.n_frames == pytest.approx(one.n_frames, abs=2)         # twice as long, half the rate


def test_cli_round_trip(tmp_path):
    from reebkin.cli import main

    out = tmp_path / "cli"
    rc = main(["synth", "--name", "cli", "--source", json.dumps({**SOURCE, "max_frames": 1}),
               "--params", json.dumps({**TINY, "n_cameras": 1}), "--seed", "0", "--out", str(out)])
    assert rc == 0 and json.loads((out / "dataset.json").read_text())["cameras"] == ["c00"]
    assert main(["synth", "--name", "x", "--source", '{"kind": "bvh"}', "--out", str(tmp_path / "x")]) == 2
    assert main(["synth", "--name", "x", "--source", "{}", "--params", '{"bad": 1}',
                 "--out", str(tmp_path / "x")]) == 2


def test_same_inputs_give_identical_files(tiny, tmp_path):
    again = tmp_path / "tiny"
    synthesise_dataset(again, name="tiny", source=SOURCE, params=TINY, seed=1)
    files = sorted(p.relative_to(tiny) for p in tiny.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for rel in files:
        assert (tiny / rel).read_bytes() == (again / rel).read_bytes(), rel


def test_child_body_dataset_has_its_own_skeleton(tmp_path):
    from reebkin.mocap import Skeleton, forward_kinematics, load_deepmimic, local_rotations

    out = tmp_path / "child"
    synthesise_dataset(out, name="child", source={**SOURCE, "body": "child"},
                       params=from_mapping(SynthParams, TINY, where="t"), seed=0)
    subject = json.loads((out / "groundtruth" / "subject.json").read_text())
    assert subject["source"]["body"] == "child" and subject["body"]["build"] == "child"
    assert 1100 <= subject["height_mm"] <= 1300
    # The ground truth joints are the forward kinematics of the skeleton written beside them.
    sk = json.loads((out / "groundtruth" / "skeleton.json").read_text())
    skeleton = Skeleton(sk["names"], sk["parents"], sk["offsets_m"])
    joints = pd.read_parquet(out / "groundtruth" / "joints.parquet")
    xyz = joints[["x_mm", "y_mm", "z_mm"]].to_numpy().reshape(3, skeleton.n_joints, 3) / 1000.0
    walk = load_deepmimic("walk")
    local = local_rotations(walk.skeleton, walk.rotations[:3])
    positions, _ = forward_kinematics(skeleton, xyz[:, 0], local)
    np.testing.assert_allclose(positions, xyz, atol=1e-9)


def test_unknown_body_is_a_one_line_error():
    with pytest.raises(ReebkinError, match="body"):
        load_source_motion({**SOURCE, "body": "giant"})
