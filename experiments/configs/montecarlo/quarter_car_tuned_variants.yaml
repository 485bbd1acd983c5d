# The tuned H-infinity designs against continuous skyhook (c_max, the best causal law on RMS) and PDD
# (the best on absorbed power) over 200 random roads no tuning study saw, vehicle and sensors varied.
name: quarter_car_tuned_vs_best_causal_variants
description: Paper quarter car; ISO 8608 class B-D roads at 8-25 m/s; payload, tyre stiffness, damper lag and sensor noise varied.
vehicle: {kind: quarter_car}
controllers:
  - {name: passive, params: {c: 5000}}
  - {name: pdd}
  - {name: skyhook_continuous}
  - {name: lq}                   # clipped-optimal LQ (controllers.lq): the best causal RMS law on reproduce's roads
  - {name: hinf, params: {design: quarter_car_tuned_direct, scheme: direct}, label: Hinf_direct_tuned}
  - {name: hinf, params: {design: quarter_car_tuned}, label: Hinf_tuned}
roads:
  count: 200
  seed: 7031
  iso_class: {distribution: choice, values: [B, C, D], p: [0.25, 0.5, 0.25]}
  speed: {distribution: uniform, low: 8.0, high: 25.0}
  length: 130.0
variants:
  sprung_mass: {distribution: normal, mean: 2250.0, std: 150.0}
  tire_stiffness: {distribution: uniform, low: 450000.0, high: 550000.0}
  damper_bandwidth_hz: {distribution: uniform, low: 15.0, high: 60.0}
sensor_noise:
  a_s: {distribution: uniform, low: 0.0, high: 0.05}
  v_def: {distribution: uniform, low: 0.0, high: 0.005}
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3}
chunk_size: 20
