# Fair H-infinity design for the paper's 6-axle vehicle (issue 14) with the *ideal* information of
# the ideal-measurement skyhook family: K measures the body vertical velocity v_s above every corner
# (perfect in simulation, like skyhook's) beside x_def and v_def. For the direct (clipped-optimal)
# scheme, where K reads the real vehicle; the paper's model-following scheme reads the road instead.
# The quarter-car counterpart is quarter_car_vs.yaml (same v_s noise, 1e-2 m/s).
#
# Everything else is the shipped six_axle.yaml (its weights, c_nom 7000 N s/m, mirror split); only
# the twelve v_s measurements are added, so the comparison isolates the information.
#
# Not tuned, and it does not beat skyhook. Measured (semiactive run on a copy of
# experiments/configs/six_axle_comfort.yaml with these controllers added; the reproduce roads, 5 s,
# dt 1e-4 s, controller 1 kHz, 2000-40000 N s/m damper), RMS CG heave acceleration [m/s^2] /
# absorbed power [W]:
#   road                    cont. skyhook c_max   H-inf this file (direct)   shipped six_axle.yaml, direct / paper scheme
#   Figure 9 stand-in       0.447 / 0.163         0.485 / 0.163              0.535 / 0.172   0.501 / 0.154
#   ISO C coherent 20 m/s   0.684 / 0.344         0.871 / 0.374              0.978 / 0.425   0.953 / 0.474
# v_s buys 9-11 % RMS over the same weights without it, but skyhook at c_max, which the 12 corner
# dampers realize independently, stays 8-27 % better on RMS acceleration.
name: six_axle_vs
description: >-
  Paper 6-axle vehicle, the shipped comfort weights, K measuring the body vertical velocity v_s
  above every corner besides x_def and v_def (the information of the ideal skyhook family); for
  the direct scheme.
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
  - output: v_s                  # body velocity above the corner (ideal: no production sensor gives it)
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
