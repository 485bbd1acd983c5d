"""Receding-horizon control of the damper with road preview (IPOPT, the bound's model and objective).

At every re-plan instant the controller solves, from the measured state, the
finite-horizon version of the clairvoyant problem of :mod:`experiments.bound`:
the same model (plant and comfort filter, :class:`controllers.ride_ocp.RideModel`),
the same exact step (coefficient held, road linear between samples), the same
objective (mean square of the performance output), with

* the road ahead: ``preview`` seconds of it (default 0.2 s) from the ``road``
  object given (a preview sensor's ideal reading); without a road, the road
  is assumed to stay at its current height (no preview);
* the coefficient held over blocks of ``prediction_step`` (move blocking)
  with bounds ``[c_min, c_max]``: single shooting, so every IPOPT iterate is a
  valid plan;
* a soft travel penalty ``travel_weight * integral x_def^2`` and a terminal
  cost ``z' P z`` from the clipped-LQ design's Riccati solution
  (:func:`controllers.lq.lq_gain`'s problem), standing for the road beyond
  the horizon;
* a fixed budget per solve (``max_iter`` IPOPT iterations; optionally
  ``max_cpu_time``, which makes the result depend on the machine's load),
  warm-started from the previous plan shifted by one block. A solve that fails (IPOPT error, non-finite plan) falls back to the
  clipped-LQ law for that block; :attr:`PreviewMPC.fallbacks` counts them.

Between re-plans (every ``replan_every`` seconds, default one block) the plan
is applied open loop. The law runs on the NumPy engine only (each sample
calls IPOPT). On a vehicle (several corners) IPOPT approximates the Hessian by
L-BFGS: the exact-Hessian NLP is too large to build there (measured in the
constructor's comment). The plant states are measured (as the harness provides them).
The NLP is compiled to C once per structure and cached on disk
(:func:`controllers.ride_ocp.compiled_nlpsol`), so the first controller of a
new plant, objective or horizon takes a compile of a few seconds.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from controllers.base import (ContinuousDynamics, Controller, ControllerOutput, InformationStructure, Measurement,
                              per_corner)
from controllers.lq import DEFAULT_FORCE_WEIGHT, DEFAULT_TRAVEL_WEIGHT, _filter_input, lq_design
from controllers.ops import Ops
from controllers.ride_ocp import OBJECTIVES, RideModel, casadi_blas_threads, compiled_nlpsol
from plants.validation import require_positive

#: Coefficient scale of the decision variables [N s/m] (kN s/m).
_C_SCALE = 1e3
#: IPOPT statuses whose iterate is used as the plan (single shooting: every iterate is admissible).
_USABLE = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded",
           "Maximum_CpuTime_Exceeded", "Search_Direction_Becomes_Too_Small")


class PreviewMPC(Controller):
    """Preview MPC of the damping coefficient (module docstring).

    Parameters
    ----------
    plant, damper
    road : road object, optional
        Source of the preview (``wheel_displacements(plant, t)``); None: no preview.
    preview : float
        Horizon [s] (default 0.2).
    prediction_step : float
        Length of a block with one coefficient per corner [s] (default 5 ms); a
        whole multiple of ``sample_time``.
    replan_every : float, optional
        Re-plan period [s], a whole multiple of ``sample_time`` (default ``prediction_step``).
    objective : str
        One of :data:`controllers.ride_ocp.OBJECTIVES`.
    travel_weight : float
        Soft travel price [1/s^4] (the clipped-LQ law's unit).
    max_iter : int
        IPOPT iterations per solve.
    max_cpu_time : float, optional
        IPOPT CPU time per solve [s], to emulate a real-time budget. Default None: no time
        limit, only ``max_iter``, so that a run repeats exactly on any machine and load.
        (Measured, ninth session: with 0.2 s on the 6-axle Figure 9 stand-in at load 2-3, 3 of
        1001 solves stopped at the time limit and the ride index moved by 1.2 %; such
        solves are counted in :attr:`time_limited`.)
    sample_time : float
        Controller period [s]; must equal the harness's.
    weights : Mapping[str, float], optional
        Weight of each term of the objective, by plant output (the body acceleration, and on a
        vehicle ``a_pitch`` / ``a_roll``), as :meth:`controllers.ride_ocp.RideModel.build` takes
        them; default: the body acceleration alone. ``semiactive bound`` and ``reproduce --bound``
        pass the bound's own (:attr:`experiments.bound.problem.BoundProblem.term_weights`).

    Notes
    -----
    On a plant with several corners IPOPT uses its limited-memory (L-BFGS) Hessian: the
    exact-Hessian code of the 6-axle vehicle's horizon does not build (see the constructor).
    """

    name = "mpc"
    command = "damping"
    #: The harness engine this law needs (it calls IPOPT at every re-plan).
    engine = "numpy"

    def __init__(self, plant: Any, damper: Any, road: Any = None, preview: float = 0.2,
                 prediction_step: float = 5e-3, replan_every: float | None = None, objective: str = "rms_accel",
                 travel_weight: float = DEFAULT_TRAVEL_WEIGHT, max_iter: int = 15, max_cpu_time: float | None = None,
                 sample_time: float = 1e-3, weights: Mapping[str, float] | None = None) -> None:
        super().__init__(plant, damper)
        # measured (seventh session): for the paper's 6-axle vehicle the exact-Hessian single-shooting NLP
        # generated 664 MB of C at the default horizon (40 blocks x 12 corners; gcc at 8.8 GB when stopped
        # after 10 min), and with 10 blocks its CasADi graph was still building at 4 GB after 3.5 min; so a
        # plant with several corners gets IPOPT's limited-memory (L-BFGS) Hessian: only the gradient is coded
        self.exact_hessian = len(tuple(plant.force_inputs)) == 1
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        if road is not None and not hasattr(road, "wheel_displacements"):
            raise ValueError(f"road must provide wheel_displacements(plant, t), got {road!r}")
        if not (np.isfinite(damper.c_min) and np.isfinite(damper.c_max)):
            raise ValueError("damper: mpc commands a coefficient and needs finite c_min and c_max")
        if not isinstance(max_iter, int) or isinstance(max_iter, bool) or max_iter < 1:
            raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
        self.sample_time = require_positive("sample_time", sample_time)
        self.preview = require_positive("preview", preview)
        self.prediction_step = require_positive("prediction_step", prediction_step)
        replan_every = self.prediction_step if replan_every is None else require_positive("replan_every",
                                                                                          replan_every)
        self.steps_per_block = _whole("prediction_step", self.prediction_step, self.sample_time)
        self.replan_samples = _whole("replan_every", replan_every, self.sample_time)
        self.n_blocks = max(1, int(round(self.preview / self.prediction_step)))
        self.road, self.objective = road, objective
        self.travel_weight = require_positive("travel_weight", travel_weight)
        self.max_iter = max_iter
        self.max_cpu_time = None if max_cpu_time is None else require_positive("max_cpu_time", max_cpu_time)
        model = RideModel.build(plant, objective, weights)
        self.model = model
        self.state_names = tuple(plant.linear_model(0.0).state_labels)
        if model.n_f:
            self.continuous = ContinuousDynamics(A=model.F0[model.n_x:, model.n_x:], B=_filter_input(model),
                                                 inputs=(plant.body_acceleration_output,))
        # fallback and terminal cost: the clipped-LQ design at the middle of the range
        self.c_nom = per_corner(plant, "c_nom", 0.5 * (float(damper.c_min) + float(damper.c_max)))
        self.lq_gain, self.terminal = lq_design(model, self.c_nom, self.travel_weight, DEFAULT_FORCE_WEIGHT)
        self.n_states = 1  # sample counter (the plan itself is host-side state, see update)
        self._build_solver()
        self.fallbacks = 0
        self.time_limited = 0  # solves stopped by max_cpu_time (their plan is used)
        self.solves = 0
        self.iterations = 0
        self._plan: np.ndarray | None = None
        self._plan_start = 0
        self._road_cache: dict[int, np.ndarray] = {}

    # -- the NLP ----------------------------------------------------------------------------------
    def _build_solver(self) -> None:
        import casadi as ca

        model, m, n_c = self.model, self.steps_per_block, self.model.n_corners
        step = model.casadi_step(m, self.sample_time, float(self.damper.c_max))
        # MX calls of one step function: the generated code holds the step (and its derivatives) once
        z0 = ca.MX.sym("z0", model.n_z)
        R = ca.MX.sym("R", model.n_r, self.n_blocks * (m + 1))
        C = ca.MX.sym("C", n_c, self.n_blocks)
        z, cost = z0, 0
        C_def = ca.DM(model.C_def)
        for j in range(self.n_blocks):
            z, c_j = step(z, C[:, j] * _C_SCALE, R[:, j * (m + 1):(j + 1) * (m + 1)])
            cost = cost + c_j + self.travel_weight * self.prediction_step * ca.sumsqr(ca.mtimes(C_def, z))
        cost = cost + ca.mtimes([z.T, ca.DM(self.terminal), z])
        nlp = {"x": ca.vec(C), "p": ca.vertcat(z0, ca.vec(R)), "f": cost / self.preview}
        ipopt = {"max_iter": self.max_iter, "print_level": 0,
                 "sb": "yes", "tol": 1e-6, "mu_init": 1e-3, "bound_push": 1e-6, "bound_frac": 1e-6}
        if self.max_cpu_time is not None:
            ipopt["max_cpu_time"] = self.max_cpu_time
        if not self.exact_hessian:
            ipopt["hessian_approximation"] = "limited-memory"
        options = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
        self._solver = compiled_nlpsol("semiactive_mpc", nlp, options)
        self._lbx = np.full(n_c * self.n_blocks, self.damper.c_min / _C_SCALE)
        self._ubx = np.full(n_c * self.n_blocks, self.damper.c_max / _C_SCALE)

    def _road_ahead(self, k: int, now: np.ndarray) -> np.ndarray:
        """Road at the sample instants ``k ... k + n_blocks m`` (n_r, n_blocks (m + 1)) in block layout."""
        m, N = self.steps_per_block, self.n_blocks
        count = N * m + 1
        if self.road is None:
            samples = np.repeat(np.asarray(now, float)[None, :], count, axis=0)
        else:
            samples = self._road_samples(k, count)
        index = np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]
        return samples[index].transpose(2, 0, 1).reshape(samples.shape[1], N * (m + 1))

    def _road_samples(self, k: int, count: int) -> np.ndarray:
        """Road at samples ``k .. k + count - 1`` from cached chunks of 1000 samples."""
        chunk = 1000
        rows = []
        for start in range(k - k % chunk, k + count, chunk):
            block = self._road_cache.get(start)
            if block is None:
                t = (start + np.arange(chunk)) * self.sample_time
                block = np.asarray(self.road.wheel_displacements(self.plant, t), float)
                self._road_cache[start] = block
            rows.append(block)
        samples = np.vstack(rows)
        offset = k % chunk
        return samples[offset:offset + count]

    def _lq_coefficient(self, z: np.ndarray, v_def: np.ndarray) -> np.ndarray:
        u = -self.lq_gain @ z
        return np.asarray(self.damper.coefficient_for_added_force(u, v_def, self.c_nom), float).reshape(-1)

    def _replan(self, k: int, z: np.ndarray, road_now: np.ndarray, v_def: np.ndarray) -> None:
        n_c, N = self.model.n_corners, self.n_blocks
        if self._plan is None:
            guess = np.tile(np.clip(self._lq_coefficient(z, v_def), self.damper.c_min, self.damper.c_max)[:, None],
                            (1, N))
        else:  # shift the previous plan by the time elapsed, repeating its last block
            shift = (k - self._plan_start) // self.steps_per_block
            guess = np.concatenate([self._plan[:, shift:], np.repeat(self._plan[:, -1:], shift, axis=1)], axis=1)
        params = np.concatenate([z, self._road_ahead(k, road_now).ravel(order="F")])
        self.solves += 1
        try:
            with casadi_blas_threads(1):  # one core per solve, as in the bound (casadi_blas_threads)
                solution = self._solver(x0=(guess / _C_SCALE).ravel(order="F"), p=params, lbx=self._lbx,
                                        ubx=self._ubx)
            stats = self._solver.stats()
            plan = np.asarray(solution["x"]).reshape(N, n_c).T * _C_SCALE
            ok = stats.get("return_status") in _USABLE and np.all(np.isfinite(plan))
            self.iterations += int(stats.get("iter_count", 0))
            self.time_limited += stats.get("return_status") == "Maximum_CpuTime_Exceeded"
        except RuntimeError:
            ok = False
        if not ok:
            self.fallbacks += 1
            self._plan = None
            return
        self._plan = np.clip(plan, self.damper.c_min, self.damper.c_max)
        self._plan_start = k

    # -- the controller interface ---------------------------------------------------------------
    def structure_key(self):
        return (super().structure_key(), id(self))  # host-side solver: never shared between cases

    def information(self) -> InformationStructure:
        """The plant states, the deflection rate, the comfort filter's input, and the road ahead (a preview)."""
        extra = ("v_def",) + (() if self.continuous is None else tuple(self.continuous.inputs))
        return InformationStructure(tuple(dict.fromkeys((*self.state_names, *extra))), road=True,
                                    model=f"{self.preview:g} s of road preview, re-planned by IPOPT")

    def update(self, ops: Ops, params: Mapping[str, Any], state: Any, measurement: Measurement) -> ControllerOutput:
        if ops.name != "numpy":
            raise ValueError("controller 'mpc' runs on engine='numpy' only (it calls IPOPT at every re-plan)")
        if abs(measurement.sample_time - self.sample_time) > 1e-9 * self.sample_time:
            raise ValueError(f"controller 'mpc': sample_time={self.sample_time} s but the harness samples every "
                             f"{measurement.sample_time} s; pass sample_time={measurement.sample_time}")
        k = int(round(float(state[0])))
        if k == 0:  # a new run: forget the previous run's plan
            self._plan, self._road_cache = None, {}
        x = np.array([float(measurement.signal(name)) for name in self.state_names])
        z = np.concatenate([x, np.asarray(measurement.continuous_state, float).reshape(-1)]) if self.model.n_f else x
        v_def = np.asarray(measurement.corner("v_def"), float).reshape(-1)
        if self._plan is None or k - self._plan_start >= self.replan_samples:
            self._replan(k, z, np.asarray(measurement.road, float).reshape(-1), v_def)
        if self._plan is None:  # the solve failed: the clipped-LQ law for this sample
            command = self._lq_coefficient(z, v_def)
        else:
            block = min((k - self._plan_start) // self.steps_per_block, self.n_blocks - 1)
            command = self._plan[:, block]
        return ControllerOutput(command=command, state=np.array([k + 1.0]))


def _whole(field: str, value: float, unit: float) -> int:
    count = value / unit
    if round(count) < 1 or abs(count - round(count)) > 1e-9 * count:
        raise ValueError(f"{field} ({value} s) must be a whole multiple of sample_time ({unit} s)")
    return int(round(count))
