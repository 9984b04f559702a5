"""What each shipped config and a user's --configfile run: datasets and integrate method (dry runs)."""

import dataclasses
import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from reebkin.evaluate.skeleton_peer import PeerParams
from reebkin.kin.integrate import IntegrateParams

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
SHIPPED = sorted(p.name for p in (ROOT / "config").glob("*.yaml"))
#: The integrate method each shipped config runs: the paper's own integration only for paper.yaml.
METHODS = {"paper.yaml": "paper"}


def _dry_run(tmp_path, *args):
    """Plan a run in a scratch directory holding the repo's config/; its stdout and stderr."""
    if not (tmp_path / "config").exists():
        shutil.copytree(ROOT / "config", tmp_path / "config")
    res = subprocess.run([SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "-n", "-p", "--cores", "1", *args],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    return res


def _planned(res):
    """The run config (what results/tables/config.yaml gets) and the datasets synthesised."""
    assert res.returncode == 0, res.stderr[-3000:] + res.stdout[-3000:]
    value = re.search(r"reebkin gather config --value (.+?) --output", res.stdout)
    assert value, res.stdout[-3000:]
    config = json.loads(shlex.split(value.group(1))[0])
    synth = set(re.findall(r"reebkin synth --name (\S+)", res.stdout))
    return config, synth


def _defaults(cls):
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(cls()).items()}


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_config_plans_its_own_datasets_and_method(tmp_path, name):
    own = yaml.safe_load((ROOT / "config" / name).read_text())
    shutil.copytree(ROOT / "config", tmp_path / "config")
    # A source's path is relative to the working directory: the checkout's, not the scratch one.
    for source in own["datasets"].values():
        if source.get("path"):
            path = (ROOT / source["path"]).resolve()
            if not path.exists():
                pytest.skip(f"{path} is absent (../shared)")
            source["path"] = str(path)
    (tmp_path / "config" / name).write_text(yaml.safe_dump(own, sort_keys=False))
    args = () if name == "config.yaml" else ("--configfile", f"config/{name}")
    config, synth = _planned(_dry_run(tmp_path, *args))
    # (results/tables/config.yaml sorts the keys.)
    assert sorted(config["datasets"]) == sorted(own["datasets"])
    first = next(iter(own["datasets"]))
    synthetic = {d for d, s in own["datasets"].items() if s.get("kind", "deepmimic") != "studio"}
    # Every synthesised dataset is one of the file's own, or a sweep point of its first.
    assert synthetic <= synth
    assert all(s in synthetic or s.startswith(f"{first}@") for s in synth), synth
    assert config["integrate"]["method"] == METHODS.get(name, "chains")
    assert config["sweeps"] == own.get("sweeps", [])


def test_default_run_options_are_the_library_defaults(tmp_path):
    """The CLI and the library (IntegrateParams(), PeerParams()) run what the workflow runs."""
    config, _ = _planned(_dry_run(tmp_path))
    assert config["integrate"] == _defaults(IntegrateParams)
    assert config["peer"] == _defaults(PeerParams)
    assert config["integrate"]["method"] == "chains"


def test_users_configfile_replaces_the_datasets_and_keeps_the_method(tmp_path):
    user = {"datasets": {"mine": {"kind": "deepmimic", "clip": "run", "max_frames": 10}},
            "hull": {"voxel_mm": 20.0}}
    (tmp_path / "my.yaml").write_text(yaml.safe_dump(user))
    config, synth = _planned(_dry_run(tmp_path, "--configfile", "my.yaml"))
    assert list(config["datasets"]) == ["mine"] and synth == {"mine"}
    assert config["integrate"] == _defaults(IntegrateParams)
    assert config["hull"]["voxel_mm"] == 20.0
    # --config still overrides single keys on top of the user's file.
    config, _ = _planned(_dry_run(tmp_path, "--configfile", "my.yaml",
                                  "--config", "integrate={method: paper}"))
    assert config["integrate"]["method"] == "paper" and list(config["datasets"]) == ["mine"]


def test_configfile_without_datasets_keeps_the_default_runs(tmp_path):
    (tmp_path / "my.yaml").write_text(yaml.safe_dump({"hull": {"voxel_mm": 20.0}}))
    config, synth = _planned(_dry_run(tmp_path, "--configfile", "my.yaml"))
    assert list(config["datasets"]) == ["walk"] and synth == {"walk"}


@pytest.mark.parametrize("datasets, hull, message", [
    ({"my walk": {"clip": "walk"}}, {}, "config key 'datasets.my walk': a dataset name"),
    ({"a/b": {"clip": "walk"}}, {}, "config key 'datasets.a/b': a dataset name"),
    ({"w@1": {"clip": "walk"}}, {}, "config key 'datasets.w@1': a dataset name"),
    ({"cmu": {"kind": "bvh"}}, {}, "config key 'datasets.cmu.path': kind 'bvh' needs"),
    ({"mine": {"kind": "kinect"}}, {}, "config key 'datasets.mine.kind': 'kinect' must be one of"),
    ({"w": {"max_frames": "ten"}}, {}, "config key 'datasets.w.max_frames': 'ten' must be an integer"),
    ({"w": {}}, {"voxel_mmm": 10}, "config key 'hull.voxel_mmm': unknown key; allowed: "),
    ({"w": {}}, {"voxel_mm": "small"}, "config key 'hull.voxel_mm': 'small' must be a number"),
])
def test_bad_config_is_one_line_before_any_job(tmp_path, datasets, hull, message):
    (tmp_path / "my.yaml").write_text(yaml.safe_dump({"datasets": datasets, "hull": hull}))
    res = _dry_run(tmp_path, "--configfile", "my.yaml")
    assert res.returncode != 0
    out = res.stderr + res.stdout
    assert message in out, out[-3000:]
    assert "Traceback" not in out
    # The message is whole on one line.
    assert any(line.count(message) for line in out.splitlines())
    assert not (tmp_path / "resources").exists()
