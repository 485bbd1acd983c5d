"""``semiactive sweep SWEEP.yaml -o DIR``: sweep H-infinity weights, write a CSV and the trade-off plot.

A sweep file (``experiments/configs/sweeps/quarter_car.yaml`` is a commented
example)::

    name: quarter_car_force_weight
    weights: ../../synthesis/designs/quarter_car.yaml   # relative to this file
    vehicle: {kind: quarter_car}                        # optional: default the design's plant, paper damper
    roads:                                              # as in an experiment YAML (experiments.config)
      - {kind: bump, height: 0.05, length: 2.0, position: 1.0, speed: 10.0}
    parameters:                                         # field path of the weights file -> values
      performance[u].weight.makeweight.dcgain: [5.0e-5, 1.0e-4, 2.0e-4]
      nominal_damping: {linspace: [3000, 7000, 3]}
    mode: grid                                          # or random, with n_samples and seed
    workers: 2                                          # processes (1: in this process)
    simulation: {duration: 3.0, dt: 5.0e-4, controller_dt: 1.0e-3, engine: casadi}
    synthesis: {backoff: 0.05}                          # options of synthesis.synthesize, every point
    controller: {scheme: model_following}               # parameters of the hinf controller
    references: [passive, add, pdd]                     # registry names or {name, params, label}

Writes ``DIR/sweep.csv`` (:meth:`experiments.weightspace.table.SweepResult.to_csv`),
``DIR/results.json`` (:mod:`experiments.results`; one run per point and
road), ``DIR/pareto.png`` (:func:`experiments.weightspace.plots.pareto_figure`) and
``DIR/report.md`` / ``DIR/report.html`` (:mod:`experiments.sweep_report`).
The file is validated completely, and every point's weights, before the
first synthesis; nothing is written unless the sweep ran (failed points are
rows of the output, not errors). Exit status 0, or 1 when no point
succeeded (the files are still written), 2 for invalid input.
"""

from __future__ import annotations

import argparse
import difflib
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator

from plants.validation import field_path
from experiments.config import (NAME_PATTERN, ControllerConfig, RoadConfig, SimulationConfig, VehicleConfig,
                                build_road, build_vehicle, read_yaml_file, resolve_input_file)
from experiments.results import RESULTS_FILENAME, make_results, results_json
from experiments.weightspace.evaluation import DEFAULT_REFERENCES, DEFAULT_SIMULATION, process_pool
from experiments.weightspace.sweeper import sweep
from experiments.weightspace.table import DEFAULT_OBJECTIVES, SweepResult

__all__ = ["CSV_FILENAME", "PLOT_FILENAME", "SweepConfig", "add_parser", "load_sweep", "main", "run_sweep",
           "validate_sweep"]

#: File names inside the output folder.
CSV_FILENAME = "sweep.csv"
PLOT_FILENAME = "pareto.png"


class SweepConfig(BaseModel):
    """A sweep file. Unknown keys anywhere raise."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)

    name: str | None = Field(None, pattern=NAME_PATTERN, max_length=80,
                             description="Label of the sweep (default: the file name without extension).")
    description: str = ""
    weights: str = Field(description="Base weights file (synthesis.design), relative to the sweep file.")
    vehicle: VehicleConfig | None = Field(None, description="Simulated vehicle; default: the design's plant "
                                                            "with the paper's damper.")
    roads: list[RoadConfig] = Field(min_length=1)
    parameters: dict[str, Any] = Field(min_length=1, description="Field path -> values or distribution "
                                                                 "(experiments.weightspace.space).")
    mode: Literal["grid", "random"] = "grid"
    n_samples: int | None = Field(None, ge=1, description="Random mode: number of points.")
    seed: int = Field(0, ge=0, description="Random mode: seed.")
    workers: int = Field(1, ge=1, description="Worker processes (1: run in this process).")
    simulation: SimulationConfig = Field(default_factory=lambda: SimulationConfig(**DEFAULT_SIMULATION))
    synthesis: dict[str, Any] = Field(default_factory=dict, description="Options of synthesis.synthesize.")
    controller: dict[str, Any] = Field(default_factory=dict,
                                       description="Parameters of the hinf controller (scheme, discretize, ...).")
    references: list[Union[str, ControllerConfig]] = Field(default_factory=lambda: list(DEFAULT_REFERENCES))

    @field_validator("weights")
    @classmethod
    def _weights_file(cls, value: str, info: ValidationInfo) -> str:
        return resolve_input_file(value, (info.context or {}).get("base_dir"), what="weights file")


_TAGS = frozenset({"bump", "pothole", "step", "iso8608", "csv", "paper_figure5", "paper_figure9", "quarter_car",
                   "six_axle", "multi_axle", "str", "ControllerConfig"})


def describe_validation_error(error: Mapping[str, Any], model: type[BaseModel] | None = None) -> str:
    """One line for one pydantic error of a sweep or tune file: the field path, then the problem.

    ``model`` (default :class:`SweepConfig`) lists the allowed top-level keys
    for an unknown one, with the closest match as a hint.
    """
    model = SweepConfig if model is None else model
    loc = [part for part in error["loc"] if not (isinstance(part, str) and (part in _TAGS or "[" in part))]
    where = field_path(loc) or "(top level)"
    if error["type"] == "extra_forbidden":
        text = f"{where}: unknown key"
        if len(loc) == 1:
            allowed = sorted(model.model_fields)
            hint = difflib.get_close_matches(str(loc[0]), allowed, n=1)
            text += (f" (did you mean {hint[0]!r}?)" if hint else "") + f"; allowed keys: {', '.join(allowed)}"
        return text
    if error["type"] == "union_tag_invalid":
        return f"{where}.kind: unknown kind {error['ctx']['tag']!r}; expected one of {error['ctx']['expected_tags']}"
    if error["type"] == "union_tag_not_found":
        return f"{where}.kind: Field required"
    return f"{where}: {error['msg'].removeprefix('Value error, ')}"


def validate_file_model(model: type[BaseModel], data: Any, *, base_dir: str | os.PathLike | None, source: str,
                        shape: str) -> Any:
    """Validate a parsed YAML mapping against ``model`` (a sweep or tune file), relative paths against ``base_dir``.

    Raises
    ------
    ValueError
        One line, the field first: every problem ``field.path: what is wrong``,
        separated by ``;``. ``shape`` describes the expected mapping for a file
        that is not one.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: expected a mapping with keys {shape}; got {type(data).__name__}")
    try:
        return model.model_validate(dict(data), context={"base_dir": None if base_dir is None else str(base_dir)})
    except ValidationError as error:
        problems = list(dict.fromkeys(describe_validation_error(e, model) for e in error.errors(include_url=False)))
        raise ValueError(f"{source}: " + "; ".join(problems)) from None


def validate_sweep(data: Any, *, base_dir: str | os.PathLike | None = None, source: str = "sweep") -> SweepConfig:
    """Validate a sweep given as Python data (a parsed YAML mapping).

    Raises
    ------
    ValueError
        One line per problem, each naming the field path.
    """
    config = validate_file_model(SweepConfig, data, base_dir=base_dir, source=source,
                                 shape="weights, roads, parameters, ...")
    if config.mode == "random" and config.n_samples is None:
        raise ValueError(f"{source}: n_samples: required with mode 'random'")
    if config.mode == "grid" and config.n_samples is not None:
        raise ValueError(f"{source}: n_samples: applies to mode 'random' only (a grid has every combination)")
    return config


def load_sweep(path: str | os.PathLike) -> SweepConfig:
    """Read and validate a sweep YAML file (relative paths resolved against its folder).

    Raises
    ------
    ValueError
        Unreadable file, invalid YAML, duplicate keys, or a schema violation
        naming the field path.
    """
    path = Path(path)
    data = read_yaml_file(path, what="sweep file")
    config = validate_sweep(data, base_dir=path.resolve().parent, source=str(path))
    if config.name is None:
        config = config.model_copy(update={"name": path.stem})
    return config


def run_sweep(config: SweepConfig, *, workers: int | None = None, progress: bool = True) -> SweepResult:
    """Run a validated sweep (in a :func:`experiments.weightspace.evaluation.process_pool` when ``workers > 1``)."""
    workers = config.workers if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    roads = []
    for index, road in enumerate(config.roads):
        try:
            roads.append(build_road(road).road)
        except ValueError as error:
            raise ValueError(f"roads[{index}] ({road.name}): {error}") from None
    vehicle = None
    if config.vehicle is not None:
        try:
            vehicle = build_vehicle(config.vehicle)
        except ValueError as error:
            raise ValueError(f"vehicle ({config.vehicle.name}): {error}") from None
    references = [entry if isinstance(entry, str) else entry.model_dump() for entry in config.references]
    options = dict(roads=roads, vehicle=vehicle, mode=config.mode, n_samples=config.n_samples, seed=config.seed,
                   progress=progress, synth_options=config.synthesis, sim_options=config.simulation.model_dump(),
                   include_reference=references, hinf_options=config.controller)
    try:
        if workers == 1:
            return sweep(config.weights, config.parameters, **options)
        with process_pool(workers) as executor:
            return sweep(config.weights, config.parameters, executor=executor, **options)
    except ValueError as error:
        message = str(error)
        for prefix, field in (("sim_options", "simulation"), ("synth_options", "synthesis"),
                              ("hinf_options", "controller"), ("include_reference", "references")):
            if message.startswith(prefix):
                message = field + message[len(prefix):]
        raise ValueError(message) from None


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "sweep",
        help="sweep H-infinity weights (grid or random) and write sweep.csv, results.json, a Pareto plot and a report",
        description="Synthesize, simulate and measure the H-infinity controller at every point of a weights "
                    "sweep; write DIR/sweep.csv, DIR/results.json, DIR/pareto.png and DIR/report.html (.md). Nothing is written if the "
                    "sweep file (or any point's weights) is invalid. Exit status 1 if no point succeeded.",
    )
    parser.add_argument("sweep", type=Path, help="sweep YAML file (see experiments/configs/sweeps/quarter_car.yaml)")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                        help="output folder (created if absent; existing files of the same names are replaced)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes (overrides the file's workers; 1 runs in this process)")
    parser.add_argument("--no-plot", action="store_true", help=f"do not draw {PLOT_FILENAME}")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    parser.set_defaults(func=main)
    return parser


def output_files(config: SweepConfig, result: SweepResult, *, plot: bool = True) -> dict[str, bytes]:
    """Contents of the output folder (relative name -> bytes), rendered in memory."""
    files = {CSV_FILENAME: result.to_csv().encode("utf-8")}
    results = make_results(config.name or "sweep", result.to_run_records(), config.model_dump(mode="json"))
    files[RESULTS_FILENAME] = results_json(results).encode("utf-8")
    if plot:
        from experiments.plots import png_bytes
        from experiments.weightspace.plots import pareto_figure

        files[PLOT_FILENAME] = png_bytes(pareto_figure(result, title=config.name or ""))
    from experiments.sweep_report import sweep_report

    files.update(sweep_report(result, name=config.name or "", plot=files.get(PLOT_FILENAME),
                              plot_path=PLOT_FILENAME).files())
    return files


def summary(result: SweepResult) -> str:
    """Plain-text table of the Pareto points and the references on every road."""
    lines = []
    for road in result.roads:
        front = result.pareto_front(road=road) if result.succeeded else ()
        header = ["point", *result.parameters, "gamma", *DEFAULT_OBJECTIVES]
        table = [[f"point_{row.index}", *(f"{row.parameters[p]:.4g}" if isinstance(row.parameters[p], float)
                                          else str(row.parameters[p]) for p in result.parameters),
                  f"{row.gamma:.4g}", *(f"{row.metrics[road][m]:.4g}" for m in DEFAULT_OBJECTIVES)]
                 for row in front]
        table += [[ref.label, *("-" for _ in result.parameters), "-",
                   *(f"{ref.metrics[road][m]:.4g}" for m in DEFAULT_OBJECTIVES)] for ref in result.references]
        widths = [max(len(str(r[i])) for r in [header, *table]) for i in range(len(header))]
        lines.append(f"road {road}: {len(front)} Pareto point(s) of {len(result.succeeded)} successful, "
                     "then the references")
        lines += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in [header, *table]]
        lines.append("")
    for row in result.failed:
        lines.append(f"point_{row.index} failed in {row.stage}: {row.error_type}: "
                     f"{(row.error_message or '').splitlines()[0][:160]}")
    return "\n".join(lines).rstrip()


def main(args: argparse.Namespace) -> int:
    from experiments.commands.run import write_output

    from experiments.output_folder import check_output_location

    output = check_output_location(args.output)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    config = load_sweep(args.sweep)
    result = run_sweep(config, workers=args.workers, progress=not args.quiet)
    files = output_files(config, result, plot=not args.no_plot)
    write_output(output, files, replace_folders=(CSV_FILENAME, RESULTS_FILENAME, PLOT_FILENAME, "report.md",
                                                 "report.html", "figures"), command="sweep")
    if not args.quiet:
        print(summary(result))
        print(f"{len(result.rows)} points ({len(result.failed)} failed) in {result.elapsed:.1f} s; wrote "
              f"{', '.join(str(output / name) for name in files)}")
    if not result.succeeded:
        print(f"semiactive sweep: every one of the {len(result.rows)} points failed; see {output / CSV_FILENAME}",
              file=sys.stderr)
        return 1
    return 0
