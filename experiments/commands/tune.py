"""``semiactive tune TUNE.yaml -o DIR [--resume]``: tune H-infinity weights in the semi-active loop with Optuna.

A tune file (``experiments/configs/tune/quarter_car.yaml`` is a commented,
shipped example)::

    name: quarter_car_tuned
    weights: quarter_car                      # a shipped design, or a weights file relative to this file
    vehicle: {kind: quarter_car}              # optional (default: the design's plant, paper damper)
    space:                                    # field path -> distribution (experiments.weightspace.search_space)
      nominal_damping: {log_uniform: [4000, 20000]}
      performance[u].weight.makeweight.dcgain: {log_uniform: [3.0e-6, 2.0e-4]}
    objectives:                               # minimized (experiments.weightspace.objectives)
      - {metric: rms_accel, reference: best_causal, aggregate: mean}
      - {metric: absorbed_power_paper, reference: best_causal, aggregate: mean}
    constraints:
      - {metric: max_travel, reference: pdd, aggregate: max, max: 1.05}
      - {design: controller_fastest_pole, max: 3000}
    roads: [{kind: paper_figure5}]            # tuning roads, as in an experiment file
    validation_roads: [...]                   # held out: only the best designs see them
    references: [passive, add, pdd, skyhook]  # registry names or {name, params, label}
    simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}
    synthesis: {}                             # options of synthesis.synthesize for every trial
    controller: {scheme: model_following}     # parameters of the hinf controller
    sampler: nsga2                            # tpe, cmaes, nsga2, nsga3, random
    sampler_options: {population_size: 24}
    seed: 0
    batch_size: 4                             # trials evaluated together (same trials whatever the workers)
    budget: {trials: 200, timeout: null}      # finished trials, wall seconds
    workers: 2

Writes into DIR: ``study.db`` (the Optuna study, SQLite; committed trial by
trial, so ``--resume`` continues a killed study), and at the end, in one
generation: ``best/*.yaml`` (weights files ``semiactive synth`` loads as they
are, with the study recorded in a comment block), ``trials.csv``,
``results.json`` (the schema of ``run`` and ``sweep``), ``figures/*.png``
(convergence, Pareto front, parameter importance), ``report.md`` and
``report.html``. Exit status 0; 1 when no trial is feasible (the files are
still written); 2 for invalid input (nothing is written).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from pathlib import Path
from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from experiments.commands.sweep import validate_file_model
from experiments.config import (NAME_PATTERN, ControllerConfig, RoadConfig, SimulationConfig, VehicleConfig,
                                build_road, build_vehicle, read_yaml_file, resolve_input_file)
from experiments.weightspace.evaluation import DEFAULT_REFERENCES, DEFAULT_SIMULATION

__all__ = ["STUDY_FILENAME", "TuneConfig", "add_parser", "load_tune", "main", "run_tune", "validate_tune"]

#: The Optuna study inside the output folder.
STUDY_FILENAME = "study.db"


class BudgetConfig(BaseModel):
    """How long a study runs: finished trials and/or wall time."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)

    trials: int | None = Field(100, ge=1, description="Finished trials (complete or failed), whole study.")
    timeout: float | None = Field(None, gt=0, description="Wall time of one run [s].")


class TuneConfig(BaseModel):
    """A tune file. Unknown keys anywhere raise."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)

    name: str | None = Field(None, pattern=NAME_PATTERN, max_length=80,
                             description="Study name and stem of the best weights files (default: file name).")
    description: str = ""
    weights: str = Field(description="Base weights: a shipped design name or a file relative to the tune file.")
    vehicle: VehicleConfig | None = None
    space: dict[str, Any] = Field(min_length=1)
    objectives: list[dict[str, Any]] = Field(min_length=1)
    constraints: list[dict[str, Any]] = Field(default_factory=list)
    roads: list[RoadConfig] = Field(min_length=1, description="Tuning roads.")
    validation_roads: list[RoadConfig] = Field(default_factory=list, description="Held-out roads.")
    references: list[Union[str, ControllerConfig]] = Field(default_factory=lambda: list(DEFAULT_REFERENCES))
    simulation: SimulationConfig = Field(default_factory=lambda: SimulationConfig(**DEFAULT_SIMULATION))
    synthesis: dict[str, Any] = Field(default_factory=dict)
    controller: dict[str, Any] = Field(default_factory=dict)
    sampler: Literal["tpe", "cmaes", "nsga2", "nsga3", "random"] | None = None
    sampler_options: dict[str, Any] = Field(default_factory=dict)
    seed: int = Field(0, ge=0)
    batch_size: int = Field(4, ge=1)
    budget: BudgetConfig = Field(default_factory=BudgetConfig)
    workers: int = Field(1, ge=1)
    validate_top: int = Field(5, ge=0)

    @field_validator("weights")
    @classmethod
    def _weights_file(cls, value: str, info: ValidationInfo) -> str:
        from synthesis.design import shipped_designs

        if value in shipped_designs():
            from synthesis.design import shipped_design

            return str(shipped_design(value))
        return resolve_input_file(value, (info.context or {}).get("base_dir"), what="weights file")


def validate_tune(data: Any, *, base_dir: str | os.PathLike | None = None, source: str = "tune") -> TuneConfig:
    """Validate a tune file given as Python data (a parsed YAML mapping).

    Raises
    ------
    ValueError
        One line per problem, each naming the field path.
    """
    config = validate_file_model(TuneConfig, data, base_dir=base_dir, source=source,
                                 shape="weights, space, objectives, roads, ...")
    if config.budget.trials is None and config.budget.timeout is None:
        raise ValueError(f"{source}: budget: give trials and/or timeout")
    return config


def load_tune(path: str | os.PathLike) -> tuple[TuneConfig, str]:
    """Read and validate a tune YAML file; returns the config and the file's text (recorded in outputs).

    Raises
    ------
    ValueError
        Unreadable file, invalid YAML, duplicate keys, or a schema violation naming the field path.
    """
    path = Path(path)
    data = read_yaml_file(path, what="tune file")
    config = validate_tune(data, base_dir=path.resolve().parent, source=str(path))
    if config.name is None:
        config = config.model_copy(update={"name": path.stem})
    return config, path.read_text(encoding="utf-8")


def _roads(entries: list[RoadConfig], field: str) -> list[Any]:
    roads = []
    for index, road in enumerate(entries):
        try:
            roads.append(build_road(road).road)
        except ValueError as error:
            raise ValueError(f"{field}[{index}] ({road.name}): {error}") from None
    return roads


def run_tune(config: TuneConfig, storage: str | os.PathLike | None, *, resume: bool = False,
             workers: int | None = None, trials: int | None = None, progress: bool = True) -> Any:
    """Run a validated tune file (a :func:`~experiments.weightspace.evaluation.process_pool` when workers > 1)."""
    from experiments.weightspace.evaluation import process_pool
    from experiments.weightspace.tuner import tune

    workers = config.workers if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    vehicle = None
    if config.vehicle is not None:
        try:
            vehicle = build_vehicle(config.vehicle)
        except ValueError as error:
            raise ValueError(f"vehicle ({config.vehicle.name}): {error}") from None
    references = [entry if isinstance(entry, str) else entry.model_dump() for entry in config.references]
    options = dict(objectives=config.objectives, constraints=config.constraints,
                   roads=_roads(config.roads, "roads"), validation_roads=_roads(config.validation_roads,
                                                                                "validation_roads"),
                   vehicle=vehicle, n_trials=config.budget.trials if trials is None else trials,
                   timeout=config.budget.timeout, sampler=config.sampler, sampler_options=config.sampler_options,
                   seed=config.seed, batch_size=config.batch_size, storage=storage, study_name=config.name,
                   resume=resume, include_reference=references, synth_options=config.synthesis,
                   sim_options=config.simulation.model_dump(), hinf_options=config.controller,
                   validate_top=config.validate_top, progress=progress)
    try:
        if workers == 1:
            return tune(config.weights, config.space, **options)
        with process_pool(workers) as executor:
            return tune(config.weights, config.space, executor=executor, **options)
    except ValueError as error:
        message = str(error)
        for prefix, field in (("sim_options", "simulation"), ("synth_options", "synthesis"),
                              ("hinf_options", "controller"), ("include_reference", "references"),
                              ("n_trials", "budget.trials")):
            if message.startswith(prefix):
                message = field + message[len(prefix):]
        raise ValueError(message) from None


def output_files(config: TuneConfig, result: Any, *, source: str, tune_text: str,
                 plots: bool = True) -> dict[str, bytes]:
    """The study's outputs (relative name -> bytes), rendered in memory."""
    from experiments.results import RESULTS_FILENAME, make_results, results_json
    from experiments.weightspace.tune_outputs import best_weights_files, run_records, trials_csv, tune_report

    files: dict[str, bytes] = dict(best_weights_files(result, source=source, stem=config.name or "tuned"))
    files["trials.csv"] = trials_csv(result).encode("utf-8")
    settings = config.model_dump(mode="json")
    settings["tune_file_sha256"] = hashlib.sha256(tune_text.encode("utf-8")).hexdigest()
    results = make_results(config.name or "tune", run_records(result), settings)
    files[RESULTS_FILENAME] = results_json(results).encode("utf-8")
    report = tune_report(result, source=source, figures=plots)
    files.update(report.files())
    return files


def summary(result: Any) -> str:
    """Plain text: the best trial(s) and their validated ratios to the best reference law."""
    lines = [f"{len(result.trials)} finished trials ({len(result.failed)} failed, "
             f"{sum(t.feasible for t in result.trials)} feasible) in {result.elapsed:.0f} s"]
    if not result.best:
        lines.append("no feasible trial")
    for t in result.best:
        lines.append(f"trial {t.number}: " + ", ".join(f"{o.label} {v:.4f}" for o, v in zip(result.objectives,
                                                                                                t.objectives)))
    return "\n".join(lines)


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "tune",
        help="tune H-infinity weights in the semi-active loop with Optuna (resumable SQLite study)",
        description="Optuna study over weights-file fields: every trial is synthesized, certified, simulated on "
                    "the tuning roads and scored by ride-metric objectives; the best designs are validated on "
                    "held-out roads. Writes DIR/study.db as it goes and, at the end, best/*.yaml, trials.csv, "
                    "results.json, figures/ and report.md/.html.",
    )
    parser.add_argument("tune", type=Path, help="tune YAML file (see experiments/configs/tune/quarter_car.yaml)")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument("--resume", action="store_true",
                        help=f"continue the study in DIR/{STUDY_FILENAME} (made from the same tune file)")
    parser.add_argument("--force", action="store_true",
                        help=f"start afresh, discarding an existing DIR/{STUDY_FILENAME}")
    parser.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes (overrides the file)")
    parser.add_argument("--trials", type=int, default=None, metavar="N", help="budget of finished trials "
                                                                              "(overrides the file)")
    parser.add_argument("--no-plots", action="store_true", help="do not draw figures/")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    parser.set_defaults(func=main)
    return parser


def main(args: argparse.Namespace) -> int:
    from experiments.commands.run import write_output

    output = Path(args.output)
    if output.exists() and not output.is_dir():
        raise ValueError(f"-o/--output: {str(output)!r} exists and is not a folder")
    for name in ("workers", "trials"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name} must be >= 1, got {value}")
    if args.resume and args.force:
        raise ValueError("--resume and --force exclude each other")
    config, text = load_tune(args.tune)
    study_path = output / STUDY_FILENAME
    if args.resume and not study_path.is_file():
        raise ValueError(f"--resume: no study to resume in {str(study_path)!r}")
    if study_path.exists() and not args.resume:
        if not args.force:
            raise ValueError(f"{str(study_path)!r} exists: pass --resume to continue that study or --force to start "
                             "afresh")
    output.mkdir(parents=True, exist_ok=True)
    if study_path.exists() and args.force:
        study_path.unlink()
    result = run_tune(config, study_path, resume=args.resume, workers=args.workers, trials=args.trials,
                      progress=not args.quiet)
    files = output_files(config, result, source=str(args.tune), tune_text=text, plots=not args.no_plots)
    write_output(output, files, replace_folders=("best", "figures"))
    if not args.quiet:
        print(summary(result))
        print(f"wrote {output / 'report.html'}, {output / 'trials.csv'}, {output / 'best'}/")
    if not result.best:
        print(f"semiactive tune: no feasible trial; see {output / 'trials.csv'}", file=sys.stderr)
        return 1
    return 0
