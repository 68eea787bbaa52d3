# snakemake --profile workflow/profiles/slurm sweep
# Every job becomes a SLURM job (snakemake-executor-plugin-slurm); the cluster needs a
# shared filesystem holding this folder and the .venv. Tested on a single-node cluster
# started by workflow/cluster/slurm.sh (make test-cluster).
executor: slurm
jobs: 50
latency-wait: 30
rerun-incomplete: true
printshellcmds: false
# no accounting storage on a small cluster: sacct would wait forever, squeue is enough
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 1
default-resources:
  runtime: 15          # minutes
  mem_mb: 1000
  cpus_per_task: 1
set-resources:
  design:              # one system's embeddings, syntheses, certificates and observer
    runtime: 30
    mem_mb: 2000
  incremental_gain_pairs:
    runtime: 60
  sweep_chunk:
    runtime: 60
# the aggregating and target rules are light: run them on the submitting host
local-cores: 1
