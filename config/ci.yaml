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
  extremes:
    n_boot: 10                # 4 trials are too few for a GEV fit: the table says so (a note per fit)
  heave_pitch:
    bins: 10
    stride: 4
    pdf_bins: 10
  events:
    top_k: 2
    # Loosened to the 50 s records, so that the tiny run flags events (wave surge, short- and
    # long-correlated) and exercises the spectra (including a skipped one) and the re-runs.
    criteria:
      envelope_window_s: 5.0
      normal_quantile: 0.7
      anomaly_quantile: 0.9
      merge_gap_s: 2.0
      short_max_duration_s: 8.0
      long_min_duration_s: 10.0
      wind_drop_window_s: 5.0
      wind_drop_lookback_s: 5.0
      wind_drop_response_s: 10.0
      surge_quantile: 0.99
      wave_quantile: 0.9
      wave_context_s: 5.0
      quiet_min_duration_s: 8.0
      quiet_input_quantile: 0.999
      quiet_wave_quantile: 0.9999
      stats_stride: 1
  reruns:
    realizations: 3
    population_trials: 4
    attribution:
      envelope_window_s: 5.0
      context_s: 5.0
      n_bootstrap: 50
  tails:                      # a tiny subset simulation end to end: 2 runs of 16 samples to 1e-3
    enabled: true
    scores: [max_surge]
    target_probability: 1.0e-3
    p0: 0.25
    n_per_level: 16
    runs: 2
    attribution_probabilities: [1.0e-2, 1.0e-3]
    attribution_samples: 2
    attribution_realizations: 2
