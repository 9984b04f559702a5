checkpoint synth:
    input:
        get_motion_file,
    output:
        directory("resources/datasets/{dataset}"),
    log:
        "logs/synth/{dataset}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("synth", "dataset"),
        runtime=get_runtime("synth", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/synth/{dataset}.tsv"
    params:
        source=lambda wildcards: json.dumps(get_source(wildcards.dataset), sort_keys=True),
        cfg=get_cli_params("synth"),
        seed=config["seed"],
    shell:
        "reebkin synth --name {wildcards.dataset} --source {params.source:q} --params {params.cfg:q} --seed {params.seed} --out {output:q} 2> {log:q}"
