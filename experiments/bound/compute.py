"""The whole bound of one vehicle x road: causal laws, semi-active optimum, replay, active bound.

:func:`compute_bound` runs, in order:

1. the passive car (``PASSIVE_DAMPING``; its maximum travel is the default
   travel limit), PDD and SH-ADD and any further causal laws given, through
   the harness;
2. the semi-active optimum from the best warm start (passive, PDD or SH-ADD:
   the lowest objective among those within the limits)
   (:func:`experiments.bound.semiactive.solve_semiactive`);
3. the replay of the optimal ``c(t)`` through the harness (NumPy engine),
   which must reproduce the OCP's metric within :data:`REPLAY_TOLERANCE`;
4. retries: a causal law within the limits that beats the optimum on the
   bound's metric means IPOPT stopped at a poor local optimum; the solve is
   repeated from that law's coefficients (at most :data:`MAX_RETRIES` times);
5. the active lower bound (:func:`experiments.bound.active.solve_active`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from experiments.bound.active import ActiveOptimum, solve_active
from experiments.bound.problem import PASSIVE_DAMPING, BoundProblem, resolved_travel_limit
from experiments.bound.replay import Replay, replay
from experiments.bound.semiactive import SemiActiveOptimum, retry_from, solve_semiactive

#: Largest relative difference between the OCP's metric and the harness replay.
REPLAY_TOLERANCE = 5e-3
#: Re-solves from a causal law that beat the optimum.
MAX_RETRIES = 2
#: Laws whose trajectories warm-start the solve.
WARM_START_LAWS = {"PDD": ("pdd", {}), "SH-ADD": ("sh_add", {})}


@dataclass(frozen=True)
class CausalRun:
    """A causal law on the problem's road: its metrics and whether it meets the limits."""

    label: str
    metrics: Mapping[str, float]
    within_limits: bool
    damping: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class BoundResult:
    """The bracket of one vehicle x road (see the module docstring).

    Attributes
    ----------
    problem : BoundProblem
    travel_limit : float
        Applied ``|x_def|`` limit [m].
    passive : CausalRun
    causal : Mapping[str, CausalRun]
        Every causal law simulated (warm starts included), by label.
    semiactive : SemiActiveOptimum
    optimum : float
        Semi-active optimum of the objective metric, from the harness replay.
    ocp_optimum : float
        The same predicted by the OCP.
    replay : Replay
    active : ActiveOptimum or None
    active_bound : float or None
        Active lower bound of the metric.
    retried_from : tuple of str
        Laws the solve was repeated from.
    """

    problem: BoundProblem
    travel_limit: float
    passive: CausalRun
    causal: Mapping[str, CausalRun]
    semiactive: SemiActiveOptimum
    optimum: float
    ocp_optimum: float
    replay: Replay
    active: ActiveOptimum | None
    active_bound: float | None
    retried_from: tuple[str, ...] = ()

    @property
    def replay_ok(self) -> bool:
        return abs(self.replay.relative_difference) <= REPLAY_TOLERANCE

    @property
    def metric(self) -> str:
        return self.problem.metric

    def fraction(self, value: float) -> float | None:
        """Fraction of the achievable improvement: ``(passive - value) / (passive - optimum)``; None when
        the optimum found is no better than passive (a solver stopped at its start: no improvement to share)."""
        passive = self.passive.metrics[self.metric]
        if not passive > self.optimum:
            return None
        return (passive - value) / (passive - self.optimum)

    def beaten_by(self) -> list[str]:
        """Causal laws within the limits whose metric is below the optimum (should be empty)."""
        return [label for label, run in self.causal.items()
                if run.within_limits and run.metrics[self.metric] < self.optimum]

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers."""
        s = self.semiactive
        document = {
            "vehicle": getattr(self.problem.plant, "name", "plant"), "road": getattr(self.problem.road, "name", "road"),
            "objective": self.problem.objective, "metric": self.metric,
            "terms": {name: float(w) for name, w in self.problem.term_weights.items()}, "travel_limit": self.travel_limit,
            "tire_load_limit": self.problem.tire_load_limit,
            "passive": self.passive.metrics[self.metric], "semiactive_optimum": self.optimum,
            "ocp_optimum": self.ocp_optimum, "replay_relative_difference": self.replay.relative_difference,
            "replay_ok": self.replay_ok, "optimum_max_travel": self.replay.metrics["max_travel"],
            "active_bound": self.active_bound,
            "gap_semiactive_to_active": None if self.active_bound is None else self.optimum - self.active_bound,
            "semiactive_solver": {"method": s.method, "status": s.status, "success": s.success,
                                  "iterations": s.iterations, "seconds": s.seconds, "warm_start": s.warm_start,
                                  "attempts": [list(a) for a in s.attempts]},
            "active_solver": None if self.active is None else
            {"status": self.active.status, "seconds": self.active.seconds, "solver": self.active.solver},
            "retried_from": list(self.retried_from),
            "causal": {label: {"metric": run.metrics[self.metric], "within_limits": run.within_limits,
                               "max_travel": run.metrics["max_travel"],
                               "fraction_of_achievable": self.fraction(run.metrics[self.metric])}
                       for label, run in self.causal.items()},
            "beaten_by": self.beaten_by(),
        }
        return document


def _within(problem: BoundProblem, metrics: Mapping[str, float], travel_limit: float, result: Any) -> bool:
    ok = metrics["max_travel"] <= travel_limit * (1 + 1e-9)
    if ok and problem.tire_load_limit is not None:
        plant = problem.plant
        tire = np.column_stack([result.outputs[name] for name in plant.corner_signals("tire_force")])
        ok = float(np.max(np.abs(tire) / np.asarray(plant.static_tire_loads))) <= problem.tire_load_limit
    return ok


def _causal_run(problem: BoundProblem, label: str, controller: Any, travel_limit: float | None,
                engine: str) -> tuple[CausalRun, Any]:
    from experiments.harness import simulate
    from experiments.metrics import ride_metrics

    result = simulate(problem.case(controller), engine=engine)[0]
    metrics = problem.with_metric(ride_metrics(result))
    limit = metrics["max_travel"] if travel_limit is None else travel_limit
    run = CausalRun(label=label, metrics=metrics, within_limits=_within(problem, metrics, limit, result),
                    damping=np.asarray(result.damping)[::problem.steps_per_sample][:problem.n_samples])
    return run, result


def compute_bound(problem: BoundProblem, causal: Mapping[str, Any] | None = None, *, active: bool = True,
                  engine: str = "casadi", ipopt_options: Mapping[str, Any] | None = None,
                  solver: str | None = None, ddp_options: Mapping[str, Any] | None = None,
                  log: Any = None) -> BoundResult:
    """Bracket the achievable ride of ``problem`` (module docstring).

    Parameters
    ----------
    problem : BoundProblem
    causal : Mapping[str, Controller], optional
        Further causal laws (label -> controller built for this plant and damper)
        to compare with and, if they beat the optimum, to restart from.
    active : bool
        Also solve the active lower bound.
    engine : str
        Harness engine for the causal laws.
    ipopt_options : Mapping, optional
    solver : {"ipopt", "ddp"}, optional
        Solver of the semi-active OCP (default: :func:`experiments.bound.semiactive.default_solver`).
    ddp_options : Mapping, optional
        Overrides of :data:`experiments.bound.ddp.DEFAULT_DDP`.
    log : callable, optional
        Receives progress lines.

    Raises
    ------
    experiments.bound.semiactive.BoundInfeasible
        The limits cannot be met.
    """
    import controllers

    say = log or (lambda line: None)
    plant, damper = problem.plant, problem.damper
    passive_controller = controllers.build("passive", {"c": PASSIVE_DAMPING}, plant, damper)
    passive, _ = _causal_run(problem, f"passive_{PASSIVE_DAMPING:g}", passive_controller, problem.travel_limit,
                             engine)
    travel_limit = resolved_travel_limit(problem, passive.metrics["max_travel"])
    passive = CausalRun(passive.label, passive.metrics, passive.metrics["max_travel"] <= travel_limit * (1 + 1e-9),
                        passive.damping)
    runs: dict[str, CausalRun] = {}
    laws = {label: controllers.build(name, params, plant, damper) for label, (name, params) in WARM_START_LAWS.items()}
    laws.update(causal or {})
    for label, controller in laws.items():
        law_engine = getattr(controller, "engine", engine)
        runs[label], _ = _causal_run(problem, label, controller, travel_limit, law_engine)
        say(f"  {label}: {problem.metric} {runs[label].metrics[problem.metric]:.6g}")
    warm = {label: runs[label].damping for label in WARM_START_LAWS}
    # The passive car meets the default travel limit by construction; on the 6-axle roads the default-gain
    # warm-start laws either exceed the limit or score far worse than passive, so it is often the best start.
    warm[passive.label] = passive.damping
    options = dict(ipopt_options=dict(ipopt_options or {}), solver=solver, ddp_options=dict(ddp_options or {}))
    found = solve_semiactive(problem, warm, travel_limit, **options)
    say(f"  semi-active optimum: {problem.metric_of(found.rollout.mean_square):.6g} ({found.method}: {found.status}, "
        f"{found.iterations} iterations, {found.seconds:.1f} s, from {found.warm_start})")
    retried: list[str] = []
    for _ in range(MAX_RETRIES):
        value = problem.metric_of(found.rollout.mean_square)
        better = sorted((run.metrics[problem.metric], label) for label, run in runs.items()
                        if run.within_limits and run.metrics[problem.metric] < value and label not in retried)
        if not better:
            break
        label = better[0][1]
        say(f"  {label} beats the optimum ({better[0][0]:.6g} < {value:.6g}): retrying from its trajectory")
        found = retry_from(problem, found, label, runs[label].damping, travel_limit, **options)
        retried.append(label)
    predicted = problem.metric_of(found.rollout.mean_square)
    check = replay(problem, found.rollout.c, predicted)
    say(f"  replay: {check.metric:.6g} (OCP {predicted:.6g}, {100 * check.relative_difference:+.4f} %)")
    lower, lower_metric = None, None
    if active:
        lower = solve_active(problem, travel_limit)
        lower_metric = problem.metric_of(lower.mean_square)
        say(f"  active lower bound: {lower_metric:.6g} ({lower.status}, {lower.seconds:.1f} s)")
    return BoundResult(problem=problem, travel_limit=travel_limit, passive=passive, causal=runs, semiactive=found,
                       optimum=check.metric, ocp_optimum=predicted, replay=check, active=lower,
                       active_bound=lower_metric, retried_from=tuple(retried))
