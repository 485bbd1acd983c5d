"""What the clairvoyant optimum is computed for: :class:`BoundProblem`, validated on construction.

The problem is one vehicle on one road with one damper, on the harness's time
grid (integration step ``dt``, controller sample ``controller_dt``), with the
objective of :mod:`controllers.ride_ocp` and the limits applied alike to the
semi-active optimum and to the active lower bound.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from controllers.ride_ocp import OBJECTIVES, RideModel
from plants.validation import require_positive

#: Damping of the passive car whose travel is the default travel limit [N s/m] (the paper's passive damper).
PASSIVE_DAMPING = 5000.0
#: Name of the vehicles' bound metric: sqrt of the mean over heave, pitch and roll of (term / passive)^2
#: (for ``absorbed_power`` the heave term is the absorbed power ratio itself); 1 for the passive car.
RIDE_INDEX = "ride_index"
#: Rotational outputs added to a vehicle's objective, in this order.
ROTATION_OUTPUTS = ("a_pitch", "a_roll")
#: The ride metric of each rotational term.
TERM_METRICS = {"a_pitch": "rms_pitch_accel", "a_roll": "rms_roll_accel"}


@dataclass(frozen=True, eq=False)
class BoundProblem:
    """One vehicle x road x damper for the clairvoyant optimum.

    Parameters
    ----------
    plant : plant protocol object
    damper : plants.SemiActiveDamper
        Ideal (no bandwidth): the coefficient is the decision variable.
    road : road object
    duration : float
        Road length in time [s].
    dt : float
        Harness integration step [s] (the road is linear between steps).
    controller_dt : float
        Decision grid: one coefficient per corner held over each sample [s].
    objective : str
        One of :data:`controllers.ride_ocp.OBJECTIVES`.
    travel_limit : float or None
        Bound on ``|x_def|`` at every sample and corner [m]; None: the passive
        car's (``PASSIVE_DAMPING``) maximum travel on this road.
    tire_load_limit : float or None
        Bound on ``|tire_force| / static load`` at every sample [-]; None: no limit.
    name : str
        Label.
    rotations : bool
        For a vehicle (a plant with ``a_pitch`` and ``a_roll`` outputs): also
        minimize pitch and roll, weighted as the report weighs them (each term
        divided by the passive car's value on this road, :attr:`term_weights`);
        the bound's metric is then :data:`RIDE_INDEX`. Ignored for the quarter car.
    """

    plant: Any
    damper: Any
    road: Any
    duration: float = 5.0
    dt: float = 1e-4
    controller_dt: float = 1e-3
    objective: str = "rms_accel"
    travel_limit: float | None = None
    tire_load_limit: float | None = None
    name: str = "bound"
    rotations: bool = True
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        c_min, c_max = float(self.damper.c_min), float(self.damper.c_max)
        if not (math.isfinite(c_min) and math.isfinite(c_max)):
            raise ValueError(f"damper: the bound needs finite c_min and c_max, got c_min={c_min}, c_max={c_max}")
        if c_min > c_max:
            raise ValueError(f"damper.c_min ({c_min}) must be <= damper.c_max ({c_max})")
        if not getattr(self.damper, "is_ideal", True):
            raise ValueError("damper.bandwidth_hz: the bound treats the realized coefficient as the decision "
                             "variable and needs an ideal damper (bandwidth_hz: null)")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        for name in ("duration", "dt", "controller_dt"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("travel_limit", "tire_load_limit"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        m = self.controller_dt / self.dt
        if abs(m - round(m)) > 1e-9 * m or round(m) < 1:
            raise ValueError(f"controller_dt ({self.controller_dt}) must be a whole multiple of dt ({self.dt})")
        n = self.duration / self.controller_dt
        if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
            raise ValueError(f"duration ({self.duration}) must be a whole multiple of controller_dt "
                             f"({self.controller_dt})")

    # -- grid ---------------------------------------------------------------------------------
    @property
    def steps_per_sample(self) -> int:
        """Harness steps per controller sample ``m``."""
        return int(round(self.controller_dt / self.dt))

    @property
    def n_samples(self) -> int:
        """Decision samples ``N`` (coefficients per corner)."""
        return int(round(self.duration / self.controller_dt))

    @property
    def terms(self) -> tuple[str, ...]:
        """Plant outputs of the objective: the body acceleration (filtered), then pitch and roll."""
        body = self.plant.body_acceleration_output
        if not self.rotations:
            return (body,)
        outputs = set(self.plant.linear_model(0.0).output_labels)
        return (body,) + tuple(name for name in ROTATION_OUTPUTS if name in outputs)

    @property
    def metric(self) -> str:
        """Name of the bound's metric: ``objective`` (one term) or :data:`RIDE_INDEX`."""
        return self.objective if len(self.terms) == 1 else RIDE_INDEX

    @cached_property
    def term_weights(self) -> dict[str, float]:
        """Weight of each term (plant output -> weight of its row of ``y``).

        One term: weight 1 (the objective is the metric's mean square). Several:
        ``1 / sqrt(n * passive mean square)`` each, the passive car
        (``PASSIVE_DAMPING``) simulated on this road, so that the objective is the
        mean of the terms' mean squares relative to passive -- the report shows
        heave, pitch and roll each as a ratio to passive -- and passive scores 1.
        """
        terms = self.terms
        if len(terms) == 1:
            return {terms[0]: 1.0}
        import controllers
        from experiments.harness import simulate
        from experiments.metrics import ride_metrics

        passive = ride_metrics(simulate(self.case(controllers.build("passive", {"c": PASSIVE_DAMPING}, self.plant,
                                                                       self.damper)))[0])
        return {name: 1.0 / math.sqrt(len(terms) * self._term_mean_square(passive, name)) for name in terms}

    def _term_mean_square(self, metrics: Mapping[str, float], name: str) -> float:
        if name == self.plant.body_acceleration_output:
            return self.mean_square_of_metric(self.objective, metrics[self.objective])
        return metrics[TERM_METRICS[name]] ** 2

    @staticmethod
    def mean_square_of_metric(objective: str, value: float) -> float:
        return value if objective == "absorbed_power" else value * value

    def with_metric(self, metrics: Mapping[str, float]) -> dict[str, float]:
        """``metrics`` (of :func:`experiments.metrics.ride_metrics`) with :attr:`metric` added if it is the index."""
        out = dict(metrics)
        if self.metric == RIDE_INDEX:
            weights = self.term_weights
            out[RIDE_INDEX] = math.sqrt(sum(weights[name] ** 2 * self._term_mean_square(metrics, name)
                                            for name in self.terms))
        return out

    @cached_property
    def model(self) -> RideModel:
        """The plant and filter with the weighted rows of :attr:`term_weights`."""
        return RideModel.build(self.plant, self.objective, self.term_weights)

    @cached_property
    def unit_model(self) -> RideModel:
        """The same rows, unweighted (the compiled sample functions take the weights as an input)."""
        return RideModel.build(self.plant, self.objective, {name: 1.0 for name in self.terms})

    @property
    def output_weights(self) -> np.ndarray:
        """Row weights of :attr:`unit_model`'s performance output, shape (n_y,)."""
        weights = self.term_weights
        return np.array([weights[name] for name in self.terms])

    def case(self, controller: Any) -> Any:
        """A harness case of this problem with ``controller``."""
        from experiments.harness import SimulationCase

        return SimulationCase(self.plant, self.damper, controller, self.road, duration=self.duration, dt=self.dt,
                              controller_dt=self.controller_dt)

    @cached_property
    def road_samples(self) -> np.ndarray:
        """Road at every harness step, shape (N m + 1, n_corners) [m] (as the harness samples it)."""
        import controllers
        from experiments.harness import road_samples

        return road_samples(self.case(controllers.build("passive", {"c": PASSIVE_DAMPING}, self.plant,
                                                        self.damper)))

    def road_blocks(self) -> np.ndarray:
        """Road per sample at its ``m + 1`` step boundaries, shape (n_r, N (m + 1)) (CasADi map layout)."""
        m, N = self.steps_per_sample, self.n_samples
        road = self.road_samples
        index = np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]
        return road[index].transpose(2, 0, 1).reshape(road.shape[1], N * (m + 1))

    def metric_of(self, mean_square: float) -> float:
        """The bound's metric (:attr:`metric`) of a mean-square objective."""
        if self.metric == "absorbed_power":
            return mean_square
        return math.sqrt(max(mean_square, 0.0))

    def mean_square_of(self, metric: float) -> float:
        """Inverse of :meth:`metric_of`."""
        return metric if self.metric == "absorbed_power" else metric * metric


def resolved_travel_limit(problem: BoundProblem, passive_travel: float) -> float:
    """The problem's travel limit, or the passive car's maximum travel ``passive_travel`` [m]."""
    return problem.travel_limit if problem.travel_limit is not None else float(passive_travel)


def experiment_problem(vehicle: Any, road: Any, simulation: Any, **options: Any) -> BoundProblem:
    """The bound problem of one vehicle x road of a built experiment, on its simulation grid.

    ``vehicle`` and ``road`` are :class:`experiments.config.BuiltVehicle` / ``BuiltRoad``,
    ``simulation`` the experiment's simulation settings; ``options`` are further
    :class:`BoundProblem` fields (``objective``, ``travel_limit``, ...). The name is
    ``"<vehicle>/<road>"``.
    """
    if simulation.controller_dt is None:
        raise ValueError("simulation.controller_dt: the bound needs a controller sample period (the decision grid)")
    return BoundProblem(vehicle.plant, vehicle.damper, road.road, duration=simulation.duration, dt=simulation.dt,
                        controller_dt=simulation.controller_dt, name=f"{vehicle.name}/{road.name}", **options)
