# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm >= 2). Use from the repository:
#   pip install snakemake-executor-plugin-slurm
#   snakemake --profile profiles/slurm
# Adapt slurm_partition (and slurm_account, if your cluster needs one) below. See README.md here.
executor: slurm
jobs: 50                      # jobs queued at once
latency-wait: 60              # [s] shared-filesystem delay before outputs are checked
retries: 1                    # resubmit a failed job once (node failures)
rerun-incomplete: true
printshellcmds: true
keep-going: true              # one failing experiment does not stop the others

default-resources:
  slurm_partition: "main"     # EDIT: your cluster's partition
  # slurm_account: "myproject"  # EDIT: if jobs must be charged to an account
  runtime: 30                 # [min] every rule except those below
  mem_mb: 2000
  cpus_per_task: 1

# simulate / sweep_run set their own runtime (bunker.pipeline.runtime_minutes: 30 s of wall time per
# simulated second plus 5 min) and mem_mb in workflow/rules; raise them here when a cluster is slower.
set-resources:
  rerun_recording:
    mem_mb: 6000
    runtime: 30

# The simulations are single-threaded (params/solver/*.yaml: threads: 1).
set-threads:
  simulate: 1
  sweep_run: 1
