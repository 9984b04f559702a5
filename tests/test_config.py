"""The config schema and config/README.md are generated from the parameter classes."""

import copy
from pathlib import Path

import jsonschema
import pytest
import yaml

from reebkin.config import (SECTIONS, check_config, config_readme, config_schema, run_config,
                            section_params)
from reebkin.errors import ReebkinError
from reebkin.stages.config import render

ROOT = Path(__file__).resolve().parents[1]


def test_committed_schema_matches_the_parameter_classes():
    committed = (ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text()
    assert committed == render("schema"), "run: reebkin config schema --output workflow/schemas/config.schema.yaml"


def test_config_readme_matches_the_parameter_classes():
    assert (ROOT / "config" / "README.md").read_text() == config_readme(), \
        "run: reebkin config doc --output config/README.md"


def test_every_key_has_type_description_and_default():
    for name, section in config_schema()["properties"].items():
        assert section.get("description"), name
        for key, field in section.get("properties", {}).items():
            assert {"type", "description", "default"} <= set(field), f"{name}.{key}"


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "config").glob("*.yaml")))
def test_shipped_configs_are_valid(name):
    config = yaml.safe_load((ROOT / "config" / name).read_text())
    jsonschema.validate(config, config_schema())


@pytest.mark.parametrize("mutate", [
    lambda c: c.update(no_such_key=1),
    lambda c: c.setdefault("hull", {}).update(voxel_mmm=10),
    lambda c: c.setdefault("hull", {}).update(voxel_mm="small"),
    lambda c: c["datasets"]["walk"].update(kind="kinect"),
    lambda c: c["datasets"]["walk"].update(colour="red"),
    lambda c: c.update(datasets={}),
])
def test_bad_config_is_rejected(mutate):
    config = copy.deepcopy(yaml.safe_load((ROOT / "config" / "config.yaml").read_text()))
    mutate(config)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(config, config_schema())


@pytest.mark.parametrize("name", sorted(SECTIONS))
def test_section_defaults_build(name):
    assert section_params({}, name) == section_params({name: {}}, name)


def test_unknown_section_key_is_a_one_line_error():
    with pytest.raises(ReebkinError, match="config key 'execution.frames_per_jobs': unknown key; allowed: frames_per_job"):
        section_params({"execution": {"frames_per_jobs": 3}}, "execution")


@pytest.mark.parametrize("mapping, message", [
    ({"frames_per_job": 0}, "config key 'execution.frames_per_job': 0 must be >= 1"),
    ({"frames_per_job": 2.5}, "config key 'execution.frames_per_job': 2.5 must be an integer"),
    ({"frames_per_job": True}, "config key 'execution.frames_per_job': True must be an integer"),
])
def test_bounds_are_enforced_without_the_schema(mapping, message):
    with pytest.raises(ReebkinError, match=message):
        section_params({"execution": mapping}, "execution")


def test_choices_are_enforced_without_the_schema():
    with pytest.raises(ReebkinError, match=r"config key 'geodesic.method': 'astar' must be one of \['bases', 'exact'\]"):
        section_params({"geodesic": {"method": "astar"}}, "geodesic")


SHIPPED = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "config").glob("*.yaml")))
def test_checked_config_is_complete_and_valid(name):
    config = check_config(run_config(SHIPPED, [yaml.safe_load((ROOT / "config" / name).read_text())]))
    assert set(SECTIONS) <= set(config)
    jsonschema.validate(config, config_schema())
    assert config == check_config(config)


def test_shipped_configs_repeat_no_default():
    """The recommended options live in the parameter classes, not copied into config files."""
    for path in (ROOT / "config").glob("*.yaml"):
        own = yaml.safe_load(path.read_text())
        for section in SECTIONS:
            for key, value in (own.get(section) or {}).items():
                default = config_schema()["properties"][section]["properties"][key]["default"]
                assert value != default, f"{path.name}: {section}.{key} repeats its default"


@pytest.mark.parametrize("user, datasets", [
    ([], ["walk"]),
    ([{"hull": {"voxel_mm": 20.0}}], ["walk"]),
    ([{"datasets": {"a": {}}}], ["a"]),
    ([{"datasets": {"a": {}}}, {"datasets": {"b": {}}}], ["a", "b"]),
])
def test_users_files_replace_the_datasets(user, datasets):
    config = run_config(SHIPPED, user)
    assert list(config["datasets"]) == datasets
    assert SHIPPED["datasets"] == {"walk": {"kind": "deepmimic", "clip": "walk", "loops": 2, "fps": 30}}


def test_config_overrides_merge_last():
    config = run_config(SHIPPED, [{"datasets": {"a": {"clip": "run"}}}],
                        {"datasets": {"a": {"max_frames": 5}}, "integrate": {"method": "paper"}})
    assert config["datasets"] == {"a": {"clip": "run", "max_frames": 5}}
    assert check_config(config)["integrate"]["method"] == "paper"


@pytest.mark.parametrize("config, message", [
    ({}, "config key 'datasets': needs at least one dataset"),
    ({"datasets": {}}, "config key 'datasets': needs at least one dataset"),
    ({"datasets": ["walk"]}, "config key 'datasets': needs at least one dataset"),
    ({"datasets": {"w": {}}, "colour": 1}, "config key 'colour': unknown key; allowed: seed, datasets"),
    ({"datasets": {"w": {}}, "seed": -1}, "config key 'seed': -1 must be an integer >= 0"),
    ({"datasets": {"a b": {}}}, "config key 'datasets.a b': a dataset name .* rename it, e.g. 'a_b'"),
    ({"datasets": {"a/b": {}}}, "config key 'datasets.a/b': a dataset name"),
    ({"datasets": {"a@b": {}}}, "config key 'datasets.a@b': a dataset name"),
    ({"datasets": {"w": "walk"}}, "config key 'datasets.w': 'walk' must be a mapping"),
    ({"datasets": {"w": {"kind": "studio"}}}, "config key 'datasets.w.path': kind 'studio' needs"),
    ({"datasets": {"w": {"kind": "bvh", "path": ""}}}, "config key 'datasets.w.path': kind 'bvh'"),
    ({"datasets": {"w": {"kind": "x"}}}, "config key 'datasets.w.kind': 'x' must be one of"),
    ({"datasets": {"w": {"max_frames": 1.5}}}, "config key 'datasets.w.max_frames': 1.5 must be an integer"),
    ({"datasets": {"w": {"colour": 1}}}, "config key 'datasets.w.colour': unknown key"),
    ({"datasets": {"w": {}}, "sweeps": "voxel"}, "config key 'sweeps': 'voxel' must be a list"),
    ({"datasets": {"w": {}}, "sweeps": ["a/b"]}, "config key 'sweeps': 'a/b' is not a sweep name"),
    ({"datasets": {"w": {}}, "hull": 3}, "config key 'hull': 3 must be a mapping"),
    ({"datasets": {"w": {}}, "hull": {"voxel_mmm": 1}}, "config key 'hull.voxel_mmm': unknown key; allowed: "),
    ({"datasets": {"w": {}}, "hull": {"voxel_mm": "small"}}, "config key 'hull.voxel_mm': 'small' must be a number"),
    ({"datasets": {"w": {}}, "integrate": {"method": "spline"}},
     r"config key 'integrate.method': 'spline' must be one of \['paper', 'chains'\]"),
    # Removed by a leave-one-clip-out table: the surface arms and the head joint did not pay.
    ({"datasets": {"w": {}}, "integrate": {"chain_missing_arm": "surface"}},
     r"config key 'integrate.chain_missing_arm': 'surface' must be one of \['model', 'interpolate'\]"),
    ({"datasets": {"w": {}}, "integrate": {"chain_head": "narrowing"}},
     "config key 'integrate.chain_head': unknown key; allowed: "),
])
def test_bad_config_is_one_line_naming_the_key(config, message):
    with pytest.raises(ReebkinError, match=message) as info:
        check_config(config)
    assert "\n" not in str(info.value)


def test_schema_rejects_what_check_config_rejects_by_name():
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"datasets": {"a b": {}}}, config_schema())
