# Tuning study of the paper's 6-axle vehicle's H-infinity weights in the DIRECT (clipped-optimal)
# scheme: K reads the real truck's sensors at its twelve corners and its force commands are clipped by
# the twelve semi-active dampers (issue 8).
#
#   semiactive tune experiments/configs/tune/six_axle_direct.yaml -o out/tune_six_axle_direct
#
# Why the direct scheme: in the paper's scheme (six_axle.yaml / six_axle_refine.yaml here) K drives an
# unconstrained model, so the real truck's pitch and peak travel are not fed back, and the tuned design
# missed PDD by +0.7 % absorbed power on reproduce's ISO C coherent road, +3 % pitch on a fast class B
# road and +6 % travel on a fast class D road; no trial of the refinement study was feasible.
#
# K measures, at every corner, deflection and its rate and the body vertical velocity v_s above the
# corner (the information of the ideal skyhook family, the best comfort reference: see
# six_axle_vs.yaml), with the v_s noise a categorical choice. The base is the shipped six_axle.yaml;
# its pinned LMI route (Dk free) is replaced by the default route (Riccati gamma_opt; a strictly
# proper K that comes out unstable is re-solved with Dk free), which is faster and, for
# six_axle_vs.yaml's weights in this scheme, better: 0.445 / 0.811 m/s^2 RMS heave on the Figure 9
# stand-in / reproduce's ISO C coherent road against 0.477 / 0.869 on the pinned route.
#
# Objectives: RMS heave acceleration at the CG (mean over the tuning roads of the ratio to the best
# reference law there, skyhook in practice) and absorbed power (the WORST ratio to PDD over the tuning
# roads). Feasible means every metric of the report at least 2 % below PDD's (pitch 1 %) on every
# tuning road, so that the road-to-road spread of a few per cent does not turn a win into a loss on a
# held-out road. The validation roads (other seeds, speeds and classes, among them reproduce's ISO C
# coherent 20 m/s seed 2 road and the held-out roads of six_axle_refine.yaml) are never seen by the
# sampler.
#
# Record (session 5, load 5-9 on the shared 2 cores, 1.5-3.5 min per trial): 16 trials on the wide
# box with the base's pinned LMI route (the file did not yet override it), then 11 trials of this
# file in 1649 s (the wall budget); 3 of the 11 feasible (trials 0, 1, 4), front {0, 1}. Trial 0 was
# queued by hand before the first ask (optuna `study.enqueue_trial`) with six_axle_vs.yaml's weights
# and sensors, the study's starting point; a plain rerun of this file samples another trial 0. It is
# the best comfort design and the one validated, and it is NOT shipped: on the held-out class B
# coherent road at 25 m/s (seed 201) its RMS pitch acceleration is 1.002 x PDD's. On every other road
# (Figure 9 stand-in, reproduce's ISO C coherent road, the other held-out roads) it beats PDD on every
# metric of the report by >= 6 %; it is 1.12-1.22 x continuous skyhook's RMS heave on the ISO roads
# (0.996 x on the Figure 9 stand-in). Re-synthesized with the later default route (plants above 16
# states solve with Dk free first, margin to 1 %; synthesis/lmi.py), the same weights give pitch
# 1.031 x PDD's on that road (semiactive run of trial 0's weights file on the study's roads, end of
# session 5): the route, not only the weights, decides this near-tie.
name: six_axle_tuned_direct
description: >-
  Paper 6-axle vehicle, H-infinity in the direct scheme (K measuring x_def, v_def and v_s at every
  corner) tuned against PDD on every metric and the best of passive, ADD, PDD and skyhook on heave.

weights: ../../../synthesis/designs/six_axle.yaml

vehicle:
  kind: six_axle
  name: paper_six_axle
  damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}

space:
  # Narrowed once, after 16 trials on the wide box (nominal_damping 3000-15000, u 1e-5-3e-4,
  # absorbed-power gain 0.5-4, pitch 0.3-15, roll 0.15-6, x_def 0.5-15, tyre force 3e-6-6e-5; those
  # trials ran on the base file's pinned LMI route, see below): the box is centred on
  # six_axle_vs.yaml's weights (c_nom 7000, u 3e-5, gain 1, pitch 1, roll 0.5, x_def 5, tyre 2e-5),
  # which on the default route beat every trial of the wide box on the Figure 9 stand-in.
  nominal_damping: {log_uniform: [4500, 11000]}
  performance[u].weight.constant: {log_uniform: [1.2e-5, 1.0e-4]}
  performance[a_heave].weight.absorbed_power.gain: {log_uniform: [0.5, 2.0]}
  performance[a_pitch].weight.constant: {log_uniform: [0.5, 4.0]}
  performance[a_roll].weight.constant: {log_uniform: [0.2, 1.5]}
  performance[x_def].weight.constant: {log_uniform: [2.0, 12.0]}
  performance[tire_force].weight.constant: {log_uniform: [7.0e-6, 5.0e-5]}
  # The base file pins the LMI route to gamma_opt with Dk free (for the paper's scheme); every trial
  # here synthesizes on the default route instead (one choice, so that the best weights files carry it).
  solver:
    categorical:
      default_route: {min_gamma: auto, feedthrough: auto}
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

objectives:
  - {metric: rms_accel, reference: best_causal, aggregate: mean}
  - {metric: absorbed_power_paper, reference: PDD, aggregate: max}

constraints:
  - {metric: rms_accel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: absorbed_power_paper, reference: PDD, aggregate: max, max: 0.98}
  - {metric: rms_pitch_accel, reference: PDD, aggregate: max, max: 0.99}
  - {metric: rms_roll_accel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: max_travel, reference: PDD, aggregate: max, max: 0.98}
  - {metric: rms_tire_force_ratio, reference: PDD, aggregate: max, max: 0.98}
  - {design: controller_fastest_pole, max: 2000}

roads:                                  # tuning roads (5 s each); seeds used nowhere else
  - kind: paper_figure9                 # the stand-in of the paper's roads (reported beside Table 2)
  - {kind: iso8608, name: tune_iso_C_coherent_18, road_class: C, length: 90, speed: 18, seed: 31,
     fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 33,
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
  - {kind: iso8608, name: val_iso_C_coherent_25, road_class: C, length: 125, speed: 25, seed: 306,
     fade_length: 2, right_track: coherent}

references:
  - {name: passive, params: {c: 5000}, label: Passive}
  - {name: add, label: ADD}
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}

simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
synthesis: {}       # route: the space's solver choice; the mirror halves solved one after the other
controller: {scheme: direct}

sampler: tpe
sampler_options: {n_startup_trials: 6}
seed: 0
batch_size: 1
# About 2 min per trial at load 3-5 on the shared 2 cores: the wall-time budget ends the search, the
# trial budget is an upper bound; --resume continues it.
budget: {trials: 30, timeout: 1200}
workers: 1
validate_top: 1
