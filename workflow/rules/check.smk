# Pre-flight check of a dataset's directory (after synthesis for a synthetic one): the first
# stage rules take its report as input, so nothing runs on a studio that cannot succeed.


rule check:
    input:
        lambda wildcards: get_dataset_dir(wildcards.dataset),
    output:
        "results/check/{dataset}/check.tsv",
    log:
        "logs/check/{dataset}.log",
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/check/{dataset}.tsv"
    params:
        hull=get_cli_params("hull"),
    shell:
        "reebkin check {input:q} --hull {params.hull:q} --report {output:q} 2> {log:q}"
