"""The bound's NLP solved by FATROP: the per-sample derivatives it is given, and its agreement with IPOPT."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.bound.compute import REPLAY_TOLERANCE
from experiments.bound.fatrop import differentiable_sample, fatrop_options, solve_semiactive_fatrop
from experiments.bound.problem import PASSIVE_DAMPING, BoundProblem
from experiments.bound.replay import replay
from experiments.bound.sample_functions import build_sample_functions
from experiments.bound.semiactive import passive_rollout, solve_semiactive
from plants import QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump


def _bump_problem(duration: float = 0.3, **kwargs) -> BoundProblem:
    road = CosineBump(height=0.04, length=0.6, position=0.3, speed=10.0, name="test_bump")
    return BoundProblem(QuarterCar.paper(), SemiActiveDamper.paper(), road, duration=duration, **kwargs)


def test_compiled_derivatives_equal_casadi_ad():
    """The library's jac_/adj1_/jac_adj1_ functions, used by CasADi's AD of a mapped call, give the
    Hessian of the Lagrangian and the Jacobian that CasADi's own AD of the SX function gives."""
    import casadi as ca

    problem = _bump_problem(duration=0.01)
    m, h, c_max = problem.steps_per_sample, problem.dt, float(problem.damper.c_max)
    compiled = differentiable_sample(problem.unit_model, m, h, c_max, name="test_ride")
    reference = build_sample_functions(problem.unit_model, m, h, c_max, compile=False).eval
    n_z, n_c, N = problem.model.n_z, problem.model.n_corners, 4
    rng = np.random.default_rng(5)
    P = ca.DM(rng.normal(size=(problem.model.n_r, N * reference.size_in(2)[1])) * 0.01)
    S, wy = ca.DM(np.linspace(0.5, 2.0, n_z)), ca.DM(np.ones(reference.size_in(4)[0]))
    x, lam = ca.MX.sym("x", (n_z + n_c) * N), ca.MX.sym("lam", n_z * N)
    W = ca.reshape(x, n_z + n_c, N)
    point = (rng.normal(size=x.shape[0]), rng.normal(size=lam.shape[0]))
    values = []
    for f in (compiled, reference):
        zn, cost = f.map(N)(W[:n_z, :], W[n_z:, :], P, S, wy)
        H, _ = ca.hessian(ca.sum2(cost) + ca.dot(lam, ca.vec(zn)), x)
        J = ca.jacobian(ca.vec(zn), x)
        out = ca.Function("d", [x, lam], [H, J])(*point)
        values.append([np.asarray(ca.densify(v)) for v in out])
    for a, b in zip(*values):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-12 * np.max(np.abs(b)))


@pytest.mark.parametrize("tire_load_limit", [None, 0.68], ids=["travel", "travel-and-tyre"])
def test_fatrop_agrees_with_ipopt_on_the_quarter_car(tire_load_limit):
    """The same scaled NLP solved by FATROP and by IPOPT from passive: the same optimum, the travel
    limit binding, and FATROP's schedule replayed through the harness reproduces its objective."""
    problem = _bump_problem(tire_load_limit=tire_load_limit)
    passive = passive_rollout(problem)
    limit = 0.9 * passive.max_travel  # binding: the passive car itself exceeds it
    start = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    ipopt = solve_semiactive(problem, {"passive": start}, limit)
    fatrop = solve_semiactive_fatrop(problem, start, limit, label="passive")
    assert ipopt.success and fatrop.success, (ipopt.status, fatrop.status)
    assert fatrop.method == "whole road, FATROP"
    assert fatrop.ocp_mean_square == pytest.approx(ipopt.ocp_mean_square, rel=1e-4)
    assert fatrop.rollout.max_travel == pytest.approx(limit, rel=1e-5)  # binding, met
    if tire_load_limit is not None:
        # binding too: the travel-limited optimum without it reaches 0.709, the passive car 0.659
        assert fatrop.rollout.max_tire_load == pytest.approx(tire_load_limit, rel=1e-5)
    again = replay(problem, fatrop.rollout.c, problem.metric_of(fatrop.rollout.mean_square))
    assert abs(again.relative_difference) < REPLAY_TOLERANCE


def test_bad_fatrop_options_are_named():
    with pytest.raises(ValueError, match="no option 'acceptable_tol'"):
        fatrop_options({"acceptable_tol": 1e-6})  # IPOPT's name; FATROP's is tol_acceptable
    with pytest.raises(ValueError, match="max_iter must be an integer"):
        fatrop_options({"max_iter": 2.5})
    with pytest.raises(ValueError, match="tol='tight'"):
        fatrop_options({"tol": "tight"})
    problem = _bump_problem(duration=0.05)
    with pytest.raises(ValueError, match=r"start_c must have shape \(50, 1\)"):
        solve_semiactive_fatrop(problem, np.full((49, 1), PASSIVE_DAMPING), 0.01)


def test_fatrop_lever_prints_its_outcome(capsys):
    """``bench bound --levers``'s FATROP entries run (on a quarter car here, seconds)."""
    from experiments.benchmarks.bound import _fatrop_lever

    problem = _bump_problem(duration=0.2)
    passive = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    _fatrop_lever(problem, passive_rollout(problem).max_travel, passive, {"mu_init": 1e-2})
    assert "FATROP {'mu_init': 0.01}: Solve_Succeeded" in capsys.readouterr().out
