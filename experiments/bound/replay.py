"""Replay a coefficient schedule open loop through the harness (the bound's consistency check)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import Controller, ControllerOutput, Measurement
from controllers.ops import Ops


class Schedule(Controller):
    """Open-loop damping schedule: ``c_k`` at the ``k``-th controller sample (NumPy engine only).

    Parameters
    ----------
    plant, damper
    schedule : ndarray, shape (N, n_corners)
        Coefficient per sample and corner [N s/m]; the last value is held beyond ``N``.
    """

    name = "schedule"
    command = "damping"

    def __init__(self, plant: Any, damper: Any, schedule: np.ndarray) -> None:
        super().__init__(plant, damper)
        schedule = np.asarray(schedule, dtype=float)
        if schedule.ndim != 2 or schedule.shape[1] != plant.n_corners or schedule.shape[0] < 1:
            raise ValueError(f"schedule must have shape (n_samples, {plant.n_corners}), got {schedule.shape}")
        self.schedule = schedule
        self.n_states = 1  # the sample counter

    def update(self, ops: Ops, params: Mapping[str, Any], state: Any, measurement: Measurement) -> ControllerOutput:
        if ops.name != "numpy":
            raise ValueError("the schedule replay runs on engine='numpy' only")
        k = min(int(round(float(state[0]))), self.schedule.shape[0] - 1)
        return ControllerOutput(command=self.schedule[k], state=np.array([k + 1.0]))


@dataclass(frozen=True)
class Replay:
    """A schedule replayed through the harness.

    Attributes
    ----------
    result : SimulationResult
    metrics : dict[str, float]
        :func:`experiments.metrics.ride_metrics` of the result.
    metric : float
        The problem's objective metric from ``metrics``.
    relative_difference : float
        ``metric / predicted - 1``: how far the OCP's prediction is from the harness.
    """

    result: Any
    metrics: Mapping[str, float]
    metric: float
    relative_difference: float


def replay(problem: Any, c: np.ndarray, predicted_metric: float) -> Replay:
    """Simulate schedule ``c`` (N, n_corners) on ``problem`` with the NumPy engine and compare."""
    from experiments.harness import simulate
    from experiments.metrics import ride_metrics

    result = simulate(problem.case(Schedule(problem.plant, problem.damper, c)), engine="numpy")[0]
    metrics = problem.with_metric(ride_metrics(result))
    metric = float(metrics[problem.metric])
    return Replay(result=result, metrics=metrics, metric=metric,
                  relative_difference=metric / predicted_metric - 1.0 if predicted_metric else float("inf"))
