"""Scenarios of a study: the random draws, and the simulation cases built from them.

Common random numbers: scenario ``i`` (road class, speed, road phases and
every vehicle variant) is drawn from its own generator
``numpy.random.default_rng([roads.seed, i])``, in a fixed order, and every
controller runs on that same scenario. A scenario therefore does not depend
on the number of scenarios, on the chunking, on which controllers run, or on
where (process, Dask worker) it is drawn.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

import controllers
from experiments.config import build_vehicle
from experiments.harness import SimulationCase
from experiments.harness.case import SensorNoise
from experiments.montecarlo.study import (DAMPER_BANDWIDTH, Choice, Fixed, LogNormal, Normal, StudyConfig, Uniform)
from plants.roads import ISO8608Road

@dataclass(frozen=True)
class Scenario:
    """One draw: the road and the vehicle variant every controller sees.

    Attributes
    ----------
    index : int
        Scenario number (0-based).
    iso_class : str
        ISO 8608 class of the road.
    speed : float
        Vehicle speed [m/s].
    road_seed : int
        Seed of the road's random phases.
    variants : dict[str, float]
        Drawn variant values by name (plant fields, ``damper_bandwidth_hz`` [Hz]).
    noise : dict[str, float]
        Sensor-noise standard deviation per measured quantity (empty: no noise).
    noise_seed : int or None
        Seed of the noise sequence (None without noise).
    """

    index: int
    iso_class: str
    speed: float
    road_seed: int
    variants: dict[str, float]
    noise: dict[str, float] = dataclasses.field(default_factory=dict)
    noise_seed: int | None = None

    def columns(self) -> dict[str, Any]:
        """The scenario's columns in the per-case table (noise: ``noise_<quantity>`` and ``noise_seed``)."""
        noise = {f"noise_{name}": value for name, value in self.noise.items()}
        if self.noise_seed is not None:
            noise["noise_seed"] = self.noise_seed
        return {"scenario": self.index, "iso_class": self.iso_class, "speed": self.speed,
                "road_seed": self.road_seed, **self.variants, **noise}


def _draw(distribution: Any, rng: np.random.Generator) -> Any:
    """One value of a distribution; every kind consumes one standard draw, so streams stay aligned."""
    u = rng.random()
    if isinstance(distribution, Fixed):
        return distribution.value
    if isinstance(distribution, Uniform):
        return distribution.low + (distribution.high - distribution.low) * u
    if isinstance(distribution, Choice):
        p = np.full(len(distribution.values), 1.0 / len(distribution.values)) if distribution.p is None \
            else np.asarray(distribution.p)
        index = min(int(np.searchsorted(np.cumsum(p), u, side="right")), len(distribution.values) - 1)
        return distribution.values[index]
    z = _normal_quantile(u)
    if isinstance(distribution, Normal):
        return distribution.mean + distribution.std * z
    if isinstance(distribution, LogNormal):
        return distribution.median * float(np.exp(distribution.sigma * z))
    raise ValueError(f"unknown distribution {distribution!r}")  # unreachable: the schema lists every kind


def _normal_quantile(u: float) -> float:
    from scipy.special import ndtri

    return float(ndtri(min(max(u, 1e-300), 1.0 - 1e-16)))


def draw_scenario(study: StudyConfig, index: int) -> Scenario:
    """Scenario ``index`` of ``study`` (deterministic; see the module docstring).

    Raises
    ------
    ValueError
        A speed or variant draw that is not > 0, naming the field and the scenario.
    """
    rng = np.random.default_rng([study.roads.seed, index])
    iso_class = str(_draw(study.roads.iso_class, rng)).upper()
    speed = float(_draw(study.roads.speed, rng))
    road_seed = int(rng.integers(0, 2**31 - 1))
    if not speed > 0:
        raise ValueError(f"roads.speed: scenario {index} drew {speed:.6g} m/s; speeds must be > 0 "
                         f"(narrow the distribution)")
    variants = {}
    for name in sorted(study.variants):
        value = float(_draw(study.variants[name], rng))
        if not value > 0:
            raise ValueError(f"variants.{name}: scenario {index} drew {value:.6g}; it must be > 0 "
                             f"(a physical quantity: narrow the distribution)")
        variants[name] = value
    # drawn after everything else, so a study without noise keeps its draws
    noise = {}
    for name in sorted(study.sensor_noise):
        value = float(_draw(study.sensor_noise[name], rng))
        if not value >= 0:
            raise ValueError(f"sensor_noise.{name}: scenario {index} drew a standard deviation of {value:.6g}; "
                             f"it must be >= 0 (narrow the distribution)")
        noise[name] = value
    noise_seed = int(rng.integers(0, 2**31 - 1)) if noise else None
    return Scenario(index=index, iso_class=iso_class, speed=speed, road_seed=road_seed, variants=variants,
                    noise=noise, noise_seed=noise_seed)


@dataclass(frozen=True)
class StudyObjects:
    """What every chunk of a study shares: the nominal plant and damper and the built controllers."""

    plant: Any
    damper: Any
    controllers: tuple[tuple[str, Any], ...]


def build_objects(study: StudyConfig) -> StudyObjects:
    """The nominal vehicle and one controller per entry, built for it (errors name the entry)."""
    vehicle = build_vehicle(study.vehicle)
    built = []
    for i, entry in enumerate(study.controllers):
        try:
            controller = controllers.build(entry.name, entry.params, vehicle.plant, vehicle.damper)
        except ValueError as error:
            raise ValueError(f"controllers[{i}] ({entry.label}): {error}") from None
        built.append((entry.label, controller))
    return StudyObjects(plant=vehicle.plant, damper=vehicle.damper, controllers=tuple(built))


def scenario_cases(study: StudyConfig, objects: StudyObjects, scenario: Scenario) -> list[SimulationCase]:
    """One case per controller on ``scenario`` (the controllers keep their nominal constants)."""
    plant_fields = {name: value for name, value in scenario.variants.items() if name != DAMPER_BANDWIDTH}
    plant = objects.plant
    if plant_fields:
        current = {f.name: getattr(plant, f.name) for f in dataclasses.fields(plant)}
        updates = {name: (tuple(value for _ in current[name]) if isinstance(current[name], (tuple, list))
                          else value) for name, value in plant_fields.items()}
        plant = dataclasses.replace(plant, **updates)
    damper = objects.damper
    if DAMPER_BANDWIDTH in scenario.variants:
        damper = dataclasses.replace(damper, bandwidth_hz=scenario.variants[DAMPER_BANDWIDTH])
    roads = study.roads
    extra = {key: getattr(roads, key) for key in ("n_min", "n_max") if getattr(roads, key) is not None}
    road = ISO8608Road(road_class=scenario.iso_class, length=roads.length, speed=scenario.speed,
                       seed=scenario.road_seed, right_track=roads.right_track,
                       name=f"iso8608_{scenario.iso_class}_{scenario.index}", **extra)
    simulation = study.simulation
    noise = SensorNoise(scenario.noise, seed=scenario.noise_seed) if scenario.noise else None
    return [SimulationCase(plant, damper, controller, road, duration=simulation.duration, dt=simulation.dt,
                           controller_dt=simulation.controller_dt, name=f"scenario{scenario.index}/{label}",
                           sensor_noise=noise)
            for label, controller in objects.controllers]
