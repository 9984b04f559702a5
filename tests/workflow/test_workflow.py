"""The Snakemake workflow: the default DAG, lint, and a whole run on a tiny config."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))

TINY = {
    "seed": 0,
    "datasets": {"tiny": {"kind": "deepmimic", "clip": "walk", "fps": 10, "max_frames": 6}},
    "synth": {"n_cameras": 6, "width": 160, "height": 120},
    "hull": {"voxel_mm": 40.0},
    "select": {"interval_size": 4},
    "execution": {"frames_per_job": 3},
}


def _snakemake(*args, cwd):
    return subprocess.run([SNAKEMAKE, "-s", str(ROOT / "Snakefile"), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=900)


def _workdir(tmp_path, config):
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    shutil.copytree(ROOT / "config" / "sweeps", tmp_path / "config" / "sweeps")
    return tmp_path


def test_default_config_dry_run_lists_the_dag(tmp_path):
    shutil.copytree(ROOT / "config", tmp_path / "config")
    res = _snakemake("-n", "--cores", "2", cwd=tmp_path)
    assert res.returncode == 0, res.stderr + res.stdout
    assert "synth" in res.stdout


def test_lint_is_clean(tmp_path):
    shutil.copytree(ROOT / "config", tmp_path / "config")
    res = _snakemake("--lint", cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr


def test_unknown_config_key_fails_before_any_job(tmp_path):
    work = _workdir(tmp_path, {**TINY, "hull": {"voxel_mmm": 3}})
    res = _snakemake("-n", "--cores", "1", cwd=work)
    assert res.returncode != 0
    assert "voxel_mmm" in res.stderr + res.stdout
    assert not (work / "resources").exists()


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """A finished local run of TINY, made once per test process and only read by its users.

    Its users carry ``xdist_group("tiny_run")`` so that ``-n 2`` (with ``--dist loadgroup``) runs
    them in one process and the run is made once.
    """
    work = _workdir(tmp_path_factory.mktemp("tiny_run"), TINY)
    res = _snakemake("--cores", "2", cwd=work)
    assert res.returncode == 0, res.stderr[-4000:]
    return work


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_run")
def test_tiny_run_end_to_end(tiny_run):
    work = tiny_run
    out = work / "results" / "tiny"
    structure = json.loads((out / "kinematic_structure.json").read_text())
    names = [j["name"] for j in structure["joints"]]
    assert len(names) == len(set(names)) >= 2
    joints = pd.read_parquet(out / "joints.parquet")
    assert sorted(joints["frame"].unique()) == list(range(6))
    assert set(joints["joint"]) == set(names)
    assert (out / "skeleton.bvh").read_text().startswith("HIERARCHY")
    quality = pd.read_csv(work / "results" / "tables" / "quality.tsv", sep="\t")
    assert sorted(quality["method"]) == sorted(["reebkin", "cylinder", "kimimaro_dense", "kimimaro_budget"])
    assert quality["inside_silhouettes_pct"].between(0, 100).all()
    assert (quality["n_frames"] == 6).all()
    for name in ("overlay.png", "overlay.gif"):
        assert (work / "results" / "figures" / "tiny" / name).stat().st_size > 0


def test_sweep_points_become_datasets(tmp_path):
    shutil.copytree(ROOT / "config", tmp_path / "config")
    res = _snakemake("-n", "--cores", "1", "--config", "sweeps=[cameras]", cwd=tmp_path)
    assert res.returncode == 0, res.stderr + res.stdout
    for n in (4, 8, 15):
        assert f"dataset=walk@cameras@synth__n_cameras~{n}" in res.stdout


def test_missing_sweep_table_is_a_one_line_error(tmp_path):
    shutil.copytree(ROOT / "config", tmp_path / "config")
    res = _snakemake("-n", "--cores", "1", "--config", "sweeps=[nosuch]", cwd=tmp_path)
    assert res.returncode != 0
    assert "config/sweeps/nosuch.tsv not found" in res.stdout + res.stderr


def test_body_sweep_overrides_the_source(tmp_path):
    shutil.copytree(ROOT / "config", tmp_path / "config")
    res = _snakemake("-n", "-p", "--cores", "1", "--config", "sweeps=[body]", cwd=tmp_path)
    assert res.returncode == 0, res.stderr + res.stdout
    for body in ("adult", "child", "heavy", "dress", "loose_top", "long_hair"):
        point = f"walk@body@source__body~{body}"
        assert f"dataset={point}" in res.stdout
        # Each point is synthesised on its own body, into its own dataset directory.
        assert f'"body": "{body}"' in res.stdout
        assert f"resources/datasets/{point}" in res.stdout
