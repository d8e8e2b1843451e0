# fowt: a small design-load-case grid (IEC 61400-3 DLC 1.x style), one study per point.
#   snakemake -c2 --configfile config/dlc.yaml
# Merged on top of config/config.yaml: 3 mean wind speeds x 2 turbulence classes x 2 sea states,
# 200 trials each on the same seeds. results/comparison/headlines.md is the summary across the
# grid (median surge, surge and pitch return levels, heave-pitch r, tendon DEL); each point's own
# results folder is results/u<speed>_<class>_<sea>/ (docs/studies.md). The reduced model holds the
# generator torque at its rated value, so it is a model of operation above rated wind (11.4 m/s):
# a lull towards rated stalls the rotor against that torque. At 14 m/s 120-185 of 200 trials did
# (docs/studies.md), hence the grid's 16 m/s floor and the exclusion of any trial that still diverges.
diverged_trials: exclude
n_trials: 200
block_size: 100
grid:
  mean_wind_mps: [16.0, 20.0, 24.0]
  turbulence_class: [A, B]
  sea_states:
    moderate: {significant_wave_height_m: 2.5, peak_period_s: 9.0}
    severe: {significant_wave_height_m: 6.0, peak_period_s: 11.5}
comparison:
  findings: [bands, extremes, heave_pitch, loads]
  study_products: false
