# The tuned direct H-infinity and mixed H2/H-infinity designs against continuous skyhook (c_max),
# clipped LQ and PDD over 200 random roads
# that no tuning study saw (nominal vehicle, ideal sensors: the information the designs assumed).
name: quarter_car_tuned_vs_best_causal
description: Paper quarter car; ISO 8608 class B-D roads at 8-25 m/s; nominal vehicle.
vehicle: {kind: quarter_car}
controllers:
  - {name: passive, params: {c: 5000}}
  - {name: pdd}
  - {name: skyhook_continuous}
  - {name: lq}                   # clipped-optimal LQ (controllers.lq): the best causal RMS law on reproduce's roads
  - {name: hinf, params: {design: quarter_car_tuned_direct, scheme: direct}, label: Hinf_direct_tuned}
  - {name: hinf, params: {design: quarter_car_tuned_mixed, scheme: direct}, label: Hinf_mixed_tuned}
  - {name: lq, params: {measurements: [x_def, v_def, v_s], measurement_noise: 0.003}, label: LQ_vs}
  - {name: hinf, params: {design: quarter_car_tuned}, label: Hinf_tuned}
roads:
  count: 200
  seed: 7031
  iso_class: {distribution: choice, values: [B, C, D], p: [0.25, 0.5, 0.25]}
  speed: {distribution: uniform, low: 8.0, high: 25.0}
  length: 130.0
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3}
chunk_size: 20
