# Tables gathered across datasets, sweep points and jobs, for the Snakemake report.


# Gathering a table or an index takes a second: on a cluster these run where Snakemake runs (the
# login node), not as jobs of their own in the queue.
localrules:
    all,
    timing,
    configuration,
    datasets_table,
    sweep_table,
    picture_index,
    segments_index,
    dropped_cameras_table,
    quality_table,
    dropped_cameras_table,
    quality_table,


rule timing:
    input:
        lambda wildcards: get_dataset_outputs(),
    output:
        report("results/tables/timing.tsv", caption="../report/timing.rst", category="Run"),
    log:
        "logs/tables/timing.log",
    benchmark:
        "results/benchmarks/tables/timing.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    shell:
        "reebkin gather timing --root results/benchmarks --output {output:q} 2> {log:q}"


rule configuration:
    output:
        report("results/tables/config.yaml", caption="../report/config.rst", category="Run"),
    log:
        "logs/tables/config.log",
    benchmark:
        "results/benchmarks/tables/config.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    params:
        value=json.dumps(config, sort_keys=True),
    shell:
        "reebkin gather config --value {params.value:q} --output {output:q} 2> {log:q}"


rule datasets_table:
    input:
        lambda wildcards: get_evaluated_summaries(),
    output:
        report("results/tables/datasets.tsv", caption="../report/datasets.rst", category="Evaluation"),
    log:
        "logs/tables/datasets.log",
    benchmark:
        "results/benchmarks/tables/datasets.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    params:
        labels=lambda wildcards: get_evaluated_labels(),
    shell:
        "reebkin gather datasets --inputs {input:q} --labels {params.labels:q} --output {output:q} 2> {log:q}"


rule dropped_cameras_table:
    input:
        lambda wildcards: get_hull_manifests()[0],
    output:
        report("results/tables/dropped_cameras.tsv", caption="../report/dropped_cameras.rst", category="Run"),
    log:
        "logs/tables/dropped_cameras.log",
    benchmark:
        "results/benchmarks/tables/dropped_cameras.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    params:
        labels=lambda wildcards: get_hull_manifests()[1],
    shell:
        "reebkin gather dropped --inputs {input:q} --labels {params.labels:q} --output {output:q} 2> {log:q}"


rule sweep_table:
    input:
        lambda wildcards: get_sweep_summaries(wildcards.sweep),
    output:
        table=report("results/sweeps/{sweep}.tsv", caption="../report/sweep.rst", category="Sweeps"),
        plot=report("results/sweeps/{sweep}.png", caption="../report/sweep.rst", category="Sweeps"),
    log:
        "logs/sweeps/{sweep}.log",
    benchmark:
        "results/benchmarks/sweeps/{sweep}.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    params:
        labels=lambda wildcards: get_sweep_labels(wildcards.sweep),
        table=lambda wildcards: f"config/sweeps/{wildcards.sweep}.tsv",
    shell:
        "reebkin gather sweep --inputs {input:q} --labels {params.labels:q} --sweep-table {params.table:q} --plot {output.plot:q} --output {output.table:q} 2> {log:q}"


rule picture_index:
    input:
        get_picture_outputs,
    output:
        "results/figures/{dataset}/reeb.index.tsv",
    log:
        "logs/figures/{dataset}/reeb.index.log",
    benchmark:
        "results/benchmarks/indices/{dataset}/reeb.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    shell:
        "reebkin gather index --inputs {input:q} --output {output:q} 2> {log:q}"


rule segments_index:
    input:
        get_segment_pictures,
    output:
        "results/figures/{dataset}/segments.index.tsv",
    log:
        "logs/figures/{dataset}/segments.index.log",
    benchmark:
        "results/benchmarks/indices/{dataset}/segments.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    shell:
        "reebkin gather index --inputs {input:q} --output {output:q} 2> {log:q}"


rule quality_table:
    input:
        lambda wildcards: get_quality_summaries(),
    output:
        report("results/tables/quality.tsv", caption="../report/quality.rst", category="Evaluation"),
    log:
        "logs/tables/quality.log",
    benchmark:
        "results/benchmarks/tables/quality.tsv"
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("gather", "none"),
        runtime=get_runtime("gather", "none"),
    conda:
        "../envs/reebkin.yaml"
    params:
        labels=lambda wildcards: get_quality_labels(),
    shell:
        "reebkin gather datasets --inputs {input:q} --labels {params.labels:q} --output {output:q} 2> {log:q}"
