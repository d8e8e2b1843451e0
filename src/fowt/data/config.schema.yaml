# Generated from fowt.pipeline.study.StudyConfig by `python -m fowt.pipeline.schema --write`: do not edit.
# Defaults, ranges and descriptions live next to the fields of the model.
$schema: https://json-schema.org/draft/2020-12/schema
$id: urn:fowt:study-config
title: fowt study configuration
description: 'The configuration of `snakemake` runs of the fowt pipeline (config/config.yaml and its variants),
  validated by fowt.pipeline.config.validate_config: the keys, types and ranges below and the rules relating them
  (e.g. the spin-up must be shorter than the run). Unknown keys are errors.'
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
    description: Trials per simulation job (one block store each); block k holds trials k*B .. (k+1)*B-1.
    type: integer
    minimum: 1
    maximum: 1000000
  chunk_size:
    description: 'Trials per Zarr chunk along `trial` (and per batch a job simulates at once, which bounds its memory):
      a divisor of block_size; null, or at least block_size, is one chunk per block. Not hashed.'
    type: [integer, 'null']
    default: null
    ge: 1
    le: 1000000
  time_chunk:
    description: 'Output samples per Zarr chunk along `time`. The one pass of the ensemble''s reductions holds every
      trial of one such range of every variable (n_trials x time_chunk x 12 x 4 bytes: 123 MB at 10,000 trials and
      256): lower it for much larger ensembles. Not hashed.'
    type: integer
    default: 256
    minimum: 1
    maximum: 4000000
  seed_root:
    description: Root of the SeedSequence; trial i's streams depend on (seed_root, i) alone.
    type: integer
    minimum: 0
    maximum: 340282366920938463463374607431768211455
  preset:
    description: Physics preset.
    type: string
    enum: [paper, corrected]
  physics_overrides:
    description: Individual physics settings on top of the preset (see docs/physics.md).
    type: [object, 'null']
    additionalProperties: false
    properties:
      double_drag:
        description: 'Q1: hydrodynamic drag (with bottom drag) summed twice'
        type: boolean
      parallel_drag_sign:
        description: 'Q2: parallel and bottom drag projected onto surge with +sin(alpha)'
        type: boolean
      buoyancy_lever_arm:
        description: 'Q3: buoyancy lever arm eta - h_sub/2 instead of h_sub/2 - d_Sbott'
        type: boolean
      waves_against_wind:
        description: 'Q4a: waves travel toward +zeta, against the wind'
        type: boolean
      wave_vertical_sign:
        description: 'Q4b: upward-positive wave kinematics combined with downward-positive heave'
        type: boolean
      truncated_wave_band:
        description: 'Q5: wave band 0.1 Hz .. 3 f_pm, above the spectral peak'
        type: boolean
      incremental_pid:
        description: 'Q6: PID output added to the pitch every step (dt-dependent law)'
        type: boolean
      nearest_lookup:
        description: 'Q7: nearest-neighbour Cp/Ct lookup'
        type: boolean
      tension_diagnostic:
        description: 'Q8: tension output is -sqrt(Qt_zeta^2 + Qt_eta^2)/8 with tendon weight'
        type: boolean
      pitch_acceleration_per_sample:
        description: 'Q9: pitch acceleration is diff(pitch rate) per 0.5 s sample'
        type: boolean
      wave_gravity_9_81:
        description: 'Q10: wave routine uses g = 9.81'
        type: boolean
      still_water_kinematics_depth:
        description: 'Q11: strip depths from the submerged height, no lower bound'
        type: boolean
      signed_rotor_powers:
        description: 'Q12: thrust uses signed v_in^2, no guard for v_in or omega_R near 0'
        type: boolean
      no_axial_wave_inertia:
        description: 'Q13: wave inertia acts only across the floater axis'
        type: boolean
      generator_torque_nm:
        description: Constant generator torque on the high-speed shaft (N·m), 0 to about twice the NREL 5MW's maximum
          (47 403 N·m).
        type: number
        minimum: 0.0
        maximum: 100000.0
      derivative_gain:
        description: Derivative gain K_d of the blade-pitch controller; the paper's sweep covers 0.02 .. 1.
        type: number
        minimum: 0.0
        maximum: 10.0
      initial_blade_pitch_rad:
        description: Blade pitch at t = 0 (rad), within the controller's 0 .. 45 degrees.
        type: number
        minimum: 0.0
        maximum: 0.7853981633974483
      fixed_blade_pitch_rad:
        description: Hold the blade pitch at this angle (rad, 0 .. 90 degrees), controller off; null = the controller
          acts.
        type: [number, 'null']
        minimum: 0.0
        maximum: 1.5707963267948966
      wave_components:
        type: integer
        minimum: 2
        maximum: 1024
      wave_spectrum:
        type: string
        enum: [pierson-moskowitz, jonswap]
      jonswap_gamma:
        description: JONSWAP peak enhancement factor (1 = Pierson-Moskowitz).
        type: number
        minimum: 1.0
        maximum: 7.0
      wave_band_low_fpm:
        description: Lower end of the wave band, in multiples of f_pm.
        type: number
        minimum: 0.01
        maximum: 20.0
      wave_band_high_fpm:
        description: Upper end of the wave band, in multiples of f_pm.
        type: number
        minimum: 0.01
        maximum: 20.0
      initial_state:
        description: '[surge, surge velocity, heave, heave velocity, pitch, pitch rate, rotor speed] in the Betti
          frame'
        type: array
        minItems: 7
        maxItems: 7
        items:
          type: number
  wave_phases:
    description: How wave phases are drawn; numpy-legacy reproduces the authors' published seeds (Q14).
    type: string
    enum: [seedsequence, numpy-legacy]
    default: seedsequence
  rotor_table:
    description: 'A bundled rotor table by name: aerodyn (the authors'' AeroDyn table, the default) or rosco (ROSCO''s
      NREL-5MW table); or the path of a .txt (ROSCO) or .nc (AeroDyn layout) table, relative to the working directory.
      Its content (SHA-256) is part of the simulation hash.'
    type: string
    default: aerodyn
    x-allowed: '''aerodyn'' or ''rosco'' (bundled) or the path of a .txt (ROSCO Cp_Ct_Cq text) or .nc (netCDF, AeroDyn
      layout) file'
  environment:
    description: 'Mean hub wind, IEC turbulence and the sea: U_19.5''s, or Hs, Tp and gamma.'
    type: object
    additionalProperties: false
    properties:
      mean_wind_mps:
        description: Mean hub-height wind speed (m/s), from cut-in to the IEC class I reference wind.
        type: number
        default: 20.0
        minimum: 3.0
        maximum: 50.0
      wind_model:
        description: IEC turbulence spectrum (von Karman or Kaimal).
        type: string
        enum: [IECVKM, IECKAI]
        default: IECVKM
      turbulence_class:
        description: IEC normal-turbulence class.
        type: string
        enum: [A, B, C]
        default: B
      hub_height_m:
        description: Hub height (m).
        type: number
        default: 90.0
        minimum: 10.0
        maximum: 300.0
      wave_reference_wind_mps:
        description: U_19.5 of the wave spectrum (m/s), the mean wind's range; null = the mean hub wind (D6).
        type: [number, 'null']
        default: null
        minimum: 3.0
        maximum: 50.0
      significant_wave_height_m:
        description: Hs of a JONSWAP sea state (m, HydroDyn WaveHs), with peak_period_s; null = the U_19.5 sea.
        type: [number, 'null']
        default: null
        minimum: 0.01
        maximum: 30.0
      peak_period_s:
        description: Tp of the sea state (s, HydroDyn WaveTp).
        type: [number, 'null']
        default: null
        minimum: 1.0
        maximum: 30.0
      peak_enhancement:
        description: Peak enhancement gamma of the sea state (HydroDyn WavePkShp; 1 = Pierson-Moskowitz); null =
          the IEC 61400-3-1 value from Tp/sqrt(Hs).
        type: [number, 'null']
        default: null
        minimum: 1.0
        maximum: 7.0
  run:
    description: The time grid of every trial.
    type: object
    additionalProperties: false
    required: [duration_s, spin_up_s, dt_s, output_dt_s]
    properties:
      duration_s:
        description: Simulated time per trial (s).
        type: number
        exclusiveMinimum: 0
      spin_up_s:
        description: Discarded start (s); shorter than duration_s.
        type: number
        minimum: 0
      dt_s:
        description: RK4 step (s); beyond 0.5 s the platform's fastest mode diverges.
        type: number
        minimum: 0.0001
        maximum: 0.5
      output_dt_s:
        description: Output sample interval (s), a multiple of dt_s.
        type: number
        exclusiveMinimum: 0
  threads:
    description: Numba threads per simulation job (Snakemake runs cores/threads jobs at once).
    type: integer
    default: 1
    minimum: 1
    maximum: 1024
  diverged_trials:
    description: 'A trial that leaves the model''s envelope stops its job with an error naming it (stop), or is
      excluded: its values NaN, its trial and reason in the store, left out of every statistic (exclude). Not part
      of the simulation hash: a block is the same either way unless a trial diverged.'
    type: string
    enum: [stop, exclude]
    default: stop
  allow_foreign_results:
    description: 'Start the study even if results/ (results/<name>/ of several studies) holds files fowt did not
      write (false: the run is refused, naming a few; a study may replace or delete what is in its results folder).
      Not hashed.'
    type: boolean
    default: false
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
            minItems: 1
            uniqueItems: true
            items:
              type: number
              minimum: 0
              maximum: 100
      distributions:
        type: object
        additionalProperties: false
        required: [bins, stride]
        properties:
          bins:
            description: Histogram bins.
            type: integer
            minimum: 1
            maximum: 100000
          stride:
            description: Pooled states use every stride-th output sample.
            type: integer
            minimum: 1
      steady:
        description: Steady (constant wind, still water) validation runs, at the study's dt and output step.
        type: object
        additionalProperties: false
        required: [duration_s, window_s]
        properties:
          duration_s:
            description: Length of each steady run (s), nothing discarded.
            type: number
            exclusiveMinimum: 0
          window_s:
            description: Summaries (means, stds) over the last window_s seconds.
            type: number
            exclusiveMinimum: 0
      kd_sweep:
        description: Derivative-gain sweep, np.linspace(kd_min, kd_max, kd_count), one run of duration_s each.
        type: object
        additionalProperties: false
        required: [kd_min, kd_max, kd_count, duration_s]
        properties:
          kd_min:
            description: Smallest K_d of the sweep.
            type: number
            minimum: 0.0
            maximum: 10.0
          kd_max:
            description: Largest K_d of the sweep.
            type: number
            minimum: 0.0
            maximum: 10.0
          kd_count:
            type: integer
            minimum: 1
            maximum: 10000
          duration_s:
            type: number
            exclusiveMinimum: 0
      extremes:
        description: Per-trial maxima and minima of every variable, the co-occurrence table, and GEV fits with bootstrap
          intervals (fowt.analysis.extremes).
        type: object
        additionalProperties: false
        required: [variables, n_boot]
        properties:
          variables:
            description: Variables whose per-trial maxima and minima get a GEV fit and a figure.
            type: array
            minItems: 1
            uniqueItems: true
            items:
              type: string
              enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate,
                pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]
          n_boot:
            description: Bootstrap refits per GEV fit (0 = no intervals).
            type: integer
            minimum: 0
            maximum: 100000
          seed:
            description: Seed of the bootstrap resampling.
            type: integer
            default: 0
            minimum: 0
            maximum: 9223372036854775807
          return_periods:
            description: '"Once in N trials" return levels, N > 1.'
            type: array
            default: [10, 100, 1000, 10000]
            minItems: 1
            uniqueItems: true
            items:
              type: number
              exclusiveMinimum: 1
          confidence:
            description: Level of the bootstrap intervals.
            type: number
            default: 0.95
            exclusiveMinimum: 0
            exclusiveMaximum: 1
      heave_pitch:
        description: Heave-pitch binned scatter both ways, Pearson r, and conditional PDFs (fowt.analysis.heave_pitch).
        type: object
        additionalProperties: false
        required: [bins, stride]
        properties:
          bins:
            description: Equal intervals of the binned variable.
            type: integer
            minimum: 1
            maximum: 100000
          stride:
            description: Pooled samples are every stride-th output sample.
            type: integer
            minimum: 1
          pdf_bins:
            description: 'Histogram bins of the conditional PDFs (default: bins).'
            type: integer
            minimum: 1
            maximum: 100000
          pdf_mode:
            description: 'Extremes: each trial''s max/min (trial) or the pooled samples beyond the tail quantiles
              (threshold).'
            type: string
            enum: [trial, threshold]
            default: trial
          tail:
            description: Tail fraction of pdf_mode threshold.
            type: number
            default: 0.01
            exclusiveMinimum: 0
            exclusiveMaximum: 0.5
      events:
        description: Flagged events (fowt.analysis.events; every criterion and its reason in docs/events.md). Detection
          is a checkpoint of the pipeline.
        type: object
        additionalProperties: false
        required: [top_k]
        properties:
          top_k:
            description: At most this many events per category (the highest scores).
            type: integer
            minimum: 1
            maximum: 1000
          criteria:
            description: 'fowt.analysis.criteria.EventCriteria (each default and its reason: docs/events.md); unset
              fields keep the library defaults.'
            type: object
            additionalProperties: false
            properties:
              envelope_window_s:
                description: centred moving-RMS window of the envelopes (s)
                type: number
                default: 50.0
                exclusiveMinimum: 0
              normal_quantile:
                description: pooled envelope quantile above which a channel is no longer normal ("elevated")
                type: number
                default: 0.9
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              anomaly_quantile:
                description: pooled envelope quantile an anomaly's peak must reach somewhere in its elevated region
                type: number
                default: 0.99
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              merge_gap_s:
                description: elevated runs closer than this are one region (s)
                type: number
                default: 30.0
                minimum: 0
              platform_variables:
                description: channels of the platform envelope (short / long-correlated)
                type: array
                default: [pitch, pitch_rate, heave]
                minItems: 1
                uniqueItems: true
                items:
                  type: string
                  enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate,
                    pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]
              pitch_variables:
                description: channels of the pitch envelope (quiet pitch)
                type: array
                default: [pitch, pitch_rate, pitch_acceleration]
                minItems: 1
                uniqueItems: true
                items:
                  type: string
                  enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate,
                    pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]
              short_max_duration_s:
                description: longest elevated region that still counts as short-correlated (s)
                type: number
                default: 200.0
                exclusiveMinimum: 0
              long_min_duration_s:
                description: shortest elevated region that counts as long-correlated (s)
                type: number
                default: 500.0
                exclusiveMinimum: 0
              rotor_drop_fraction:
                description: 'rotor collapse: rotor speed at or below (1 − this) × its pooled median'
                type: number
                default: 0.1
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              wind_drop_window_s:
                description: look-back of the wind drop d(t) = max(wind over the last this many s) − wind(t) (s)
                type: number
                default: 30.0
                exclusiveMinimum: 0
              wind_drop_sigma:
                description: 'a sudden wind drop: d(t) at least this many pooled wind standard deviations'
                type: number
                default: 4.0
                exclusiveMinimum: 0
              wind_drop_lookback_s:
                description: the drop (and the blade pitch at its limit) are looked for this long before the collapse
                  (s)
                type: number
                default: 60.0
                minimum: 0
              wind_drop_response_s:
                description: the surge response is looked for until this long after the collapse ends (s)
                type: number
                default: 120.0
                minimum: 0
              blade_pitch_tolerance_deg:
                description: 'blade pitch "at its lower limit": within this of the ensemble''s lowest blade pitch
                  (deg)'
                type: number
                default: 0.5
                minimum: 0
              wind_drop_surge_quantile:
                description: pooled quantile of |surge − median| a wind-drop event's surge must reach
                type: number
                default: 0.99
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              surge_quantile:
                description: pooled quantile of |surge − median| and |surge rate − median| of a wave surge event
                type: number
                default: 0.9999
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              wave_quantile:
                description: pooled quantile of |wave elevation − median| a wave surge event's waves must reach
                type: number
                default: 0.99
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              wave_context_s:
                description: padding around a surge excursion in which the waves are looked at (s)
                type: number
                default: 30.0
                minimum: 0
              quiet_min_duration_s:
                description: shortest pitch-elevated region that counts as a quiet-pitch anomaly (s)
                type: number
                default: 300.0
                exclusiveMinimum: 0
              quiet_input_quantile:
                description: pooled envelope quantile the wind and wave envelopes stay below in a quiet-pitch event
                type: number
                default: 0.99
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              quiet_wave_quantile:
                description: pooled quantile of |wave elevation − median| not reached in a quiet-pitch event
                type: number
                default: 0.999
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              stats_stride:
                description: pooled statistics use every stats_stride-th time sample
                type: integer
                default: 10
                minimum: 1
      spectra:
        description: Wind and wave amplitude spectra of each flagged event's window against a calm window of the
          same trial (fowt.analysis.spectra).
        type: object
        additionalProperties: false
        required: [categories]
        properties:
          categories:
            description: Event categories whose events get spectra (empty = none).
            type: array
            uniqueItems: true
            items:
              type: string
              enum: [wind_drop_surge, wave_surge, short_correlated, long_correlated, quiet_pitch]
          max_frequency_hz:
            description: Highest frequency stored (Hz).
            type: number
            default: 1.0
            exclusiveMinimum: 0
      reruns:
        description: Controlled re-runs of flagged events (same wind / same waves) and of a sample of trials, and
          the wind-versus-wave attribution with intervals (fowt.analysis.reruns, fowt.analysis.attribution).
        type: object
        additionalProperties: false
        required: [categories]
        properties:
          realizations:
            description: R, the members of each random re-run family per event (the intervals narrow as R grows).
            type: integer
            default: 32
            minimum: 2
            maximum: 1000
          categories:
            description: Event categories whose events are re-run (empty = none).
            type: array
            uniqueItems: true
            items:
              type: string
              enum: [wind_drop_surge, wave_surge, short_correlated, long_correlated, quiet_pitch]
          population_trials:
            description: Trials sampled for the ensemble's attribution, each re-run with its wind and with its waves
              (at most the ensemble's trials); also the baseline trials of the events' scalar measures.
            type: integer
            default: 200
            minimum: 2
            maximum: 1000000
          attribution:
            description: fowt.analysis.criteria.AttributionRule (docs/events.md §5); unset fields keep the library
              defaults.
            type: object
            additionalProperties: false
            properties:
              envelope_window_s:
                description: centred moving-RMS window of the envelope measures (s); the event detection's default
                type: number
                default: 50.0
                exclusiveMinimum: 0
              context_s:
                description: the series measures are compared over the window widened by this on each side (s)
                type: number
                default: 100.0
                minimum: 0
              confidence:
                description: level of the bootstrap confidence intervals
                type: number
                default: 0.95
                exclusiveMinimum: 0
                exclusiveMaximum: 1
              n_bootstrap:
                description: bootstrap resamples of the re-runs (per event) or of the sampled trials (population)
                type: integer
                default: 2000
                minimum: 10
              bootstrap_seed:
                description: seed of the bootstrap resampling
                type: integer
                default: 0
                minimum: 0
      loads:
        description: 'Damage-equivalent loads per trial by rainflow counting, their distribution and GEV return
          levels (fowt.analysis.loads): DEL = (sum n_i S_i^m / reference_cycles)^(1/m).'
        type: object
        additionalProperties: false
        properties:
          channels:
            description: 'Load channels (tendon_tension: the mean axial tension per tendon).'
            type: array
            default: [tendon_tension]
            minItems: 1
            uniqueItems: true
            items:
              type: string
              enum: [wind_speed, wave_elevation, surge, surge_velocity, heave, heave_velocity, pitch, pitch_rate,
                pitch_acceleration, rotor_speed, blade_pitch, tendon_tension]
          wohler_exponent:
            description: Wöhler (S-N curve) exponent m.
            type: number
            default: 4.0
            exclusiveMinimum: 0
            maximum: 20
          reference_cycles:
            description: 'Reference cycle count of the DEL (1500: 1 Hz over the study''s 1500 s trials).'
            type: number
            default: 1500.0
            exclusiveMinimum: 0
          bins:
            description: Histogram bins of the per-trial DELs.
            type: integer
            default: 40
            minimum: 1
            maximum: 100000
          n_boot:
            description: Bootstrap refits of the DELs' GEV fit (0 = none).
            type: integer
            default: 200
            minimum: 0
            maximum: 100000
          return_periods:
            description: '"Once in N trials" return levels of the DEL, N > 1.'
            type: array
            default: [10, 100, 1000, 10000]
            minItems: 1
            uniqueItems: true
            items:
              type: number
              exclusiveMinimum: 1
      tails:
        description: 'Tail probabilities of per-trial scores down to target_probability by subset simulation with
          pCN moves, runs independent runs combined, and the wind-or-waves question at the last levels (fowt.analysis.tails,
          docs/tails.md). Off by default: at the defaults a score costs about runs × 7,000 trials (about 10 min
          per score on two cores).'
        type: object
        additionalProperties: false
        properties:
          enabled:
            description: Run the tails stage (results/tails.zarr, tails.csv, figures/tails.png).
            type: boolean
            default: false
          scores:
            description: Scores <sense>_<variable>, sense max | min | absmax (e.g. max_surge, absmax_pitch, max_pitch_rate,
              max_tendon_tension, min_heave).
            type: array
            default: [max_surge, absmax_pitch]
            minItems: 1
            uniqueItems: true
            items:
              type: string
          target_probability:
            description: Stop at the level exceeded with this probability per trial.
            type: number
            default: 1.0e-06
            exclusiveMinimum: 0
            exclusiveMaximum: 1
          stop_level:
            description: Or stop once a level passes this value of the score (its unit; one score only), and give
              the probability of exceeding it.
            type: [number, 'null']
            default: null
          p0:
            description: Conditional probability of each level.
            type: number
            default: 0.1
            exclusiveMinimum: 0
            maximum: 0.5
          n_per_level:
            description: Samples per level N; p0 · N chains, a whole number dividing N.
            type: integer
            default: 1280
            minimum: 4
            maximum: 1000000
          runs:
            description: Independent runs combined (their spread checks the stated CoV).
            type: integer
            default: 4
            minimum: 1
            maximum: 1000
          seed:
            description: Seed of the runs' standard-normal streams.
            type: integer
            default: 0
            minimum: 0
            maximum: 9223372036854775807
          max_levels:
            description: At most this many levels per run.
            type: integer
            default: 20
            minimum: 1
            maximum: 100
          initial_correlation:
            description: pCN correlation rho of the first level (then adapted).
            type: number
            default: 0.8
            minimum: 0
            exclusiveMaximum: 1
          attribution_probabilities:
            description: Tail levels (nearest to these probabilities) whose samples are re-run with one input kept.
            type: array
            default: [0.0001, 1.0e-06]
            uniqueItems: true
            items:
              type: number
              exclusiveMinimum: 0
              exclusiveMaximum: 1
          attribution_samples:
            description: Conditional samples re-run per tail level.
            type: integer
            default: 16
            minimum: 1
            maximum: 10000
          attribution_realizations:
            description: 'R: re-runs per sample with its wind kept, and with its waves kept.'
            type: integer
            default: 16
            minimum: 2
            maximum: 10000
          budget:
            description: Refuse to start when all runs need more trials than this.
            type: [integer, 'null']
            default: null
            ge: 1
  studies:
    description: 'Several studies in one workflow (docs/studies.md): name -> what differs from the settings above
      (preset, physics_overrides, environment, rotor_table). Each study gets results/<name>/ and the same seeds
      for trial i. Empty: the one study of this config, in results/.'
    type: object
    additionalProperties:
      description: 'One named study: what differs from the config''s own settings. ``physics_overrides`` and ``environment``
        are merged key by key over the config''s; ``preset`` and ``rotor_table`` replace them.'
      type: object
      additionalProperties: false
      properties:
        description:
          description: One line shown in the comparison and the dashboard.
          type: string
          default: ''
          maxLength: 200
        preset:
          description: 'Physics preset of this study (default: the config''s preset).'
          default: null
          anyOf:
          - type: string
            enum: [paper, corrected]
          - type: 'null'
        physics_overrides:
          description: Physics settings on top of the preset, merged over the config's physics_overrides.
          type: object
          additionalProperties: true
        environment:
          description: Environment settings merged over the config's environment.
          type: object
          additionalProperties: true
        rotor_table:
          description: 'Rotor table of this study (default: the config''s).'
          type: [string, 'null']
          default: null
  grid:
    description: A design-load-case sweep expanded into studies (docs/studies.md), after those of studies.
    type: [object, 'null']
    default: null
    additionalProperties: false
    required: [mean_wind_mps]
    properties:
      mean_wind_mps:
        description: Mean hub wind speeds (m/s).
        type: array
        minItems: 1
        uniqueItems: true
        items:
          type: number
          minimum: 3
          maximum: 50
      turbulence_class:
        description: IEC normal-turbulence classes.
        type: array
        default: [B]
        minItems: 1
        uniqueItems: true
        items:
          type: string
          enum: [A, B, C]
      sea_states:
        description: 'Named sea states: environment settings (significant_wave_height_m, peak_period_s, peak_enhancement,
          or wave_reference_wind_mps); {} is the sea of the mean wind.'
        type: object
        additionalProperties:
          type: object
          additionalProperties: true
  comparison:
    description: How the studies of a multi-study config are compared (fowt.analysis.compare, docs/comparison.md).
    type: object
    additionalProperties: false
    properties:
      baseline:
        description: 'The study every other one is compared with (default: the first of studies).'
        type: [string, 'null']
        default: null
      findings:
        description: Groups of findings compared; only their products are made for the comparison.
        type: array
        default: [bands, extremes, heave_pitch, events, attribution, loads]
        uniqueItems: true
        items:
          type: string
          enum: [bands, extremes, heave_pitch, events, attribution, loads]
      study_products:
        description: Make every study's full set of products (true) or only what the comparison reads (false).
        type: boolean
        default: true
      n_boot:
        description: Paired bootstrap resamples of the trials (0 = no intervals).
        type: integer
        default: 200
        minimum: 0
        maximum: 100000
      confidence:
        description: Level of the paired intervals.
        type: number
        default: 0.95
        exclusiveMinimum: 0
        exclusiveMaximum: 1
      tolerance:
        description: A finding survives when its relative change is within this (or its interval holds 0).
        type: number
        default: 0.1
        minimum: 0
        exclusiveMaximum: 10
      seed:
        description: Seed of the bootstrap resampling.
        type: integer
        default: 0
        minimum: 0
        maximum: 9223372036854775807
