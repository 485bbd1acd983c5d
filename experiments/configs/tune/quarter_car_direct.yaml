# Tuning study of the quarter car's H-infinity weights in the DIRECT (clipped-optimal) scheme: K reads
# the car's own sensors and its force command is clipped to what the semi-active damper can do.
# The scheme study (quarter_car_schemes.yaml) found every Pareto design chose `direct`, but it tuned on
# three roads and averaged: on other roads the winner lost RMS acceleration to continuous skyhook by
# up to 4 %. This study is built to generalize instead:
#
#   semiactive tune experiments/configs/tune/quarter_car_direct.yaml -o out/tune_quarter_car_direct
#
# * five tuning roads (classes B and C, 12-25 m/s, and the Figure 5 stand-in), none of them a
#   validation road or a road of `semiactive reproduce` (ISO C 20 m/s seed 1, ISO B 12 m/s seed 3);
# * objectives are the WORST ratio over the tuning roads to the best reference law on that road
#   (skyhook on RMS, PDD on absorbed power), so a design must win everywhere, not on average;
# * information is part of the search and stays fair: K measures deflection and its rate plus either
#   the body velocity (what ideal skyhook, the best RMS reference, measures) or a body accelerometer
#   (what the realistic, estimator-based skyhook measures), with the sensor noise a parameter.
name: quarter_car_tuned_direct
description: >-
  Paper quarter car, H-infinity in the direct scheme tuned for the worst ratio over five roads to the
  best of passive, ADD, PDD, skyhook and SH-ADD; travel and tyre force bounded by PDD's.

weights: ../../../synthesis/designs/quarter_car.yaml

vehicle:
  kind: quarter_car
  name: paper_quarter_car
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  nominal_damping: {log_uniform: [3000, 30000]}
  performance[u].weight.makeweight.dcgain: {log_uniform: [1.0e-6, 1.0e-4]}
  performance[u].weight.makeweight.hfgain: {log_uniform: [3.0e-4, 1.0e-2]}
  performance[a_s].weight.absorbed_power.gain: {log_uniform: [0.2, 3.0]}
  performance[x_def].weight.constant: {log_uniform: [0.1, 20.0]}
  performance[tire_force].weight.constant: {log_uniform: [1.0e-6, 1.0e-4]}
  disturbances[x_r].weight.integrator.corner: {log_uniform: [0.2, 6.0]}
  measurements:
    categorical:
      body_velocity:
        - {output: x_def, noise: {constant: 1.0e-3}}
        - {output: v_def, noise: {constant: 1.0e-2}}
        - {output: v_s, noise: {constant: 1.0e-2}}
      body_velocity_quiet:
        - {output: x_def, noise: {constant: 1.0e-3}}
        - {output: v_def, noise: {constant: 1.0e-2}}
        - {output: v_s, noise: {constant: 3.0e-3}}
      body_velocity_noisy:
        - {output: x_def, noise: {constant: 1.0e-3}}
        - {output: v_def, noise: {constant: 1.0e-2}}
        - {output: v_s, noise: {constant: 3.0e-2}}
      body_acceleration:
        - {output: x_def, noise: {constant: 1.0e-3}}
        - {output: v_def, noise: {constant: 1.0e-2}}
        - {output: a_s, noise: {constant: 0.2}}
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
  - {name: skyhook_continuous, label: Skyhook}
  - {name: sh_add, label: SH-ADD}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
synthesis: {}
controller: {scheme: direct}

sampler: tpe
sampler_options: {n_startup_trials: 24}
seed: 0
batch_size: 4
budget: {trials: 160}
workers: 2
validate_top: 6
