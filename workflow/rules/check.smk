# Pre-flight check of a dataset's directory (after synthesis, for a synthetic one): the first
# stage rules take its report as input, so nothing runs on a studio that cannot succeed.


rule check:
    input:
        get_check_inputs,
    output:
        "results/check/{dataset}/check.tsv",
    log:
        "logs/check/{dataset}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("check", "dataset"),
        runtime=get_runtime("check", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/check/{dataset}.tsv"
    params:
        studio=get_studio_args,
        frames=get_all_frames,
        hull=get_check_params,
    shell:
        "reebkin check {params.studio} --frames {params.frames} --hull {params.hull:q} --report {output:q} 2> {log:q}"
