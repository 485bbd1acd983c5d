"""What to simulate: :class:`SimulationCase`, validated on construction."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import Controller
from plants.validation import require_positive

#: Relative tolerance when checking that a time is a whole number of steps.
_GRID_TOLERANCE = 1e-9

#: Most integration steps of one run: every stored signal takes 8 bytes per step, and a run stores
#: tens of signals, so 2e6 steps (200 s at dt = 0.1 ms) keep a 6-axle run within a few hundred MB.
MAX_STEPS = 2_000_000


def check_step_count(duration: float, dt: float, *, field: str = "duration") -> int:
    """``round(duration / dt)``; ValueError naming ``field`` and :data:`MAX_STEPS` if it exceeds the limit.

    Checked before anything is allocated (a too-long run would otherwise die
    in NumPy with an out-of-memory error of many GiB).
    """
    steps = duration / dt
    if not math.isfinite(steps) or steps > MAX_STEPS:
        raise ValueError(f"{field}: {duration!r} s at dt = {dt!r} s is {steps:.4g} steps, more than the limit of "
                         f"{MAX_STEPS:,} steps per run ({8 * steps / 2**30:.3g} GiB per stored signal); "
                         f"shorten {field} or increase dt")
    return int(round(steps))


def _whole_steps(field: str, value: float, dt: float) -> int:
    steps = value / dt
    count = round(steps)
    if count < 1 or abs(steps - count) > _GRID_TOLERANCE * max(1.0, steps):
        raise ValueError(f"{field} must be a whole multiple of dt={dt!r} s, got {value!r} s "
                         f"({steps:.6g} steps)")
    return int(count)


@dataclass(frozen=True)
class SensorNoise:
    """White Gaussian noise added to the sampled measurements a controller reads.

    At every controller sample, ``std[q] * N(0, 1)`` is added to signal ``q``
    (a per-corner quantity such as ``a_s`` or ``v_def``: every corner, each
    with its own draws; or a plant output or state name) before the law's
    ``update`` sees it. The plant, the damper and the ride metrics see the
    true signals, and so does a law's continuous part
    (``ContinuousDynamics``, e.g. an accelerometer integrator), which is
    driven inside the integrator. The draws are
    ``numpy.random.default_rng(seed).standard_normal((n_samples, n_signals))``
    in the order of :meth:`signals`: the same seed gives every controller the
    same noise (common random numbers).

    Parameters
    ----------
    std : mapping of str to float
        Standard deviation per signal [the signal's unit: m/s^2, m/s, m, N], >= 0.
    seed : int
        Seed of the draws, >= 0.
    """

    std: Any
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.std, Mapping) and not isinstance(self.std, tuple):
            raise ValueError(f"sensor_noise.std must be a mapping of signal name -> std, got {self.std!r}")
        pairs = tuple(sorted(dict(self.std).items()))
        for name, value in pairs:
            if not isinstance(name, str) or not name:
                raise ValueError(f"sensor_noise.std: signal names must be non-empty strings, got {name!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0:
                raise ValueError(f"sensor_noise.std.{name}: must be a finite number >= 0, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"sensor_noise.seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "std", tuple((name, float(value)) for name, value in pairs))

    def signals(self, corner_names: Mapping[str, Sequence[str]], known: Sequence[str]) -> list[tuple[str, float]]:
        """(signal name, std) of every noisy signal: quantities expanded per corner, in ``std`` order.

        Raises
        ------
        ValueError
            A name that is neither a per-corner quantity (``corner_names``) nor in ``known``.
        """
        out = []
        for name, value in self.std:
            if name in corner_names:
                out += [(signal, value) for signal in corner_names[name]]
            elif name in known:
                out.append((name, value))
            else:
                raise ValueError(f"sensor_noise: unknown signal {name!r}; valid: per-corner quantities "
                                 f"{sorted(corner_names)} or a plant signal {sorted(known)}")
        return out

    def samples(self, n_samples: int, stds: Sequence[float]) -> np.ndarray:
        """The draws times the standard deviations, shape (n_samples, len(stds))."""
        rng = np.random.default_rng(self.seed)
        return rng.standard_normal((n_samples, len(stds))) * np.asarray(stds, dtype=float)[None, :]


@dataclass(frozen=True, eq=False)
class SimulationCase:
    """One closed-loop simulation.

    Parameters
    ----------
    plant : QuarterCar, MultiAxleVehicle or any object of the plant protocol
        (docs/architecture.md).
    damper : plants.SemiActiveDamper or plants.IdealForceActuator
        Coefficient range and optional bandwidth; the one place where the
        semi-active constraint is enforced. The ideal force actuator (no
        bounds: a test and reference device) needs a force-commanding
        controller.
    controller : controllers.Controller
        Built for this ``plant`` and ``damper`` (``controllers.build``), or
        for a nominal plant of the same type and corners and a damper of the
        same type and coefficient range (the law then keeps its nominal
        constants while the simulated plant and damper lag differ).
    road : road object
        Anything with ``wheel_displacements(plant, t) -> (len(t), n_corners)`` [m].
    duration : float
        Simulated time [s], a whole number of ``dt``.
    dt : float
        Integration step [s] (default 1e-4 s = 10 kHz).
    controller_dt : float or None
        Controller sample period [s], a whole multiple of ``dt`` (default
        1e-3 s = 1 kHz); None runs the controller at every integration step.
    name : str or None
        Label; default ``"<plant>/<controller>/<road>"``.
    sensor_noise : SensorNoise or None
        Noise on the sampled measurements the controller reads (None: exact).
    """

    plant: Any
    damper: Any
    controller: Controller
    road: Any
    duration: float
    dt: float = 1e-4
    controller_dt: float | None = 1e-3
    name: str | None = None
    sensor_noise: SensorNoise | None = None

    def __post_init__(self) -> None:
        for field, needed in (("plant", ("linear_model", "n_corners", "corners", "corner_signals")),
                              ("damper", ("c_min", "c_max", "clip", "step_coefficient")),
                              ("road", ("wheel_displacements",))):
            value = getattr(self, field)
            missing = [attribute for attribute in needed if not hasattr(value, attribute)]
            if missing:
                raise ValueError(f"{field} must provide {', '.join(needed)}; {value!r} lacks {missing}")
        if not isinstance(self.controller, Controller):
            raise ValueError(f"controller must be a controllers.Controller (see controllers.build), "
                             f"got {self.controller!r}")
        # A controller built for a nominal plant / damper of the same layout may run on a variant (a
        # robustness study: the law keeps its nominal constants while the simulated vehicle varies).
        nominal_plant, nominal_damper = self.controller.plant, self.controller.damper
        if nominal_plant != self.plant and not (type(nominal_plant) is type(self.plant)
                                                 and tuple(nominal_plant.corners) == tuple(self.plant.corners)):
            raise ValueError(f"controller was built for plant {getattr(nominal_plant, 'name', nominal_plant)!r}, "
                             f"whose type or corners differ from the case's plant "
                             f"{getattr(self.plant, 'name', self.plant)!r}")
        if nominal_damper != self.damper and not (
                type(nominal_damper) is type(self.damper)
                and float(nominal_damper.c_min) == float(self.damper.c_min)
                and float(nominal_damper.c_max) == float(self.damper.c_max)):
            raise ValueError("controller was built for a damper of another type or coefficient range than the "
                             "case's damper (only the bandwidth may differ)")
        bounded = all(math.isfinite(float(bound)) for bound in (self.damper.c_min, self.damper.c_max))
        if not bounded and not (getattr(self.damper, "adds_force", False) and self.controller.command == "force"):
            raise ValueError(f"damper {getattr(self.damper, 'name', self.damper)!r} has no finite coefficient "
                             f"bounds (c_min={self.damper.c_min}, c_max={self.damper.c_max}): it realizes force "
                             f"commands only, but controller {self.controller.name!r} commands "
                             f"{self.controller.command!r}")
        dt = require_positive("dt", self.dt)
        duration = require_positive("duration", self.duration)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "duration", duration)
        check_step_count(duration, dt)
        _whole_steps("duration", duration, dt)
        if self.controller_dt is not None:
            controller_dt = require_positive("controller_dt", self.controller_dt)
            object.__setattr__(self, "controller_dt", controller_dt)
            _whole_steps("controller_dt", controller_dt, dt)
        if self.sensor_noise is not None and not isinstance(self.sensor_noise, SensorNoise):
            raise ValueError(f"sensor_noise must be a SensorNoise or None, got {self.sensor_noise!r}")
        if self.name is None:
            label = (f"{getattr(self.plant, 'name', 'plant')}/{getattr(self.controller, 'name', 'controller')}"
                     f"/{getattr(self.road, 'name', 'road')}")
            object.__setattr__(self, "name", label)
        elif not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")

    @functools.cached_property  # read per case many times by the batch path (a frozen case: computed once)
    def n_steps(self) -> int:
        """Number of integration steps; the result has ``n_steps + 1`` samples (t = 0 ... duration)."""
        return _whole_steps("duration", self.duration, self.dt)

    @functools.cached_property
    def steps_per_sample(self) -> int:
        """Integration steps per controller sample (1 if ``controller_dt`` is None)."""
        return 1 if self.controller_dt is None else _whole_steps("controller_dt", self.controller_dt, self.dt)

    @property
    def n_samples(self) -> int:
        """Number of controller samples (at steps 0, m, 2m, ... <= n_steps)."""
        return self.n_steps // self.steps_per_sample + 1

    def time(self):
        """Sample times [s], shape (n_steps + 1,)."""
        import numpy as np

        return np.arange(self.n_steps + 1) * self.dt
