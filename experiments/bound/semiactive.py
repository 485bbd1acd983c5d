"""The clairvoyant semi-active optimum: a multiple-shooting NLP solved by IPOPT (CasADi).

Decision variables: the damper coefficient ``c_k`` of every corner at every
controller sample (box ``[c_min, c_max]``, so the semi-active constraint is a
bound, and the force ``c v_def`` is smooth), and the state ``z_k`` (plant and
comfort filter) at every sample, tied by one step per sample
(:meth:`controllers.ride_ocp.RideModel.casadi_sample`: a Taylor series of the
held system over the sample, the harness's cost sum written exactly): the KKT
matrix is sparse and banded after MUMPS's ordering. Variables are scaled
(states by their range on the warm-start trajectory, coefficients in kN s/m),
the objective by the warm start's value. IPOPT uses the exact Hessian,
assembled from one compiled per-sample Hessian ``map``-ped over the horizon
(:mod:`experiments.bound.sample_functions`): the derivatives of the whole
horizon are never generated, so a 12-corner vehicle costs one compile of a
small function.

The problem is nonconvex (bilinear ``c v_def``): IPOPT returns a local
optimum, an *achievable* value (replayed through the harness to prove it),
not a certified global one. The active lower bound (:mod:`experiments.bound.active`)
brackets it from below.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments.bound.problem import BoundProblem
from experiments.bound.sample_functions import C_SCALE

#: Relative violation of a limit by the re-simulated optimum that counts as not meeting it.
LIMIT_RTOL = 1e-5
#: IPOPT statuses that mean the limits cannot be met.
INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected",)
#: Smallest problem (controller samples) whose sample functions are compiled to C (the compile is cached).
JIT_MIN_SAMPLES = 1500
#: Default IPOPT options (overridable through ``ipopt_options``).
#: ``mumps_pivot_order`` 6 (QAMD): the same iterates as MUMPS's automatic choice, about a third less time
#: in the linear solves of the 6-axle KKT system (measured on a 0.5 s road).
DEFAULT_IPOPT = {"tol": 1e-8, "acceptable_tol": 1e-6, "max_iter": 500, "mu_strategy": "adaptive",
                 "print_level": 0, "sb": "yes", "linear_solver": "mumps", "mumps_pivot_order": 6}
#: Overrides for a vehicle (several corners): a monotone barrier from 1e-3 took 22 % fewer iterations than
#: the adaptive one on the 6-axle (0.5 s road, 138 vs 176), and an iteration budget, since one iteration
#: of the 5 s problem costs seconds: IPOPT stopped at the budget returns the schedule it reached, an
#: achievable value (re-simulated and replayed), reported with its status, not a local optimum.
VEHICLE_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-3, "max_iter": 120}


class BoundInfeasible(ValueError):
    """The travel or tyre-load limit cannot be met by any semi-active trajectory (IPOPT says so)."""


@dataclass(frozen=True)
class Rollout:
    """A coefficient schedule simulated on the OCP's discretization.

    Attributes
    ----------
    c : ndarray, shape (N, n_corners)
        Coefficients held over each sample [N s/m].
    z : ndarray, shape (N + 1, n_z)
        State (plant and filter) at every sample.
    mean_square : float
        Objective: mean square of the performance output over the road.
    max_travel : float
        ``max |x_def|`` over samples and corners [m].
    max_tire_load : float
        ``max |tire_force| / static load`` over samples and corners [-].
    """

    c: np.ndarray
    z: np.ndarray
    mean_square: float
    max_travel: float
    max_tire_load: float


@dataclass(frozen=True)
class SemiActiveOptimum:
    """Result of :func:`solve_semiactive`.

    Attributes
    ----------
    rollout : Rollout
        The optimal schedule re-simulated (single shooting, so dynamics hold exactly).
    ocp_mean_square : float
        Objective IPOPT reported.
    status : str
        IPOPT return status.
    success : bool
    iterations : int
    seconds : float
        Wall time of the solve (building the NLP included) [s].
    warm_start : str
        Label of the trajectory the solve started from.
    attempts : tuple of (str, str, float)
        Every solve tried: (warm start, status, mean square).
    method : str
        How the schedule was found: ``"whole road"`` (one NLP) or a description of the
        overlapping windows and the whole-road polish (:mod:`experiments.bound.windows`);
        ``status`` and ``success`` are always those of the last whole-road IPOPT solve.
    """

    rollout: Rollout
    ocp_mean_square: float
    status: str
    success: bool
    iterations: int
    seconds: float
    warm_start: str
    attempts: tuple[tuple[str, str, float], ...] = ()
    method: str = "whole road"

    @property
    def converged(self) -> bool:
        """Whether IPOPT met its tolerance (else: stopped at its budget, an achievable, not optimal, value)."""
        return self.success


class _Stepper:
    """The per-sample functions of a problem, compiled once: roll-outs and the NLP share them."""

    def __init__(self, problem: BoundProblem, compile: bool | None = None) -> None:
        from experiments.bound.sample_functions import build_sample_functions

        self.problem = problem
        model = problem.model
        m, h = problem.steps_per_sample, problem.dt
        if compile is None:
            compile = problem.n_samples >= JIT_MIN_SAMPLES
        self.functions = build_sample_functions(problem.unit_model, m, h, float(problem.damper.c_max),
                                                compile=compile)
        segments, _ = model.sample_plan(m, h, float(problem.damper.c_max))
        coefficients = model.road_coefficients(problem.road_samples, m, h, segments)
        self.P = coefficients  # (n_r, N n_p)
        road = problem.road_samples[::problem.steps_per_sample]  # road at the sample instants, (N + 1, n_r)
        self.sample_road = road
        self.wy = problem.output_weights

    def rollout(self, c: np.ndarray) -> Rollout:
        """Simulate the whole-road schedule ``c`` (N, n_corners) from rest."""
        problem = self.problem
        c = np.asarray(c, float).reshape(problem.n_samples, problem.model.n_corners)
        return self.rollout_range(c, 0, np.zeros(problem.model.n_z))

    def rollout_range(self, c: np.ndarray, first: int, z0: np.ndarray) -> Rollout:
        """Simulate ``c`` (count, n_corners) over samples ``first .. first + count`` from state ``z0``.

        ``mean_square`` is the cost of these samples divided by their duration.
        """
        problem, model = self.problem, self.problem.model
        n_p = self.functions.n_p
        c = np.asarray(c, float).reshape(-1, model.n_corners)
        count = c.shape[0]
        if first < 0 or first + count > problem.n_samples:
            raise ValueError(f"samples {first}..{first + count} outside the road's 0..{problem.n_samples}")
        c = np.clip(c, problem.damper.c_min, problem.damper.c_max)
        z = np.zeros((count + 1, model.n_z))
        z[0] = z0
        ones = np.ones(model.n_z)
        total = 0.0
        # One sample at a time (z_k feeds z_{k+1}); the scaled functions with unit state scales.
        for j in range(count):
            k = first + j
            z_next, cost = self.functions.eval(z[j], c[j] / C_SCALE, self.P[:, k * n_p:(k + 1) * n_p], ones,
                                                  self.wy)
            z[j + 1] = np.asarray(z_next).ravel()
            total += float(cost)
        total /= count * problem.controller_dt
        road = self.sample_road[first + 1:first + count + 1]
        travel = np.abs(z[1:] @ model.C_def.T)
        tire = np.abs(z[1:] @ model.C_tire.T + road @ model.D_tire.T) / model.static_loads
        return Rollout(c=c, z=z, mean_square=total, max_travel=float(travel.max()),
                       max_tire_load=float(tire.max()))


def stepper(problem: BoundProblem, *, compile: bool | None = None) -> _Stepper:
    """The compiled sample map of ``problem`` (cached on the problem).

    ``compile``: compile the sample functions to C (None: when the problem has at least
    :data:`JIT_MIN_SAMPLES` samples; the library is cached on disk per plant, so a short road
    of a vehicle whose long-road library exists loads it in milliseconds). Only the first call
    on a problem decides.
    """
    cached = problem._cache.get("stepper")
    if cached is None:
        cached = _Stepper(problem, compile)
        problem._cache["stepper"] = cached
    return cached


def passive_rollout(problem: BoundProblem) -> Rollout:
    """The passive car (``PASSIVE_DAMPING``) on the OCP's discretization (cached on the problem)."""
    from experiments.bound.problem import PASSIVE_DAMPING

    cached = problem._cache.get("passive")
    if cached is None:
        cached = stepper(problem).rollout(np.full((problem.n_samples, problem.model.n_corners), PASSIVE_DAMPING))
        problem._cache["passive"] = cached
    return cached


def solver_options(problem: BoundProblem, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """IPOPT's options for ``problem``: :data:`DEFAULT_IPOPT`, then :data:`VEHICLE_IPOPT` for a
    vehicle (several corners), then ``overrides``."""
    options = dict(DEFAULT_IPOPT)
    if problem.plant.n_corners > 1:
        options.update(VEHICLE_IPOPT)
    options.update(overrides or {})
    return options


#: Solvers of the semi-active OCP: IPOPT on the multiple-shooting NLP, or box-DDP (:mod:`experiments.bound.ddp`).
SOLVERS = ("ipopt", "ddp")


def default_solver(problem: BoundProblem) -> str:
    """``"ddp"`` for a vehicle (several corners), ``"ipopt"`` for a single corner.

    On the 6-axle vehicle IPOPT's iterations grow with the road (its steps are cut at the first
    coefficient that reaches a bound; README) and the 5 s roads did not converge within 38 CPU-min,
    where box-DDP clamps such coefficients and steps on (`semiactive bench bound`); on the quarter
    car IPOPT converges in seconds.
    """
    return "ddp" if problem.plant.n_corners > 1 else "ipopt"


def _checked_solver(solver: str | None, problem: BoundProblem) -> str:
    if solver is None:
        return default_solver(problem)
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    return solver


def solve_semiactive(problem: BoundProblem, warm_starts: dict[str, np.ndarray], travel_limit: float,
                     *, ipopt_options: dict[str, Any] | None = None, solver: str | None = None,
                     ddp_options: dict[str, Any] | None = None) -> SemiActiveOptimum:
    """Solve the clairvoyant semi-active OCP from the best of ``warm_starts``.

    Parameters
    ----------
    problem : BoundProblem
    warm_starts : dict[str, ndarray (N, n_corners)]
        Label -> coefficient schedule of a causal law (e.g. PDD, SH-ADD simulated
        by the harness); the one with the lowest objective among those meeting
        the limits (or the lowest overall if none does) starts the solve.
    travel_limit : float
        ``|x_def|`` bound [m] (resolved: :func:`experiments.bound.problem.resolved_travel_limit`).
    ipopt_options : dict, optional
        Overrides of :data:`DEFAULT_IPOPT` (and, for a vehicle, of :data:`VEHICLE_IPOPT`).
    solver : {"ipopt", "ddp"}, optional
        Default: :func:`default_solver`.
    ddp_options : dict, optional
        Overrides of :data:`experiments.bound.ddp.DEFAULT_DDP`.

    Raises
    ------
    BoundInfeasible
        IPOPT detected that the limits cannot be met (the message names ``travel_limit``
        / ``tire_load_limit`` and their values).
    ValueError
        No warm start given.
    """
    if not warm_starts:
        raise ValueError("warm_starts must contain at least one coefficient schedule")
    solver = _checked_solver(solver, problem)
    s = stepper(problem)
    rollouts = {label: s.rollout(c) for label, c in warm_starts.items()}

    def feasible(r: Rollout) -> bool:  # to LIMIT_RTOL: the default limit is the passive car's own harness travel,
        # which its OCP rollout can exceed by round-off (2e-7 on the 6-axle ISO C road, where the start then
        # fell to SH-ADD's schedule, ride index 3.6, and the solve slowed to a crawl)
        ok = r.max_travel <= travel_limit * (1 + LIMIT_RTOL)
        return ok and (problem.tire_load_limit is None
                       or r.max_tire_load <= problem.tire_load_limit * (1 + LIMIT_RTOL))

    order = sorted(rollouts, key=lambda label: (not feasible(rollouts[label]), rollouts[label].mean_square))
    label = order[0]
    return _solve_from(problem, s, label, rollouts[label], travel_limit, ipopt_options, solver, ddp_options)


def _linear_rows(problem: BoundProblem, s: _Stepper, first: int, N: int, scale_z: np.ndarray,
                 travel_limit: float) -> tuple[Any, np.ndarray, np.ndarray]:
    """Travel (and tyre-load) rows of samples ``first + 1 .. first + N`` in the NLP's variable layout
    with their bounds ``(A, lower, upper)``."""
    import scipy.sparse as sp

    model = problem.model
    n_z, n_c = model.n_z, model.n_corners
    n_w = n_z + n_c
    offsets = np.append(np.arange(1, N) * n_w, N * n_w)  # where zs_1 ... zs_N are
    blocks = [(model.C_def * scale_z / travel_limit, np.zeros((N, n_c)), 1.0)]
    if problem.tire_load_limit is not None:
        denominator = (model.static_loads * problem.tire_load_limit)[:, None]
        road_term = (s.sample_road[first + 1:first + N + 1] @ model.D_tire.T) / denominator.T  # (N, n_c)
        blocks.append((model.C_tire * scale_z / denominator, road_term, 1.0))
    matrices, lower, upper = [], [], []
    for C, shift, bound in blocks:
        rows = (np.arange(N)[:, None, None] * n_c + np.arange(n_c)[None, :, None]).repeat(n_z, axis=2)
        cols = (offsets[:, None, None] + np.arange(n_z)[None, None, :]).repeat(n_c, axis=1)
        values = np.broadcast_to(C[None, :, :], (N, n_c, n_z))
        keep = values != 0
        matrices.append(sp.csc_matrix((values[keep], (rows[keep], cols[keep])), shape=(N * n_c, N * n_w + n_z)))
        lower.append((-bound - shift).ravel()), upper.append((bound - shift).ravel())
    return sp.vstack(matrices).tocsc(), np.concatenate(lower), np.concatenate(upper)


@dataclass(frozen=True)
class NlpSolution:
    """IPOPT's answer on samples ``first .. first + count`` (scaled as the NLP was).

    Attributes
    ----------
    c : ndarray, shape (count, n_corners)
        Coefficients [N s/m].
    x, lam_x : ndarray, shape (count (n_z + n_c) + n_z,)
        Scaled primal variables and their bound multipliers (layout of
        :class:`experiments.bound.sample_functions.NlpFunctions`).
    lam_g : ndarray
        Multipliers of the defects (n_z count) then of the limit rows (n_c count per limit).
    objective : float
        The NLP's objective times its scale: the cost summed over the samples.
    status : str
    success : bool
    iterations : int
    seconds : float
        Wall time, building the NLP included [s].
    """

    c: np.ndarray
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    status: str
    success: bool
    iterations: int
    seconds: float


def state_scales(z: np.ndarray) -> np.ndarray:
    """Per-state scales of the NLP: the range of each state on a trajectory ``z`` (K, n_z), floored."""
    scale = np.maximum(np.max(np.abs(z), axis=0), 1e-6 * max(1.0, float(np.max(np.abs(z)))))
    return np.maximum(scale, 1e-12)


def solve_nlp(problem: BoundProblem, first: int, start: Rollout, travel_limit: float, options: dict[str, Any], *,
              scale_z: np.ndarray, J_ref: float, lam_g0: np.ndarray | None = None,
              lam_x0: np.ndarray | None = None) -> NlpSolution:
    """IPOPT on samples ``first .. first + len(start.c)`` from the state ``start.z[0]`` (held fixed).

    ``start`` gives the initial primal point; ``scale_z`` the state scales and ``J_ref``
    the objective's (``f = sum of the samples' costs / J_ref``); ``lam_g0``/``lam_x0``
    initial multipliers, used by IPOPT with ``warm_start_init_point``.
    """
    import casadi as ca

    from controllers.ride_ocp import casadi_blas_threads
    from experiments.bound.sample_functions import mapped_nlp_functions

    begin = time.perf_counter()
    s = stepper(problem)
    model = problem.model
    N, n_z, n_c = len(start.c), model.n_z, model.n_corners
    n_w = n_z + n_c
    n_p = s.functions.n_p
    A, lower, upper = _linear_rows(problem, s, first, N, scale_z, travel_limit)
    nlp = mapped_nlp_functions(s.functions, N, s.P[:, first * n_p:(first + N) * n_p], scale_z, s.wy, J_ref, A)
    lbx = np.full(N * n_w + n_z, -np.inf)
    ubx = np.full(N * n_w + n_z, np.inf)
    lbx[:n_z] = ubx[:n_z] = start.z[0] / scale_z  # the initial state (rest at t = 0, as the harness starts)
    for k in range(N):
        lbx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_min / C_SCALE
        ubx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_max / C_SCALE
    W0 = np.vstack([start.z[:N].T / scale_z[:, None], start.c.T / C_SCALE])  # (n_w, N)
    x0 = np.concatenate([W0.ravel(order="F"), start.z[N] / scale_z])
    solver = ca.nlpsol("semiactive_bound", "ipopt", {"x": nlp.x, "f": nlp.f, "g": nlp.g},
                       {"ipopt": options, "print_time": False, "calc_lam_p": False, "no_nlp_grad": True,
                        "grad_f": nlp.grad_f, "jac_g": nlp.jac_g, "hess_lag": nlp.hess_lag})
    n_defects = n_z * N
    arguments = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": np.concatenate([np.zeros(n_defects), lower]),
                 "ubg": np.concatenate([np.zeros(n_defects), upper])}
    if lam_g0 is not None:
        arguments["lam_g0"] = lam_g0
    if lam_x0 is not None:
        arguments["lam_x0"] = lam_x0
    with casadi_blas_threads(1):  # MUMPS's BLAS on one thread (casadi_blas_threads)
        solution = solver(**arguments)
    stats = solver.stats()
    x = np.asarray(solution["x"]).ravel()
    W = x[:N * n_w].reshape(N, n_w)
    return NlpSolution(c=W[:, n_z:] * C_SCALE, x=x, lam_x=np.asarray(solution["lam_x"]).ravel(),
                       lam_g=np.asarray(solution["lam_g"]).ravel(), objective=float(solution["f"]) * J_ref,
                       status=str(stats.get("return_status", "unknown")), success=bool(stats.get("success", False)),
                       iterations=int(stats.get("iter_count", -1)), seconds=time.perf_counter() - begin)


def _limits_text(problem: BoundProblem, travel_limit: float) -> str:
    limits = f"travel_limit={travel_limit:.6g} m"
    if problem.tire_load_limit is not None:
        limits += f", tire_load_limit={problem.tire_load_limit:.6g}"
    return limits


def checked_optimum(problem: BoundProblem, solution: NlpSolution, label: str, travel_limit: float, *,
                    iterations: int | None = None, seconds: float | None = None,
                    method: str = "whole road") -> SemiActiveOptimum:
    """Re-simulate IPOPT's schedule on the whole road and check the limits (else :class:`BoundInfeasible`)."""
    if solution.status in INFEASIBLE_STATUSES:
        raise BoundInfeasible(f"{_limits_text(problem, travel_limit)}: no semi-active trajectory of "
                              f"{problem.name!r} meets the limit(s) (IPOPT: {solution.status}, started from "
                              f"{label}); raise the limit(s)")
    rollout = stepper(problem).rollout(solution.c)
    violated = rollout.max_travel > travel_limit * (1 + LIMIT_RTOL) or (
        problem.tire_load_limit is not None and rollout.max_tire_load > problem.tire_load_limit * (1 + LIMIT_RTOL))
    if violated:
        raise BoundInfeasible(
            f"{_limits_text(problem, travel_limit)}: IPOPT found no semi-active trajectory of {problem.name!r} "
            f"meeting the limit(s) ({solution.status} after {solution.iterations} iterations from {label}; its best "
            f"has max travel {rollout.max_travel:.6g} m, max tyre load ratio {rollout.max_tire_load:.4g}); "
            "raise the limit(s)")
    return SemiActiveOptimum(rollout=rollout, ocp_mean_square=solution.objective / problem.duration,
                             status=solution.status, success=solution.success,
                             iterations=solution.iterations if iterations is None else iterations,
                             seconds=solution.seconds if seconds is None else seconds, warm_start=label,
                             attempts=((label, solution.status, rollout.mean_square),), method=method)


def _solve_from(problem: BoundProblem, s: _Stepper, label: str, start: Rollout, travel_limit: float,
                ipopt_options: dict[str, Any] | None, solver: str = "ipopt",
                ddp_options: dict[str, Any] | None = None) -> SemiActiveOptimum:
    if solver == "ddp":
        from experiments.bound.ddp import solve_semiactive_ddp

        return solve_semiactive_ddp(problem, start.c, travel_limit, label=label, ddp_overrides=ddp_options)
    J_ref = max(start.mean_square, 1e-30) * problem.duration  # the NLP sums the samples' costs
    solution = solve_nlp(problem, 0, start, travel_limit, solver_options(problem, ipopt_options),
                         scale_z=state_scales(start.z), J_ref=J_ref)
    return checked_optimum(problem, solution, label, travel_limit)


def retry_from(problem: BoundProblem, found: SemiActiveOptimum, label: str, c: np.ndarray, travel_limit: float,
               *, ipopt_options: dict[str, Any] | None = None, solver: str | None = None,
               ddp_options: dict[str, Any] | None = None) -> SemiActiveOptimum:
    """Solve again from the schedule ``c`` of a law that beat ``found`` (with the same ``solver``); keep the
    better of the two."""
    s = stepper(problem)
    again = _solve_from(problem, s, label, s.rollout(c), travel_limit, ipopt_options,
                        _checked_solver(solver, problem), ddp_options)
    attempts = found.attempts + again.attempts
    best = again if again.rollout.mean_square < found.rollout.mean_square else found
    return SemiActiveOptimum(rollout=best.rollout, ocp_mean_square=best.ocp_mean_square, status=best.status,
                             success=best.success, iterations=found.iterations + again.iterations,
                             seconds=found.seconds + again.seconds, warm_start=best.warm_start, attempts=attempts,
                             method=best.method)
