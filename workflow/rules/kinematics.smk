# Kinematic structure (paper steps 4-7): initial models and fitting intervals (a checkpoint),
# deformation and clustering per interval, then integration into one structure.


checkpoint select:
    input:
        graphs=get_stage_manifests("reeb", "reeb"),
        # The frames (a params function) come from the dataset: a cluster job needs it as input.
        dataset=get_manifest_input,
    output:
        qualify=report("results/select/{dataset}/qualify.tsv", caption="../report/qualify.rst", category="Initial models", subcategory="{dataset}"),
        intervals="results/select/{dataset}/intervals.tsv",
    log:
        "logs/select/{dataset}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("select", "dataset"),
        runtime=get_runtime("select", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/select/{dataset}.tsv"
    params:
        frames=get_all_frames,
        graphs=get_frame_pattern("reeb", "reeb", "json"),
        cfg=get_cli_params("select"),
        similarity=get_cli_params("similarity"),
    shell:
        "reebkin select --graphs {params.graphs:q} --frames {params.frames} --params {params.cfg:q} --similarity {params.similarity:q} --qualify {output.qualify:q} --output {output.intervals:q} 2> {log:q}"


rule fit:
    input:
        intervals="results/select/{dataset}/intervals.tsv",
        # The frames (a params function) come from the dataset: a cluster job needs it as input.
        dataset=get_manifest_input,
    output:
        "results/fit/{dataset}/{interval}.fit.npz",
    log:
        "logs/fit/{dataset}/{interval}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("fit", "interval"),
        runtime=get_runtime("fit", "interval"),
    group:
        "intervals"
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/fit/{dataset}/{interval}.tsv"
    params:
        frames=get_all_frames,
        graphs=get_frame_pattern("reeb", "reeb", "json"),
        cfg=get_cli_params("deform"),
        similarity=get_cli_params("similarity"),
    shell:
        "reebkin fit --intervals {input.intervals:q} --interval {wildcards.interval} --frames {params.frames} --graphs {params.graphs:q} --params {params.cfg:q} --similarity {params.similarity:q} --output {output:q} 2> {log:q}"


rule cluster:
    input:
        "results/fit/{dataset}/{interval}.fit.npz",
    output:
        "results/kin/{dataset}/{interval}.kin.json",
    log:
        "logs/kin/{dataset}/{interval}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("cluster", "interval"),
        runtime=get_runtime("cluster", "interval"),
    group:
        "intervals"
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/kin/{dataset}/{interval}.tsv"
    params:
        cfg=get_cli_params("cluster"),
    shell:
        "reebkin cluster --fit {input:q} --params {params.cfg:q} --output {output:q} 2> {log:q}"


rule integrate:
    input:
        kin=get_interval_outputs("kin", "kin", "json"),
        fits=get_interval_outputs("fit", "fit", "npz"),
        dataset=get_manifest_input,
    output:
        structure="results/{dataset}/kinematic_structure.json",
        joints="results/{dataset}/joints.parquet",
        bvh="results/{dataset}/skeleton.bvh",
    log:
        "logs/integrate/{dataset}.log",
    threads: FIT_THREADS
    resources:
        mem_mb=get_mem_mb("integrate", "dataset"),
        runtime=get_runtime("integrate", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/integrate/{dataset}.tsv"
    params:
        frames=get_all_frames,
        graphs=get_frame_pattern("reeb", "reeb", "json"),
        hulls=get_frame_pattern("hull", "hull", "npz"),
        silhouettes=get_silhouettes_pattern_args,
        fps=get_fps,
        studio=get_studio_args,
        cfg=get_cli_params("integrate"),
    shell:
        "reebkin integrate --kin {input.kin:q} --fits {input.fits:q} --graphs {params.graphs:q} --hulls {params.hulls:q} {params.silhouettes} --frames {params.frames} --workers {threads} --fps {params.fps} {params.studio} --params {params.cfg:q} --structure {output.structure:q} --joints {output.joints:q} --bvh {output.bvh:q} 2> {log:q}"


rule segments:
    input:
        fit="results/fit/{dataset}/{interval}.fit.npz",
        kin="results/kin/{dataset}/{interval}.kin.json",
    output:
        report("results/figures/{dataset}/segments/{interval}.segments.png", caption="../report/segments.rst", category="Structures", subcategory="{dataset}"),
    log:
        "logs/figures/{dataset}/segments/{interval}.log",
    benchmark:
        "results/benchmarks/segments/{dataset}/{interval}.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("segments", "interval"),
        runtime=get_runtime("segments", "interval"),
    group:
        "intervals"
    conda:
        "../envs/reebkin.yaml"
    params:
        cfg=get_cli_params("segments"),
    shell:
        "reebkin segments --fit {input.fit:q} --kin {input.kin:q} --params {params.cfg:q} --output {output:q} 2> {log:q}"
