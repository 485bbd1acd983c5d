# Tuned H-infinity weights for the paper's 6-axle vehicle in the paper's scheme (Figure 4: K drives an
# unconstrained model, its saturated command the twelve semi-active dampers), found by
#   semiactive tune experiments/configs/tune/six_axle.yaml -o out/tune_six_axle
# (40 trials of a 60 budget, stopped for time -- about 2 min per trial at load 8-12 on 2 cores,
# where the mirror synthesis dominates -- and finished with --resume --trials 40; TPE, seed 0).
# Use it as
#   controllers: [{name: hinf, params: {design: six_axle_tuned, scheme: model_following}}]
#
# Ratios to PDD from the study (results.json; < 1 is better), RMS heave / absorbed power / RMS pitch /
# RMS roll / max travel / RMS tyre force:
#   road (set)                         this design                         shipped six_axle.yaml
#   paper_figure9 (tuning)             0.704 0.725 0.997 0.688 0.876 0.760  0.731 0.800 1.021 0.742 0.849 0.764
#   tune_iso_C_coherent_18 (tuning)    0.766 0.776 0.887 0.623 0.798 0.760  0.806 0.843 0.895 0.680 0.823 0.771
#   val_iso_B_coherent_25 (held out)   0.712 0.710 1.027 0.554 0.702 0.758  0.751 0.776 1.004 0.670 0.745 0.780
#   val_iso_C_coherent_12 (held out)   0.695 0.570 0.788 0.601 0.703 0.762  0.745 0.628 0.835 0.643 0.705 0.771
#   val_iso_D_coherent_10 (held out)   0.764 0.731 0.999 0.752 0.756 0.803  0.796 0.756 1.010 0.778 0.762 0.818
# It beats PDD on every metric of the report on the Figure 9 stand-in and on the tuning ISO C
# coherent road, and on two of the three held-out roads; on val_iso_B_coherent_25 its pitch
# acceleration is 2.7 % above PDD's (the shipped weights: 0.4 %). It improves on the shipped weights
# on heave comfort and absorbed power on every road. It does NOT beat continuous skyhook at c_max,
# which every corner realizes independently: 1.08-1.37x its RMS heave acceleration (record below).
# On reproduce's roads (semiactive run, synthesis of commit fefac51; same ratios to PDD):
#   paper_figure9 (tuning)             0.704 0.718 0.995 0.682 0.875 0.760  0.693 0.682 1.044 0.767 0.901 0.825
#   ISO C coherent 20 m/s seed 2       0.830 1.007 0.868 0.596 0.696 0.762  0.818 0.981 0.945 0.796 0.662 0.854
#   (held out)
# (the shipped weights now synthesize on the Riccati route, hence other numbers than in the study).
# So on reproduce's held-out ISO C coherent road its absorbed power is 0.7 % above PDD's: the
# issue's "better than PDD on every metric there" is not met; on the tuning ISO C road (18 m/s,
# another seed) it is 22 % below. Road-to-road spread, not overfitting of one metric, decides it.
# Only 8 of the 40 trials met the pitch constraint (pitch <= PDD's on both tuning roads), and
# the study's front is this one design: more trials would likely find better ones.
#
# The study's record (written by semiactive tune):
# Tuned by `semiactive tune experiments/configs/tune/six_axle.yaml` (Optuna study
#     'six_axle_tuned', sampler tpe, seed 0): trial 14 of 40 finished (0 failed), the best feasible
#     one.
# Vehicle paper_six_axle; tuning roads: paper_figure9, tune_iso_C_coherent_18; held-out validation
#     roads: val_iso_B_coherent_25, val_iso_C_coherent_12, val_iso_D_coherent_10.
# Parameters: nominal_damping = 6146, performance[u].weight.constant = 0.0001948,
#     performance[a_heave].weight.absorbed_power.gain = 2.17, performance[a_pitch].weight.constant
#     = 8.813, performance[a_roll].weight.constant = 3.941, performance[x_def].weight.constant =
#     1.449, performance[tire_force].weight.constant = 1.29e-05
# Objectives (tuning roads): rms_accel/best_causal (mean) = 1.2258,
#     absorbed_power_paper/best_causal (mean) = 1.1463
# Constraints: rms_pitch_accel/PDD (max) <= 1 (margin 0.00255), rms_roll_accel/PDD (max) <= 1
#     (margin 0.312), max_travel/PDD (max) <= 1.05 (margin 0.174), rms_tire_force_ratio/PDD (max)
#     <= 1.05 (margin 0.29), controller_fastest_pole <= 2000 (margin 1.79e+03)
# Re-evaluated (ratio to the best reference law on each road and metric; < 1 is better):
#   paper_figure9 [tuning]: rms_accel 1.081 (Skyhook), absorbed_power_paper 0.858 (Skyhook),
#     max_travel 1.039 (Skyhook), rms_tire_force_ratio 0.883 (Passive)
#   tune_iso_C_coherent_18 [tuning]: rms_accel 1.371 (Skyhook), absorbed_power_paper 1.434
#     (Skyhook), max_travel 1.400 (ADD), rms_tire_force_ratio 0.900 (ADD)
#   val_iso_B_coherent_25 [validation]: rms_accel 1.290 (Skyhook), absorbed_power_paper 1.179
#     (Skyhook), max_travel 1.197 (ADD), rms_tire_force_ratio 0.901 (ADD)
#   val_iso_C_coherent_12 [validation]: rms_accel 1.316 (Skyhook), absorbed_power_paper 1.210
#     (Skyhook), max_travel 1.073 (ADD), rms_tire_force_ratio 0.885 (Skyhook)
#   val_iso_D_coherent_10 [validation]: rms_accel 1.245 (Skyhook), absorbed_power_paper 1.001
#     (Skyhook), max_travel 1.291 (ADD), rms_tire_force_ratio 0.910 (ADD)
#
name: six_axle_tuned
description: >-
  Paper 6-axle vehicle, paper's scheme, the shipped six_axle.yaml weights tuned (Optuna) so that
  pitch, roll, travel and tyre force stay below PDD's while heave comfort improves.
plant:
  kind: six_axle
  parameters: {}
nominal_damping: 6145.572389484909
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
      gain: 2.1700191842225793
- output: a_pitch
  weight:
    constant: 8.813126569871889
- output: a_roll
  weight:
    constant: 3.9414811959038625
- corners: all
  output: x_def
  weight:
    constant: 1.448555120672502
- corners: all
  output: tire_force
  weight:
    constant: 1.289906218273564e-05
- corners: all
  output: u
  weight:
    constant: 0.00019484779312677368
measurements:
- corners: all
  output: x_def
  noise:
    constant: 0.001
- corners: all
  output: v_def
  noise:
    constant: 0.01
structure: mirror
solver:
  # As in the study: the LMI route to gamma_opt with Dk free (see quarter_car_tuned_direct.yaml).
  min_gamma: lmi
  feedthrough: free
