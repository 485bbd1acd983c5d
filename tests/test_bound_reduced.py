"""The reduced-space route to the semi-active optimum: its adjoint gradient and its agreement with IPOPT."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.bound.problem import PASSIVE_DAMPING, BoundProblem
from experiments.bound.reduced import ReducedObjective, solve_reduced
from experiments.bound.semiactive import passive_rollout, solve_semiactive, stepper
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump


def _bump_problem(plant, duration: float = 0.2, **kwargs) -> BoundProblem:
    road = CosineBump(height=0.04, length=0.6, position=0.3, speed=10.0, name="test_bump")
    return BoundProblem(plant, SemiActiveDamper.paper(), road, duration=duration, **kwargs)


@pytest.mark.parametrize("plant, tire_load_limit", [(QuarterCar.paper(), None), (QuarterCar.paper(), 0.05),
                                                    (MultiAxleVehicle.paper_six_axle(), None)],
                         ids=["quarter", "quarter-tyre-limit", "six"])
def test_adjoint_gradient_equals_central_differences(plant, tire_load_limit):
    """The adjoint sweep's gradient (objective and augmented-Lagrangian term, with the tyre-load rows too)
    against central differences of the forward simulation along random directions (an independent check:
    no derivative code)."""
    problem = _bump_problem(plant, duration=0.05, dt=1e-4, controller_dt=1e-3, tire_load_limit=tire_load_limit)
    objective = ReducedObjective(problem, travel_limit=0.002, compile=False)
    rng = np.random.default_rng(3)
    c = rng.uniform(2.0, 30.0, objective.N * objective.n_c)  # kN s/m

    def penalty(g):
        excess = np.maximum(0.0, np.abs(g) - 0.5)
        return 50.0 * float((excess ** 2).sum()), 100.0 * excess * np.sign(g)

    value, gradient, _ = objective.value_and_gradient(c, penalty)
    for _ in range(3):
        d = rng.standard_normal(c.size)
        eps = 1e-4  # truncation ~ eps^2; the round-off of the difference, ~1e-16 |value| / eps, bounds abs
        plus = objective.value_and_gradient(c + eps * d, penalty)[0]
        minus = objective.value_and_gradient(c - eps * d, penalty)[0]
        assert gradient @ d == pytest.approx((plus - minus) / (2 * eps), rel=1e-6, abs=1e-10 * max(1.0, abs(value)))


def test_compiled_functions_equal_the_interpreted_ones():
    problem = _bump_problem(QuarterCar.paper(), duration=0.05)
    c = np.linspace(2.0, 40.0, problem.n_samples)
    interpreted = ReducedObjective(problem, 0.01, compile=False).value_and_gradient(c)
    compiled = ReducedObjective(problem, 0.01, compile=True).value_and_gradient(c)
    assert compiled[0] == pytest.approx(interpreted[0], rel=1e-12)
    assert np.allclose(compiled[1], interpreted[1], rtol=1e-10, atol=1e-14)


def test_reduced_solution_agrees_with_ipopt_on_the_quarter_car():
    """Two independent algorithms on the same OCP (multiple-shooting interior point with the exact
    Hessian; single-shooting L-BFGS-B with the adjoint gradient) reach the same optimum, limit binding."""
    problem = _bump_problem(QuarterCar.paper(), duration=0.3)
    passive = passive_rollout(problem)
    limit = 0.9 * passive.max_travel  # binding: the passive car itself exceeds it
    start = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    ipopt = solve_semiactive(problem, {"passive": start}, limit)
    assert ipopt.success, ipopt.status
    reduced = solve_reduced(problem, start, limit)
    assert reduced.converged, reduced.message
    assert reduced.rollout.max_travel == pytest.approx(limit, rel=1e-5)  # binding, met
    assert ipopt.rollout.max_travel == pytest.approx(limit, rel=1e-5)
    # measured: 1.84551 against IPOPT's 1.84542 (5e-5 apart; L-BFGS-B stops on its relative decrease)
    assert reduced.rollout.mean_square == pytest.approx(ipopt.rollout.mean_square, rel=3e-4)
    assert reduced.rollout.mean_square < passive.mean_square


def test_bad_input_is_named():
    problem = _bump_problem(QuarterCar.paper(), duration=0.05)
    start = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    with pytest.raises(ValueError, match="scale"):
        solve_reduced(problem, start, 0.01, scale="log")
    with pytest.raises(ValueError, match="travel_limit"):
        solve_reduced(problem, start, -0.01)
    with pytest.raises(ValueError, match=r"start_c must have shape \(50, 1\)"):
        solve_reduced(problem, start[:-1], 0.01)
    with pytest.raises(ValueError, match="max_iter"):
        solve_reduced(problem, start, 0.01, max_iter=0)


def test_solver_levers_print_their_outcome(capsys):
    """``bench bound --levers``'s other-algorithm entries run (on a quarter car here, seconds)."""
    from experiments.benchmarks.bound import _solver_lever

    problem = _bump_problem(QuarterCar.paper(), duration=0.2)
    passive = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    limit = passive_rollout(problem).max_travel
    _solver_lever(problem, limit, passive, "reduced_vdef")
    _solver_lever(problem, limit, passive, "ipopt_from_reduced")
    out = capsys.readouterr().out
    assert "L-BFGS-B (reduced_vdef): converged" in out and "IPOPT from the L-BFGS-B schedule" in out
    with pytest.raises(ValueError, match="unknown solver lever"):
        _solver_lever(problem, limit, passive, "newton")


def test_casadi_blas_threads_limits_and_restores():
    """CasADi's own OpenBLAS (which threadpoolctl does not see), the copy IPOPT loaded, is limited
    inside the block only."""
    import casadi as ca

    from controllers.ride_ocp import _casadi_openblas, casadi_blas_threads

    x = ca.MX.sym("x")
    ca.nlpsol("loads_ipopt", "ipopt", {"x": x, "f": x ** 2}, {"ipopt": {"print_level": 0}, "print_time": False})
    library = _casadi_openblas()
    if library is None:
        pytest.skip("this CasADi build has no bundled OpenBLAS")
    with open("/proc/self/maps") as maps:
        loaded = {line.split()[-1] for line in maps if "libcasadi-tp-openblas" in line}
    assert len(loaded) == 1  # one instance: the limit reaches the copy MUMPS calls
    before = library.openblas_get_num_threads()
    with casadi_blas_threads(1):
        assert library.openblas_get_num_threads() == 1
    assert library.openblas_get_num_threads() == before


def test_a_start_over_the_limit_by_round_off_still_counts_as_within():
    """The passive car's OCP rollout may exceed its own harness travel (the default limit) by round-off;
    it must stay the warm start rather than a far worse schedule that is strictly within the limit."""
    problem = _bump_problem(QuarterCar.paper(), duration=0.2)
    passive = passive_rollout(problem)
    stiff = np.full((problem.n_samples, 1), 40000.0)  # travels less, rides far worse
    assert stepper(problem).rollout(stiff).max_travel < passive.max_travel
    limit = passive.max_travel * (1 - 2e-7)
    found = solve_semiactive(problem, {"stiff": stiff, "passive": np.full((problem.n_samples, 1), PASSIVE_DAMPING)},
                             limit, ipopt_options={"max_iter": 3})
    assert found.warm_start == "passive"
