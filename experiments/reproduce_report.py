"""The report of ``semiactive reproduce``, written with :mod:`experiments.report`.

Layout (the same as every report of the toolkit): the bottom line and one
headline heat map per vehicle first, then the compact ratio tables and the
frequency-domain figure, then the paper's claims with their verdicts, the
paper-table analogs next to their time-series figures, and the long tables
(every metric, certificates, weights files, versions) folded.

Every number and verdict is computed from the run (a
:class:`experiments.reproduce.ReproduceOutput`); the only fixed prose is the
description of the method and its assumptions. Controllers are whatever the
run simulated (any labels, any number); the paper's four are looked up by
label for the paper columns only.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from experiments.report import (Cell, Report, VerdictItem, format_number, metric_table, ratio_table,
                                split_table, verdict_cell)

__all__ = ["BENCHMARK_ROWS", "HEADLINE_METRICS", "build_report", "equivalent_damping", "frequency_curves",
           "road_figure"]

#: Metrics of the headline heat map (those a vehicle lacks are left out).
HEADLINE_METRICS = ("rms_accel", "absorbed_power_paper", "wk_rms", "rms_pitch_accel", "rms_roll_accel",
                    "rms_tire_force_ratio", "max_travel")
#: Metrics of the compact ratio tables.
SUMMARY_METRICS = ("rms_accel", "absorbed_power_paper")
#: Rows drawn and tabulated but not ranked as contenders ("who wins") -- e.g. a non-causal optimal bound.
BENCHMARK_ROWS: set[str] = set()

_ALL_METRICS = ("rms_accel", "absorbed_power_paper", "absorbed_power", "wk_rms", "vdv", "rms_pitch_accel",
                "rms_roll_accel", "rms_tire_force_ratio", "max_travel", "damper_energy", "switches_per_s",
                "damping_total_variation")
_FIGURE_TITLES = {"road": "road profile", "body_displacement": "body displacement",
                  "body_acceleration": "body acceleration", "absorbed_power": "running mean absorbed power",
                  "damping": "damping coefficient"}
_METRIC_WORDS = {"rms_accel": "RMS acceleration", "absorbed_power_paper": "absorbed power", "wk_rms": "Wk RMS",
                 "rms_tire_force_ratio": "tyre force", "max_travel": "travel", "rms_pitch_accel": "pitch",
                 "rms_roll_accel": "roll"}
_VEHICLE_WORDS = {"quarter_car": "Quarter car", "six_axle": "6-axle vehicle"}
_FREQUENCIES = np.logspace(-1, np.log10(50.0), 320)  # Hz


def _pct(fraction: float) -> str:
    return f"{fraction * 100:+.1f} %"


def _rel(ours: float, theirs: float) -> str:
    return _pct(ours / theirs - 1.0) if theirs else "-"


def _road_word(outcome: Any) -> str:
    scenario = outcome.scenario
    if scenario.paper_table:
        number = scenario.paper_figures.get("road")
        return f"Figure {number} stand-in" if number else scenario.road_name
    return scenario.road_name.replace("_", " ")


# ----------------------------------------------------------------------------- frequency domain
def equivalent_damping(result: Any) -> np.ndarray:
    """Statistical linearization of a damper: ``c_eq = sum F v / sum v^2`` per corner [N s/m].

    The linear damper that dissipates the same mean power at the same
    deflection rates as the simulated law (least squares fit of the realized
    force ``F`` on ``v_def``); shape (n_corners,).
    """
    plant = result.case.plant
    force = np.asarray(result.force, dtype=float)
    v = np.column_stack([np.asarray(result.outputs[name], dtype=float) for name in plant.corner_signals("v_def")])
    return np.sum(force * v, axis=0) / np.sum(v * v, axis=0)


def _linear_response(plant: Any, c: Any, frequency: np.ndarray) -> np.ndarray:
    from experiments.report_figures import in_phase_response

    model = plant.linear_model(c)
    inputs, outputs = list(model.input_labels), list(model.output_labels)
    cols = [inputs.index(name) for name in plant.road_inputs]
    row = outputs.index(plant.body_acceleration_output)
    return np.abs(in_phase_response(model.A, np.asarray(model.B)[:, cols], np.asarray(model.C)[row],
                                    np.asarray(model.D)[row, cols], frequency))


def _hinf_bound(controller: Any, plant: Any, frequency: np.ndarray) -> np.ndarray | None:
    """The weights' bound on the in-phase road -> body-acceleration response (None if the weights give none)."""
    import yaml

    from experiments.report_figures import weight_bound
    from synthesis.design import design_from_dict

    record = controller.record
    if not record.weights_text or not record.gamma:
        return None
    spec = design_from_dict(yaml.safe_load(record.weights_text), "weights")
    output = plant.body_acceleration_output
    z = [p.weight.build() for p in spec.performance if p.output == output and p.corners is None]
    wheels: dict[str, list[Any]] = {name: [] for name in plant.road_inputs}
    for d in spec.disturbances:
        if d.input in wheels and d.corners is None:
            wheels[d.input].append(d.weight.build())
        elif d.input == "x_r" and d.corners is not None:
            corners = plant.corners if d.corners == "all" else d.corners
            for corner in corners:
                wheels[plant.signal("x_r", corner)].append(d.weight.build())
    if not z or any(not w for w in wheels.values()):
        return None
    return weight_bound(record.gamma, z, list(wheels.values()), frequency)


def frequency_curves(scenario: Any, controllers: Mapping[str, Any], results: Sequence[Any],
                     names: Mapping[str, str], damper: Any, passive_c: float = 5000.0) -> tuple[Any, ...]:
    """Curves of the frequency-domain figure of one vehicle: |T| from an in-phase road to body acceleration.

    * passive (``passive_c``), and the passive damper at ``c_min`` / ``c_max`` (context);
    * every semi-active law that is not linear (PDD, ADD...) as its equivalent
      linear damper (:func:`equivalent_damping` on this scenario's run) -- only
      PDD is drawn, the paper's second-best law;
    * every model-following H-infinity controller (anything with a
      ``closed_loop`` K-P_m loop): the loop's response and its weights' bound
      (:func:`experiments.report_figures.weight_bound`).
    """
    from experiments.report_figures import FrequencyCurve, closed_loop_output, in_phase_response

    plant, f = scenario.plant, _FREQUENCIES
    curves = [FrequencyCurve(f"Passive {passive_c:g} N s/m", f, _linear_response(plant, passive_c, f))]
    by_label = dict(zip(controllers, results))
    if "PDD" in by_label:
        c_eq = equivalent_damping(by_label["PDD"])
        c_arg = float(c_eq[0]) if plant.n_corners == 1 else c_eq
        curves.append(FrequencyCurve(
            f"{names.get('PDD', 'PDD')} as its equivalent linear damper ({np.mean(c_eq) / 1e3:.3g} kN s/m)",
            f, _linear_response(plant, c_arg, f)))
    for label, controller in controllers.items():
        loop = getattr(controller, "closed_loop", None)
        if loop is None or getattr(controller, "sample_time", None) is not None:
            continue
        model_plant = controller.model_plant
        c = controller.nominal_damping
        model = model_plant.linear_model(float(c[0]) if model_plant.n_corners == 1 else c)
        inputs, outputs = list(model.input_labels), list(model.output_labels)
        row = outputs.index(model_plant.body_acceleration_output)
        r_cols = [inputs.index(n) for n in loop.input_labels]
        u_cols = [inputs.index(n) for n in loop.output_labels]
        Dm = np.asarray(model.D)
        C, D = closed_loop_output(np.asarray(model.C)[row], Dm[row, r_cols], Dm[row, u_cols],
                                  np.asarray(loop.C), np.asarray(loop.D), model.nstates)
        response = np.abs(in_phase_response(loop.A, loop.B, C, D, f))
        gamma = controller.record.gamma
        curves.append(FrequencyCurve(f"{names.get(label, label)}: K–P_m loop (unclipped), γ = {gamma:.3g}", f,
                                     response))
        bound = _hinf_bound(controller, model_plant, f)
        if bound is not None:
            curves.append(FrequencyCurve(f"{names.get(label, label)}: bound γ·|W_w⁻¹|/|W_z| of its weights", f,
                                         bound, kind="bound"))
    for c, word in ((damper.c_min, "c_min"), (damper.c_max, "c_max")):
        curves.append(FrequencyCurve(f"passive at {word} = {c:g} N s/m", f, _linear_response(plant, c, f),
                                     kind="context"))
    return tuple(curves)


# ----------------------------------------------------------------------------- time-series figure
def road_figure(result: Any, title: str = ""):
    """Road displacement under the front wheel(s) against time (paper Figures 5 and 9)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 3.2), dpi=120, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    plant = result.case.plant
    corners = list(plant.corners)
    shown = [0] if len(corners) == 1 else [i for i, c in enumerate(corners) if c in ("1L", "1R")]
    for i in shown:
        label = "road" if corners[i] == "" else f"wheel {corners[i]} ({'left' if corners[i].endswith('L') else 'right'})"
        axes.plot(result.t, 1e3 * np.asarray(result.road)[:, i], linewidth=1.0, label=label)
    axes.set(xlabel="time [s]", ylabel="road displacement [mm]", title=title or "Road profile")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize="small")
    return figure


# ----------------------------------------------------------------------------- content
def _bottom_line(outcome: Any, name: Any) -> str:
    """Who wins each summary metric on one road, by how much against passive and PDD (and the paper's)."""
    from experiments.claims import PAPER_TABLES

    m = outcome.metrics
    vehicle = outcome.scenario.design_vehicle
    paper = PAPER_TABLES.get(vehicle) if outcome.scenario.paper_table else None
    parts = []
    for index, metric in enumerate(SUMMARY_METRICS):
        contenders = {k: v[metric] for k, v in m.items()
                      if metric in v and k != "Passive" and k not in BENCHMARK_ROWS}
        if not contenders or "Passive" not in m:
            continue
        best = min(contenders, key=contenders.get)
        text = f"lowest {_METRIC_WORDS.get(metric, metric)}: **{name(best)}**, " \
               f"{contenders[best] / m['Passive'][metric]:.2f}× passive"
        if "PDD" in m and best != "PDD":
            text += f", {_rel(contenders[best], m['PDD'][metric])} vs PDD"
        if paper and best in paper:
            versus = f", {_rel(paper[best][index], paper['PDD'][index])}" if best != "PDD" and "PDD" in paper else ""
            text += f" (paper: {paper[best][index] / paper['Passive'][index]:.2f}×{versus})"
        parts.append(text)
    return f"**{_VEHICLE_WORDS.get(outcome.scenario.vehicle, outcome.scenario.vehicle)}, {_road_word(outcome)}**: " \
           + "; ".join(parts) + "."


def _verdict_summary(outcomes: Sequence[Any], vehicle: str,
                     name: Callable[[str], str] = lambda label: label) -> VerdictItem | None:
    from experiments.claims import DIRECTION_ONLY, DOES_NOT_HOLD, HOLDS

    own = [o for o in outcomes if o.scenario.vehicle == vehicle and o.scenario.paper_table]
    if not own:
        return None
    verdicts = own[0].verdicts
    counts = {v: sum(1 for x in verdicts if x.verdict == v) for v in (HOLDS, DIRECTION_ONLY, DOES_NOT_HOLD)}
    n = len(verdicts)
    tone = "good" if counts[HOLDS] == n else "bad" if counts[HOLDS] == 0 else "mixed"
    return VerdictItem(f"{counts[HOLDS]} of {n} hold", (
        f"the paper's {_VEHICLE_WORDS.get(vehicle, vehicle).lower()} claims on the {_road_word(own[0])}: "
        f"✔ {counts[HOLDS]} hold, ◐ {counts[DIRECTION_ONLY]} in direction only, ✘ {counts[DOES_NOT_HOLD]} "
        "do not hold" + _tuned_counts(own[0], name)), tone)


def _tuned_counts(outcome: Any, name: Callable[[str], str]) -> str:
    """"; with a tuned H-inf in its place: <design> k of n, ..." for the tuned designs simulated, else ""."""
    from experiments.claims import HOLDS

    parts = [f"{name(label)} {sum(1 for v in verdicts if v.verdict == HOLDS)} of {len(verdicts)}"
             for label, verdicts in outcome.tuned_verdicts.items() if verdicts]
    return f"; with a tuned H∞ in its place: {', '.join(parts)}" if parts else ""


def build_report(output: Any) -> Report:
    """The report of a :class:`experiments.reproduce.ReproduceOutput` (figures rendered here)."""
    from experiments.metrics import METRIC_UNITS
    from experiments.report_figures import frequency_figure, headline_figure
    from experiments.claims import CLAIMS, CONTROLLER_DISPLAY, PAPER_TABLES
    from plants import (PAPER_PITCH_INERTIA, PAPER_PITCH_INERTIA_BAND, PAPER_ROLL_INERTIA,
                        PAPER_ROLL_INERTIA_BAND)

    CONTROLLER_DISPLAY = {**CONTROLLER_DISPLAY, **getattr(output, "labels", {})}  # every simulated label
    name = lambda label: CONTROLLER_DISPLAY.get(label, label)  # noqa: E731
    settings, timings = output.settings, output.timings
    outcomes = list(output.outcomes)
    main = [o for o in outcomes if o.scenario.vehicle == o.scenario.design_vehicle]
    vehicles = list(dict.fromkeys(o.scenario.vehicle for o in main))
    n_runs = len(output.results.runs)
    quick = " **Quick mode** (`--quick`): short roads and a coarse step, a smoke test whose numbers are not " \
            "comparable with the paper's 5 s runs." if settings.quick else ""
    report = Report(
        "Semi-active suspension control: reproducing Ghasemalizadeh et al.",
        intro=f"`{output.config['command']}`, {output.results.created}: {n_runs} simulations of "
              f"{settings.duration:g} s in {timings['total_before_report']:.0f} s.{quick}")

    # -- first screen: the bottom line and the headline figures
    items: list[Any] = [_bottom_line(o, name) for o in main]
    for vehicle in vehicles:
        summary = _verdict_summary(outcomes, vehicle, name)
        if summary is not None:
            items.append(summary)
    report.callout("Bottom line", items)
    headline = report.section("Every controller against passive")
    headline.paragraph(
        "Each cell is a metric divided by the passive damper's on the same road (lower is better; green better, "
        "red worse; the best of each column boxed). Under it, the paper's own ratio where its Tables 1 and 2 give "
        "one. The roads are stand-ins for the paper's drawn roads, so ratios compare, absolute values do not.")
    for vehicle in vehicles:
        own = [o for o in main if o.scenario.vehicle == vehicle]
        data = {o.scenario.road_name: o.metrics for o in own}
        paper = {}
        for o in own:
            table = PAPER_TABLES.get(o.scenario.design_vehicle) if o.scenario.paper_table else None
            if table:
                paper[o.scenario.road_name] = {
                    label: {"rms_accel": v[0] / table["Passive"][0], "absorbed_power_paper": v[1] / table["Passive"][1]}
                    for label, v in table.items()}
        figure = headline_figure(
            data, HEADLINE_METRICS, reference="Passive", names=CONTROLLER_DISPLAY, paper=paper,
            road_titles={o.scenario.road_name: _road_word(o) for o in own},
            title=f"{_VEHICLE_WORDS.get(vehicle, vehicle)}: every controller ÷ passive "
                  "(lower is better, best boxed)")
        headline.figure(figure, f"headline__{vehicle}",
                        f"{_VEHICLE_WORDS.get(vehicle, vehicle)}: metrics ÷ passive per road; "
                        "`absorbed power` is the paper's (last 0.5 s of the running mean).")

    # -- compact ratios
    ratios = report.section("Ratios to passive and to PDD")
    ratios.paragraph("RMS acceleration and absorbed power of every controller divided by passive and by PDD on "
                     "each road (✔ better than that reference, ✘ worse, • within 0.5 %; bold: best of the column).")
    for vehicle in vehicles:
        own = [o for o in main if o.scenario.vehicle == vehicle]
        ratios.add(ratio_table({_road_word(o): o.metrics for o in own}, SUMMARY_METRICS, ("Passive", "PDD"),
                               names=CONTROLLER_DISPLAY, metric_names=_METRIC_WORDS,
                               caption=_VEHICLE_WORDS.get(vehicle, vehicle)))

    # -- frequency domain
    with_curves = [o for o in main if getattr(o, "frequency", ())]
    if with_curves:
        freq = report.section("Frequency response: road to body acceleration")
        freq.paragraph(
            "|T(j2πf)| from the road height, the same at every wheel (heave input), to the body (CG) acceleration, "
            "of the linear loops behind the laws: the passive damper; PDD replaced by its equivalent linear damper "
            "(c_eq = E[F v]/E[v²], the least-squares fit of its simulated force on the deflection rate); the "
            "H∞ controller with its model P_m (the loop the model-following scheme runs, before the damper clips "
            "its force), and dashed the bound its weights and certified γ put on this curve (γ·|W_w⁻¹|/|W_z|, "
            "like MATLAB's `sigma` against the inverted weights). Dotted: passive at c_min and c_max. The "
            "semi-active laws are nonlinear, so this explains the designs; the simulated metrics above judge them.")
        for o in with_curves:
            unit = "(m/s²)/m"
            figure = frequency_figure(o.frequency, ylabel=f"|{o.scenario.plant.body_acceleration_output} / road| "
                                                          f"[{unit}]",
                                      title=f"{_VEHICLE_WORDS.get(o.scenario.vehicle, o.scenario.vehicle)}: "
                                            "in-phase road → body acceleration",
                                      bands=((4.0, 8.0, "4–8 Hz (most sensitive, ISO 2631)"),))
            freq.figure(figure, f"frequency__{o.scenario.vehicle}",
                        f"{_VEHICLE_WORDS.get(o.scenario.vehicle, o.scenario.vehicle)}: road → body acceleration; "
                        f"PDD's equivalent damper fitted on the {_road_word(o)}.")

    # -- claims
    claims = report.section("The paper's claims, checked")
    claims.paragraph("An improvement claim ✔ **holds** if the measured improvement is at least the claimed one "
                     "(less half a percentage point, the text's rounding), ◐ holds in **direction only** if H∞ is "
                     "better but by less, and ✘ **does not hold** otherwise. Rankings hold only if the inequalities "
                     "hold strictly.")
    for vehicle in vehicles:
        own = [o for o in outcomes if o.scenario.vehicle == vehicle]
        header = ("claim", "paper says", *(_road_word(o) for o in own))
        rows = []
        for claim in (c for c in CLAIMS if c.vehicle == vehicle):
            cells = []
            for o in own:
                verdict = next((v for v in o.verdicts if v.claim.key == claim.key), None)
                cells.append(verdict_cell(verdict.verdict, verdict.explanation) if verdict else Cell("-"))
            rows.append((claim.key, f"{claim.statement} ({claim.source})", *cells))
        claims.table(header, rows, caption=f"{_VEHICLE_WORDS.get(vehicle, vehicle)}: verdicts on every road")
        # one table per tuned design (the paper's scheme first, shown; the direct-scheme ones folded)
        tuned_labels = list(dict.fromkeys(label for o in own for label in o.tuned_verdicts))
        for index, tuned in enumerate(tuned_labels):
            rows = []
            for claim in (c for c in CLAIMS if c.vehicle == vehicle):
                cells = []
                for o in own:
                    verdict = next((v for v in o.tuned_verdicts.get(tuned, ()) if v.claim.key == claim.key), None)
                    cells.append(verdict_cell(verdict.verdict, verdict.explanation) if verdict else Cell("-"))
                rows.append((claim.key, f"{claim.statement} ({claim.source})", *cells))
            caption = (f"{_VEHICLE_WORDS.get(vehicle, vehicle)}: the same claims with {name(tuned)} in the place "
                       "of H∞ (shipped weights)")
            holder = claims if index == 0 else claims.details(caption)
            holder.table(header, rows, caption=caption)
    band = [o for o in outcomes if o.scenario.vehicle != o.scenario.design_vehicle]
    if band:
        nominal = next((o for o in outcomes if o.scenario.vehicle == "six_axle" and o.scenario.paper_table), None)
        changes = []
        for o in band:
            for verdict in o.verdicts:
                reference = next((v for v in nominal.verdicts if v.claim.key == verdict.claim.key), None) \
                    if nominal else None
                if reference is not None and reference.verdict != verdict.verdict:
                    changes.append((verdict.verdict, f"{o.scenario.vehicle}: `{verdict.claim.key}` "
                                                     f"(at the nominal inertias: {reference.verdict}): "
                                                     f"{verdict.explanation}"))
        claims.paragraph("Inertia sensitivity (6-axle, Figure 9 stand-in, pitch/roll inertia at the ends of the band "
                         f"{PAPER_PITCH_INERTIA_BAND[0]:.3g}-{PAPER_PITCH_INERTIA_BAND[1]:.3g} / "
                         f"{PAPER_ROLL_INERTIA_BAND[0]:.3g}-{PAPER_ROLL_INERTIA_BAND[1]:.3g} kg m²): "
                         + ("no verdict changes." if not changes else f"{len(changes)} verdict(s) change:"))
        if changes:
            claims.verdicts(changes)

    # -- classical baselines, information structure, claims against the best causal law (issue 14)
    from experiments.baselines import add_report_sections

    add_report_sections(report, output)

    # -- the paper's tables, with the time-series figures of their scenarios
    scenarios = report.section("Scenarios: the paper's tables and the time series")
    for outcome in main:
        scenario = outcome.scenario
        m = outcome.metrics
        if scenario.paper_table:
            section = scenarios.section(f"{scenario.paper_table} analog: {scenario.description}")
            table = PAPER_TABLES[scenario.design_vehicle]
            rows = []
            for label in table:
                if label not in m:
                    continue
                rms_paper, ap_paper = table[label]
                rms, ap = m[label]["rms_accel"], m[label]["absorbed_power_paper"]
                rows.append((name(label), format_number(rms_paper), format_number(rms), _rel(rms, rms_paper),
                             f"{rms_paper / table['Passive'][0]:.3f}", f"{rms / m['Passive']['rms_accel']:.3f}",
                             format_number(ap_paper), format_number(ap), _rel(ap, ap_paper),
                             f"{ap_paper / table['Passive'][1]:.3f}",
                             f"{ap / m['Passive']['absorbed_power_paper']:.3f}"))
            section.table(("method", "paper", "here", "here vs paper", "÷ passive, paper", "÷ passive, here",
                           "paper", "here", "here vs paper", "÷ passive, paper", "÷ passive, here"), rows,
                          groups=(("", 1), ("RMS acceleration [m/s²]", 5), ("absorbed power [W]", 5)),
                          caption="Absorbed power as in the paper: mean of the running mean AP(t) over the last "
                                  "0.5 s (`absorbed_power_paper`). The ratios to passive remove the road's overall "
                                  "scale.")
            holder = section
        else:
            section = scenarios.section(f"{scenario.description}")
            section.add(ratio_table({_road_word(outcome): m}, SUMMARY_METRICS, ("Passive", "PDD"),
                                    names=CONTROLLER_DISPLAY, metric_names=_METRIC_WORDS))
            holder = section.details("Time-series figures")
        for figure_name, path in outcome.figures.items():
            if path not in output.files:
                continue
            number = scenario.paper_figures.get(figure_name)
            analog = f" (analog of the paper's Figure {number})" if number else ""
            holder.image(path, f"{scenario.vehicle} on {scenario.road_name}: "
                               f"{_FIGURE_TITLES.get(figure_name, figure_name)}{analog}", output.files[path])

    # -- all metrics (folded)
    every = report.section("All metrics")
    units = ", ".join(f"{k} [{METRIC_UNITS[k]}]" for k in _ALL_METRICS)
    every.paragraph(f"Units: {units}; `saturated` is the fraction of samples with the realized coefficient at c_min "
                    "or c_max. Definitions: `experiments/metrics.py`. Coloured: better (✔) or worse (✘) than "
                    "passive by more than 0.5 %.")
    for outcome in outcomes:
        present = [k for k in _ALL_METRICS if any(k in v for v in outcome.metrics.values())]
        folded = every.details(outcome.scenario.description)
        folded.add(*split_table(metric_table(outcome.metrics, present, reference="Passive", names=CONTROLLER_DISPLAY,
                                             extra={label: (format_number(outcome.saturation.get(label), 3),)
                                                    for label in outcome.metrics},
                                             extra_header=("saturated",)), max_columns=8))

    # -- controllers (fields as rows, so the table stays narrow)
    certificates = report.section("H∞ controllers and their certificates")
    fields = ("weights", "sha256", "structure", "order of P", "order of K", "γ", "γ_opt", "certified ‖T_zw‖∞",
              "certified", "stability margin [1/s]", "fastest pole [rad/s]", "K–P_m loop margin [1/s]",
              "K–P_m fastest [rad/s]", "c_nom [N s/m]", "obtained")
    columns = []
    for vehicle, info in output.controllers.items():
        s = info.summary
        columns.append((info.weights_path.split("/")[-1], info.weights_sha256[:16] + "…",
                        s.get("structure", "-"), format_number(s.get("generalized_plant_order")),
                        format_number(s.get("controller_order")), format_number(s.get("gamma")),
                        format_number(s.get("gamma_opt")), format_number(s.get("certified_norm")),
                        verdict_cell("yes" if s.get("certified") else "no"),
                        format_number(s.get("stability_margin"), 3), format_number(s.get("fastest_pole"), 3),
                        format_number(info.model_loop_margin, 3), format_number(info.model_loop_fastest, 3),
                        format_number(info.c_nom[0]) if len(set(info.c_nom)) == 1
                        else ", ".join(map(format_number, info.c_nom)),
                        f"{'cache hit' if info.cache_hit else 'synthesized'} ({info.seconds:.1f} s)"))
    certificates.table(("", *output.controllers), [(f, *(c[i] for c in columns)) for i, f in enumerate(fields)],
                       caption="γ: level K is certified to; certified norm: closed-loop H∞ norm of lft(P, K) computed "
                               "independently of the LMI (slycot AB13DD and a Hamiltonian bisection); stability "
                               "margin: -max Re of the poles of lft(P, K) (includes the weights' poles); K–P_m loop: "
                               "the loop the model-following scheme actually runs (design model with c_nom, no "
                               "weights).")
    certificates.bullets(f"{v}: {i.summary.get('certificate', '')}" for v, i in output.controllers.items())

    # -- assumptions
    assumptions = report.section("Assumptions")
    road_items = []
    for outcome in outcomes:
        road = outcome.scenario.road
        features = getattr(road, "features", None)
        parts = ", ".join(getattr(f, "name", type(f).__name__) for f in features) if features else \
            getattr(road, "name", "")
        road_items.append(f"{outcome.scenario.vehicle} / {outcome.scenario.road_name}: {type(road).__name__} "
                          f"({parts}), {road.speed:g} m/s.")
    assumptions.bullets((
        "**Stand-in roads.** The paper's Figure 5 and 9 roads are only drawn; `plants.roads.paper_figure5_road` "
        "and `paper_figure9_road` are documented stand-ins (bumps, a pothole, steps and a light ISO 8608 random "
        "component, heights scaled so that the passive car has RMS accelerations of the order of the paper's). "
        "The ISO 8608 class C roads (20 m/s, seeded) are beyond the paper.",
        *road_items,
        f"**6-axle inertias.** The paper gives neither: pitch {PAPER_PITCH_INERTIA:.3g} kg m² and roll "
        f"{PAPER_ROLL_INERTIA:.3g} kg m² (scaled truck radii of gyration, `plants.multi_axle`), with the "
        f"sensitivity band pitch {PAPER_PITCH_INERTIA_BAND[0]:.3g}-{PAPER_PITCH_INERTIA_BAND[1]:.3g}, roll "
        f"{PAPER_ROLL_INERTIA_BAND[0]:.3g}-{PAPER_ROLL_INERTIA_BAND[1]:.3g} kg m², simulated at both ends "
        "(the H∞ controller and its model P_m keep the nominal inertias there).",
        "**PDD correction.** The paper's eq. (6) is misprinted (its first two cases cover every state); the law "
        "used is Morselli & Zanasi's: c_min if k_s x v + c_min v² ≥ 0, c_max if k_s x v + c_max v² ≤ 0, "
        "(c_min + c_max)/2 if v = 0 ≠ x, else -k_s x / v (`controllers/pdd.py`).",
        "**ADD algebraic loop.** ẍ_s depends on the coefficient being chosen; as a real ECU, ADD uses the "
        "acceleration measured at the sample instant, produced by the coefficient of the previous sample "
        f"(controller period {settings.controller_dt:g} s).",
        "**H∞ scheme.** Paper Figure 4: K runs in closed loop with an unconstrained copy P_m of the design model "
        "(`linear_model(c_nom)`) driven by the same road; its force u is realized by the damper as "
        "c = clip(c_nom + u / v_def, c_min, c_max) with a 1e-3 m/s guard on v_def. The scheme needs the road "
        "under the wheels, which a car does not measure (a simulation idealization or a road estimator). "
        "K is continuous (integrated with the plant), its output sampled every controller period. One "
        "controller drives all 12 corners of the 6-axle vehicle. \"H∞ direct (clipped)\" feeds K from the real "
        "plant's (noise-free) deflection and deflection-rate measurements instead, the scheme the paper warns "
        "about; it is shown for comparison, the claims are about the model-following H∞.",
        "**Damper and time.** Ideal damper (no lag), 2000-40 000 N s/m, passive 5000 N s/m; integration step "
        f"{settings.dt:g} s; controllers sampled at {1 / settings.controller_dt:g} Hz with zero-order hold.",
        "**Absorbed power.** Body (CG heave) acceleration through the absorbed-power filter "
        "H(s) = 14.5 s (s + 44) / ((s + 63)(s² + 24 s + 750)) on ft/s², p = y² [W]. `absorbed_power_paper` "
        "is the paper's number (mean over the last 0.5 s of the running mean); `absorbed_power` is the plain "
        "time mean.",
        "**Weights.** The H∞ weights are the shipped files below; their comments record what was tuned, "
        "against which simulated results, and why the final values were kept.",
    ))
    for vehicle, info in output.controllers.items():
        if info.weights_text:  # the text the controller was made from (its SHA-256 is the cache key)
            assumptions.details(f"Weights file of {vehicle}: {info.weights_path.split('/')[-1]} "
                                f"(sha256 {info.weights_sha256[:16]}…)").code(info.weights_text)

    # -- reproducibility
    again = report.section("Reproducibility")
    again.paragraph(
        f"Wall time {timings['total_before_report']:.1f} s on {output.config['machine']['cpus']} CPU(s) before "
        f"writing the report: H∞ controllers {timings['controllers']:.1f} s ("
        + ", ".join(f"{v}: {'cache hit' if i.cache_hit else 'synthesized'} {i.seconds:.1f} s"
                    for v, i in output.controllers.items())
        + f"), simulations {timings['simulations']:.1f} s, figures {timings['figures']:.1f} s; integration step "
          f"{settings.dt:g} s, controllers sampled every {settings.controller_dt:g} s, {settings.engine} engine.")
    again.paragraph("The controller cache is keyed by the SHA-256 of each weights file: "
                    "`$SEMIACTIVE_CACHE_DIR/controllers` if that variable is set, else "
                    "`~/.cache/semiactive/controllers`; `--cache-dir DIR` overrides it and `--no-cache` synthesizes "
                    "afresh without reading or writing it. `results.json` holds every metric of every run (the "
                    "schema of `semiactive run`); `config.json` the resolved configuration, versions and timings.")
    folded = again.details("Package versions and settings")
    folded.table(("package", "version"), tuple((k, v) for k, v in output.results.versions.items()))
    folded.code(json.dumps(output.config["settings"], indent=2))
    return report
