"""Overlapping windows for a long road, stitched, then polished by one whole-road IPOPT solve.

IPOPT's iterations on the whole-road semi-active NLP grow with the road's
length on a vehicle (every iteration's step is cut by the one coefficient
that reaches its bound first, and a longer road has more of them), so a long
road is first solved in overlapping windows of ``window`` samples, one after
the other: window ``j`` starts at the exact state the kept part of window
``j - 1`` reached, is solved with a free end, and only its first ``keep``
samples are kept (the rest, discounted by the overlap, warm-starts window
``j + 1``). The stitched schedule meets the limits on the whole road (each
kept sample met them in its window). Its primal point and the windows'
multipliers (rescaled to the whole-road objective) then warm-start IPOPT on
the whole road (``warm_start_init_point``): the result, its status and its
replay are those of that whole-road solve, as the issue asks of a windowed
scheme ("re-checked on the whole road"). The windows run sequentially (each
needs its predecessor's end state), on one core.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments.bound.problem import BoundProblem
from experiments.bound.semiactive import (SemiActiveOptimum, Rollout, checked_optimum, solve_nlp, solver_options,
                                          state_scales, stepper)

#: IPOPT overrides of the whole-road polish, started from the stitched windows' primal and dual point:
#: a barrier near the windows' final one, and initial points not pushed away from the bounds.
POLISH_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6, "warm_start_bound_push": 1e-9,
                "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9}


@dataclass(frozen=True)
class WindowPlan:
    """How a long road is cut: windows of ``window`` samples of which the first ``keep`` are kept.

    Attributes
    ----------
    window : int
        Samples per window (the last window is shorter or equal).
    keep : int
        Samples kept of each window; ``window - keep`` is the overlap, the look-ahead that
        makes a window's kept part near the whole road's optimum.
    window_options : dict
        IPOPT overrides of each window's solve (on top of :func:`experiments.bound.semiactive.solver_options`).
    polish_options : dict
        IPOPT overrides of the whole-road polish (on top of those and :data:`POLISH_IPOPT`).
    """

    window: int = 400
    keep: int = 250
    window_options: dict | None = None
    polish_options: dict | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.window, int) and self.window >= 2):
            raise ValueError(f"window must be an integer >= 2 samples, got {self.window!r}")
        if not (isinstance(self.keep, int) and 1 <= self.keep <= self.window):
            raise ValueError(f"keep must be an integer in 1..window ({self.window}), got {self.keep!r}")

    def starts(self, n_samples: int) -> list[tuple[int, int, int]]:
        """``(first, count, kept)`` of every window on a road of ``n_samples`` samples."""
        out, first = [], 0
        while first < n_samples:
            count = min(self.window, n_samples - first)
            kept = count if first + count == n_samples else self.keep
            out.append((first, count, kept))
            first += kept
        return out


@dataclass(frozen=True)
class WindowLog:
    """One window's solve: where, IPOPT's status and iterations, its wall time [s]."""

    first: int
    count: int
    status: str
    iterations: int
    seconds: float


def stitched_windows(problem: BoundProblem, start: Rollout, travel_limit: float, plan: WindowPlan,
                     ipopt_options: dict[str, Any] | None = None, *, scale_z: np.ndarray, J_rate: float,
                     log: Any = None) -> tuple[Rollout, np.ndarray, np.ndarray, list[WindowLog]]:
    """Solve ``plan``'s windows in turn from ``start``; the stitched schedule and whole-road multipliers.

    Returns
    -------
    rollout : Rollout
        The stitched schedule simulated on the whole road.
    lam_g, lam_x : ndarray
        Multipliers in the whole-road NLP's layout, objective scale ``J_rate * duration``.
    windows : list of WindowLog
    """
    s = stepper(problem)
    model = problem.model
    N, n_z, n_c = problem.n_samples, model.n_z, model.n_corners
    n_w = n_z + n_c
    n_limits = 1 if problem.tire_load_limit is None else 2
    c = np.array(start.c, float)
    lam_defects = np.zeros((N, n_z))
    lam_rows = np.zeros((n_limits, N, n_c))
    lam_c = np.zeros((N, n_c))
    options = solver_options(problem, {**(ipopt_options or {}), **(plan.window_options or {})})
    z_first = np.zeros(n_z)
    logs = []
    for first, count, kept in plan.starts(N):
        sub = s.rollout_range(c[first:first + count], first, z_first)
        J_ref = max(J_rate, 1e-30) * count * problem.controller_dt
        solution = solve_nlp(problem, first, sub, travel_limit, options, scale_z=scale_z, J_ref=J_ref)
        logs.append(WindowLog(first, count, solution.status, solution.iterations, solution.seconds))
        if log is not None:
            log(f"    window {first}..{first + count}: {solution.status}, {solution.iterations} iterations, "
                f"{solution.seconds:.1f} s")
        c[first:first + count] = np.clip(solution.c, problem.damper.c_min, problem.damper.c_max)
        factor = J_ref / (max(J_rate, 1e-30) * problem.duration)  # multipliers of the whole-road objective scale
        lam_defects[first:first + kept] = solution.lam_g[:n_z * count].reshape(count, n_z)[:kept] * factor
        rows = solution.lam_g[n_z * count:].reshape(n_limits, count, n_c)
        lam_rows[:, first:first + kept] = rows[:, :kept] * factor
        lam_c[first:first + kept] = solution.lam_x[:n_w * count].reshape(count, n_w)[:kept, n_z:] * factor
        z_first = s.rollout_range(c[first:first + kept], first, z_first).z[-1]
    lam_x = np.zeros(N * n_w + n_z)
    lam_x[:N * n_w].reshape(N, n_w)[:, n_z:] = lam_c
    lam_g = np.concatenate([lam_defects.ravel(), lam_rows.ravel()])
    return s.rollout(c), lam_g, lam_x, logs


def solve_windowed(problem: BoundProblem, label: str, start: Rollout, travel_limit: float, plan: WindowPlan,
                   ipopt_options: dict[str, Any] | None = None, *, log: Any = None) -> SemiActiveOptimum:
    """The semi-active optimum of a long road: ``plan``'s windows from ``start``, then the whole-road polish.

    The returned status, ``success`` and replayed value are those of the whole-road IPOPT solve;
    ``iterations`` counts the windows' and the polish's, ``method`` says how many of each.
    """
    begin = time.perf_counter()
    scale_z = state_scales(start.z)
    J_rate = max(start.mean_square, 1e-30)
    stitched, lam_g, lam_x, logs = stitched_windows(problem, start, travel_limit, plan, ipopt_options,
                                                    scale_z=scale_z, J_rate=J_rate, log=log)
    if log is not None:
        log(f"    stitched: {problem.metric_of(stitched.mean_square):.6g}, max travel {stitched.max_travel:.6g} m")
    options = solver_options(problem, {**(ipopt_options or {}), **POLISH_IPOPT, **(plan.polish_options or {})})
    solution = solve_nlp(problem, 0, stitched, travel_limit, options, scale_z=scale_z, J_ref=J_rate * problem.duration,
                         lam_g0=lam_g, lam_x0=lam_x)
    window_iterations = sum(w.iterations for w in logs)
    unfinished = sum(1 for w in logs if not w.status.startswith("Solve_Succeeded")
                     and w.status != "Solved_To_Acceptable_Level")
    method = (f"{len(logs)} overlapping windows of {plan.window} samples keeping {plan.keep} "
              f"({window_iterations} IPOPT iterations{'' if not unfinished else f', {unfinished} unconverged'}), "
              f"then {solution.iterations} whole-road IPOPT iterations from the stitched schedule "
              f"({problem.metric_of(stitched.mean_square):.6g})")
    return checked_optimum(problem, solution, label, travel_limit, iterations=window_iterations + solution.iterations,
                           seconds=time.perf_counter() - begin, method=method)
