"""``semiactive run EXPERIMENT.yaml -o DIR``: simulate every vehicle x road x controller.

Writes ``DIR/results.json`` (:mod:`experiments.results`) and, unless
``--no-plots``, ``DIR/plots/<vehicle>__<road>__<figure>.png`` for the four
comparison figures of :mod:`experiments.plots`.

Nothing is written unless everything succeeded: the YAML is validated and
every plant, road and controller built before the first simulation; the
files are rendered in memory and written at the end -- into a temporary
folder renamed to ``DIR`` when ``DIR`` does not exist yet.

Rerunning into an existing ``DIR``: ``run`` owns ``DIR/results.json`` and
``DIR/plots/``. The whole folder switches from the old generation to the new
one in one step (:func:`experiments.output_folder.write_output_folder`), so
no plot of an earlier experiment is ever next to results that do not
describe it, even after a kill; other files in ``DIR`` are kept. Because of that,
an existing non-empty ``DIR`` must hold a ``results.json`` written by
semiactive (an earlier output folder): any other non-empty folder is refused
before anything runs, unless ``--force``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from experiments.config import BuiltExperiment, ExperimentConfig, build_experiment, load_experiment
from experiments.metrics import ride_metrics
from experiments.output_folder import check_output_location, write_output_folder
from experiments.plausibility import run_flags
from experiments.results import RESULTS_FILENAME, ExperimentResults, RunRecord, make_results, read_results, results_json

#: Metrics printed in the summary table (all are in results.json).
SUMMARY_METRICS = ("rms_accel", "absorbed_power_paper", "wk_rms", "rms_tire_force_ratio", "max_travel",
                   "switches_per_s")

#: Folder of the plots inside the output folder.
PLOTS_FOLDER = "plots"


@dataclass(frozen=True)
class ExperimentOutput:
    """Everything ``run`` produces, in memory, before it is written.

    Attributes
    ----------
    results : ExperimentResults
        The results.json contents.
    files : Mapping[str, bytes]
        Relative path inside the output folder -> contents (results.json and
        the PNG plots).
    elapsed : float
        Wall-clock time of the simulations and metrics [s].
    """

    results: ExperimentResults
    files: Mapping[str, bytes]
    elapsed: float


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "run",
        help="simulate an experiment YAML (every vehicle x road x controller) and write results.json and plots",
        description="Simulate every vehicle x road x controller of an experiment YAML file; write "
                    "DIR/results.json (ride metrics of every run) and comparison plots. Nothing is written "
                    "if the file is invalid or a run fails.",
    )
    parser.add_argument("experiment", type=Path, help="experiment YAML file (see experiments/configs/)")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                        help="output folder: created if absent; an existing one must be empty or an earlier "
                             "output folder (holding a semiactive results.json), whose results.json and plots/ "
                             "are replaced")
    parser.add_argument("--force", action="store_true",
                        help="write into an existing non-empty DIR without a semiactive results.json (its "
                             "results.json and plots/ are replaced, other files kept)")
    parser.add_argument("--engine", choices=("casadi", "numpy"), default=None,
                        help="override simulation.engine of the experiment")
    parser.add_argument("--jit", action="store_true",
                        help="casadi engine: compile the simulation to C (worth it for large experiments)")
    parser.add_argument("--threads", type=int, default=1, metavar="N",
                        help="casadi engine: threads evaluating a batch (default 1)")
    parser.add_argument("--no-cache", action="store_true",
                        help="synthesize hinf controllers given by a weights file afresh; do not read or write "
                             "the controller cache")
    parser.add_argument("--cache-dir", type=Path, default=None, metavar="DIR",
                        help="controller cache folder (default $SEMIACTIVE_CACHE_DIR/controllers or "
                             "~/.cache/semiactive/controllers)")
    parser.add_argument("--no-plots", action="store_true",
                        help="write results.json only (an earlier DIR/plots/ is removed: it would not match)")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    parser.set_defaults(func=main)
    return parser


def main(args: argparse.Namespace) -> int:
    output = check_output_location(args.output)
    check_output_folder(output, force=args.force)
    config = load_experiment(args.experiment)
    if args.engine is not None:
        config = config.model_copy(update={"simulation": config.simulation.model_copy(
            update={"engine": args.engine})})
    if args.threads < 1:
        raise ValueError(f"--threads must be >= 1, got {args.threads}")
    if config.simulation.engine != "casadi" and (args.jit or args.threads != 1):
        raise ValueError("--jit and --threads apply to the casadi engine only "
                         f"(the experiment uses engine {config.simulation.engine!r})")
    from experiments.cache import ControllerCache

    log = (lambda message: None) if args.quiet else (lambda message: print(message, file=sys.stderr))
    built = build_experiment(config, cache=ControllerCache(args.cache_dir, enabled=not args.no_cache), log=log)
    options: dict[str, object] = {}
    if args.jit:
        options["jit"] = True
    if args.threads != 1:
        options["threads"] = args.threads
    produced = run_experiment(built, plots=not args.no_plots, log=log, simulate_options=options)
    write_output(output, produced.files, replace_folders=(PLOTS_FOLDER,))
    for flag in produced.results.warnings:  # also in results.json
        print(f"semiactive: warning: {flag}", file=sys.stderr)
    if not args.quiet:
        print(summary_table(produced.results))
        print(f"{len(produced.results.runs)} runs in {produced.elapsed:.1f} s; wrote {output / RESULTS_FILENAME}"
              + ("" if args.no_plots else f" and {len(produced.files) - 1} plots in {output / PLOTS_FOLDER}"))
    return 0


def run_experiment(built: BuiltExperiment, *, plots: bool = True, log: Callable[[str], None] | None = None,
                   simulate_options: Mapping[str, object] | None = None) -> ExperimentOutput:
    """Simulate every vehicle x road x controller and compute metrics (and plots) in memory.

    The controllers of one vehicle on one road are simulated as one batch
    (``experiments.harness.simulate``); their time histories are dropped once
    the metrics and figures of the batch are computed, so memory does not
    grow with the number of roads and vehicles.

    Parameters
    ----------
    built : BuiltExperiment
        From :func:`experiments.config.build_experiment`.
    plots : bool
        Render the comparison figures (PNG bytes in ``files``).
    log : callable or None
        Receives one progress line per batch.
    simulate_options : mapping or None
        Extra keyword arguments of ``experiments.harness.simulate`` (``jit``,
        ``threads`` for the casadi engine).

    Raises
    ------
    ValueError
        A case the harness rejects, or a result whose metrics cannot be
        computed (e.g. a diverged simulation), naming the run.
    """
    from experiments.harness import SimulationCase, simulate
    from experiments.plots import LabeledResult, comparison_figures, png_bytes

    config: ExperimentConfig = built.config
    simulation = config.simulation
    runs: list[RunRecord] = []
    flags: list[str] = list(built.warnings)
    files: dict[str, bytes] = {}
    start = time.perf_counter()
    for vehicle in built.vehicles:
        for road in built.roads:
            entries = [built.controller(vehicle.name, c.label) for c in config.controllers]
            cases = []
            for entry in entries:
                try:
                    cases.append(SimulationCase(
                        plant=vehicle.plant, damper=vehicle.damper, controller=entry.controller, road=road.road,
                        duration=simulation.duration, dt=simulation.dt, controller_dt=simulation.controller_dt,
                        name=f"{vehicle.name}/{road.name}/{entry.label}"))
                except ValueError as error:
                    raise ValueError(f"run {vehicle.name}/{road.name}/{entry.label}: {error}") from None
            if log is not None:
                log(f"simulating {vehicle.name} on {road.name}: {len(cases)} controllers "
                    f"({simulation.engine} engine)")
            results = simulate(cases, engine=simulation.engine,
                               **{"jit": simulation.jit, **dict(simulate_options or {})})
            for entry, result in zip(entries, results, strict=True):
                try:
                    metrics = ride_metrics(result)
                except ValueError as error:
                    raise ValueError(f"run {vehicle.name}/{road.name}/{entry.label}: {error}") from None
                runs.append(RunRecord(vehicle=vehicle.name, controller=entry.label, road=road.name,
                                      metrics=metrics))
                flags += run_flags(runs[-1])  # experiments.plausibility
            if plots:
                labeled = [LabeledResult(entry.label, result) for entry, result in zip(entries, results)]
                figures = comparison_figures(labeled, title=f"{vehicle.name} on {road.name}")
                for figure_name, figure in figures.items():
                    files[f"{PLOTS_FOLDER}/{vehicle.name}__{road.name}__{figure_name}.png"] = png_bytes(figure)
            del results
    elapsed = time.perf_counter() - start
    results = make_results(config.name, runs, config.model_dump(mode="json"), warnings=flags)
    files = {RESULTS_FILENAME: results_json(results).encode("utf-8"), **files}
    return ExperimentOutput(results=results, files=files, elapsed=elapsed)


def check_output_folder(directory: str | os.PathLike, *, force: bool = False) -> None:
    """Refuse an existing, non-empty output folder that is not an earlier semiactive output folder.

    ``run`` replaces ``results.json`` and the whole ``plots/`` folder of an
    existing output folder; a folder that does not hold a readable
    ``results.json`` (:func:`experiments.results.read_results`) is probably
    not one, so it is refused unless ``force``.

    Raises
    ------
    ValueError
        Naming ``-o/--output`` and ``--force``.
    """
    directory = Path(directory)
    if force or not directory.is_dir() or next(directory.iterdir(), None) is None:
        return
    results = directory / RESULTS_FILENAME
    if not results.is_file():
        reason = f"holds no {RESULTS_FILENAME}"
    else:
        try:
            read_results(results)
            return
        except ValueError as error:
            reason = f"holds a {RESULTS_FILENAME} that semiactive cannot read ({str(error).splitlines()[0]})"
    raise ValueError(f"-o/--output: {str(directory)!r} is not empty and {reason}, so it is not an earlier "
                     f"output folder; its {RESULTS_FILENAME} and {PLOTS_FOLDER}/ would be replaced: choose a new "
                     f"or empty folder, or pass --force")


def write_output(directory: str | os.PathLike, files: Mapping[str, bytes], *,
                 replace_folders: Iterable[str] = (), command: str = "run") -> Path:
    """Replace the output folder by the new generation ``files`` in one step.

    :func:`experiments.output_folder.write_output_folder` with
    ``owned=replace_folders``: the old folder's owned entries (those in
    ``files``, in ``replace_folders`` and in its manifest) are replaced as a
    whole, other entries (a user's notes) are kept.
    """
    return write_output_folder(directory, files, owned=replace_folders, command=command)


def summary_table(results: ExperimentResults, metrics: tuple[str, ...] = SUMMARY_METRICS) -> str:
    """Plain-text table of the main metrics of every run."""
    header = ["vehicle", "road", "controller", *metrics]
    rows = [[run.vehicle, run.road, run.controller,
             *(f"{run.metrics[m]:.4g}" if m in run.metrics else "-" for m in metrics)] for run in results.runs]
    widths = [max(len(str(row[i])) for row in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(cell).ljust(width) for cell, width in zip(row, widths)).rstrip()
             for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)
