"""Tests of the LMI formulations and the controller reconstruction (synthesis.lmi).

Reference values and where they come from are stated next to each case.
"""

import math

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis.certificate import certify
from synthesis.checks import PlantPartition, partition_plant
from synthesis.lmi import (
    apply_scaling,
    compute_scaling,
    coupling_factors,
    reconstruct_controller,
    solve_lmi,
    solve_min_gamma,
)

def state_feedback_plant(a=-1.0, b1=1.0, b2=1.0, c1=1.0, d=1.0):
    """dx = a x + b1 w + b2 u, z = [c1 x; d u], y = x  (D21 = 0: singular).

    Analytic optimum (derived here): with y = x the problem is the
    state-feedback one, whose level gamma is achievable iff the scalar
    Riccati equation 2 a X - q X^2 + c1^2 = 0, q = b2^2/d^2 - b1^2/gamma^2,
    has a stabilizing solution X >= 0 (closed-loop pole -sqrt(a^2 + q c1^2)).
    For a < 0 this holds iff a^2 + q c1^2 > 0, i.e.
    gamma > gamma_opt = b1 / sqrt(b2^2/d^2 + a^2/c1^2).
    For a = -1, b1 = b2 = c1 = d = 1: gamma_opt = 1/sqrt(2), reached by the
    static u = -x (z = [1; -1]/(s + 2) w, peak sqrt(2)/2 at DC).
    """
    return control.ss([[a]], [[b1, b2]], [[c1], [0.0], [1.0]], [[0, 0], [0, d], [0, 0]])


@pytest.mark.filterwarnings("ignore::synthesis.checks.SynthesisWarning")  # backoff=0: inaccurate by design
def test_state_feedback_analytic_gamma():
    # reference: analytic gamma_opt = 1/sqrt(2) (state_feedback_plant docstring)
    design = solve_lmi(state_feedback_plant(), 1, 1, backoff=0.0)
    assert design.gamma_opt == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    # second analytic point: a = -2, b1 = 3, b2 = 1, c1 = 2, d = 0.5:
    # gamma_opt = 3 / sqrt(1/0.25 + 4/4) = 3/sqrt(5)
    design = solve_lmi(state_feedback_plant(-2.0, 3.0, 1.0, 2.0, 0.5), 1, 1, backoff=0.0)
    assert design.gamma_opt == pytest.approx(3 / math.sqrt(5), rel=1e-6)


def test_dual_singular_plant_has_same_gamma():
    # The transposed plant (A', C', B', D') with nmeas/ncon swapped has the same
    # optimal level (||G'||inf = ||G||inf, lft(P,K)' = lft(P', K')); here it
    # has D12 = 0 (z = x, no direct control feedthrough): singular in D12.
    P = state_feedback_plant()
    Pt = control.ss(P.A.T, P.C.T, P.B.T, P.D.T)
    data = partition_plant(Pt, 1, 1)
    assert not data.D12.any()
    design = solve_lmi(Pt, 1, 1)
    assert design.gamma_opt == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    cert = certify(Pt, design.K, 1, 1, design.gamma)
    assert cert.certified, cert.summary()


def test_static_parrott_problem():
    # z = [[1, 1], [1, K]] w (no dynamics reach z). Parrott's theorem:
    # min_K ||[[a, b], [c, K]]|| = max(||[a b]||, ||[a; c]||) = sqrt(2) for
    # a = b = c = 1 (K = 0 would give the golden ratio 1.618). A dynamic K
    # cannot beat it, as the bound holds at every frequency.
    P = control.ss([[-1.0]], [[0.0, 0.0, 0.0]], [[0.0], [0.0], [0.0]],
                   [[1, 1, 0], [1, 0, 1], [0, 1, 0]])
    design = solve_lmi(P, 1, 1)
    assert design.gamma_opt == pytest.approx(math.sqrt(2), rel=1e-6)
    cert = certify(P, design.K, 1, 1, design.gamma)
    assert cert.certified, cert.summary()
    # the static gain of K is the Parrott completion (here -1 gives [[1,1],[1,-1]]
    # with norm sqrt(2)); the closed-loop norm must not exceed the level
    assert cert.norm <= design.gamma * (1 + 1e-3)


def test_python_control_example_has_zero_optimum():
    # python-control control/tests/robust_test.py::testHinfsyn plant
    # (A=-1, B1=B2=C1=C2=1, D12=D21=1). Analytic: w = y - x, so the observer
    # xh' = -2 xh + y + u reproduces x exactly and u = -xh gives z = x - xh = 0
    # (error dynamics e' = -2e): the infimum of gamma is 0.
    P = control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    opt = solve_min_gamma(partition_plant(P, 1, 1))
    assert opt.gamma < 1e-6


def test_reduced_and_full_formulations_agree():
    # two formulations of the same bounded-real LMI (Ahat eliminated by the
    # projection lemma vs kept): same optimum to solver accuracy. gamma_opt is
    # the first (minimum-gamma) solve's; the controllers come from the default
    # 1 % back-off, because the gamma-optimal reconstruction (backoff=0) is
    # ill-conditioned by nature and its K was unstable on one LAPACK build.
    P = random_regular_plant(5, 3, 3, 2, 2, seed=4)
    red = solve_lmi(P, 2, 2, formulation="reduced")
    full = solve_lmi(P, 2, 2, formulation="full")
    # (the infimum is approached with ||X||, ||Y|| -> inf, so each solve stops
    # ~1e-5..1e-4 above it: compare at 1e-4)
    assert red.gamma_opt == pytest.approx(full.gamma_opt, rel=1e-4)
    for design in (red, full):
        cert = certify(P, design.K, 2, 2, design.gamma)
        assert cert.certified, cert.summary()


def test_matches_slycot_on_regular_random_plants():
    # reference: slycot SB10AD via control.hinfsyn, trusted only where its own
    # closed loop confirms its gamma (certify at that gamma)
    confirmed = 0
    for seed in (0, 1, 4, 12):
        P = random_regular_plant(6, 3, 3, 2, 2, seed)
        K_s, _, g_s, _ = control.hinfsyn(P, 2, 2)
        cert_s = certify(P, K_s, 2, 2, float(g_s))
        design = solve_lmi(P, 2, 2)
        cert = certify(P, design.K, 2, 2, design.gamma)
        assert cert.certified, cert.summary()
        if cert_s.certified:
            confirmed += 1
            assert design.gamma_opt == pytest.approx(g_s, rel=5e-3)
        else:
            # slycot's claim is false (seed 12: claims 16.04, its loop is unstable);
            # the LMI optimum must still not exceed what its controller achieves
            assert design.gamma_opt <= cert_s.norm * (1 + 1e-3)
    assert confirmed >= 3


@pytest.mark.filterwarnings("ignore::synthesis.checks.SynthesisWarning")  # backoff=0: inaccurate by design
def test_gamma_invariant_under_state_similarity_and_io_scaling():
    # The optimum is a property of the input-output problem, not of the
    # coordinates. Each solve stops slightly above the (unattained) infimum
    # (measured: 4.21249 and 4.21316 vs slycot's 4.21234 for this plant), so
    # the comparison is at 1e-3; a wrong transform changes gamma far more.
    P = random_regular_plant(6, 3, 3, 2, 2, seed=1)
    ref = solve_lmi(P, 2, 2, backoff=0.0).gamma_opt
    rng = np.random.default_rng(7)
    T = rng.standard_normal((6, 6)) + 3 * np.eye(6)   # well-conditioned similarity
    Ti = np.linalg.inv(T)
    Pt = control.ss(Ti @ P.A @ T, Ti @ P.B, P.C @ T, P.D)
    assert solve_lmi(Pt, 2, 2, backoff=0.0).gamma_opt == pytest.approx(ref, rel=1e-3)
    # u -> diag(su) u, y -> diag(sy) y: the controller absorbs both, gamma unchanged
    su, sy = np.array([1e3, 0.01]), np.array([50.0, 1e-2])
    B = P.B.copy(); B[:, 3:] *= su
    D = P.D.copy(); D[:, 3:] *= su; D[3:, :] *= sy[:, None]
    C = P.C.copy(); C[3:, :] *= sy[:, None]
    Ps = control.ss(P.A, B, C, D)
    scaled = solve_lmi(Ps, 2, 2, backoff=0.0)
    assert scaled.gamma_opt == pytest.approx(ref, rel=1e-3)
    assert certify(Ps, scaled.K, 2, 2, scaled.gamma).certified
    # the built-in scaling is exact: switching it off gives the same optimum
    assert solve_lmi(P, 2, 2, backoff=0.0, scale=False).gamma_opt == pytest.approx(ref, rel=1e-3)


def test_scaling_is_exact_powers_of_two():
    P = random_regular_plant(5, 2, 2, 1, 1, seed=3)
    P = control.ss(P.A * 1e3, P.B, P.C * 1e-4, P.D)
    data = partition_plant(P, 1, 1)
    sc = compute_scaling(data)
    for v in (sc.state, sc.u, sc.y):
        assert np.all(np.log2(v) == np.round(np.log2(v)))
    ds = apply_scaling(data, sc)
    # eigenvalues unchanged by a diagonal similarity
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ds.A)),
                               np.sort_complex(np.linalg.eigvals(data.A)), rtol=1e-10)


def test_transposed_reconstruction_orientation_is_unstable():
    # I - XY = N M' is the correct factorization (Scherer et al. 1997); using the
    # factors of I - YX (the transposed orientation) gives a wrong controller.
    P = random_regular_plant(6, 3, 3, 2, 2, seed=0)
    data = partition_plant(P, 2, 2)
    sol = solve_min_gamma(data)
    good = control.ss(*reconstruct_controller(data, sol))
    bad = control.ss(*reconstruct_controller(data, sol, coupling_factors(sol.X, sol.Y, transposed=True)))
    assert certify(P, good, 2, 2, sol.gamma).certified
    cl_bad = P.lft(bad, 2, 2)
    assert np.linalg.eigvals(cl_bad.A).real.max() > 0


def test_d22_loop_transformation():
    # With y = C2 x + D21 w + D22 u the achievable level is the same as with
    # D22 = 0 (K = K0 (I + D22 K0)^-1 gives the same closed loop), so gamma_opt
    # is unchanged and the transformed K is certified on the D22 plant.
    P = random_regular_plant(5, 3, 3, 2, 2, seed=2)
    D = P.D.copy()
    D[3:, 3:] = np.array([[0.3, -0.2], [0.1, 0.5]])
    P22 = control.ss(P.A, P.B, P.C, D)
    d0 = solve_lmi(P, 2, 2)
    d22 = solve_lmi(P22, 2, 2)
    assert d22.gamma_opt == pytest.approx(d0.gamma_opt, rel=1e-4)
    cert = certify(P22, d22.K, 2, 2, d22.gamma)
    assert cert.certified, cert.summary()
    # and the D22 = 0 controller is NOT right for the D22 plant (the test can fail)
    wrong = certify(P22, d0.K, 2, 2, d0.gamma)
    assert not wrong.certified or abs(wrong.norm - cert.norm) > 1e-6


@pytest.mark.filterwarnings("ignore::synthesis.checks.SynthesisWarning")  # backoff=0: inaccurate by design
def test_backoff_improves_conditioning():
    # gamma-optimal controllers are ill-conditioned (DESIGN.md §6); the
    # back-off re-solve maximizing the coupling margin must increase mu and
    # not exceed (1 + backoff) gamma_opt.
    P = random_regular_plant(6, 3, 3, 2, 2, seed=5)
    opt = solve_lmi(P, 2, 2, backoff=0.0)
    bo = solve_lmi(P, 2, 2, backoff=0.05)
    assert bo.gamma == pytest.approx(1.05 * bo.gamma_opt)
    assert bo.conditioning.coupling_margin > 2 * opt.conditioning.coupling_margin
    assert certify(P, bo.K, 2, 2, bo.gamma).certified


def test_partition_shapes():
    P = random_regular_plant(4, 3, 2, 1, 2, seed=0)
    d = partition_plant(P, 2, 1)
    assert isinstance(d, PlantPartition)
    assert (d.n, d.nw, d.nu, d.nz, d.ny) == (4, 3, 1, 2, 2)
    np.testing.assert_array_equal(d.D21, P.D[2:, :3])


def test_cap_bounds_x_and_y():
    # min_gamma="lmi": the margin problem caps ||X||, ||Y|| at cap_factor * max(||X_opt||, ||Y_opt||, 1)
    P = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    opt = solve_lmi(P, 1, 1, backoff=0.0)
    ref = max(opt.conditioning.norm_X, opt.conditioning.norm_Y, 1.0)
    for factor in (0.3, 1.0):
        d = solve_lmi(P, 1, 1, backoff=0.05, cap_factor=factor, min_gamma="lmi")
        assert max(d.conditioning.norm_X, d.conditioning.norm_Y) <= factor * ref * (1 + 1e-5)
        assert certify(P, d.K, 1, 1, d.gamma).certified
    # the Riccati route caps them at cap_factor * RICCATI_CAP_FACTOR * (1, 8 or 64) * the size any
    # feasible pair needs at the optimum (synthesis.gamma_iteration)
    from synthesis.gamma_iteration import riccati_gamma_opt
    from synthesis.lmi import RICCATI_CAP_FACTOR, _open_loop_size, apply_scaling, compute_scaling

    data = partition_plant(P, 1, 1)
    d0 = apply_scaling(data, compute_scaling(data))
    size = max(riccati_gamma_opt(d0, start=_open_loop_size(d0)).best.lmi_size(), 1.0)
    for factor in (0.3, 1.0):
        d = solve_lmi(P, 1, 1, backoff=0.05, cap_factor=factor)
        assert d.gamma_opt_method == "riccati"
        assert max(d.conditioning.norm_X, d.conditioning.norm_Y) <= factor * RICCATI_CAP_FACTOR * 64 * size * (1 + 1e-5)
        assert certify(P, d.K, 1, 1, d.gamma).certified


def test_target_below_optimum_is_infeasible():
    # the margin problem has mu free; an unreachable level shows as mu <= 0
    from synthesis.checks import InfeasibleError

    P = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    gopt = solve_lmi(P, 1, 1).gamma_opt
    with pytest.raises(InfeasibleError, match=r"gamma_opt = 5\.71"):
        solve_lmi(P, 1, 1, gamma=0.8 * gopt)
    # a too small cap (here 10 < ||Y_opt|| = 429) makes a reachable level
    # infeasible even after the retry with the cap from the gamma_opt solution
    with pytest.raises(InfeasibleError, match="raise cap_factor"):
        solve_lmi(P, 1, 1, gamma=1.2 * gopt, cap_factor=1e-2)


def test_projected_formulation_same_optimum():
    # Gahinet-Apkarian projected LMIs (controller variables eliminated) vs the
    # reduced SGC form: the same existence condition, so the same optimum
    P = random_regular_plant(6, 3, 3, 2, 2, seed=0)
    red = solve_lmi(P, 2, 2, formulation="reduced")
    proj = solve_lmi(P, 2, 2, formulation="projected")
    assert proj.solves[0].formulation == "projected"
    assert proj.solves[1].formulation == "reduced"
    assert proj.gamma_opt == pytest.approx(red.gamma_opt, rel=1e-4)
    assert certify(P, proj.K, 2, 2, proj.gamma).certified
    with pytest.raises(ValueError, match="backoff > 0"):
        solve_lmi(P, 2, 2, formulation="projected", backoff=0.0)


@pytest.mark.slow
@pytest.mark.parametrize("size", [(16, 12, 8, 6, 12), (24, 8, 8, 4, 6)])
def test_larger_random_plants_match_slycot(size):
    # reference: slycot SB10AD where its own closed loop confirms its gamma
    # (measured: 16 states 5.2725, 24 states 4.2211, both confirmed)
    n, nw, nz, nu, ny = size
    P = random_regular_plant(n, nw, nz, nu, ny, seed=0)
    K_s, _, g_s, _ = control.hinfsyn(P, ny, nu)
    assert certify(P, K_s, ny, nu, float(g_s)).certified
    design = solve_lmi(P, ny, nu)
    assert design.gamma_opt == pytest.approx(g_s, rel=5e-3)
    assert certify(P, design.K, ny, nu, design.gamma).certified


@pytest.mark.slow
def test_badly_scaled_exact_decoupling_plant_solves():
    """The random family's 16-state badly scaled plant (experiments.benchmarks.synth_family) is an
    exact-decoupling problem: slycot SB10AD's controller on its unscaled twin reaches 1.3e-11, so
    gamma_opt ~ 0 and the back-off runs at the floor level (1e-4 of the open-loop size). Every
    earlier rung of the tiny-gamma ladder fails on it (infeasible up to cap 1e6, the iteration
    limit at the gamma_opt solution's cap); the last one (cap 1e9) solves it. Certified by
    `hinfsyn`'s independent certificate at the level it reports."""
    import warnings

    from experiments.benchmarks.synth_family import family
    from synthesis import SynthesisWarning, hinfsyn

    kind, n, ny, nu, P = family(sizes=(16,), classes=("badly_scaled",))[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SynthesisWarning)
        res = hinfsyn(P, ny, nu)
    assert res.certificate.certified
    assert res.gamma_opt < 1e-3 * res.gamma        # gamma_opt ~ 0: designed at the floor level
    assert res.certified_norm <= res.gamma * (1 + 1e-3)
