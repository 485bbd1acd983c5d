"""Experiment YAML: the schema (pydantic, unknown keys rejected), loading, and building the objects.

An experiment runs every vehicle on every road with every controller::

    name: quarter_car_comfort
    description: Paper quarter car on the Figure 5 road and an ISO 8608 class C road.
    vehicles:
      - kind: quarter_car            # paper values unless overridden
        damper: {c_min: 2000, c_max: 40000, bandwidth_hz: null}
    roads:
      - kind: paper_figure5
      - kind: iso8608
        road_class: C
        length: 100
        speed: 20
        seed: 1
    controllers:
      - {name: passive, params: {c: 5000}, label: passive_5000}
      - {name: add}
    simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3, engine: casadi}

Vehicle kinds: ``quarter_car`` (fields of :class:`plants.QuarterCar`, paper
values by default), ``six_axle`` (the paper's 6-axle vehicle; any field of
:class:`plants.MultiAxleVehicle` can be overridden, e.g. ``pitch_inertia``),
``multi_axle`` (every field of :class:`plants.MultiAxleVehicle` given). Each
vehicle has a ``damper`` (:class:`plants.SemiActiveDamper`, the paper's by
default).

Road kinds and their fields (those of :mod:`plants.roads`): ``bump`` /
``pothole`` (:class:`plants.roads.CosineBump`), ``step``, ``iso8608``,
``csv`` (:meth:`plants.roads.ProfileRoad.from_csv`; a relative ``path`` is
relative to the YAML file's folder), ``paper_figure5``, ``paper_figure9``.

Controllers: ``name`` from the registry of :func:`controllers.build`,
``params`` passed to it, optional ``label`` (default: the name; labels must
be unique). File parameters (``hinf``'s ``design`` and ``controller``) are
resolved like CSV paths, against the YAML file's folder, and must exist when
the file is loaded; ``design`` may instead name a shipped weights file
(``design: quarter_car``). Names of vehicles, roads and controller labels
appear in results.json and in plot file names: letters, digits and ``_ . + -``.

:func:`load_experiment` validates the file completely and raises a
:class:`ValueError` naming the field path (``roads[1].speed: Input should be
greater than 0``); :func:`build_experiment` then constructs the plants,
dampers, roads and controllers, with errors prefixed the same way.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import (BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator,
                      model_validator)

from plants import PAPER_PITCH_INERTIA, PAPER_ROLL_INERTIA, MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import PAPER_STAND_IN_SPEED
from plants.validation import unique_key_loader, yaml_problem

#: Pattern of names used in results and file names.
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.+\-]*$"

Name = Annotated[str, Field(pattern=NAME_PATTERN, max_length=80)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
PerAxle = Union[Positive, list[Positive]]


class _Strict(BaseModel):
    """Base of every schema model: unknown keys, coercions from strings and NaN/inf are errors."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


# -- vehicles ------------------------------------------------------------------------------

class DamperConfig(_Strict):
    """Semi-active damper (:class:`plants.SemiActiveDamper`); the paper's by default."""

    c_min: NonNegative = 2000.0
    c_max: Positive = 40_000.0
    bandwidth_hz: Positive | None = None

    @model_validator(mode="after")
    def _ordered(self) -> DamperConfig:
        if self.c_min > self.c_max:
            raise ValueError(f"c_min ({self.c_min}) must be <= c_max ({self.c_max})")
        return self


class QuarterCarConfig(_Strict):
    """Quarter car (:class:`plants.QuarterCar`), paper §IV.A values by default."""

    kind: Literal["quarter_car"]
    name: Name = "quarter_car"
    sprung_mass: Positive = 2250.0
    unsprung_mass: Positive = 200.0
    suspension_stiffness: Positive = 180_000.0
    tire_stiffness: Positive = 500_000.0
    damper: DamperConfig = Field(default_factory=DamperConfig)


class SixAxleConfig(_Strict):
    """The paper's 6-axle vehicle (§IV.B) with optional overrides of any parameter."""

    kind: Literal["six_axle"]
    name: Name = "six_axle"
    sprung_mass: Positive | None = None
    pitch_inertia: Positive = PAPER_PITCH_INERTIA
    roll_inertia: Positive = PAPER_ROLL_INERTIA
    axle_positions: list[float] | None = None
    cg_position: float | None = None
    track_width: Positive | None = None
    suspension_stiffness: PerAxle | None = None
    tire_stiffness: PerAxle | None = None
    unsprung_mass: PerAxle | None = None
    cg_lateral_offset: float | None = None
    damper: DamperConfig = Field(default_factory=DamperConfig)

    @model_validator(mode="after")
    def _fill_from_paper(self) -> SixAxleConfig:
        # Unset parameters take the paper preset's values, so the resolved
        # configuration written to results.json lists every number used.
        preset = MultiAxleVehicle.paper_six_axle()
        for key in ("sprung_mass", "axle_positions", "cg_position", "track_width", "suspension_stiffness",
                    "tire_stiffness", "unsprung_mass", "cg_lateral_offset"):
            if getattr(self, key) is None:
                value = getattr(preset, key)
                object.__setattr__(self, key, list(value) if isinstance(value, tuple) else value)
        return self


class MultiAxleConfig(_Strict):
    """A multi-axle vehicle (:class:`plants.MultiAxleVehicle`), every parameter given."""

    kind: Literal["multi_axle"]
    name: Name = "multi_axle"
    sprung_mass: Positive
    pitch_inertia: Positive
    roll_inertia: Positive
    axle_positions: list[float] = Field(min_length=1)
    cg_position: float
    track_width: Positive
    suspension_stiffness: PerAxle
    tire_stiffness: PerAxle
    unsprung_mass: PerAxle
    cg_lateral_offset: float = 0.0
    damper: DamperConfig = Field(default_factory=DamperConfig)


VehicleConfig = Annotated[Union[QuarterCarConfig, SixAxleConfig, MultiAxleConfig], Field(discriminator="kind")]


# -- roads ---------------------------------------------------------------------------------

Track = Literal["both", "left", "right"]


class BumpConfig(_Strict):
    """Cosine bump (:class:`plants.roads.CosineBump`)."""

    kind: Literal["bump"]
    name: Name = "bump"
    height: float
    length: Positive
    position: float
    speed: Positive
    track: Track = "both"


class PotholeConfig(_Strict):
    """Cosine pothole (:meth:`plants.roads.CosineBump.pothole`)."""

    kind: Literal["pothole"]
    name: Name = "pothole"
    depth: Positive
    length: Positive
    position: float
    speed: Positive
    track: Track = "both"


class StepConfig(_Strict):
    """Step (:class:`plants.roads.Step`)."""

    kind: Literal["step"]
    name: Name = "step"
    height: float
    position: float
    speed: Positive
    rise_length: NonNegative = 0.0
    track: Track = "both"


class ISO8608Config(_Strict):
    """ISO 8608 random road (:class:`plants.roads.ISO8608Road`); give road_class or gd_n0."""

    kind: Literal["iso8608"]
    name: Name | None = None
    road_class: Literal["A", "B", "C", "D", "E", "F", "G", "H"] | None = None
    gd_n0: Positive | None = None
    length: Positive = 100.0
    speed: Positive = 20.0
    seed: int = Field(0, ge=0)
    n_min: Positive = 0.011
    n_max: Positive = 2.83
    n_sinusoids: int | None = Field(None, ge=1)
    waviness: Positive = 2.0
    right_track: Literal["identical", "independent", "coherent"] = "identical"
    coherence_length: Positive = 2.0
    fade_length: NonNegative = 2.0

    @model_validator(mode="after")
    def _one_level(self) -> ISO8608Config:
        if (self.road_class is None) == (self.gd_n0 is None):
            raise ValueError("give exactly one of road_class (ISO 8608 class 'A'..'H') and gd_n0 [1e-6 m^3]")
        if self.name is None:
            object.__setattr__(self, "name", f"iso8608_{self.road_class or 'custom'}")
        return self


def resolve_input_file(value: str, base_dir: str | None, *, what: str = "file") -> str:
    """Absolute path of an input file named in a YAML file; relative to ``base_dir``.

    Raises
    ------
    ValueError
        ``"<what> not found: <absolute path>"`` if there is no such file (pydantic
        prefixes the field path).
    """
    path = Path(value).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    try:
        path = path.resolve()
    except (RuntimeError, OSError) as error:  # a symlink loop (RuntimeError before Python 3.13)
        raise ValueError(f"{what} {str(path)!r} cannot be resolved ({error})") from None
    if path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a folder, not a file")
    if not path.is_file():
        raise ValueError(f"{what} not found: {path}")
    return str(path)


class CsvRoadConfig(_Strict):
    """Road profile from a CSV file (:meth:`plants.roads.ProfileRoad.from_csv`)."""

    kind: Literal["csv"]
    name: Name | None = None
    path: str
    speed: Positive
    delimiter: str = Field(",", min_length=1, max_length=1)
    columns: dict[Literal["time", "distance", "left", "right"], str] | None = Field(
        None, description="Header name of each column to use (then other columns are ignored); default: "
                          "recognised by name (plants.roads.ProfileRoad.from_csv).")

    @field_validator("path")
    @classmethod
    def _resolve(cls, value: str, info: ValidationInfo) -> str:
        return resolve_input_file(value, (info.context or {}).get("base_dir"), what="file")

    @model_validator(mode="after")
    def _default_name(self) -> CsvRoadConfig:
        if self.name is None:
            object.__setattr__(self, "name", Path(self.path).stem)
        return self


class PaperFigure5Config(_Strict):
    """Stand-in for the paper's Figure 5 road (:func:`plants.roads.paper_figure5_road`)."""

    kind: Literal["paper_figure5"]
    name: Name = "paper_figure5"
    speed: Positive = PAPER_STAND_IN_SPEED


class PaperFigure9Config(_Strict):
    """Stand-in for the paper's Figure 9 roads (:func:`plants.roads.paper_figure9_road`)."""

    kind: Literal["paper_figure9"]
    name: Name = "paper_figure9"
    speed: Positive = PAPER_STAND_IN_SPEED


RoadConfig = Annotated[
    Union[BumpConfig, PotholeConfig, StepConfig, ISO8608Config, CsvRoadConfig, PaperFigure5Config,
          PaperFigure9Config],
    Field(discriminator="kind"),
]


# -- controllers and simulation --------------------------------------------------------------

class ControllerConfig(_Strict):
    """A controller from the registry of :func:`controllers.build`."""

    name: str
    params: dict[str, Any] = Field(default_factory=dict)
    label: Name | None = None

    @field_validator("name")
    @classmethod
    def _registered(cls, value: str) -> str:
        known = registered_controllers()
        if known is not None and value not in known:
            hint = difflib.get_close_matches(value, known, n=1)
            suggestion = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ValueError(f"unknown controller {value!r}{suggestion}; known: {', '.join(known)}")
        return value

    @model_validator(mode="after")
    def _default_label(self, info: ValidationInfo) -> ControllerConfig:
        valid = registered_parameters(self.name)
        if valid is not None:
            unknown = sorted(set(self.params) - set(valid))
            if unknown:
                raise ValueError(f"params: unknown parameter(s) {unknown} for controller {self.name!r}; "
                                 f"valid: {', '.join(valid) if valid else 'none'}")
        resolved = _resolve_file_parameters(self.name, self.params, (info.context or {}).get("base_dir"))
        if resolved != self.params:
            object.__setattr__(self, "params", resolved)
        if self.label is None:
            object.__setattr__(self, "label", self.name)
        return self


#: Controller parameters that name a file, by controller: resolved against the YAML's folder
#: and checked at load time. ``shipped`` lists the parameters that may instead give the name of
#: a shipped weights file (``synthesis/designs/<name>.yaml``, e.g. ``design: quarter_car``).
_FILE_PARAMETERS: dict[str, tuple[str, ...]] = {"hinf": ("design", "controller")}
_SHIPPED_NAME_PARAMETERS = frozenset({("hinf", "design")})


def _resolve_file_parameters(name: str, params: Mapping[str, Any], base_dir: str | None) -> dict[str, Any]:
    """``params`` with the file parameters of controller ``name`` made absolute (relative to ``base_dir``).

    A relative path is relative to ``base_dir`` (the experiment file's folder;
    the working folder when None), as CSV road paths are. For ``hinf``'s
    ``design``, a bare name that is not a file there but is a shipped design
    (``quarter_car``, ``six_axle``) is kept as the name.

    Raises
    ------
    pydantic_core.PydanticCustomError
        ``param_file`` errors, reported as ``controllers[i].params.<key>: ...``.
    """
    from pydantic_core import PydanticCustomError

    resolved = dict(params)
    for key in _FILE_PARAMETERS.get(name, ()):
        value = params.get(key)
        if value is None:
            continue
        if not isinstance(value, (str, os.PathLike)) or not str(value):
            raise PydanticCustomError("param_file", "{key}: {message}",
                                      {"key": key, "message": f"expected a file path (a string), got {value!r}"})
        path = Path(value).expanduser()
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        try:
            path = path.resolve()
        except (RuntimeError, OSError) as error:  # a symlink loop (RuntimeError before Python 3.13)
            raise PydanticCustomError("param_file", "{key}: {message}",
                                      {"key": key, "message": f"cannot resolve {str(path)!r} ({error})"}) from None
        if path.is_file():
            resolved[key] = str(path)
            continue
        shipped: tuple[str, ...] = ()
        if (name, key) in _SHIPPED_NAME_PARAMETERS:
            from synthesis.design import shipped_designs

            shipped = shipped_designs()
            if isinstance(value, str) and value in shipped:
                continue  # a shipped weights file by name; controllers.hinf resolves it
        where = "relative paths are relative to the experiment file's folder" if base_dir is not None \
            else "relative paths are relative to the working folder"
        also = f"; or the name of a shipped design: {', '.join(shipped)}" if shipped else ""
        raise PydanticCustomError("param_file", "{key}: {message}",
                                  {"key": key, "message": f"no such file {str(path)!r} ({where}{also})"})
    return resolved


class SimulationConfig(_Strict):
    """Time grid and engine of the harness (:class:`experiments.harness.SimulationCase`).

    ``duration`` [s] and ``controller_dt`` [s] (None: every step) are whole
    multiples of the integration step ``dt`` [s]; ``engine`` selects the
    compiled CasADi path or the NumPy reference; ``jit`` (CasADi only)
    compiles each loop structure to C once, cached on disk: seconds for the
    quarter car, many minutes for the 6-axle vehicle with an H-infinity K,
    then much faster runs. Worth it when many designs share one structure
    (same orders, sensors and nominal damping, which is a constant of the
    compiled loop), e.g. a sweep over weight gains.
    """

    duration: Positive
    dt: Positive = 1e-4
    controller_dt: Positive | None = 1e-3
    engine: Literal["casadi", "numpy"] = "casadi"
    jit: bool = False

    @model_validator(mode="after")
    def _consistent(self) -> SimulationConfig:
        from experiments.harness.case import check_step_count

        check_step_count(self.duration, self.dt)
        for field in ("duration", "controller_dt"):
            value = getattr(self, field)
            if value is None:
                continue
            steps = value / self.dt
            if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
                raise ValueError(f"{field} ({value} s) must be a whole multiple of dt ({self.dt} s)")
        if self.jit and self.engine != "casadi":
            raise ValueError(f"jit applies to engine 'casadi' only, got engine {self.engine!r}")
        return self


class ExperimentConfig(_Strict):
    """One experiment: every vehicle x road x controller, simulated with ``simulation``."""

    name: Name
    description: str = ""
    vehicles: list[VehicleConfig] = Field(min_length=1)
    roads: list[RoadConfig] = Field(min_length=1)
    controllers: list[ControllerConfig] = Field(min_length=1)
    simulation: SimulationConfig

    @model_validator(mode="after")
    def _unique_names(self) -> ExperimentConfig:
        for field, items, attribute in (("vehicles", self.vehicles, "name"), ("roads", self.roads, "name"),
                                        ("controllers", self.controllers, "label")):
            seen: dict[str, int] = {}
            for index, item in enumerate(items):
                value = getattr(item, attribute)
                if value in seen:
                    raise ValueError(f"{field}[{index}].{attribute}: duplicate {attribute} {value!r} (also "
                                     f"{field}[{seen[value]}]); give each entry a distinct {attribute}")
                seen[value] = index
        return self


# -- loading -------------------------------------------------------------------------------

def registered_controllers() -> tuple[str, ...] | None:
    """Names known to :func:`controllers.build`, or None while the registry does not exist."""
    import controllers

    names = getattr(controllers, "available", None)
    if callable(names):
        return tuple(names())
    return None


def registered_parameters(name: str) -> list[str] | None:
    """Parameter names of registered controller ``name`` (None if unknown or no registry)."""
    import controllers

    names = getattr(controllers, "parameter_names", None)
    known = registered_controllers()
    if not callable(names) or known is None or name not in known:
        return None
    return list(names(name))


class _UniqueKeyLoader(unique_key_loader()):
    """SafeLoader that rejects duplicate mapping keys (PyYAML silently keeps the last) and reads 1e-4 as a float."""


# PyYAML follows YAML 1.1, where ``3.6e4`` and ``1e-4`` without a dot or an
# exponent sign are strings; read them as floats, as YAML 1.2 (and users) do.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

_TAGGED_MODELS: dict[str, type[BaseModel]] = {
    typing.get_args(model.model_fields["kind"].annotation)[0]: model
    for union in (VehicleConfig, RoadConfig) for model in typing.get_args(typing.get_args(union)[0])
}

_KINDS: dict[str, tuple[str, ...]] = {
    field: tuple(typing.get_args(model.model_fields["kind"].annotation)[0]
                 for model in typing.get_args(typing.get_args(union)[0]))
    for field, union in (("vehicles", VehicleConfig), ("roads", RoadConfig))
}


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """Schema model that owns the last key of an error location (for unknown-key hints)."""
    model: type[BaseModel] | None = ExperimentConfig
    for part in loc[:-1]:
        if part in _TAGGED_MODELS:
            model = _TAGGED_MODELS[part]
            continue
        if isinstance(part, int) or model is None:
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        candidates = [a for a in _flatten(field.annotation) if isinstance(a, type) and issubclass(a, BaseModel)]
        model = candidates[0] if len(candidates) == 1 else None
    return model


def _flatten(annotation: Any) -> list:
    args = typing.get_args(annotation)
    if not args:
        return [annotation]
    return [leaf for arg in args for leaf in _flatten(arg)]


def _format_location(loc: tuple) -> str:
    text = ""
    previous_index = False
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
            previous_index = True
            continue
        if previous_index and part in _TAGGED_MODELS:  # the discriminated-union tag pydantic inserts
            previous_index = False
            continue
        text += f".{part}" if text else str(part)
        previous_index = False
    return text


def _describe(error: Mapping[str, Any]) -> str:
    loc = tuple(error["loc"])
    where = _format_location(loc) or "(top level)"
    if error["type"] == "extra_forbidden":
        model = _model_at(loc)
        allowed = sorted(model.model_fields) if model is not None else []
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        text = f"{where}: unknown key"
        if hint:
            text += f" (did you mean {hint[0]!r}?)"
        if allowed:
            text += f"; allowed keys: {', '.join(allowed)}"
        return text
    if error["type"] == "union_tag_not_found":
        kinds = _KINDS.get(str(loc[0]), ())
        return f"{where}.kind: Field required (one of {', '.join(repr(k) for k in kinds)})"
    if error["type"] == "union_tag_invalid":
        return f"{where}.kind: unknown kind {error['ctx']['tag']!r}; expected one of {error['ctx']['expected_tags']}"
    if error["type"] == "param_file":  # a file parameter of a controller: name the key inside params
        return f"{where}.params.{error['ctx']['key']}: {error['ctx']['message']}"
    message = error["msg"]
    if message.startswith("Value error, "):
        message = message[len("Value error, "):]
    return f"{where}: {message}" if loc else message


def validate_experiment(data: Any, *, base_dir: str | os.PathLike | None = None,
                        source: str = "experiment") -> ExperimentConfig:
    """Validate an experiment given as Python data (e.g. a parsed YAML mapping).

    Parameters
    ----------
    data : mapping
        The experiment.
    base_dir : path-like or None
        Folder against which relative CSV paths and controller file
        parameters (``hinf`` ``design`` / ``controller``) are resolved
        (default: the current folder).
    source : str
        Name used at the start of error messages (the file path).

    Raises
    ------
    ValueError
        One line per problem, each naming the field path.
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: an experiment must be a mapping with keys name, vehicles, roads, "
                         f"controllers, simulation; got {type(data).__name__}")
    context = {"base_dir": str(base_dir) if base_dir is not None else None}
    try:
        return ExperimentConfig.model_validate(data, context=context)
    except ValidationError as error:
        problems = [_describe(e) for e in error.errors()]
        raise ValueError(f"{source}: " + "; ".join(problems)) from None  # one line, the field first


def load_experiment(path: str | os.PathLike) -> ExperimentConfig:
    """Read and validate an experiment YAML file.

    Relative CSV road paths and controller file parameters (``hinf``
    ``design`` / ``controller``) are resolved against the folder of ``path``
    and must exist.

    Raises
    ------
    ValueError
        Unreadable file, invalid YAML (with its line), duplicate keys, or a
        schema violation; the message names the field path, e.g.
        ``roads[1].speed: Input should be greater than 0``.
    """
    path = Path(path)
    data = read_yaml_file(path, what="experiment file")
    return validate_experiment(data, base_dir=path.resolve().parent, source=str(path))


def read_yaml_file(path: Path, *, what: str) -> Any:
    """Parsed YAML of ``path`` (duplicate keys refused); ValueError naming the file otherwise."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ValueError(f"{path}: cannot read the {what} ({error.strerror or error})") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: invalid YAML: {yaml_problem(error)}") from None


# -- building the objects ------------------------------------------------------------------

@dataclass(frozen=True)
class BuiltVehicle:
    """A vehicle of the experiment: its name, plant and damper."""

    name: str
    plant: Any
    damper: SemiActiveDamper


@dataclass(frozen=True)
class BuiltRoad:
    """A road of the experiment: its name and road object (:mod:`plants.roads`)."""

    name: str
    road: Any


@dataclass(frozen=True)
class BuiltController:
    """A controller built for one vehicle: labels and the :class:`controllers.base.Controller`."""

    vehicle: str
    label: str
    name: str
    controller: Any


@dataclass(frozen=True)
class BuiltExperiment:
    """Every object an experiment needs, built and validated before anything runs."""

    config: ExperimentConfig
    vehicles: tuple[BuiltVehicle, ...]
    roads: tuple[BuiltRoad, ...]
    controllers: tuple[BuiltController, ...]
    #: Plausibility flags found while building (physically doubtful input that still runs), one line each.
    warnings: tuple[str, ...] = ()

    def controller(self, vehicle: str, label: str) -> BuiltController:
        for built in self.controllers:
            if built.vehicle == vehicle and built.label == label:
                return built
        raise ValueError(f"no controller {label!r} for vehicle {vehicle!r}")


def build_vehicle(config: QuarterCarConfig | SixAxleConfig | MultiAxleConfig) -> BuiltVehicle:
    """Plant and damper of one vehicle entry."""
    fields = config.model_dump(exclude={"kind", "damper"})
    if isinstance(config, QuarterCarConfig):
        plant = QuarterCar(**fields)
    else:  # six_axle has been filled with the paper preset's values where not overridden
        plant = MultiAxleVehicle(**fields)
    damper = SemiActiveDamper(**config.damper.model_dump(), name=f"{config.name}_damper")
    return BuiltVehicle(name=config.name, plant=plant, damper=damper)


def build_road(config: Any) -> BuiltRoad:
    """Road object of one road entry."""
    from plants import roads

    fields = config.model_dump(exclude={"kind"})
    kind = config.kind
    if kind == "bump":
        road = roads.CosineBump(**fields)
    elif kind == "pothole":
        road = roads.CosineBump.pothole(**fields)
    elif kind == "step":
        road = roads.Step(**fields)
    elif kind == "iso8608":
        road = roads.ISO8608Road(**fields)
    elif kind == "csv":
        road = roads.ProfileRoad.from_csv(fields["path"], fields["speed"], name=fields["name"],
                                          delimiter=fields["delimiter"], columns=fields["columns"])
    elif kind == "paper_figure5":
        road = dataclasses.replace(roads.paper_figure5_road(config.speed), name=config.name)
    elif kind == "paper_figure9":
        road = dataclasses.replace(roads.paper_figure9_road(config.speed), name=config.name)
    else:  # unreachable: the schema's discriminator lists every kind
        raise ValueError(f"unknown road kind {kind!r}")
    return BuiltRoad(name=config.name, road=road)


def build_experiment(config: ExperimentConfig, *, cache: Any = None,
                     log: Any = None) -> BuiltExperiment:
    """Build every plant, damper, road and controller of an experiment.

    Controllers are built once per vehicle (``controllers.build(name, params,
    plant, damper)``), so a parameter a law rejects is reported before any
    simulation runs. With ``cache`` (an :class:`experiments.cache.ControllerCache`)
    an ``hinf`` controller given by a weights file (``design``) is read from
    the cache, or synthesized once and stored there; ``log`` receives its
    progress lines.

    Doubtful but runnable input is flagged in ``warnings``
    (:mod:`experiments.plausibility`): an ``hinf`` design model
    whose nominal damping ``c_nom`` lies outside the simulated damper's
    ``[c_min, c_max]``, a controller whose K is unstable, a road higher than
    1 m.

    Raises
    ------
    ValueError
        Prefixed with the entry, e.g. ``controllers[2] (add) for vehicle
        six_axle: ...`` or ``vehicles[0]: suspension_stiffness must ...``;
        a failed synthesis (:class:`synthesis.SynthesisError` of an ``hinf``
        design) is reported the same way, naming the error class.
    """
    import controllers
    from experiments.plausibility import controller_flags, road_flags
    from synthesis.checks import SynthesisError

    vehicles = []
    for index, vehicle in enumerate(config.vehicles):
        try:
            vehicles.append(build_vehicle(vehicle))
        except ValueError as error:
            raise ValueError(f"vehicles[{index}] ({vehicle.name}): {error}") from None
    built_roads = []
    for index, road in enumerate(config.roads):
        try:
            built_roads.append(build_road(road))
        except ValueError as error:
            raise ValueError(f"roads[{index}] ({road.name}): {error}") from None
    flags = [flag for road in built_roads for flag in road_flags(road)]
    records: dict[str, Any] = {}
    built_controllers = []
    for vehicle in vehicles:
        for index, entry in enumerate(config.controllers):
            params = dict(entry.params)
            try:
                if entry.name == "hinf" and cache is not None and isinstance(params.get("design"), str):
                    design = params.pop("design")
                    if design not in records:
                        from synthesis.design import shipped_design, shipped_designs

                        path = shipped_design(design) if not Path(design).is_file() and design in shipped_designs() \
                            else Path(design)
                        records[design] = cache.get(path, log=log).record
                    params["controller"] = records[design]
                controller = controllers.build(entry.name, params, vehicle.plant, vehicle.damper)
            except ValueError as error:
                raise ValueError(f"controllers[{index}] ({entry.label}) for vehicle {vehicle.name}: "
                                 f"{error}") from None
            except SynthesisError as error:  # e.g. hinf's design: infeasible or not certified
                raise ValueError(f"controllers[{index}] ({entry.label}) for vehicle {vehicle.name}: "
                                 f"H-infinity synthesis failed ({type(error).__name__}): {error}") from error
            built_controllers.append(BuiltController(vehicle=vehicle.name, label=entry.label, name=entry.name,
                                                     controller=controller))
            flags += controller_flags(controller, vehicle.damper, f"controllers[{index}] ({entry.label}) for "
                                                                  f"vehicle {vehicle.name}")
    return BuiltExperiment(config=config, vehicles=tuple(vehicles), roads=tuple(built_roads),
                           controllers=tuple(built_controllers), warnings=tuple(dict.fromkeys(flags)))
