# 5 controllers x 200 random scenarios of the paper's quarter car (issue 12's 1000-case study).
name: quarter_car_robustness
description: Paper quarter car; ISO 8608 class B-D roads at 8-25 m/s; payload, tyre stiffness, damper lag and sensor noise varied.
vehicle: {kind: quarter_car}
controllers:
  - {name: passive, params: {c: 5000}}
  - {name: skyhook}
  - {name: add}
  - {name: pdd}
  - {name: hinf, params: {design: quarter_car}}
roads:
  count: 200
  seed: 2026
  iso_class: {distribution: choice, values: [B, C, D], p: [0.25, 0.5, 0.25]}
  speed: {distribution: uniform, low: 8.0, high: 25.0}     # [m/s]
  length: 130.0                                           # [m], >= 5 s at the top speed
variants:
  sprung_mass: {distribution: normal, mean: 2250.0, std: 150.0}        # [kg], payload
  tire_stiffness: {distribution: uniform, low: 450000.0, high: 550000.0}  # [N/m]
  damper_bandwidth_hz: {distribution: uniform, low: 15.0, high: 60.0}  # [Hz], MR damper lag
sensor_noise:                                                          # white noise on the sampled measurements
  a_s: {distribution: uniform, low: 0.0, high: 0.05}                   # [m/s^2], body accelerometer
  v_def: {distribution: uniform, low: 0.0, high: 0.005}                # [m/s], differentiated travel sensor
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3}
chunk_size: 20
