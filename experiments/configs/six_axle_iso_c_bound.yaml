# What is achievable on the paper's 6-axle vehicle on the ISO 8608 class C road with
# coherent tracks of `semiactive reproduce` (same road: class C, 100 m at 20 m/s,
# seed 2, 2 m fades): the semi-active optimum (ride index: heave, pitch and roll
# against passive), the active lower bound and each law's share of the achievable
# improvement, travel limited to the passive car's maximum. The laws are those of
# reproduce's best-causal comparison on this road (H-infinity shipped and tuned in both schemes,
# the skyhook family, PDD, ADD, clipped LQ). About 20 minutes (the 6-axle solve, box-DDP,
# converges in about 10 min on 2 cores; --solver ipopt: IPOPT to its iteration budget).
#   semiactive bound experiments/configs/six_axle_iso_c_bound.yaml -o out/bound_six_axle_iso_c
name: six_axle_iso_c_bound
description: >-
  Paper 6-axle vehicle on the ISO 8608 class C coherent road of reproduce; the
  semi-active optimum and active lower bound against its causal laws.
vehicles:
  - kind: six_axle
    name: six_axle
    damper: {c_min: 2000, c_max: 40000}
roads:
  - kind: iso8608
    name: iso8608_C_coherent
    road_class: C
    length: 100
    speed: 20
    seed: 2
    fade_length: 2.0
    right_track: coherent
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
