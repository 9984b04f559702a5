"""``reebkin check``: the table, exit codes, the report, the manifest and hull options."""

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studio"))
from _tiny_studio import HEIGHT, WIDTH, make_studio  # noqa: E402
from reebkin.cli import main  # noqa: E402
from reebkin.studio.check import check_studio  # noqa: E402


@pytest.fixture
def studio(tmp_path):
    root = tmp_path / "studio"
    make_studio(root)
    return root


def _write_mask(root, camera, frame, mask):
    import cv2

    cv2.imwrite(str(root / camera / f"{frame}.png"), mask)


def _shear(root):
    import json

    data = json.loads((root / "calibration.json").read_text())
    R = np.asarray(data["cameras"][2]["R"]) @ np.array([[1.0, 0.2, 0], [0, 1, 0], [0, 0, 1]])
    data["cameras"][2]["R"] = R.tolist()
    (root / "calibration.json").write_text(json.dumps(data))


def test_cli_exits_0_on_a_valid_studio_and_writes_an_empty_report(studio, tmp_path, capsys):
    report = tmp_path / "check.tsv"
    assert main(["check", str(studio), "--report", str(report)]) == 0
    assert report.read_text().splitlines() == ["severity\tfile\tcamera\tframe\tproblem\tfix"]
    assert "no problems" in capsys.readouterr().out


def test_cli_exits_2_on_errors_with_the_table_and_a_one_line_message(studio, tmp_path, capsys, caplog):
    _shear(studio)
    _write_mask(studio, "c00", 13, np.full((HEIGHT, WIDTH), 255, np.uint8))
    assert main(["check", str(studio), "--report", str(tmp_path / "r.tsv")]) == 2
    captured = capsys.readouterr()
    table = captured.out.splitlines()
    assert table[0].split() == ["severity", "file", "camera", "frame", "problem", "fix"]
    assert [line.split()[0] for line in table[1:]] == ["error", "warning"]
    last = [line for line in captured.err.splitlines() if line.startswith("reebkin check: error:")]
    assert len(last) == 1 and "camera 'c02'" in last[0] and "sheared" in last[0]
    assert "all white" in caplog.text             # warnings are logged too


def test_cli_warnings_alone_exit_0(studio, caplog):
    _write_mask(studio, "c00", 13, np.full((HEIGHT, WIDTH), 255, np.uint8))
    assert main(["check", str(studio)]) == 0
    assert [r.levelname for r in caplog.records if "all white" in r.message] == ["WARNING"]


def test_cli_takes_the_manifest_and_the_hull_section(studio, tmp_path):
    # Paths in the manifest are relative to the studio directory, wherever the manifest is.
    shutil.move(studio / "dataset.yaml", tmp_path / "elsewhere.yaml")
    assert main(["check", str(studio)]) == 2
    before = (tmp_path / "elsewhere.yaml").read_text()
    assert main(["check", str(studio), "--manifest", str(tmp_path / "elsewhere.yaml")]) == 0
    assert (tmp_path / "elsewhere.yaml").read_text() == before       # not overwritten by a chunk manifest
    _write_mask(studio, "c03", 11, np.zeros((HEIGHT, WIDTH), np.uint8))
    assert main(["check", str(studio), "--manifest", str(tmp_path / "elsewhere.yaml")]) == 2
    assert main(["check", str(studio), "--manifest", str(tmp_path / "elsewhere.yaml"),
                 "--hull", '{"missing_silhouette": "skip_camera"}']) == 0


def test_cli_checks_a_synthetic_dataset(tmp_path):
    from reebkin.synth.dataset import SynthParams, synthesise_dataset

    out = tmp_path / "synth"
    params = SynthParams(n_cameras=4, width=64, height=48, ring_heights=(1.5,), body_voxel_size=0.025)
    synthesise_dataset(out, name="tiny", source={"kind": "deepmimic", "clip": "walk", "max_frames": 2},
                       params=params, seed=0)
    assert check_studio(out) == []
    assert main(["check", str(out)]) == 0


# ---- a real capture



def test_cli_checks_only_the_frames_asked_for(studio, tmp_path):
    (studio / "c01" / "13.png").unlink()
    assert main(["check", str(studio)]) == 2
    assert main(["check", str(studio), "--frames", "10-11"]) == 0
    assert main(["check", str(studio), "--frames", "10,12"]) == 2          # 12 is not listed


def test_cli_accepts_the_stages_dataset_option(studio):
    assert main(["check", "--dataset", str(studio)]) == 0
    assert main(["check"]) == 2
