# Tuned H-infinity weights for the paper's quarter car in the DIRECT scheme (K fed by the car's own
# sensors, its force command clipped by the semi-active damper), found by
#   semiactive tune experiments/configs/tune/quarter_car_direct.yaml -o out/tune_quarter_car_direct
# (160 trials, TPE, seed 0, 39 min on 2 cores at load 6-12). The objectives are the WORST ratio over
# five tuning roads to the best reference law on each road (continuous skyhook at c_max on RMS, PDD
# on absorbed power). Use it as
#   controllers: [{name: hinf, params: {design: quarter_car_tuned_direct, scheme: direct}}]
# It replaces the earlier direct design (trial 56 of quarter_car_schemes.yaml: three roads, mean
# objective), which lost RMS to skyhook by 3-4 % on reproduce's roads.
#
# Information: K measures deflection, its rate and the absolute body velocity v_s (noise level
# 3e-3 m/s in the design) -- what ideal skyhook measures (perfect v_s in simulation).
#
# Why trial 97: of the 19 Pareto designs, re-evaluated on the six held-out validation roads, it is
# the only one that beats the best causal law on RMS acceleration on all six AND on absorbed power on
# all six (worst ratios 0.998 and 0.989, record below). On the tuning roads it beats skyhook on RMS
# on all five (worst 0.973) and PDD on absorbed power on four (tune_iso_B_20: 1.14x PDD).
# On the roads of `semiactive reproduce` (not tuning roads, except the Figure 5 stand-in), against
# the same laws (semiactive run, 5 s, dt 1e-4 s, controller 1 kHz; synthesis of commit b605097):
#   road                          RMS accel vs skyhook   absorbed power vs PDD   vs PDD: RMS / AP
#   paper_figure5 (tuning road)   0.943                  0.955                   -13.5 % / -4.5 %
#   ISO 8608 C 20 m/s seed 1      1.024                  0.978                   -24.0 % / -2.2 %
#   ISO 8608 B 12 m/s seed 3      1.017                  0.899                   -24.5 % / -10.1 %
# So on those two roads it is within 2.5 % of skyhook on RMS while beating PDD on absorbed power:
# the road-to-road spread of the ratio to skyhook (0.95-1.02 over the 13 roads above) is as large
# as the margin. It does not reach the paper's -23 % absorbed power against PDD on the Figure 5
# stand-in (-4.5 %).
# Synthesis: Dk free (solver.feedthrough) and the LMI route to gamma_opt
# (solver.min_gamma below), as in the study; strictly proper, or on the Riccati route, this design
# loses 3-7 % RMS acceleration (an H-infinity controller at a given gamma is not unique).
#
# The study's record (written by semiactive tune; its numbers are from the synthesis of commit fdff444):
# Tuned by `semiactive tune experiments/configs/tune/quarter_car_direct.yaml` (Optuna
#     study 'quarter_car_tuned_direct', sampler tpe, seed 0): trial 97 of 160 finished (2 failed),
#     on the feasible Pareto front.
# Vehicle paper_quarter_car; tuning roads: paper_figure5, tune_iso_B_12, tune_iso_B_20,
#     tune_iso_C_15, tune_iso_C_22; held-out validation roads: val_iso_B_10, val_iso_B_25,
#     val_iso_C_10, val_iso_C_25, val_iso_D_10, val_iso_D_25.
# Parameters: nominal_damping = 5176, performance[u].weight.makeweight.dcgain = 1.799e-05,
#     performance[u].weight.makeweight.hfgain = 0.001007,
#     performance[a_s].weight.absorbed_power.gain = 2.478, performance[x_def].weight.constant =
#     19.49, performance[tire_force].weight.constant = 1.374e-06,
#     disturbances[x_r].weight.integrator.corner = 0.2543, measurements = body_velocity_quiet,
#     solver.backoff = 0.05729
# Objectives (tuning roads): rms_accel/best_causal (max) = 0.9735, absorbed_power_paper/best_causal
#     (max) = 1.1404
# Constraints: max_travel/PDD (max) <= 1.05 (margin 0.127), rms_tire_force_ratio/PDD (max) <= 1.05
#     (margin 0.00405), controller_fastest_pole <= 2000 (margin 1.79e+03)
# Re-evaluated (ratio to the best reference law on each road and metric; < 1 is better):
#   paper_figure5 [tuning]: rms_accel 0.946 (Skyhook), absorbed_power_paper 0.972 (PDD), max_travel
#     1.044 (Skyhook), rms_tire_force_ratio 1.095 (ADD)
#   tune_iso_B_12 [tuning]: rms_accel 0.973 (Skyhook), absorbed_power_paper 0.894 (PDD), max_travel
#     1.006 (Passive), rms_tire_force_ratio 1.140 (SH-ADD)
#   tune_iso_B_20 [tuning]: rms_accel 0.954 (Skyhook), absorbed_power_paper 1.140 (PDD), max_travel
#     1.049 (Skyhook), rms_tire_force_ratio 1.152 (ADD)
#   tune_iso_C_15 [tuning]: rms_accel 0.948 (Skyhook), absorbed_power_paper 0.940 (PDD), max_travel
#     1.083 (Skyhook), rms_tire_force_ratio 1.045 (ADD)
#   tune_iso_C_22 [tuning]: rms_accel 0.961 (Skyhook), absorbed_power_paper 0.789 (PDD), max_travel
#     1.098 (SH-ADD), rms_tire_force_ratio 1.051 (Skyhook)
#   val_iso_B_10 [validation]: rms_accel 0.966 (Skyhook), absorbed_power_paper 0.866 (PDD),
#     max_travel 1.150 (Skyhook), rms_tire_force_ratio 1.017 (ADD)
#   val_iso_B_25 [validation]: rms_accel 0.967 (Skyhook), absorbed_power_paper 0.940 (PDD),
#     max_travel 1.243 (SH-ADD), rms_tire_force_ratio 1.056 (SH-ADD)
#   val_iso_C_10 [validation]: rms_accel 0.952 (Skyhook), absorbed_power_paper 0.972 (PDD),
#     max_travel 0.994 (Skyhook), rms_tire_force_ratio 1.089 (ADD)
#   val_iso_C_25 [validation]: rms_accel 0.998 (Skyhook), absorbed_power_paper 0.924 (PDD),
#     max_travel 1.139 (SH-ADD), rms_tire_force_ratio 1.097 (ADD)
#   val_iso_D_10 [validation]: rms_accel 0.978 (Skyhook), absorbed_power_paper 0.989 (PDD),
#     max_travel 1.244 (SH-ADD), rms_tire_force_ratio 1.080 (ADD)
#   val_iso_D_25 [validation]: rms_accel 0.983 (Skyhook), absorbed_power_paper 0.849 (Skyhook),
#     max_travel 1.213 (SH-ADD), rms_tire_force_ratio 1.042 (SH-ADD)
#
name: quarter_car_tuned_direct
description: >-
  Paper quarter car, direct scheme, K measuring x_def, v_def and the body velocity v_s; weights tuned
  (worst case over five roads) against continuous skyhook on RMS and PDD on absorbed power.
plant:
  kind: quarter_car
  parameters: {}
nominal_damping: 5176.193856174835
disturbances:
- input: x_r
  weight:
    integrator:
      gain: 0.05
      corner: 0.25426520429532107
performance:
- output: a_s
  weight:
    absorbed_power:
      gain: 2.4775795901815636
- output: x_def
  weight:
    constant: 19.49289016188104
- output: tire_force
  weight:
    constant: 1.3737526550119321e-06
- output: u
  weight:
    makeweight:
      dcgain: 1.7993447238664616e-05
      crossover:
      - 1097.2
      - 0.00025
      hfgain: 0.0010069951415205376
      order: 1
measurements:
- output: x_def
  noise:
    constant: 0.001
- output: v_def
  noise:
    constant: 0.01
- output: v_s
  noise:
    constant: 0.003
solver:
  # The study ran on the LMI route to gamma_opt with Dk free (before the Riccati route and the
  # strictly proper K became the defaults). H-infinity controllers at one gamma are not unique and
  # the semi-active loop tells them apart (on today's defaults this design loses 3-7 % RMS
  # acceleration), so the study's synthesis is pinned.
  min_gamma: lmi
  feedthrough: free
  backoff: 0.05728840308918619
