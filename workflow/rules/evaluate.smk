# Evaluation against motion capture (paper Sec 3.2): the proposed structure, the paper's
# cylinder-model baseline and the kimimaro peer, scored alike; figures of Sec 3.


rule baseline:
    input:
        hulls=get_stage_manifests("hull", "hull"),
        dataset=get_manifest_input,
    output:
        joints="results/baselines/{dataset}/{method}.joints.parquet",
        structure="results/baselines/{dataset}/{method}.structure.json",
    log:
        "logs/baselines/{dataset}/{method}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("baseline", "dataset"),
        runtime=get_runtime("baseline", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/baselines/{dataset}/{method}.tsv"
    wildcard_constraints:
        method="cylinder|kimimaro_dense",
    params:
        frames=get_all_frames,
        hulls=get_frame_pattern("hull", "hull", "npz"),
        studio=get_studio_args,
        cfg=lambda wildcards: get_cli_params("cylinder" if wildcards.method == "cylinder" else "peer")(wildcards),
    shell:
        "reebkin baseline --method {wildcards.method} --hulls {params.hulls:q} --frames {params.frames} {params.studio} --params {params.cfg:q} --joints {output.joints:q} --structure {output.structure:q} 2> {log:q}"


rule baseline_budget:
    input:
        dense="results/baselines/{dataset}/kimimaro_dense.joints.parquet",
        hulls=get_stage_manifests("hull", "hull"),
        dataset=get_manifest_input,
    output:
        joints="results/baselines/{dataset}/kimimaro_budget.joints.parquet",
        structure="results/baselines/{dataset}/kimimaro_budget.structure.json",
    log:
        "logs/baselines/{dataset}/kimimaro_budget.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("baseline_budget", "dataset"),
        runtime=get_runtime("baseline_budget", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/baselines/{dataset}/kimimaro_budget.tsv"
    params:
        frames=get_all_frames,
        hulls=get_frame_pattern("hull", "hull", "npz"),
        cfg=get_cli_params("peer"),
    shell:
        "reebkin baseline --method kimimaro_budget --dense {input.dense:q} --hulls {params.hulls:q} --frames {params.frames} --params {params.cfg:q} --joints {output.joints:q} --structure {output.structure:q} 2> {log:q}"


rule evaluate:
    input:
        unpack(get_method_result),
        groundtruth=get_groundtruth_inputs,
        dataset=get_manifest_input,
    output:
        frames="results/eval/{dataset}/{method}.frames.tsv",
        summary="results/eval/{dataset}/{method}.summary.tsv",
        joint_set="results/eval/{dataset}/{method}.joint_set.tsv",
    log:
        "logs/eval/{dataset}/{method}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("evaluate", "dataset"),
        runtime=get_runtime("evaluate", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/eval/{dataset}/{method}.tsv"
    params:
        frames=get_all_frames,
        groundtruth=get_groundtruth_dir,
        cfg=get_cli_params("evaluate"),
    shell:
        "reebkin evaluate --groundtruth {params.groundtruth:q} --joints {input.joints:q} --structure {input.structure:q} --method {wildcards.method} --frames {params.frames} --params {params.cfg:q} --frames-table {output.frames:q} --summary {output.summary:q} --joint-set {output.joint_set:q} 2> {log:q}"


rule figures:
    input:
        frames=expand("results/eval/{{dataset}}/{method}.frames.tsv", method=METHODS),
        summaries=expand("results/eval/{{dataset}}/{method}.summary.tsv", method=METHODS),
        joints=lambda wildcards: [get_method_result(wildcards, m)["joints"] for m in METHODS],
        structures=lambda wildcards: [get_method_result(wildcards, m)["structure"] for m in METHODS],
        hulls=get_stage_manifests("hull", "hull"),
        groundtruth=get_groundtruth_inputs,
        dataset=get_manifest_input,
    output:
        edist=report("results/figures/{dataset}/edist.png", caption="../report/edist.rst", category="Evaluation", subcategory="{dataset}"),
        vdist=report("results/figures/{dataset}/vdist.png", caption="../report/vdist.rst", category="Evaluation", subcategory="{dataset}"),
        structures=report("results/figures/{dataset}/structures.png", caption="../report/structures.rst", category="Structures", subcategory="{dataset}"),
        animation=report("results/figures/{dataset}/animation.gif", caption="../report/animation.rst", category="Structures", subcategory="{dataset}"),
        summary=report("results/figures/{dataset}/summary.png", caption="../report/summary.rst", category="Evaluation", subcategory="{dataset}"),
    log:
        "logs/figures/{dataset}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("figures", "dataset"),
        runtime=get_runtime("figures", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/figures/{dataset}.tsv"
    params:
        hulls=get_frame_pattern("hull", "hull", "npz"),
        groundtruth=get_groundtruth_dir,
        studio=get_studio_args,
        cfg=get_cli_params("figures"),
    shell:
        "reebkin figures {params.studio} --frames-tables {input.frames:q} --summaries {input.summaries:q} --joints {input.joints:q} --structures {input.structures:q} --groundtruth {params.groundtruth:q} --hulls {params.hulls:q} --animate reebkin --params {params.cfg:q} --edist-png {output.edist:q} --vdist-png {output.vdist:q} --structures-png {output.structures:q} --animation-gif {output.animation:q} --summary-png {output.summary:q} 2> {log:q}"


rule picture:
    input:
        graphs=get_frame_reeb_manifest,
    output:
        report("results/figures/{dataset}/reeb/{frame}.reeb.png", caption="../report/reeb.rst", category="Reeb graphs", subcategory="{dataset}"),
    log:
        "logs/figures/{dataset}/reeb/{frame}.log",
    benchmark:
        "results/benchmarks/pictures/{dataset}/{frame}.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("picture", "frame"),
        runtime=get_runtime("picture", "frame"),
    conda:
        "../envs/reebkin.yaml"
    wildcard_constraints:
        frame=r"\d{6}",
    params:
        mesh="results/mesh/{dataset}/{frame}.mesh.ply",
        mu="results/reeb/{dataset}/{frame}.mu.npy",
        graph="results/reeb/{dataset}/{frame}.reeb.json",
        cfg=get_cli_params("picture"),
    shell:
        "reebkin picture --mesh {params.mesh:q} --mu {params.mu:q} --graph {params.graph:q} --params {params.cfg:q} --output {output:q} 2> {log:q}"


# Criteria that need no ground truth, for every dataset and method: joints against the
# silhouettes the hull was carved from, bones against the hull, bone lengths, jitter, swaps.
# One job judges all methods of a dataset: each frame's masks are read and transformed once.
rule quality:
    input:
        joints=lambda wildcards: [get_method_result(wildcards, m)["joints"] for m in get_quality_methods(wildcards.dataset)],
        structures=lambda wildcards: [get_method_result(wildcards, m)["structure"] for m in get_quality_methods(wildcards.dataset)],
        hulls=get_stage_manifests("hull", "hull"),
        dataset=get_manifest_input,
    output:
        frames=expand("results/eval/{{dataset}}/{method}.quality.tsv", method=METHODS),
        summaries=expand("results/eval/{{dataset}}/{method}.quality_summary.tsv", method=METHODS),
        joints=expand("results/eval/{{dataset}}/{method}.quality_joints.tsv", method=METHODS),
    log:
        "logs/eval/{dataset}/quality.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("quality", "dataset"),
        runtime=get_runtime("quality", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/quality/{dataset}.tsv"
    params:
        methods=lambda wildcards: get_quality_methods(wildcards.dataset),
        frames=get_all_frames,
        hulls=get_frame_pattern("hull", "hull", "npz"),
        studio=get_studio_args,
        silhouettes=get_silhouettes_pattern_args,
    shell:
        "reebkin quality {params.studio} {params.silhouettes} --hulls {params.hulls:q} --methods {params.methods:q} --joints {input.joints:q} --structures {input.structures:q} --frames {params.frames} --frames-tables {output.frames:q} --summaries {output.summaries:q} --joints-tables {output.joints:q} 2> {log:q}"


rule overlay:
    input:
        joints=lambda wildcards: get_method_result(wildcards, "reebkin")["joints"],
        structure=lambda wildcards: get_method_result(wildcards, "reebkin")["structure"],
        hulls=get_stage_manifests("hull", "hull"),
        dataset=get_manifest_input,
    output:
        png=report("results/figures/{dataset}/overlay.png", caption="../report/overlay.rst", category="Structures", subcategory="{dataset}"),
        gif=report("results/figures/{dataset}/overlay.gif", caption="../report/overlay_animation.rst", category="Structures", subcategory="{dataset}"),
    log:
        "logs/figures/{dataset}/overlay.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("overlay", "dataset"),
        runtime=get_runtime("overlay", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/overlay/{dataset}.tsv"
    params:
        hulls=get_frame_pattern("hull", "hull", "npz"),
        studio=get_studio_args,
        silhouettes=get_silhouettes_pattern_args,
        frames=lambda wildcards: ",".join(str(f) for f in get_picture_frames(wildcards.dataset)),
        cfg=get_cli_params("figures"),
    shell:
        "reebkin overlay {params.studio} {params.silhouettes} --hulls {params.hulls:q} --joints {input.joints:q} --structure {input.structure:q} --frames {params.frames} --params {params.cfg:q} --png {output.png:q} --gif {output.gif:q} 2> {log:q}"
