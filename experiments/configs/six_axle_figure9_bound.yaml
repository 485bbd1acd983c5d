# What is achievable on the paper's 6-axle vehicle on the Figure 9 stand-in road of
# `semiactive reproduce` (its 6-axle scenario: 5 s at 10 m/s): the semi-active optimum
# (ride index: heave, pitch and roll against passive), the active lower bound and each
# law's share of the achievable improvement, travel limited to the passive car's maximum.
# The laws are those of six_axle_iso_c_bound.yaml; add --mpc for the preview MPC (about
# 2 CPU-min on this vehicle). About 20 minutes (the 6-axle solve, box-DDP, converges in
# about 10 min on 2 cores; the active bound's QP takes minutes; --solver ipopt runs IPOPT
# to experiments.bound.semiactive.VEHICLE_IPOPT's iteration budget instead).
#   semiactive bound experiments/configs/six_axle_figure9_bound.yaml --mpc -o out/bound_six_axle_figure9
name: six_axle_figure9_bound
description: >-
  Paper 6-axle vehicle on the Figure 9 stand-in of reproduce; the semi-active
  optimum and active lower bound against its causal laws.
vehicles:
  - kind: six_axle
    name: six_axle
    damper: {c_min: 2000, c_max: 40000}
roads:
  - kind: paper_figure9
controllers:
  - {name: add, label: ADD}
  - {name: pdd, label: PDD}
  - {name: skyhook}
  - {name: skyhook_continuous, params: {c_sky: 40000}, label: skyhook_continuous_cmax}
  - {name: hinf, params: {design: six_axle, scheme: model_following}, label: Hinf}
  - {name: hinf, params: {design: six_axle_tuned, scheme: model_following}, label: Hinf_tuned}
  - {name: hinf, params: {design: six_axle_tuned_direct, scheme: direct}, label: Hinf_direct_tuned}
  - {name: lq, label: LQ}
simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
