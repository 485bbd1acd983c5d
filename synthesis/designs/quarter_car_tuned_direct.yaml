# Tuned H-infinity weights for the paper's quarter car in the DIRECT scheme (K fed by the car's own
# sensors, its force command clipped by the semi-active damper), found by
#   semiactive tune experiments/configs/tune/quarter_car_schemes.yaml -o out/tune_quarter_car_schemes
# (132 finished trials of a 160 budget, stopped for time and resumed with --trials 132; TPE, seed 0;
# the scheme was a search parameter and every design on the Pareto front chose `direct`). Use it as
#   controllers: [{name: hinf, params: {design: quarter_car_tuned_direct, scheme: direct}}]
#
# Information: K measures deflection, its rate and the absolute body velocity v_s -- what ideal
# skyhook measures (perfect v_s in simulation); a production car estimates v_s from an accelerometer.
#
# Why trial 56: of the validated Pareto designs it beats the best causal law (skyhook on RMS, PDD on
# absorbed power) on RMS on 4 of the 6 held-out roads and on absorbed power on all 6, with travel and
# tyre force below PDD's. Ratios (same study output, results.json; < 1 is better):
#   road (set)            vs PDD: RMS / AP       vs best causal law: RMS / AP     travel, tyre vs PDD
#   paper_figure5 (tune)   -12.6 % / -2.7 %          0.952 / 0.973                 0.93x, 0.89x
#   val_iso_B_10           -21.4 % / -17.6 %         0.972 / 0.824                 0.79x, 0.89x
#   val_iso_B_25           -11.8 % / -5.7 %          0.991 / 0.943                 0.98x, 0.98x
#   val_iso_C_10           -18.2 % / -10.2 %         0.956 / 0.898                 0.81x, 0.96x
#   val_iso_C_25           -13.7 % / -9.4 %          1.013 / 0.906                 0.72x, 0.93x
#   val_iso_D_10           -11.6 % / -3.8 %          0.979 / 0.962                 0.85x, 0.93x
#   val_iso_D_25           -29.2 % / -21.2 %         1.002 / 0.881                 0.71x, 0.85x
# It reaches the paper's -10 % RMS against PDD on the Figure 5 stand-in, not its -23 % absorbed power.
# Caveat: on reproduce's own held-out roads the same best causal law (continuous skyhook, c_sky =
# c_max, ideal v_s) wins RMS: this design is 1.039x on ISO C 20 m/s and 1.035x on ISO B 12 m/s, and
# better on absorbed power (0.945x / 0.903x): semiactive reproduce -o out, results.json.
#
# The study's record (written by semiactive tune):
# Tuned by `semiactive tune experiments/configs/tune/quarter_car_schemes.yaml` (Optuna study
#     'quarter_car_tuned_schemes', sampler tpe, seed 0): trial 56 of 132 finished (6 failed), on
#     the feasible Pareto front.
# Vehicle paper_quarter_car; tuning roads: paper_figure5, tune_iso_C_15, tune_iso_B_20; held-out
#     validation roads: val_iso_B_10, val_iso_B_25, val_iso_C_10, val_iso_C_25, val_iso_D_10,
#     val_iso_D_25.
# Parameters: nominal_damping = 9968, performance[u].weight.makeweight.dcgain = 3.798e-06,
#     performance[u].weight.makeweight.hfgain = 0.001422,
#     performance[a_s].weight.absorbed_power.gain = 0.359, performance[x_def].weight.constant =
#     0.5698, performance[tire_force].weight.constant = 3.77e-06,
#     disturbances[x_r].weight.integrator.corner = 1.588, measurements = plus_body_velocity,
#     controller.scheme = direct, solver.backoff = 0.1552
# Objectives (tuning roads): rms_accel/best_causal (mean) = 0.9475,
#     absorbed_power_paper/best_causal (mean) = 1.0044
# Constraints: max_travel/PDD (max) <= 1.05 (margin 0.121), rms_tire_force_ratio/PDD (max) <= 1.05
#     (margin 0.0423), controller_fastest_pole <= 2000 (margin 1.85e+03)
# Re-evaluated (ratio to the best reference law on each road and metric; < 1 is better):
#   paper_figure5 [tuning]: rms_accel 0.952 (Skyhook), absorbed_power_paper 0.973 (PDD), max_travel
#     1.050 (Skyhook), rms_tire_force_ratio 1.069 (ADD)
#   tune_iso_C_15 [tuning]: rms_accel 0.953 (Skyhook), absorbed_power_paper 0.922 (PDD), max_travel
#     1.114 (Skyhook), rms_tire_force_ratio 1.055 (ADD)
#   tune_iso_B_20 [tuning]: rms_accel 0.938 (Skyhook), absorbed_power_paper 1.118 (PDD), max_travel
#     1.051 (Skyhook), rms_tire_force_ratio 1.110 (ADD)
#   val_iso_B_10 [validation]: rms_accel 0.972 (Skyhook), absorbed_power_paper 0.824 (PDD),
#     max_travel 1.247 (Skyhook), rms_tire_force_ratio 1.013 (ADD)
#   val_iso_B_25 [validation]: rms_accel 0.991 (Skyhook), absorbed_power_paper 0.943 (PDD),
#     max_travel 1.273 (SH-ADD), rms_tire_force_ratio 1.049 (SH-ADD)
#   val_iso_C_10 [validation]: rms_accel 0.956 (Skyhook), absorbed_power_paper 0.898 (PDD),
#     max_travel 0.988 (Skyhook), rms_tire_force_ratio 1.073 (ADD)
#   val_iso_C_25 [validation]: rms_accel 1.013 (Skyhook), absorbed_power_paper 0.906 (PDD),
#     max_travel 1.205 (SH-ADD), rms_tire_force_ratio 1.101 (ADD)
#   val_iso_D_10 [validation]: rms_accel 0.979 (Skyhook), absorbed_power_paper 0.962 (PDD),
#     max_travel 1.311 (SH-ADD), rms_tire_force_ratio 1.083 (ADD)
#   val_iso_D_25 [validation]: rms_accel 1.002 (Skyhook), absorbed_power_paper 0.881 (Skyhook),
#     max_travel 1.266 (SH-ADD), rms_tire_force_ratio 1.043 (SH-ADD)
#
name: quarter_car_tuned_direct
description: 'Paper quarter car, H-infinity for the DIRECT (clipped-optimal) scheme: K reads the real
  car''s deflection, its rate and body velocity, its command is clipped to what the damper can do; weights
  tuned by an Optuna study against the best of passive, ADD, PDD, skyhook and SH-ADD (experiments/configs/tune/quarter_car_schemes.yaml).
  Run it with scheme: direct.'
plant:
  kind: quarter_car
  parameters: {}
nominal_damping: 9967.71994502901
disturbances:
- input: x_r
  weight:
    integrator:
      gain: 0.05
      corner: 1.587699760403481
performance:
- output: a_s
  weight:
    absorbed_power:
      gain: 0.35898626815085627
- output: x_def
  weight:
    constant: 0.5698091157795006
- output: tire_force
  weight:
    constant: 3.7701807233460235e-06
- output: u
  weight:
    makeweight:
      dcgain: 3.797586612003272e-06
      crossover:
      - 1097.2
      - 0.00025
      hfgain: 0.0014215237949213744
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
  backoff: 0.1552052019770092
