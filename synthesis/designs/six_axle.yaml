# DRAFT H-infinity weights for the paper's 6-axle vehicle (Ghasemalizadeh et al., §IV.B):
# 9000 kg body in heave/pitch/roll, 12 wheels of 200 kg, k_s 130 kN/m (axle 1) and
# 180 kN/m (axles 2-6), k_t 500 kN/m, axles at 0, 1, 1.9, 2.4, 3, 3.6 m, CG at 1.7 m,
# track 2 m. Pitch/roll inertia are not in the paper: the defaults of
# MultiAxleVehicle.paper_six_axle() (3.6e4 / 4.4e3 kg m^2); override under `parameters:`.
#
# The weights follow quarter_car.yaml, per corner; every weight is the same on the left
# and the right corner of an axle, so the generalized plant is left/right mirror
# symmetric (tests/test_design.py checks it). That symmetry splits the problem exactly
# into a heave-pitch half and a roll-warp half (`structure: mirror` below, solved by
# synthesis.symmetry.hinfsyn_mirror, certified on the full plant); solving the full
# problem as one LMI is slow (P has 45 states, 12 controls, 24 measurements; DESIGN.md §6).
#
# Road inputs: each wheel's road is an independent white road velocity here. The real
# roads are correlated (rear axles see the front track delayed by d_i / V); an LTI
# design cannot hold the delays without approximants, and treating them as independent
# is the conservative choice.
#
# Tuning record (issue 5). Each variant was synthesized and simulated in the paper's
# scheme (one continuous K for the 12 corners, 5 s, dt 1e-4 s, controller 1 kHz, ideal
# 2000-40000 N s/m damper) on the Figure 9 stand-in roads and an ISO 8608 class C road
# (20 m/s, seed 2, coherent tracks); numbers are H-inf relative to PDD (RMS CG heave
# acceleration / absorbed power as in the paper; negative = H-inf better):
#   variant (change from the first version)     Fig. 9 RMS / AP     ISO C RMS / AP
#   first version: c_nom 5000, u 1e-4             -13.9 / +2.9 %      -1.0 / +27.3 %
#   u 3e-5 (cheaper force)                        -24.5 / -19.7 %    -10.2 / +14.3 %
#   u 1e-5                                        -15.1 / -0.4 %      +4.3 / +57.9 %
#   c_nom 10000                                   -11.6 / +22.7 %     -0.9 / +37.0 %
#   c_nom 10000 + u 3e-5 / 1e-5                   -25.8 / -12.3 %    -14.1 / +4.1 %  ... -23.6 / -11.6, -6.9 / +23.7
#   c_nom 8500 + u 3e-5                           -25.8 / -13.9 %    -14.0 / +4.7 %
#   c_nom 7000 + u 2e-5 / 5e-5                    -26.5 / -20.1 %    -11.9 / +9.6 %  ... -24.4 / -12.0, -13.6 / +4.2
#   u 3e-5 + pitch weight 2, roll weight 1        -23.0 / -17.8 %     -7.8 / +22.9 %
#   c_nom 7000 + u 3e-5  (KEPT)                   -27.0 / -20.1 %    -14.8 / +2.7 %
# As on the quarter car (quarter_car.yaml), the two knobs that matter are a nominal damper
# above the passive 5000 N s/m and a ~3x cheaper force; 7000 N s/m is the best c_nom here
# (10000 on the quarter car). Tyre force and travel stay 23-24 % and 15-24 % below PDD's.
# Left alone: on the ISO C road the absorbed power stays ~3 % above PDD's in every
# variant that keeps the Figure 9 numbers.
name: six_axle_comfort_draft
description: >-
  Paper 6-axle vehicle, comfort-oriented (absorbed-power weighted heave acceleration at the
  CG, pitch and roll accelerations), measuring deflection and rate at every corner.

plant:
  kind: six_axle
  parameters: {}

# c_nom [N s/m] at every corner (or a list of 12). First version 5000 (the paper's passive
# damper); tuned to 7000 (record above): u can then be -5000 .. +33000 N s/m times v_def.
nominal_damping: 7000.0

disturbances:
  - input: x_r                   # x_r_1L, x_r_1R, ..., x_r_6R
    corners: all
    weight: {integrator: {gain: 0.05, corner: 0.6}}

performance:
  # Comfort at the CG: heave through the absorbed-power filter (3 states) ...
  - output: a_heave
    weight: {absorbed_power: {gain: 1.0}}
  # ... pitch and roll angular accelerations [rad/s^2], statically: 1 rad/s^2 of pitch
  # moves a seat 2 m ahead of the CG by 2 m/s^2; roll over the half track by 1 m/s^2.
  - output: a_pitch
    weight: {constant: 1.0}
  - output: a_roll
    weight: {constant: 0.5}
  # Travel and road holding, lightly, at every corner (as in quarter_car.yaml).
  - output: x_def
    corners: all
    weight: {constant: 5.0}
  - output: tire_force
    corners: all
    weight: {constant: 2.0e-5}
  # Control force at every corner. Constant (not the quarter car's rising makeweight)
  # to keep P small: 12 first-order force weights would add 12 states.
  # Tuned from 1e-4 to 3e-5 /N (record above): with the saturating damper a cheaper
  # force buys comfort; 1e-5 overshoots (K asks for forces the damper clips).
  - output: u
    corners: all
    weight: {constant: 3.0e-5}

measurements:
  - output: x_def
    corners: all
    noise: {constant: 1.0e-3}
  - output: v_def
    corners: all
    noise: {constant: 1.0e-2}

structure: mirror                # two exact halves; `full` solves one large LMI
solver:
  # The synthesis this design's record was measured with: the LMI route to gamma_opt, Dk free.
  # On today's defaults (Riccati route, Dk = 0) the assembled K has 17 unstable poles: certified
  # in the model-following loop, but in the direct scheme (K around the saturating real dampers)
  # the loop falls apart (RMS heave 2-4x skyhook's instead of 1.08-1.27x).
  min_gamma: lmi
  feedthrough: free
