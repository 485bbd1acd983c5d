"""Reference engine: a plain loop, one case at a time, exact step map.

Independent of the CasADi engine in how the plant step is integrated: with
the damper coefficient ``c`` held over ``[t_k, t_k + dt)`` and the road
linear in between, the step is solved exactly with one matrix exponential
(Van Loan's augmented matrix)::

    expm(dt * [[F(c), G, G_f, 0], [0, 0, 0, I/dt], [0, 0, 0, 0], [0, 0, 0, 0]])
        = [[Phi, Gamma0, Gamma_f, Gamma1], ...]
    z_{k+1} = Phi z_k + Gamma0 r_k + Gamma1 (r_{k+1} - r_k) + Gamma_f f_add

``f_add`` is the additive force held over the step (an actuator that adds
force, :func:`experiments.harness.loop.adds_force`); without one the
``G_f`` block is left out (zero columns: the same matrix as before it existed).
A continuous command (:func:`experiments.harness.loop.continuous_command`)
``f_add = H_z z + H_r r`` is linear in the state and the road, so it is folded
into ``F`` and ``G`` (:meth:`LoopModel.commanded_matrices`) and the step stays
exact, with no ``G_f`` block either.
Maps are cached by the value of ``c`` (two-state laws visit few values).
Slow (a Python loop) but simple: it is the yardstick of the compiled engine.
"""

from __future__ import annotations


import numpy as np
from scipy.linalg import expm

from controllers.ops import NUMPY
from experiments.harness.case import SimulationCase
from experiments.harness.loop import (LoopModel, adds_force, build_loop, check_controller_output, check_finite,
                                      command_map_force, continuous_command, controller_dt_of, damper_step,
                                      initial_coefficient, measure, noise_samples, noise_signals)
from experiments.harness.result import SimulationResult, assemble

#: Cached step maps per case before the cache is emptied (bounds memory for continuous laws).
_MAX_CACHED_MAPS = 4096


class _StepMaps:
    """Exact step maps ``(Phi, Gamma0, Gamma1, Gamma_f)`` of the held-coefficient loop, cached by coefficient.

    ``Gamma_f`` has ``n_corners`` columns if ``added_force`` (else none).
    """

    def __init__(self, loop: LoopModel, dt: float, added_force: bool = False, commanded: bool = False) -> None:
        self.loop, self.dt = loop, dt
        self.matrices = loop.commanded_matrices if commanded else loop.held_matrices
        self.G_f = loop.added_force_input if added_force else np.zeros((loop.n_z, 0))
        self.cache: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def __call__(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        key = c.tobytes()
        maps = self.cache.get(key)
        if maps is None:
            if len(self.cache) >= _MAX_CACHED_MAPS:
                self.cache.clear()
            F, G = self.matrices(c)
            n_z, n_r, n_f = F.shape[0], G.shape[1], self.G_f.shape[1]
            held = n_z + n_r + n_f  # first column of the road-slope block
            M = np.zeros((held + n_r, held + n_r))
            M[:n_z, :n_z] = F
            M[:n_z, n_z:n_z + n_r] = G
            M[:n_z, n_z + n_r:held] = self.G_f
            M[n_z:n_z + n_r, held:] = np.eye(n_r) / self.dt
            E = expm(M * self.dt)
            maps = (E[:n_z, :n_z], E[:n_z, n_z:n_z + n_r], E[:n_z, held:], E[:n_z, n_z + n_r:held])
            self.cache[key] = maps
        return maps


def simulate_numpy(case: SimulationCase, road: np.ndarray, loop: LoopModel | None = None) -> SimulationResult:
    """Simulate ``case`` with the reference engine; ``road`` is (n_steps + 1, n_corners) [m]."""
    loop = build_loop(case.plant, case.controller) if loop is None else loop
    controller, damper, dt = case.controller, case.damper, case.dt
    n_t, m = case.n_steps + 1, case.steps_per_sample
    sample_time = controller_dt_of(case)
    params = {key: np.asarray(value, dtype=float) for key, value in controller.parameters().items()}
    added = adds_force(damper, controller)
    commanded = continuous_command(loop, damper, controller)  # f_add(t) inside the step map, not held
    maps = _StepMaps(loop, dt, added and not commanded, commanded)
    n_x, n_c = loop.n_x, loop.n_corners
    z = np.zeros(loop.n_z)
    if loop.n_xc:
        z[n_x:] = controller.continuous.initial_state
    state = np.asarray(controller.initial_state(), dtype=float).reshape(-1)
    road_next = np.vstack([road, road[-1:]])  # value beyond the end only feeds a discarded step
    states = np.empty((n_t, n_x))
    damping = np.empty((n_t, n_c))
    target_log = np.empty((n_t, n_c))
    demand_log = np.empty((n_t, n_c))
    added_log = np.zeros((n_t, n_c)) if added else None
    previous = initial_coefficient(damper, controller, n_c)  # before t = 0 (zero motion: it exerts no force)
    previous_added = np.zeros(n_c) if added else None
    command = None
    noisy, noise = noise_signals(case, loop), noise_samples(case, loop)
    for k in range(n_t):
        x, xc = z[:n_x], z[n_x:]
        if commanded:  # the force acting at t_k is the continuous command there
            previous_added = command_map_force(NUMPY, loop, x, xc, road[k])
        if k % m == 0:
            measurement = measure(NUMPY, loop, x, xc, road[k], previous, k * dt, sample_time, previous_added,
                                  tuple(zip(noisy, noise[k // m])))
            output = controller.update(NUMPY, params, state, measurement)
            command = np.asarray(output.command, dtype=float).reshape(-1)
            state = np.asarray(output.state, dtype=float).reshape(-1)
            check_controller_output(controller, command.size, state.size, n_c)
            check_finite(case, command[None, :], dt, "the controller command", start=k * dt)
            command = np.broadcast_to(command, (n_c,))
        if commanded:
            command = previous_added
        v_def = loop.C_v @ x
        if k == 0:  # the lag starts at the first target: no start-up transient
            previous = damper_step(NUMPY, damper, controller, command, v_def, previous, dt).target
        step = damper_step(NUMPY, damper, controller, command, v_def, previous, dt)
        c = np.asarray(step.coefficient, dtype=float).reshape(n_c)
        states[k], damping[k], target_log[k], demand_log[k] = x, c, step.target, step.force_demand
        phi, gamma0, gamma1, gamma_f = maps(c)
        z = phi @ z + gamma0 @ road_next[k] + gamma1 @ (road_next[k + 1] - road_next[k])
        if commanded:
            added_log[k] = np.asarray(step.added_force, dtype=float).reshape(n_c)
        elif added:
            previous_added = np.asarray(step.added_force, dtype=float).reshape(n_c)
            added_log[k] = previous_added
            z = z + gamma_f @ previous_added
        previous = c
    check_finite(case, states, dt)
    return assemble(case, loop, road, states, damping, target_log, demand_log, added_log)
