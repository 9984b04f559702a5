"""The run configuration: its sections, their parameter classes, the schema and its docs.

Each config section is one stage's frozen parameter dataclass (defined in
that stage's module, the only place its defaults are written). This module
lists the sections, generates ``workflow/schemas/config.schema.yaml`` and
``config/README.md`` from them, and turns a section of a config mapping into
its dataclass.
"""

import dataclasses
import importlib

from .params import dataclass_schema, field_schema, from_mapping, param
from .synth.builds import BODIES

__all__ = ["SECTIONS", "DatasetSource", "ExecutionParams", "section_class", "section_params",
           "config_schema", "config_readme"]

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
    "cluster": "reebkin.kin.cluster:ClusterParams",
    "integrate": "reebkin.kin.integrate:IntegrateParams",
    "cylinder": "reebkin.evaluate.cylinder:CylinderParams",
    "peer": "reebkin.evaluate.skeleton_peer:PeerParams",
    "evaluate": "reebkin.evaluate.criteria:EvaluateParams",
    "figures": "reebkin.evaluate.figures:FiguresParams",
    "picture": "reebkin.reeb.picture:PictureParams",
    "segments": "reebkin.kin.figure:SegmentsFigureParams",
    "execution": "reebkin.config:ExecutionParams",
}

_KINDS = ("deepmimic", "bvh", "studio")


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
    unit_scale: float = param(1.0, "Metres per BVH file unit (CMU files: 0.056444).",
                              exclusive_minimum=0.0)
    loops: int = param(1, "Repetitions of the clip, the root's travel carried on.", minimum=1)
    fps: float = param(30.0, "Frame rate the clip is resampled to.", exclusive_minimum=0.0)
    start: int = param(0, "First frame (after resampling) kept.", minimum=0)
    max_frames: int = param(0, "At most this many frames (0: all).", minimum=0)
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


def config_schema():
    """The JSON schema (as a dict) of the whole config file."""
    source = dataclass_schema(DatasetSource)
    source.pop("default")
    properties = {
        "seed": {"type": "integer", "minimum": 0, "default": 0,
                 "description": "Seed of every random choice (textures, base sampling, ...)."},
        "datasets": {"type": "object", "minProperties": 1, "additionalProperties": source,
                     "description": "Datasets to process: name -> source.",
                     "default": {"walk": {"kind": "deepmimic", "clip": "walk", "loops": 2}}},
        "sweeps": {"type": "array", "items": {"type": "string", "pattern": "^[A-Za-z0-9_-]+$"},
                   "default": [],
                   "description": "Parameter sweeps to run: names of tables config/sweeps/<name>.tsv "
                                  "whose columns are dotted keys (hull.voxel_mm, or source.body for a key "
                                  "of the dataset's source) and rows the values; each row is run on the "
                                  "first dataset."},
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
             "`config/config.yaml` is the default run; `snakemake --configfile my.yaml` replaces it.",
             "Every key, its type, range and default (generated from the parameter classes by",
             "`reebkin config doc`; a test checks that this file matches them). Unknown keys are",
             "rejected before any job runs.", ""]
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
