# fowt: the tiny pipeline run of the tests (tests/test_pipeline.py) and CI.
#   snakemake -c2 --configfile config/ci.yaml
# Merged on top of config/config.yaml: only what differs is listed.
n_trials: 4
block_size: 2
run:
  duration_s: 60.0
  spin_up_s: 10.0
  dt_s: 0.05
  output_dt_s: 0.5
analysis:
  bands:
    percentiles: [12.5, 37.5, 50.0, 62.5, 87.5]
  distributions:
    bins: 10
    stride: 4
  steady:
    duration_s: 60.0
    window_s: 30.0
  kd_sweep:
    kd_min: 0.1
    kd_max: 0.3
    kd_count: 3
    duration_s: 20.0
