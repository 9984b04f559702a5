"""reebkin.studio.check: one test per problem the check reports, on a tiny studio broken one way."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from _tiny_studio import CAMERAS, FRAMES, HEIGHT, WIDTH, cameras, look_at, make_studio, write_video
from reebkin.errors import ReebkinError
from reebkin.studio import load_studio
from reebkin.studio.check import MANIFEST_KEYS, check_studio
from reebkin.studio.problem import format_table

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared"
CHILD_ROPE = SHARED / "data" / "real" / "child_rope"


def _yaml(root):
    return yaml.safe_load((root / "dataset.yaml").read_text())


def _set_yaml(root, **changes):
    data = _yaml(root)
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    (root / "dataset.yaml").write_text(yaml.safe_dump(data))


def _calibration(root):
    return json.loads((root / "calibration.json").read_text())


def _set_camera(root, index, **fields):
    data = _calibration(root)
    data["cameras"][index].update(fields)
    (root / "calibration.json").write_text(json.dumps(data))


def _rotation_about_y(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _aim_away(root):
    cam = cameras()[1]
    R = np.diag([-1.0, 1.0, -1.0]) @ cam.R          # turned half round about its own vertical axis
    _set_camera(root, 1, R=R.tolist(), t=(-R @ (-cam.R.T @ cam.t)).tolist())


def _look_aside(root):
    cam = cameras()[1]
    centre = -cam.R.T @ cam.t
    R = look_at("x", centre, centre + _rotation_about_y(80) @ (np.array([0.0, 1.0, 0.0]) - centre)).R
    _set_camera(root, 1, R=R.tolist(), t=(-R @ centre).tolist())


def _shear(root):
    R = np.asarray(_calibration(root)["cameras"][2]["R"])
    S = np.array([[1.0, 0.2, 0], [0, 1, 0], [0, 0, 1]])     # det 1, not orthonormal
    _set_camera(root, 2, R=(R @ S).tolist())


def _reflect(root):
    R = np.asarray(_calibration(root)["cameras"][2]["R"])
    _set_camera(root, 2, R=(R @ np.diag([1.0, 1.0, -1.0])).tolist())


def _set_K(root, index, i, j, value):
    K = np.asarray(_calibration(root)["cameras"][index]["K"])
    K[i, j] = value
    _set_camera(root, index, K=K.tolist())


def _write_mask(root, camera, frame, mask):
    cv2.imwrite(str(root / camera / f"{frame}.png"), mask)


def _truncate(path, keep=0.5):
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])


def _shrunk(path):
    """The mask with its subject cut to its upper third rows."""
    mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    rows = np.flatnonzero(mask.any(axis=1))
    mask[rows[0] + len(rows) // 3:] = 0
    return mask


def _drop_calibrated_camera(root):
    data = _calibration(root)
    data["cameras"] = data["cameras"][:3]
    (root / "calibration.json").write_text(json.dumps(data))


def _add_calibrated_camera(root):
    data = _calibration(root)
    data["cameras"].append({**data["cameras"][0], "id": "spare"})
    (root / "calibration.json").write_text(json.dumps(data))


# (name, mutation, expected severity, camera, frame, file name, words of the message)
YAML_CASES = [
    ("no manifest", lambda r: (r / "dataset.yaml").unlink(), "error", "", None, "dataset.yaml", "no manifest"),
    ("yaml syntax", lambda r: (r / "dataset.yaml").write_text("fps: [25\nframes: 1"), "error", "", None,
     "dataset.yaml", "not valid YAML"),
    ("not a mapping", lambda r: (r / "dataset.yaml").write_text("- 1\n- 2\n"), "error", "", None,
     "dataset.yaml", "not a mapping"),
    ("unknown key", lambda r: _set_yaml(r, fsp=25), "error", "", None, "dataset.yaml", "unknown key 'fsp'"),
    ("missing key", lambda r: _set_yaml(r, fps=None), "error", "", None, "dataset.yaml", "no 'fps' key"),
    ("fps not positive", lambda r: _set_yaml(r, fps=0), "error", "", None, "dataset.yaml", "'fps' is 0"),
    ("fps a string", lambda r: _set_yaml(r, fps="fast"), "error", "", None, "dataset.yaml", "'fps' is 'fast'"),
    ("cameras not a list", lambda r: _set_yaml(r, cameras="c00"), "error", "", None, "dataset.yaml",
     "'cameras' is"),
    ("duplicate camera", lambda r: _set_yaml(r, cameras=CAMERAS + ["c00"]), "error", "c00", None,
     "dataset.yaml", "more than once"),
    ("float frame", lambda r: _set_yaml(r, frames=[10, 11.5, 13]), "error", "", None, "dataset.yaml",
     "holds 11.5"),
    ("string frame", lambda r: _set_yaml(r, frames=[10, "11", 13]), "error", "", None, "dataset.yaml",
     "the string '11'"),
    ("frames a range string", lambda r: _set_yaml(r, frames="10-13"), "error", "", None, "dataset.yaml",
     "'frames' is"),
    ("duplicate frame", lambda r: _set_yaml(r, frames=[10, 11, 11, 13]), "error", "", 11, "dataset.yaml",
     "more than once"),
    ("unknown up axis", lambda r: _set_yaml(r, up="w"), "error", "", None, "dataset.yaml", "'up' is 'w'"),
    ("unit not positive", lambda r: _set_yaml(r, unit=-1), "error", "", None, "dataset.yaml", "'unit' is -1"),
    ("no calibration key", lambda r: _set_yaml(r, calibration=None), "error", "", None, "dataset.yaml",
     "no 'calibration'"),
    ("unknown calibration format", lambda r: _set_yaml(r, calibration={"format": "colmap", "path": "c.txt"}),
     "error", "", None, "dataset.yaml", "'calibration.format' is 'colmap'"),
    ("no calibration path", lambda r: _set_yaml(r, calibration={"format": "opencv"}), "error", "", None,
     "dataset.yaml", "'calibration' must be {format: ..., path: ...}"),
    ("bad pattern field", lambda r: _set_yaml(r, silhouettes="{cam}/{frame}.png"), "error", "", None,
     "dataset.yaml", "'silhouettes' pattern '{cam}/{frame}.png'"),
    ("no input", lambda r: _set_yaml(r, silhouettes=None), "error", "", None, "dataset.yaml",
     "give exactly one input"),
    ("calibration missing", lambda r: (r / "calibration.json").unlink(), "error", "", None, "calibration.json",
     "not found"),
    ("calibration not JSON", lambda r: (r / "calibration.json").write_text("{cameras: "), "error", "", None,
     "calibration.json", "not valid JSON"),
    ("calibration without K", lambda r: _set_camera(r, 1, K=None), "error", "c01", None, "calibration.json",
     "'K' is not finite"),
    ("calibration without width", lambda r: _set_camera(r, 1, width=160.0), "error", "c01", None,
     "calibration.json", "'width' is 160.0"),
    ("camera not calibrated", _drop_calibrated_camera, "error", "c03", None, "calibration.json",
     "not in the calibration"),
    ("camera not listed", _add_calibrated_camera, "warning", "spare", None, "calibration.json",
     "not listed in the manifest"),
    ("sheared R", _shear, "error", "c02", None, "calibration.json", "not a rotation (|R^T R - I| = 0.2"),
    ("reflected R", _reflect, "error", "c02", None, "calibration.json", "not a rotation (det -1"),
    ("zero focal", lambda r: _set_K(r, 1, 0, 0, 0.0), "error", "c01", None, "calibration.json", "fx = 0"),
    ("negative focal", lambda r: _set_K(r, 3, 1, 1, -150.0), "error", "c03", None, "calibration.json",
     "fy = -150"),
    ("principal point outside", lambda r: _set_K(r, 0, 0, 2, 900.0), "error", "c00", None, "calibration.json",
     "principal point"),
    ("camera aimed away", _aim_away, "error", "c01", None, "calibration.json", "points away"),
    ("camera looks aside", _look_aside, "error", "c01", None, "calibration.json", "sees no point"),
    ("image size", lambda r: _set_camera(r, 2, width=200), "error", "c02", FRAMES[0], "10.png",
     "calibration says 200x120"),
    ("missing mask", lambda r: (r / "c01" / "11.png").unlink(), "error", "c01", 11, "11.png",
     "1 of 3 listed frames have no silhouette"),
    ("unreadable mask", lambda r: _truncate(r / "c02" / "13.png", 0.3), "error", "c02", 13, "13.png",
     "cannot be read"),
    ("mask not an image", lambda r: (r / "c02" / "13.png").write_text("not a png"), "error", "c02", 13,
     "13.png", "cannot be read"),
    ("empty mask", lambda r: _write_mask(r, "c03", 11, np.zeros((HEIGHT, WIDTH), np.uint8)), "error", "c03", 11,
     "11.png", "mask is empty"),
    ("all-white mask", lambda r: _write_mask(r, "c00", 13, np.full((HEIGHT, WIDTH), 255, np.uint8)), "warning",
     "c00", 13, "13.png", "all white"),
    ("a mask that disagrees", lambda r: _write_mask(r, "c01", 11, _shrunk(r / "c01" / "11.png")), "warning", "c01",
     11, "11.png", "times smaller than the other cameras' masks"),
    ("one camera short of frames", lambda r: [(r / "c02" / f"{f}.png").unlink() for f in FRAMES[1:]], "error",
     "c02", 11, "11.png", "2 of 3 listed frames have no silhouette file (frames 11, 13)"),
]


@pytest.fixture
def studio(tmp_path):
    root = tmp_path / "studio"
    make_studio(root)
    return root


@pytest.mark.parametrize("layout", ["yaml", "legacy", "videos", "volumes"])
def test_a_valid_studio_has_no_problem(tmp_path, layout):
    make_studio(tmp_path / "s", layout=layout)
    assert check_studio(tmp_path / "s") == []


def _find(problems, severity, camera, frame, file, words):
    return [p for p in problems if p.severity == severity and p.camera == camera and p.frame == frame
            and Path(p.file).name == file and words in p.message]


@pytest.mark.parametrize("name, mutate, severity, camera, frame, file, words", YAML_CASES,
                         ids=[c[0] for c in YAML_CASES])
def test_each_problem_is_reported_with_its_file_camera_and_frame(studio, name, mutate, severity, camera, frame,
                                                                 file, words):
    mutate(studio)
    problems = check_studio(studio)
    assert _find(problems, severity, camera, frame, file, words), format_table(problems)
    if severity == "warning":
        assert not [p for p in problems if p.severity == "error"], format_table(problems)


def test_an_empty_mask_is_a_warning_when_the_hull_skips_the_camera(studio):
    _write_mask(studio, "c03", 11, np.zeros((HEIGHT, WIDTH), np.uint8))
    problems = check_studio(studio, empty_is_error=False)
    assert [(p.severity, p.camera, p.frame) for p in problems] == [("warning", "c03", 11)]


def test_a_frame_empty_in_every_camera_is_an_error_even_when_cameras_may_be_skipped(studio):
    for cid in CAMERAS:
        _write_mask(studio, cid, 13, np.zeros((HEIGHT, WIDTH), np.uint8))
    problems = check_studio(studio, empty_is_error=False)
    errors = [p for p in problems if p.severity == "error"]
    assert [(p.camera, p.frame, "every camera" in p.message) for p in errors] == [("", 13, True)]


def test_the_capture_volume_can_be_given_as_hull_bounds(studio):
    # A box far behind every camera: each one misses it.
    problems = check_studio(studio, bounds=(20, 0, 20, 21, 1, 21))
    assert sorted(p.camera for p in problems if "hull.bounds" in p.message) == CAMERAS


def test_other_per_camera_problems_do_not_repeat_per_frame(studio):
    _set_camera(studio, 2, width=200)
    problems = check_studio(studio)
    assert len([p for p in problems if "calibration says" in p.message]) == 1


# ---- legacy layout (dataset.json + calibration.json), as reebkin synth writes it

LEGACY_CASES = [
    ("dataset.json not JSON", lambda r: (r / "dataset.json").write_text('{"fps": 25,'), "error", "", None,
     "dataset.json", "not valid JSON"),
    ("float frames", lambda r: (r / "dataset.json").write_text(json.dumps(
        {"fps": 25, "frames": [10.0, 11.0, 13.0], "cameras": CAMERAS})), "error", "", None, "dataset.json",
     "not an integer"),
    ("missing silhouette", lambda r: (r / "silhouettes" / "c01" / "000013.png").unlink(), "error", "c01", 13,
     "000013.png", "have no silhouette"),
]

VIDEO_CASES = [
    ("video missing", lambda r: (r / "videos" / "c01.avi").unlink(), "error", "c01", None, "c01.avi", "not found"),
    ("video too short", lambda r: write_video(r / "videos" / "c02.avi", cameras()[2], 2), "error", "c02", 2,
     "c02.avi", "video has 2 frames but the manifest needs 3"),
    ("video truncated", lambda r: _truncate(r / "videos" / "c03.avi", 0.5), "error", "c03", 1, "c03.avi",
     "holds only 1 readable frames"),
    ("video counts differ", lambda r: write_video(r / "videos" / "c02.avi", cameras()[2], 5), "warning", "c02",
     None, "c02.avi", "video has 5 frames, most cameras' have 3"),
    ("video not a video", lambda r: (r / "videos" / "c03.avi").write_text("junk"), "error", "c03", None,
     "c03.avi", "cannot be opened"),
    ("video size", lambda r: _set_camera(r, 0, height=100), "error", "c00", None, "c00.avi",
     "calibration says 160x100"),
    ("background missing", lambda r: (r / "backgrounds" / "c02.png").unlink(), "error", "c02", None, "c02.png",
     "background plate not found"),
    ("background size", lambda r: cv2.imwrite(str(r / "backgrounds" / "c02.png"), np.zeros((10, 10, 3), np.uint8)),
     "error", "c02", None, "c02.png", "background is 10x10"),
]


def _save_volume(root, frame, **fields):
    np.savez(root / "vol" / f"{frame:06d}.npz", **fields)


GOOD_VOLUME = {"occupancy": np.ones((3, 3, 3), bool), "origin": np.zeros(3), "voxel_size": np.float64(0.1)}

VOLUME_CASES = [
    ("volume missing", lambda r: (r / "vol" / "000011.npz").unlink(), "error", "", 11, "000011.npz", "not found"),
    ("volume not npz", lambda r: (r / "vol" / "000011.npz").write_text("x"), "error", "", 11, "000011.npz",
     "cannot be read"),
    ("volume 2-D", lambda r: _save_volume(r, 11, **{**GOOD_VOLUME, "occupancy": np.ones((3, 3), bool)}), "error",
     "", 11, "000011.npz", "occupancy is bool of shape (3, 3)"),
    ("volume of floats", lambda r: _save_volume(r, 11, **{**GOOD_VOLUME, "occupancy": np.ones((3, 3, 3))}),
     "error", "", 11, "000011.npz", "occupancy is float64"),
    ("volume empty", lambda r: _save_volume(r, 13, **{**GOOD_VOLUME, "occupancy": np.zeros((3, 3, 3), bool)}),
     "error", "", 13, "000013.npz", "occupancy is empty"),
    ("volume without origin", lambda r: _save_volume(r, 13, occupancy=np.ones((3, 3, 3), bool),
                                                     voxel_size=np.float64(0.1)), "error", "", 13, "000013.npz",
     "no 'origin'"),
    ("volume origin shape", lambda r: _save_volume(r, 13, **{**GOOD_VOLUME, "origin": np.zeros(2)}), "error", "",
     13, "000013.npz", "origin has shape (2,)"),
    ("volume voxel size", lambda r: _save_volume(r, 10, **{**GOOD_VOLUME, "voxel_size": np.float64(0)}), "error",
     "", 10, "000010.npz", "voxel_size is [0.0]"),
]


@pytest.mark.parametrize("layout, name, mutate, severity, camera, frame, file, words",
                         [("legacy", *c) for c in LEGACY_CASES] + [("videos", *c) for c in VIDEO_CASES]
                         + [("volumes", *c) for c in VOLUME_CASES],
                         ids=[c[0] for c in LEGACY_CASES + VIDEO_CASES + VOLUME_CASES])
def test_each_problem_of_the_other_layouts(tmp_path, layout, name, mutate, severity, camera, frame, file, words):
    root = tmp_path / "s"
    make_studio(root, layout=layout)
    mutate(root)
    problems = check_studio(root)
    assert _find(problems, severity, camera, frame, file, words), format_table(problems)


def test_meshes_missing_or_empty_are_errors(tmp_path):
    from reebkin.mesh.plyio import write_ply

    root = tmp_path / "s"
    make_studio(root)
    _set_yaml(root, silhouettes=None, meshes="mesh/{frame:04d}.ply")
    (root / "mesh").mkdir()
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]), np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2],
                                                                               [1, 2, 3]])
    write_ply(root / "mesh" / "0010.ply", *tetra)
    write_ply(root / "mesh" / "0011.ply", tetra[0], np.zeros((0, 3), np.int64))
    problems = check_studio(root)
    assert [(p.frame, Path(p.file).name, p.message.split(" (")[0]) for p in problems] == [
        (11, "0011.ply", "mesh has no triangles"), (13, "0013.ply", "mesh file not found")]


def test_the_manifest_itself_is_not_modified(studio):
    before = (studio / "dataset.yaml").read_bytes()
    check_studio(studio)
    assert (studio / "dataset.yaml").read_bytes() == before


@pytest.mark.skipif(not CHILD_ROPE.is_dir(), reason="../shared/data/real/child_rope is absent")
def test_child_rope_has_no_error():
    manifest = Path(__file__).resolve().parents[2] / "config" / "studios" / "child_rope.yaml"
    if not manifest.is_file():
        pytest.skip("config/studios/child_rope.yaml is not shipped in this branch")
    problems = check_studio(CHILD_ROPE, manifest=manifest)
    assert not [p for p in problems if p.severity == "error"], format_table(problems)


@pytest.mark.parametrize("case", [c for c in YAML_CASES if c[5] == "dataset.yaml" and c[0] != "no manifest"],
                         ids=[c[0] for c in YAML_CASES if c[5] == "dataset.yaml" and c[0] != "no manifest"])
def test_every_manifest_error_of_the_check_is_one_the_loader_raises_too(studio, case):
    case[1](studio)
    with pytest.raises(ReebkinError, match="dataset.yaml"):
        load_studio(studio)


@pytest.mark.parametrize("key", MANIFEST_KEYS)
def test_the_check_allows_the_keys_the_loader_allows(studio, key):
    data = _yaml(studio)
    data.setdefault(key, "x")
    (studio / "dataset.yaml").write_text(yaml.safe_dump(data))
    try:
        load_studio(studio)
    except ReebkinError as exc:
        assert "unknown key" not in str(exc)
    assert not [p for p in check_studio(studio) if "unknown key" in p.message]


def test_a_volumes_studio_needs_no_cameras_or_calibration(tmp_path):
    root = tmp_path / "s"
    make_studio(root, layout="volumes")
    _set_yaml(root, cameras=None, calibration=None)
    (root / "calibration.json").unlink()
    assert check_studio(root) == []
    _set_yaml(root, cameras=[])
    assert check_studio(root) == []
