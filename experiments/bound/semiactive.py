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
    """

    rollout: Rollout
    ocp_mean_square: float
    status: str
    success: bool
    iterations: int
    seconds: float
    warm_start: str
    attempts: tuple[tuple[str, str, float], ...] = ()

    @property
    def converged(self) -> bool:
        """Whether IPOPT met its tolerance (else: stopped at its budget, an achievable, not optimal, value)."""
        return self.success


class _Stepper:
    """The per-sample functions of a problem, compiled once: roll-outs and the NLP share them."""

    def __init__(self, problem: BoundProblem) -> None:
        from experiments.bound.sample_functions import build_sample_functions

        self.problem = problem
        model = problem.model
        m, h = problem.steps_per_sample, problem.dt
        self.functions = build_sample_functions(problem.unit_model, m, h, float(problem.damper.c_max),
                                                compile=problem.n_samples >= JIT_MIN_SAMPLES)
        segments, _ = model.sample_plan(m, h, float(problem.damper.c_max))
        coefficients = model.road_coefficients(problem.road_samples, m, h, segments)
        self.P = coefficients  # (n_r, N n_p)
        road = problem.road_samples[::problem.steps_per_sample]  # road at the sample instants, (N + 1, n_r)
        self.sample_road = road
        self.wy = problem.output_weights

    def rollout(self, c: np.ndarray) -> Rollout:
        problem, model = self.problem, self.problem.model
        N, n_p = problem.n_samples, self.functions.n_p
        c = np.clip(np.asarray(c, float).reshape(N, model.n_corners), problem.damper.c_min, problem.damper.c_max)
        z = np.zeros((N + 1, model.n_z))
        ones = np.ones(model.n_z)
        total = 0.0
        # One sample at a time (z_k feeds z_{k+1}); the scaled functions with unit state scales.
        for k in range(N):
            z_next, cost = self.functions.eval(z[k], c[k] / C_SCALE, self.P[:, k * n_p:(k + 1) * n_p], ones,
                                                  self.wy)
            z[k + 1] = np.asarray(z_next).ravel()
            total += float(cost)
        total /= problem.duration
        travel = np.abs(z[1:] @ model.C_def.T)
        tire = np.abs(z[1:] @ model.C_tire.T + self.sample_road[1:] @ model.D_tire.T) / model.static_loads
        return Rollout(c=c, z=z, mean_square=total, max_travel=float(travel.max()),
                       max_tire_load=float(tire.max()))


def stepper(problem: BoundProblem) -> _Stepper:
    """The compiled sample map of ``problem`` (cached on the problem)."""
    cached = problem._cache.get("stepper")
    if cached is None:
        cached = _Stepper(problem)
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


def solve_semiactive(problem: BoundProblem, warm_starts: dict[str, np.ndarray], travel_limit: float,
                     *, ipopt_options: dict[str, Any] | None = None) -> SemiActiveOptimum:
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
    s = stepper(problem)
    rollouts = {label: s.rollout(c) for label, c in warm_starts.items()}

    def feasible(r: Rollout) -> bool:
        ok = r.max_travel <= travel_limit
        return ok and (problem.tire_load_limit is None or r.max_tire_load <= problem.tire_load_limit)

    order = sorted(rollouts, key=lambda label: (not feasible(rollouts[label]), rollouts[label].mean_square))
    label = order[0]
    return _solve_from(problem, s, label, rollouts[label], travel_limit, ipopt_options)


def _linear_rows(problem: BoundProblem, s: _Stepper, scale_z: np.ndarray,
                 travel_limit: float) -> tuple[Any, np.ndarray, np.ndarray]:
    """Travel (and tyre-load) rows in the NLP's variable layout with their bounds ``(A, lower, upper)``."""
    import scipy.sparse as sp

    model = problem.model
    N, n_z, n_c = problem.n_samples, model.n_z, model.n_corners
    n_w = n_z + n_c
    offsets = np.append(np.arange(1, N) * n_w, N * n_w)  # where zs_1 ... zs_N are
    blocks = [(model.C_def * scale_z / travel_limit, np.zeros((N, n_c)), 1.0)]
    if problem.tire_load_limit is not None:
        denominator = (model.static_loads * problem.tire_load_limit)[:, None]
        road_term = (s.sample_road[1:] @ model.D_tire.T) / denominator.T  # (N, n_c)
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


def _solve_from(problem: BoundProblem, s: _Stepper, label: str, start: Rollout, travel_limit: float,
                ipopt_options: dict[str, Any] | None) -> SemiActiveOptimum:
    import casadi as ca

    from experiments.bound.sample_functions import mapped_nlp_functions

    begin = time.perf_counter()
    model = problem.model
    N, n_z, n_c = problem.n_samples, model.n_z, model.n_corners
    n_w = n_z + n_c
    scale_z = np.maximum(np.max(np.abs(start.z), axis=0), 1e-6 * max(1.0, float(np.max(np.abs(start.z)))))
    scale_z = np.maximum(scale_z, 1e-12)
    J_ref = max(start.mean_square, 1e-30) * problem.duration  # the NLP sums the samples' costs
    A, lower, upper = _linear_rows(problem, s, scale_z, travel_limit)
    nlp = mapped_nlp_functions(s.functions, N, s.P, scale_z, s.wy, J_ref, A)
    lbx = np.full(N * n_w + n_z, -np.inf)
    ubx = np.full(N * n_w + n_z, np.inf)
    lbx[:n_z] = ubx[:n_z] = 0.0  # static equilibrium at t = 0, as the harness starts
    for k in range(N):
        lbx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_min / C_SCALE
        ubx[k * n_w + n_z:(k + 1) * n_w] = problem.damper.c_max / C_SCALE
    W0 = np.vstack([start.z[:N].T / scale_z[:, None], start.c.T / C_SCALE])  # (n_w, N)
    x0 = np.concatenate([W0.ravel(order="F"), start.z[N] / scale_z])
    options = solver_options(problem, ipopt_options)
    solver = ca.nlpsol("semiactive_bound", "ipopt", {"x": nlp.x, "f": nlp.f, "g": nlp.g},
                       {"ipopt": options, "print_time": False, "calc_lam_p": False, "no_nlp_grad": True, "grad_f": nlp.grad_f, "jac_g": nlp.jac_g,
                        "hess_lag": nlp.hess_lag})
    n_defects = n_z * N
    solution = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=np.concatenate([np.zeros(n_defects), lower]),
                      ubg=np.concatenate([np.zeros(n_defects), upper]))
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    if status in INFEASIBLE_STATUSES:
        limits = f"travel_limit={travel_limit:.6g} m"
        if problem.tire_load_limit is not None:
            limits += f", tire_load_limit={problem.tire_load_limit:.6g}"
        raise BoundInfeasible(f"{limits}: no semi-active trajectory of {problem.name!r} meets the limit(s) "
                              f"(IPOPT: {status}, started from {label}); raise the limit(s)")
    W = np.asarray(solution["x"][:N * n_w]).reshape(N, n_w)
    c_opt = W[:, n_z:] * C_SCALE
    rollout = s.rollout(c_opt)
    violated = rollout.max_travel > travel_limit * (1 + LIMIT_RTOL) or (
        problem.tire_load_limit is not None and rollout.max_tire_load > problem.tire_load_limit * (1 + LIMIT_RTOL))
    if violated:
        raise BoundInfeasible(
            f"travel_limit={travel_limit:.6g} m" + ("" if problem.tire_load_limit is None else
                                                   f", tire_load_limit={problem.tire_load_limit:.6g}")
            + f": IPOPT found no semi-active trajectory of {problem.name!r} meeting the limit(s) ({status} after "
            f"{stats.get('iter_count')} iterations from {label}; its best has max travel {rollout.max_travel:.6g} m, "
            f"max tyre load ratio {rollout.max_tire_load:.4g}); raise the limit(s)")
    return SemiActiveOptimum(rollout=rollout, ocp_mean_square=float(solution["f"]) * J_ref / problem.duration,
                             status=status, success=bool(stats.get("success", False)),
                             iterations=int(stats.get("iter_count", -1)), seconds=time.perf_counter() - begin,
                             warm_start=label, attempts=((label, status, rollout.mean_square),))


def retry_from(problem: BoundProblem, found: SemiActiveOptimum, label: str, c: np.ndarray, travel_limit: float,
               *, ipopt_options: dict[str, Any] | None = None) -> SemiActiveOptimum:
    """Solve again from the schedule ``c`` of a law that beat ``found``; keep the better of the two."""
    s = stepper(problem)
    again = _solve_from(problem, s, label, s.rollout(c), travel_limit, ipopt_options)
    attempts = found.attempts + again.attempts
    best = again if again.rollout.mean_square < found.rollout.mean_square else found
    return SemiActiveOptimum(rollout=best.rollout, ocp_mean_square=best.ocp_mean_square, status=best.status,
                             success=best.success, iterations=found.iterations + again.iterations,
                             seconds=found.seconds + again.seconds, warm_start=best.warm_start, attempts=attempts)
