"""The semi-active OCP by box-DDP: its box QP, its native calls, and its agreement with IPOPT."""

from __future__ import annotations

import itertools
import json
import shutil

import numpy as np
import pytest

from experiments.bound.compute import REPLAY_TOLERANCE
from experiments.bound.ddp import box_ddp, box_qp, ddp_options, solve_semiactive_ddp
from experiments.bound.problem import PASSIVE_DAMPING, BoundProblem
from experiments.bound.replay import replay
from experiments.bound.semiactive import passive_rollout, solve_semiactive, stepper
from plants import QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump


def _bump_problem(duration: float = 0.3, **kwargs) -> BoundProblem:
    road = CosineBump(height=0.04, length=0.6, position=0.3, speed=10.0, name="test_bump")
    return BoundProblem(QuarterCar.paper(), SemiActiveDamper.paper(), road, duration=duration, **kwargs)


def _enumerated_box_qp(H: np.ndarray, g: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The minimizer by enumerating every assignment free / at lower / at upper and keeping the best
    feasible stationary point (exact for a strictly convex QP: the KKT point is unique)."""
    n = len(g)
    best, best_value = None, np.inf
    for assignment in itertools.product((0, 1, 2), repeat=n):
        x = np.where(np.array(assignment) == 1, lower, np.where(np.array(assignment) == 2, upper, 0.0))
        free = np.array(assignment) == 0
        if free.any():
            fixed = ~free
            x[free] = np.linalg.solve(H[np.ix_(free, free)], -(g[free] + H[np.ix_(free, fixed)] @ x[fixed]))
        if np.all(x >= lower - 1e-12) and np.all(x <= upper + 1e-12):
            value = 0.5 * x @ H @ x + g @ x
            if value < best_value:
                best, best_value = x, value
    return best


def test_box_qp_matches_enumeration():
    """Projected Newton against the enumeration of all 3^n active sets, on random convex QPs whose
    unconstrained minimizer lies outside the box (so that bounds are active)."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        n = int(rng.integers(1, 6))
        A = rng.normal(size=(n, n))
        H = A @ A.T + 0.1 * np.eye(n)
        g = rng.normal(size=n) * 3.0
        lower, upper = -rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
        lower[rng.uniform(size=n) < 0.3] = 0.0  # a coefficient already at its bound, as in the DDP
        x, free, _ = box_qp(H, g, lower, upper)
        reference = _enumerated_box_qp(H, g, lower, upper)
        assert np.allclose(x, reference, atol=1e-9), trial
        gradient = g + H @ x
        assert np.all(np.abs(gradient[free]) < 1e-8), trial  # stationary on the free set
        assert np.all((x[~free] <= lower[~free]) | (x[~free] >= upper[~free])), trial


def test_box_qp_ignores_the_curvature_of_clamped_coefficients():
    """A coefficient held at its bound may have negative curvature (the objective concave along it):
    the QP is still solved; a free coefficient with negative curvature asks for regularization."""
    H = np.array([[2.0, 0.0], [0.0, -1.0]])
    g = np.array([-1.0, 1.0])  # the second is pushed against its lower bound 0
    x, free, _ = box_qp(H, g, np.array([-1.0, 0.0]), np.array([1.0, 1.0]))
    assert np.allclose(x, [0.5, 0.0]) and free.tolist() == [True, False]
    assert box_qp(H, np.array([-1.0, -0.1]), np.array([-1.0, -1.0]), np.array([1.0, 1.0])) is None


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
def test_native_calls_equal_casadi_calls(monkeypatch):
    """The ctypes calls of the compiled sample functions give CasADi's own results bit for bit."""
    from experiments.bound.sample_functions import NativeCall, build_sample_functions

    monkeypatch.delenv("SEMIACTIVE_NO_JIT", raising=False)
    problem = _bump_problem(duration=0.01)
    f = build_sample_functions(problem.unit_model, problem.steps_per_sample, problem.dt,
                               float(problem.damper.c_max), compile=True, name="test_native")
    assert f.compiled
    rng = np.random.default_rng(0)
    z, c = rng.normal(size=f.n_z) * 1e-2, rng.uniform(1.0, 8.0, f.n_c)
    P = rng.normal(size=(problem.model.n_r, f.n_p)) * 1e-2
    S, wy, lam = rng.uniform(0.5, 2.0, f.n_z), np.ones(f.eval.size_in(4)[0]), rng.normal(size=f.n_z)
    for function, inputs in ((f.eval, (z, c, P, S, wy)), (f.jac, (z, c, P, S, wy)),
                             (f.hess, (z, c, P, S, wy, 0.7, lam))):
        call = NativeCall(f.library, function)
        for buffer, value in zip(call.inputs, inputs):
            buffer[:] = np.ravel(value, order="F")
        call()
        expected = [np.asarray(v) for v in function.call(list(inputs))]
        for got, want in zip(call.outputs, expected):
            assert np.array_equal(got, want.ravel(order="F")), function.name()


@pytest.mark.parametrize("tire_load_limit", [None, 0.68], ids=["travel", "travel-and-tyre"])
def test_ddp_agrees_with_ipopt_on_the_quarter_car(tire_load_limit):
    """Box-DDP and IPOPT from passive on the same OCP: the same optimum (to 1e-4; with the tyre-load
    limit too, a local optimum 0.06 % above IPOPT's, both converged), the limits binding and met,
    and DDP's schedule replayed through the harness reproduces its objective."""
    problem = _bump_problem(tire_load_limit=tire_load_limit)
    stepper(problem, compile=shutil.which("gcc") is not None)  # the native calls when a compiler is there
    passive = passive_rollout(problem)
    limit = 0.9 * passive.max_travel  # binding: the passive car itself exceeds it
    start = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    ipopt = solve_semiactive(problem, {"passive": start}, limit)
    ddp = solve_semiactive(problem, {"passive": start}, limit, solver="ddp")
    assert ipopt.success and ddp.success, (ipopt.status, ddp.status)
    assert ddp.method == "whole road, box-DDP" and ddp.status == "Converged"  # the projected gradient met tol
    assert ddp.rollout.mean_square == pytest.approx(ipopt.rollout.mean_square,
                                                    rel=1e-4 if tire_load_limit is None else 1e-3)
    assert ddp.rollout.mean_square >= ipopt.rollout.mean_square * (1 - 1e-6)  # IPOPT's is the better here
    assert ddp.rollout.max_travel == pytest.approx(limit, rel=1e-5)  # binding, met
    if tire_load_limit is not None:
        assert ddp.rollout.max_tire_load == pytest.approx(tire_load_limit, rel=1e-4)  # binding (IPOPT: 1e-8)
        assert ddp.rollout.max_tire_load <= tire_load_limit * (1 + 1e-5)  # and met
    again = replay(problem, ddp.rollout.c, problem.metric_of(ddp.rollout.mean_square))
    assert abs(again.relative_difference) < REPLAY_TOLERANCE


def test_ddp_compiled_and_interpreted_take_the_same_iterates(monkeypatch):
    """The native (ctypes) path and the CasADi-call path are the same algorithm: the same iterates."""
    problem = _bump_problem(duration=0.1)
    limit = 0.9 * passive_rollout(problem).max_travel
    start = np.full((problem.n_samples, 1), PASSIVE_DAMPING)
    interpreted = box_ddp(problem, start, limit, max_iter=15)
    assert not stepper(problem).functions.compiled
    if shutil.which("gcc") is None:
        pytest.skip("needs a C compiler")
    monkeypatch.delenv("SEMIACTIVE_NO_JIT", raising=False)
    compiled_problem = _bump_problem(duration=0.1)
    stepper(compiled_problem, compile=True)
    compiled = box_ddp(compiled_problem, start, limit, max_iter=15)
    assert compiled.iterations == interpreted.iterations
    assert np.allclose(compiled.rollout.c, interpreted.rollout.c, rtol=1e-9, atol=1e-6)


def test_ddp_budget_returns_a_schedule_within_the_limits():
    """Stopped at its budget while the augmented Lagrangian still violates the limit, box-DDP returns
    the best iterate that meets it (the start at worst), labelled as a budget, never a violation."""
    problem = _bump_problem()
    limit = 0.9 * passive_rollout(problem).max_travel
    start = np.full((problem.n_samples, 1), 40000.0)  # the stiffest damper: within the limit
    assert stepper(problem).rollout(start).max_travel <= limit
    found = solve_semiactive_ddp(problem, start, limit, ddp_overrides={"max_iter": 3})
    assert found.status == "Maximum_Iterations_Exceeded" and not found.success
    assert found.rollout.max_travel <= limit * (1 + 1e-5)


def test_bad_ddp_input_is_named():
    with pytest.raises(ValueError, match="no option 'mu_init'"):
        ddp_options({"mu_init": 1e-3})
    with pytest.raises(ValueError, match="max_iter must be an integer >= 1"):
        ddp_options({"max_iter": 0})
    with pytest.raises(ValueError, match="tol must be a finite number > 0"):
        ddp_options({"tol": -1.0})
    problem = _bump_problem(duration=0.05)
    with pytest.raises(ValueError, match=r"start_c must have shape \(50, 1\)"):
        box_ddp(problem, np.zeros((49, 1)), 0.05)
    with pytest.raises(ValueError, match="travel_limit"):
        box_ddp(problem, np.zeros((50, 1)), -1.0)
    with pytest.raises(ValueError, match="hessian must be 'costate' or 'value'"):
        ddp_options({"hessian": "bfgs"})
    with pytest.raises(ValueError, match="max_iter must be an integer >= 1"):
        box_ddp(problem, np.zeros((50, 1)), 0.05, max_iter=0)  # the function's own arguments, checked alike
    with pytest.raises(ValueError, match="rho must be a finite number > 0"):
        box_ddp(problem, np.zeros((50, 1)), 0.05, rho=float("inf"))
    with pytest.raises(ValueError, match="solver must be one of ipopt, ddp"):
        solve_semiactive(problem, {"passive": np.full((50, 1), PASSIVE_DAMPING)}, 0.05, solver="fatrop")


def test_bound_command_solver_option(tmp_path, capsys):
    """``semiactive bound --solver ddp --max-iter 2``: box-DDP solves the quarter car's OCP under that budget,
    and bound.json names the method; an unknown solver is refused by the parser."""
    from test_bound import _EXPERIMENT

    from experiments.bound.compute import MAX_RETRIES
    from experiments.cli import main

    path = tmp_path / "experiment.yaml"
    path.write_text(_EXPERIMENT.replace("duration: 0.25", "duration: 0.1"))  # test_bound's experiment
    assert main(["bound", str(path), "-o", str(tmp_path / "out"), "--no-active", "--solver", "ddp",
                 "--max-iter", "2"]) == 0
    (bound,) = json.loads((tmp_path / "out" / "bound.json").read_text())["bounds"]
    solver = bound["semiactive_solver"]
    assert solver["method"] == "whole road, box-DDP" and solver["status"] == "Maximum_Iterations_Exceeded"
    assert solver["iterations"] <= 2 * (1 + MAX_RETRIES)
    assert bound["semiactive_optimum"] <= bound["passive"] * (1 + 1e-9)  # never worse than its start
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["bound", str(path), "-o", str(tmp_path / "out"), "--solver", "fatrop"])
    assert "invalid choice: 'fatrop'" in capsys.readouterr().err
