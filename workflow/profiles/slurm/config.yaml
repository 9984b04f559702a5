# A SLURM cluster through snakemake-executor-plugin-slurm (installed by `pip install -e ".[cluster]"`
# or environment.yml). On a login node, in a working directory on the shared file system:
#   .venv/bin/snakemake --workflow-profile workflow/profiles/slurm
# Snakemake stays on the login node, runs the local rules (tables, indices) itself and submits
# every other job with sbatch, sized by the rule's threads, mem_mb and runtime (JOB_SIZES in
# workflow/rules/common.smk). What a site changes is marked SITE below; README.md, "Cluster".
executor: slurm
# Jobs queued or running at once.
jobs: 100
# Outputs appear on the shared file system some seconds after a job ends on its node.
latency-wait: 60
rerun-incomplete: true
show-failed-logs: true
# A job killed for memory or time comes back once with twice the memory and wall time (the sizes
# are functions of the attempt).
retries: 1
# One cluster job per chain of jobs: a chunk's hull, mesh and Reeb graph one after the other
# ("frames", each chunk of execution.frames_per_job frames) and an interval's fit, clustering and
# picture ("intervals"), each on one core. SITE: on nodes with many cores, independent jobs can
# share a job too (--groups silhouettes=cameras --group-components cameras=5), a bundle of k
# asking for k cores.
default-resources:
  # SITE: the partition and account to charge; leave out what the site does not need.
  # slurm_partition: "<partition>"
  # slurm_account: "<account>"
  mem_mb: 1000
  runtime: 15
# SITE, the software: by default every job runs the Snakemake and reebkin of the virtual
# environment Snakemake was started from (.venv of the checkout, on the shared file system).
# For the conda route, where every rule gets workflow/envs/reebkin.yaml, uncomment:
# software-deployment-method: conda
