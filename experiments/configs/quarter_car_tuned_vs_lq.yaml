# Are the tuned direct H-infinity and mixed H2/H-infinity designs better than clipped LQ with the same
# information? (issues 8, 9)
#   semiactive run experiments/configs/quarter_car_tuned_vs_lq.yaml -o out/tuned_vs_lq
# The roads are those of `semiactive reproduce` (the Figure 5 stand-in is a tuning road of the design,
# the two ISO roads are not).
name: quarter_car_tuned_vs_lq
description: >-
  The tuned direct-scheme H-infinity and mixed H2/H-infinity designs against clipped-optimal LQ reading the full state and LQ
  with a Kalman predictor from the same sensors as K (deflection, its rate and v_s, or a body
  accelerometer), beside PDD and continuous skyhook, on the quarter-car roads of reproduce.
vehicles:
  - {kind: quarter_car, name: paper_quarter_car, damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}}
roads:
  - {kind: paper_figure5, speed: 10}
  - {kind: iso8608, name: iso8608_C, road_class: C, length: 100, speed: 20, seed: 1, fade_length: 2}
  - {kind: iso8608, name: iso8608_B_12, road_class: B, length: 60, speed: 12, seed: 3, fade_length: 2}
controllers:
  - {name: pdd, label: PDD}
  - {name: skyhook_continuous, label: Skyhook}
  - {name: skyhook_continuous, params: {c_sky: 20000.0}, label: SkyhookC_tuned}
  - {name: lq, label: LQ_full}
  - {name: lq, params: {measurements: [x_def, v_def, v_s], measurement_noise: 0.003}, label: LQ_vs}
  - {name: lq, params: {measurements: [x_def, v_def, a_s], measurement_noise: 0.01}, label: LQ_as}
  - {name: hinf, params: {design: quarter_car_tuned_direct, scheme: direct}, label: Hinf_tuned_direct}
  - {name: hinf, params: {design: quarter_car_tuned_mixed, scheme: direct}, label: Mixed_tuned_direct}
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
