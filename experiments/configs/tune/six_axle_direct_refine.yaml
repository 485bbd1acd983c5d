# Refinement of six_axle_direct.yaml (the paper's 6-axle vehicle, H-infinity in the DIRECT scheme: K
# reads x_def, v_def and v_s at its twelve corners, its force commands are clipped by the twelve
# semi-active dampers) on the metrics that decide "better than PDD on every metric on every road":
#
#   semiactive tune experiments/configs/tune/six_axle_direct_refine.yaml -o out/tune_six_axle_direct_refine
#
# Why: six_axle_direct.yaml's trial 0 (six_axle_vs.yaml's weights), synthesized on today's default
# route, beats PDD on every metric of the report on 11 of 13 roads (semiactive run, session 6: the
# held-out roads below and six tuning roads), and misses on two held-out roads: RMS pitch 1.031 x
# PDD's on the class B coherent road at 25 m/s (seed 201) and absorbed power 1.026 x PDD's on the
# class C coherent road at 25 m/s (seed 306). Its tuning roads did not show either: pitch 0.963 / absorbed power 0.948 at worst
# there. Trial 4 of that study (more pitch weight) had max travel 1.060 x PDD's on the held-out fast
# class D road. So this study tunes on more roads of the three kinds that decide -- fast class B
# (pitch), fast class C (absorbed power), fast class D (travel) -- with seeds that no validation road
# uses, and minimizes the worst ratio to PDD of exactly those three metrics (a Pareto front of three
# objectives), with the other metrics of the report as constraints with a margin.
#
# Search: around six_axle_vs.yaml's weights (trial 0) and trial 4 of six_axle_direct.yaml, pitch and
# travel weights jointly; the route is a categorical choice: the default route (feedthrough auto: on a
# plant this large Dk free first, in the eliminated form, margin solve to a 1 % gap) or Dk free in the
# reduced form (feedthrough free, the form the pinned designs were recorded with), both from the
# Riccati gamma_opt; and the margin solve's back-off. A mixed H2/H-infinity base (as
# quarter_car_mixed_vs.yaml) is not in the space: a mixed file needs `structure: full`, one 45-state
# LMI instead of two mirror halves.
#
# Record (session 6, load 4-8 on the shared 2 cores; 2.3-7 min per trial, of which 43-330 s the
# synthesis: the Dk-free reduced-form route is the slow one, up to 5.5 min for gamma ~0.38). The
# study ran as a hand-steered local search, not as TPE: every trial was queued by hand (optuna
# `study.enqueue_trial`, the first five after a start that only created the study, the rest while it
# ran), because at this cost the budget was ~10 trials. Trials 0-2 and 5-8 are complete, 3 and 4
# (the default route at trial 0's / trial 4's weights, known from a semiactive run) were dropped
# before they ran, 7 is the trial interrupted by the stop after trial 6 (re-run as 8). The study was
# stopped by hand after trial 6 for the validation run below, and its outputs written by
#   semiactive tune experiments/configs/tune/six_axle_direct_refine.yaml -o DIR --resume --trials 8
# (validate_top 0: the held-out roads are simulated by the experiment file below instead). A plain
# rerun of this file samples TPE's own first trials instead of these.
#   trial  change from six_axle_vs.yaml (route: Dk free)       pitch  AP     travel  (worst tuning road / PDD)
#   0      none (= six_axle_direct.yaml's trial 0)              0.937  0.841  0.902   feasible
#   1      six_axle_direct.yaml's trial 4                       0.944  0.821  0.922   feasible
#   2      c_nom 6500, u 4e-5, pitch 1.3, roll 0.35, x_def 7    1.112  0.913  1.068   (every metric worse)
#   5      pitch 2                                              0.870  0.875  0.919   feasible, shipped
#   6      pitch 2, x_def 7.5                                   0.912  0.950  0.913   feasible
#   8      pitch 3, x_def 8, heave gain 1.25                    0.907  0.932  0.910   feasible
# Feasible Pareto front {0, 1, 5, 8}. The default route (feedthrough auto) at trial 0's weights, for
# comparison (semiactive run, same roads): pitch 0.964, absorbed power 0.948, heave 1-2 % worse: the
# route, not only the weights, decides. Trial 5, the front's best pitch and the only front member
# whose worst ratio over the six metrics stays below 0.92, beats PDD on every metric of the report on
# every tuning road and on all seven held-out roads (worst held-out ratios: absorbed power 0.959 on
# the fast class C road, travel 0.939 on the fast class D road, pitch 0.923 on the fast class B road):
#   semiactive run experiments/configs/six_axle_tuned_direct.yaml -o out/six_axle_tuned_direct
# It is shipped as synthesis/designs/six_axle_tuned_direct.yaml (the table of ratios is there).
name: six_axle_tuned_direct
description: >-
  Paper 6-axle vehicle, H-infinity in the direct scheme (K measuring x_def, v_def and v_s at every
  corner) tuned for the worst ratio to PDD of pitch, absorbed power and travel over fast class B, C
  and D roads, every other metric of the report below PDD's.

weights: ../../../synthesis/designs/six_axle_vs.yaml

vehicle:
  kind: six_axle
  name: paper_six_axle
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  nominal_damping: {log_uniform: [5000, 9500]}
  performance[u].weight.constant: {log_uniform: [2.0e-5, 8.0e-5]}
  performance[a_heave].weight.absorbed_power.gain: {log_uniform: [0.6, 1.6]}
  performance[a_pitch].weight.constant: {log_uniform: [0.7, 3.0]}
  performance[a_roll].weight.constant: {log_uniform: [0.2, 0.8]}
  performance[x_def].weight.constant: {log_uniform: [3.0, 12.0]}
  performance[tire_force].weight.constant: {log_uniform: [1.0e-5, 4.0e-5]}
  # six_axle_vs.yaml pins min_gamma: lmi (its record); every trial finds gamma_opt by Riccati instead
  solver.min_gamma: {categorical: [auto]}
  solver.feedthrough: {categorical: [auto, free]}
  solver.backoff: {log_uniform: [0.005, 0.05]}
  measurements:
    categorical:
      body_velocity:                    # six_axle_vs.yaml's sensors
        - {output: x_def, corners: all, noise: {constant: 1.0e-3}}
        - {output: v_def, corners: all, noise: {constant: 1.0e-2}}
        - {output: v_s, corners: all, noise: {constant: 1.0e-2}}
      body_velocity_quiet:
        - {output: x_def, corners: all, noise: {constant: 1.0e-3}}
        - {output: v_def, corners: all, noise: {constant: 1.0e-2}}
        - {output: v_s, corners: all, noise: {constant: 3.0e-3}}
      body_velocity_noisy:
        - {output: x_def, corners: all, noise: {constant: 1.0e-3}}
        - {output: v_def, corners: all, noise: {constant: 1.0e-2}}
        - {output: v_s, corners: all, noise: {constant: 3.0e-2}}

objectives:                             # the worst road, ratio to PDD
  - {metric: rms_pitch_accel, reference: PDD, aggregate: max}
  - {metric: absorbed_power_paper, reference: PDD, aggregate: max}
  - {metric: max_travel, reference: PDD, aggregate: max}

constraints:
  - {metric: rms_accel, reference: PDD, aggregate: max, max: 0.95}
  - {metric: rms_pitch_accel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: absorbed_power_paper, reference: PDD, aggregate: max, max: 0.98}
  - {metric: max_travel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: rms_roll_accel, reference: PDD, aggregate: max, max: 0.95}
  - {metric: rms_tire_force_ratio, reference: PDD, aggregate: max, max: 0.95}
  - {design: controller_fastest_pole, max: 2000}

roads:                                  # tuning roads (5 s each); seeds used by no validation road
  - kind: paper_figure9                 # the stand-in of the paper's roads (reported beside Table 2)
  - {kind: iso8608, name: tune_iso_C_coherent_18, road_class: C, length: 90, speed: 18, seed: 31,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 33,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25b, road_class: B, length: 125, speed: 25, seed: 35,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_C_coherent_25, road_class: C, length: 125, speed: 25, seed: 43,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_D_coherent_20, road_class: D, length: 100, speed: 20, seed: 41,
     fade_length: 2, right_track: coherent}

validation_roads:                       # held out: six_axle_direct.yaml's, never seen by the sampler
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
  - {kind: iso8608, name: val_iso_C_coherent_25, road_class: C, length: 125, speed: 25, seed: 306,
     fade_length: 2, right_track: coherent}

references:                             # PDD decides; skyhook (the best causal comfort law) for the record
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
synthesis: {}
controller: {scheme: direct}

sampler: tpe
sampler_options: {n_startup_trials: 8}
seed: 0
batch_size: 1
budget: {trials: 60, timeout: 3900}
workers: 1
validate_top: 0
