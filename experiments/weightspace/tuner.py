"""Tune H-infinity weights in the semi-active loop with Optuna: the loop from ride metrics back to the weights.

>>> from experiments import tune
>>> result = tune("synthesis/designs/quarter_car.yaml",
...               {"nominal_damping": {"log_uniform": [4000, 20000]},
...                "performance[u].weight.makeweight.dcgain": {"log_uniform": [5e-6, 2e-4]}},
...               objectives=[{"metric": "rms_accel", "reference": "best_causal"}],
...               constraints=[{"metric": "max_travel", "reference": "PDD", "max": 1.05}],
...               roads=[{"kind": "paper_figure5"}], n_trials=50, storage="study.db")
>>> result.best[0].weights_values

How a study runs
----------------
* Every trial is a point of the weights space
  (:mod:`experiments.weightspace.search_space`) evaluated in the loop by
  :func:`experiments.weightspace.evaluation.evaluate_point` on the *tuning*
  roads: synthesized, certified, simulated (by default in the paper's
  model-following scheme), measured. Its objective values and constraint
  values come from :mod:`experiments.weightspace.objectives`, relative to the
  reference controllers (Passive, ADD, PDD, skyhook... simulated once on the
  same roads).
* The sampler is Optuna's: TPE (default) or CMA-ES for one objective, NSGA-II
  (default), NSGA-III or TPE for several; constraints go through Optuna's
  ``constraints_func``, so an infeasible trial is known as such to the
  sampler and never reported as a best design.
* Trials are asked in batches of ``batch_size`` (a property of the study, not
  of the number of workers), evaluated concurrently on the executor, and told
  in trial order. So a seeded study gives the same trials serially and on a
  process pool.
* A trial that fails (invalid weights combination, infeasible LMI, failed
  certificate, a simulation the harness rejects, a dead worker) is an Optuna
  ``FAIL`` trial with its stage and message in its user attributes; the
  study goes on.
* ``storage`` (an SQLite file) makes the study persistent: Optuna's RDB
  storage commits every told trial. ``resume=True`` continues the study in
  that file: trials a killed run left ``RUNNING`` are marked failed
  (``interrupted``) and their parameters queued again, so the finished trials
  of a resumed study add up to the budget exactly as an uninterrupted run's.
* The budget is ``n_trials`` finished trials (complete or failed in
  evaluation) and/or ``timeout`` seconds of wall time.
* At the end the best design(s) -- the best feasible trial, or the feasible
  Pareto set (at most ``validate_top`` of it) -- and the base weights are
  re-evaluated on the tuning roads *and the held-out validation roads*, so
  that overfitting to the tuning roads shows.
"""

from __future__ import annotations

import concurrent.futures
import copy
import hashlib
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from experiments.weightspace.evaluation import (DEFAULT_REFERENCES, FAILED, HINF_SOURCE_PARAMETERS, OK, PointTask,
                                                base_spec, check_hinf_options, check_options, evaluate_point,
                                                resolve_executor, resolve_references, resolve_roads,
                                                resolve_simulation, resolve_vehicle, simulate_references)
from experiments.weightspace.objectives import (Constraint, Objective, constraint_values, objective_values,
                                                parse_constraints, parse_objectives)
from experiments.weightspace.search_space import (SearchParameter, controller_options, parse_search_space,
                                                  patched_spec, suggest)
from synthesis.design import DesignFileError, DesignSpec, hinfsyn_option_names

__all__ = ["SAMPLERS", "DesignEvaluation", "TrialRecord", "TuneResult", "tune"]

#: Sampler names -> Optuna classes (single- / multi-objective applicability checked in :func:`_make_sampler`).
SAMPLERS = ("tpe", "cmaes", "nsga2", "nsga3", "random")
#: Study states counted by the budget.
COMPLETE, FAIL = "complete", "failed"
#: The label of the base weights' controller in validation results.
BASE_LABEL = "Hinf (base weights)"


@dataclass(frozen=True)
class TrialRecord:
    """One finished trial of a study.

    Attributes
    ----------
    number : int
        Optuna's trial number.
    state : {"complete", "failed"}
    params : Mapping[str, Any]
        What Optuna sampled (labels for labelled categoricals).
    values : Mapping[str, Any]
        Field path -> weights-file value.
    objectives : tuple of float
        Objective values (empty when failed).
    constraints : tuple of float
        ``value - max`` per constraint (feasible iff all <= 0).
    feasible : bool
        Complete and every constraint satisfied.
    row : Mapping[str, Any]
        The evaluated point (:func:`experiments.weightspace.evaluation.evaluate_point`):
        gamma, certified norm, fastest pole, metrics per tuning road, times.
    stage, error : str or None
        Where and why a failed trial failed.
    """

    number: int
    state: str
    params: Mapping[str, Any]
    values: Mapping[str, Any]
    objectives: tuple[float, ...] = ()
    constraints: tuple[float, ...] = ()
    feasible: bool = False
    row: Mapping[str, Any] = field(default_factory=dict)
    stage: str | None = None
    error: str | None = None


@dataclass(frozen=True)
class DesignEvaluation:
    """A design re-evaluated on the tuning and validation roads.

    Attributes
    ----------
    label : str
        ``trial_<n>`` or :data:`BASE_LABEL`.
    trial : int or None
    spec : DesignSpec
    row : Mapping[str, Any]
        :func:`evaluate_point` outcome over every road (tuning + validation).
    """

    label: str
    trial: int | None
    spec: DesignSpec
    row: Mapping[str, Any]


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes
    ----------
    study_name : str
    storage : str or None
        Path of the SQLite file, None for an in-memory study.
    base : DesignSpec
        The base weights.
    parameters : tuple of SearchParameter
    objectives : tuple of Objective
    constraints : tuple of Constraint
    trials : tuple of TrialRecord
        Every finished trial in trial-number order (interrupted ones excluded).
    best : tuple of TrialRecord
        The best feasible trial (one objective) or the feasible Pareto set.
    tuning_roads, validation_roads : tuple of str
    references : Mapping[str, Mapping[str, Mapping[str, float]]]
        Reference label -> road (tuning and validation) -> metrics.
    validation : tuple of DesignEvaluation
        The base design and the validated best designs on every road.
    vehicle : str
    elapsed : float
        Wall time of this call [s].
    settings : Mapping[str, Any]
        The study's settings as plain data (sampler, seed, budget, ...).
    study : optuna.Study or None
        The Optuna study itself (for its plots); not part of the results.
    """

    study_name: str
    storage: str | None
    base: DesignSpec
    parameters: tuple[SearchParameter, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    trials: tuple[TrialRecord, ...]
    best: tuple[TrialRecord, ...]
    tuning_roads: tuple[str, ...]
    validation_roads: tuple[str, ...]
    references: Mapping[str, Mapping[str, Mapping[str, float]]]
    validation: tuple[DesignEvaluation, ...]
    vehicle: str
    elapsed: float
    settings: Mapping[str, Any]
    study: Any = field(default=None, repr=False, compare=False)

    @property
    def failed(self) -> tuple[TrialRecord, ...]:
        return tuple(t for t in self.trials if t.state == FAIL)

    @property
    def complete(self) -> tuple[TrialRecord, ...]:
        return tuple(t for t in self.trials if t.state == COMPLETE)

    def best_spec(self, record: TrialRecord) -> DesignSpec:
        """The validated weights of a trial."""
        return patched_spec(self.base.model_dump(mode="json", exclude_unset=True), self.parameters, record.values,
                            source=f"trial {record.number}")


# ----------------------------------------------------------------------------- helpers
def _make_sampler(name: str, n_objectives: int, seed: int, constrained: bool, options: Mapping[str, Any]) -> Any:
    import optuna

    # Constraints reach the samplers through Trial.set_constraint (Optuna >= 5), in finish().
    kwargs = dict(options)
    try:
        if name == "tpe":
            kwargs.setdefault("n_startup_trials", 10)
            return optuna.samplers.TPESampler(seed=seed, **kwargs)
        if name == "cmaes":
            if n_objectives > 1:
                raise ValueError("sampler: cmaes optimizes one objective; use nsga2, nsga3 or tpe for several")
            if constrained:
                raise ValueError("sampler: cmaes has no constraint support in Optuna; use tpe (or nsga2) for a "
                                 "constrained study")
            return optuna.samplers.CmaEsSampler(seed=seed, **kwargs)
        if name == "nsga2":
            return optuna.samplers.NSGAIISampler(seed=seed, **kwargs)
        if name == "nsga3":
            return optuna.samplers.NSGAIIISampler(seed=seed, **kwargs)
        if name == "random":
            return optuna.samplers.RandomSampler(seed=seed, **kwargs)
    except TypeError as error:
        raise ValueError(f"sampler_options: {error}") from None
    raise ValueError(f"sampler: expected one of {', '.join(SAMPLERS)}, got {name!r}")


def _dominates(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))


def best_trials(trials: Sequence[TrialRecord], n_objectives: int) -> tuple[TrialRecord, ...]:
    """The best feasible trial (one objective), else the feasible non-dominated set in trial order."""
    feasible = [t for t in trials if t.feasible]
    if not feasible:
        return ()
    if n_objectives == 1:
        return (min(feasible, key=lambda t: (t.objectives[0], t.number)),)
    front = [t for t in feasible if not any(_dominates(o.objectives, t.objectives) for o in feasible)]
    unique: dict[tuple, TrialRecord] = {}
    for t in front:
        unique.setdefault(tuple(t.objectives), t)
    return tuple(sorted(unique.values(), key=lambda t: t.number))


def _choose_for_validation(best: Sequence[TrialRecord], limit: int) -> tuple[TrialRecord, ...]:
    """At most ``limit`` of the best trials: the best of each objective first, then spread along the front."""
    if len(best) <= limit:
        return tuple(best)
    chosen: list[TrialRecord] = []
    for k in range(len(best[0].objectives)):
        candidate = min(best, key=lambda t: t.objectives[k])
        if candidate not in chosen:
            chosen.append(candidate)
    ordered = sorted(best, key=lambda t: t.objectives[0])
    step = max(1, len(ordered) // max(1, limit - len(chosen)))
    for t in ordered[::step]:
        if len(chosen) >= limit:
            break
        if t not in chosen:
            chosen.append(t)
    return tuple(sorted(chosen[:limit], key=lambda t: t.number))


def fingerprint(data: Any) -> str:
    """SHA-256 of a study's defining settings (JSON, sorted keys): a resumed study must match it."""
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode("utf-8")).hexdigest()


def _record(frozen: Any, parameters: Sequence[SearchParameter]) -> TrialRecord | None:
    """A finished Optuna trial as a :class:`TrialRecord`; None for interrupted or unfinished ones."""
    import optuna

    attrs = frozen.user_attrs
    values = {p.name: p.value_of(frozen.params[p.name]) for p in parameters if p.name in frozen.params}
    if frozen.state == optuna.trial.TrialState.COMPLETE:
        constraints = tuple(attrs.get("constraints", ()))
        return TrialRecord(number=frozen.number, state=COMPLETE, params=dict(frozen.params), values=values,
                           objectives=tuple(frozen.values), constraints=constraints,
                           feasible=all(c <= 0 for c in constraints), row=attrs.get("row", {}))
    if frozen.state == optuna.trial.TrialState.FAIL and "stage" in attrs:
        return TrialRecord(number=frozen.number, state=FAIL, params=dict(frozen.params), values=values,
                           row=attrs.get("row", {}), stage=attrs["stage"], error=attrs.get("error"))
    return None


def _finished_count(study: Any) -> int:
    import optuna

    return sum(1 for t in study.get_trials(deepcopy=False)
               if t.state == optuna.trial.TrialState.COMPLETE
               or (t.state == optuna.trial.TrialState.FAIL and "stage" in t.user_attrs))


def _recover_interrupted(study: Any) -> int:
    """Mark trials a killed run left RUNNING as failed and queue their parameters again; returns their number."""
    import optuna

    stale = [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.RUNNING]
    for t in stale:
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)
        if t.params:
            study.enqueue_trial(dict(t.params), user_attrs={"requeued_from": t.number}, skip_if_exists=False)
    return len(stale)


def _json_safe(value: Any) -> Any:
    """Plain JSON data (non-finite floats -> None), for Optuna's user attributes."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


# ----------------------------------------------------------------------------- the study
def tune(base_weights: DesignSpec | str | os.PathLike | Mapping[str, Any], space: Mapping[str, Any], *,
         objectives: Sequence[Mapping[str, Any]], roads: Sequence[Any], constraints: Sequence[Mapping[str, Any]] = (),
         validation_roads: Sequence[Any] = (), vehicle: Any = None, n_trials: int | None = 100,
         timeout: float | None = None, sampler: str | None = None, sampler_options: Mapping[str, Any] | None = None,
         seed: int = 0, batch_size: int = 4, executor: concurrent.futures.Executor | None = None,
         storage: str | os.PathLike | None = None, study_name: str = "tune", resume: bool = False,
         include_reference: Sequence[Any] | None = DEFAULT_REFERENCES, synth_options: Mapping[str, Any] | None = None,
         sim_options: Mapping[str, Any] | None = None, hinf_options: Mapping[str, Any] | None = None,
         validate_top: int = 5, progress: bool = True) -> TuneResult:
    """Run (or resume) a tuning study of H-infinity weights evaluated in the semi-active loop.

    Parameters
    ----------
    base_weights : DesignSpec, path or mapping
        The weights file every trial starts from.
    space : mapping
        Field path -> distribution (:mod:`experiments.weightspace.search_space`).
    objectives : sequence of mappings
        ``{metric, reference, aggregate}`` (:mod:`experiments.weightspace.objectives`);
        one entry: a single-objective study, several: a Pareto front.
    roads : sequence
        Tuning roads: road objects or mappings as in an experiment file.
    constraints : sequence of mappings
        ``{metric, reference, aggregate, max}`` or ``{design, max}``.
    validation_roads : sequence
        Held-out roads the best designs are re-evaluated on (never used by the sampler).
    vehicle : None, mapping or experiments.config.BuiltVehicle
        Simulated vehicle (as for :func:`experiments.sweep`).
    n_trials : int or None
        Budget of finished trials (complete or failed), counted over the whole
        study (a resumed study counts its earlier trials).
    timeout : float or None
        Budget of wall time of this call [s]: no batch is started after it.
    sampler : {"tpe", "cmaes", "nsga2", "nsga3", "random"} or None
        Default TPE for one objective, NSGA-II for several.
    sampler_options : mapping or None
        Keyword options of the Optuna sampler (``n_startup_trials``, ``population_size``, ...).
    seed : int
        Sampler seed (a serial study is reproducible; so is a parallel one, by the batches).
    batch_size : int
        Trials asked before any of them is told; the unit of parallelism.
    executor : concurrent.futures.Executor or None
        Runs a batch's evaluations (:func:`~experiments.weightspace.evaluation.process_pool`,
        a ``dask.distributed`` client); None runs them in this process.
    storage : path or None
        SQLite file of the study (Optuna RDB storage); None keeps it in memory.
    study_name : str
    resume : bool
        Continue the study in ``storage`` (which must exist and have been made
        with the same space, objectives, constraints, roads and settings).
        Without ``resume`` an existing study of that name raises.
    include_reference : sequence or None
        Reference controllers (registry names or ``{name, params, label}``),
        simulated once on the tuning and validation roads.
    synth_options, sim_options, hinf_options : mapping or None
        As for :func:`experiments.sweep`.
    validate_top : int
        At most this many best designs are re-evaluated on the validation roads.
    progress : bool
        tqdm progress bar with failures and the best value so far.

    Returns
    -------
    TuneResult

    Raises
    ------
    ValueError
        Any invalid argument (naming it) -- all before the first trial.
    """
    import controllers
    import optuna
    from tqdm.auto import tqdm

    started = time.perf_counter()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    spec = base_spec(base_weights)
    tuning_roads = resolve_roads(roads)
    try:
        held_out = resolve_roads(validation_roads) if validation_roads else ()
    except ValueError as error:  # resolve_roads names "roads"; here they are the held-out ones
        raise ValueError(f"validation_{error}" if str(error).startswith("roads") else str(error)) from None
    clash = sorted({r.name for r in tuning_roads} & {r.name for r in held_out})
    if clash:
        raise ValueError(f"validation_roads: {clash} are also tuning roads; held-out roads must differ")
    vehicle_name, plant, damper = resolve_vehicle(vehicle, spec)
    simulation = resolve_simulation(sim_options)
    synth = check_options(synth_options, "synth_options", hinfsyn_option_names(spec.structure))
    hinf_valid = [name for name in controllers.parameter_names("hinf") if name not in HINF_SOURCE_PARAMETERS]
    hinf = check_options(hinf_options, "hinf_options", hinf_valid)
    check_hinf_options(spec, plant, damper, hinf)
    parameters = parse_search_space(space, spec, check_controller=lambda options: check_hinf_options(
        spec, plant, damper, {**hinf, **options}))
    reference_plant = plant if plant is not None else spec.plant.build()
    references = resolve_references(include_reference, reference_plant, damper)
    labels = [label for label, *_ in references]
    parsed_objectives = parse_objectives(objectives, labels)
    parsed_constraints = parse_constraints(constraints, labels)
    for name, value, low in (("n_trials", n_trials, 1), ("batch_size", batch_size, 1), ("validate_top", validate_top, 0),
                             ("seed", seed, 0)):
        if value is None and name == "n_trials":
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                or not timeout > 0):
        raise ValueError(f"timeout must be a number of seconds > 0 or None, got {timeout!r}")
    if n_trials is None and timeout is None:
        raise ValueError("give a budget: n_trials and/or timeout")
    if not isinstance(progress, bool) or not isinstance(resume, bool):
        raise ValueError("progress and resume must be True or False")
    sampler_name = sampler or ("tpe" if len(parsed_objectives) == 1 else "nsga2")
    if sampler_name not in SAMPLERS:
        raise ValueError(f"sampler: expected one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if sampler_options is not None and not isinstance(sampler_options, Mapping):
        raise ValueError(f"sampler_options must be a mapping, got {type(sampler_options).__name__}")
    optuna_sampler = _make_sampler(sampler_name, len(parsed_objectives), seed, bool(parsed_constraints),
                                   sampler_options or {})
    executor = resolve_executor(executor)
    if resume and storage is None:
        raise ValueError("resume=True needs storage (the study's SQLite file)")
    if not isinstance(study_name, str) or not study_name:
        raise ValueError(f"study_name must be a non-empty string, got {study_name!r}")

    document = spec.model_dump(mode="json", exclude_unset=True)
    defining = {"base": document, "space": _json_safe(dict(space)), "objectives": [o.label for o in parsed_objectives],
                "constraints": [c.label for c in parsed_constraints], "roads": [r.name for r in tuning_roads],
                "vehicle": vehicle_name, "simulation": simulation, "synth": _json_safe(synth),
                "hinf": _json_safe(hinf), "references": labels, "sampler": sampler_name,
                "sampler_options": _json_safe(dict(sampler_options or {})), "seed": seed, "batch_size": batch_size}
    study_fingerprint = fingerprint(defining)
    url = None
    if storage is not None:
        storage_path = Path(storage)
        if resume and not storage_path.is_file():
            raise ValueError(f"resume: no study file {str(storage_path)!r} to resume")
        if not storage_path.parent.is_dir():
            raise ValueError(f"storage: folder {str(storage_path.parent)!r} does not exist")
        url = f"sqlite:///{storage_path.resolve()}"
    directions = ["minimize"] * len(parsed_objectives)
    existing = []
    if url is not None and Path(storage).is_file():
        existing = [s.study_name for s in optuna.study.get_all_study_summaries(url)]
    if study_name in existing and not resume:
        raise ValueError(f"storage {str(storage)!r} already holds study {study_name!r}; pass resume=True to "
                         "continue it, or use another file")
    study = optuna.create_study(study_name=study_name, storage=url, directions=directions, sampler=optuna_sampler,
                                load_if_exists=resume)
    if resume and study_name in existing:
        recorded = study.user_attrs.get("fingerprint")
        if recorded != study_fingerprint:
            raise ValueError(f"resume: the study in {str(storage)!r} was made with other settings (space, "
                             "objectives, constraints, roads, sampler, seed or batch size differ); start a new study")
        _recover_interrupted(study)
    else:
        study.set_user_attr("fingerprint", study_fingerprint)
        study.set_user_attr("objectives", [o.label for o in parsed_objectives])
        study.set_user_attr("constraints", [c.label for c in parsed_constraints])

    reference_rows = simulate_references(references, reference_plant, damper, tuning_roads, simulation)
    reference_metrics = {row.label: dict(row.metrics) for row in reference_rows}

    def make_task(index: int, values: Mapping[str, Any], road_set: tuple) -> PointTask | str:
        try:
            point_spec = patched_spec(document, parameters, values, source=f"trial {index}")
        except DesignFileError as error:
            field_text = f"{error.field}: " if error.field else ""
            return f"{field_text}{error.message}"
        return PointTask(index=index, parameters=dict(values), spec=point_spec, plant=plant, damper=damper,
                         roads=road_set, synth_options=dict(synth),
                         hinf_options={**hinf, **controller_options(parameters, values)}, simulation=dict(simulation))

    def finish(trial: Any, outcome: Mapping[str, Any]) -> str:
        """Tell Optuna a trial's outcome; returns its state."""
        row = {key: value for key, value in outcome.items() if key not in ("parameters", "index")}
        if outcome.get("status") != OK:
            trial.set_user_attr("stage", outcome.get("stage") or "evaluation")
            trial.set_user_attr("error", f"{outcome.get('error_type')}: {outcome.get('error_message')}")
            trial.set_user_attr("row", _json_safe(row))
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            return FAIL
        try:
            values = objective_values(parsed_objectives, outcome["metrics"], reference_metrics)
            limits = constraint_values(parsed_constraints, outcome, reference_metrics)
        except ValueError as error:
            trial.set_user_attr("stage", "objectives")
            trial.set_user_attr("error", f"ValueError: {error}")
            trial.set_user_attr("row", _json_safe(row))
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            return FAIL
        trial.set_user_attr("constraints", limits)
        for constraint, limit in zip(parsed_constraints, limits):
            trial.set_constraint(constraint.label, limit)
        trial.set_user_attr("row", _json_safe(row))
        study.tell(trial, values)
        return COMPLETE

    finished = _finished_count(study)
    failures = sum(1 for t in study.get_trials(deepcopy=False)
                   if t.state == optuna.trial.TrialState.FAIL and "stage" in t.user_attrs)
    budget = n_trials if n_trials is not None else math.inf
    with tqdm(total=None if n_trials is None else n_trials, initial=finished, desc="tune", unit="trial",
              disable=not progress) as bar:
        while finished < budget and (timeout is None or time.perf_counter() - started < timeout):
            count = int(min(batch_size, budget - finished))
            batch = [study.ask() for _ in range(count)]
            tasks: list[tuple[Any, PointTask | str]] = []
            for trial in batch:
                values = suggest(trial, parameters)
                tasks.append((trial, make_task(trial.number, values, tuning_roads)))
            outcomes = _evaluate_batch([task for _, task in tasks], executor)
            for (trial, task), outcome in zip(tasks, outcomes, strict=True):
                if isinstance(task, str):
                    outcome = {"status": FAILED, "stage": "weights", "error_type": "DesignFileError",
                               "error_message": task, "metrics": {}}
                state = finish(trial, outcome)
                failures += state == FAIL
                finished += 1
                bar.update(1)
            bar.set_postfix(failed=failures, best=_best_text(study, len(parsed_objectives)), refresh=False)

    records = tuple(r for r in (_record(t, parameters) for t in study.get_trials(deepcopy=False)) if r is not None)
    best = best_trials(records, len(parsed_objectives))
    validation: tuple[DesignEvaluation, ...] = ()
    all_roads = tuning_roads + held_out
    validated_references = dict(reference_metrics)
    if held_out:
        for row in simulate_references(references, reference_plant, damper, held_out, simulation):
            validated_references[row.label] = {**validated_references[row.label], **row.metrics}
    designs = [(BASE_LABEL, None, spec, {})] + [
        (f"trial_{t.number}", t.number, patched_spec(document, parameters, t.values, source=f"trial {t.number}"),
         controller_options(parameters, t.values)) for t in _choose_for_validation(best, validate_top)]
    if validate_top > 0:
        tasks = [PointTask(index=i, parameters={}, spec=design_spec, plant=plant, damper=damper, roads=all_roads,
                           synth_options=dict(synth), hinf_options={**hinf, **options}, simulation=dict(simulation))
                 for i, (_, _, design_spec, options) in enumerate(designs)]
        outcomes = _evaluate_batch(tasks, executor)
        validation = tuple(DesignEvaluation(label, number, design_spec, outcome)
                           for (label, number, design_spec, _), outcome in zip(designs, outcomes, strict=True))
    settings = {"sampler": sampler_name, "sampler_options": _json_safe(dict(sampler_options or {})), "seed": seed,
                "batch_size": batch_size, "n_trials": n_trials, "timeout": timeout, "validate_top": validate_top,
                "simulation": simulation, "synth_options": _json_safe(synth), "hinf_options": _json_safe(hinf),
                "references": labels, "fingerprint": study_fingerprint}
    return TuneResult(study_name=study_name, storage=None if storage is None else str(storage), base=spec,
                      parameters=parameters, objectives=parsed_objectives, constraints=parsed_constraints,
                      trials=records, best=best, tuning_roads=tuple(r.name for r in tuning_roads),
                      validation_roads=tuple(r.name for r in held_out), references=validated_references,
                      validation=validation, vehicle=vehicle_name, elapsed=time.perf_counter() - started,
                      settings=settings, study=study)


def _best_text(study: Any, n_objectives: int) -> str:
    import optuna

    feasible = [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
                if all(c <= 0 for c in t.user_attrs.get("constraints", ()))]
    if not feasible:
        return "-"
    if n_objectives == 1:
        return f"{min(t.values[0] for t in feasible):.4g}"
    return "/".join(f"{min(t.values[k] for t in feasible):.3g}" for k in range(n_objectives))


def _evaluate_batch(tasks: Sequence[PointTask | str], executor: concurrent.futures.Executor | None) -> list[dict]:
    """Outcomes of a batch in task order; a string task (invalid weights) is passed through as None."""
    outcomes: list[Any] = [None] * len(tasks)
    if executor is None:
        for i, task in enumerate(tasks):
            if not isinstance(task, str):
                outcomes[i] = evaluate_point(task)
        return outcomes
    futures = {executor.submit(evaluate_point, task): i for i, task in enumerate(tasks) if not isinstance(task, str)}
    try:
        for future in concurrent.futures.as_completed(futures):
            i = futures[future]
            try:
                outcomes[i] = future.result()
            except Exception as error:  # noqa: BLE001 -- the worker died (e.g. BrokenProcessPool)
                outcomes[i] = {"status": FAILED, "stage": "executor", "error_type": type(error).__name__,
                               "error_message": str(error) or repr(error), "metrics": {}}
    finally:
        for future in futures:
            future.cancel()
    return outcomes


def trial_weights_document(result: TuneResult, record: TrialRecord) -> dict[str, Any]:
    """The weights document of a trial (the base with the trial's fields), as plain data for YAML."""
    spec = result.best_spec(record)
    return copy.deepcopy(spec.model_dump(mode="json", exclude_unset=True))
