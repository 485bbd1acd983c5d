"""A point of a weights space evaluated in the semi-active loop: synthesize, certify, simulate, measure.

This is the one idea the sweep (:mod:`experiments.weightspace.sweeper`) and the
tuning study (:mod:`experiments.weightspace.tuner`) share. A point is the base
weights file with some fields replaced (:mod:`experiments.weightspace.space`);
:func:`evaluate_point` applied to its :class:`PointTask` (plain picklable
data, so any executor can ship it) returns a plain dict:

1. synthesized (:func:`synthesis.synthesize`: gamma, gamma_opt and the
   independent certificate; the controller's fastest pole),
2. simulated with the harness (:func:`experiments.harness.simulate`) as an
   H-infinity controller of :mod:`controllers.hinf` (by default the paper's
   model-following scheme, P_m the point's design model; see
   :func:`hinf_controller`) on every road, and
3. measured (:func:`experiments.metrics.ride_metrics`).

A point that fails (infeasible LMI, failed certificate, a simulation the
harness rejects, ...) returns its stage, error type and message; it never
raises. :func:`run_tasks` runs tasks serially or on any
:class:`concurrent.futures.Executor` (:func:`process_pool`, a
``ThreadPoolExecutor``, a ``dask.distributed`` client's executor) and returns
the outcomes in task order. The ``resolve_*`` functions turn user arguments
(road mappings, a vehicle entry, simulation settings, reference controllers)
into validated objects, raising ``ValueError`` naming the argument.
"""

from __future__ import annotations

import concurrent.futures
import copy
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import TypeAdapter, ValidationError

from experiments.config import (BuiltVehicle, ControllerConfig, DamperConfig, RoadConfig, SimulationConfig,
                                VehicleConfig, build_road, build_vehicle)
from experiments.weightspace.space import check_disjoint, set_field
from experiments.weightspace.table import FAILED, OK, ReferenceRow
from synthesis.design import DesignFileError, DesignSpec, design_from_dict, load_design

__all__ = ["DEFAULT_REFERENCES", "DEFAULT_SIMULATION", "FAILED", "HINF_SOURCE_PARAMETERS", "OK", "PointTask", "WORKER_PRELOAD", "base_spec",
           "check_hinf_options", "check_options", "evaluate_point", "hinf_controller", "point_specs", "process_pool",
           "resolve_executor", "resolve_references", "resolve_roads", "resolve_simulation", "resolve_vehicle",
           "run_tasks", "simulate_references"]

#: Reference controllers simulated beside the sweep by default (registry names, default parameters).
DEFAULT_REFERENCES = ("passive", "add", "pdd")

#: Simulation settings used where ``sim_options`` is silent (the paper's 5 s at 10 kHz, 1 kHz controller).
DEFAULT_SIMULATION = {"duration": 5.0, "dt": 1e-4, "controller_dt": 1e-3, "engine": "casadi"}

#: Modules a :func:`process_pool` worker starts with already imported.
WORKER_PRELOAD = ("experiments.weightspace.evaluation", "synthesis.hinfsyn", "synthesis.certificate", "controllers",
                  "experiments.harness.casadi_engine", "experiments.metrics")

#: Parameters of the ``hinf`` controller that the sweep supplies itself.
HINF_SOURCE_PARAMETERS = ("design", "controller")


@dataclass(frozen=True)
class PointTask:
    """Everything one point needs, as picklable data (what an executor ships to a worker).

    Attributes
    ----------
    index : int
        Position of the point.
    parameters : dict
        Field path -> value of the point (copied into the row).
    spec : DesignSpec
        The validated weights of the point.
    plant : object or None
        Simulated plant; None simulates the point's own design plant.
    damper : plants.SemiActiveDamper
    roads : tuple
        Road objects (:mod:`plants.roads`), names unique.
    synth_options : dict
        Keyword options of :func:`synthesis.synthesize`.
    hinf_options : dict
        Parameters of the ``hinf`` controller besides ``design`` (``scheme``, ``discretize``, ...).
    simulation : dict
        ``duration``, ``dt``, ``controller_dt``, ``engine``.
    """

    index: int
    parameters: dict
    spec: DesignSpec
    plant: Any
    damper: Any
    roads: tuple
    synth_options: dict
    hinf_options: dict
    simulation: dict


def _error_fields(stage: str, error: BaseException) -> dict[str, Any]:
    message = str(error).strip() or repr(error)
    return {"status": FAILED, "stage": stage, "error_type": type(error).__name__, "error_message": message}


def _finite_or_none(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _fastest_pole(K: Any) -> float | None:
    """Largest |pole| of the controller [rad/s] (what an ECU's sample rate must resolve); None if static."""
    import numpy as np

    A = np.asarray(getattr(K, "A", np.zeros((0, 0))), dtype=float)
    return float(np.abs(np.linalg.eigvals(A)).max()) if A.size else None


def resolve_executor(executor: Any) -> concurrent.futures.Executor | None:
    """``executor`` as a :class:`concurrent.futures.Executor` (a ``dask.distributed`` Client gives its own).

    Raises
    ------
    ValueError
        Anything else than None, an executor or a client.
    """
    if executor is not None and not isinstance(executor, concurrent.futures.Executor) \
            and callable(getattr(executor, "get_executor", None)):
        executor = executor.get_executor()  # a dask.distributed Client: its concurrent.futures face
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise ValueError(f"executor must be a concurrent.futures.Executor (with submit), got {executor!r}")
    return executor


def hinf_controller(plant: Any, damper: Any, record: Any, model_plant: Any, options: Mapping[str, Any]) -> Any:
    """The H-infinity controller of a point (:mod:`controllers.hinf`).

    ``options`` are the registry's ``hinf`` parameters besides the source
    (``scheme``, ``discretize``, ``sample_time``, ``nominal_damping``). In the
    model-following scheme P_m is ``model_plant.linear_model(c_nom)``, the
    design model of the weights, also when the simulated ``plant`` differs
    (the paper's P_m is the controller's own model); the registry's builder
    would take P_m from the simulated plant.
    """
    from controllers.hinf import SCHEMES, HinfDirect, HinfModelFollowing

    options = dict(options)
    scheme = options.pop("scheme", "model_following")
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    if scheme == "model_following":
        return HinfModelFollowing(plant, damper, record, model_plant=model_plant, **options)
    return HinfDirect(plant, damper, record, **options)


def evaluate_point(task: PointTask) -> dict[str, Any]:
    """Synthesize, simulate and measure one point; never raises for a failure of the point itself.

    Returns
    -------
    dict
        The fields of :class:`~experiments.weightspace.table.SweepRow` (plain data,
        so that it crosses process boundaries).
    """
    from controllers.hinf import record_from_design
    from experiments.harness import SimulationCase, simulate
    from experiments.metrics import ride_metrics
    from synthesis.design import synthesize

    row: dict[str, Any] = {"index": task.index, "parameters": copy.deepcopy(task.parameters), "status": OK,
                           "metrics": {}}
    start = time.perf_counter()
    try:
        design = synthesize(task.spec, **task.synth_options)
    except Exception as error:  # noqa: BLE001 -- a failed point is data, not a crash of the sweep
        row.update(_error_fields("synthesis", error), synthesis_time=time.perf_counter() - start)
        return row
    result = design.result
    certificate = getattr(result, "certificate", None)
    row.update(gamma=_finite_or_none(result.gamma), gamma_opt=_finite_or_none(getattr(result, "gamma_opt", None)),
               certified_norm=_finite_or_none(result.certified_norm),
               certified=bool(getattr(certificate, "certified", True)),
               controller_fastest_pole=_fastest_pole(result.K), synthesis_time=time.perf_counter() - start)
    start = time.perf_counter()
    plant = design.generalized_plant.plant if task.plant is None else task.plant
    stage = "controller"
    try:
        controller = hinf_controller(plant, task.damper, record_from_design(design), design.generalized_plant.plant,
                                     task.hinf_options)
        stage = "simulation"
        simulation = task.simulation
        cases = [SimulationCase(plant=plant, damper=task.damper, controller=controller, road=road,
                                duration=simulation["duration"], dt=simulation["dt"],
                                controller_dt=simulation["controller_dt"], name=f"point_{task.index}/{road.name}")
                 for road in task.roads]
        results = simulate(cases, engine=simulation["engine"], jit=simulation.get("jit", False))
        stage = "metrics"
        row["metrics"] = {road.name: ride_metrics(outcome) for road, outcome in zip(task.roads, results, strict=True)}
    except Exception as error:  # noqa: BLE001
        row.update(_error_fields(stage, error), metrics={})
    row["simulation_time"] = time.perf_counter() - start
    return row


def process_pool(max_workers: int | None = None) -> concurrent.futures.ProcessPoolExecutor:
    """A process pool suited to sweeps on one machine (use it as a context manager).

    Workers are forked from a ``forkserver`` that has imported
    :data:`WORKER_PRELOAD` once. Plain ``fork`` of a process that has already
    run CasADi and Clarabel hung its workers here (measured: the 2x2 test grid
    never finished), and ``spawn`` re-imports everything in every worker
    (measured on the 2x2 grid, 2 workers: 9.4 s with spawn, 3.1 s with this
    pool, 2.9 s serial in a warm process).

    Parameters
    ----------
    max_workers : int or None
        Number of worker processes (None: ``os.cpu_count()``).
    """
    import multiprocessing

    if max_workers is not None and (isinstance(max_workers, bool) or not isinstance(max_workers, int)
                                    or max_workers < 1):
        raise ValueError(f"max_workers must be an integer >= 1 or None, got {max_workers!r}")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(WORKER_PRELOAD))
    return concurrent.futures.ProcessPoolExecutor(max_workers=max_workers, mp_context=context)


# ----------------------------------------------------------------------------- inputs
def base_spec(base_weights: Any) -> DesignSpec:
    if isinstance(base_weights, DesignSpec):
        return base_weights
    if isinstance(base_weights, (str, os.PathLike)):
        return load_design(base_weights)
    if isinstance(base_weights, Mapping):
        return design_from_dict(base_weights, source="base_weights")
    raise ValueError(f"base_weights must be a weights file path, a DesignSpec or a mapping, got "
                     f"{type(base_weights).__name__}")


def _pydantic_message(error: ValidationError, where: str) -> str:
    problems = []
    for detail in error.errors(include_url=False):
        loc = "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in detail["loc"]
                      if not (isinstance(part, str) and part in _ROAD_AND_VEHICLE_KINDS))
        message = detail["msg"].removeprefix("Value error, ")
        if detail["type"] == "extra_forbidden":
            message = "unknown key"
        problems.append(f"{where}{loc}: {message}")
    return "; ".join(problems)


_ROAD_ADAPTER = TypeAdapter(RoadConfig)
_VEHICLE_ADAPTER = TypeAdapter(VehicleConfig)
_ROAD_AND_VEHICLE_KINDS = frozenset({"bump", "pothole", "step", "iso8608", "csv", "paper_figure5", "paper_figure9",
                                     "quarter_car", "six_axle", "multi_axle"})


def resolve_roads(roads: Any, *, base_dir: str | os.PathLike | None = None) -> tuple:
    """Road objects from road objects or road mappings of :mod:`experiments.config` (``{kind: bump, ...}``).

    Raises
    ------
    ValueError
        ``roads[i]...`` naming the field, or duplicate road names.
    """
    if isinstance(roads, (str, bytes, Mapping)) or not isinstance(roads, Sequence) or not roads:
        raise ValueError("roads must be a non-empty list of roads (plants.roads objects or mappings such as "
                         "{kind: bump, height: 0.05, length: 2, position: 2, speed: 10})")
    built = []
    for index, road in enumerate(roads):
        if isinstance(road, Mapping):
            try:
                config = _ROAD_ADAPTER.validate_python(dict(road), context={"base_dir": base_dir})
            except ValidationError as error:
                raise ValueError(_pydantic_message(error, f"roads[{index}]")) from None
            try:
                road = build_road(config).road
            except ValueError as error:
                raise ValueError(f"roads[{index}]: {error}") from None
        elif not hasattr(road, "wheel_displacements") or not isinstance(getattr(road, "name", None), str):
            raise ValueError(f"roads[{index}] must be a road (with name and wheel_displacements) or a road mapping, "
                             f"got {road!r}")
        built.append(road)
    names = [road.name for road in built]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ValueError(f"roads: duplicate road name(s) {duplicates}; give each road a distinct name")
    return tuple(built)


def resolve_vehicle(vehicle: Any, spec: DesignSpec) -> tuple[str, Any, Any]:
    """``(name, plant or None, damper)``; None means the design's own plant with the paper's damper."""
    if vehicle is None:
        from plants.damper import SemiActiveDamper

        plant = spec.plant.build()
        return plant.name, None, SemiActiveDamper(**DamperConfig().model_dump(), name=f"{plant.name}_damper")
    if isinstance(vehicle, Mapping):
        try:
            config = _VEHICLE_ADAPTER.validate_python(dict(vehicle))
        except ValidationError as error:
            raise ValueError(_pydantic_message(error, "vehicle")) from None
        try:
            vehicle = build_vehicle(config)
        except ValueError as error:
            raise ValueError(f"vehicle: {error}") from None
    if not isinstance(vehicle, BuiltVehicle):
        raise ValueError(f"vehicle must be None (the design's plant), a vehicle mapping ({{kind: quarter_car, ...}}) "
                         f"or an experiments.config.BuiltVehicle, got {type(vehicle).__name__}")
    design_plant = spec.plant.build()
    if tuple(vehicle.plant.corners) != tuple(design_plant.corners):
        raise ValueError(f"vehicle: {vehicle.name!r} has corners {tuple(vehicle.plant.corners)} but the weights "
                         f"design a controller for {design_plant.name!r} with corners {tuple(design_plant.corners)}")
    return vehicle.name, vehicle.plant, vehicle.damper


def resolve_simulation(sim_options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Simulation settings (:class:`experiments.config.SimulationConfig`) over :data:`DEFAULT_SIMULATION`."""
    if sim_options is not None and not isinstance(sim_options, Mapping):
        raise ValueError(f"sim_options must be a mapping (duration, dt, controller_dt, engine), got "
                         f"{type(sim_options).__name__}")
    try:
        config = SimulationConfig.model_validate({**DEFAULT_SIMULATION, **dict(sim_options or {})})
    except ValidationError as error:
        raise ValueError(_pydantic_message(error, "sim_options")) from None
    return config.model_dump()


def resolve_references(include_reference: Any, plant: Any, damper: Any) -> tuple[tuple[str, str, dict, Any], ...]:
    """``(label, name, params, controller)`` of every reference, built (so bad parameters raise now).

    Entries are registry names or mappings ``{name, params, label}``
    (:class:`experiments.config.ControllerConfig`).
    """
    import controllers

    if include_reference is None:
        return ()
    if isinstance(include_reference, (str, Mapping)) or not isinstance(include_reference, Sequence):
        raise ValueError(f"include_reference must be a sequence of controller names or mappings {{name, params, "
                         f"label}}, got {include_reference!r}")
    built = []
    for index, entry in enumerate(include_reference):
        data = {"name": entry} if isinstance(entry, str) else entry
        if not isinstance(data, Mapping):
            raise ValueError(f"include_reference[{index}] must be a controller name or a mapping, got {entry!r}")
        try:
            config = ControllerConfig.model_validate(dict(data))
        except ValidationError as error:
            raise ValueError(_pydantic_message(error, f"include_reference[{index}]")) from None
        if config.name == "hinf":
            raise ValueError(f"include_reference[{index}]: 'hinf' is what the sweep varies; references are "
                             f"other laws ({', '.join(DEFAULT_REFERENCES)}, ...)")
        try:
            controller = controllers.build(config.name, dict(config.params), plant, damper)
        except ValueError as error:
            raise ValueError(f"include_reference[{index}] ({config.label}): {error}") from None
        built.append((config.label, config.name, dict(config.params), controller))
    labels = [label for label, *_ in built]
    duplicates = sorted({label for label in labels if labels.count(label) > 1})
    if duplicates:
        raise ValueError(f"include_reference: duplicate label(s) {duplicates}")
    return tuple(built)


def check_options(options: Any, name: str, valid: Sequence[str]) -> dict[str, Any]:
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"{name} must be a mapping of option -> value, got {type(options).__name__}")
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise ValueError(f"{name}: unknown option(s) {unknown}; valid: {', '.join(valid)}")
    return dict(options)


def check_hinf_options(spec: DesignSpec, plant: Any, damper: Any, hinf_options: Mapping[str, Any]) -> None:
    """Build the ``hinf`` controller once with a placeholder K so that bad option values raise now.

    The placeholder has the design's measurements, controls and ``c_nom``
    (one stable state, zero gains); nothing is synthesized.
    """
    import control
    import numpy as np

    from synthesis.design import build_generalized_plant
    from synthesis.export import ControllerRecord

    generalized = build_generalized_plant(spec)
    n_y, n_u = len(generalized.measurements), len(generalized.controls)
    placeholder = control.ss(-np.eye(1), np.zeros((1, n_y)), np.zeros((n_u, 1)), np.zeros((n_u, n_y)),
                             inputs=list(generalized.measurements), outputs=list(generalized.controls))
    record = ControllerRecord.from_statespace(placeholder, c_nom=generalized.c_nom,
                                              plant_name=generalized.plant.name)
    try:
        hinf_controller(generalized.plant if plant is None else plant, damper, record, generalized.plant,
                        hinf_options)
    except ValueError as error:
        raise ValueError(f"hinf_options: {error}") from None


def point_specs(spec: DesignSpec, points: Sequence[Mapping[str, Any]], paths: Sequence[Any]) -> tuple[DesignSpec, ...]:
    """The validated weights of every point (the base with the swept fields replaced).

    Raises
    ------
    ValueError
        An unknown path (naming what is valid at that level), or a point whose
        weights are invalid (naming the point, its values and the field).
    """
    document = spec.model_dump(mode="json", exclude_unset=True)
    if points:
        check_disjoint(document, paths, points[0])
    specs = []
    for index, point in enumerate(points):
        patched = copy.deepcopy(document)
        for path in paths:
            set_field(patched, path, point[path.text])
        try:
            specs.append(design_from_dict(patched, source=f"sweep point {index}"))
        except DesignFileError as error:
            values = ", ".join(f"{key}={value!r}" for key, value in point.items())
            raise ValueError(f"sweep point {index} ({values}) gives invalid weights: {error.field}: "
                             f"{error.message}" if error.field else
                             f"sweep point {index} ({values}) gives invalid weights: {error.message}") from None
    return tuple(specs)


def simulate_references(references: Sequence[tuple[str, str, dict, Any]], plant: Any, damper: Any,
                         roads: Sequence[Any], simulation: Mapping[str, Any]) -> tuple[ReferenceRow, ...]:
    """Every reference on every road (one batch per road); a failure here is an error of the inputs."""
    from experiments.harness import SimulationCase, simulate
    from experiments.metrics import ride_metrics

    if not references:
        return ()
    metrics: dict[str, dict[str, dict[str, float]]] = {label: {} for label, *_ in references}
    for road in roads:
        cases = [SimulationCase(plant=plant, damper=damper, controller=controller, road=road,
                                duration=simulation["duration"], dt=simulation["dt"],
                                controller_dt=simulation["controller_dt"], name=f"{label}/{road.name}")
                 for label, _, _, controller in references]
        results = simulate(cases, engine=simulation["engine"], jit=simulation.get("jit", False))
        for (label, *_), outcome in zip(references, results, strict=True):
            try:
                metrics[label][road.name] = ride_metrics(outcome)
            except ValueError as error:
                raise ValueError(f"reference {label} on road {road.name}: {error}") from None
    return tuple(ReferenceRow(label=label, controller=name, params=params, metrics=metrics[label])
                 for label, name, params, _ in references)


def run_tasks(tasks: Sequence[PointTask], executor: concurrent.futures.Executor | None, progress: bool,
              desc: str = "points") -> list[dict[str, Any]]:
    """Outcomes of every task, in task order."""
    from tqdm.auto import tqdm

    outcomes: list[dict[str, Any] | None] = [None] * len(tasks)
    if executor is None:
        with tqdm(total=len(tasks), desc=desc, unit="point", disable=not progress) as bar:
            for task in tasks:
                outcomes[task.index] = evaluate_point(task)
                bar.update(1)
        return outcomes  # type: ignore[return-value]
    futures: dict[concurrent.futures.Future, PointTask] = {}
    try:
        for task in tasks:
            futures[executor.submit(evaluate_point, task)] = task
        with tqdm(total=len(tasks), desc=desc, unit="point", disable=not progress) as bar:
            for future in concurrent.futures.as_completed(futures):
                task = futures[future]
                try:
                    outcomes[task.index] = future.result()
                except Exception as error:  # noqa: BLE001 -- the worker died (e.g. BrokenProcessPool)
                    outcomes[task.index] = {"index": task.index, "parameters": dict(task.parameters),
                                            "metrics": {}, **_error_fields("executor", error)}
                bar.update(1)
    finally:
        for future in futures:
            future.cancel()  # no-op for finished tasks; stops queued ones on an interrupt
    return outcomes  # type: ignore[return-value]
