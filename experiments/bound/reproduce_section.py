"""The bound in ``semiactive reproduce --bound``: per scenario, and the report section.

:func:`scenario_bound` computes the bracket of one reproduce scenario with
the scenario's controllers as the causal laws (plus the clipped-optimal LQ
and the preview MPC, which are simulated only here); :func:`add_report_section` adds the
section: the bracket per vehicle x road, every controller's fraction of the
achievable improvement per metric, the optimal c(t) beside PDD's and H∞'s,
and claims saying how close each method is.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Metrics whose fraction of the achievable improvement is tabulated (the bound minimizes the first).
FRACTION_METRICS = ("rms_accel", "absorbed_power", "wk_rms")
#: Label of the preview MPC row.
MPC_LABEL = "MPC_preview"
#: How the bound's own warm-start laws (default gains) are shown when the scenario has no law of that label.
WARM_START_DISPLAY = {"SH-ADD": "SH-ADD (default gains, warm start)", "PDD": "PDD (warm start)"}


@dataclass(frozen=True)
class ScenarioBound:
    """The bracket of one scenario and what the report needs of it.

    Attributes
    ----------
    vehicle, road : str
    result : experiments.bound.BoundResult
    metrics : Mapping[str, Mapping[str, float]]
        Controller label -> ride metrics (every controller of the scenario, MPC included).
    figure : bytes
        PNG of the optimal c(t) beside PDD's and H∞'s.
    scenario_labels : frozenset of str
        Labels the scenario itself ran (the others are the bound's own warm starts and the MPC).
    """

    vehicle: str
    road: str
    result: Any
    metrics: Mapping[str, Mapping[str, float]]
    figure: bytes
    scenario_labels: frozenset = frozenset()


def scenario_bound(vehicle: str, road_name: str, plant: Any, damper: Any, road: Any, controllers: Mapping[str, Any],
                   metrics: Mapping[str, Mapping[str, float]], settings: Any,
                   log: Callable[[str], None]) -> ScenarioBound:
    """Bound of one scenario (with the clipped LQ and the preview MPC as further laws)."""
    import controllers as registry
    from experiments.bound.compute import compute_bound
    from experiments.bound.figure import damping_figure
    from experiments.bound.problem import BoundProblem

    problem = BoundProblem(plant, damper, road, duration=settings.duration, dt=settings.dt,
                           controller_dt=settings.controller_dt, name=f"{vehicle}/{road_name}")
    causal = dict(controllers)
    causal.setdefault("LQ", registry.build("lq", {}, plant, damper))  # clipped-optimal LQ, default weights
    # the preview MPC minimizes the bound's own objective (on a vehicle: heave, pitch and roll weighted)
    causal[MPC_LABEL] = registry.build("mpc", {"road": road, "sample_time": settings.controller_dt,
                                               "weights": problem.term_weights}, plant, damper)
    log(f"bound {vehicle} on {road_name}:")
    result = compute_bound(problem, causal, engine=settings.engine, log=log)
    all_metrics = {label: dict(values) for label, values in metrics.items()}
    for label, run in result.causal.items():
        all_metrics.setdefault(label, dict(run.metrics))
    t = np.arange(problem.n_samples) * problem.controller_dt
    others = {label: result.causal[label].damping[:, 0] for label in ("PDD", "Hinf") if label in result.causal}
    figure = damping_figure(t, result.semiactive.rollout.c[:, 0], others,
                            title=f"{vehicle} on {road_name}: damping at the first corner",
                            c_range=(damper.c_min, damper.c_max))
    return ScenarioBound(vehicle=vehicle, road=road_name, result=result, metrics=all_metrics, figure=figure,
                         scenario_labels=frozenset(metrics))


def _fraction(passive: float, optimum: float, value: float) -> float:
    return (passive - value) / (passive - optimum) if passive != optimum else float("nan")


def fraction_metrics(result: Any) -> tuple[str, ...]:
    """Metrics whose fraction of the achievable improvement is tabulated: the bound's metric first."""
    names = [result.metric] + [m for m in FRACTION_METRICS if m != result.metric]
    if result.problem.metric != result.problem.objective:  # a vehicle: its pitch and roll terms too
        names += [m for m in ("rms_pitch_accel", "rms_roll_accel") if m in result.passive.metrics]
    return tuple(names)


def bracket(result: Any, metrics: Mapping[str, Mapping[str, float]]) -> dict[str, Any]:
    """The two-sided bracket of one scenario, checked: ``active <= optimum <= every causal law within the limits``.

    Every semi-active law within the limits is compared, the preview MPC (:data:`MPC_LABEL`, not
    causal) too; ``best_causal`` excludes it.

    Returns a dict with ``holds`` (bool), ``best_causal`` (label, value) among the causal laws
    within the limits, ``violations`` (text) and ``outside_limits`` (labels not compared).
    """
    metric = result.metric
    optimum, active = result.optimum, result.active_bound
    laws = {label: run for label, run in result.causal.items() if label != "Passive"}
    within = {label: run.metrics[metric] for label, run in laws.items() if run.within_limits}
    outside = sorted(label for label, run in laws.items() if not run.within_limits)
    violations = []
    if active is not None and active > optimum:
        violations.append(f"active bound {active:.5g} > optimum {optimum:.5g}")
    violations += [f"{label} {value:.5g} < optimum {optimum:.5g}" for label, value in within.items() if value < optimum]
    best = min(((value, label) for label, value in within.items() if label != MPC_LABEL), default=None)
    return {"holds": not violations, "best_causal": None if best is None else (best[1], best[0]),
            "violations": violations, "outside_limits": outside}


def add_report_section(report: Any, bounds: list[ScenarioBound]) -> None:
    """Add the bound's section to ``report`` (an :class:`experiments.report.Report`)."""
    if not bounds:
        return
    from experiments.report import VerdictItem

    section = report.section("What is achievable: the clairvoyant semi-active optimum")
    section.paragraph(
        "For each vehicle x road: the semi-active optimum (the damping coefficient of every corner at every "
        "controller sample chosen with the whole road known, on one exact Taylor step per sample: the quarter "
        "car by CasADi + IPOPT on the multiple-shooting NLP, a vehicle by box-constrained DDP (a Riccati "
        "recursion over the samples, a box QP per sample); a local optimum, hence an *achievable* value, replayed open loop through the "
        "harness), and the active lower bound (an unconstrained force held per sample, a convex QP: no "
        "semi-active law can do better). Both minimize the bound's metric with the suspension travel limited to "
        "the passive car's maximum on that road: RMS body acceleration for the quarter car; for the 6-axle "
        "vehicle the *ride index*, sqrt of the mean over heave, pitch and roll of (RMS / passive RMS)², the "
        "three ratios the report shows (passive = 1). *Fraction of achievable* = (passive - law) / (passive - "
        "optimum) for each metric; the optimum is optimal for the bound's metric only, so other metrics' "
        "fractions can exceed 100 %, and so can a law that travels beyond the limit.")
    rows, verdicts = [], []
    for b in bounds:
        r = b.result
        check = bracket(r, b.metrics)
        best = check["best_causal"]
        rows.append((b.vehicle, b.road, r.metric, f"{r.passive.metrics[r.metric]:.4g}",
                     "-" if best is None else f"{best[0]} {best[1]:.4g}", f"{r.optimum:.4g}",
                     "-" if r.active_bound is None else f"{r.active_bound:.4g}",
                     f"{100 * r.replay.relative_difference:+.4f} %", f"{1e3 * r.travel_limit:.1f}",
                     f"{_solver_name(r.semiactive)}: {r.semiactive.iterations} / {r.semiactive.seconds:.0f} s"
                     + ("" if r.semiactive.converged else " (budget reached)"),
                     ", ".join(check["outside_limits"]) or "none"))
        text = (f"{b.vehicle} on {b.road}: active {'-' if r.active_bound is None else format(r.active_bound, '.4g')}"
                f" <= optimum {r.optimum:.4g} <= best causal law within the limits "
                f"{'-' if best is None else f'{best[0]} {best[1]:.4g}'} ({r.metric}); replay "
                f"{100 * r.replay.relative_difference:+.3f} %")
        if not r.semiactive.converged:
            text += (f"; {_solver_name(r.semiactive)} stopped at its budget ({r.semiactive.status}, "
                     f"{r.semiactive.iterations} iterations): the optimum column is an achievable schedule, not a "
                     "local optimum")
        if check["violations"]:
            text += "; violated: " + "; ".join(check["violations"])
        verdicts.append(VerdictItem("holds" if check["holds"] and r.replay_ok else "does not hold", text))
    section.table(("vehicle", "road", "metric", "passive", "best causal (within limits)", "semi-active optimum",
                   "active bound", "replay", "travel limit [mm]", "solver: iterations / time",
                   "laws beyond the travel limit"), rows,
                  caption="The bracket on the bound's metric (RMS body acceleration [m/s²] or the ride index [-])")
    section.verdicts(verdicts)
    claims = []
    for b in bounds:
        r = b.result
        names = fraction_metrics(r)
        passive = {m: r.passive.metrics[m] for m in names}
        optimum = {m: r.replay.metrics[m] for m in names}
        table, ranked = [], []
        for label, values in b.metrics.items():
            if label == "Passive":
                continue
            shown = WARM_START_DISPLAY.get(label, label) if label not in b.scenario_labels else label
            values = r.problem.with_metric(values)
            within = r.causal[label].within_limits if label in r.causal else None
            fractions = [_fraction(passive[m], optimum[m], values[m]) for m in names]
            table.append((shown, f"{values[r.metric]:.4g}", *(f"{100 * f:.0f} %" for f in fractions),
                          f"{1e3 * values['max_travel']:.1f}", {True: "yes", False: "no", None: "-"}[within]))
            ranked.append((fractions[0], label, within))
        section.table(("controller", r.metric, *(f"{m} fraction" for m in names), "max travel [mm]",
                       "within travel limit"), table,
                      caption=f"{b.vehicle} on {b.road}: fraction of the achievable improvement")
        section.image(f"figures/{b.vehicle}__{b.road}__optimal_damping.png",
                      f"{b.vehicle} on {b.road}: optimal damping beside PDD's and H∞'s", b.figure)
        ranked.sort(reverse=True)
        best = ranked[0]
        mpc = next((f for f, label, _ in ranked if label == MPC_LABEL), None)
        causal_best = next(((f, WARM_START_DISPLAY.get(label, label) if label not in b.scenario_labels else label)
                            for f, label, within in ranked if label != MPC_LABEL and within is not False), None)
        text = (f"{b.vehicle} on {b.road}: the optimum lowers {r.metric} from {r.passive.metrics[r.metric]:.3g} to "
                f"{r.optimum:.3g} (active bound {'-' if r.active_bound is None else format(r.active_bound, '.3g')});"
                f" closest law {best[1]} with {100 * best[0]:.0f} % of the achievable improvement; order "
                + " > ".join(f"{label} {100 * f:.0f} %" + ("" if within is not False else " (beyond the travel "
                                                             "limit)") for f, label, within in ranked) + ".")
        if mpc is not None and causal_best is not None:
            between = causal_best[0] <= mpc <= 1.0
            text += (f" Preview MPC {100 * mpc:.0f} %: {'between' if between else 'not between'} the best causal "
                     f"law within the limits ({causal_best[1]}, {100 * causal_best[0]:.0f} %) and the optimum.")
        claims.append(text)
    closeness = section.section("How close each method is")
    closeness.bullets(claims)


def _solver_name(found: Any) -> str:
    """``"IPOPT"`` or ``"box-DDP"`` (:attr:`experiments.bound.semiactive.SemiActiveOptimum.method`)."""
    return "box-DDP" if "box-DDP" in found.method else "IPOPT"
