"""The semi-active OCP in reduced space: single shooting, adjoint gradient, L-BFGS-B (SciPy).

An independent second route to the clairvoyant optimum of
:mod:`experiments.bound.semiactive`, on the same discretization (the same
per-sample map :meth:`controllers.ride_ocp.RideModel.casadi_sample`), so the
two can check each other: the decision variables are the coefficients only
(``N x n_corners``, scaled to kN s/m, a box), the states are simulated from
rest, and the gradient comes from one backward (adjoint) sweep of the
per-sample vector-Jacobian product. The travel and tyre-load limits are
handled by an augmented Lagrangian (Powell-Hestenes-Rockafellar; outer
multiplier updates, each inner problem solved by L-BFGS-B). With
``scale="vdef"`` each coefficient is scaled by the suspension speed of the
starting trajectory at its sample, so that the variable is a force: the
objective's curvature in ``c_k`` grows with ``v_def(t_k)^2``, and the
scaling cut L-BFGS-B's iterations about five-fold on the 6-axle vehicle.

It is a cross-check and a measured alternative, not the default solver:
IPOPT with the exact Hessian takes far fewer iterations, and on longer 6-axle
roads L-BFGS-B stops at worse local optima (`semiactive bench bound --levers`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments.bound.limits import limit_rows, phr_penalty, phr_update
from experiments.bound.problem import BoundProblem
from experiments.bound.sample_functions import C_SCALE
from experiments.bound.semiactive import JIT_MIN_SAMPLES, Rollout, stepper


@dataclass(frozen=True)
class ReducedSolution:
    """Result of :func:`solve_reduced`.

    Attributes
    ----------
    rollout : Rollout
        The schedule found, re-simulated (:meth:`experiments.bound.semiactive._Stepper.rollout`).
    iterations, evaluations : int
        L-BFGS-B iterations and objective-and-gradient evaluations, summed over the outer updates.
    outer : int
        Augmented-Lagrangian updates made.
    projected_gradient : float
        Largest projected-gradient component of the last augmented Lagrangian at the end (objective
        scaled by the start's value, coefficients in kN s/m): the first-order optimality measure.
    max_limit_ratio : float
        Largest ``|travel| / travel_limit`` (and tyre-load ratio / its limit) of the samples.
    converged : bool
        The last L-BFGS-B solve met a tolerance (projected gradient, or no relative decrease left)
        and the limits hold to ``limit_rtol``.
    message : str
        L-BFGS-B's last message.
    seconds : float
        Wall time [s].
    """

    rollout: Rollout
    iterations: int
    evaluations: int
    outer: int
    projected_gradient: float
    max_limit_ratio: float
    converged: bool
    message: str
    seconds: float


class ReducedObjective:
    """The scaled objective ``sum_k cost_k / J_ref`` of a coefficient schedule and its exact gradient.

    Parameters
    ----------
    problem : BoundProblem
    travel_limit : float
        ``|x_def|`` bound [m].
    compile : bool, optional
        Compile the two per-sample functions to C (default: for a vehicle, or a road of at least
        :data:`experiments.bound.semiactive.JIT_MIN_SAMPLES` samples); the library is cached on disk.
    """

    def __init__(self, problem: BoundProblem, travel_limit: float, *, compile: bool | None = None) -> None:
        import casadi as ca

        self.problem = problem
        s = stepper(problem)
        model = problem.unit_model
        self.N, self.n_z, self.n_c = problem.n_samples, model.n_z, model.n_corners
        self.n_p = s.functions.n_p
        sample = model.casadi_sample(problem.steps_per_sample, problem.dt, float(problem.damper.c_max),
                                     output_weights=True)
        z, cs = ca.SX.sym("z", self.n_z), ca.SX.sym("cs", self.n_c)
        P, wy = ca.SX.sym("P", model.n_r, self.n_p), ca.SX.sym("wy", model.H0.shape[0])
        lam, extra = ca.SX.sym("lam", self.n_z), ca.SX.sym("extra", self.n_z)
        z_next, cost = sample(z, cs * C_SCALE, P, wy)
        # d/d(z, cs) of cost_k + (lam_{k+1} + extra_{k+1}) . z_{k+1}: one backward step of the adjoint
        gradient = ca.gradient(cost + ca.dot(lam + extra, z_next), ca.vertcat(z, cs))
        step = ca.Function("reduced_step", [z, cs, P, wy], [z_next, cost])
        adjoint = ca.Function("reduced_adjoint", [lam, z, cs, P, wy, extra], [gradient[:self.n_z], gradient[self.n_z:]])
        if compile is None:  # a vehicle's sample is costly interpreted even on a short road
            compile = problem.n_samples >= JIT_MIN_SAMPLES or self.n_c > 1
        if compile:  # (compiled_functions_library honours SEMIACTIVE_NO_JIT)
            step, adjoint = _compiled(step, adjoint)
        self._forward = step.mapaccum(self.N)
        self._backward = adjoint.mapaccum(self.N)
        self.P = s.P
        blocks = [s.P[:, k * self.n_p:(k + 1) * self.n_p] for k in range(self.N)]
        self.P_reversed = np.hstack(blocks[::-1])
        self.wy = np.asarray(s.wy, float)
        self.G, self.h = limit_rows(problem, travel_limit, s.sample_road)  # at z_1 .. z_N
        self.J_ref = 1.0

    def simulate(self, c_scaled: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``z_1 .. z_N`` (n_z, N) and the samples' costs (N,) of the schedule ``c_scaled`` (N n_c,) [kN s/m]."""
        C = np.asarray(c_scaled, float).reshape(self.N, self.n_c).T
        Z, costs = self._forward(np.zeros(self.n_z), C, self.P, self.wy)
        return np.asarray(Z), np.asarray(costs).ravel()

    def limit_ratios(self, Z: np.ndarray) -> np.ndarray:
        """``g_k = G z_k + h_k`` of every limit row (N, n_rows); the limits are ``|g| <= 1``."""
        return (self.G @ Z).T + self.h

    def value_and_gradient(self, c_scaled: np.ndarray, penalty: Any = None) -> tuple[float, np.ndarray, np.ndarray]:
        """``(value, gradient (N n_c,), limit ratios (N, n_rows))``; ``penalty(g) -> (value, dvalue/dg)``
        adds a term in the limit ratios (the augmented Lagrangian's)."""
        Z, costs = self.simulate(c_scaled)
        value = costs.sum() / self.J_ref
        ratios = self.limit_ratios(Z)
        extra = np.zeros((self.N, self.n_z))
        if penalty is not None:
            term, d_ratios = penalty(ratios)
            value += term
            extra = d_ratios @ self.G * self.J_ref  # d term / d z_{k+1}, in the unscaled cost's units
        C = np.asarray(c_scaled, float).reshape(self.N, self.n_c).T
        Z_before = np.hstack([np.zeros((self.n_z, 1)), Z[:, :-1]])  # z_k that sample k starts from
        _, gradient = self._backward(np.zeros(self.n_z), Z_before[:, ::-1], C[:, ::-1], self.P_reversed, self.wy,
                                     extra.T[:, ::-1])
        gradient = np.asarray(gradient)[:, ::-1] / self.J_ref  # (n_c, N)
        return value, gradient.T.ravel(), ratios


def _compiled(*functions: Any) -> tuple[Any, ...]:
    """The CasADi functions compiled into one cached shared library (``gcc -O1``), loaded back
    (as given, interpreted, without a compiler or with ``SEMIACTIVE_NO_JIT=1``)."""
    import casadi as ca

    from experiments.bound.sample_functions import compiled_functions_library

    library = compiled_functions_library(functions, "reduced", "the bound's sample functions")
    if library is None:
        return functions
    return tuple(ca.external(f.name(), library) for f in functions)


def solve_reduced(problem: BoundProblem, start_c: np.ndarray, travel_limit: float, *, scale: str = "vdef",
                  max_iter: int = 20000, pgtol: float = 1e-7, outer: int = 8, rho: float = 1e3,
                  limit_rtol: float = 1e-5, memory: int = 20) -> ReducedSolution:
    """Minimize the OCP's objective over the coefficients from the schedule ``start_c`` (N, n_corners) [N s/m].

    Parameters
    ----------
    problem : BoundProblem
    start_c : ndarray, shape (N, n_corners)
        Starting schedule [N s/m] (clipped to the damper's range).
    travel_limit : float
        ``|x_def|`` bound [m].
    scale : {"vdef", "none"}
        Variable scaling: by the start's suspension speed at each sample (floored at a tenth
        of its RMS per corner), or none.
    max_iter : int
        L-BFGS-B iteration limit per outer update.
    pgtol : float
        L-BFGS-B's projected-gradient tolerance (scaled objective, scaled variables).
    outer : int
        Largest number of augmented-Lagrangian updates (the penalty grows tenfold each).
    rho : float
        Initial penalty of the limits.
    limit_rtol : float
        Relative violation of a limit accepted at the end.
    memory : int
        L-BFGS-B's number of correction pairs.
    """
    from scipy.optimize import minimize

    from plants.validation import require_positive

    if scale not in ("vdef", "none"):
        raise ValueError(f"scale must be 'vdef' or 'none', got {scale!r}")
    travel_limit = require_positive("travel_limit", travel_limit)
    for name, value in (("max_iter", max_iter), ("outer", outer), ("memory", memory)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    expected = (problem.n_samples, problem.plant.n_corners)
    if np.shape(start_c) != expected:
        raise ValueError(f"start_c must have shape {expected} (samples, corners) [N s/m], got {np.shape(start_c)}")
    begin = time.perf_counter()
    objective = ReducedObjective(problem, travel_limit)
    N, n_c = objective.N, objective.n_c
    c_min, c_max = float(problem.damper.c_min), float(problem.damper.c_max)
    start = np.clip(np.asarray(start_c, float), c_min, c_max)
    start_rollout = stepper(problem).rollout(start)
    objective.J_ref = max(start_rollout.mean_square * problem.duration, 1e-30)
    if scale == "vdef":
        v_def = np.abs(start_rollout.z[:N] @ problem.model.C_vz.T)  # (N, n_c) at the samples' starts
        floor = 0.1 * np.sqrt(np.mean(v_def ** 2, axis=0)) + 1e-12
        D = 1.0 / np.maximum(v_def, floor[None, :])
        D = (D / D.mean()).ravel()
    else:
        D = np.ones(N * n_c)
    bounds = list(zip(c_min / C_SCALE / D, c_max / C_SCALE / D))
    n_rows = objective.h.shape[1]
    mu_upper, mu_lower = np.zeros((N, n_rows)), np.zeros((N, n_rows))
    x = start.ravel() / C_SCALE
    iterations = evaluations = 0
    message, result = "", None
    def penalty_with(mu_upper: np.ndarray, mu_lower: np.ndarray, rho: float) -> Any:
        def penalty(g: np.ndarray) -> tuple[float, np.ndarray]:
            value, derivative, _ = phr_penalty(g, mu_upper, mu_lower, rho)
            return float(value.sum()), derivative
        return penalty

    for update in range(1, outer + 1):
        penalty = penalty_with(mu_upper, mu_lower, rho)

        def fun(theta: np.ndarray) -> tuple[float, np.ndarray]:
            value, gradient, _ = objective.value_and_gradient(theta * D, penalty)
            return value, gradient * D

        result = minimize(fun, x / D, jac=True, method="L-BFGS-B", bounds=bounds,
                          options={"maxiter": max_iter, "maxfun": 2 * max_iter, "maxcor": memory, "ftol": 1e-13,
                                   "gtol": pgtol})
        x = result.x * D
        iterations, evaluations, message = iterations + result.nit, evaluations + result.nfev, str(result.message)
        _, _, ratios = objective.value_and_gradient(x)
        if np.abs(ratios).max() <= 1.0 + limit_rtol:
            break
        mu_upper, mu_lower = phr_update(ratios, mu_upper, mu_lower, rho)
        rho *= 10.0
    # first-order measure: the projected gradient of the last augmented Lagrangian (kN s/m variables)
    _, gradient, ratios = objective.value_and_gradient(x, penalty)
    at_lower, at_upper = x <= c_min / C_SCALE * (1 + 1e-12), x >= c_max / C_SCALE * (1 - 1e-12)
    projected = np.where((at_lower & (gradient > 0)) | (at_upper & (gradient < 0)), 0.0, gradient)
    max_ratio = float(np.abs(ratios).max())
    converged = bool(result is not None and result.success and max_ratio <= 1.0 + limit_rtol)
    return ReducedSolution(rollout=stepper(problem).rollout(x.reshape(N, n_c) * C_SCALE), iterations=iterations,
                           evaluations=evaluations, outer=update, projected_gradient=float(np.abs(projected).max()),
                           max_limit_ratio=max_ratio, converged=converged, message=message,
                           seconds=time.perf_counter() - begin)
