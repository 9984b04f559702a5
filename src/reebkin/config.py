"""The run configuration: its sections, their parameter classes, the schema and its docs.

Each config section is one stage's frozen parameter dataclass (defined in
that stage's module, the only place its defaults are written). This module
lists the sections, generates ``workflow/schemas/config.schema.yaml`` and
``config/README.md`` from them, and turns a section of a config mapping into
its dataclass.
"""

import copy
import dataclasses
import importlib
import re
from collections.abc import Mapping

from .errors import ReebkinError
from .params import dataclass_schema, field_schema, from_mapping, param
from .synth.builds import BODIES

__all__ = ["SECTIONS", "DATASET_NAME", "DatasetSource", "ExecutionParams", "section_class",
           "section_params", "run_config", "check_config", "check_dataset", "config_schema",
           "config_readme"]

# section -> "module:Class", imported on demand so the CLI stays cheap.
SECTIONS = {
    "synth": "reebkin.synth.dataset:SynthParams",
    "silhouettes": "reebkin.hull.silhouette:SilhouetteParams",
    "hull": "reebkin.hull.carve:HullParams",
    "mesh": "reebkin.mesh.surface:MeshParams",
    "geodesic": "reebkin.reeb.geodesic:GeodesicParams",
    "reeb": "reebkin.reeb.graph:ReebParams",
    "similarity": "reebkin.reeb.similarity:SimilarityParams",
    "select": "reebkin.kin.select:SelectParams",
    "deform": "reebkin.kin.deform:DeformParams",
    "cluster": "reebkin.kin.cluster_params:ClusterParams",
    "integrate": "reebkin.kin.integrate_params:IntegrateParams",
    "cylinder": "reebkin.evaluate.cylinder:CylinderParams",
    "peer": "reebkin.evaluate.skeleton_peer:PeerParams",
    "evaluate": "reebkin.evaluate.criteria:EvaluateParams",
    "figures": "reebkin.evaluate.figures:FiguresParams",
    "picture": "reebkin.reeb.picture:PictureParams",
    "segments": "reebkin.kin.figure:SegmentsFigureParams",
    "execution": "reebkin.config:ExecutionParams",
}

_KINDS = ("deepmimic", "bvh", "studio")
#: A dataset name: what the workflow's {dataset} wildcard matches, less '@', which joins the
#: parts of a sweep point's name ('<dataset>@<sweep>@<point>').
DATASET_NAME = r"[A-Za-z0-9_.+~=-]+"
_SWEEP_NAME = r"[A-Za-z0-9_-]+"
_TOP_KEYS = ("seed", "datasets", "sweeps", *SECTIONS)


@dataclasses.dataclass(frozen=True)
class DatasetSource:
    """Where one dataset comes from: a DeepMimic clip, a BVH file or a user's studio."""

    kind: str = param("deepmimic", "Source kind: a DeepMimic clip shipped with pybullet, a BVH "
                      "file (both synthesised into a virtual studio), or a user's studio directory.",
                      choices=_KINDS)
    clip: str = param("walk", "DeepMimic clip name (humanoid3d_<clip>.txt in pybullet_data), "
                      "for kind 'deepmimic'.")
    path: str = param("", "BVH file (kind 'bvh') or studio directory (kind 'studio'); relative "
                      "to the working directory.")
    manifest: str = param("", "Kind 'studio': the studio's manifest when it is kept outside the studio "
                          "directory (a read-only dataset); empty = 'path'/dataset.yaml, else "
                          "dataset.json. Without 'path', the manifest's 'root' key (or its own "
                          "directory) is the studio directory.")
    unit_scale: float = param(1.0, "Metres per BVH file unit (CMU files: 0.056444).",
                              exclusive_minimum=0.0)
    loops: int = param(1, "Repetitions of the clip, the root's travel carried on.", minimum=1)
    fps: float = param(30.0, "Frame rate the clip is resampled to.", exclusive_minimum=0.0)
    start: int = param(0, "First frame (after resampling) kept; for a studio, the position in its "
                       "manifest's frame list of the first frame kept.", minimum=0)
    max_frames: int = param(0, "At most this many frames (0: all); for a studio, of its manifest's "
                            "frame list (gaps count as nothing).", minimum=0)
    body: str = param("adult", "CG body the motion is applied to (kinds 'deepmimic' and 'bvh'): 'adult' "
                      "(the project's body), 'child' (re-proportioned skeleton, 1.2 m, head 1/5.5 of "
                      "the height, shorter limbs; the ground truth is the new skeleton's joints), "
                      "'heavy' (thicker limbs and torso, a belly), 'dress' (a skirt joining the legs "
                      "down to the knees), 'loose_top' (a shirt filling the armpits) or 'long_hair' "
                      "(hair from the back of the head to the shoulder blades).", choices=BODIES)


@dataclasses.dataclass(frozen=True)
class ExecutionParams:
    """How the per-frame stages are split into jobs."""

    frames_per_job: int = param(20, "Frames one per-frame job (hull, mesh, reeb) processes; 1 "
                                "gives one job per frame (most parallel, most start-up overhead). "
                                "Each job pays about 0.5 s of start-up; 20 keeps that under a tenth of "
                                "a job and still gives 4 jobs per stage for 80 frames.",
                                minimum=1)


def section_class(name):
    """The parameter dataclass of config section `name`."""
    modname, _, clsname = SECTIONS[name].partition(":")
    return getattr(importlib.import_module(modname), clsname)


def section_params(config, name):
    """The dataclass of section `name` built from a config mapping.

    Examples
    --------
    >>> section_params({"execution": {"frames_per_job": 4}}, "execution").frames_per_job
    4
    """
    return from_mapping(section_class(name), config.get(name), where=f"config key '{name}'")


def run_config(shipped, user_files=(), overrides=None):
    """The config of a run: the shipped run, then the user's config files, then ``--config``.

    Parameters
    ----------
    shipped : dict or None
        ``config/config.yaml``, the default run.
    user_files : sequence of dict
        The ``--configfile`` files, in order.
    overrides : dict, optional
        The ``--config key=value`` settings.

    Returns
    -------
    dict
        Mappings merged key by key (a later value replaces an earlier one; nested mappings
        merge), except ``datasets``: when a user's file names any, they replace the shipped
        run's (which Snakemake alone would merge them with, running the default walk too).
        ``--config datasets=...`` still merges into whichever datasets the run has.

    Examples
    --------
    >>> shipped = {"datasets": {"walk": {"clip": "walk"}}, "hull": {"voxel_mm": 17.0}}
    >>> run_config(shipped, [{"datasets": {"mine": {"kind": "studio", "path": "s"}}}])
    {'datasets': {'mine': {'kind': 'studio', 'path': 's'}}, 'hull': {'voxel_mm': 17.0}}
    >>> run_config(shipped, [{"hull": {"method": "exact"}}])["datasets"]
    {'walk': {'clip': 'walk'}}
    """
    config = copy.deepcopy(dict(shipped or {}))
    user = {}
    for mapping in user_files:
        _merge(user, mapping or {})
    if "datasets" in user:
        config["datasets"] = {}
    _merge(config, user)
    _merge(config, overrides or {})
    return config


def _merge(into, mapping):
    """Snakemake's rule for config files: nested mappings merge, anything else replaces."""
    for key, value in mapping.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), Mapping):
            into[key] = dict(into[key])
            _merge(into[key], value)
        else:
            into[key] = copy.deepcopy(value)


def check_config(config):
    """The run config checked and completed with every section's defaults.

    The one validator of a run: the workflow calls it before any job, and each stage checks its
    own section with the same :func:`reebkin.params.from_mapping`.

    Parameters
    ----------
    config : dict
        A run config (the output of :func:`run_config`).

    Returns
    -------
    dict
        ``seed``, ``datasets``, ``sweeps`` and every section, each with all its keys.

    Raises
    ------
    ReebkinError
        One line naming the key (``config key 'hull.voxel_mm': ...``) and what is allowed.

    Examples
    --------
    >>> check_config({"datasets": {"walk": {}}})["integrate"]["method"]
    'chains'
    >>> check_config({"datasets": {"my walk": {}}})
    Traceback (most recent call last):
    ...
    reebkin.errors.ReebkinError: config key 'datasets.my walk': a dataset name may hold only letters, digits and _ . + ~ = - (no '/', space or '@'); rename it, e.g. 'my_walk'
    """
    if not isinstance(config, Mapping):
        raise ReebkinError(f"config: {config!r} is not a mapping of keys; see config/README.md")
    unknown = sorted((k for k in config if k not in _TOP_KEYS), key=str)
    if unknown:
        raise ReebkinError(f"config key '{unknown[0]}': unknown key; allowed: {', '.join(_TOP_KEYS)}")
    seed = config.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ReebkinError(f"config key 'seed': {seed!r} must be an integer >= 0")
    datasets = config.get("datasets")
    if not isinstance(datasets, Mapping) or not datasets:
        raise ReebkinError("config key 'datasets': needs at least one dataset, e.g. "
                           "'datasets: {walk: {kind: deepmimic, clip: walk}}'")
    checked = {"seed": seed,
               "datasets": {name: check_dataset(name, source) for name, source in datasets.items()},
               "sweeps": _check_sweeps(config.get("sweeps"))}
    for name in SECTIONS:
        section = config.get(name)
        if section is not None and not isinstance(section, Mapping):
            raise ReebkinError(f"config key '{name}': {section!r} must be a mapping of its keys "
                               f"({name}: {{key: value}}); see config/README.md")
        params = section_params(config, name)
        checked[name] = {f.name: _plain(getattr(params, f.name)) for f in dataclasses.fields(params)}
    return checked


def check_dataset(name, source):
    """One entry of ``datasets:`` checked (its name, keys, values and needed path), with every key.

    Examples
    --------
    >>> check_dataset("cmu", {"kind": "bvh"})
    Traceback (most recent call last):
    ...
    reebkin.errors.ReebkinError: config key 'datasets.cmu.path': kind 'bvh' needs the path of its BVH file
    """
    where = f"config key 'datasets.{name}'"
    if not isinstance(name, str) or not re.fullmatch(DATASET_NAME, name):
        fix = re.sub(r"[^A-Za-z0-9_.+~=-]+", "_", str(name)).strip("_") or "data"
        raise ReebkinError(f"{where}: a dataset name may hold only letters, digits and _ . + ~ = - "
                           f"(no '/', space or '@'); rename it, e.g. '{fix}'")
    if source is None:
        source = {}
    if not isinstance(source, Mapping):
        raise ReebkinError(f"{where}: {source!r} must be a mapping like "
                           "{kind: deepmimic, clip: walk} or {kind: studio, path: DIR}")
    params = from_mapping(DatasetSource, source, where=where)
    needs = {"bvh": "the path of its BVH file", "studio": "the path of the studio directory"}
    if params.kind in needs and not params.path:
        raise ReebkinError(f"config key 'datasets.{name}.path': kind '{params.kind}' needs "
                           f"{needs[params.kind]}")
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}


def _check_sweeps(sweeps):
    if sweeps is None:
        return []
    if not isinstance(sweeps, (list, tuple)):
        raise ReebkinError(f"config key 'sweeps': {sweeps!r} must be a list of sweep names, "
                           "e.g. [cameras, voxel] (tables config/sweeps/<name>.tsv)")
    for item in sweeps:
        if not isinstance(item, str) or not re.fullmatch(_SWEEP_NAME, item):
            raise ReebkinError(f"config key 'sweeps': {item!r} is not a sweep name (letters, "
                               "digits, _ and -: a table config/sweeps/<name>.tsv)")
    return list(sweeps)


def _plain(value):
    """A parameter value as YAML/JSON has it (tuples as lists)."""
    return list(value) if isinstance(value, tuple) else value


def config_schema():
    """The JSON schema (as a dict) of the whole config file."""
    source = dataclass_schema(DatasetSource)
    source.pop("default")
    properties = {
        "seed": {"type": "integer", "minimum": 0, "default": 0,
                 "description": "Seed of every random choice (textures, base sampling, ...)."},
        "datasets": {"type": "object", "minProperties": 1, "additionalProperties": source,
                     "propertyNames": {"pattern": f"^{DATASET_NAME}$"},
                     "description": "Datasets to process: name -> source. Names may hold letters, digits "
                                    "and _ . + ~ = - ('@' joins a sweep point's name). A "
                                    "--configfile that names datasets replaces the default "
                                    "run's.",
                     "default": {"walk": {"kind": "deepmimic", "clip": "walk", "loops": 2}}},
        "sweeps": {"type": "array", "items": {"type": "string", "pattern": f"^{_SWEEP_NAME}$"},
                   "default": [],
                   "description": "Parameter sweeps to run: names of tables config/sweeps/<name>.tsv "
                                  "whose columns are dotted keys (hull.voxel_mm, or source.body for a key "
                                  "of the dataset's source) and rows the values; each row is run on the "
                                  "first dataset of the run."},
    }
    for name in SECTIONS:
        properties[name] = dataclass_schema(section_class(name))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "description": "reebkin run configuration (generated by `reebkin config schema`; "
                           "edit the parameter dataclasses, not this file).",
            "type": "object", "additionalProperties": False, "properties": properties}


def config_readme():
    """Markdown text of config/README.md, one table row per key."""
    schema = config_schema()
    lines = ["# Configuration", "",
             "`config/config.yaml` is the default run. `snakemake --configfile my.yaml` runs the",
             "datasets of `my.yaml` instead of the default run's (when it names any), and every key",
             "`my.yaml` leaves out takes the default run's value; `--config key=value` overrides",
             "single keys last. The default run's options are the library's defaults below (the",
             "reebkin CLI and the library use them too); `config/paper.yaml` runs the paper's own",
             "integration (`integrate.method: paper`). `sweeps:` lists sweep tables, each run on",
             "the first dataset of the run; `config/sweeps_quick.yaml` runs all four.", "",
             "Every key, its type, range and default (generated from the parameter classes by",
             "`reebkin config doc`; a test checks that this file matches them). Unknown keys, bad",
             "values and dataset names the workflow cannot use are rejected before any job runs,",
             "with one line naming the key (`config key 'hull.voxel_mm': ...`).", ""]
    for name, sub in schema["properties"].items():
        lines += [f"## `{name}`", "", sub["description"], ""]
        if name == "datasets":
            lines += ["Each entry `name: {...}` takes these keys:", ""]
            sub = sub["additionalProperties"]
        if "properties" not in sub:
            lines += [f"Type `{_type_text(sub)}`, default `{_default_text(sub)}`.", ""]
            continue
        lines += ["| key | type | allowed | default | meaning |", "|---|---|---|---|---|"]
        for key, fs in sub["properties"].items():
            lines.append(f"| `{key}` | {_type_text(fs)} | {_range_text(fs)} | "
                         f"`{_default_text(fs)}` | {fs['description']} |")
        lines.append("")
    return "\n".join(lines)


def _type_text(fs):
    t = fs["type"]
    if isinstance(t, list):
        return " or ".join(t)
    if t == "array":
        return f"list of {fs['items']['type']}"
    return t


def _range_text(fs):
    inner = fs.get("items", fs)
    if "enum" in inner:
        return ", ".join(f"`{v}`" for v in inner["enum"])
    parts = []
    if "minimum" in inner:
        parts.append(f">= {inner['minimum']}")
    if "exclusiveMinimum" in inner:
        parts.append(f"> {inner['exclusiveMinimum']}")
    if "maximum" in inner:
        parts.append(f"<= {inner['maximum']}")
    return ", ".join(parts) or "any"


def _default_text(fs):
    import json
    return json.dumps(fs.get("default"))
