"""Monte-Carlo study YAML: the schema (pydantic, unknown keys rejected) and loading.

A study runs every controller on the same ``roads.count`` random scenarios
(road, speed and vehicle variant drawn once per scenario: common random
numbers)::

    name: quarter_car_robustness
    vehicle: {kind: quarter_car}          # the nominal vehicle and damper (experiment-file syntax)
    controllers:                           # built once, for the nominal vehicle
      - {name: passive, params: {c: 5000}}
      - {name: add}
      - {name: hinf, params: {design: quarter_car}}
    roads:
      count: 200                           # scenarios
      seed: 2026
      iso_class: {distribution: choice, values: [B, C, D], p: [0.25, 0.5, 0.25]}
      speed: {distribution: uniform, low: 8, high: 25}     # [m/s]
      length: 100                          # [m]; other ISO8608Road fields: n_max, right_track, ...
    variants:                              # drawn per scenario; omitted fields keep the nominal value
      sprung_mass: {distribution: normal, mean: 2250, std: 150}      # [kg]
      tire_stiffness: {distribution: uniform, low: 4.5e5, high: 5.5e5}
      damper_bandwidth_hz: {distribution: uniform, low: 10, high: 50}
    sensor_noise:                          # optional: std of white noise on the sampled measurements
      a_s: {distribution: uniform, low: 0.0, high: 0.2}              # [m/s^2], every corner
      v_def: 0.005                                                    # [m/s]
    simulation: {duration: 5.0, dt: 1.0e-4, controller_dt: 1.0e-3}
    chunk_size: 20                         # scenarios per chunk (a resumable unit, a Dask task)

Distributions (``distribution:``): ``fixed`` (``value``), ``normal``
(``mean``, ``std`` >= 0), ``uniform`` (``low`` <= ``high``), ``lognormal``
(``median`` > 0, ``sigma`` >= 0 of the logarithm), ``choice`` (``values``,
optional probabilities ``p``). A plain number or string means ``fixed``.
Variant names are fields of the vehicle's plant dataclass
(:class:`plants.QuarterCar`: ``sprung_mass``, ``unsprung_mass``,
``suspension_stiffness``, ``tire_stiffness``; :class:`plants.MultiAxleVehicle`
adds ``pitch_inertia``, ``roll_inertia``; per-axle fields get one draw for
every axle) and ``damper_bandwidth_hz`` (a first-order damper lag, [Hz]).
Physical quantities must come out positive: a draw that does not is an error
naming the field and the scenario.

``sensor_noise`` maps a measured per-corner quantity (:data:`NOISE_QUANTITIES`)
to the standard deviation of white Gaussian noise added to it at every
controller sample (:class:`experiments.harness.case.SensorNoise`), drawn per
scenario (>= 0); the noise sequence has its own seed per scenario, so every
controller reads the same noise. The plant and the metrics see the true signals.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from experiments.config import (ControllerConfig, SimulationConfig, VehicleConfig, _describe, read_yaml_file)
from plants import MultiAxleVehicle, QuarterCar
from plants.roads import ISO8608_CLASSES, RIGHT_TRACK_MODELS

#: Name of the damper-lag variant (not a plant field).
DAMPER_BANDWIDTH = "damper_bandwidth_hz"
#: Per-corner quantities a study may put sensor noise on (the plants' measured outputs).
NOISE_QUANTITIES = ("a_s", "a_u", "x_def", "v_def", "tire_defl", "tire_force")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class Fixed(_Strict):
    """Always ``value``."""

    distribution: Literal["fixed"]
    value: float | str


class Normal(_Strict):
    """Gaussian of ``mean`` and standard deviation ``std`` (>= 0)."""

    distribution: Literal["normal"]
    mean: float
    std: Annotated[float, Field(ge=0)]


class Uniform(_Strict):
    """Uniform on ``[low, high]``."""

    distribution: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if self.low > self.high:
            raise ValueError(f"low ({self.low}) must be <= high ({self.high})")
        return self


class LogNormal(_Strict):
    """``median * exp(sigma * N(0, 1))``: positive, ``sigma`` the std of the logarithm."""

    distribution: Literal["lognormal"]
    median: Annotated[float, Field(gt=0)]
    sigma: Annotated[float, Field(ge=0)]


class Choice(_Strict):
    """One of ``values``, with probabilities ``p`` (default equal)."""

    distribution: Literal["choice"]
    values: Annotated[list[Union[float, str]], Field(min_length=1)]
    p: list[Annotated[float, Field(ge=0)]] | None = None

    @model_validator(mode="after")
    def _probabilities(self) -> Choice:
        if self.p is not None:
            if len(self.p) != len(self.values):
                raise ValueError(f"p has {len(self.p)} entries, values {len(self.values)}")
            if abs(sum(self.p) - 1.0) > 1e-9:
                raise ValueError(f"p must sum to 1, got {sum(self.p)}")
        return self


Distribution = Annotated[Union[Fixed, Normal, Uniform, LogNormal, Choice], Field(discriminator="distribution")]


def _as_distribution(value: Any) -> Any:
    """A bare number or string is a fixed value."""
    if isinstance(value, (int, float, str)) and not isinstance(value, bool):
        return {"distribution": "fixed", "value": float(value) if not isinstance(value, str) else value}
    return value


class RoadsConfig(_Strict):
    """The random roads: ISO 8608 class and speed distributions, seeds, and fixed road fields."""

    count: Annotated[int, Field(ge=1)]
    seed: Annotated[int, Field(ge=0)] = 0
    iso_class: Distribution = Field(default_factory=lambda: Fixed(distribution="fixed", value="C"))
    speed: Distribution = Field(default_factory=lambda: Fixed(distribution="fixed", value=20.0))
    length: Annotated[float, Field(gt=0)] = 100.0
    n_min: Annotated[float, Field(gt=0)] | None = None
    n_max: Annotated[float, Field(gt=0)] | None = None
    right_track: Literal[RIGHT_TRACK_MODELS] = "independent"  # type: ignore[valid-type]

    @field_validator("iso_class", "speed", mode="before")
    @classmethod
    def _bare(cls, value: Any) -> Any:
        return _as_distribution(value)

    @field_validator("iso_class")
    @classmethod
    def _classes(cls, value: Any) -> Any:
        values = [value.value] if isinstance(value, Fixed) else value.values if isinstance(value, Choice) else None
        if values is None:
            raise ValueError("an ISO 8608 class is drawn from a 'choice' (or is 'fixed')")
        unknown = [v for v in values if not isinstance(v, str) or v.upper() not in ISO8608_CLASSES]
        if unknown:
            raise ValueError(f"unknown ISO 8608 class {unknown[0]!r}; valid: {', '.join(ISO8608_CLASSES)}")
        return value


class StudyConfig(_Strict):
    """A Monte-Carlo study (see the module docstring)."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.+\-]*$", max_length=80)]
    description: str = ""
    vehicle: VehicleConfig
    controllers: Annotated[list[ControllerConfig], Field(min_length=1)]
    roads: RoadsConfig
    variants: dict[str, Distribution] = Field(default_factory=dict)
    sensor_noise: dict[str, Distribution] = Field(default_factory=dict)
    simulation: SimulationConfig
    chunk_size: Annotated[int, Field(ge=1)] = 20

    @field_validator("variants", "sensor_noise", mode="before")
    @classmethod
    def _bare(cls, value: Any) -> Any:
        return {key: _as_distribution(item) for key, item in value.items()} if isinstance(value, dict) else value

    @model_validator(mode="after")
    def _check(self) -> StudyConfig:
        labels = [c.label for c in self.controllers]
        duplicated = sorted({label for label in labels if labels.count(label) > 1})
        if duplicated:
            raise ValueError(f"controllers: labels must be unique, {duplicated} repeated (set label:)")
        valid = variant_fields(self.vehicle.kind)
        for name, distribution in self.variants.items():
            if name not in valid:
                raise ValueError(f"variants.{name}: unknown variant for a {self.vehicle.kind} vehicle; "
                                 f"valid: {', '.join(valid)}")
            if isinstance(distribution, Choice) and any(isinstance(v, str) for v in distribution.values) \
                    or isinstance(distribution, Fixed) and isinstance(distribution.value, str):
                raise ValueError(f"variants.{name}: values must be numbers")
        for name, distribution in self.sensor_noise.items():
            if name not in NOISE_QUANTITIES:
                raise ValueError(f"sensor_noise.{name}: unknown measured quantity; valid: {', '.join(NOISE_QUANTITIES)}")
            if isinstance(distribution, Choice) and any(isinstance(v, str) for v in distribution.values) \
                    or isinstance(distribution, Fixed) and isinstance(distribution.value, str):
                raise ValueError(f"sensor_noise.{name}: values must be numbers")
        return self

    def fingerprint(self) -> str:
        """SHA-256 of the resolved study (what a partial run may be resumed with)."""
        text = json.dumps(self.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


def variant_fields(kind: str) -> tuple[str, ...]:
    """Names a study may vary for a vehicle ``kind``."""
    plant = QuarterCar if kind == "quarter_car" else MultiAxleVehicle
    numeric = {"sprung_mass", "unsprung_mass", "suspension_stiffness", "tire_stiffness", "pitch_inertia",
               "roll_inertia"}
    fields = tuple(f.name for f in dataclasses.fields(plant) if f.name in numeric)
    return (*fields, DAMPER_BANDWIDTH)


def validate_study(data: Any, *, base_dir: str | os.PathLike | None = None, source: str = "study") -> StudyConfig:
    """Validate a study given as Python data; ValueError with one line per problem, naming the field path."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: a study must be a mapping with keys name, vehicle, controllers, roads, "
                         f"simulation; got {type(data).__name__}")
    try:
        return StudyConfig.model_validate(data, context={"base_dir": str(base_dir) if base_dir else None})
    except ValidationError as error:
        problems = [_describe(e) for e in error.errors()]
        raise ValueError(f"{source}: invalid study:\n  " + "\n  ".join(problems)) from None


def load_study(path: str | os.PathLike) -> StudyConfig:
    """Read and validate a study YAML file (relative controller files are resolved against its folder)."""
    path = Path(path)
    data = read_yaml_file(path, what="study file")
    return validate_study(data, base_dir=path.resolve().parent, source=str(path))
