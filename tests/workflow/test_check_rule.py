"""The workflow's check rule: it runs first, and a broken studio stops there with its one-line message."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studio"))
from _tiny_studio import make_studio  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def _run(tmp_path, studio, *args):
    (tmp_path / "config").mkdir(exist_ok=True)
    config = {"seed": 0, "datasets": {"mine": {"kind": "studio", "path": str(studio)}},
              "hull": {"voxel_mm": 60.0}, "execution": {"frames_per_job": 3}}
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    return subprocess.run([SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "--cores", "1", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)


def test_the_check_runs_before_the_first_stage(tmp_path):
    studio = tmp_path / "studio"
    make_studio(studio)
    res = _run(tmp_path, studio, "-n", "results/hull/mine/000010-000013.hull.tsv")
    assert res.returncode == 0, res.stderr + res.stdout
    jobs = res.stdout
    assert "rule check:" in jobs and "rule hull:" in jobs
    assert jobs.index("rule check:") < jobs.index("rule hull:")


def test_a_broken_studio_stops_at_the_check_with_its_one_line_message(tmp_path):
    studio = tmp_path / "studio"
    make_studio(studio)
    data = json.loads((studio / "calibration.json").read_text())
    R = np.asarray(data["cameras"][2]["R"]) @ np.array([[1.0, 0.2, 0], [0, 1, 0], [0, 0, 1]])
    data["cameras"][2]["R"] = R.tolist()               # sheared, det 1
    (studio / "calibration.json").write_text(json.dumps(data))
    res = _run(tmp_path, studio, "results/hull/mine/000010-000013.hull.tsv")
    assert res.returncode != 0
    log = (tmp_path / "logs" / "check" / "mine.log").read_text()
    lines = [line for line in log.splitlines() if line.startswith("reebkin check: error:")]
    assert len(lines) == 1 and "camera 'c02'" in lines[0] and "not a rotation" in lines[0]
    assert "calibration.json" in lines[0] and "re-orthonormalise" in lines[0]
    assert "not a rotation" in res.stdout               # the table, printed by the job
    assert not (tmp_path / "results" / "hull").exists()
    assert not (tmp_path / "results" / "check" / "mine" / "check.tsv").exists()


def test_a_valid_studio_passes_the_check_and_writes_its_report(tmp_path):
    studio = tmp_path / "studio"
    make_studio(studio)
    res = _run(tmp_path, studio, "results/check/mine/check.tsv")
    assert res.returncode == 0, res.stderr[-3000:]
    report = (tmp_path / "results" / "check" / "mine" / "check.tsv").read_text()
    assert report.splitlines() == ["severity\tfile\tcamera\tframe\tproblem\tfix"]
