# Tuned H-infinity weights for the paper's quarter car in the paper's scheme (Figure 4), found by
#   semiactive tune experiments/configs/tune/quarter_car.yaml -o out/tune_quarter_car
# (200 trials, TPE, seed 0; two objectives: RMS body acceleration and absorbed power, each the mean
# ratio to the best reference law on the tuning roads; constraints: travel and tyre force <= 1.05 x
# PDD's on every tuning road, controller poles <= 2000 rad/s). The study's own record follows.
#
# Which Pareto design is shipped, and why: trial 172 is the one whose validated ratios to PDD are
# better than 1 on RMS acceleration AND absorbed power on all six held-out roads while staying within
# ~1 % of skyhook's RMS on the tuning roads (trials 79, 101 and 133 trade RMS for absorbed power;
# trial 28 for the reverse, and it loses to PDD on absorbed power on 4 of 9 roads). Against PDD
# (negative = better; same study output, out/tune_quarter_car/results.json):
#   road (set)            RMS accel   absorbed power   max travel   tyre force
#   paper_figure5 (tune)    -6.6 %        -4.2 %          0.93x        0.90x
#   val_iso_B_10            -15.2 %       -19.0 %         0.90x        0.93x
#   val_iso_B_25            -3.7 %        -3.5 %          1.05x        1.04x
#   val_iso_C_10            -13.4 %       -14.4 %         0.81x        0.96x
#   val_iso_C_25            -5.8 %        -14.2 %         0.69x        0.95x
#   val_iso_D_10            -5.3 %        -8.6 %          0.88x        0.97x
#   val_iso_D_25            -21.5 %       -29.3 %         0.74x        0.88x
# Not reached: the paper's -10 % RMS / -23 % absorbed power against PDD on the Figure 5 stand-in.
# The study's Pareto front there tops out at about -7.7 % RMS (trial 123) or -7.2 % absorbed power
# (trial 133), not both; and no design of the paper's scheme beats skyhook's RMS on the held-out
# roads (worst 1.11x). What limits it: in this scheme K is closed around the unconstrained model
# P_m, not the car, so the force the damper cannot realize is never corrected; the same study with
# the scheme as a parameter (experiments/configs/tune/quarter_car_schemes.yaml) picks the direct
# scheme and beats the best causal law on both metrics (synthesis/designs/quarter_car_tuned_direct.yaml).
#
# The study's record (written by semiactive tune):
# Tuned by `semiactive tune experiments/configs/tune/quarter_car.yaml` (Optuna study
#     'quarter_car_tuned', sampler tpe, seed 0): trial 172 of 200 finished (28 failed), on the
#     feasible Pareto front.
# Vehicle paper_quarter_car; tuning roads: paper_figure5, tune_iso_C_15, tune_iso_B_20; held-out
#     validation roads: val_iso_B_10, val_iso_B_25, val_iso_C_10, val_iso_C_25, val_iso_D_10,
#     val_iso_D_25.
# Parameters: nominal_damping = 1.417e+04, performance[u].weight.makeweight.dcgain = 8.082e-05,
#     performance[u].weight.makeweight.hfgain = 0.00221,
#     performance[a_s].weight.absorbed_power.gain = 1.666, performance[x_def].weight.constant =
#     0.5903, performance[tire_force].weight.constant = 1.818e-05,
#     disturbances[x_r].weight.integrator.corner = 2.398, measurements = plus_body_velocity,
#     solver.backoff = 0.0846
# Objectives (tuning roads): rms_accel/best_causal (mean) = 1.0103,
#     absorbed_power_paper/best_causal (mean) = 0.9796
# Constraints: max_travel/PDD (max) <= 1.05 (margin 0.117), rms_tire_force_ratio/PDD (max) <= 1.05
#     (margin 0.0279), controller_fastest_pole <= 2000 (margin 1.79e+03)
# Re-evaluated (ratio to the best reference law on each road and metric; < 1 is better):
#   paper_figure5 [tuning]: rms_accel 1.018 (Skyhook), absorbed_power_paper 0.958 (PDD), max_travel
#     1.055 (Skyhook), rms_tire_force_ratio 1.089 (ADD)
#   tune_iso_C_15 [tuning]: rms_accel 1.001 (Skyhook), absorbed_power_paper 0.885 (PDD), max_travel
#     1.226 (Skyhook), rms_tire_force_ratio 1.087 (ADD)
#   tune_iso_B_20 [tuning]: rms_accel 1.012 (Skyhook), absorbed_power_paper 1.096 (PDD), max_travel
#     1.081 (Skyhook), rms_tire_force_ratio 1.126 (ADD)
#   val_iso_B_10 [validation]: rms_accel 1.048 (Skyhook), absorbed_power_paper 0.810 (PDD),
#     max_travel 1.409 (Skyhook), rms_tire_force_ratio 1.063 (ADD)
#   val_iso_B_25 [validation]: rms_accel 1.082 (Skyhook), absorbed_power_paper 0.965 (PDD),
#     max_travel 1.365 (SH-ADD), rms_tire_force_ratio 1.109 (SH-ADD)
#   val_iso_C_10 [validation]: rms_accel 1.012 (Skyhook), absorbed_power_paper 0.856 (PDD),
#     max_travel 0.980 (Skyhook), rms_tire_force_ratio 1.072 (ADD)
#   val_iso_C_25 [validation]: rms_accel 1.107 (Skyhook), absorbed_power_paper 0.858 (PDD),
#     max_travel 1.146 (SH-ADD), rms_tire_force_ratio 1.131 (ADD)
#   val_iso_D_10 [validation]: rms_accel 1.050 (Skyhook), absorbed_power_paper 0.914 (PDD),
#     max_travel 1.351 (SH-ADD), rms_tire_force_ratio 1.130 (ADD)
#   val_iso_D_25 [validation]: rms_accel 1.111 (Skyhook), absorbed_power_paper 0.790 (Skyhook),
#     max_travel 1.314 (SH-ADD), rms_tire_force_ratio 1.078 (SH-ADD)
#
name: quarter_car_tuned
description: Paper quarter car, H-infinity in the paper's model-following scheme, weights tuned by an
  Optuna study against the best of passive, ADD, PDD, skyhook and SH-ADD (experiments/configs/tune/quarter_car.yaml);
  K reads deflection, its rate and the body velocity of its model P_m.
plant:
  kind: quarter_car
  parameters: {}
nominal_damping: 14165.387282491756
disturbances:
- input: x_r
  weight:
    integrator:
      gain: 0.05
      corner: 2.3980195091204046
performance:
- output: a_s
  weight:
    absorbed_power:
      gain: 1.6660416680408026
- output: x_def
  weight:
    constant: 0.5902648317075425
- output: tire_force
  weight:
    constant: 1.8176761620429443e-05
- output: u
  weight:
    makeweight:
      dcgain: 8.081769206037222e-05
      crossover:
      - 1097.2
      - 0.00025
      hfgain: 0.002210057904725871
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
    constant: 0.01
solver:
  # The study ran on the LMI route to gamma_opt with Dk free (before the Riccati route and the
  # strictly proper K became the defaults). H-infinity controllers at one gamma are not unique and
  # the semi-active loop tells them apart (on today's defaults this design loses 3-7 % RMS
  # acceleration), so the study's synthesis is pinned.
  min_gamma: lmi
  feedthrough: free
  backoff: 0.08460235111071897
