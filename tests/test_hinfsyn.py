"""Tests of the synthesis front end (synthesis.hinfsyn): options, errors, results."""

import dataclasses
import inspect
import math
import warnings

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import (
    CertificationError,
    HinfResult,
    InfeasibleError,
    NumericalError,
    PlantError,
    SolverTimeLimitError,
    SynthesisWarning,
    certify,
    hinfsyn,
)

@pytest.fixture(scope="module")
def plant():
    return random_regular_plant(4, 2, 2, 1, 1, seed=3)


@pytest.fixture(scope="module")
def result(plant):
    return hinfsyn(plant, 1, 1)


def named_plant():
    P = random_regular_plant(3, 2, 2, 1, 1, seed=0)
    return control.ss(P.A, P.B, P.C, P.D, inputs=["road", "noise", "force"],
                      outputs=["accel", "travel", "v_def"], name="P")


# ---------------------------------------------------------------- results

def test_result_fields_and_certificate(plant, result):
    assert isinstance(result, HinfResult)
    assert result.status == "optimal"
    assert result.method == "lmi" and result.solver == "CLARABEL"
    # gamma is the back-off level (1 + 0.01) gamma_opt and the certificate holds it
    assert result.gamma == pytest.approx(1.01 * result.gamma_opt)
    assert result.certificate.certified
    assert result.certified_norm <= result.gamma * (1 + 1e-3)
    assert result.certified_norm >= result.gamma_opt * (1 - 1e-4)   # nothing beats the optimum
    # the closed loop is lft(P, K), recomputed independently here
    cert = certify(plant, result.K, 1, 1, result.gamma)
    assert cert.norm == pytest.approx(result.certified_norm, rel=1e-8)
    assert result.solve_time > 0 and result.iterations > 0 and result.wall_time > 0
    assert [s.stage for s in result.solves] == ["min_gamma", "max_margin"]
    assert result.conditioning.cond_factors >= 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.gamma = 1.0
    text = result.summary()
    assert f"{result.gamma:.6g}" in text and "cond(M, N)" in text


def test_signal_names_follow_plant():
    P = named_plant()
    res = hinfsyn(P, 1, 1)
    assert res.K.input_labels == ["v_def"]
    assert res.K.output_labels == ["force"]
    assert res.closed_loop.input_labels == ["road", "noise"]
    assert res.closed_loop.output_labels == ["accel", "travel"]


def test_python_control_reference_by_riccati():
    # python-control control/tests/robust_test.py::testHinfsyn ("from Octave,
    # which also uses SB10AD"): K.A = -3, K.B = 1, K.C = -1, K.D = 0
    P = control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    res = hinfsyn(P, 1, 1, method="riccati")
    np.testing.assert_array_almost_equal(res.K.A, [[-3]])
    np.testing.assert_array_almost_equal(res.K.B, [[1]])
    np.testing.assert_array_almost_equal(res.K.C, [[-1]])
    np.testing.assert_array_almost_equal(res.K.D, [[0]])
    assert res.certificate.certified and res.solver == "SB10AD"
    # analytic optimum 0 (see test_lmi): the LMI reaches any positive target
    target = hinfsyn(P, 1, 1, gamma=1e-3)
    assert target.gamma == 1e-3 and target.certified_norm <= 1e-3


def test_riccati_false_claim_raises_with_numbers():
    # slycot 0.7.1 SB10AD on these plants reports a gamma its own closed loop
    # does not have (measured here; cf. DESIGN.md §6): seed 17 claims 2.486,
    # its loop has ||T||inf = 8.836; seed 12 claims 16.04 with an unstable loop
    # (max Re(eig) = +0.012)
    P = random_regular_plant(6, 3, 3, 2, 2, seed=17)
    with pytest.raises(CertificationError) as info:
        hinfsyn(P, 2, 2, method="riccati")
    cert = info.value.certificate
    assert not cert.certified and cert.stable and cert.norm > 3 * cert.gamma
    assert "AB13DD norm" in str(info.value)
    P = random_regular_plant(6, 3, 3, 2, 2, seed=12)
    with pytest.raises(CertificationError, match="unstable") as info:
        hinfsyn(P, 2, 2, method="riccati")
    assert not info.value.certificate.stable
    # the LMI controller for the same plant is certified
    assert hinfsyn(P, 2, 2).certificate.certified


def test_riccati_matches_lmi_on_regular_plant():
    # seed 0: slycot's gamma 7.116 is confirmed by its own closed loop (measured)
    P = random_regular_plant(6, 3, 3, 2, 2, seed=0)
    ric = hinfsyn(P, 2, 2, method="riccati")
    assert ric.certificate.certified
    assert hinfsyn(P, 2, 2).gamma_opt == pytest.approx(ric.gamma, rel=5e-3)


def test_singular_problem_lmi_yes_riccati_no():
    # D21 = 0 (y = x, no measurement noise) and D12 rank deficient on a z channel
    P = control.ss([[-1.0, 1.0], [0.0, 0.5]], [[1.0, 0.0], [0.0, 1.0]],
                   [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                   [[0, 0], [0, 1], [0, 0], [0, 0]])
    res = hinfsyn(P, 2, 1)
    assert res.certificate.certified
    with pytest.raises(PlantError, match="full row rank"):
        hinfsyn(P, 2, 1, method="riccati")


# ---------------------------------------------------------------- options

def test_no_keyword_is_silently_ignored(plant):
    # every keyword of the signature is recorded in options and documented
    sig = inspect.signature(hinfsyn)
    keywords = [n for n, p in sig.parameters.items() if p.kind is p.KEYWORD_ONLY]
    res = hinfsyn(plant, 1, 1)
    assert sorted(res.options) == sorted(keywords)
    for name in keywords:
        assert name in hinfsyn.__doc__
    with pytest.raises(TypeError, match="gama"):
        hinfsyn(plant, 1, 1, gama=3.0)
    # options that cannot apply to the Riccati method raise instead of being ignored
    for name, value in [("gamma", 10.0), ("backoff", 0.1), ("pole_region", {"min_decay": 1}),
                        ("time_limit", 5.0), ("solver_options", {"max_iter": 50}),
                        ("formulation", "full"), ("cap_factor", 2.0), ("scale", False)]:
        with pytest.raises(ValueError, match=name):
            hinfsyn(plant, 1, 1, method="riccati", **{name: value})


def test_target_gamma(plant, result):
    target = 1.2 * result.gamma_opt
    res = hinfsyn(plant, 1, 1, gamma=target)
    assert res.gamma == target and res.gamma_opt is None
    assert res.certified_norm <= target * (1 + 1e-3)
    with pytest.raises(InfeasibleError, match="gamma_opt") as info:
        hinfsyn(plant, 1, 1, gamma=0.8 * result.gamma_opt)
    assert "not achievable" in str(info.value)


def test_backoff_option(plant, result):
    res = hinfsyn(plant, 1, 1, backoff=0.1)
    assert res.gamma == pytest.approx(1.1 * res.gamma_opt)
    assert res.conditioning.coupling_margin > result.conditioning.coupling_margin
    with pytest.raises(ValueError, match="backoff"):
        hinfsyn(plant, 1, 1, backoff=-0.1)


@pytest.mark.parametrize("region", [
    {"max_magnitude": 12.0},
    {"min_damping": 0.7},
    {"min_decay": 0.7},
    {"max_magnitude": 20.0, "min_damping": 0.6, "min_decay": 0.5},
])
@pytest.mark.filterwarnings("ignore::synthesis.checks.SynthesisWarning")
def test_pole_region(plant, result, region):
    # without the region, this design has poles at |s| = 35.9, damping 0.35
    # and Re(s) = -0.35 (so each constraint below is active)
    free = np.linalg.eigvals(result.closed_loop.A)
    res = hinfsyn(plant, 1, 1, pole_region=region)
    poles = np.linalg.eigvals(res.closed_loop.A)
    if "max_magnitude" in region:
        assert np.abs(free).max() > region["max_magnitude"]
        assert np.abs(poles).max() <= region["max_magnitude"] * (1 + 1e-6)
    if "min_damping" in region:
        assert (-free.real / np.abs(free)).min() < region["min_damping"]
        assert (-poles.real / np.abs(poles)).min() >= region["min_damping"] - 1e-6
    if "min_decay" in region:
        assert free.real.max() > -region["min_decay"]
        assert poles.real.max() <= -region["min_decay"] + 1e-6
    assert res.gamma_opt >= result.gamma_opt * (1 - 1e-4)   # a constraint cannot help
    assert res.solves[0].formulation == "full"


def test_pole_region_bad_keys(plant):
    with pytest.raises(ValueError, match="max_radius"):
        hinfsyn(plant, 1, 1, pole_region={"max_radius": 3})
    with pytest.raises(ValueError, match="min_damping"):
        hinfsyn(plant, 1, 1, pole_region={"min_damping": 1.5})


def test_time_limit_is_passed_to_clarabel(plant):
    with pytest.raises(SolverTimeLimitError, match="time_limit=1e-06"):
        hinfsyn(plant, 1, 1, time_limit=1e-6)
    with pytest.raises(ValueError, match="time_limit"):
        hinfsyn(plant, 1, 1, time_limit=-1)


def test_solver_options(plant):
    with pytest.raises(NumericalError, match="max_iter=2"):
        hinfsyn(plant, 1, 1, solver_options={"max_iter": 2})
    with pytest.raises(ValueError, match="bogus_setting"):
        hinfsyn(plant, 1, 1, solver_options={"bogus_setting": 1})


def test_tol_formulation_cap_scale_options(plant, result):
    res = hinfsyn(plant, 1, 1, tol=1e-2, formulation="full", cap_factor=3.0, scale=False)
    assert res.certificate.tol == 1e-2
    assert res.solves[0].formulation == "full"
    assert res.options["cap_factor"] == 3.0 and res.options["scale"] is False
    assert res.gamma_opt == pytest.approx(result.gamma_opt, rel=1e-3)
    with pytest.raises(ValueError, match="cap_factor"):
        hinfsyn(plant, 1, 1, cap_factor=0.0)
    with pytest.raises(ValueError, match="formulation"):
        hinfsyn(plant, 1, 1, formulation="dense")
    with pytest.raises(ValueError, match="formulation='reduced' cannot impose pole_region"):
        hinfsyn(plant, 1, 1, formulation="reduced", pole_region={"min_decay": 1.0})
    with pytest.raises(ValueError, match="method"):
        hinfsyn(plant, 1, 1, method="ricatti")


def test_rank_tol_is_used(plant):
    # an absurdly loose rank tolerance declares the stabilizable plant unstabilizable
    # (or undetectable): proof that the option reaches the PBH test
    with pytest.raises(PlantError):
        hinfsyn(plant, 1, 1, rank_tol=0.9)


# ---------------------------------------------------------------- errors

def test_undetectable_plant():
    # unstable mode at s = 1 that y does not see
    P = control.ss(np.diag([1.0, -1.0]), [[1.0, 1.0], [1.0, 1.0]],
                   [[1.0, 1.0], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(PlantError, match=r"not detectable.*s = 1"):
        hinfsyn(P, 1, 1)


def test_unstabilizable_plant():
    # unstable mode at s = 2 that u does not move
    P = control.ss(np.diag([2.0, -1.0]), [[1.0, 0.0], [1.0, 1.0]],
                   [[1.0, 1.0], [1.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(PlantError, match=r"not stabilizable.*s = 2"):
        hinfsyn(P, 1, 1)


def test_dimension_mismatch_and_nan(plant):
    with pytest.raises(ValueError, match="nmeas=3"):
        hinfsyn(plant, 3, 1)
    with pytest.raises(ValueError, match="ncon=0"):
        hinfsyn(plant, 1, 0)
    with pytest.raises(ValueError, match="nmeas must be a positive integer"):
        hinfsyn(plant, 1.5, 1)
    A = plant.A.copy()
    A[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"P.A has 1 non-finite"):
        hinfsyn(control.ss(A, plant.B, plant.C, plant.D), 1, 1)
    with pytest.raises(ValueError, match="continuous time"):
        hinfsyn(control.ss(np.eye(4) * 0.5, plant.B, plant.C, plant.D, 0.01), 1, 1)
    with pytest.raises(ValueError, match="StateSpace"):
        hinfsyn(np.eye(3), 1, 1)


def test_imaginary_axis_zero_warns_but_solves():
    # G12(s) = 1/(s+1) - 1 = -s/(s+1): (A, B2, C1, D12) has a zero at s = 0
    P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, -1.0], [1.0, 0.0]])
    with pytest.warns(SynthesisWarning, match="imaginary axis at omega = 0"):
        res = hinfsyn(P, 1, 1)
    assert res.certificate.certified


def test_target_gamma_argument_checks(plant):
    with pytest.raises(ValueError, match="gamma"):
        hinfsyn(plant, 1, 1, gamma=-1.0)
    with pytest.raises(ValueError, match="gamma"):
        hinfsyn(plant, 1, 1, gamma=math.inf)


def test_riccati_handles_d22():
    # D22 != 0 is removed by the loop transformation around SB10AD as well; the
    # level is that of the D22 = 0 plant (same closed loops), and K is certified
    P = random_regular_plant(6, 3, 3, 2, 2, seed=0)
    D = P.D.copy()
    D[3:, 3:] = [[0.2, 0.0], [-0.1, 0.3]]
    P22 = control.ss(P.A, P.B, P.C, D)
    ric0 = hinfsyn(P, 2, 2, method="riccati")
    ric = hinfsyn(P22, 2, 2, method="riccati")
    assert ric.certificate.certified
    assert ric.gamma == pytest.approx(ric0.gamma, rel=1e-6)
    assert ric.certified_norm == pytest.approx(ric0.certified_norm, rel=1e-6)


def test_normal_rank_deficient_control_channel_warns():
    # the second control moves nothing (zero column in B2 and D12): the pencil
    # [[A - sI, B2], [C1, D12]] is rank deficient at every s
    P = control.ss([[-1.0]], [[1.0, 1.0, 0.0]], [[1.0], [0.0], [1.0]],
                   [[0, 0, 0], [0, 1, 0], [1, 0, 0]])
    with pytest.warns(SynthesisWarning, match="rank deficient at every s"):
        res = hinfsyn(P, 1, 2)
    assert res.certificate.certified


def test_random_plant_benchmark_rows():
    from experiments.benchmarks.synth_random import bench_random_plants, format_rows

    rows = bench_random_plants(sizes=[(4, 2, 2, 1, 1)], seed=3)
    (row,) = rows
    assert row.lmi_confirmed and row.lmi_norm <= row.lmi_gamma * (1 + 1e-3)
    assert row.n_states == 4 and row.seed == 3
    assert math.isfinite(row.riccati_gamma) and row.time_ratio > 0
    # the two methods agree when slycot's claim is confirmed by its closed loop
    if row.riccati_confirmed:
        assert row.lmi_gamma_opt == pytest.approx(row.riccati_gamma, rel=5e-3)
    assert "SB10AD" in format_rows(rows)
    with pytest.raises(ValueError, match="nz >= nu"):
        bench_random_plants(sizes=[(4, 2, 1, 2, 1)])


def test_backoff_with_target_gamma_is_rejected(plant):
    with pytest.raises(ValueError, match="backoff=0.2 does not apply with a target gamma"):
        hinfsyn(plant, 1, 1, gamma=10.0, backoff=0.2)


def test_options_are_snapshots(plant):
    opts = {"max_iter": 150}
    res = hinfsyn(plant, 1, 1, solver_options=opts, pole_region={"min_decay": 0.1})
    opts["max_iter"] = 1
    assert res.options["solver_options"]["max_iter"] == 150
    assert res.options["pole_region"].min_decay == 0.1


def test_badly_scaled_channels_do_not_fake_zeros():
    # The shipped quarter-car weights give a control pencil with
    # sigma_min/sigma_max ~ 1e-9 at every s (weight pole at 6.5e3 rad/s, tiny
    # D12); the zero and normal-rank tests must not mistake that for a zero.
    import warnings

    from synthesis.checks import check_imaginary_axis_zeros, partition_plant

    P = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    A = P.A.copy()
    A[0, :] *= 1e4
    B, D = P.B.copy(), P.D.copy()
    B[:, 2] *= 1e-4
    D[:2, 2] *= 1e-6
    data = partition_plant(control.ss(A, B, P.C, D), 1, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SynthesisWarning)
        found = check_imaginary_axis_zeros(data)
    assert found == {"control": [], "measurement": []}


def test_pbh_is_scale_invariant():
    # unstable mode at s = 1000 reached by u only through a tiny B2 (1e-9 in
    # these units, next to ||A|| = 1e3): still stabilizable; a relative rank test
    # of [A - sI, B2] would put it at ~1e-12 and reject it.
    from synthesis.checks import check_stabilizable_detectable, partition_plant

    A = np.array([[1e3, 1.0], [0.0, -1e3]])
    B = np.array([[1.0, 1e-9], [1.0, 1e-9]])
    C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    data = partition_plant(control.ss(A, B, C, D), 1, 1)
    check_stabilizable_detectable(data)            # must not raise
    # and with B2 orthogonal to the left eigenvector [2e3, 1] of s = 1000 it is rejected
    B0 = B.copy()
    B0[:, 1] = [1e-9, -2e-6]
    with pytest.raises(PlantError, match="not stabilizable.*s = 1000"):
        check_stabilizable_detectable(partition_plant(control.ss(A, B0, C, D), 1, 1))


def _fuzz_plants(seed, count, max_states):
    """Small random plants of mixed kinds: generic, D12 = 0, D21 = 0, D22 != 0
    (sparse D, open-loop stable or not, some with exact disturbance decoupling)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(2, max_states)); nw = int(rng.integers(1, 4))
        nz = int(rng.integers(1, 4)); nu = int(rng.integers(1, 3)); ny = int(rng.integers(1, 3))
        A = rng.standard_normal((n, n))
        A -= (np.linalg.eigvals(A).real.max() + rng.uniform(-1, 1)) * np.eye(n)
        B = rng.standard_normal((n, nw + nu))
        C = rng.standard_normal((nz + ny, n))
        D = rng.standard_normal((nz + ny, nw + nu)) * rng.choice([0, 1], size=(nz + ny, nw + nu))
        kind = rng.choice(["generic", "D12=0", "D21=0", "D11=0,D22"])
        if kind == "D12=0":
            D[:nz, nw:] = 0
        if kind == "D21=0":
            D[nz:, :nw] = 0
        if kind == "D11=0,D22":
            D[:nz, :nw] = 0
            D[nz:, nw:] = rng.standard_normal((ny, nu)) * 0.3
        yield kind, control.ss(A, B, C, D), ny, nu


# ~25 s: `semiactive bench synth --random` runs the larger family; test_lmi keeps a random slycot check by default
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::synthesis.checks.SynthesisWarning")
def test_random_small_plants_all_certified():
    # Regression for the fuzz that found: the own bisection underestimating a
    # stiff loop, AB13DD overestimating one, back-off levels below an inexact
    # gamma_opt, gamma_opt ~ 0 (exact decoupling), Clarabel's chordal
    # decomposition failing. Every plant must give a certified controller.
    for kind, P, ny, nu in _fuzz_plants(123, 40, 9):
        res = hinfsyn(P, ny, nu)
        assert res.certificate.certified, (kind, res.certificate.summary())


@pytest.mark.parametrize("fraction", [0.5, 0.95])
def test_target_gamma_below_optimum_on_the_quarter_car_is_infeasible_not_numerical(fraction):
    # Clarabel stalls (cvxpy SolverError) rather than certifying infeasibility
    # on this plant; the error must still say the target is below gamma_opt.
    # Reference: gamma_opt of the same plant from the minimum-gamma solve.
    from synthesis.design import build_generalized_plant, design_from_dict
    spec = design_from_dict({
        "name": "qc", "plant": {"kind": "quarter_car"}, "nominal_damping": 5000.0,
        "disturbances": [{"input": "x_r", "weight": {"integrator": {"gain": 0.05, "corner": 0.5}}}],
        "performance": [{"output": "a_s", "weight": {"constant": 0.1}},
                        {"output": "u", "weight": {"constant": 1e-4}}],
        "measurements": [{"output": "v_def", "noise": {"constant": 1e-3}}],
    })
    gp = build_generalized_plant(spec)
    gamma_opt = hinfsyn(gp.P, gp.nmeas, gp.ncon).gamma_opt
    with pytest.raises(InfeasibleError, match="not achievable"):
        hinfsyn(gp.P, gp.nmeas, gp.ncon, gamma=fraction * gamma_opt)


def _quarter_car_variant(performance_weight=None, noise_factor=1.0, first_version=False):
    """The shipped quarter-car weights with the a_s weight replaced and/or the noises scaled."""
    import copy
    from pathlib import Path

    import yaml

    from synthesis.design import build_generalized_plant, design_from_dict
    data = yaml.safe_load((Path(__file__).parents[1] / "synthesis/designs/quarter_car.yaml").read_text())
    data = copy.deepcopy(data)
    if first_version:   # the file's first version (its tuning record): c_nom 5000, force weight 1e-4
        data["nominal_damping"] = 5000.0
        data["performance"][3]["weight"] = {"makeweight": {"dcgain": 1e-4, "crossover": [300, 2.5e-4],
                                                           "hfgain": 5e-3, "order": 1}}
    if performance_weight is not None:
        data["performance"][0]["weight"] = performance_weight
    for channel in data["measurements"]:
        channel["noise"]["constant"] *= noise_factor
    return build_generalized_plant(design_from_dict(data))


@pytest.mark.parametrize("variant, backoff", [
    # 10-15 s each: the default run keeps the hardest case (the third, with the retry) only
    pytest.param(dict(performance_weight={"wk": {"gain": 0.3}}), 0.01, marks=pytest.mark.slow),
    pytest.param(dict(performance_weight={"wk": {"gain": 1.0}}, noise_factor=10.0, first_version=True), 0.01,
                 marks=pytest.mark.slow),
    # Wk x3: the first minimum-gamma solve failed outright (Clarabel "failed"); it now
    # retries with a stronger static regularization and balances from that rough solution
    (dict(performance_weight={"wk": {"gain": 3.0}}), 0.01),
])
def test_backoff_solves_at_the_first_level_on_ill_conditioned_weights(variant, backoff):
    # Regression: with the ISO Wk weight (8 states in companion form) the first
    # minimum-gamma solution had cond(X), cond(Y) ~ 1e7..1e8; gamma_opt came out
    # 12-40 % above the optimum and every back-off level of the ladder failed
    # (InfeasibleError / NumericalError). Reference for gamma_opt: the certified
    # H-inf norm (slycot AB13DD via the certificate) of the LMI's own backoff=0
    # controller, an independent upper bound that must match it; slycot's
    # Riccati hinfsyn is no reference here (its loops miss its claims: 0.122
    # for a claimed 0.0665 with Wk gain 0.3).
    # Measured gamma_opt: 0.070077 (Wk 0.3), 0.342436 (first version, Wk 1, noise x10),
    # 0.69145 (Wk 3), each confirmed by its backoff=0 controller's certified norm to 1e-4;
    # the first, ill-conditioned solves said 0.0787, 0.3528 and "failed".
    gp = _quarter_car_variant(**variant)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SynthesisWarning)   # no raised level, no inaccurate solve
        # (K of the noise x10 variant has 2 unstable poles with Dk 0 and with Dk free: warned,
        # and not this test's subject; stable_controller=True finds a stable K at 1.0201 gamma_opt)
        warnings.filterwarnings("ignore", message=r".*the controller K has \d+ unstable pole",
                                category=SynthesisWarning)
        res = hinfsyn(gp.P, gp.nmeas, gp.ncon, backoff=backoff)
    assert res.gamma == pytest.approx((1 + backoff) * res.gamma_opt, rel=1e-12)
    assert res.certificate.certified
    # no controller beats the optimum: a certified norm below gamma_opt means gamma_opt is
    # overestimated (before the fix: 0.68..0.99 gamma_opt on these plants)
    assert res.certified_norm >= res.gamma_opt * (1 - 1e-4)


def test_feedthrough_free_keeps_dk_a_variable_and_auto_makes_k_strictly_proper():
    """feedthrough="auto" fixes Dk = 0 when D11 = 0 (DGKF 1989: lossless for gamma); "free" keeps it.

    Reference: the shipped quarter-car design (D11 = 0). Both controllers are certified at their
    level, and the levels agree to the back-off tolerance (the same gamma is reachable either way);
    "free" gives a controller with a nonzero feedthrough, which the semi-active loop tells apart.
    """
    from synthesis.design import load_design, shipped_design, synthesize

    spec = load_design(shipped_design("quarter_car"))
    strict = synthesize(spec)
    free = synthesize(spec.model_copy(update={"solver": {**dict(spec.solver), "feedthrough": "free"}}))
    assert np.all(np.asarray(strict.K.D) == 0.0)
    assert np.max(np.abs(np.asarray(free.K.D))) > 1e-6
    for design in (strict, free):  # independent closed-loop norm at or below the reported level
        assert design.certified_norm <= design.result.gamma * (1 + 1e-3)
    assert free.result.gamma == pytest.approx(strict.result.gamma, rel=2e-3)


def test_feedthrough_option_is_checked():
    with pytest.raises(ValueError, match="feedthrough must be one of"):
        from synthesis.lmi import solve_lmi
        solve_lmi(None, 1, 1, feedthrough="zero")


def test_bad_feedthrough_in_a_weights_file_names_the_field():
    from synthesis.design import load_design, shipped_design, synthesize

    spec = load_design(shipped_design("quarter_car"))
    bad = spec.model_copy(update={"solver": {**dict(spec.solver), "feedthrough": "zero"}})
    with pytest.raises(ValueError, match=r"solver\.feedthrough: feedthrough must be one of \('auto', 'free'\)"):
        synthesize(bad)
