"""Riccati gamma iteration (synthesis.gamma_iteration) and its use as gamma_opt in solve_lmi.

References: slycot SB10AD (SLICOT's Glover-Doyle gamma iteration, an independent
implementation) and the minimum-gamma LMI of `synthesis.lmi` (a different
characterization of the same optimum); and the optimum's defining property, that
no stabilizing controller's certified closed-loop norm is below it.
"""

import warnings

import control
import numpy as np
import pytest
import slycot

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import hinfsyn
from synthesis.checks import partition_plant
from synthesis.gamma_iteration import riccati_applicable, riccati_gamma_opt, riccati_test
from synthesis.lmi import apply_scaling, compute_scaling, solve_lmi, solve_min_gamma


def _scaled(P, nmeas, ncon):
    d = partition_plant(P, nmeas, ncon)
    d = apply_scaling(d, compute_scaling(d))
    return d.replace(D22=np.zeros_like(d.D22))


def _sb10ad_gamma(d):
    B = np.hstack([d.B1, d.B2])
    C = np.vstack([d.C1, d.C2])
    D = np.block([[d.D11, d.D12], [d.D21, np.zeros((d.ny, d.nu))]])
    return float(slycot.sb10ad(d.n, B.shape[1], C.shape[0], d.nu, d.ny, 1e6, d.A, B, C, D)[0])


@pytest.mark.parametrize("seed", [0, 3, 7])
def test_gamma_opt_matches_slycot_and_the_lmi(seed):
    P = random_regular_plant(5, 2, 2, 1, 1, seed=seed)
    d = _scaled(P, 1, 1)
    assert riccati_applicable(d)
    it = riccati_gamma_opt(d)
    assert it.lower < it.gamma <= it.lower * (1 + 1e-6)
    assert it.best.feasible and not riccati_test(d, it.lower).feasible
    # SB10AD's estimate agrees to its own bisection tolerance
    assert it.gamma == pytest.approx(_sb10ad_gamma(d), rel=1e-4)
    # the minimum-gamma LMI never goes below the optimum (beyond its solver accuracy)
    lmi = solve_min_gamma(d, warn_inaccurate=False)
    assert lmi.gamma >= it.gamma * (1 - 1e-5)
    assert lmi.gamma == pytest.approx(it.gamma, rel=2e-3)


def test_no_certified_controller_beats_the_riccati_optimum():
    P = random_regular_plant(6, 2, 2, 1, 1, seed=11)
    d = _scaled(P, 1, 1)
    gamma_ric = riccati_gamma_opt(d).gamma
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, CL, _, _ = control.hinfsyn(P, 1, 1)
    for result in (hinfsyn(P, 1, 1), hinfsyn(P, 1, 1, min_gamma="lmi", backoff=0.001)):
        assert result.certified_norm >= gamma_ric * (1 - 1e-6)
    assert float(control.linfnorm(CL)[0]) >= gamma_ric * (1 - 1e-6)


def test_hinfsyn_uses_it_on_regular_plants_and_the_lmi_otherwise():
    P = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    auto = solve_lmi(P, 1, 1)
    lmi = solve_lmi(P, 1, 1, min_gamma="lmi")
    assert auto.gamma_opt_method == "riccati" and lmi.gamma_opt_method == "lmi"
    assert [s.formulation for s in auto.solves][:1] == ["riccati"]
    assert auto.gamma_opt <= lmi.gamma_opt * (1 + 1e-6)
    assert auto.gamma_opt == pytest.approx(lmi.gamma_opt, rel=2e-3)
    result = hinfsyn(P, 1, 1)
    assert result.certificate.certified and result.solver == "CLARABEL"
    assert result.certified_norm >= result.gamma_opt * (1 - 1e-6)
    # a singular plant (D12 = 0) takes the LMI route; forcing the Riccati route is refused
    A, B, C, D = (np.asarray(M, dtype=float).copy() for M in (P.A, P.B, P.C, P.D))
    D[:2, 2:] = 0.0
    singular = control.ss(A, B, C, D)
    assert not riccati_applicable(partition_plant(singular, 1, 1))
    with pytest.raises(ValueError, match="min_gamma='riccati' does not apply"):
        solve_lmi(singular, 1, 1, min_gamma="riccati")
    with pytest.raises(ValueError, match="min_gamma"):
        solve_lmi(P, 1, 1, min_gamma="slycot")
    # backoff=0 needs the minimum-gamma LMI's own controller
    assert solve_lmi(P, 1, 1, backoff=0.0).gamma_opt_method == "lmi"
