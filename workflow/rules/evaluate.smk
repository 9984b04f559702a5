# Evaluation against motion capture (paper Sec 3.2): the proposed structure, the paper's
# cylinder-model baseline and the kimimaro peer, scored alike; figures of Sec 3.


rule baseline:
    input:
        hulls=get_stage_manifests("hull", "hull"),
        dataset=lambda wildcards: get_dataset_dir(wildcards.dataset),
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
        cfg=lambda wildcards: get_cli_params("cylinder" if wildcards.method == "cylinder" else "peer")(wildcards),
    shell:
        "reebkin baseline --method {wildcards.method} --hulls {params.hulls:q} --frames {params.frames} --params {params.cfg:q} --joints {output.joints:q} --structure {output.structure:q} 2> {log:q}"


rule baseline_budget:
    input:
        dense="results/baselines/{dataset}/kimimaro_dense.joints.parquet",
        hulls=get_stage_manifests("hull", "hull"),
        dataset=lambda wildcards: get_dataset_dir(wildcards.dataset),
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
        dataset=lambda wildcards: get_dataset_dir(wildcards.dataset),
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
        cfg=get_cli_params("evaluate"),
    shell:
        "reebkin evaluate --groundtruth {input.dataset:q}/groundtruth --joints {input.joints:q} --structure {input.structure:q} --method {wildcards.method} --frames {params.frames} --params {params.cfg:q} --frames-table {output.frames:q} --summary {output.summary:q} --joint-set {output.joint_set:q} 2> {log:q}"


rule figures:
    input:
        frames=expand("results/eval/{{dataset}}/{method}.frames.tsv", method=METHODS),
        summaries=expand("results/eval/{{dataset}}/{method}.summary.tsv", method=METHODS),
        joints=lambda wildcards: [get_method_result(wildcards, m)["joints"] for m in METHODS],
        structures=lambda wildcards: [get_method_result(wildcards, m)["structure"] for m in METHODS],
        hulls=get_stage_manifests("hull", "hull"),
        dataset=lambda wildcards: get_dataset_dir(wildcards.dataset),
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
        cfg=get_cli_params("figures"),
    shell:
        "reebkin figures --frames-tables {input.frames:q} --summaries {input.summaries:q} --joints {input.joints:q} --structures {input.structures:q} --groundtruth {input.dataset:q}/groundtruth --hulls {params.hulls:q} --animate reebkin --params {params.cfg:q} --edist-png {output.edist:q} --vdist-png {output.vdist:q} --structures-png {output.structures:q} --animation-gif {output.animation:q} --summary-png {output.summary:q} 2> {log:q}"


rule picture:
    input:
        graphs=get_frame_reeb_manifest,
        dataset=lambda wildcards: get_dataset_dir(wildcards.dataset),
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
