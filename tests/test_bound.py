"""The clairvoyant bound: discretization, OCP vs brute force, active QP vs an LQ recursion, replay, errors."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from controllers.ride_ocp import OBJECTIVES, RideModel, exact_sample_map
from experiments.bound.active import condensed_maps, solve_active
from experiments.bound.compute import REPLAY_TOLERANCE
from experiments.bound.problem import BoundProblem
from experiments.bound.semiactive import BoundInfeasible, solve_semiactive, stepper
from plants import QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump


def _bump(position: float = 0.3, height: float = 0.05, length: float = 1.0) -> CosineBump:
    return CosineBump(height=height, length=length, position=position, speed=10.0, name="test_bump")


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_symbolic_step_matches_the_matrix_exponential(objective):
    """The Taylor step for a symbolic c equals Van Loan's expm (the NumPy engine's map) to 1e-9."""
    model = RideModel.build(QuarterCar.paper(), objective)
    step = model.casadi_step(10, 1e-4, 40_000.0)
    rng = np.random.default_rng(3)
    for _ in range(3):
        z = rng.normal(size=model.n_z) * 0.01
        c = rng.uniform(2000, 40_000, model.n_corners)
        road = rng.normal(size=(11, model.n_r)) * 0.01
        z_next, cost = step(z, c, road.T)
        z_ref, cost_ref = exact_sample_map(model, c, 1e-4, 10, road, z)
        assert np.allclose(np.asarray(z_next).ravel(), z_ref, rtol=0, atol=1e-9 * np.max(np.abs(z_ref)))
        assert float(cost) == pytest.approx(cost_ref, rel=1e-9)


def _brute_force_objective(problem: BoundProblem, c: np.ndarray) -> tuple[float, float]:
    """Mean square and max |x_def| of schedule c (N, 1) by the expm maps (independent of the CasADi step)."""
    model, m = problem.model, problem.steps_per_sample
    road = problem.road_samples
    z = np.zeros(model.n_z)
    total, travel = 0.0, 0.0
    for k, ck in enumerate(c):
        z, cost = exact_sample_map(model, ck, problem.dt, m, road[k * m:(k + 1) * m + 1], z)
        total += cost
        travel = max(travel, float(np.max(np.abs(model.C_def @ z))))
    return total / problem.duration, travel


def _grid_minimum(problem: BoundProblem, limit: float, lower: tuple, upper: tuple, n: int):
    """Best feasible (c_0, c_1) on an n x n grid of [lower, upper] and every point's (value, travel)."""
    values = {}
    for c0, c1 in itertools.product(np.linspace(lower[0], upper[0], n), np.linspace(lower[1], upper[1], n)):
        values[c0, c1] = _brute_force_objective(problem, np.array([[c0], [c1]]))
    feasible = {key: v for key, v in values.items() if v[1] <= limit}
    return min(feasible, key=lambda key: feasible[key][0]), values


@pytest.mark.parametrize("limited", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_two_sample_ocp_matches_brute_force(limited):
    """IPOPT's optimum of a 2-sample OCP = the minimum of (c_0, c_1) enumerated on a grid (11 x 11,
    then twice 11 x 11 around the best point: 152 N s/m; with a binding limit four zooms to 97 N s/m).

    Samples of 50 ms on a 1 ms step (m = 50) over a bump, so both coefficients matter; with
    ``limited`` the travel limit is set between the unconstrained optimum's travel and the
    smallest reachable one so that it binds.
    """
    damper = SemiActiveDamper.paper()
    lo, hi = damper.c_min, damper.c_max
    problem = BoundProblem(QuarterCar.paper(), damper, _bump(position=0.2, height=0.05, length=0.5), duration=0.1,
                           dt=1e-3, controller_dt=0.05, travel_limit=1.0)
    limit = 1.0
    best, values = _grid_minimum(problem, limit, (lo, lo), (hi, hi), 11)
    if limited:
        limit = 0.5 * (values[best][1] + min(v[1] for v in values.values()))
        problem = BoundProblem(problem.plant, damper, problem.road, duration=0.1, dt=1e-3, controller_dt=0.05,
                               travel_limit=limit)
        best, values = _grid_minimum(problem, limit, (lo, lo), (hi, hi), 11)
    spacing = (hi - lo) / 10
    fine, reach = best, 1 + limited  # near a binding limit the best cell can be two cells from the boundary
    for _ in range(4 if limited else 2):  # zoom in on the best point
        window = reach * spacing
        fine, fine_values = _grid_minimum(problem, limit, tuple(max(lo, b - window) for b in fine),
                                          tuple(min(hi, b + window) for b in fine), 11)
        spacing = window / 5
    reference = fine_values[fine][0]
    warm = {"mid": np.full((2, 1), 0.5 * (lo + hi))}
    found = solve_semiactive(problem, warm, limit)
    assert found.success, found.status
    assert found.rollout.max_travel <= limit * (1 + 1e-6)
    assert found.rollout.mean_square <= reference * (1 + 1e-9)  # at least as good as any grid point
    if limited:  # the optimum is on the constraint, which grid points only approach from inside
        assert found.rollout.max_travel == pytest.approx(limit, rel=1e-6)
        # grid spacing 97 N s/m x the objective's slope across the boundary: 0.3 %
        assert found.rollout.mean_square == pytest.approx(reference, rel=1e-2)
    else:  # no better than the grid's resolution allows
        assert found.rollout.mean_square == pytest.approx(reference, rel=1e-4)
        assert np.allclose(found.rollout.c.ravel(), fine, atol=2 * spacing)


def _lq_recursion(maps, weight: float, rho: float, N: int):
    """Finite-horizon LQ with a known disturbance by dynamic programming (backward Riccati recursion).

    Minimizes ``weight * sum_k |P z_k + Q u_k + q_k|^2 + rho * sum_k |u_k|^2`` subject to
    ``z_{k+1} = Phi z_k + Gamma u_k + o_k``, ``z_0 = 0``. The value function is
    ``z' S z + 2 s' z + const``; independent of cvxpy and Clarabel.
    """
    Phi, Gamma, P, Q = maps.Phi, maps.Gamma, maps.P, maps.Q
    n = Phi.shape[0]
    S, s = np.zeros((n, n)), np.zeros(n)
    gains = []
    for k in reversed(range(N)):
        q, o = maps.q[k], maps.offsets[k]
        Qzz = weight * P.T @ P + Phi.T @ S @ Phi
        Quu = weight * Q.T @ Q + rho * np.eye(Q.shape[1]) + Gamma.T @ S @ Gamma
        Quz = weight * Q.T @ P + Gamma.T @ S @ Phi
        qz = weight * P.T @ q + Phi.T @ (S @ o + s)
        qu = weight * Q.T @ q + Gamma.T @ (S @ o + s)
        K = np.linalg.solve(Quu, Quz)
        kff = np.linalg.solve(Quu, qu)
        gains.append((K, kff))
        S = Qzz - Quz.T @ K
        s = qz - Quz.T @ kff
    gains.reverse()
    z = np.zeros(n)
    u_all, cost = [], 0.0
    for k, (K, kff) in enumerate(gains):
        u = -K @ z - kff
        y = P @ z + Q @ u + maps.q[k]
        cost += weight * float(y @ y)
        u_all.append(u)
        z = Phi @ z + Gamma @ u + maps.offsets[k]
    return np.array(u_all), cost


def test_active_bound_equals_the_lq_recursion():
    """Without a travel limit and with a force penalty the active QP is an LQ problem: cvxpy/Clarabel
    and the backward Riccati recursion give the same forces and objective."""
    problem = BoundProblem(QuarterCar.paper(), SemiActiveDamper.paper(), _bump(), duration=0.3)
    rho = 1e-9  # [1/N^2]: forces of a few kN cost about as much as the acceleration
    found = solve_active(problem, None, force_weight=rho)
    maps = condensed_maps(problem)
    weight = problem.dt / problem.duration
    u_ref, y_cost = _lq_recursion(maps, weight, rho / problem.n_samples, problem.n_samples)
    assert found.mean_square == pytest.approx(y_cost, rel=1e-4)
    assert np.max(np.abs(found.u - u_ref)) <= 1e-3 * np.max(np.abs(u_ref))


_EXPERIMENT = """
name: bound_test
vehicles:
  - kind: quarter_car
    damper: {c_min: 2000, c_max: 40000}
roads:
  - {kind: bump, height: 0.08, length: 1.0, position: 0.05, speed: 10, name: bump8}
controllers:
  - {name: passive, params: {c: 15000}, label: passive_15000}
  - {name: pdd, label: PDD}
simulation: {duration: 0.25, dt: 1.0e-4, controller_dt: 1.0e-3, engine: numpy}
"""


def test_bound_command_brackets_causal_laws_and_replays(tmp_path, capsys, monkeypatch):
    """``semiactive bound --mpc``: active bound <= semi-active optimum <= every law within the travel limit
    (the preview MPC among them); the harness replay of the optimal c(t) within 0.5 %; files written."""
    from experiments.cli import main

    monkeypatch.setenv("SEMIACTIVE_NO_JIT", "1")  # the MPC's NLP interpreted: no compile on a fresh machine
    path = tmp_path / "experiment.yaml"
    path.write_text(_EXPERIMENT)
    status = main(["bound", str(path), "-o", str(tmp_path / "out"), "--mpc"])
    assert status == 0, capsys.readouterr().err
    document = json.loads((tmp_path / "out" / "bound.json").read_text())
    (bound,) = document["bounds"]
    assert "MPC_preview" in bound["causal"]  # --mpc: the preview MPC is one of the laws compared
    assert bound["replay_ok"] and abs(bound["replay_relative_difference"]) <= REPLAY_TOLERANCE
    assert bound["active_bound"] <= bound["semiactive_optimum"] < bound["passive"]
    within = [label for label, run in bound["causal"].items() if run["within_limits"]]
    assert "passive_15000" in within  # travels less than the passive 5000 N s/m car
    for label in within:
        assert bound["causal"][label]["metric"] >= bound["semiactive_optimum"], label
    assert bound["beaten_by"] == []
    assert bound["optimum_max_travel"] <= bound["travel_limit"] * 1.01  # limit applied at the samples
    csv = np.loadtxt(tmp_path / "out" / "quarter_car__bump8__optimal_damping.csv", delimiter=",", skiprows=1)
    assert csv.shape == (250, 2) and np.all((csv[:, 1] >= 2000 - 1e-6) & (csv[:, 1] <= 40000 + 1e-6))
    assert (tmp_path / "out" / "quarter_car__bump8__damping.png").stat().st_size > 1000


def test_bound_command_passes_max_iter_to_ipopt(tmp_path, capsys):
    """``--max-iter`` reaches IPOPT (it was parsed and checked but not passed on before)."""
    from experiments.bound.compute import MAX_RETRIES
    from experiments.cli import main

    path = tmp_path / "experiment.yaml"
    path.write_text(_EXPERIMENT)
    main(["bound", str(path), "-o", str(tmp_path / "out"), "--no-active", "--max-iter", "2"])
    (bound,) = json.loads((tmp_path / "out" / "bound.json").read_text())["bounds"]
    assert bound["semiactive_solver"]["status"] == "Maximum_Iterations_Exceeded"
    assert bound["semiactive_solver"]["iterations"] <= 2 * (1 + MAX_RETRIES)  # each retry has the same limit
    assert bound["semiactive_solver"]["method"] == "whole road"  # the quarter car: IPOPT
    capsys.readouterr()
    assert main(["bound", str(path), "-o", str(tmp_path / "out"), "--max-iter", "0"]) != 0
    assert "--max-iter must be >= 1" in capsys.readouterr().err


def test_bad_input_names_the_field():
    plant, road = QuarterCar.paper(), _bump()

    class Reversed:  # a damper whose bounds are reversed (SemiActiveDamper itself refuses them)
        c_min, c_max, is_ideal = 5000.0, 2000.0, True

    with pytest.raises(ValueError, match="c_min"):
        BoundProblem(plant, Reversed(), road, duration=0.1)
    with pytest.raises(ValueError, match="travel_limit"):
        BoundProblem(plant, SemiActiveDamper.paper(), road, duration=0.1, travel_limit=-1.0)
    with pytest.raises(ValueError, match="bandwidth_hz"):
        BoundProblem(plant, SemiActiveDamper(2000, 40000, bandwidth_hz=10.0), road, duration=0.1)
    with pytest.raises(ValueError, match="objective"):
        BoundProblem(plant, SemiActiveDamper.paper(), road, duration=0.1, objective="comfort")
    # 0.1 mm on a 10 cm bump: beyond any damper (c_max alone gives centimetres)
    problem = BoundProblem(plant, SemiActiveDamper.paper(), _bump(position=0.05, height=0.1), duration=0.2,
                           travel_limit=1e-4)
    c = np.full((problem.n_samples, 1), 40_000.0)
    assert stepper(problem).rollout(c).max_travel > 100 * problem.travel_limit
    with pytest.raises(BoundInfeasible, match="travel_limit=0.0001 m"):
        solve_semiactive(problem, {"c_max": c}, problem.travel_limit, ipopt_options={"max_iter": 30})


@pytest.mark.slow
def test_reproduce_bound_section(monkeypatch):
    """The reproduce section of one scenario: the MPC row, fractions, the c(t) figure, the claims."""
    import controllers
    from experiments.bound.reproduce_section import MPC_LABEL, add_report_section, scenario_bound
    from experiments.report import Report

    monkeypatch.setenv("SEMIACTIVE_NO_JIT", "1")

    class Settings:
        duration, dt, controller_dt, engine = 0.25, 1e-4, 1e-3, "casadi"

    car, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    built = {"PDD": controllers.build("pdd", {}, car, damper), "LQ": controllers.build("lq", {}, car, damper)}
    bound = scenario_bound("quarter_car", "bump", car, damper, _bump(position=0.05, height=0.08), built, {},
                           Settings, lambda line: None)
    assert MPC_LABEL in bound.metrics and "LQ" in bound.metrics
    report = Report("test")
    add_report_section(report, [bound])
    files = report.files()
    text = files["report.md"].decode()
    assert "How close each method is" in text and "fraction of the achievable improvement" in text
    assert "figures/quarter_car__bump__optimal_damping.png" in files
