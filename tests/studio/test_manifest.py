"""The studio manifest: dataset.yaml keys, the legacy dataset.json layout, one-line errors."""

import json
from pathlib import Path

import pytest
import yaml

from reebkin.errors import ReebkinError
from reebkin.studio import Studio, load_studio

BASE = {"fps": 25, "frames": [240, 241, 243], "cameras": ["cam00", "cam01"], "up": "z", "unit": 0.01,
        "calibration": {"format": "pmatrix", "path": "{camera}/cam_par.txt"},
        "silhouettes": "{camera}/{frame}.png"}


def _write(directory, doc, name="dataset.yaml"):
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    path.write_text(yaml.safe_dump(doc) if name.endswith(".yaml") else json.dumps(doc))
    return path


def test_yaml_manifest_is_read_in_its_own_layout(tmp_path):
    _write(tmp_path, BASE)
    s = load_studio(tmp_path)
    assert isinstance(s, Studio)
    assert s.frames == (240, 241, 243) and s.cameras == ("cam00", "cam01") and s.fps == 25.0
    assert (s.axes.up, s.axes.unit) == ("z", 0.01)
    assert s.input_form == "silhouettes" and s.manifest == tmp_path / "dataset.yaml"
    assert s.input_path(camera="cam01", frame=243) == tmp_path / "cam01" / "243.png"
    assert s.calibration_files() == [tmp_path / "cam00" / "cam_par.txt", tmp_path / "cam01" / "cam_par.txt"]
    assert len(s.input_files()) == 6 and s.input_files(frames=[241], cameras=["cam00"]) == [
        tmp_path / "cam00" / "241.png"]
    assert s.groundtruth is None and s.groundtruth_files() == []


def test_format_specs_and_frame_ranges(tmp_path):
    _write(tmp_path, {**BASE, "frames": {"first": 3, "last": 9, "step": 3},
                      "silhouettes": "masks/{camera}/{frame:06d}.png"})
    s = load_studio(tmp_path)
    assert s.frames == (3, 6, 9)
    assert s.input_path(camera="cam00", frame=6).relative_to(tmp_path) == Path("masks/cam00/000006.png")


def test_yaml_wins_over_json(tmp_path):
    _write(tmp_path, BASE)
    _write(tmp_path, {"fps": 30, "frames": [0], "cameras": ["c00"]}, name="dataset.json")
    assert load_studio(tmp_path).fps == 25.0


@pytest.mark.parametrize("layout, form, pattern", [
    (None, "videos", "videos/{camera}.avi"),
    ("videos/c00.mp4", "videos", "videos/{camera}.mp4"),
    ("images/c00", "images", "images/{camera}/{frame:06d}.png"),
    ("silhouettes/c00", "silhouettes", "silhouettes/{camera}/{frame:06d}.png"),
])
def test_legacy_dataset_json_maps_to_the_same_patterns(tmp_path, layout, form, pattern):
    _write(tmp_path, {"name": "walk", "fps": 30.0, "frames": [0, 1, 2], "cameras": ["c00", "c01"],
                      "source": {"kind": "deepmimic"}, "seed": 0, "videos": {}}, name="dataset.json")
    if layout:
        target = tmp_path / layout
        if target.suffix:
            target.parent.mkdir(parents=True)
            target.write_bytes(b"")
        else:
            target.mkdir(parents=True)
    s = load_studio(tmp_path)
    assert (s.input_form, s.input_pattern) == (form, pattern)
    assert s.calibration.format == "opencv" and s.calibration_files() == [tmp_path / "calibration.json"]
    assert (s.axes.up, s.axes.unit, s.video_first_frame) == ("y", 1.0, 0)
    assert (s.backgrounds is not None) == (form in ("videos", "images"))


def test_groundtruth_directory_is_found(tmp_path):
    _write(tmp_path, BASE)
    (tmp_path / "groundtruth").mkdir()
    for name in ("joints.parquet", "skeleton.json", "subject.json"):
        (tmp_path / "groundtruth" / name).write_text("")
    assert load_studio(tmp_path).groundtruth_dir == tmp_path / "groundtruth"


def test_manifest_outside_the_data_directory(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    manifest = _write(tmp_path / "repo" / "studios", BASE, name="mine.yaml")
    s = load_studio(data, manifest=manifest)
    assert s.root == data and s.manifest == manifest
    # Without a directory: the manifest's root key, relative to the manifest.
    rooted = _write(tmp_path / "repo" / "studios", {**BASE, "root": "../../data"}, name="rooted.yaml")
    assert load_studio(manifest=rooted).input_path(camera="cam00", frame=240).resolve() == \
        (data / "cam00" / "240.png").resolve()


def test_subset_and_video_index(tmp_path):
    _write(tmp_path, {**BASE, "silhouettes": None, "videos": "v/{camera}.avi", "backgrounds": "b/{camera}.png",
                      "video_first_frame": 240})
    doc = yaml.safe_load((tmp_path / "dataset.yaml").read_text())
    doc.pop("silhouettes")
    _write(tmp_path, doc)
    s = load_studio(tmp_path)
    assert [s.video_index(f) for f in s.frames] == [0, 1, 3]
    assert s.subset(start=1).frames == (241, 243) and s.subset(max_frames=1).frames == (240,)
    with pytest.raises(ReebkinError, match="'start' 5 leaves none"):
        s.subset(start=5)
    assert s.input_files(cameras=["cam01"]) == [tmp_path / "v" / "cam01.avi", tmp_path / "b" / "cam01.png"]


@pytest.mark.parametrize("change, message", [
    ({"frames": [0, 1.5]}, r"'frames\[1\]' is 1.5 \(float\); frame numbers are integers"),
    ({"frames": [0, 2.0]}, r"'frames\[1\]' is 2.0 \(float\)"),
    ({"frames": ["0", "1"]}, r"'frames\[0\]' is '0' \(str\)"),
    ({"frames": "0-9"}, "'frames' must be a non-empty list"),
    ({"frames": []}, "'frames' must be a non-empty list"),
    ({"frames": [True]}, r"'frames\[0\]' is True"),
    ({"frames": [3, 2]}, r"'frames' must increase; 'frames\[1\]' = 2 follows 3"),
    ({"frames": [1, 1]}, "'frames' must increase"),
    ({"frames": [-1, 0]}, "frame numbers are >= 0"),
    ({"frames": {"first": 0}}, "needs 'first' and 'last'"),
    ({"frames": {"first": 0, "last": 2.5}}, "'frames.last' must be an integer"),
    ({"fps": 0}, "'fps' must be a positive number"),
    ({"fps": "25"}, "'fps' must be a positive number"),
    ({"cameras": []}, "'cameras' must be a non-empty list"),
    ({"cameras": ["a", "a"]}, "camera 'a' is listed twice"),
    ({"up": "up"}, r"'up' is 'up'; allowed: \['y', '-y', 'z', '-z', 'x', '-x'\]"),
    ({"unit": -1}, "'unit' must be a positive number"),
    ({"colour": 1}, r"unknown key\(s\) \['colour'\]"),
    ({"meshes": "m/{frame}.obj"}, "give exactly one input"),
    ({"silhouettes": None}, "give exactly one input"),
    ({"silhouettes": "{camera}/{frame:q}.png"}, "is not a format pattern"),
    ({"silhouettes": "{camera}/{take}/{frame}.png"}, r"uses \['take'\]"),
    ({"silhouettes": "{camera}/all.png"}, r"lacks \{frame\}"),
    ({"calibration": {"format": "bundler", "path": "x"}}, "'calibration.format' is 'bundler'"),
    ({"calibration": {"format": "pmatrix", "path": "all.txt"}}, r"lacks \{camera\}"),
    ({"calibration": {"format": "panoptic", "path": "{camera}.json"}}, "drop {camera}"),
    ({"calibration": None}, "no 'calibration'"),
    ({"backgrounds": "b/{camera}.png"}, "'backgrounds' is only for videos or images"),
])
def test_mistakes_are_one_line_errors_naming_file_and_key(tmp_path, change, message):
    doc = {**BASE, **change}
    doc = {k: v for k, v in doc.items() if v is not None}
    path = _write(tmp_path, doc)
    with pytest.raises(ReebkinError, match=message) as info:
        load_studio(tmp_path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path))


@pytest.mark.parametrize("form, pattern, message", [
    ("videos", "v/{camera}.avi", "needs 'backgrounds'"),
    ("videos", "v/{camera}/{frame}.png", r"must not use \{frame\}"),
    ("volumes", "vol/{camera}/{frame}.npz", r"must not use \{camera\}"),
    ("meshes", "mesh.obj", r"lacks \{frame\}"),
])
def test_input_form_patterns(tmp_path, form, pattern, message):
    doc = {k: v for k, v in BASE.items() if k != "silhouettes"}
    _write(tmp_path, {**doc, form: pattern})
    with pytest.raises(ReebkinError, match=message):
        load_studio(tmp_path)


def test_volumes_and_meshes_need_no_calibration(tmp_path):
    doc = {k: v for k, v in BASE.items() if k not in ("silhouettes", "calibration", "cameras")}
    _write(tmp_path, {**doc, "volumes": "vol/{frame:06d}.npz"})
    s = load_studio(tmp_path)
    assert s.calibration is None and not s.needs_cameras and s.calibration_files() == []
    assert s.cameras == ()
    assert s.input_files() == [tmp_path / "vol" / f"{f:06d}.npz" for f in (240, 241, 243)]


def test_missing_directory_and_manifest(tmp_path):
    with pytest.raises(ReebkinError, match="studio directory not found"):
        load_studio(tmp_path / "nope")
    with pytest.raises(ReebkinError, match="no dataset.yaml"):
        load_studio(tmp_path)
    with pytest.raises(ReebkinError, match="manifest not found"):
        load_studio(tmp_path, manifest=tmp_path / "x.yaml")
    (tmp_path / "dataset.yaml").write_text("fps: [1,\n")
    with pytest.raises(ReebkinError, match="not valid YAML"):
        load_studio(tmp_path)
