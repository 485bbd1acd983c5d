# Mixed H2 / H-infinity weights for the paper's quarter car in the DIRECT scheme (K reads the car's
# sensors, its force command is clipped by the semi-active damper), the base of the tuning study
#   semiactive tune experiments/configs/tune/quarter_car_mixed_direct.yaml -o out/tune_quarter_car_mixed
# Not tuned itself: the weights of quarter_car_tuned_direct.yaml (its H-infinity channel, every
# entry below without `norm: h2`) plus an H2 channel whose weights are those of the clipped LQ law
# (controllers/lq.py defaults), so that the design minimizes what LQ minimizes,
#
#     minimize  ||[x_r; noises] -> [a_s; 10 x_def; 1e-4 u]||_2   (RMS acceleration, travel, force on a
#                                                       road whose velocity is white noise)
#     subject to ||w -> z_hinf||_inf <= 1                 (the tuned direct design's weighted objectives)
#
# with K measuring deflection, its rate and the absolute body velocity v_s (what ideal skyhook and
# the LQ_vs reference of quarter_car_tuned_vs_lq.yaml measure). The H2 channel is driven by the road
# AND the sensor noises, as in LQG: K is then strictly proper (a feedthrough would make the H2 norm
# infinite) and its estimator is as fast as the noise levels allow. Driven by the road only, the H2
# optimum is a high-gain observer (closed-loop modes up to ~10^4 rad/s in the first study's trials).
# `semiactive synth quarter_car_mixed_vs` prints both channels' certified norms.
name: quarter_car_mixed_vs
description: >-
  Paper quarter car, direct scheme, mixed H2/H-inf: the clipped-LQ cost as H2 objective under the
  H-inf weights of quarter_car_tuned_direct; K measures x_def, v_def and v_s.
plant:
  kind: quarter_car
  parameters: {}
nominal_damping: 5176.193856174835
disturbances:
- input: x_r
  weight:
    integrator: {gain: 0.05, corner: 0.25426520429532107}
performance:
# H-infinity channel: quarter_car_tuned_direct.yaml's entries (named, so that a tuning path such as
# performance[z_u].weight... selects one entry although u appears twice).
- {output: a_s, name: z_a_s, weight: {absorbed_power: {gain: 2.4775795901815636}}}
- {output: x_def, name: z_x_def, weight: {constant: 19.49289016188104}}
- {output: tire_force, name: z_tire_force, weight: {constant: 1.3737526550119321e-06}}
- output: u
  name: z_u
  weight:
    makeweight: {dcgain: 1.7993447238664616e-05, crossover: [1097.2, 0.00025], hfgain: 0.0010069951415205376,
                 order: 1}
# H2 channel: the clipped LQ law's cost, integral a_s^2 + 100 x_def^2 + 1e-8 u^2.
- {output: a_s, name: z_a_rms, weight: {constant: 1.0}, norm: h2}
- {output: x_def, name: z_x_def_h2, weight: {constant: 10.0}, norm: h2}
- {output: u, name: z_u_h2, weight: {constant: 1.0e-4}, norm: h2}
measurements:
- output: x_def
  noise: {constant: 0.001}
- output: v_def
  noise: {constant: 0.01}
- output: v_s
  noise: {constant: 0.003}
objective:
  minimize: {h2: 1.0}
  bounds: {hinf: 1.0}
  inputs: {h2: [x_r, n_x_def, n_v_def, n_v_s]}
solver: {}
