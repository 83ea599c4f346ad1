# Snakemake 7 profile for a Slurm cluster: each case is one batch job (`sbatch`), the cohort
# table and the check run where snakemake runs. Use it with
#   snakemake --snakefile workflows/Snakefile --profile workflows/profiles/slurm --config ...
# medspring and the case files must be on a file system the nodes share. Snakemake 7.21's
# own Slurm executor does the same with `slurm: true` in place of `cluster:` (and
# `default-resources` naming `slurm_partition` where the cluster wants one).
cluster: "mkdir -p slurm-logs && sbatch --job-name=medspring-{rule} --cpus-per-task={threads} --mem={resources.mem_mb} --time={resources.runtime} --output=slurm-logs/%x-%j.out"
cluster-cancel: scancel
jobs: 100
latency-wait: 60
keep-going: true
printshellcmds: true
rerun-incomplete: true
default-resources:
  - mem_mb=4000
  - runtime=60
