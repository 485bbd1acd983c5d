# Tuning study of a MIXED H2/H-infinity quarter-car design in the DIRECT scheme (K reads the car's
# sensors, its force command is clipped by the semi-active damper):
#
#   semiactive tune experiments/configs/tune/quarter_car_mixed_direct.yaml -o out/tune_quarter_car_mixed
#
# Why: the tuned direct H-infinity design (quarter_car_tuned_direct.yaml) has the lowest absorbed power
# of every law on reproduce's roads, but clipped LQ with the same sensors (LQ_vs) beats it on RMS body
# acceleration by about 4 % on the held-out ISO roads. RMS on a random road is an H2 quantity, so the
# design here minimizes the clipped LQ law's H2 cost under an H-infinity bound on the tuned direct
# design's weighted objectives (synthesis.h2hinfsyn); the study tunes the H2 prices, the H-infinity
# level, c_nom, the road model and the sensor noise levels (which set K's estimator, as in LQG).
# * Tuning and validation roads are those of quarter_car_direct.yaml (none is a road of
#   `semiactive reproduce` except the Figure 5 stand-in);
# * the references include clipped LQ with the full state (LQ_full) and from K's sensors (LQ_vs), so
#   "best causal" is the best of passive, ADD, PDD, on-off and continuous skyhook (c_max and the tuned
#   c_sky of experiments/baseline_gains.yaml), SH-ADD and both LQ laws on each road;
# * objectives are the WORST ratio over the tuning roads to that best law, on RMS acceleration and on
#   absorbed power.
name: quarter_car_tuned_mixed
description: >-
  Paper quarter car, mixed H2/H-infinity in the direct scheme tuned for the worst ratio over five roads to the
  best of passive, ADD, PDD, skyhook, SH-ADD and clipped LQ; travel and tyre force bounded by PDD's.

weights: ../../../synthesis/designs/quarter_car_mixed_vs.yaml

vehicle:
  kind: quarter_car
  name: paper_quarter_car
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  nominal_damping: {log_uniform: [3000, 30000]}
  performance[z_x_def_h2].weight.constant: {log_uniform: [0.3, 100.0]}
  performance[z_u_h2].weight.constant: {log_uniform: [1.0e-5, 1.0e-3]}
  # The H-infinity channel keeps quarter_car_tuned_direct's weights; its level alone is 0.512 (for every
  # c_nom of the range), so the bound runs from just above it to where it no longer binds.
  objective.bounds.hinf: {log_uniform: [0.55, 4.0]}
  disturbances[x_r].weight.integrator.corner: {log_uniform: [0.2, 6.0]}
  # Noise levels set K's estimator (as in LQG); quieter than these, the estimator's modes outrun the
  # 1e-4 s simulation step (3-10 x 10^3 rad/s in the first study).
  measurements[x_def].noise.constant: {log_uniform: [2.0e-4, 1.0e-2]}
  measurements[v_def].noise.constant: {log_uniform: [2.0e-3, 3.0e-2]}
  measurements[v_s].noise.constant: {log_uniform: [2.0e-3, 3.0e-2]}
  solver.backoff: {log_uniform: [0.01, 0.3]}

objectives:
  - {metric: rms_accel, reference: best_causal, aggregate: max}
  - {metric: absorbed_power_paper, reference: best_causal, aggregate: max}

constraints:
  - {metric: max_travel, reference: PDD, aggregate: max, max: 1.05}
  - {metric: rms_tire_force_ratio, reference: PDD, aggregate: max, max: 1.05}
  - {design: controller_fastest_pole, max: 2000}

roads:                                  # tuning roads (5 s each)
  - kind: paper_figure5
  - {kind: iso8608, name: tune_iso_B_12, road_class: B, length: 60, speed: 12, seed: 14, fade_length: 2}
  - {kind: iso8608, name: tune_iso_B_20, road_class: B, length: 100, speed: 20, seed: 12, fade_length: 2}
  - {kind: iso8608, name: tune_iso_C_15, road_class: C, length: 75, speed: 15, seed: 11, fade_length: 2}
  - {kind: iso8608, name: tune_iso_C_22, road_class: C, length: 110, speed: 22, seed: 13, fade_length: 2}

validation_roads:                       # held out: never seen by the sampler
  - {kind: iso8608, name: val_iso_B_10, road_class: B, length: 50, speed: 10, seed: 101, fade_length: 2}
  - {kind: iso8608, name: val_iso_B_25, road_class: B, length: 125, speed: 25, seed: 102, fade_length: 2}
  - {kind: iso8608, name: val_iso_C_10, road_class: C, length: 50, speed: 10, seed: 103, fade_length: 2}
  - {kind: iso8608, name: val_iso_C_25, road_class: C, length: 125, speed: 25, seed: 104, fade_length: 2}
  - {kind: iso8608, name: val_iso_D_10, road_class: D, length: 50, speed: 10, seed: 105, fade_length: 2}
  - {kind: iso8608, name: val_iso_D_25, road_class: D, length: 125, speed: 25, seed: 106, fade_length: 2}

references:
  - {name: passive, params: {c: 5000}, label: Passive}
  - {name: add, label: ADD}
  - {name: pdd, label: PDD}
  - {name: skyhook, params: {body_velocity: ideal}, label: Skyhook_onoff}
  - {name: skyhook_continuous, label: Skyhook}
  - {name: skyhook_continuous, params: {c_sky: 20000.0, body_velocity: ideal}, label: SkyhookC_tuned}
  - {name: sh_add, label: SH-ADD}
  - {name: lq, label: LQ_full}
  - {name: lq, params: {measurements: [x_def, v_def, v_s], measurement_noise: 0.003}, label: LQ_vs}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
synthesis: {}
controller: {scheme: direct}

sampler: tpe
sampler_options: {n_startup_trials: 20}
seed: 0
batch_size: 2
budget: {trials: 100}
workers: 1
validate_top: 6
