# fowt: the tails validation study (docs/tails.md).
#   snakemake -c2 --configfile config/tails.yaml
# Merged on top of config/config.yaml: the study's physics and trials of 1500 s, 100,000
# brute-force trials, and the tails stage on with ten independent subset-simulation runs per score,
# so that their spread checks the CoV each run states. The full pipeline run stores all 100,000
# trajectories (14 GB); docs/tails.md's validation ran the same trials with
# benchmarks/bench_tails_bruteforce.py, which keeps only their per-trial extremes, and the same
# subset simulations with `fowt tails` (absmax_pitch to 1e-5), and benchmarks/tails_validation.py
# writes the docs' tables from both.
n_trials: 100000
analysis:
  tails:
    enabled: true
    scores: [max_surge, absmax_pitch]
    n_per_level: 320          # 32 chains of 10 per run: ten runs fill five kernel calls per step
    runs: 10
    seed: 2024
