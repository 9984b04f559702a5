# Per-frame shape structure (paper steps 1-3): silhouettes per camera, then hull, mesh and
# Reeb graph per chunk of frames. Each job writes one file per frame and a manifest listing them.


rule silhouettes:
    input:
        get_silhouettes_inputs,
        checked="results/check/{dataset}/check.tsv",
    output:
        "results/silhouettes/{dataset}/{camera}.silhouettes.tsv",
    log:
        "logs/silhouettes/{dataset}/{camera}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("silhouettes", "dataset"),
        runtime=get_runtime("silhouettes", "dataset"),
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/silhouettes/{dataset}/{camera}.tsv"
    params:
        studio=get_studio_args,
        frames=get_all_frames,
        pattern=lambda wildcards: f"results/silhouettes/{wildcards.dataset}/{wildcards.camera}/{{frame}}.png",
        cfg=get_cli_params("silhouettes"),
    shell:
        "reebkin silhouettes {params.studio} --camera {wildcards.camera:q} --frames {params.frames} --params {params.cfg:q} --output {params.pattern:q} --manifest {output:q} 2> {log:q}"


rule hull:
    input:
        get_hull_inputs,
        checked="results/check/{dataset}/check.tsv",
    output:
        "results/hull/{dataset}/{chunk}.hull.tsv",
    log:
        "logs/hull/{dataset}/{chunk}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("hull", "chunk"),
        runtime=get_runtime("hull", "chunk"),
    group:
        "frames"
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/hull/{dataset}/{chunk}.tsv"
    params:
        studio=get_studio_args,
        frames=get_chunk_frames,
        silhouettes=get_silhouettes_pattern_args,
        pattern=get_frame_pattern("hull", "hull", "npz"),
        cfg=get_cli_params("hull"),
    shell:
        "reebkin hull {params.studio} {params.silhouettes} --frames {params.frames} --params {params.cfg:q} --output {params.pattern:q} --manifest {output:q} 2> {log:q}"


rule mesh:
    input:
        get_mesh_inputs,
        checked="results/check/{dataset}/check.tsv",
        # A job run on its own (a cluster job) resolves the frames of its chunk from the dataset, so
        # the synth checkpoint's output (or the studio's manifest) must be an input there too.
        dataset=get_manifest_input,
    output:
        "results/mesh/{dataset}/{chunk}.mesh.tsv",
    log:
        "logs/mesh/{dataset}/{chunk}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("mesh", "chunk"),
        runtime=get_runtime("mesh", "chunk"),
    group:
        "frames"
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/mesh/{dataset}/{chunk}.tsv"
    params:
        frames=get_chunk_frames,
        source=get_mesh_source_args,
        pattern=get_frame_pattern("mesh", "mesh", "ply"),
        cfg=get_cli_params("mesh"),
    shell:
        "reebkin mesh {params.source} --frames {params.frames} --params {params.cfg:q} --output {params.pattern:q} --manifest {output:q} 2> {log:q}"


rule reeb:
    input:
        "results/mesh/{dataset}/{chunk}.mesh.tsv",
        # A job run on its own (a cluster job) resolves the frames of its chunk from the dataset, so
        # the synth checkpoint's output (or the studio's manifest) must be an input there too.
        dataset=get_manifest_input,
    output:
        "results/reeb/{dataset}/{chunk}.reeb.tsv",
    log:
        "logs/reeb/{dataset}/{chunk}.log",
    threads: JOB_THREADS
    resources:
        mem_mb=get_mem_mb("reeb", "chunk"),
        runtime=get_runtime("reeb", "chunk"),
    group:
        "frames"
    conda:
        "../envs/reebkin.yaml"
    benchmark:
        "results/benchmarks/reeb/{dataset}/{chunk}.tsv"
    params:
        frames=get_chunk_frames,
        meshes=get_frame_pattern("mesh", "mesh", "ply"),
        mu=get_frame_pattern("reeb", "mu", "npy"),
        pattern=get_frame_pattern("reeb", "reeb", "json"),
        geodesic=get_cli_params("geodesic"),
        cfg=get_cli_params("reeb"),
    shell:
        "reebkin reeb --mesh {params.meshes:q} --frames {params.frames} --geodesic {params.geodesic:q} --params {params.cfg:q} --mu {params.mu:q} --output {params.pattern:q} --manifest {output:q} 2> {log:q}"
