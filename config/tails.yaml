# fowt: the tails validation study (docs/tails.md).
#   snakemake -c2 --configfile config/tails.yaml
# Merged on top of config/config.yaml: the study's physics and trials of 1500 s, 100,000
# brute-force trials, and the tails stage on with ten independent subset-simulation runs per score,
# so that their spread checks the CoV each run states. benchmarks/bench_tails_bruteforce.py runs
# the same 100,000 trials keeping only their per-trial extremes, and benchmarks/tails_validation.py
# writes the docs' table from both.
n_trials: 100000
analysis:
  tails:
    enabled: true
    scores: [max_surge, absmax_pitch]
    n_per_level: 320          # 32 chains of 10 per run: ten runs fill five kernel calls per step
    runs: 10
    seed: 2024
