# Tuning study of the paper's 6-axle vehicle's H-infinity weights in the paper's scheme (Figure 4),
# against PDD on every metric of the report and the best causal law on comfort (issues 8 and 14).
#
#   semiactive tune experiments/configs/tune/six_axle_refine.yaml -o out/tune_six_axle_refine
#
# A refinement study: the search box is centred on the best design of the wide study
# experiments/configs/tune/six_axle.yaml (trial 14 of 40, shipped as six_axle_tuned.yaml; ranges there: nominal_damping 3000-20000, u 3e-6-3e-4, absorbed-power
# gain 0.3-3, pitch 0.1-10, roll 0.05-5, x_def 0.3-30, tyre force 1e-6-1e-4), which beat PDD on every
# metric on its two tuning roads but missed by 0.7 % on absorbed power and 2.7 % on pitch on held-out
# roads, with its pitch and roll weights at the upper ends of their ranges.
#
# One trial synthesizes the mirror-split design (two exact halves, solved concurrently) and simulates
# the 12-corner vehicle on three tuning roads, among them the class B road at 25 m/s where pitch is
# hardest. Objectives: RMS heave acceleration at the CG (mean over the tuning roads of the ratio to the
# best reference law there) and absorbed power (the WORST ratio to PDD over the tuning roads: it
# varies most from road to road). Feasible means heave, roll, travel and tyre force at least 2 % and
# pitch at least 1 % below PDD's on every tuning road, so that the road-to-road spread of a few per
# cent does not turn a win into a loss on a held-out road. The validation roads (other seeds, speeds
# and classes, among them the coherent ISO C road of `semiactive reproduce`) are held out.
name: six_axle_refined
description: >-
  Paper 6-axle vehicle, H-infinity (model-following scheme) tuned against PDD on every metric and
  the best of passive, ADD, PDD and skyhook on heave comfort.

weights: ../../../synthesis/designs/six_axle.yaml

vehicle:
  kind: six_axle
  name: paper_six_axle
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  nominal_damping: {log_uniform: [4000, 9000]}
  performance[u].weight.constant: {log_uniform: [1.0e-4, 4.0e-4]}
  performance[a_heave].weight.absorbed_power.gain: {log_uniform: [1.2, 4.0]}
  performance[a_pitch].weight.constant: {log_uniform: [5.0, 20.0]}
  performance[a_roll].weight.constant: {log_uniform: [2.0, 8.0]}
  performance[x_def].weight.constant: {log_uniform: [0.7, 3.0]}
  performance[tire_force].weight.constant: {log_uniform: [6.0e-6, 3.0e-5]}

objectives:
  - {metric: rms_accel, reference: best_causal, aggregate: mean}
  - {metric: absorbed_power_paper, reference: PDD, aggregate: max}

constraints:
  - {metric: rms_accel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: rms_pitch_accel, reference: PDD, aggregate: max, max: 0.99}
  - {metric: rms_roll_accel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: max_travel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: rms_tire_force_ratio, reference: PDD, aggregate: max, max: 0.98}
  - {design: controller_fastest_pole, max: 2000}

roads:                                  # tuning roads (5 s each)
  - kind: paper_figure9                 # the stand-in of the paper's roads (reported beside Table 2)
  - {kind: iso8608, name: tune_iso_C_coherent_18, road_class: C, length: 90, speed: 18, seed: 21,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 23,
     fade_length: 2, right_track: coherent}

validation_roads:                       # held out
  - {kind: iso8608, name: val_iso_C_coherent_20_reproduce, road_class: C, length: 100, speed: 20,
     seed: 2, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 201,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_C_coherent_12, road_class: C, length: 60, speed: 12, seed: 202,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_D_coherent_10, road_class: D, length: 50, speed: 10, seed: 203,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_B_coherent_12, road_class: B, length: 60, speed: 12, seed: 204,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_D_coherent_20, road_class: D, length: 100, speed: 20, seed: 205,
     fade_length: 2, right_track: coherent}

references:
  - {name: passive, params: {c: 5000}, label: Passive}
  - {name: add, label: ADD}
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
# The base file's synthesis (LMI route to gamma_opt, Dk free), the two halves solved concurrently.
# (The wide study's best design, re-synthesized on the default route at the same gamma, loses 8 % in
# absorbed power on reproduce's coherent ISO C road: H-infinity controllers at one gamma are not
# unique, and the semi-active loop tells them apart.)
synthesis: {parallel: true}
controller: {scheme: model_following}

sampler: tpe
sampler_options: {n_startup_trials: 10}
seed: 0
batch_size: 2
budget: {trials: 30}
workers: 2
validate_top: 3
