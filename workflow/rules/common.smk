import functools
import json
import math
import os
import shlex
import sys
from pathlib import Path

import pandas as pd
from snakemake.utils import Paramspace

from reebkin.errors import ReebkinError
from reebkin.studio import load_studio


wildcard_constraints:
    dataset=r"[A-Za-z0-9_.+~=@-]+",
    camera=r"[^/]+",
    chunk=r"\d{6}-\d{6}",
    interval=r"\d{3}",


# The rules call the reebkin console script of the interpreter running Snakemake (the
# checkout's .venv), so they work without an activated environment; with --use-conda the rule's
# environment comes first on PATH instead.
shell.prefix(f'set -euo pipefail; export PATH="{Path(sys.executable).parent}:$PATH"; ')


# Every input function asks for the sweep of its dataset: read each table once.
@functools.cache
def get_paramspace(sweep):
    """The Paramspace of config/sweeps/<sweep>.tsv, whose columns are dotted keys (hull.voxel_mm).

    Paramspace names its patterns after the columns, which must be identifiers, so a dotted
    key 'hull.voxel_mm' is spelt 'hull__voxel_mm' in the dataset names of the sweep points.
    """
    table = Path(f"config/sweeps/{sweep}.tsv")
    if not table.exists():
        raise WorkflowError(f"config key 'sweeps': {table} not found; add the table or remove '{sweep}'")
    values = pd.read_csv(table, sep="\t")
    bad = [c for c in values.columns if c.count(".") != 1]
    if bad:
        raise WorkflowError(f"{table}: columns {bad} are not dotted config keys like hull.voxel_mm")
    values.columns = [c.replace(".", "__") for c in values.columns]
    return Paramspace(values, filename_params="*")


def get_variant(dataset):
    """Split a dataset wildcard into its base dataset and sweep overrides {section: {key: value}}.

    A sweep point is a dataset named '<base>@<sweep>@<instance pattern>'.
    """
    if "@" not in dataset:
        return dataset, {}
    base, sweep, instance = dataset.split("@", 2)
    space = get_paramspace(sweep)
    for pattern, row in zip(space.instance_patterns, space.dataframe.to_dict("records")):
        if pattern == instance:
            overrides = {}
            for column, value in row.items():
                section, key = column.split("__", 1)
                overrides.setdefault(section, {})[key] = value.item() if hasattr(value, "item") else value
            return base, overrides
    raise WorkflowError(f"dataset '{dataset}': no row of config/sweeps/{sweep}.tsv gives '{instance}'")


def get_section(dataset, section):
    """A config section for a dataset, with its sweep overrides applied."""
    merged = dict(config.get(section, {}))
    merged.update(get_variant(dataset)[1].get(section, {}))
    return merged


def get_cli_params(section):
    """Params function: the config section (with sweep overrides) as JSON for --params."""
    return lambda wildcards: json.dumps(get_section(wildcards.dataset, section), sort_keys=True)


def get_source(dataset):
    """A dataset's source; a sweep's 'source.<key>' columns (source.body) override its keys."""
    base, overrides = get_variant(dataset)
    return {**config["datasets"][base], **overrides.get("source", {})}


def get_motion_file(wildcards):
    """The BVH file a synthetic dataset is made from (none for a DeepMimic clip)."""
    source = get_source(wildcards.dataset)
    return [source["path"]] if source.get("kind") == "bvh" else []


def is_studio(dataset):
    return get_source(dataset).get("kind") == "studio"


def get_dataset_dir(dataset):
    """A studio's own directory, or the synthesised one (shared by sweep points that keep synth)."""
    if is_studio(dataset):
        source = get_source(dataset)
        return source.get("path") or None
    base, overrides = get_variant(dataset)
    return f"resources/datasets/{dataset if 'synth' in overrides or 'source' in overrides else base}"


@functools.cache
def get_studio(dataset):
    """The reebkin.studio.Studio of a dataset (after its synthesis, for synthetic ones).

    A studio's frames are its manifest's, cut to the config entry's start and max_frames
    (positions in the manifest's frame list, as for a clip); a synthetic dataset was cut when
    it was made.
    """
    source = get_source(dataset)
    if not is_studio(dataset):
        checkpoints.synth.get(dataset=Path(get_dataset_dir(dataset)).name)
    try:
        studio = load_studio(get_dataset_dir(dataset), manifest=source.get("manifest") or None)
        if is_studio(dataset):
            studio = studio.subset(start=source.get("start", 0), max_frames=source.get("max_frames", 0))
    except ReebkinError as exc:
        raise WorkflowError(f"dataset '{dataset}': {exc}")
    return studio


def get_studio_args(wildcards):
    """Params function: how a stage names the dataset (--dataset DIR [--studio-manifest FILE])."""
    studio = get_studio(wildcards.dataset)
    args = ["--dataset", str(studio.root)]
    if is_studio(wildcards.dataset) and get_source(wildcards.dataset).get("manifest"):
        args += ["--studio-manifest", str(studio.manifest)]
    return " ".join(shlex.quote(a) for a in args)


def get_manifest_input(wildcards):
    """Input function: the synthesised dataset directory, or the studio's manifest file.

    Files inside the synth checkpoint's directory() output cannot be inputs of their own, so a
    synthetic dataset is tracked as the directory (synthesis rewrites it whole).
    """
    if not is_studio(wildcards.dataset):
        return [get_dataset_dir(wildcards.dataset)]
    return [str(get_studio(wildcards.dataset).manifest)]


def get_chunk_frame_list(wildcards):
    lo, hi = (int(x) for x in wildcards.chunk.split("-"))
    return [f for f in get_studio(wildcards.dataset).frames if lo <= f <= hi]


def get_silhouettes_inputs(wildcards):
    """Input function of one camera's background subtraction: its video or images and its plate."""
    inputs = get_manifest_input(wildcards)
    if is_studio(wildcards.dataset):
        inputs += [str(p) for p in get_studio(wildcards.dataset).input_files(cameras=[wildcards.camera])]
    return inputs


def get_hull_inputs(wildcards):
    """Input function of one hull chunk: every file it reads for its frames."""
    dataset = wildcards.dataset
    inputs = get_manifest_input(wildcards)
    studio = get_studio(dataset)
    if studio.input_form in ("videos", "images"):
        inputs += expand("results/silhouettes/{dataset}/{camera}.silhouettes.tsv", dataset=dataset,
                         camera=studio.cameras)
    if is_studio(dataset):
        if studio.needs_cameras:
            inputs += [str(p) for p in studio.calibration_files()]
        if studio.input_form not in ("videos", "images"):
            inputs += [str(p) for p in studio.input_files(frames=get_chunk_frame_list(wildcards))]
    return inputs


def get_mesh_inputs(wildcards):
    """Input function of one mesh chunk: the hull chunk, or a meshes studio's own meshes."""
    studio = get_studio(wildcards.dataset)
    if studio.input_form == "meshes":
        return get_manifest_input(wildcards) + [
            str(p) for p in studio.input_files(frames=get_chunk_frame_list(wildcards))]
    return [f"results/hull/{wildcards.dataset}/{wildcards.chunk}.hull.tsv"]


def get_mesh_source_args(wildcards):
    """Params function: what the mesh stage reads: the hull pattern, or the studio's meshes."""
    if get_studio(wildcards.dataset).input_form == "meshes":
        return get_studio_args(wildcards)
    pattern = f"results/hull/{wildcards.dataset}/{{frame}}.hull.npz"
    return f"--input {shlex.quote(pattern)}"


def get_silhouettes_pattern_args(wildcards):
    """Params function: --silhouettes PATTERN when the hull is carved from the silhouettes stage's masks."""
    if get_studio(wildcards.dataset).input_form in ("videos", "images"):
        pattern = f"results/silhouettes/{wildcards.dataset}/{{camera}}/{{frame}}.png"
        return f"--silhouettes {shlex.quote(pattern)}"
    return ""


def get_chunks(dataset):
    """Chunk names 'first-last' (6-digit frames) of frames_per_job frames each."""
    frames = get_studio(dataset).frames
    # check_config in the Snakefile fills every default before the rules run.
    n = get_section(dataset, "execution")["frames_per_job"]
    return [f"{frames[i]:06d}-{frames[min(i + n, len(frames)) - 1]:06d}"
            for i in range(0, len(frames), n)]


def get_chunk_frames(wildcards):
    """The --frames argument of one chunk: its frames that the dataset has."""
    return ",".join(str(f) for f in get_chunk_frame_list(wildcards))


def get_all_frames(wildcards):
    return ",".join(str(f) for f in get_studio(wildcards.dataset).frames)


def get_cameras(dataset):
    return get_studio(dataset).cameras


def get_fps(wildcards):
    return get_studio(wildcards.dataset).fps


def has_groundtruth(dataset):
    """Synthesis always writes ground truth; a studio has it when its manifest names (or holds) it."""
    return not is_studio(dataset) or get_studio(dataset).groundtruth is not None


def get_groundtruth_dir(wildcards):
    if not is_studio(wildcards.dataset):
        return f"{get_dataset_dir(wildcards.dataset)}/groundtruth"
    return str(get_studio(wildcards.dataset).groundtruth_dir)


def get_groundtruth_inputs(wildcards):
    """Input function of the evaluation: the ground-truth files (the synthesised directory)."""
    inputs = get_manifest_input(wildcards)
    if is_studio(wildcards.dataset):
        inputs += [str(p) for p in get_studio(wildcards.dataset).groundtruth_files()]
    return inputs


def get_stage_manifests(stage, kind):
    """Input function: the chunk manifests of one per-frame stage for a dataset."""
    def inputs(wildcards):
        return expand(f"results/{stage}/{{dataset}}/{{chunk}}.{kind}.tsv",
                      dataset=wildcards.dataset, chunk=get_chunks(wildcards.dataset))
    return inputs


def get_frame_pattern(stage, kind, ext):
    """Params function: the per-frame file pattern of a stage, with a literal {frame}."""
    return lambda wildcards: f"results/{stage}/{wildcards.dataset}/{{frame}}.{kind}.{ext}"


def get_intervals(dataset):
    checkpoints.select.get(dataset=dataset)
    with open(f"results/select/{dataset}/intervals.tsv") as fh:
        header = fh.readline().rstrip("\n").split("\t")
        col = header.index("interval")
        return [f"{int(line.split(chr(9))[col]):03d}" for line in fh if line.strip()]


def get_interval_outputs(stage, kind, ext):
    def inputs(wildcards):
        return expand(f"results/{stage}/{{dataset}}/{{interval}}.{kind}.{ext}",
                      dataset=wildcards.dataset, interval=get_intervals(wildcards.dataset))
    return inputs


def get_dataset_outputs():
    """Everything each configured dataset produces: structure, joints, BVH, evaluation, figures."""
    outputs = []
    for dataset in config["datasets"]:
        outputs += expand("results/{dataset}/{name}", dataset=dataset,
                          name=["kinematic_structure.json", "joints.parquet", "skeleton.bvh"])
        outputs += get_evaluation_outputs(dataset)
        outputs += get_quality_outputs(dataset)
        outputs += expand("results/figures/{dataset}/{kind}.index.tsv", dataset=dataset,
                          kind=["reeb", "segments"])
    return outputs


def get_segment_pictures(wildcards):
    """The Fig 2 picture of every fitting interval (known once the select checkpoint ran)."""
    dataset = wildcards.dataset
    return expand("results/figures/{dataset}/segments/{interval}.segments.png", dataset=dataset,
                  interval=get_intervals(dataset))


def get_sweep_points(sweep):
    base = next(iter(config["datasets"]))
    return [f"{base}@{sweep}@{pattern}" for pattern in get_paramspace(sweep).instance_patterns]


def get_sweep_summaries(sweep):
    return [f"results/eval/{point}/reebkin.summary.tsv" for point in get_sweep_points(sweep)]


def get_sweep_labels(sweep):
    return get_paramspace(sweep).instance_patterns


def get_evaluated_datasets():
    return [d for d in config["datasets"] if has_groundtruth(d)]


def get_evaluated_labels():
    return [d for d in get_evaluated_datasets() for m in METHODS]


def get_evaluated_summaries():
    return [f"results/eval/{d}/{m}.summary.tsv" for d in get_evaluated_datasets() for m in METHODS]


def get_hull_manifests():
    """The hull chunk manifests of every configured dataset, and the dataset of each."""
    pairs = [(f"results/hull/{d}/{chunk}.hull.tsv", d) for d in config["datasets"] for chunk in get_chunks(d)]
    return [p for p, _ in pairs], [d for _, d in pairs]


def get_final_outputs(wildcards):
    outputs = get_dataset_outputs()
    outputs += ["results/tables/timing.tsv", "results/tables/config.yaml", "results/tables/dropped_cameras.tsv"]
    if get_evaluated_datasets():
        outputs.append("results/tables/datasets.tsv")
    outputs.append("results/tables/quality.tsv")
    outputs += expand("results/sweeps/{sweep}.{ext}", sweep=config.get("sweeps", []), ext=["tsv", "png"])
    return outputs


METHODS = ["reebkin", "cylinder", "kimimaro_dense", "kimimaro_budget"]


def get_quality_methods(dataset):
    """Methods judged without ground truth: all of them, as the baselines need only the hulls
    that every dataset has (the quality rule's outputs list METHODS)."""
    return METHODS


def get_quality_outputs(dataset):
    """Criteria without ground truth of every method, and the overlay figure and animation."""
    return (expand("results/eval/{dataset}/{method}.quality_summary.tsv", dataset=dataset,
                   method=get_quality_methods(dataset))
            + expand("results/figures/{dataset}/overlay.{ext}", dataset=dataset, ext=["png", "gif"]))


def get_quality_summaries():
    return [f"results/eval/{d}/{m}.quality_summary.tsv" for d in config["datasets"] for m in get_quality_methods(d)]


def get_quality_labels():
    return [d for d in config["datasets"] for m in get_quality_methods(d)]


def get_method_result(wildcards, method=None):
    """The joints table and structure of one method for a dataset."""
    method = method or wildcards.method
    if method == "reebkin":
        base = f"results/{wildcards.dataset}"
        return {"joints": f"{base}/joints.parquet", "structure": f"{base}/kinematic_structure.json"}
    base = f"results/baselines/{wildcards.dataset}/{method}"
    return {"joints": f"{base}.joints.parquet", "structure": f"{base}.structure.json"}


def get_frame_reeb_manifest(wildcards):
    frame = int(wildcards.frame)
    for chunk in get_chunks(wildcards.dataset):
        lo, hi = (int(x) for x in chunk.split("-"))
        if lo <= frame <= hi:
            return f"results/reeb/{wildcards.dataset}/{chunk}.reeb.tsv"
    raise WorkflowError(f"dataset '{wildcards.dataset}' has no frame {frame}")


def get_picture_frames(dataset):
    """Frames pictured with their Reeb graph: figures.frames_shown, else first, middle, last."""
    frames = list(get_studio(dataset).frames)
    shown = get_section(dataset, "figures").get("frames_shown") or [frames[0], frames[len(frames) // 2], frames[-1]]
    return [f for f in shown if f in frames]


def get_evaluation_outputs(dataset):
    if not has_groundtruth(dataset):
        return []
    return (expand("results/eval/{dataset}/{method}.summary.tsv", dataset=dataset, method=METHODS)
            + expand("results/figures/{dataset}/{name}", dataset=dataset,
                     name=["edist.png", "vdist.png", "structures.png", "animation.gif", "summary.png"]))


def get_picture_outputs(wildcards):
    """The Fig 4/5 pictures of the shown frames (known once the dataset is synthesised)."""
    dataset = wildcards.dataset
    return expand("results/figures/{dataset}/reeb/{frame:06d}.reeb.png", dataset=dataset,
                  frame=get_picture_frames(dataset))


def get_check_inputs(wildcards):
    """Input function of the check: the manifest and the calibration files.

    (A missing one has already stopped the run: check_studio_inputs.) Per-frame files are not
    inputs: editing one mask must rerun only its own chunk (the hull rule declares it), not the
    check and through it every chunk.
    """
    inputs = get_manifest_input(wildcards)
    if is_studio(wildcards.dataset):
        inputs.extend(str(p) for p in get_studio(wildcards.dataset).calibration_files())
    return inputs


def get_studio_input_files(dataset):
    """Every file of a studio that the rules declare as inputs (the union of their inputs)."""
    studio = get_studio(dataset)
    files = [studio.manifest, *studio.input_files(), *studio.groundtruth_files()]
    if studio.needs_cameras:
        files += studio.calibration_files()
    return files


def check_studio_inputs(datasets):
    """Stop (ReebkinError, one line) when a declared input file of a studio dataset is missing.

    Snakemake does not stop on a missing input of a job whose output is already there: it drops
    the job and takes the output as a source file. So a mask (or video, calibration, ...) deleted
    after its hull was carved would go unnoticed, even when that hull is due to be carved again
    (a calibration edit). Checked here instead, from the same lists the rules declare.
    """
    for dataset in datasets:
        if not is_studio(dataset):
            continue
        missing = [p for p in get_studio_input_files(dataset) if not os.path.exists(p)]
        if missing:
            studio = get_studio(dataset)
            more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
            raise ReebkinError(f"dataset '{dataset}': input file {missing[0]} is missing{more}; restore it, "
                               f"or take its frame or camera out of {studio.manifest} "
                               f"('reebkin check {studio.root}' lists every problem)")


def get_check_params(wildcards):
    """Params function: the hull keys the check uses (others must not rerun it and what follows)."""
    hull = get_section(wildcards.dataset, "hull")
    return json.dumps({k: hull.get(k) for k in ("bounds", "missing_silhouette")}, sort_keys=True)


# Cluster sizing of every rule, in one place: threads, memory (mem_mb) and wall time (runtime, in
# minutes) as SLURM asks for them. The per-job and per-frame figures come from the benchmark files
# of the default run and the tiny test run (`benchmarks/bench_cluster_scale.py` prints them); the
# sizes below add headroom. A job touching `frames` frames asks for
#   mem_mb  = (mem base + mem per frame * frames) * attempt      (a retry after an OOM kill asks for more)
#   runtime = max(RUNTIME_MIN, ceil((s base + s per frame * frames) * RUNTIME_SAFETY * attempt / 60))
# where `frames` is a chunk's for hull, mesh and reeb, an interval's for fit, cluster and segments,
# one for a picture and the dataset's for the rest (silhouettes: per camera). The per-frame
# figures are at the default 15 cameras; every stage is one process on one core.
JOB_SIZES = {
    # rule: (mem base MB, mem MB per frame, s base, s per frame). Measured on the default run (77
    # frames, 15 cameras, 17 mm voxels; CPU s per frame, peak RSS): synth 1.2 s, 667 MB;
    # silhouettes 0.025 s per camera; hull 0.17 s, 87 MB; mesh 0.30 s, 260 MB; reeb 0.43 s,
    # 88 MB; select 0.02 s; fit 0.08 s; cluster 0.05 s; integrate 0.30 s, 128 MB; segments 0.18 s;
    # baseline 0.27 s, 210 MB; evaluate 0.04 s, 185 MB; figures 0.15 s, 250 MB; a picture 1.9 s.
    "synth": (800, 2.0, 20.0, 1.5),
    "silhouettes": (250, 0.1, 10.0, 0.05),
    "hull": (300, 0.5, 10.0, 0.3),
    "mesh": (600, 1.0, 10.0, 0.5),
    "reeb": (300, 1.0, 10.0, 0.8),
    "select": (300, 0.5, 10.0, 0.05),
    "fit": (300, 1.0, 10.0, 0.2),
    "cluster": (300, 0.5, 10.0, 0.1),
    "integrate": (500, 2.0, 10.0, 0.6),
    "segments": (400, 0.5, 10.0, 0.3),
    "baseline": (500, 2.0, 10.0, 0.5),
    "baseline_budget": (400, 1.0, 10.0, 0.1),
    "evaluate": (400, 1.0, 10.0, 0.1),
    "figures": (600, 2.0, 20.0, 0.5),
    "picture": (400, 0.0, 10.0, 0.0),
    "gather": (200, 0.0, 10.0, 0.0),
    "check": (300, 0.5, 10.0, 0.2),
    "quality": (500, 2.0, 10.0, 0.5),
    "overlay": (500, 2.0, 20.0, 0.5),
}
RUNTIME_SAFETY = 3.0
RUNTIME_MIN = 5
# Frames a synthetic dataset is sized for before it exists (a clip of a few seconds at 30 fps).
SYNTH_FRAMES_GUESS = 300
# Every stage is a single-threaded process: a job needs one core.
JOB_THREADS = 1
# The integrate job fits its frames in this many processes (reebkin.kin.shapefit, frames
# independent); Snakemake gives it fewer when --cores is smaller.
FIT_THREADS = 2


def _dataset_frame_count(dataset):
    """Frames of a dataset from its dataset.json, without asking the synth checkpoint.

    Resources are sized when a job is made, after its inputs (and so the dataset) exist. Only the
    synth job comes before its dataset: it is sized by the source's max_frames, else by
    SYNTH_FRAMES_GUESS.
    """
    if is_studio(dataset):
        return len(get_studio(dataset).frames)
    path = Path(get_dataset_dir(dataset)) / "dataset.json"
    if path.exists():
        return len(json.loads(path.read_text())["frames"])
    return get_source(dataset).get("max_frames") or SYNTH_FRAMES_GUESS


def get_job_frames(scope):
    """Frames one job touches, by scope ('chunk', 'interval', 'frame', 'dataset' or 'none')."""
    def frames(wildcards):
        if scope == "chunk":
            lo, hi = (int(x) for x in wildcards.chunk.split("-"))
            return hi - lo + 1
        if scope == "interval":
            return get_section(wildcards.dataset, "select").get("interval_size", 24)
        if scope == "frame":
            return 1
        if scope == "dataset":
            return _dataset_frame_count(wildcards.dataset)
        if scope == "none":
            return 0
        raise ValueError(f"get_job_frames: scope '{scope}' is not chunk, interval, frame, dataset or none")
    return frames


def get_mem_mb(rule, scope):
    """Resources function: the memory (MB) of one job of `rule`, from JOB_SIZES."""
    base, per_frame = JOB_SIZES[rule][:2]
    frames = get_job_frames(scope)
    return lambda wildcards, attempt: int(math.ceil(base + per_frame * frames(wildcards))) * attempt


def get_runtime(rule, scope):
    """Resources function: the wall time (minutes) of one job of `rule`, from JOB_SIZES."""
    base, per_frame = JOB_SIZES[rule][2:]
    frames = get_job_frames(scope)
    return lambda wildcards, attempt: max(
        RUNTIME_MIN, int(math.ceil((base + per_frame * frames(wildcards)) * RUNTIME_SAFETY * attempt / 60)))
