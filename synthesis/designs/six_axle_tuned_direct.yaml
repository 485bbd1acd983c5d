# Tuned H-infinity weights for the paper's 6-axle vehicle in the DIRECT scheme (K reads, at every
# corner, deflection x_def, its rate v_def and the body vertical velocity v_s above the corner; its
# twelve force commands are clipped by the twelve semi-active dampers), found by
#   semiactive tune experiments/configs/tune/six_axle_direct_refine.yaml -o out/tune_six_axle_direct_refine
# (trial 5; the study's record is in that file and below). Use it as
#   controllers: [{name: hinf, params: {design: six_axle_tuned_direct, scheme: direct}}]
#
# What it is: six_axle_vs.yaml's weights and sensors with the pitch weight doubled (1 -> 2), solved
# with gamma_opt from the Riccati iteration and Dk free in the reduced LMI form (solver below; the
# default route, feedthrough auto, gives another K at the same gamma that is 3-10 % worse in this
# loop: trial 0 of the study against six_axle_direct.yaml's trial 0). gamma = 0.3802 (gamma_opt
# 0.3764, certified 0.3766); the pitch weight does not set the norm, it changes which K the margin
# solve returns. Controller order 45, fastest pole 695 rad/s.
#
# Result (issue 8: "better than PDD on every metric of the report on the Figure 9 stand-in and on
# the ISO 8608 class C coherent road, and on validation roads"): it beats PDD on every metric of the
# report on all 13 roads of its study, the 6 tuning roads and the 7 held-out ones (reproduce's ISO C
# coherent 20 m/s seed-2 road among the held-out ones), with >= 4 % margin. Ratio to PDD (< 1 is
# better): RMS heave acceleration at the CG / absorbed power (paper) / RMS pitch acceleration /
# RMS roll acceleration / max travel / RMS tyre-force ratio; last column RMS heave against continuous
# skyhook (c_max, the best causal comfort law on these roads):
#   road                                      heave  AP     pitch  roll   travel tyre   | heave/skyhook
#   paper_figure9 (Figure 9 stand-in) [tune]  0.651  0.729  0.866  0.727  0.901  0.754  | 0.998
#   ISO C coherent 18 m/s seed 31 [tune]      0.836  0.875  0.824  0.733  0.805  0.716  | 1.217
#   ISO B coherent 25 m/s seed 33 [tune]      0.712  0.696  0.868  0.765  0.762  0.787  | 1.249
#   ISO B coherent 25 m/s seed 35 [tune]      0.702  0.851  0.837  0.714  0.751  0.735  | 1.228
#   ISO C coherent 25 m/s seed 43 [tune]      0.698  0.786  0.852  0.705  0.766  0.759  | 1.257
#   ISO D coherent 20 m/s seed 41 [tune]      0.722  0.670  0.870  0.772  0.919  0.747  | 1.251
#   ISO C coherent 20 m/s seed 2 [held out; reproduce's road]
#                                             0.733  0.804  0.775  0.741  0.779  0.733  | 1.198
#   ISO B coherent 25 m/s seed 201 [held out] 0.658  0.642  0.923  0.664  0.734  0.742  | 1.193
#   ISO C coherent 12 m/s seed 202 [held out] 0.633  0.467  0.721  0.696  0.752  0.741  | 1.200
#   ISO D coherent 10 m/s seed 203 [held out] 0.683  0.582  0.832  0.817  0.824  0.763  | 1.113
#   ISO B coherent 12 m/s seed 204 [held out] 0.672  0.471  0.758  0.761  0.773  0.740  | 1.121
#   ISO D coherent 20 m/s seed 205 [held out] 0.661  0.599  0.775  0.699  0.939  0.747  | 1.190
#   ISO C coherent 25 m/s seed 306 [held out] 0.803  0.959  0.793  0.784  0.837  0.768  | 1.213
# (semiactive run experiments/configs/six_axle_tuned_direct.yaml: 5 s, dt 1e-4 s, controller 1 kHz,
# 2000-40000 N s/m ideal damper; the tuning rows are also the study's own evaluation of trial 5.)
# The closest calls are on held-out roads: absorbed power 0.959 on the fast class C road, travel
# 0.939 on the fast class D road, pitch 0.923 on the fast class B road -- the three the study's
# tuning roads were chosen to represent. It does NOT beat continuous skyhook on RMS heave on any ISO
# road (11-26 % above it; a tie, 0.998, on the Figure 9 stand-in): against PDD it wins everything,
# against the best causal comfort law it does not win comfort.
#
# The study's record (written by semiactive tune):
# Tuned by `semiactive tune experiments/configs/tune/six_axle_direct_refine.yaml` (Optuna study
#     'six_axle_tuned_direct', sampler tpe, seed 0): trial 5 of 8 finished (2 failed), on the
#     feasible Pareto front.
# Vehicle paper_six_axle; tuning roads: paper_figure9, tune_iso_C_coherent_18,
#     tune_iso_B_coherent_25, tune_iso_B_coherent_25b, tune_iso_C_coherent_25,
#     tune_iso_D_coherent_20; held-out validation roads: val_iso_C_coherent_20_reproduce,
#     val_iso_B_coherent_25, val_iso_C_coherent_12, val_iso_D_coherent_10, val_iso_B_coherent_12,
#     val_iso_D_coherent_20, val_iso_C_coherent_25.
# Parameters: nominal_damping = 7000, performance[u].weight.constant = 3e-05,
#     performance[a_heave].weight.absorbed_power.gain = 1, performance[a_pitch].weight.constant =
#     2, performance[a_roll].weight.constant = 0.5, performance[x_def].weight.constant = 5,
#     performance[tire_force].weight.constant = 2e-05, solver.min_gamma = auto, solver.feedthrough
#     = free, solver.backoff = 0.01, measurements = body_velocity
# Objectives (tuning roads): rms_pitch_accel/PDD (max) = 0.8695, absorbed_power_paper/PDD (max) =
#     0.8750, max_travel/PDD (max) = 0.9188
# Constraints: rms_accel/PDD (max) <= 0.95 (margin 0.114), rms_pitch_accel/PDD (max) <= 0.98
#     (margin 0.11), absorbed_power_paper/PDD (max) <= 0.98 (margin 0.105), max_travel/PDD (max) <=
#     0.98 (margin 0.0612), rms_roll_accel/PDD (max) <= 0.95 (margin 0.178),
#     rms_tire_force_ratio/PDD (max) <= 0.95 (margin 0.163), controller_fastest_pole <= 2000
#     (margin 1.3e+03)
name: six_axle_tuned_direct
description: >-
  Paper 6-axle vehicle, direct scheme: H-infinity K measuring x_def, v_def and v_s at every corner,
  tuned to beat PDD on every metric of the report on fast class B, C and D roads (trial 5 of
  six_axle_direct_refine.yaml).
plant:
  kind: six_axle
  parameters: {}
nominal_damping: 7000.0
disturbances:
- corners: all
  input: x_r
  weight:
    integrator:
      gain: 0.05
      corner: 0.6
performance:
- output: a_heave
  weight:
    absorbed_power:
      gain: 1.0
- output: a_pitch
  weight:
    constant: 2.0
- output: a_roll
  weight:
    constant: 0.5
- corners: all
  output: x_def
  weight:
    constant: 5.0
- corners: all
  output: tire_force
  weight:
    constant: 2.0e-05
- corners: all
  output: u
  weight:
    constant: 3.0e-05
measurements:
- corners: all
  output: x_def
  noise:
    constant: 0.001
- corners: all
  output: v_def
  noise:
    constant: 0.01
- corners: all
  output: v_s
  noise:
    constant: 0.01
structure: mirror
solver:
  min_gamma: auto
  feedthrough: free
  backoff: 0.01
