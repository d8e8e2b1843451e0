# Snakemake profile for SLURM clusters (snakemake-executor-plugin-slurm, the `cluster` extra).
# `./dev cluster [snakemake options]` runs the study with it, in the two planning passes that keep
# the grouping below (docs/cluster.md, which also lists every setting).
#
# Simulation blocks are grouped: `group-components: sim=10` packs 10 blocks (10,000 trials at the
# default block_size of 1,000) into one SLURM job, which runs them side by side on 10 cores;
# `--config block_size=250` makes that 2,500 trials per job (docs/cluster.md).
# The light stages (seeds, spec, rotor-table copy, catalog, and the per-event gathers) run on the
# submitting host (`localrules:` in the Snakefile).
executor: slurm
jobs: 50                        # SLURM jobs in the queue at once
latency-wait: 60                # shared filesystems can be slow to show new files
retries: 1                      # a block is atomic: re-running a failed one is always safe
keep-going: true                # one failed block does not stop the others
printshellcmds: false
show-failed-logs: true
rerun-incomplete: true

default-resources:
  runtime: 30                   # minutes
  mem_mb: 2000
  cpus_per_task: 1
  # slurm_account: <account>     # set these here: a --default-resources on the command line
  # slurm_partition: <partition>  # replaces this whole list (docs/cluster.md)

set-threads:
  simulate_block: 1             # one core per block; parallelism comes from the group

set-resources:
  simulate_block:
    mem_mb: 1500                # one 1,000-trial block of the default study needs ~1.2 GB
    runtime: 60
  reductions:
    mem_mb: 4000                # the one pass keeps the pooled samples and extremes: 0.7 GB at 10,000 trials
  kd_sweep:
    runtime: 60

groups:
  simulate_block: sim
group-components:
  sim: 10
