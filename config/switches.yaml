# fowt: the effect of each switch of the corrected preset alone (docs/physics.md, "Each switch alone").
#   ./dev switches      (snakemake -c2 --configfile config/switches.yaml, then the table into docs/physics.md)
# Merged on top of config/config.yaml: the paper's study and one study per switch, each the paper's
# model with that one switch flipped to its corrected value, on the same 250 trials. Only what the
# headline numbers need is made (comparison.study_products: false).
n_trials: 250
block_size: 250
# A switch alone can drive the rotor backwards in a rare trial (docs/studies.md): exclude, not stop.
diverged_trials: exclude
studies:
  paper:
    description: the authors' model, quirk for quirk
  double_drag:
    description: "Q1 alone (double_drag false)"
    physics_overrides: {double_drag: false}
  parallel_drag_sign:
    description: "Q2 alone (parallel_drag_sign false)"
    physics_overrides: {parallel_drag_sign: false}
  buoyancy_lever_arm:
    description: "Q3 alone (buoyancy_lever_arm false)"
    physics_overrides: {buoyancy_lever_arm: false}
  waves_against_wind:
    description: "Q4a alone (waves_against_wind false)"
    physics_overrides: {waves_against_wind: false}
  wave_vertical_sign:
    description: "Q4b alone (wave_vertical_sign false)"
    physics_overrides: {wave_vertical_sign: false}
  truncated_wave_band:
    description: "Q5 alone (truncated_wave_band false)"
    physics_overrides: {truncated_wave_band: false}
  incremental_pid:
    description: "Q6 alone (incremental_pid false)"
    physics_overrides: {incremental_pid: false}
  nearest_lookup:
    description: "Q7 alone (nearest_lookup false)"
    physics_overrides: {nearest_lookup: false}
  tension_diagnostic:
    description: "Q8 alone (tension_diagnostic false)"
    physics_overrides: {tension_diagnostic: false}
  pitch_acceleration_per_sample:
    description: "Q9 alone (pitch_acceleration_per_sample false)"
    physics_overrides: {pitch_acceleration_per_sample: false}
  wave_gravity_9_81:
    description: "Q10 alone (wave_gravity_9_81 false)"
    physics_overrides: {wave_gravity_9_81: false}
  still_water_kinematics_depth:
    description: "Q11 alone (still_water_kinematics_depth false)"
    physics_overrides: {still_water_kinematics_depth: false}
  signed_rotor_powers:
    description: "Q12 alone (signed_rotor_powers false)"
    physics_overrides: {signed_rotor_powers: false}
  no_axial_wave_inertia:
    description: "Q13 alone (no_axial_wave_inertia false)"
    physics_overrides: {no_axial_wave_inertia: false}
comparison:
  baseline: paper
  findings: [bands, extremes, heave_pitch]
  study_products: false
