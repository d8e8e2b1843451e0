# fowt: the full study (the default config of `snakemake -c2`).
#
# 10,000 stochastic trials of the paper's model: 2000 s each with the first 500 s discarded,
# RK4 at dt = 0.05 s, output every 0.5 s (3001 samples), 20 m/s mean hub wind with IEC class B
# normal turbulence. Variants: config/quick.yaml (a demo in about a minute) and config/ci.yaml
# (the tiny run of the tests); pass them with --configfile, they are merged on top of this file.
# Every key is checked (workflow/schemas/config.schema.yaml and fowt.config) before any job runs.
# What re-runs when you change a key: docs/pipeline.md.

# Trials 0 .. n_trials-1, simulated in blocks of block_size (one job and one Zarr chunk each).
n_trials: 10000
block_size: 250
# Root of the SeedSequence: trial i's wind and wave streams depend on (seed_root, i) alone.
seed_root: 2024

# Physics: a preset (paper | corrected) and individual settings on top of it (docs/physics.md),
# e.g. {nearest_lookup: false, wave_components: 800}.
preset: paper
physics_overrides: {}
# seedsequence (default) or numpy-legacy (the authors' np.random.seed(s); rand(N) phases, Q14).
wave_phases: seedsequence
# null = the bundled ROSCO NREL-5MW table; or the path of a .txt (ROSCO) / .nc (AeroDyn) table,
# relative to the working directory. Its content (SHA-256) is part of the simulation hash.
rotor_table: null

environment:
  mean_wind_mps: 20.0
  wind_model: IECVKM          # IECVKM (von Karman) | IECKAI (Kaimal)
  turbulence_class: B         # IEC normal turbulence model class A | B | C
  hub_height_m: 90.0
  wave_reference_wind_mps: null   # U_19.5 of the wave spectrum; null = the mean hub wind

run:
  duration_s: 2000.0
  spin_up_s: 500.0
  dt_s: 0.05
  output_dt_s: 0.5

# Numba threads per simulation job; `snakemake -cN` runs N / threads blocks at once.
threads: 1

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
