"""The quality rules: every dataset, with or without ground truth, gets its criteria and overlay."""

import json

import cv2
import numpy as np
from test_workflow import TINY, _snakemake, _workdir

from reebkin.camera import Camera, save_calibration


def _studio(directory):
    """A two-camera studio with ready-made silhouettes and no ground truth."""
    cams = [Camera(f"c{i}", 32, 24, np.array([[30.0, 0, 16], [0, 30.0, 12], [0, 0, 1]]), np.zeros(5), np.eye(3),
                   np.array([0.0, 0.0, 3.0 + i])) for i in range(2)]
    save_calibration(directory / "calibration.json", cams)
    (directory / "dataset.json").write_text(json.dumps({"fps": 25, "frames": [0, 1], "cameras": ["c0", "c1"]}))
    for cam in cams:
        (directory / "silhouettes" / cam.id).mkdir(parents=True)
        for f in (0, 1):
            cv2.imwrite(str(directory / "silhouettes" / cam.id / f"{f:06d}.png"), np.full((24, 32), 255, np.uint8))
    return directory


def test_a_studio_without_ground_truth_gets_quality_tables_and_an_overlay(tmp_path):
    studio = _studio(tmp_path / "studio")
    (tmp_path / "work").mkdir()
    work = _workdir(tmp_path / "work", {"datasets": {"mine": {"kind": "studio", "path": str(studio)}}})
    res = _snakemake("-n", "--cores", "1", "results/tables/quality.tsv", "results/figures/mine/overlay.gif",
                     cwd=work)
    assert res.returncode == 0, res.stderr + res.stdout
    for method in ("reebkin", "cylinder", "kimimaro_dense", "kimimaro_budget"):
        assert f"results/eval/mine/{method}.quality_summary.tsv" in res.stdout
    assert "results/figures/mine/overlay.png" in res.stdout
    assert "rule evaluate:" not in res.stdout


def test_the_default_target_asks_for_the_quality_table(tmp_path):
    work = _workdir(tmp_path, TINY)
    res = _snakemake("-n", "--cores", "1", cwd=work)
    assert res.returncode == 0, res.stderr + res.stdout
    assert "results/tables/quality.tsv" in res.stdout
