"""Tests of the smallest-controller reconstruction (synthesis.min_norm, reconstruction="min_norm")."""

import math
import warnings

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_family import balanced_norm, family, verified_norm
from synthesis import hinfsyn
from synthesis.checks import NumericalError, partition_plant
from synthesis.lmi import apply_scaling, compute_scaling, reconstruct_controller, solve_lmi, solve_max_margin, \
    solve_min_gamma
from synthesis.min_norm import (
    MIN_NORM_BACKOFF,
    balance_realization,
    balanced_lyapunov,
    closed_loop_lyapunov,
    min_norm_controller,
)


def _spd(n, seed, scale=1.0):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    return scale * (M @ M.T + n * np.eye(n))


def test_closed_loop_lyapunov_has_x_as_corner_and_y_as_corner_of_its_inverse():
    """Gahinet & Apkarian (1994), Lemma 4.1: P_cl = [[X, N], [N', *]] with inverse [[Y, *], [*, *]]
    exists iff [[Y, I], [I, X]] > 0; analytic identities, checked to round-off."""
    Y = _spd(4, 1)
    X = np.linalg.inv(Y) + _spd(4, 2, 0.1)          # X - Y^-1 > 0
    P, N = closed_loop_lyapunov(X, Y)
    assert np.allclose(P[:4, :4], X)
    assert np.allclose(np.linalg.inv(P)[:4, :4], Y, rtol=1e-9, atol=1e-12)
    assert np.allclose(N @ N.T, X - np.linalg.inv(Y))
    with pytest.raises(NumericalError, match="not positive definite"):
        closed_loop_lyapunov(np.linalg.inv(Y) - 1e-3 * np.eye(4), Y)


def test_balanced_lyapunov_corners_and_conditioning():
    """X = Y = diag(sigma): corner of P_cl is diag(sigma), of its inverse diag(sigma) too; each 2x2
    block has eigenvalues s +- sqrt(s^2 - 1), so cond(P_cl) = (s + sqrt(s^2 - 1))^2 (analytic)."""
    sigma = np.array([6.0e3, 2.0e3, 1.2e2, 1.0007])
    P = balanced_lyapunov(sigma)
    assert np.allclose(P[:4, :4], np.diag(sigma))
    assert np.allclose(np.linalg.inv(P)[:4, :4], np.diag(sigma), rtol=1e-8)
    s = sigma.max()
    assert np.linalg.cond(P) == pytest.approx((s + math.sqrt(s * s - 1)) ** 2, rel=1e-6)
    with pytest.raises(NumericalError, match="must be > 1"):
        balanced_lyapunov(np.array([2.0, 1.0]))


def test_balance_realization_keeps_the_transfer_function_and_balances_rows_and_columns():
    rng = np.random.default_rng(4)
    t = 10.0 ** rng.uniform(-3, 3, 5)
    A = rng.standard_normal((5, 5)) * t[None, :] / t[:, None] - 3 * np.eye(5)
    B, C, D = rng.standard_normal((5, 2)) / t[:, None], rng.standard_normal((1, 5)) * t[None, :], np.ones((1, 2))
    Ab, Bb, Cb, Db = balance_realization(A, B, C, D)
    for w in (0.0, 0.3, 3.0, 30.0):        # same frequency response
        G = C @ np.linalg.solve(1j * w * np.eye(5) - A, B) + D
        Gb = Cb @ np.linalg.solve(1j * w * np.eye(5) - Ab, Bb) + Db
        assert np.allclose(G, Gb, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(np.block([[Ab, Bb], [Cb, Db]]), 2) < 1e-2 * np.linalg.norm(np.block([[A, B], [C, D]]), 2)
    # row / column norms (off-diagonal) within the factor 2 of a powers-of-two scaling
    for i in range(5):
        row = np.hypot(np.linalg.norm(np.delete(Ab[i], i)), np.linalg.norm(Bb[i]))
        col = np.hypot(np.linalg.norm(np.delete(Ab[:, i], i)), np.linalg.norm(Cb[:, i]))
        assert 0.25 <= row / col <= 4.0


def _family_plant(kind, n):
    """``(P, nmeas, ncon)`` of the seeded random family (seed 0)."""
    (_, _, ny, nu, P), = family(sizes=(n,), classes=(kind,))
    return P, ny, nu


@pytest.fixture(scope="module")
def d11_plant():
    """The 2-state D11 != 0 plant of the random family, where the central controller's fast pole
    was measured to run off as 1/backoff (tests/test_harness.py)."""
    return _family_plant("d11", 2)


def test_min_norm_controller_meets_the_level_with_a_small_k(d11_plant):
    """The pair of the margin solve at 1.001 gamma_opt admits a controller at 1.002 gamma_opt;
    the central controller of the same pair is feasible too (Gahinet & Apkarian 1994), so the
    smallest one is no larger, and measured on this plant far smaller and far slower."""
    P, ny, nu = d11_plant
    d = apply_scaling(partition_plant(P, ny, nu), compute_scaling(partition_plant(P, ny, nu)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opt = solve_min_gamma(d, warn_inaccurate=False)
        cap = max(np.linalg.norm(opt.X, 2), np.linalg.norm(opt.Y, 2), 1.0)
        sol = solve_max_margin(d, 1.001 * opt.gamma, cap)
    (Ak, Bk, Ck, Dk), stats = min_norm_controller(d, sol.X, sol.Y, 1.002 * opt.gamma)
    assert stats.stage == "min_norm" and stats.psd_sizes == (2 * d.n + d.nw + d.nz,)
    Pd = control.ss(d.A, np.hstack([d.B1, d.B2]), np.vstack([d.C1, d.C2]),
                    np.block([[d.D11, d.D12], [d.D21, np.zeros((d.ny, d.nu))]]))
    K = control.ss(Ak, Bk, Ck, Dk)
    central = control.ss(*reconstruct_controller(d, sol))
    norm = verified_norm(Pd, K, ny, nu)                     # AB13DD and Hamiltonian bisection agree
    assert math.isfinite(norm) and norm <= 1.002 * opt.gamma * (1 + 1e-6)
    assert verified_norm(Pd, central, ny, nu) <= 1.001 * opt.gamma * (1 + 1e-4)
    fastest = np.abs(np.linalg.eigvals(Ak)).max()
    assert fastest < 0.2 * np.abs(np.linalg.eigvals(central.A)).max()
    assert balanced_norm(K) < 0.5 * balanced_norm(central)
    # a strictly proper one exists too (the central K of a Dk = 0 pair is one), at a larger norm
    (Ak0, Bk0, Ck0, Dk0), _ = min_norm_controller(d, sol.X, sol.Y, 1.002 * opt.gamma, dk_zero=True)
    assert np.all(Dk0 == 0.0)
    assert verified_norm(Pd, control.ss(Ak0, Bk0, Ck0, Dk0), ny, nu) <= 1.002 * opt.gamma * (1 + 1e-6)
    assert np.linalg.norm(np.block([[Ak0, Bk0], [Ck0, Dk0]])) >= np.linalg.norm(np.block([[Ak, Bk], [Ck, Dk]])) * (1 - 1e-3)


def test_hinfsyn_min_norm_against_the_central_controller_at_1_percent(d11_plant):
    """Measured on this plant (`semiactive bench synth --random`, d11 class): the central controller at
    1 % achieves 1.0099 gamma_opt with K's fastest pole 51x the plant's; the smallest controller at
    0.2 % achieves <= 1.002 gamma_opt with a pole below 10x and a smaller balanced ||K||."""
    P, ny, nu = d11_plant
    central = hinfsyn(P, ny, nu, backoff=0.01, reconstruction="central")
    small = hinfsyn(P, ny, nu, backoff=MIN_NORM_BACKOFF, reconstruction="min_norm")
    assert small.reconstruction == "min_norm" and small.reconstruction_note == ""
    assert central.reconstruction == "central"
    assert small.certificate.certified
    assert small.gamma == pytest.approx((1 + MIN_NORM_BACKOFF) * small.gamma_opt, rel=1e-12)
    assert small.certified_norm <= small.gamma * (1 + 1e-9)
    assert central.certified_norm / central.gamma_opt > 1.009
    plant_pole = np.abs(np.linalg.eigvals(P.A)).max()
    assert small.conditioning.controller_fastest_pole < 10 * plant_pole
    assert central.conditioning.controller_fastest_pole > 30 * plant_pole
    assert balanced_norm(small.K) < balanced_norm(central.K)
    assert "min_norm reconstruction" in small.summary()


@pytest.mark.parametrize("kind, n", [("regular", 4), ("regular", 8), ("d11", 6)])
def test_min_norm_is_within_0_2_percent_of_slycot(kind, n):
    """Riccati cross-check (slycot SB10AD through control.hinfsyn, its closed loop verified by two
    independent norms): on regular plants slycot's controller is within its own tolerance of the
    optimum, and the smallest controller at 0.2 % back-off is within 0.2 % of it."""
    P, ny, nu = _family_plant(kind, n)
    res = hinfsyn(P, ny, nu, backoff=MIN_NORM_BACKOFF, reconstruction="min_norm")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K, _, _, _ = control.hinfsyn(P, ny, nu)
    slycot = verified_norm(P, K, ny, nu)
    assert math.isfinite(slycot)
    assert res.certified_norm <= 1.002 * slycot
    assert res.gamma_opt <= slycot * (1 + 1e-3)        # the LMI minimum is not above a verified norm


def test_min_norm_falls_back_with_the_reason_where_it_does_not_apply(d11_plant):
    P, ny, nu = d11_plant
    target = hinfsyn(P, ny, nu).gamma * 1.05
    res = hinfsyn(P, ny, nu, gamma=target, reconstruction="min_norm")
    assert res.reconstruction == "central" and "target gamma" in res.reconstruction_note
    with warnings.catch_warnings():                 # (the gamma-optimal K is not certifiable: no hinfsyn)
        warnings.simplefilter("ignore")
        design = solve_lmi(P, ny, nu, backoff=0.0, reconstruction="min_norm")
    assert design.reconstruction == "central" and "backoff=0" in design.reconstruction_note


def test_bad_reconstruction_is_named():
    P, ny, nu = _family_plant("regular", 2)
    with pytest.raises(ValueError, match=r"reconstruction must be one of \('central', 'min_norm'\)"):
        solve_lmi(P, ny, nu, reconstruction="smallest")
    with pytest.raises(ValueError, match="reconstruction="):
        hinfsyn(P, ny, nu, method="riccati", reconstruction="min_norm")


def test_bench_synth_random_reconstruction_is_passed_through_and_judged(capsys, monkeypatch):
    from experiments.benchmarks import synth_family
    from experiments.cli import main

    seen = []
    monkeypatch.setattr(synth_family, "bench_family", lambda **options: seen.append(options) or [])
    assert main(["bench", "synth", "--random", "--reconstruction", "min_norm"]) == 0
    assert "reconstruction=min_norm" in capsys.readouterr().out
    assert seen == [{"reconstruction": "min_norm"}]
    assert main(["bench", "sim", "--reconstruction", "min_norm"]) == 2
    assert "--reconstruction applies only to `bench synth --random`" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["bench", "synth", "--random", "--reconstruction", "smallest"])


def test_bench_family_refuses_a_bad_reconstruction_before_solving():
    from experiments.benchmarks.synth_family import bench_family

    with pytest.raises(ValueError, match="reconstruction must be one of"):
        bench_family(sizes=(2,), classes=("regular",), reconstruction="smallest")


def test_family_accuracy_takes_the_largest_class_median_and_worst():
    """Hand-made rows: class a ratios 1.001, 1.003, 1.010 (median 1.003, worst 1.010), class b 1.0, 1.002."""
    from experiments.benchmarks.synth_family import FamilyRow, family_accuracy

    def row(kind, norm, gamma_opt=1.0):
        return FamilyRow(kind, 2, 1, 1, gamma_opt, norm, True, 0.1, 1.0, 1.0, math.nan, math.nan, 0.1,
                         math.nan, 1.0, "")

    rows = [row("a", 1.001), row("a", 1.003), row("a", 1.010), row("b", 1.0, 1.0005), row("b", 1.002)]
    median, worst, gap = family_accuracy(rows)
    assert median == pytest.approx(1.003) and worst == pytest.approx(1.010) and gap == pytest.approx(1.0005)


def test_min_norm_with_d22_certifies_and_the_loop_transformation_is_exact():
    """D22 != 0: the smallest controller is found for the D22 = 0 plant and loop-transformed
    (K = K0 (I + D22 K0)^-1): the closed loop of K on the D22 plant is that of K0 on the D22 = 0
    plant (an exact identity). The transformation moves K's own poles: on this plant K has 2
    unstable poles where the central one has none, so hinfsyn keeps the central one and says so."""
    from experiments.benchmarks.synth_random import random_regular_plant
    from synthesis.lmi import loop_transform_d22

    P = random_regular_plant(6, 3, 3, 2, 2, seed=0)
    D = P.D.copy()
    D22 = np.array([[0.2, 0.0], [-0.1, 0.3]])
    D[3:, 3:] = D22
    P22 = control.ss(P.A, P.B, P.C, D)
    res0 = hinfsyn(P, 2, 2, reconstruction="min_norm")
    assert res0.reconstruction == "min_norm"
    K0 = res0.K
    K = control.ss(*loop_transform_d22(*(np.asarray(M, dtype=float) for M in (K0.A, K0.B, K0.C, K0.D)), D22))
    assert verified_norm(P22, K, 2, 2) == pytest.approx(verified_norm(P, K0, 2, 2), rel=1e-8)
    res = hinfsyn(P22, 2, 2, reconstruction="min_norm")
    assert res.certificate.certified and res.gamma_opt == pytest.approx(res0.gamma_opt, rel=1e-6)
    assert res.reconstruction == "central"
    assert "the smallest controller has 2 unstable poles, the central one 0" in res.reconstruction_note


def test_weights_file_reconstruction_is_used_and_a_bad_one_names_the_field():
    from synthesis.design import load_design, shipped_design, synthesize

    spec = load_design(shipped_design("quarter_car"))
    bad = spec.model_copy(update={"solver": {**dict(spec.solver), "reconstruction": "smallest"}})
    with pytest.raises(ValueError, match=r"solver\.reconstruction: reconstruction must be one of"):
        synthesize(bad)
    good = spec.model_copy(update={"solver": {"reconstruction": "min_norm"}})
    design = synthesize(good)
    assert design.result.reconstruction == "min_norm"
    assert design.result.gamma == pytest.approx((1 + MIN_NORM_BACKOFF) * design.result.gamma_opt, rel=1e-12)


def test_backoff_0_01_with_a_target_gamma_is_still_accepted(d11_plant):
    """backoff's default became None (it depends on the reconstruction); 0.01, the old default, still
    counts as "not given" with a target gamma, as it did, and any other value is refused by name."""
    P, ny, nu = d11_plant
    level = 1.1 * hinfsyn(P, ny, nu).gamma
    assert hinfsyn(P, ny, nu, gamma=level, backoff=0.01).gamma == level
    with pytest.raises(ValueError, match="backoff=0.02 does not apply with a target gamma"):
        hinfsyn(P, ny, nu, gamma=level, backoff=0.02)
