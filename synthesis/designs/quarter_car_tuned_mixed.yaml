# Tuned MIXED H2/H-infinity weights for the paper's quarter car in the DIRECT scheme (K fed by the car's
# own sensors, its force command clipped by the semi-active damper), found by
#   semiactive tune experiments/configs/tune/quarter_car_mixed_direct.yaml -o out/tune_quarter_car_mixed
# (100 trials, TPE, seed 0, 27 min on 2 cores at load 6-8). Base: quarter_car_mixed_vs.yaml (the H2
# objective is the clipped LQ law's cost, the H-infinity constraint the weights of
# quarter_car_tuned_direct.yaml). Use it as
#   controllers: [{name: hinf, params: {design: quarter_car_tuned_mixed, scheme: direct}}]
#
# What K is: the H-infinity bound (2.708) does not bind at this point -- the certified H-infinity norm
# of that channel is 0.597, 17 % above the channel's own optimum 0.512 -- so K is the H2 (LQG-like)
# optimum of the tuned prices and noise levels, strictly proper, 9 states, fastest pole 708 rad/s.
# Information: deflection, its rate and the absolute body velocity v_s (noise 2.4e-3 m/s in the
# design), what ideal skyhook and the LQ_vs reference measure.
#
# Why trial 83: of the five Pareto designs the study re-evaluated on its six held-out validation
# roads, it is the only one that beats the best reference law on absorbed power on all six (worst
# 0.944) while its worst RMS ratio is within 1 % of the best reference law there (1.010, against
# clipped LQ with the FULL state; record below). Against continuous skyhook (c_max, the best of the skyhook family there) it is 1.6-5.7 % better
# on RMS on all six. That choice used the validation roads, so the roads of `semiactive reproduce`
# (never seen by the study, except the Figure 5 stand-in, a tuning road) are the test:
#   semiactive run on those roads (5 s, dt 1e-4 s, controller 1 kHz, 2000-40000 N s/m damper),
#   RMS body acceleration [m/s^2] / absorbed power [W]:
#   road                        this design      quarter_car_tuned_direct  cont. skyhook c_max  clipped LQ (v_s)  clipped LQ (full)  PDD
#   paper_figure5 (tuning)      2.900 / 6.350    2.922 / 6.353             3.099 / 8.208        3.000 / 8.842     2.912 / 8.092      3.378 / 6.652
#   ISO C 20 m/s seed 1         0.7627 / 0.3605  0.7843 / 0.3700           0.7662 / 0.4549      0.7556 / 0.4582   0.7616 / 0.4504    1.032 / 0.3782
#   ISO B 12 m/s seed 3         0.3044 / 0.05454 0.3100 / 0.05537          0.3047 / 0.06979     0.2981 / 0.06817  0.3077 / 0.06983   0.4106 / 0.06157
# Of these laws it has the lowest absorbed power on all three roads, and it beats every classical law
# (the skyhook family, PDD; tuned continuous skyhook / hybrid at c_sky 20000 are 3.349 / 0.8588 / 0.3265)
# on RMS on all three -- on the ISO B road by only 0.1 %. The paper-scheme H-infinity designs of
# `semiactive reproduce` absorb less (the shipped quarter_car.yaml: 6.321 / 0.3519 / 0.05411 W) at
# 12-18 % more RMS acceleration (3.257 / 0.9035 / 0.3418); in reproduce's 21 laws this design has the
# lowest RMS on the Figure 5 stand-in and the ISO B road, and is second to full-state LQ (0.1 %) on ISO C. It is better than the tuned direct
# H-infinity design on both metrics on all three. It does NOT beat clipped LQ with the same sensors on
# RMS on the two ISO roads (+0.9 %, +2.1 %), at 21 % and 20 % less absorbed power.
#
# The study's record (written by semiactive tune):
# Tuned by `semiactive tune experiments/configs/tune/quarter_car_mixed_direct.yaml` (Optuna study
#     'quarter_car_tuned_mixed', sampler tpe, seed 0): trial 83 of 100 finished (13 failed), on the
#     feasible Pareto front.
# Vehicle paper_quarter_car; tuning roads: paper_figure5, tune_iso_B_12, tune_iso_B_20,
#     tune_iso_C_15, tune_iso_C_22; held-out validation roads: val_iso_B_10, val_iso_B_25,
#     val_iso_C_10, val_iso_C_25, val_iso_D_10, val_iso_D_25.
# Parameters: nominal_damping = 3918, performance[z_x_def_h2].weight.constant = 0.7916,
#     performance[z_u_h2].weight.constant = 0.00011, objective.bounds.hinf = 2.708,
#     disturbances[x_r].weight.integrator.corner = 2.094, measurements[x_def].noise.constant =
#     0.001047, measurements[v_def].noise.constant = 0.01991, measurements[v_s].noise.constant =
#     0.002395, solver.backoff = 0.04821
# Objectives (tuning roads): rms_accel/best_causal (max) = 1.0331, absorbed_power_paper/best_causal
#     (max) = 1.0833
# Constraints: max_travel/PDD (max) <= 1.05 (margin 0.131), rms_tire_force_ratio/PDD (max) <= 1.05
#     (margin 0.014), controller_fastest_pole <= 2000 (margin 1.29e+03)
# Re-evaluated (ratio to the best reference law on each road and metric; < 1 is better):
#   paper_figure5 [tuning]: rms_accel 0.996 (LQ_full), absorbed_power_paper 0.955 (PDD), max_travel
#     1.042 (LQ_vs), rms_tire_force_ratio 1.132 (LQ_full)
#   tune_iso_B_12 [tuning]: rms_accel 1.033 (LQ_vs), absorbed_power_paper 0.899 (SkyhookC_tuned),
#     max_travel 1.006 (Passive), rms_tire_force_ratio 1.166 (LQ_vs)
#   tune_iso_B_20 [tuning]: rms_accel 0.998 (LQ_full), absorbed_power_paper 1.083 (PDD), max_travel
#     1.119 (LQ_full), rms_tire_force_ratio 1.141 (ADD)
#   tune_iso_C_15 [tuning]: rms_accel 0.970 (LQ_full), absorbed_power_paper 0.931 (PDD), max_travel
#     1.128 (LQ_vs), rms_tire_force_ratio 1.082 (LQ_full)
#   tune_iso_C_22 [tuning]: rms_accel 0.980 (LQ_vs), absorbed_power_paper 0.829 (SkyhookC_tuned),
#     max_travel 1.225 (LQ_vs), rms_tire_force_ratio 1.078 (LQ_vs)
#   val_iso_B_10 [validation]: rms_accel 0.989 (LQ_full), absorbed_power_paper 0.813 (PDD),
#     max_travel 1.153 (Skyhook), rms_tire_force_ratio 1.080 (LQ_full)
#   val_iso_B_25 [validation]: rms_accel 0.975 (LQ_full), absorbed_power_paper 0.930 (PDD),
#     max_travel 1.219 (Skyhook_onoff), rms_tire_force_ratio 1.094 (LQ_full)
#   val_iso_C_10 [validation]: rms_accel 1.010 (LQ_full), absorbed_power_paper 0.928 (PDD),
#     max_travel 1.027 (SkyhookC_tuned), rms_tire_force_ratio 1.119 (LQ_full)
#   val_iso_C_25 [validation]: rms_accel 0.999 (LQ_vs), absorbed_power_paper 0.894 (PDD),
#     max_travel 1.183 (LQ_vs), rms_tire_force_ratio 1.092 (LQ_vs)
#   val_iso_D_10 [validation]: rms_accel 0.983 (LQ_full), absorbed_power_paper 0.912 (PDD),
#     max_travel 1.220 (Skyhook_onoff), rms_tire_force_ratio 1.077 (LQ_full)
#   val_iso_D_25 [validation]: rms_accel 1.005 (LQ_vs), absorbed_power_paper 0.944
#     (SkyhookC_tuned), max_travel 1.267 (Skyhook_onoff), rms_tire_force_ratio 1.106 (LQ_vs)
#
name: quarter_car_tuned_mixed
description: >-
  Paper quarter car, direct scheme, mixed H2/H-inf tuned (worst case over five roads) against the best of the
  skyhook family, PDD and clipped LQ; K measures x_def, v_def and v_s.
plant:
  kind: quarter_car
  parameters: {}
nominal_damping: 3917.834779405881
disturbances:
- input: x_r
  weight:
    integrator:
      gain: 0.05
      corner: 2.0941651148759632
performance:
- output: a_s
  weight:
    absorbed_power:
      gain: 2.4775795901815636
  name: z_a_s
- output: x_def
  weight:
    constant: 19.49289016188104
  name: z_x_def
- output: tire_force
  weight:
    constant: 1.3737526550119321e-06
  name: z_tire_force
- output: u
  weight:
    makeweight:
      dcgain: 1.7993447238664616e-05
      crossover:
      - 1097.2
      - 0.00025
      hfgain: 0.0010069951415205376
      order: 1
  name: z_u
- output: a_s
  weight:
    constant: 1.0
  name: z_a_rms
  norm: h2
- output: x_def
  weight:
    constant: 0.7916468815631509
  name: z_x_def_h2
  norm: h2
- output: u
  weight:
    constant: 0.00011004366141897904
  name: z_u_h2
  norm: h2
measurements:
- output: x_def
  noise:
    constant: 0.0010474665477388633
- output: v_def
  noise:
    constant: 0.019913719448323368
- output: v_s
  noise:
    constant: 0.002394829272290749
solver:
  backoff: 0.04821064782196159
objective:
  minimize:
    h2: 1.0
  bounds:
    hinf: 2.708121580839496
  inputs:
    h2:
    - x_r
    - n_x_def
    - n_v_def
    - n_v_s
