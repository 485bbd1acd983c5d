"""Tests of the independent closed-loop certificate (synthesis.certificate)."""

import math

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import Certificate, certify
from synthesis.certificate import certify_closed_loop, hinf_norm_hamiltonian

def second_order(wn, zeta):
    return control.ss(control.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2]))


def test_second_order_peak_analytic():
    # Analytic: |G(jw)| of wn^2/(s^2 + 2 zeta wn s + wn^2) peaks at
    # w = wn sqrt(1 - 2 zeta^2) with value 1/(2 zeta sqrt(1 - zeta^2)) (zeta < 1/sqrt2)
    wn, zeta = 3.0, 0.1
    peak = 1 / (2 * zeta * math.sqrt(1 - zeta ** 2))
    w_peak = wn * math.sqrt(1 - 2 * zeta ** 2)
    G = second_order(wn, zeta)
    norm, w = hinf_norm_hamiltonian(G.A, G.B, G.C, G.D)
    assert norm == pytest.approx(peak, rel=1e-6)
    assert w == pytest.approx(w_peak, rel=1e-3)
    cert = certify_closed_loop(G, peak, tol=1e-6)
    assert cert.certified, cert.summary()
    assert cert.norm == pytest.approx(peak, rel=1e-8)
    assert cert.peak_frequency == pytest.approx(w_peak, rel=1e-4)


def test_level_below_norm_is_rejected_with_numbers():
    G = second_order(3.0, 0.1)
    peak = 1 / (2 * 0.1 * math.sqrt(1 - 0.01))
    cert = certify_closed_loop(G, 0.99 * peak, tol=1e-3)
    assert not cert.certified
    assert not cert.hamiltonian_passes
    assert any("AB13DD" in r for r in cert.reasons)
    assert "NOT certified" in cert.summary()


def test_first_order_dc_peak():
    # 1/(s + 1): H-infinity norm 1 at w = 0 (analytic)
    G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    cert = certify_closed_loop(G, 1.0)
    assert cert.certified and cert.norm == pytest.approx(1.0, rel=1e-9)
    assert cert.stability_margin == pytest.approx(1.0)


def test_feedthrough_only():
    # G = D: norm sigma_max(D) (analytic, here singular values 2 and 1)
    G = control.ss([[-5.0]], [[0.0, 0.0]], [[0.0], [0.0]], [[2.0, 0.0], [0.0, 1.0]])
    cert = certify_closed_loop(G, 2.0)
    assert cert.certified and cert.norm == pytest.approx(2.0)
    assert not certify_closed_loop(G, 1.9).certified


def test_unstable_loop_is_not_certified():
    G = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]])
    cert = certify_closed_loop(G, 100.0)
    assert not cert.certified and not cert.stable
    assert cert.stability_margin == pytest.approx(-0.5)
    assert math.isinf(cert.norm)


def test_own_norm_matches_slycot_on_random_mimo():
    # two independent implementations: own Hamiltonian bisection vs slycot AB13DD
    for seed in range(3):
        G = control.rss(8, 3, 2, strictly_proper=False)
        ref = control.linfnorm(G, tol=1e-10)[0]
        own, _ = hinf_norm_hamiltonian(G.A, G.B, G.C, G.D)
        assert own == pytest.approx(ref, rel=1e-6)


def test_python_control_reference_controller():
    # python-control control/tests/robust_test.py::testHinfsyn: Octave/SB10AD
    # controller K = (A=-3, B=1, C=-1, D=0) for its plant. Analytic: with
    # e = x - xK, e' = -2 e and z = e with e(0) = 0 driven by nothing, so the
    # closed loop w -> z is identically zero: its norm is 0 and any positive
    # level is certified.
    P = control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    K = control.ss(-3, 1, -1, 0)
    cert = certify(P, K, 1, 1, 1e-9)
    assert cert.certified, cert.summary()
    assert cert.norm < 1e-12
    # closed-loop matrices from the same test: A = [[-1, -1], [1, -3]], C = [1, -1]
    CL = P.lft(K, 1, 1)
    np.testing.assert_allclose(CL.A, [[-1, -1], [1, -3]])
    np.testing.assert_allclose(CL.C, [[1, -1]])


def test_certify_arguments():
    P = random_regular_plant(3, 2, 2, 1, 1, seed=0)
    K = control.ss([[-1.0]], [[1.0]], [[0.0]], [[0.0]])
    with pytest.raises(ValueError, match="gamma"):
        certify(P, K, 1, 1, -1.0)
    with pytest.raises(ValueError, match="tol"):
        certify(P, K, 1, 1, 1.0, tol=-1)
    K2 = control.ss([[-1.0]], [[1.0, 1.0]], [[0.0]], [[0.0, 0.0]])
    with pytest.raises(ValueError, match="nmeas=1 inputs"):
        certify(P, K2, 1, 1, 1.0)
    with pytest.raises(ValueError, match="nmeas"):
        certify(P, K, 5, 1, 1.0)


def test_certificate_is_frozen():
    cert = certify_closed_loop(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 1.0)
    assert isinstance(cert, Certificate)
    with pytest.raises(AttributeError):
        cert.certified = False


def _exact_dc_gain(A, B, C, D):
    """C (-A)^-1 B + D in exact rational arithmetic (fractions.Fraction Gauss-Jordan), as floats.

    Every float entry is converted to its exact rational value, so the only
    rounding is the final conversion back to float.
    """
    from fractions import Fraction

    n = A.shape[0]
    M = [[Fraction(-float(A[i, j])) for j in range(n)] + [Fraction(float(B[i, k])) for k in range(B.shape[1])]
         for i in range(n)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(M[r][col]))
        M[col], M[pivot] = M[pivot], M[col]
        head = M[col][col]
        M[col] = [value / head for value in M[col]]
        for row in range(n):
            if row != col and M[row][col] != 0:
                factor = M[row][col]
                M[row] = [a - factor * b for a, b in zip(M[row], M[col])]
    X = [[M[i][n + k] for k in range(B.shape[1])] for i in range(n)]  # (-A)^-1 B
    return np.array([[float(sum(Fraction(float(C[i, j])) * X[j][k] for j in range(n)) + Fraction(float(D[i, k])))
                      for k in range(B.shape[1])] for i in range(C.shape[0])])


def test_stiff_loop_norm_is_accurate():
    # A stiff loop (cond(A) ~ 1e9: modes at -0.5 ... -3.8e8 rad/s, the kind of
    # pole an SB10AD controller brings in) whose H-inf norm is known exactly:
    # in modal coordinates every channel is a sum of first-order low-passes
    # with non-negative residues, so |G_ij(jw)| <= G_ij(0) entrywise and, by
    # Perron-Frobenius, ||G||_inf = sigma_max(G(0)). The realization is then
    # hidden by a dense similarity transform (cond ~ 30). Reference: G(0)
    # evaluated in exact rational arithmetic on the transformed matrices.
    rng = np.random.default_rng(3)
    poles = np.array([-0.5, -1.3, -2.0, -7.0, -3.8e8])
    B_modal = rng.uniform(0.2, 1.0, (5, 2))
    C_modal = rng.uniform(0.2, 1.0, (2, 5))
    B_modal[-1] *= 1e4
    C_modal[:, -1] *= 3.8e4  # the fast mode contributes O(1) at DC
    T = np.eye(5) + 0.6 * rng.standard_normal((5, 5))
    A = T @ np.diag(poles) @ np.linalg.inv(T)
    B = T @ B_modal
    C = C_modal @ np.linalg.inv(T)
    D = np.zeros((2, 2))
    CL = control.ss(A, B, C, D)
    assert np.abs(np.linalg.eigvals(CL.A)).max() > 1e8
    exact = float(np.linalg.svd(_exact_dc_gain(A, B, C, D), compute_uv=False)[0])
    cert = certify_closed_loop(CL, exact * 1.0001)
    assert cert.norm == pytest.approx(exact, rel=2e-6)
    assert cert.norm_hamiltonian == pytest.approx(exact, rel=2e-6)
    assert cert.certified, cert.summary()


def test_batched_sweep_equals_pointwise_evaluation():
    # sigma_max_many is the same triangular solve as sigma_max, batched over frequencies:
    # equal to round-off on random MIMO systems (dense, stiff, one state), in any chunk size
    from synthesis.certificate import _FrequencyEvaluator

    rng = np.random.default_rng(7)
    ws = np.concatenate([[0.0], np.logspace(-3, 5, 97)])
    for n, m, p, shift in ((12, 3, 4, 2.0), (1, 2, 2, 0.5), (20, 1, 1, 1e4)):
        A = rng.standard_normal((n, n)) - shift * np.eye(n)
        B, C, D = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
        ev = _FrequencyEvaluator(A, B, C, D)
        pointwise = np.array([ev.sigma_max(w) for w in ws])
        for chunk in (512, 10):
            np.testing.assert_allclose(ev.sigma_max_many(ws, chunk=chunk), pointwise, rtol=1e-12, atol=0)
