"""Discrete-time H-infinity synthesis (synthesis.dhinfsyn) and its certificate."""

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import certify_discrete, dhinfsyn, hinfsyn
from synthesis.discrete import tustin_inverse


@pytest.fixture(scope="module")
def plant():
    return control.c2d(random_regular_plant(4, 2, 2, 1, 1, seed=3), 0.05, "zoh")


def test_bilinear_and_discrete_lmi_agree(plant):
    """Two independent routes to the discrete optimum: the discrete bounded-real LMI and
    the continuous LMI on the exact Tustin pre-image (same gamma_opt to solver accuracy)."""
    a = dhinfsyn(plant, 1, 1)
    b = dhinfsyn(plant, 1, 1, method="lmi")
    assert a.gamma_opt == pytest.approx(b.gamma_opt, rel=1e-3)
    for r in (a, b):
        assert r.K.dt == plant.dt and r.certificate.certified
        assert r.certified_norm <= r.gamma * (1 + 1e-3)
        # independent recomputation: python-control's discrete norm of the returned loop
        assert control.linfnorm(plant.lft(r.K, 1, 1))[0] == pytest.approx(r.certified_norm, rel=1e-5)


def test_tustin_inverse_is_exact(plant):
    """c2d(tustin_inverse(P), dt, 'tustin') is P again (same frequency response)."""
    back = control.c2d(tustin_inverse(plant), plant.dt, "tustin")
    for w in (0.1, 1.0, 10.0):
        z = np.exp(1j * w * plant.dt)
        assert np.allclose(back(z), plant(z), rtol=1e-9, atol=1e-12)


def test_discrete_design_beats_tustin_of_the_continuous_design_at_a_slow_rate():
    """At a rate near the closed-loop bandwidth the discrete design is better than the
    Tustin discretization of the continuous one on the same ZOH plant (both certified
    by the discrete certificate)."""
    Pc = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    Pd = control.c2d(Pc, 0.2, "zoh")
    direct = dhinfsyn(Pd, 1, 1)
    Kt = control.c2d(hinfsyn(Pc, 1, 1).K, 0.2, "tustin")
    tustin = certify_discrete(Pd.lft(Kt, 1, 1), 1e3)
    assert direct.certified_norm < tustin.norm


def test_bad_input(plant):
    with pytest.raises(ValueError, match="discrete-time"):
        dhinfsyn(random_regular_plant(3, 2, 2, 1, 1, seed=0), 1, 1)
    with pytest.raises(ValueError, match="method"):
        dhinfsyn(plant, 1, 1, method="riccati")
    with pytest.raises(ValueError, match="discrete-time"):
        certify_discrete(random_regular_plant(3, 2, 2, 1, 1, seed=0), 1.0)
    unstable = control.ss([[1.5]], [[1.0]], [[1.0]], [[0.0]], 0.1)
    assert not certify_discrete(unstable, 10.0).certified


# ---------------------------------------------------------------- sampled generalized plant

def _weight_plant():
    """z = W u with the shipped quarter car's force makeweight (pole -6538 rad/s, far beyond the
    200 Hz Nyquist frequency of 628 rad/s), y = w (a dummy measurement)."""
    from synthesis.weights import makeweight

    W = control.ss(makeweight(3.0e-5, [1097.2, 2.5e-4], 1.5e-3, order=1))
    A = np.asarray(W.A)
    B = np.hstack([np.zeros((1, 1)), np.asarray(W.B)])
    C = np.vstack([np.asarray(W.C), np.zeros((1, 1))])
    D = np.array([[0.0, float(W.D[0, 0])], [1.0, 0.0]])
    return W, control.ss(A, B, C, D)


@pytest.mark.parametrize("Ts", [1e-3, 5e-3])
def test_energy_sampling_integrates_the_held_response(Ts):
    """Reference: the definition, by quadrature. For x(0) = x0 and v = [w; u] held, the energy
    of z(t) = C1 x(t) + D1 v over one period (x(t) from scipy's expm, integrated by
    scipy.integrate.quad) equals Ts |z_d|^2 of the sampled plant; includes a stiff pole
    (-6538 rad/s over 5 ms), where Van Loan's exponential over the whole period loses every digit."""
    import scipy.integrate as si
    import scipy.linalg as sla

    from synthesis.discrete import sample_generalized_plant

    A = np.array([[-6538.0, 0.0], [1.0, -3.0]])
    B = np.array([[1.0, 2.0, 0.0], [0.5, 0.0, 1.0]])          # w1, w2, u
    C = np.array([[2.0, -1.0], [0.0, 3.0], [1.0, 1.0]])       # z1, z2, y
    D = np.array([[0.0, 0.0, 0.4], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    P = control.ss(A, B, C, D)
    Pd = sample_generalized_plant(P, Ts, 1, 1)
    nz = Pd.noutputs - 1
    rng = np.random.default_rng(0)
    for _ in range(3):
        x0, v = rng.standard_normal(2), rng.standard_normal(3)

        def z2(t):
            F = np.zeros((5, 5))
            F[:2, :2], F[:2, 2:] = A, B
            xt = (sla.expm(F * t) @ np.concatenate([x0, v]))[:2]
            return float(np.sum((C[:2] @ xt + D[:2] @ v) ** 2))

        energy = si.quad(z2, 0.0, Ts, limit=200, epsabs=0.0, epsrel=1e-10, points=[1e-4, 1e-3])[0]
        zd = np.asarray(Pd.C)[:nz] @ x0 + np.asarray(Pd.D)[:nz] @ v
        assert Ts * float(zd @ zd) == pytest.approx(energy, rel=1e-6)
    # the state and the measurement are the ZOH sampling
    zoh = control.c2d(P, Ts, "zoh")
    assert np.allclose(Pd.A, zoh.A) and np.allclose(Pd.B, zoh.B)
    assert np.allclose(np.asarray(Pd.C)[-1], np.asarray(zoh.C)[-1])


def test_energy_sampling_keeps_a_fast_force_weight_and_zoh_does_not():
    """The reason for the energy sampling (issue 10, the discrete quarter car at 200 Hz).
    Reference: the continuous weight's own frequency response |W(j w)| (analytic). At DC both
    samplings give W(0) exactly (a held constant force); at 10 rad/s and 200 Hz, c2d(..., 'zoh')
    reads the weight at the sampling instant, where a held step of u has just moved it by its
    high-frequency gain 1.5e-3 (50x W(0)): 2.66x |W(j10)|; the energy over the period is within
    5 % of it."""
    from synthesis.discrete import sample_generalized_plant

    W, P = _weight_plant()
    Ts = 5e-3
    energy = sample_generalized_plant(P, Ts, 1, 1)
    zoh = sample_generalized_plant(P, Ts, 1, 1, performance="zoh")
    nz = energy.noutputs - 1

    def gain(S, rows, w):
        return float(np.linalg.norm(S(np.exp(1j * w * Ts))[:rows, 1]))

    assert gain(energy, nz, 0.0) == pytest.approx(3.0e-5, rel=1e-9)
    assert gain(zoh, 1, 0.0) == pytest.approx(3.0e-5, rel=1e-9)
    w = 10.0
    exact = abs(W(1j * w))
    assert gain(energy, nz, w) == pytest.approx(exact, rel=0.05)
    assert gain(zoh, 1, w) > 2.5 * exact


def test_sample_generalized_plant_bad_input():
    from synthesis.discrete import sample_generalized_plant

    _, P = _weight_plant()
    with pytest.raises(ValueError, match="Ts"):
        sample_generalized_plant(P, 0.0, 1, 1)
    with pytest.raises(ValueError, match="performance"):
        sample_generalized_plant(P, 1e-3, 1, 1, performance="tustin")
    with pytest.raises(ValueError, match="continuous"):
        sample_generalized_plant(control.c2d(P, 1e-3), 1e-3, 1, 1)
