"""Clipped-optimal LQ (Tseng & Hedrick): the LQ-optimal active force, realized where the damper can.

Design model: ``plant.linear_model(c_nom)`` (the force ``u`` adds to a linear
damper ``c_nom``) with the comfort filter of ``objective`` appended
(:class:`controllers.ride_ocp.RideModel`, the model the bound and the MPC
optimize). The state-feedback Riccati solution (``control.lqr``, with the
cross term of the filter's feedthrough) minimizes::

    integral  y^2 + travel_weight * sum_i x_def_i^2 + force_weight * sum_i u_i^2  dt

``y`` is the performance output of ``objective`` (body acceleration, the
absorbed-power filter output or the Wk-weighted acceleration) [m/s^2];
``travel_weight`` [1/s^4] and ``force_weight`` [m^2/s^4/N^2] are the relative
prices of suspension travel and force. The command ``u = -K [x; x_f]`` is
realized by the damper as ``clip(c_nom + u / v_def)`` (the harness does this
conversion at every step, :mod:`controllers.base`).

Measurements: the plant states (``plant.linear_model(0).state_labels``, which
the harness measures exactly) and the filter states ``x_f``, which the
controller integrates from the measured body acceleration
(:class:`controllers.base.ContinuousDynamics`). With ``measurements`` (a list
of plant outputs, e.g. ``["a_s", "x_def"]``) the plant states are instead
estimated by a steady-state Kalman filter on the design model driven by
those outputs and by the force the damper applied, ``c v_def`` (the road
heights are estimated too, as random walks), run on the controller's sample
grid in its discrete state.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import control
import numpy as np
from scipy.linalg import expm

from controllers.base import (ContinuousDynamics, Controller, ControllerOutput, InformationStructure, Measurement,
                              per_corner)
from controllers.ops import Ops
from controllers.ride_ocp import OBJECTIVES, RideModel
from plants.validation import require_positive

#: Default price of suspension travel relative to the performance output [1/s^4].
DEFAULT_TRAVEL_WEIGHT = 1.0e2
#: Default price of force [m^2/s^4 per N^2].
DEFAULT_FORCE_WEIGHT = 1.0e-8
#: Decay rate of the observer's road-height model [1/s] (a random walk that forgets over ~10 s).
ROAD_LEAK = 0.1


def lq_design(model: RideModel, c_nom: np.ndarray, travel_weight: float,
              force_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """Riccati solution of the augmented model at ``c_nom``: gain ``K`` (n_corners, n_z) and cost-to-go
    matrix ``P`` (n_z, n_z) of the integral in the module docstring."""
    F, H = model.matrices(c_nom)
    Q = H.T @ H + travel_weight * model.C_def.T @ model.C_def
    R = model.J_u.T @ model.J_u + force_weight * np.eye(model.n_corners)
    K, P, _ = control.lqr(F, model.G_u, 0.5 * (Q + Q.T), 0.5 * (R + R.T), H.T @ model.J_u)
    return np.asarray(K, dtype=float), np.asarray(P, dtype=float)


def lq_gain(model: RideModel, c_nom: np.ndarray, travel_weight: float, force_weight: float) -> np.ndarray:
    """Riccati state-feedback gain ``K`` (n_corners, n_z) of the augmented model at ``c_nom``."""
    return lq_design(model, c_nom, travel_weight, force_weight)[0]


class ClippedLQ(Controller):
    """Clipped-optimal LQ law (module docstring).

    Parameters
    ----------
    plant, damper
    objective : str
        One of :data:`controllers.ride_ocp.OBJECTIVES` (default ``rms_accel``).
    travel_weight : float
        Price of ``x_def^2`` [1/s^4] (> 0).
    force_weight : float
        Price of ``u^2`` [m^2/s^4/N^2] (> 0).
    nominal_damping : float or per-corner, optional
        ``c_nom`` [N s/m]; default the middle of the damper's range.
    measurements : list of str, optional
        Plant outputs an observer estimates the states from; None: the states are measured.
    measurement_noise : float
        Standard deviation of each measurement for the observer (same units as the
        outputs); with ``process_noise`` it sets the observer's bandwidth.
    process_noise : float
        Intensity of the road heights' random walk [m/sqrt(s)] for the observer.
    sample_time : float
        Controller period for the observer's discretization [s] (must equal the harness's).
    """

    name = "lq"
    command = "force"

    def __init__(self, plant: Any, damper: Any, objective: str = "rms_accel",
                 travel_weight: float = DEFAULT_TRAVEL_WEIGHT, force_weight: float = DEFAULT_FORCE_WEIGHT,
                 nominal_damping: Any = None, measurements: Sequence[str] | None = None,
                 measurement_noise: float = 1e-2, process_noise: float = 0.1, sample_time: float = 1e-3) -> None:
        super().__init__(plant, damper)
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        self.objective = objective
        self.travel_weight = require_positive("travel_weight", travel_weight)
        self.force_weight = require_positive("force_weight", force_weight)
        if nominal_damping is None:
            nominal_damping = 0.5 * (float(damper.c_min) + float(damper.c_max))
        self.nominal_damping = per_corner(plant, "nominal_damping", nominal_damping)
        model = RideModel.build(plant, objective)
        self.model = model
        self.gain = lq_gain(model, self.nominal_damping, self.travel_weight, self.force_weight)
        labels = plant.linear_model(0.0)
        self.state_names = tuple(labels.state_labels)
        if model.n_f:  # the comfort filter of the measured body acceleration, integrated with the plant
            self.continuous = ContinuousDynamics(A=model.F0[model.n_x:, model.n_x:], B=_filter_input(model),
                                                 inputs=(plant.body_acceleration_output,))
        self.measurements = None if measurements is None else tuple(measurements)
        self.sample_time = require_positive("sample_time", sample_time)
        if self.measurements is not None:
            self._observer = _kalman_predictor(plant, self.nominal_damping, self.measurements,
                                               require_positive("measurement_noise", measurement_noise),
                                               require_positive("process_noise", process_noise), self.sample_time)
            self.n_states = model.n_x + plant.n_corners  # plant states and the road heights

    def parameters(self) -> dict[str, np.ndarray]:
        params = {"K": self.gain}
        if self.measurements is not None:
            params.update(self._observer)
        return params

    def structure_key(self):
        return (super().structure_key(), self.state_names, self.measurements, self.sample_time)

    def information(self) -> InformationStructure:
        """The plant states (or the observer's measurements), the deflection rate, and the comfort filter's input."""
        read = self.state_names if self.measurements is None else self.measurements
        extra = ("v_def",) + (() if self.continuous is None else tuple(self.continuous.inputs))
        signals = tuple(dict.fromkeys((*read, *extra)))
        estimator = "" if self.measurements is None else \
            f"Kalman predictor of the plant states from {', '.join(self.measurements)}"
        return InformationStructure(signals, estimator=estimator)

    def update(self, ops: Ops, params: Mapping[str, Any], state: Any, measurement: Measurement) -> ControllerOutput:
        if self.measurements is None:
            x = ops.stack([measurement.signal(name) for name in self.state_names])
            next_state = state
        else:
            if abs(measurement.sample_time - self.sample_time) > 1e-9 * self.sample_time:
                raise ValueError(f"controller 'lq': sample_time={self.sample_time} s but the harness samples every "
                                 f"{measurement.sample_time} s; pass sample_time={measurement.sample_time}")
            y = ops.stack([measurement.signal(name) for name in self.measurements])
            force = measurement.damping * measurement.corner("v_def")
            # predictor form: x_hat(k) was predicted at k-1; correct with y(k), then predict k+1
            innovation = y - ops.matvec(params["C"], state) - ops.matvec(params["D"], force)
            estimate = state + ops.matvec(params["L"], innovation)
            x = ops.stack([estimate[i] for i in range(self.model.n_x)])
            next_state = None  # set below, after the command is known
        z = x if not self.model.n_f else ops.stack([x[i] for i in range(self.model.n_x)]
                                                    + [measurement.continuous_state[i] for i in range(self.model.n_f)])
        u = -ops.matvec(params["K"], z)
        if self.measurements is not None:
            # the force over the next sample, estimated as the commanded one
            applied = ops.constant(self.nominal_damping) * measurement.corner("v_def") + u
            next_state = ops.matvec(params["Phi"], estimate) + ops.matvec(params["Gamma"], applied)
        return ControllerOutput(command=u, state=next_state)


def _filter_input(model: RideModel) -> np.ndarray:
    """``B_f`` of the comfort filter (its input is the body acceleration)."""
    # F0[n_x:, :n_x] = B_f C_a and G[n_x:] = B_f D_ar; recover B_f from the filter directly
    from controllers.ride_ocp import objective_filter

    return np.asarray(objective_filter(model.objective).B, dtype=float)


def _kalman_predictor(plant: Any, c_nom: np.ndarray, measurements: Sequence[str], measurement_noise: float,
                      process_noise: float, T: float) -> dict[str, np.ndarray]:
    """Steady-state Kalman gain of ``[x; x_r]`` sampled at ``T``: plant states and road heights (a random
    walk of intensity ``process_noise``), the damper force held over the sample (exact ZOH)."""
    model = plant.linear_model(0.0)
    inputs, outputs = list(model.input_labels), list(model.output_labels)
    rows = []
    for name in measurements:
        if name not in outputs:
            raise ValueError(f"measurements: {name!r} is not an output of the plant; valid: {outputs}")
        rows.append(outputs.index(name))
    if not rows:
        raise ValueError("measurements must name at least one plant output")
    road = [inputs.index(n) for n in plant.road_inputs]
    force = [inputs.index(n) for n in plant.force_inputs]
    A, B = np.asarray(model.A, float), np.asarray(model.B, float)
    C, D = np.asarray(model.C, float)[rows], np.asarray(model.D, float)[rows]
    n, n_r, n_u = A.shape[0], len(road), len(force)
    n_a = n + n_r
    M = np.zeros((n_a + n_u, n_a + n_u))
    M[:n, :n], M[:n, n:n_a], M[:n, n_a:] = A, B[:, road], B[:, force]
    # a slow leak makes the road heights detectable: a common offset of body, wheels and road is not seen
    M[n:n_a, n:n_a] = -ROAD_LEAK * np.eye(n_r)
    E = expm(M * T)
    Phi, Gamma = E[:n_a, :n_a], E[:n_a, n_a:]
    C_a = np.hstack([C, D[:, road]])
    W = np.zeros((n_a, n_a))
    W[n:, n:] = process_noise ** 2 * T * np.eye(n_r)
    W += 1e-14 * np.eye(n_a)
    V = measurement_noise ** 2 * np.eye(len(rows))
    P = control.dare(Phi.T, C_a.T, W, V)[0]
    L = P @ C_a.T @ np.linalg.inv(C_a @ P @ C_a.T + V)  # correction gain
    return {"Phi": Phi, "Gamma": Gamma, "C": C_a, "D": D[:, force], "L": L}
