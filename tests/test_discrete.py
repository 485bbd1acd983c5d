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
