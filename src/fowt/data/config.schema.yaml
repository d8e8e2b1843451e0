$schema: "https://json-schema.org/draft/2020-12/schema"
$id: "https://github.com/fowt/fowt/workflow/schemas/config.schema.yaml"
title: fowt study configuration
description: >
  The configuration of `snakemake` runs of the fowt pipeline (config/config.yaml and its variants).
  fowt.config applies this schema and then the consistency checks that a schema cannot express
  (e.g. the spin-up must be shorter than the run). Every key is listed here; unknown keys are errors.
type: object
additionalProperties: false
required: [n_trials, block_size, seed_root, preset, environment, run, analysis]
properties:
  n_trials:
    description: Number of stochastic trials (trajectories), trials 0 .. n_trials-1.
    type: integer
    minimum: 1
    maximum: 1000000
  block_size:
    description: Trials per simulation job and per Zarr chunk along `trial`; block k holds trials k*B .. (k+1)*B-1.
    type: integer
    minimum: 1
    maximum: 1000000
  seed_root:
    description: Root of the SeedSequence; trial i's streams depend on (seed_root, i) alone.
    type: integer
    minimum: 0
  preset:
    description: Physics preset.
    enum: [paper, corrected]
  physics_overrides:
    description: Individual physics settings on top of the preset (see docs/physics.md).
    type: [object, "null"]
    additionalProperties: false
    properties:
      double_drag: {type: boolean}
      parallel_drag_sign: {type: boolean}
      buoyancy_lever_arm: {type: boolean}
      waves_against_wind: {type: boolean}
      wave_vertical_sign: {type: boolean}
      truncated_wave_band: {type: boolean}
      incremental_pid: {type: boolean}
      nearest_lookup: {type: boolean}
      tension_diagnostic: {type: boolean}
      pitch_acceleration_per_sample: {type: boolean}
      wave_gravity_9_81: {type: boolean}
      still_water_kinematics_depth: {type: boolean}
      signed_rotor_powers: {type: boolean}
      no_axial_wave_inertia: {type: boolean}
      generator_torque_nm: {type: number}
      derivative_gain: {type: number}
      initial_blade_pitch_rad: {type: number}
      fixed_blade_pitch_rad: {type: [number, "null"]}
      wave_components: {type: integer, minimum: 2, maximum: 20000}
      wave_spectrum: {enum: [pierson-moskowitz, jonswap]}
      jonswap_gamma: {type: number, exclusiveMinimum: 0}
      wave_band_low_fpm: {type: number, exclusiveMinimum: 0}
      wave_band_high_fpm: {type: number, exclusiveMinimum: 0}
      initial_state:
        description: "[surge, surge velocity, heave, heave velocity, pitch, pitch rate, rotor speed] in the Betti frame"
        type: array
        items: {type: number}
        minItems: 7
        maxItems: 7
  wave_phases:
    description: How wave phases are drawn; numpy-legacy reproduces the authors' published seeds (Q14).
    enum: [seedsequence, numpy-legacy]
    default: seedsequence
  rotor_table:
    description: "A bundled rotor table by name: aerodyn (the authors' AeroDyn table, the default) or rosco (ROSCO's NREL-5MW table); or the path of a .txt (ROSCO) or .nc (AeroDyn layout) table, relative to the working directory."
    type: string
    default: aerodyn
    x-allowed: "'aerodyn' or 'rosco' (bundled) or the path of a .txt or .nc rotor table"
  environment:
    type: object
    additionalProperties: false
    properties:
      mean_wind_mps: {type: number, exclusiveMinimum: 0, description: Mean hub-height wind speed (m/s).}
      wind_model: {enum: [IECVKM, IECKAI], description: IEC turbulence spectrum (von Karman or Kaimal).}
      turbulence_class: {enum: [A, B, C], description: IEC normal-turbulence class.}
      hub_height_m: {type: number, exclusiveMinimum: 0}
      wave_reference_wind_mps:
        description: U_19.5 of the wave spectrum; null = the mean hub wind (D6).
        type: [number, "null"]
        exclusiveMinimum: 0
  run:
    description: The time grid of every trial.
    type: object
    additionalProperties: false
    required: [duration_s, spin_up_s, dt_s, output_dt_s]
    properties:
      duration_s: {type: number, exclusiveMinimum: 0, description: Simulated time per trial (s).}
      spin_up_s: {type: number, minimum: 0, description: Discarded start (s); shorter than duration_s.}
      dt_s: {type: number, exclusiveMinimum: 0, description: RK4 step (s).}
      output_dt_s: {type: number, exclusiveMinimum: 0, description: Output sample interval (s), a multiple of dt_s.}
  threads:
    description: Numba threads per simulation job (Snakemake runs cores/threads jobs at once).
    type: integer
    minimum: 1
    maximum: 1024
    default: 1
  analysis:
    description: Settings of the analyses; changing them never re-runs a simulation.
    type: object
    additionalProperties: false
    required: [bands, distributions, steady, kd_sweep, extremes, heave_pitch, events, spectra, reruns]
    properties:
      bands:
        type: object
        additionalProperties: false
        required: [percentiles]
        properties:
          percentiles:
            description: Across-ensemble percentiles at each time (percent).
            type: array
            items: {type: number, minimum: 0, maximum: 100}
            minItems: 1
            uniqueItems: true
      distributions:
        type: object
        additionalProperties: false
        required: [bins, stride]
        properties:
          bins: {type: integer, minimum: 1, maximum: 100000, description: Histogram bins.}
          stride: {type: integer, minimum: 1, description: Pooled states use every stride-th output sample.}
      steady:
        description: Steady (constant wind, still water) validation runs, at the study's dt and output step.
        type: object
        additionalProperties: false
        required: [duration_s, window_s]
        properties:
          duration_s: {type: number, exclusiveMinimum: 0, description: Length of each steady run (s), nothing discarded.}
          window_s: {type: number, exclusiveMinimum: 0, description: Summaries (means, stds) over the last window_s seconds.}
      kd_sweep:
        description: Derivative-gain sweep, np.linspace(kd_min, kd_max, kd_count), one run of duration_s each.
        type: object
        additionalProperties: false
        required: [kd_min, kd_max, kd_count, duration_s]
        properties:
          kd_min: {type: number, minimum: 0}
          kd_max: {type: number, minimum: 0}
          kd_count: {type: integer, minimum: 1, maximum: 10000}
          duration_s: {type: number, exclusiveMinimum: 0}
      extremes:
        description: Per-trial maxima and minima of every variable, the co-occurrence table, and GEV fits with bootstrap intervals (fowt.extremes).
        type: object
        additionalProperties: false
        required: [variables, n_boot]
        properties:
          variables:
            description: Variables whose per-trial maxima and minima get a GEV fit and a figure.
            type: array
            items: {enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate, pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]}
            minItems: 1
            uniqueItems: true
          n_boot: {type: integer, minimum: 0, maximum: 100000, description: Bootstrap refits per GEV fit (0 = no intervals).}
          seed: {type: integer, minimum: 0, description: Seed of the bootstrap resampling.}
          return_periods:
            description: '"Once in N trials" return levels, N > 1.'
            type: array
            items: {type: number, exclusiveMinimum: 1}
            minItems: 1
            uniqueItems: true
          confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: Level of the bootstrap intervals.}
      heave_pitch:
        description: Heave-pitch binned scatter both ways, Pearson r, and conditional PDFs (fowt.heave_pitch).
        type: object
        additionalProperties: false
        required: [bins, stride]
        properties:
          bins: {type: integer, minimum: 1, maximum: 100000, description: Equal intervals of the binned variable.}
          stride: {type: integer, minimum: 1, description: Pooled samples are every stride-th output sample.}
          pdf_bins: {type: integer, minimum: 1, maximum: 100000, description: Histogram bins of the conditional PDFs (default bins).}
          pdf_mode: {enum: [trial, threshold], description: 'Extremes: each trial''s max/min (trial) or the pooled samples beyond the tail quantiles (threshold).'}
          tail: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.5, description: Tail fraction of pdf_mode threshold.}
      events:
        description: Flagged events (fowt.events; every criterion and its reason in docs/events.md). Detection is a checkpoint of the pipeline.
        type: object
        additionalProperties: false
        required: [top_k]
        properties:
          top_k: {type: integer, minimum: 1, maximum: 1000, description: At most this many events per category (the highest scores).}
          criteria:
            description: fowt.analysis.criteria.EventCriteria; unset fields keep the library defaults.
            type: object
            additionalProperties: false
            properties:
              envelope_window_s: {type: number, exclusiveMinimum: 0}
              normal_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              anomaly_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              merge_gap_s: {type: number, minimum: 0}
              platform_variables: {type: array, items: {enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate, pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]}, minItems: 1, uniqueItems: true}
              pitch_variables: {type: array, items: {enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate, pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]}, minItems: 1, uniqueItems: true}
              short_max_duration_s: {type: number, exclusiveMinimum: 0}
              long_min_duration_s: {type: number, exclusiveMinimum: 0}
              rotor_drop_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              wind_drop_window_s: {type: number, exclusiveMinimum: 0}
              wind_drop_sigma: {type: number, exclusiveMinimum: 0}
              wind_drop_lookback_s: {type: number, minimum: 0}
              wind_drop_response_s: {type: number, minimum: 0}
              blade_pitch_tolerance_deg: {type: number, minimum: 0}
              wind_drop_surge_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              surge_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              wave_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              wave_context_s: {type: number, minimum: 0}
              quiet_min_duration_s: {type: number, exclusiveMinimum: 0}
              quiet_input_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              quiet_wave_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              stats_stride: {type: integer, minimum: 1}
      spectra:
        description: Wind and wave amplitude spectra of each flagged event's window against a calm window of the same trial (fowt.spectra).
        type: object
        additionalProperties: false
        required: [categories]
        properties:
          categories:
            description: Event categories whose events get spectra (empty = none).
            type: array
            items: {enum: [wind_drop_surge, wave_surge, short_correlated, long_correlated, quiet_pitch]}
            uniqueItems: true
          max_frequency_hz: {type: number, exclusiveMinimum: 0, description: Highest frequency stored (Hz).}
      reruns:
        description: Controlled re-runs of flagged events with the same wind / the same waves, and the wind-versus-wave verdict (fowt.reruns).
        type: object
        additionalProperties: false
        required: [realizations, categories]
        properties:
          realizations: {type: integer, minimum: 1, maximum: 1000, description: R, the members of each random re-run family.}
          categories:
            description: Event categories whose events are re-run (empty = none).
            type: array
            items: {enum: [wind_drop_surge, wave_surge, short_correlated, long_correlated, quiet_pitch]}
            uniqueItems: true
          verdict:
            description: fowt.analysis.criteria.VerdictRule; unset fields keep the library defaults.
            type: object
            additionalProperties: false
            properties:
              variable: {enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate, pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]}
              envelope_window_s: {type: number, exclusiveMinimum: 0}
              context_s: {type: number, minimum: 0}
              baseline_quantile: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              min_correlation: {type: number, minimum: -1, maximum: 1}
              min_persistence_ratio: {type: number, minimum: 0}
              keep_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
              lose_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
