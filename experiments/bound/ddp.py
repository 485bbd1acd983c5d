"""The semi-active OCP by box-constrained differential dynamic programming (box-DDP).

A third route to the clairvoyant optimum of :mod:`experiments.bound.semiactive`,
on the same discretization and the same compiled per-sample functions
(:mod:`experiments.bound.sample_functions`): the decision variables are the
coefficients only (a box), the states are simulated, and every iteration
takes a Newton-quality step computed by a Riccati recursion backwards over the
samples, in which each sample's coefficients solve a small box-constrained QP
(projected Newton; Tassa, Mansard & Todorov, "Control-limited differential
dynamic programming", ICRA 2014). The box is handled by projection, not by a
barrier: a coefficient that reaches its bound is clamped and the others take
their full step, where an interior point cuts the whole step at the first
coefficient that reaches a bound (why IPOPT's iterations grow with the road,
README). The second-order terms of the dynamics (the product ``c v_def``)
enter each sample's Hessian (full second order, not iLQR's Gauss-Newton),
weighted by the costate of the nominal trajectory (stagewise Newton) or by the
value function's gradient (classical DDP), from the compiled ``hess`` function
of each sample. A sample's QP
needs positive curvature only in its free coefficients; one held at a bound may
have any (the objective is often concave along a coefficient that sits at a
bound), and regularizing for it had cost most of the early versions' iterations.

The compiled per-sample functions are called through ctypes
(:class:`experiments.bound.sample_functions.NativeCall`): a CasADi call from
Python costs about 0.2 ms of conversion, ten times the compiled 6-axle sample
(timed by a script, tenth session: 240 µs against 3 µs per sample step).
Its iterations grow little with the road where IPOPT's grow in proportion (6-axle,
Figure 9 stand-in, scripts: 129 and 138 on the 0.25 s and 0.5 s roads, 222 on the 5 s road, where
IPOPT took 72, 138 and more than 557); on short roads and on the quarter car IPOPT
takes fewer (`semiactive bench bound --full` and the README).

The travel and tyre-load limits are state constraints; they enter through an
augmented Lagrangian (Powell-Hestenes-Rockafellar, as in
:mod:`experiments.bound.reduced`): inner box-DDP solves, outer multiplier
updates (AL-iLQR, Howell, Jackson & Manchester 2019, "ALTRO").
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments.bound.limits import limit_rows, phr_penalty, phr_update
from experiments.bound.problem import BoundProblem
from experiments.bound.sample_functions import C_SCALE
from experiments.bound.semiactive import Rollout, state_scales, stepper


@dataclass(frozen=True)
class DdpSolution:
    """Result of :func:`box_ddp`.

    Attributes
    ----------
    rollout : Rollout
        The schedule found, re-simulated.
    iterations : int
        Box-DDP iterations (backward and forward passes accepted or not), over all outer updates.
    outer : int
        Augmented-Lagrangian updates made.
    projected_gradient : float
        Largest projected-gradient component of the objective's Lagrangian at the end (objective
        scaled by the start's, coefficients in kN s/m): the first-order optimality measure.
    max_limit_ratio : float
        Largest ``|travel| / travel_limit`` (and tyre-load ratio / its limit) over the samples.
    converged : bool
        The projected gradient met ``tol`` and the limits hold to ``limit_rtol``.
    status : str
        ``"Converged"``, ``"Stalled"`` (the model predicts no decrease at round-off level but the
        projected gradient is above ``tol``) or ``"Maximum_Iterations_Exceeded"``.
    seconds : float
        Wall time [s].
    history : tuple of (int, float, float, float)
        Per accepted iteration: (outer update, objective / start's, step length, regularization).
    """

    rollout: Rollout
    iterations: int
    outer: int
    projected_gradient: float
    max_limit_ratio: float
    converged: bool
    status: str
    seconds: float
    history: tuple[tuple[int, float, float, float], ...]


def _cholesky(H: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factor of ``H`` (LAPACK ``dpotrf``; a tenth of ``numpy.linalg``'s call overhead at
    12 x 12, which the backward pass pays at every sample), or None if ``H`` is not positive definite."""
    from scipy.linalg.lapack import dpotrf

    factor, info = dpotrf(H, lower=1, clean=0)
    return factor if info == 0 else None


def _cho_solve(factor: np.ndarray, b: np.ndarray) -> np.ndarray:
    from scipy.linalg.lapack import dpotrs

    x, _ = dpotrs(factor, b, lower=1)
    return x


def box_qp(H: np.ndarray, g: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_iter: int = 30
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None] | None:
    """``min 0.5 x'Hx + g'x`` over ``lower <= x <= upper`` (``lower <= 0 <= upper``) by projected Newton
    (Tassa, Mansard & Todorov 2014, Algorithm 1), from ``x = 0``.

    Returns ``(x, free, factor)``: the minimizer, the mask of the coefficients not clamped at a bound
    and the Cholesky factor of ``H`` on the free ones (None if none is free); None when ``H`` is not
    positive definite on the free ones (the caller regularizes). Only the free coefficients'
    curvature matters: one held at its bound may have any (a coefficient pinned at a bound is often
    one along which the objective is concave).
    """
    n = len(g)
    factor = _cholesky(H)
    if factor is not None:
        x = -_cho_solve(factor, g)
        if np.all(x >= lower) and np.all(x <= upper):  # most samples: the unconstrained minimizer is inside
            return x, np.ones(n, bool), factor
    x = np.zeros(n)
    value = 0.0
    for _ in range(max_iter):
        grad = g + H @ x
        free, index, factor = _free_set(H, grad, x, lower, upper)
        if index.size == 0:
            return x, free, None
        if factor is None:
            return None
        step = np.zeros(n)
        step[index] = -_cho_solve(factor, grad[index])
        target = x + step
        if np.all(target >= lower) and np.all(target <= upper):  # the Newton point is inside: KKT?
            grad_target = g + H @ target
            clamped = ~free
            if np.all((target[clamped] <= lower[clamped]) & (grad_target[clamped] >= 0)
                      | (target[clamped] >= upper[clamped]) & (grad_target[clamped] <= 0)):
                return target, free, factor
        descent = grad @ step
        if descent > -1e-15 * (1.0 + abs(value)):
            break
        alpha = 1.0
        while True:  # Armijo on the projected arc
            candidate = np.clip(x + alpha * step, lower, upper)
            new = 0.5 * candidate @ H @ candidate + g @ candidate
            if new - value <= 0.1 * alpha * descent or alpha < 1e-10:
                break
            alpha *= 0.5
        moved = np.max(np.abs(candidate - x))
        x, old, value = candidate, value, new
        if moved < 1e-13 or old - value < 1e-14 * (1.0 + abs(value)):
            break
    free, index, factor = _free_set(H, g + H @ x, x, lower, upper)
    if index.size == 0:
        return x, free, None
    return None if factor is None else (x, free, factor)


def _free_set(H: np.ndarray, grad: np.ndarray, x: np.ndarray, lower: np.ndarray, upper: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The coefficients not clamped at ``x`` (mask and indices; clamped: at a bound with the gradient
    pushing out) and the Cholesky factor of ``H`` on them (None if not positive definite or none free)."""
    free = ~(((x <= lower) & (grad > 0)) | ((x >= upper) & (grad < 0)))
    index = np.flatnonzero(free)
    return free, index, (_cholesky(H[np.ix_(index, index)]) if index.size else None)


class _Stages:
    """The per-sample data of one problem: the compiled functions, road coefficients, limit rows.

    Every quantity is in the NLP's scaled variables: states ``zs = z / S``, coefficients in
    kN s/m, cost divided by ``J_ref``. With a compiled library the functions are called through
    :class:`experiments.bound.sample_functions.NativeCall` (one instance per thread; the calls
    release the GIL, so the samples' Jacobians are split over ``workers`` threads and the costate
    Hessians run on a thread of their own beside the backward pass); without one, through CasADi.
    """

    def __init__(self, problem: BoundProblem, travel_limit: float, S: np.ndarray, J_ref: float,
                 workers: int) -> None:
        from experiments.bound.sample_functions import NativeCall

        s = stepper(problem)
        f = s.functions
        self.functions, self.problem = f, problem
        self.N, self.n_z, self.n_c, self.n_p = problem.n_samples, f.n_z, f.n_c, f.n_p
        self.n_w = self.n_z + self.n_c
        self.S, self.wy, self.J_ref = np.asarray(S, float), np.asarray(s.wy, float), float(J_ref)
        P = np.asarray(s.P, float)
        # road coefficients of sample k, column-major (the generated code's layout), one row per sample
        self.P_rows = np.ascontiguousarray(P.reshape(P.shape[0], self.N, self.n_p).transpose(1, 2, 0)
                                           .reshape(self.N, -1))
        self.P = P
        self.native = f.compiled and f.library is not None
        self.workers = max(1, int(workers)) if self.native else 1
        if self.native:
            self._eval = NativeCall(f.library, f.eval)
            self._jac = [NativeCall(f.library, f.jac) for _ in range(self.workers)]
            self._hess = NativeCall(f.library, f.hess)
            self._hess_producer = NativeCall(f.library, f.hess)
            for call in [self._eval, *self._jac, self._hess, self._hess_producer]:
                call.inputs[3][:] = self.S
                call.inputs[4][:] = self.wy
            for call in (self._hess, self._hess_producer):
                call.inputs[5][:] = 1.0 / self.J_ref
        G, self.h = limit_rows(problem, travel_limit, s.sample_road)  # at zs_1 .. zs_N
        self.G = G * self.S[None, :]  # (n_rows, n_z), in the scaled states
        self.lower = float(problem.damper.c_min) / C_SCALE
        self.upper = float(problem.damper.c_max) / C_SCALE

    def closed_loop(self, Zbar: np.ndarray, Cbar: np.ndarray, kff: np.ndarray, K: np.ndarray, alpha: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Roll out ``c_k = clip(cbar_k + alpha kff_k + K_k (z_k - zbar_k))`` from ``Zbar[0]``: states
        (N + 1, n_z), coefficients (N, n_c) and costs / J_ref (N,)."""
        N = self.N
        Z, C, costs = np.empty_like(Zbar), np.empty_like(Cbar), np.empty(N)
        Z[0] = Zbar[0]
        if not self.native:
            for k in range(N):
                C[k] = np.clip(Cbar[k] + alpha * kff[k] + K[k] @ (Z[k] - Zbar[k]), self.lower, self.upper)
                zn, cost = self.functions.eval(Z[k], C[k], self.P[:, k * self.n_p:(k + 1) * self.n_p], self.S,
                                               self.wy)
                Z[k + 1], costs[k] = np.asarray(zn).ravel(), float(cost)
            return Z, C, costs / self.J_ref
        call = self._eval
        z_in, c_in = call.inputs[0], call.inputs[1]
        z_out, cost_out = call.outputs
        step = alpha * kff + Cbar
        for k in range(N):
            c = step[k] + K[k] @ (Z[k] - Zbar[k])
            np.clip(c, self.lower, self.upper, out=c_in)
            C[k] = c_in
            z_in[:] = Z[k]
            call.point_input(2, self.P_rows[k])
            call()
            Z[k + 1] = z_out
            costs[k] = cost_out[0]
        return Z, C, costs / self.J_ref

    def _split(self, work: Any) -> None:
        """Run ``work(worker, first, stop)`` over the samples, split in ``workers`` contiguous chunks."""
        bounds = np.linspace(0, self.N, self.workers + 1).astype(int)
        if self.workers == 1:
            work(0, 0, self.N)
            return
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(self.workers) as pool:
            for future in [pool.submit(work, i, bounds[i], bounds[i + 1]) for i in range(self.workers)]:
                future.result()

    def jacobians(self, Zs: np.ndarray, Cs: np.ndarray) -> np.ndarray:
        """``(N, n_z + 1, n_w)``: per sample the Jacobian of ``[zs_{k+1}; cost_k / J_ref]`` in ``(zs_k, cs_k)``."""
        out = np.empty((self.N, self.n_z + 1, self.n_w))
        if not self.native:
            jac = np.asarray(self.functions.jac.map(self.N)(Zs[:-1].T, Cs.T, self.P, self.S, self.wy))
            out[:] = jac.reshape(self.n_z + 1, self.N, self.n_w).transpose(1, 0, 2)
        else:
            def work(i: int, first: int, stop: int) -> None:
                call = self._jac[i]
                for k in range(first, stop):
                    call.inputs[0][:] = Zs[k]
                    call.inputs[1][:] = Cs[k]
                    call.point_input(2, self.P_rows[k])
                    call()
                    out[k] = call.outputs[0].reshape(self.n_w, self.n_z + 1).T
            self._split(work)
        out[:, -1, :] /= self.J_ref
        return out

    def _hessian(self, call: Any, k: int, z: np.ndarray, c: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """The Hessian (n_w, n_w) of ``cost_k / J_ref + lam' zs_{k+1}`` in ``(zs_k, cs_k)`` at ``(z, c)``;
        ``call``: a native instance (its output buffer is returned, overwritten by its next call) or None."""
        if call is None:
            P = self.P[:, k * self.n_p:(k + 1) * self.n_p]
            return np.asarray(self.functions.hess(z, c, P, self.S, self.wy, 1.0 / self.J_ref, lam))
        call.inputs[0][:] = z
        call.inputs[1][:] = c
        call.inputs[6][:] = lam
        call.point_input(2, self.P_rows[k])
        call()
        return call.outputs[0].reshape(self.n_w, self.n_w)  # symmetric, so the layout does not matter

    def costate_hessians(self, Zs: np.ndarray, Cs: np.ndarray, Lam: np.ndarray, block: int = 50) -> Any:
        """``hess(k, _)``: the Hessian of sample ``k`` weighted by the costate ``Lam[k + 1]``, computed by a
        thread from the last sample backwards while the backward pass runs (the compiled call releases
        the GIL), so that its cost overlaps the pass's Python work."""
        import threading

        N = self.N
        out = np.empty((N, self.n_w, self.n_w))
        blocks = (N + block - 1) // block
        ready = [threading.Event() for _ in range(blocks)]
        call = self._hess_producer if self.native else None
        failure: list[BaseException] = []

        def produce() -> None:
            try:
                for b in range(blocks - 1, -1, -1):
                    for k in range(min(N, (b + 1) * block) - 1, b * block - 1, -1):
                        out[k] = self._hessian(call, k, Zs[k], Cs[k], Lam[k + 1])
                    ready[b].set()
            except BaseException as error:  # noqa: BLE001 -- handed to the consumer, which raises it
                failure.append(error)
                for event in ready:
                    event.set()

        threading.Thread(target=produce, daemon=True).start()

        def hess(k: int, _: np.ndarray) -> np.ndarray:
            ready[k // block].wait()
            if failure:
                raise RuntimeError("box-DDP: the Hessian thread failed") from failure[0]
            return out[k]
        return hess

    def hessian_at(self, Zs: np.ndarray, Cs: np.ndarray) -> Any:
        """``hess(k, lam)``: the Hessian of sample ``k`` at the nominal point weighted by ``lam`` (the
        backward pass passes the value function's gradient), computed when asked."""
        call = self._hess if self.native else None
        return lambda k, lam: self._hessian(call, k, Zs[k], Cs[k], lam)


#: Default options of :func:`box_ddp` (overridable through ``ddp_options``).
DEFAULT_DDP: dict[str, Any] = {"max_iter": 300, "tol": 1e-8, "outer": 10, "rho": 10.0, "limit_rtol": 1e-5,
                               "workers": 2, "hessian": "costate"}


def ddp_options(overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """:data:`DEFAULT_DDP` updated by ``overrides``; unknown names and bad values raise ValueError naming them."""
    options = dict(DEFAULT_DDP)
    for name, value in (overrides or {}).items():
        if name not in DEFAULT_DDP:
            raise ValueError(f"box-DDP has no option {name!r} (options: {', '.join(DEFAULT_DDP)})")
        options[name] = value
    for name in ("max_iter", "outer", "workers"):
        value = options[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    for name in ("tol", "rho", "limit_rtol"):
        value = options[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if options["hessian"] not in ("costate", "value"):
        raise ValueError(f"hessian must be 'costate' or 'value', got {options['hessian']!r}")
    return options


def solve_semiactive_ddp(problem: BoundProblem, start_c: np.ndarray, travel_limit: float, *,
                         label: str = "start", ddp_overrides: dict[str, Any] | None = None) -> Any:
    """The semi-active optimum by box-DDP from ``start_c``, re-simulated and checked like IPOPT's.

    Returns an :class:`experiments.bound.semiactive.SemiActiveOptimum` (``method`` "whole road,
    box-DDP"; ``status`` that of :class:`DdpSolution`, a budget named as IPOPT names it).

    Raises
    ------
    experiments.bound.semiactive.BoundInfeasible
        The schedule found does not meet the limits (the message names them).
    """
    from experiments.bound.semiactive import NlpSolution, checked_optimum

    found = box_ddp(problem, start_c, travel_limit, **ddp_options(ddp_overrides))
    empty = np.zeros(0)
    solution = NlpSolution(c=found.rollout.c, x=empty, lam_x=empty, lam_g=empty,
                           objective=found.rollout.mean_square * problem.duration, status=found.status,
                           success=found.converged, iterations=found.iterations, seconds=found.seconds)
    return checked_optimum(problem, solution, label, travel_limit, method="whole road, box-DDP")


def box_ddp(problem: BoundProblem, start_c: np.ndarray, travel_limit: float, *,
            max_iter: int = 300, tol: float = 1e-8, outer: int = 10, rho: float = 10.0,
            limit_rtol: float = 1e-5, workers: int = 2, hessian: str = "costate",
            verbose: bool = False) -> DdpSolution:
    """Minimize the OCP's objective over the coefficients by box-DDP from the schedule ``start_c`` [N s/m].

    Converged means: the limits hold to ``limit_rtol`` and the projected gradient of the
    augmented Lagrangian (objective scaled by the start's, coefficients in kN s/m; with the states
    eliminated and the bounds met exactly it is the whole first-order residual, the counterpart of
    IPOPT's scaled dual infeasibility) is at most ``tol``. The multipliers are updated whenever the
    inner problem's projected gradient falls below ``1e3 tol`` while a limit is violated; once the
    limits hold, that tolerance shrinks tenfold at a time down to ``tol``. At the budget, the best
    iterate that meets the limits is returned.

    Parameters
    ----------
    problem : BoundProblem
    start_c : ndarray, shape (N, n_corners)
        Starting schedule [N s/m] (clipped to the damper's range).
    travel_limit : float
        ``|x_def|`` bound [m].
    max_iter : int
        Largest number of DDP iterations (backward and forward passes) over all outer updates.
    tol : float
        Projected-gradient tolerance (see above).
    outer : int
        Largest number of augmented-Lagrangian updates.
    rho : float
        Initial penalty of the limits (grows tenfold when a violation does not shrink fourfold).
    limit_rtol : float
        Relative violation of a limit accepted at the end.
    workers : int
        Threads evaluating the samples' Jacobians (compiled library only).
    hessian : {"costate", "value"}
        What weights the dynamics' second derivatives in each sample's Hessian: the costate of the
        nominal trajectory (stagewise Newton, Pantoja 1988; computed by a second thread while the
        backward pass runs) or the value function's gradient of the pass itself (classical DDP,
        Mayne 1966; computed in the pass, sequentially). Both are Newton steps near a solution. Tenth
        session's scripts (6-axle, Figure 9 stand-in): on the 5 s road the costate form's iterations
        took 2.4 s of wall time against about 3.5 s; on the 0.5 s road both converged, to 0.56639 and
        0.56535 (ride index; IPOPT 0.56528), different local optima.
    verbose : bool
        Print one line per iteration.
    """
    from plants.validation import require_positive

    travel_limit = require_positive("travel_limit", travel_limit)
    expected = (problem.n_samples, problem.plant.n_corners)
    if np.shape(start_c) != expected:
        raise ValueError(f"start_c must have shape {expected} (samples, corners) [N s/m], got {np.shape(start_c)}")
    ddp_options(dict(max_iter=max_iter, tol=tol, outer=outer, rho=rho, limit_rtol=limit_rtol, workers=workers,
                     hessian=hessian))  # the same checks as the options' (named errors)
    begin = time.perf_counter()
    s = stepper(problem)
    start = s.rollout(np.clip(np.asarray(start_c, float), problem.damper.c_min, problem.damper.c_max))
    S = state_scales(start.z)
    st = _Stages(problem, travel_limit, S, max(start.mean_square * problem.duration, 1e-30), workers)
    N, n_z, n_c = st.N, st.n_z, st.n_c
    n_rows = st.h.shape[1]
    mu_upper, mu_lower = np.zeros((N, n_rows)), np.zeros((N, n_rows))
    GT = st.G.T

    def violation_of(Zs: np.ndarray) -> float:
        return float(np.abs(Zs[1:] @ GT + st.h).max()) - 1.0

    def total(Zs: np.ndarray, costs: np.ndarray) -> float:
        value, _, _ = phr_penalty(Zs[1:] @ GT + st.h, mu_upper, mu_lower, rho)
        return float(costs.sum() + value.sum())

    kff = np.zeros((N, n_c))
    K = np.zeros((N, n_c, n_z))
    Zs, Cs, costs = st.closed_loop(start.z / S[None, :], start.c / C_SCALE, kff, K, 0.0)
    J = total(Zs, costs)
    best = (costs.sum(), Cs.copy()) if violation_of(Zs) <= limit_rtol else (np.inf, Cs.copy())
    reg, reg_min, reg_factor = 0.0, 1e-8, 1.6
    history = []
    iterations, update, converged, stalled, projected = 0, 1, False, False, np.inf
    inner_tol = 1e3 * tol
    violation_before = violation_of(Zs)
    while iterations < max_iter:
        jac = st.jacobians(Zs, Cs)
        _, dphi, d2phi = phr_penalty(Zs[1:] @ GT + st.h, mu_upper, mu_lower, rho)
        dphi_z = dphi @ st.G  # (N, n_z): d penalty / d zs_{k+1}
        projected, Lam = _projected_gradient(jac, dphi_z, Cs, st.lower, st.upper)
        violation = violation_of(Zs)
        if projected <= inner_tol:  # the inner problem is solved to its tolerance
            if violation <= limit_rtol and projected <= tol:
                converged = True
                break
            if violation > limit_rtol and update < outer:
                mu_upper, mu_lower = phr_update(Zs[1:] @ GT + st.h, mu_upper, mu_lower, rho)
                if violation > 0.25 * violation_before:
                    rho *= 10.0
                violation_before = violation
                update += 1
                J = total(Zs, costs)
                continue  # (the inner tolerance stays loose until the limits hold: cheap multiplier updates)
            inner_tol = max(tol, 0.1 * inner_tol)
        iterations += 1
        hess = st.hessian_at(Zs, Cs) if hessian == "value" else st.costate_hessians(Zs, Cs, Lam)
        while True:  # backward pass; regularize the coefficients' curvature until every sample's QP is convex
            dV1, dV2, failed = _backward(jac, hess, dphi_z, d2phi, st.G, Cs, st.lower, st.upper, reg, kff, K)
            if not failed:
                break
            reg = max(reg_min, reg * reg_factor * 4)
            if reg > 1e10:
                raise RuntimeError("box-DDP: the regularization grew past 1e10 (the coefficients' QPs stay "
                                   "indefinite)")
        accepted = False
        for alpha in (1.0, 0.5, 0.25, 0.1, 0.03, 0.01):  # forward pass, backtracking
            Z_new, C_new, costs_new = st.closed_loop(Zs, Cs, kff, K, alpha)
            J_new = total(Z_new, costs_new)
            predicted = -(alpha * dV1 + alpha ** 2 * dV2)
            if J_new < J and (J - J_new) >= 0.1 * predicted:
                accepted = True
                break
        if verbose:
            print(f"{iterations:4d} outer {update} J {J:.8f} -> {J_new:.8f} pred {predicted:.2e} alpha {alpha:g} "
                  f"reg {reg:.1e} pg {projected:.1e} viol {violation_of(Z_new):.2e} "
                  f"t {time.perf_counter() - begin:.1f}", flush=True)
        if accepted:
            Zs, Cs, costs, J = Z_new, C_new, costs_new, J_new
            history.append((update, float(costs.sum()), alpha, reg))
            reg = max(reg_min, reg / reg_factor)  # a floor: at zero every other backward pass failed
            if costs.sum() < best[0] and violation_of(Zs) <= limit_rtol:
                best = (costs.sum(), Cs.copy())
        else:
            if -(dV1 + dV2) < 1e-15 * max(1.0, abs(J)):  # no decrease left to take, yet pg > tol: stalled
                stalled = True
                break
            reg = max(reg_min, reg * reg_factor * 4)
    if not converged and np.isfinite(best[0]):
        Cs = best[1]  # the budget ran out: the best schedule that meets the limits
    final = s.rollout(Cs * C_SCALE)
    Zs_final = final.z / S[None, :]
    return DdpSolution(rollout=final, iterations=iterations, outer=update, projected_gradient=projected,
                       max_limit_ratio=violation_of(Zs_final) + 1.0, converged=converged,
                       status="Converged" if converged else "Stalled" if stalled else "Maximum_Iterations_Exceeded",
                       seconds=time.perf_counter() - begin, history=tuple(history))


def _projected_gradient(jac: np.ndarray, dphi_z: np.ndarray, Cs: np.ndarray, lower: float, upper: float
                        ) -> tuple[float, np.ndarray]:
    """The largest component of the reduced gradient of the scaled objective (penalty included) in the
    coefficients, zero where a coefficient at a bound is pushed against it, and the costates
    ``lam_k = d(cost to go)/d zs_k`` (N + 1, n_z) of the one adjoint sweep that gives it."""
    N, n_z1, _ = jac.shape
    n_z = n_z1 - 1
    Lam = np.empty((N + 1, n_z))
    Lam[N] = dphi_z[N - 1]
    grad = np.empty(Cs.shape)
    for k in range(N - 1, -1, -1):
        F = jac[k]
        grad[k] = F[n_z, n_z:] + F[:n_z, n_z:].T @ Lam[k + 1]
        Lam[k] = F[n_z, :n_z] + F[:n_z, :n_z].T @ Lam[k + 1] + (dphi_z[k - 1] if k > 0 else 0.0)
    pushed = ((Cs <= lower) & (grad > 0)) | ((Cs >= upper) & (grad < 0))
    return float(np.abs(np.where(pushed, 0.0, grad)).max()), Lam


def _backward(jac: np.ndarray, hess: Any, dphi_z: np.ndarray, d2phi: np.ndarray, G: np.ndarray,
              Cs: np.ndarray, lower: float, upper: float, reg: float, kff: np.ndarray, K: np.ndarray
              ) -> tuple[float, float, bool]:
    """One backward Riccati pass with a box QP per sample; fills ``kff`` (N, n_c) and ``K`` (N, n_c, n_z).

    Returns the predicted decrease's terms ``(dV1, dV2)`` (``dJ(alpha) = alpha dV1 + alpha^2 dV2``) and
    whether a sample's QP was not convex at this regularization.
    """
    N, n_z1, n_w = jac.shape
    n_z = n_z1 - 1
    n_c = n_w - n_z
    Vz = dphi_z[N - 1].copy()
    Vzz = (G.T * d2phi[N - 1]) @ G
    reg_eye = reg * np.eye(n_c)
    dV1 = dV2 = 0.0
    for k in range(N - 1, -1, -1):
        Fw = jac[k, :n_z]
        Qw = jac[k, n_z] + Fw.T @ Vz
        Qww = hess(k, Vz) + Fw.T @ (Vzz @ Fw)  # the dynamics' curvature weighted by the value gradient
        Qc, Qcz = Qw[n_z:], Qww[n_z:, :n_z]
        Qcc = Qww[n_z:, n_z:] + reg_eye
        solved = box_qp(Qcc, Qc, lower - Cs[k], upper - Cs[k])
        if solved is None:
            return dV1, dV2, True
        x, free, factor = solved
        kff[k] = x
        Kk = K[k]
        # With K's clamped rows zero, K_f = -Qcc_ff^-1 Qcz_f and (Qcc x + Qc)_f = 0 (x is stationary on the
        # free set), the value update Q_zz + K'Qcc K + K'Qcz + Qcz'K reduces to Q_zz + Qcz_f' K_f, and
        # Q_z + K'(Qcc x + Qc) + Qcz'x to Q_z + Qcz'x.
        Vz = Qw[:n_z] + Qcz.T @ x
        if free.all():
            Kk[:] = -_cho_solve(factor, Qcz)
            Vzz = Qww[:n_z, :n_z] + Qcz.T @ Kk
        elif free.any():
            Kk[:] = 0.0
            K_free = -_cho_solve(factor, Qcz[free])
            Kk[free] = K_free
            Vzz = Qww[:n_z, :n_z] + Qcz[free].T @ K_free
        else:
            Kk[:] = 0.0
            Vzz = Qww[:n_z, :n_z].copy()
        if k % 16 == 0:  # symmetric in exact arithmetic; keep round-off from accumulating
            Vzz = 0.5 * (Vzz + Vzz.T)
        if k > 0:
            Vz += dphi_z[k - 1]
            if d2phi[k - 1].any():  # a limit row is active (or its multiplier positive) at z_k
                Vzz += (G.T * d2phi[k - 1]) @ G
        dV1 += x @ Qc
        dV2 += 0.5 * x @ Qcc @ x
    return dV1, dV2, False
