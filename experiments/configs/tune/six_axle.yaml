# Tuning study of the paper's 6-axle vehicle's H-infinity weights in the paper's scheme (Figure 4),
# against the best causal law on each road and metric (issues 8 and 14).
#
#   semiactive tune experiments/configs/tune/six_axle.yaml -o out/tune_six_axle
#
# One trial synthesizes the mirror-split design (two exact halves) and simulates the 12-corner
# vehicle on two tuning roads. Two objectives: RMS heave acceleration at the CG and absorbed power,
# each the mean over the tuning roads of the ratio to the best reference law there. Feasible means
# pitch and roll acceleration, suspension travel and dynamic tyre force no worse than PDD's on every
# tuning road ("better than PDD on every metric of the report"). Validation roads are held out.
name: six_axle_tuned
description: >-
  Paper 6-axle vehicle, H-infinity (model-following scheme) tuned against the best of passive, ADD,
  PDD and skyhook; pitch, roll, travel and tyre force bounded by PDD's.

weights: ../../../synthesis/designs/six_axle.yaml

vehicle:
  kind: six_axle
  name: paper_six_axle
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  nominal_damping: {log_uniform: [3000, 20000]}
  performance[u].weight.constant: {log_uniform: [3.0e-6, 3.0e-4]}
  performance[a_heave].weight.absorbed_power.gain: {log_uniform: [0.3, 3.0]}
  performance[a_pitch].weight.constant: {log_uniform: [0.1, 10.0]}
  performance[a_roll].weight.constant: {log_uniform: [0.05, 5.0]}
  performance[x_def].weight.constant: {log_uniform: [0.3, 30.0]}
  performance[tire_force].weight.constant: {log_uniform: [1.0e-6, 1.0e-4]}

objectives:
  - {metric: rms_accel, reference: best_causal, aggregate: mean}
  - {metric: absorbed_power_paper, reference: best_causal, aggregate: mean}

constraints:
  - {metric: rms_pitch_accel, reference: PDD, aggregate: max, max: 1.0}
  - {metric: rms_roll_accel, reference: PDD, aggregate: max, max: 1.0}
  - {metric: max_travel, reference: PDD, aggregate: max, max: 1.05}
  - {metric: rms_tire_force_ratio, reference: PDD, aggregate: max, max: 1.05}
  - {design: controller_fastest_pole, max: 2000}

roads:                                  # tuning roads (5 s each)
  - kind: paper_figure9                 # the stand-in of the paper's roads (reported beside Table 2)
  - {kind: iso8608, name: tune_iso_C_coherent_18, road_class: C, length: 90, speed: 18, seed: 21,
     fade_length: 2, right_track: coherent}

validation_roads:                       # held out
  - {kind: iso8608, name: val_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 201,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_C_coherent_12, road_class: C, length: 60, speed: 12, seed: 202,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_D_coherent_10, road_class: D, length: 50, speed: 10, seed: 203,
     fade_length: 2, right_track: coherent}

references:
  - {name: passive, params: {c: 5000}, label: Passive}
  - {name: add, label: ADD}
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
synthesis: {}
controller: {scheme: model_following}

sampler: tpe
sampler_options: {n_startup_trials: 12}
seed: 0
batch_size: 2
budget: {trials: 60}
workers: 2
validate_top: 3
