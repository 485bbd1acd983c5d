"""What a study writes: tables, results.json, distribution plots and the report, as file contents.

Files (relative path -> bytes, written together by the caller):

* ``cases.csv``: one row per case (scenario columns, controller, metrics);
  also ``cases.parquet`` with ``parquet=True`` (:func:`parquet_table`, pyarrow).
* ``summary.csv``: mean, std and quantiles per metric and controller.
* ``comparisons.csv``: P(controller beats other) per metric with the 95 %
  Wilson interval (:mod:`experiments.montecarlo.analysis`).
* ``results.json``: the schema of ``run`` / ``sweep``
  (:mod:`experiments.results`), one run per case, the scenario's draws as
  ``parameters``.
* ``plots/<metric>.png``: violin and box plot per controller.
* ``report.md`` / ``report.html`` (:class:`experiments.report.Report`: the bottom line first).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from experiments.metrics import METRIC_UNITS
from experiments.montecarlo import analysis
from experiments.montecarlo.study import StudyConfig
from experiments.report import Report, format_number
from experiments.results import RunRecord, make_results, results_json

PLOTS_FOLDER = "plots"


def _csv(rows: list[dict[str, Any]]) -> bytes:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return buffer.getvalue().encode()


#: Text and integer columns of the per-case table (every other column is float64).
_TEXT_COLUMNS = ("controller", "iso_class")
_INTEGER_COLUMNS = ("scenario", "road_seed", "noise_seed")


def require_pyarrow() -> None:
    """ValueError (what to install) if pyarrow, needed for the Parquet table, is missing."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise ValueError("parquet: writing cases.parquet needs pyarrow (pip install 'semiactive[parquet]' or "
                         "pip install pyarrow); the same table is always written as cases.csv") from None


def parquet_table(rows: list[dict[str, Any]]) -> bytes:
    """The per-case table as Parquet bytes: the columns of ``cases.csv`` in its order, typed (string for
    ``controller`` / ``iso_class``, int64 for ``scenario`` / ``road_seed`` / ``noise_seed``, float64 else)."""
    require_pyarrow()
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields, columns = [], []
    for name in rows[0]:
        values = [row[name] for row in rows]
        kind = pa.string() if name in _TEXT_COLUMNS else pa.int64() if name in _INTEGER_COLUMNS else pa.float64()
        fields.append(pa.field(name, kind))
        columns.append(pa.array(values, type=kind))
    table = pa.Table.from_arrays(columns, schema=pa.schema(fields))
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    return buffer.getvalue()


def distribution_figure(rows: list[dict[str, Any]], metric: str) -> Figure:
    """Violin (distribution) with a box (quartiles, 1.5 IQR whiskers) per controller for one metric."""
    values = analysis.by_controller(rows, metric)
    labels = list(values)
    figure = Figure(figsize=(1.3 * len(labels) + 2.5, 3.6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    data = [values[label] for label in labels]
    positions = np.arange(1, len(labels) + 1)
    if all(np.ptp(d) > 0 for d in data):
        axes.violinplot(data, positions=positions, showextrema=False)
    axes.boxplot(data, positions=positions, widths=0.25, showfliers=True)
    axes.set_xticks(positions, labels, rotation=20)
    axes.set_ylabel(f"{metric} [{METRIC_UNITS.get(metric, '')}]")
    axes.set_title(f"{metric}: {data[0].size} scenarios per controller")
    axes.grid(True, axis="y", alpha=0.3)
    return figure


def _png(figure: Figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return buffer.getvalue()


def build_files(study: StudyConfig, rows: list[dict[str, Any]], *, timing: Mapping[str, Any],
                parquet: bool = False) -> dict[str, bytes]:
    """Every output file of a finished study (``parquet``: ``cases.parquet`` too)."""
    metrics = analysis.metric_names(rows)
    summary = analysis.summary(rows)
    comparisons = analysis.comparisons(rows)
    files: dict[str, bytes] = {"cases.csv": _csv(rows), "summary.csv": _csv(summary)}
    if parquet:
        files["cases.parquet"] = parquet_table(rows)
    files["comparisons.csv"] = _csv([{"metric": c.metric, "controller": c.controller, "other": c.other,
                                      "p_beats": c.probability, "ci95_low": c.low, "ci95_high": c.high,
                                      "scenarios": c.scenarios} for c in comparisons])
    vehicle = study.vehicle.name
    runs = [RunRecord(vehicle=vehicle, controller=row["controller"], road=f"scenario{row['scenario']}",
                      metrics={m: row[m] for m in metrics},
                      parameters={k: v for k, v in row.items() if k not in metrics and k != "controller"})
            for row in rows]
    config = {**study.model_dump(mode="json"), "timing": dict(timing)}
    files["results.json"] = results_json(make_results(study.name, runs, config)).encode()
    files.update(_report(study, rows, summary, comparisons, metrics, timing).files())
    return files


def _report(study: StudyConfig, rows: list[dict[str, Any]], summary: list[dict[str, Any]],
            comparisons: list[analysis.Comparison], metrics: list[str], timing: Mapping[str, Any]) -> Report:
    n_scenarios = len({row["scenario"] for row in rows})
    labels = [c.label for c in study.controllers]
    variants = ", ".join(f"{name} ({d.distribution})" for name, d in study.variants.items()) or "none (nominal vehicle)"
    report = Report(f"Monte-Carlo study {study.name}",
                    intro=f"{len(labels)} controllers x {n_scenarios} scenarios = {len(rows)} cases of "
                          f"{study.simulation.duration:g} s ({study.vehicle.kind}); wall time "
                          f"{timing.get('wall_seconds', float('nan')):.1f} s ({timing.get('scheduler', 'serial')}).")
    medians = {(s["metric"], s["controller"]): s["median"] for s in summary}
    cells = {(c.metric, c.controller, c.other): c for c in comparisons}
    bottom = []
    for metric in ("rms_accel", "absorbed_power", "rms_tire_force_ratio"):
        if metric not in metrics or len(labels) < 2:
            continue
        ranked = sorted(labels, key=lambda label: medians[metric, label])
        best, second = ranked[0], ranked[1]
        c = cells[metric, best, second]
        bottom.append(f"{metric}: {best} has the lowest median ({format_number(medians[metric, best])} vs "
                      f"{format_number(medians[metric, second])} for {second}) and beats {second} in "
                      f"{c.probability:.0%} of the scenarios (95 % CI {c.low:.0%}-{c.high:.0%}).")
    if bottom:
        report.callout("Bottom line", bottom)
    report.paragraph(f"Every controller runs on the same scenarios (common random numbers): ISO 8608 road class "
                     f"{study.roads.iso_class.distribution}, speed {study.roads.speed.distribution}, road seeds "
                     f"from seed {study.roads.seed}; vehicle variants: {variants}. The controllers are built for "
                     f"the nominal vehicle and keep its constants.")
    distributions = report.section("Distributions")
    distributions.table(("controller", *metrics),
                        [(label, *(format_number(medians[m, label]) for m in metrics)) for label in labels],
                        caption="Median of every metric over the scenarios (units: experiments.metrics).")
    for metric in metrics:
        distributions.image(f"{PLOTS_FOLDER}/{metric}.png", f"{metric} per controller (violin and box)",
                            _png(distribution_figure(rows, metric)))
    beats = report.section("Which controller beats which")
    beats.paragraph("P(row beats column): share of scenarios in which the row controller's value is lower (ties "
                    "count 1/2), with its 95 % Wilson interval. damper_energy has no better direction and is not "
                    "compared.")
    for metric in (m for m in analysis.COMPARED_METRICS if m in metrics):
        table_rows = [(a, *("-" if a == b else f"{cells[metric, a, b].probability:.2f} "
                            f"[{cells[metric, a, b].low:.2f}, {cells[metric, a, b].high:.2f}]" for b in labels))
                      for a in labels]
        target = beats if metric in ("rms_accel", "absorbed_power") else beats.details(f"P(beats) on {metric}")
        target.table(("beats ->", *labels), table_rows, caption=metric)
    every = report.details("Mean, std and quantiles of every metric")
    every.table(("metric", "controller", "mean", "std", "p05", "median", "p95"),
                [(s["metric"], s["controller"], format_number(s["mean"]), format_number(s["std"], 3),
                  format_number(s["p05"]), format_number(s["median"]), format_number(s["p95"])) for s in summary])
    return report
