# Tables gathered across datasets, sweep points and jobs, for the Snakemake report.


rule timing:
    input:
        lambda wildcards: get_dataset_outputs(),
    output:
        report("results/tables/timing.tsv", caption="../report/timing.rst", category="Run"),
    log:
        "logs/tables/timing.log",
    conda:
        "../envs/reebkin.yaml"
    shell:
        "reebkin gather timing --root results/benchmarks --output {output:q} 2> {log:q}"


rule configuration:
    output:
        report("results/tables/config.yaml", caption="../report/config.rst", category="Run"),
    log:
        "logs/tables/config.log",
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
    conda:
        "../envs/reebkin.yaml"
    params:
        labels=lambda wildcards: get_quality_labels(),
    shell:
        "reebkin gather datasets --inputs {input:q} --labels {params.labels:q} --output {output:q} 2> {log:q}"
