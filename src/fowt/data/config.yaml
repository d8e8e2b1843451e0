# fowt: the full study (the default config of `snakemake -c2`).
#
# 10,000 stochastic trials of the paper's model: 2000 s each with the first 500 s discarded,
# RK4 at dt = 0.05 s, output every 0.5 s (3001 samples), 20 m/s mean hub wind with IEC class B
# normal turbulence. Variants: config/quick.yaml (a demo in about a minute) and config/ci.yaml
# (the tiny run of the tests); pass them with --configfile, they are merged on top of this file.
# Every key is checked (the study model fowt.pipeline.study; its generated JSON schema is
# src/fowt/data/config.schema.yaml) before any job runs.
# What re-runs when you change a key: docs/pipeline.md.

# Trials 0 .. n_trials-1, simulated in blocks of block_size (one job and one block store each),
# stored in Zarr chunks of chunk_size trials (a divisor of block_size; null: one chunk per block).
# A job writes each chunk as soon as it is simulated, so chunk_size, not block_size, bounds its
# memory; large blocks spread the job's start-up over more trials (four blocks keep two cores busy
# to the end). Each chunk spans time_chunk output samples: the reductions (bands, distributions,
# extremes, heave-pitch) read the ensemble once, one such range of every trial at a time. None of
# these is hashed: trial i is the same whatever the layout.
n_trials: 10000
block_size: 2500
chunk_size: 250
time_chunk: 256
# Root of the SeedSequence: trial i's wind and wave streams depend on (seed_root, i) alone.
seed_root: 2024

# Physics: a preset (paper | corrected) and individual settings on top of it (docs/physics.md),
# e.g. {nearest_lookup: false, wave_components: 800}.
preset: paper
physics_overrides: {}
# seedsequence (default) or numpy-legacy (the authors' np.random.seed(s); rand(N) phases, Q14).
wave_phases: seedsequence
# C_p/C_t table: aerodyn (bundled: the authors' AeroDyn table, what the paper used), rosco
# (bundled: ROSCO's coarser NREL-5MW table), or the path of a .txt (ROSCO) / .nc (AeroDyn) table
# relative to the working directory. Its content (SHA-256) is part of the simulation hash.
rotor_table: aerodyn

environment:
  mean_wind_mps: 20.0
  wind_model: IECVKM          # IECVKM (von Karman) | IECKAI (Kaimal)
  turbulence_class: B         # IEC normal turbulence model class A | B | C
  hub_height_m: 90.0
  wave_reference_wind_mps: null   # U_19.5 of the wave spectrum; null = the mean hub wind
  significant_wave_height_m: null # Hs of a JONSWAP sea state instead (HydroDyn WaveHs), with peak_period_s
  peak_period_s: null             # Tp (HydroDyn WaveTp)
  peak_enhancement: null          # gamma 1..7 (WavePkShp); null = IEC 61400-3-1 value from Tp/sqrt(Hs)

run:
  duration_s: 2000.0
  spin_up_s: 500.0
  dt_s: 0.05
  output_dt_s: 0.5

# Numba threads per simulation job; `snakemake -cN` runs N / threads blocks at once.
threads: 1
# A trial whose trajectory leaves the model's envelope (e.g. a rotor driven backwards): stop the
# job with an error naming it, or exclude it (values NaN, trial and reason recorded in the store,
# left out of every statistic, the count in the logs). Not hashed (docs/pipeline.md).
diverged_trials: stop
# A study starts in a results/ that holds only fowt's own files; with files fowt did not write there
# (which a run may replace or delete) it is refused, naming a few, unless this is true
# (or --config allow_foreign_results=true). Not hashed (docs/pipeline.md).
allow_foreign_results: false

# Analyses: changing these re-runs only the analysis that uses them, never a simulation.
analysis:
  bands:
    percentiles: [1.0, 5.0, 12.5, 37.5, 50.0, 62.5, 87.5, 95.0, 99.0]   # the authors' five plus the tails
  distributions:
    bins: 100
    stride: 20                # pooled states every 20th sample (10 s)
  steady:                     # constant wind, still water; means over the last 500 s
    duration_s: 3000.0
    window_s: 500.0
  kd_sweep:                   # np.linspace(kd_min, kd_max, kd_count), one run each
    kd_min: 0.02
    kd_max: 1.0
    kd_count: 200
    duration_s: 300.0
  # The rare-event analyses (docs/events.md). Event figures draw the 12.5-87.5 % and 37.5-62.5 %
  # bands and the median of analysis.bands: keep those five percentiles in its list.
  extremes:                   # per-trial max/min of every variable, co-occurrence, GEV fits
    variables: [surge, heave, pitch]   # GEV fit and figure of their maxima and minima
    n_boot: 200               # bootstrap refits per fit (0 = no confidence intervals)
    seed: 0                   # of the bootstrap resampling
    return_periods: [10, 100, 1000, 10000]   # "once in N trials" return levels
    confidence: 0.95
  heave_pitch:                # binned scatter both ways (Pearson r) and conditional PDFs
    bins: 100
    stride: 20                # pooled states every 20th sample (10 s), as the authors did
    pdf_bins: 100
    pdf_mode: trial           # PDFs at each trial's max / min (or: threshold, beyond the tail quantiles)
    tail: 0.01                # (pdf_mode threshold only)
  events:                     # flagged events: a checkpoint; at most top_k per category
    top_k: 5
    criteria:                 # fowt.events.EventCriteria; each default and its reason: docs/events.md §3.3
      envelope_window_s: 50.0           # centred moving-RMS window of the envelopes (s)
      normal_quantile: 0.9              # pooled envelope quantile above which a channel is "elevated"
      anomaly_quantile: 0.99            # ... that an anomaly must reach somewhere in its region
      merge_gap_s: 30.0                 # elevated runs closer than this are one region (s)
      platform_variables: [pitch, pitch_rate, heave]                # short / long-correlated
      pitch_variables: [pitch, pitch_rate, pitch_acceleration]      # quiet pitch
      short_max_duration_s: 200.0       # short-correlated: back to normal within this (s)
      long_min_duration_s: 500.0        # long-correlated: elevated at least this long (s)
      rotor_drop_fraction: 0.1          # rotor collapse: at least 10 % below its median
      wind_drop_window_s: 30.0          # "sudden" wind drop: within this (s) ...
      wind_drop_sigma: 4.0              # ... by at least this many wind standard deviations
      wind_drop_lookback_s: 60.0        # drop and blade pitch looked for this long before the collapse (s)
      wind_drop_response_s: 120.0       # surge response looked for this long after it (s)
      blade_pitch_tolerance_deg: 0.5    # "at its lower limit": within this of the lowest blade pitch (deg)
      wind_drop_surge_quantile: 0.99    # wind-drop events: the surge excursion's pooled quantile
      surge_quantile: 0.9999            # wave-surge events: surge or surge-rate excursion's quantile
      wave_quantile: 0.99               # ... with large waves (|elevation| quantile) ...
      wave_context_s: 30.0              # ... within this of the excursion (s)
      quiet_min_duration_s: 300.0       # quiet pitch: pitch-elevated at least this long (s) ...
      quiet_input_quantile: 0.99        # ... while wind and wave envelopes stay below this quantile ...
      quiet_wave_quantile: 0.999        # ... and |wave elevation| below this one
      stats_stride: 10                  # pooled statistics from every 10th sample (5 s)
  spectra:                    # calm- versus anomalous-window |FFT| of wind and waves, per event
    categories: [wind_drop_surge, wave_surge, short_correlated, long_correlated, quiet_pitch]
    max_frequency_hz: 1.0     # stored up to this frequency (figures: the paper's 0.001-0.2 Hz)
  reruns:                     # controlled re-runs and the wind-versus-wave attribution (docs/events.md §5)
    realizations: 32          # R members per random family (same wind / new waves, same waves / new wind)
    categories: [long_correlated, quiet_pitch]   # the paper re-ran its long and quiet-pitch events
    population_trials: 200    # trials sampled for the ensemble's attribution, each re-run twice
    attribution:              # fowt.analysis.criteria.AttributionRule
      envelope_window_s: 50.0           # moving-RMS window of the envelope measures (s)
      context_s: 100.0                  # series compared over the window widened by this (s)
      confidence: 0.95                  # level of the bootstrap intervals
      n_bootstrap: 2000                 # bootstrap resamples
      bootstrap_seed: 0                 # seed of the resampling
  loads:                      # damage-equivalent loads per trial (rainflow counting), their distribution
    channels: [tendon_tension]          # tendon_tension: the mean axial tension per tendon (MODEL.md §3.2)
    wohler_exponent: 4.0                # Wöhler (S-N) exponent m
    reference_cycles: 1500.0            # DEL over this many cycles: 1 Hz over a 1500 s trial
    bins: 40                            # histogram of the per-trial DELs
    n_boot: 200                         # bootstrap refits of their GEV fit
    return_periods: [10, 100, 1000, 10000]   # "once in N trials" return levels
  tails:                      # probabilities down to 1e-6 per trial by subset simulation (docs/tails.md)
    enabled: false            # off: at these settings each score costs about 28,000 trials (35 min on 2 cores)
    scores: [max_surge, absmax_pitch]   # <max|min|absmax>_<variable>, e.g. max_tendon_tension, min_heave
    target_probability: 1.0e-6          # the level one trial in a million exceeds (50 years of 1500 s records)
    p0: 0.1                   # conditional probability of each level (1/k)
    n_per_level: 1280         # samples per level: 128 chains of 10 (two full kernel calls per step)
    runs: 4                   # independent runs, combined; their spread checks the stated CoV
    seed: 0
    attribution_probabilities: [1.0e-4, 1.0e-6]   # tail levels re-run with their wind kept, and their waves kept
    attribution_samples: 16   # conditional samples per tail level
    attribution_realizations: 16   # R re-runs of each sample per kept input

# Several studies in one workflow (docs/studies.md): name -> what differs from the settings above
# (preset, physics_overrides, environment, rotor_table; the trials, seeds, time grid and analyses
# are shared, so trial i of every study draws the same wind and wave streams). Each study gets
# results/<name>/; the comparison goes to results/comparison/. Empty: the one study of this file,
# in results/. config/compare.yaml runs the paper and corrected presets side by side.
studies: {}
comparison:                   # each study against the baseline (docs/comparison.md)
  baseline: null              # default: the first study
  findings: [bands, extremes, heave_pitch, events, attribution, loads]
  study_products: true        # every study's full set of products, or (false) only what the comparison reads
  n_boot: 200                 # paired bootstrap resamples of the trials
  confidence: 0.95
  tolerance: 0.1              # a finding survives a change within 10 % (or an interval holding 0)
  seed: 0
# A design-load-case sweep (docs/studies.md), expanded into studies named u<speed>_<class>_<sea>:
# e.g. {mean_wind_mps: [12, 18, 24], turbulence_class: [A, B],
#       sea_states: {calm: {significant_wave_height_m: 2.0, peak_period_s: 8.0}}}. null: none.
grid: null
