# The shipped 6-axle direct-scheme tuned design (synthesis/designs/six_axle_tuned_direct.yaml, trial 5
# of experiments/configs/tune/six_axle_direct_refine.yaml) beside PDD and continuous skyhook on the
# study's six tuning roads and its seven held-out validation roads (issue 8: "better than PDD on every
# metric of the report on the Figure 9 stand-in and on the ISO 8608 class C coherent road, and on
# validation roads"). About 10 min on 2 cores (one 6-axle synthesis, then 39 simulations).
#   semiactive run experiments/configs/six_axle_tuned_direct.yaml -o out/six_axle_tuned_direct
name: six_axle_tuned_direct
description: >-
  Paper 6-axle vehicle: the tuned direct-scheme H-infinity design against PDD and continuous skyhook
  on the tuning and the held-out roads of its study.
vehicles:
  - {kind: six_axle, name: paper_six_axle, damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}}
roads:
  # tuning roads of the study
  - kind: paper_figure9
  - {kind: iso8608, name: tune_iso_C_coherent_18, road_class: C, length: 90, speed: 18, seed: 31, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 33, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_B_coherent_25b, road_class: B, length: 125, speed: 25, seed: 35, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_C_coherent_25, road_class: C, length: 125, speed: 25, seed: 43, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: tune_iso_D_coherent_20, road_class: D, length: 100, speed: 20, seed: 41, fade_length: 2, right_track: coherent}
  # held out (never seen by the sampler); the first is reproduce's ISO C coherent road
  - {kind: iso8608, name: val_iso_C_coherent_20_reproduce, road_class: C, length: 100, speed: 20, seed: 2, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_B_coherent_25, road_class: B, length: 125, speed: 25, seed: 201, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_C_coherent_12, road_class: C, length: 60, speed: 12, seed: 202, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_D_coherent_10, road_class: D, length: 50, speed: 10, seed: 203, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_B_coherent_12, road_class: B, length: 60, speed: 12, seed: 204, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_D_coherent_20, road_class: D, length: 100, speed: 20, seed: 205, fade_length: 2, right_track: coherent}
  - {kind: iso8608, name: val_iso_C_coherent_25, road_class: C, length: 125, speed: 25, seed: 306, fade_length: 2, right_track: coherent}
controllers:
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}
  - {name: hinf, params: {design: six_axle_tuned_direct, scheme: direct}, label: Hinf_direct_tuned_six_axle}
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
