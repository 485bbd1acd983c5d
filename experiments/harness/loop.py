"""The closed loop both engines simulate, written once against ``controllers.ops``.

Time discretisation (shared by both engines)
--------------------------------------------
* Plant: ``plant.linear_model(0)``, ``dx/dt = A x + B_r r + B_u f`` with the
  whole damper force ``f = c * v_def + f_add`` as input (docs/architecture.md).
  ``f_add`` is a held additive force per corner: always 0 for a semi-active
  damper (the term is then not even built), the command ``u`` for an
  actuator that ``adds_force`` (``plants.IdealForceActuator``) driven by a
  force-commanding controller, which holds ``c = nominal_damping`` so that the
  plant feels exactly ``c_nom v_def(t) + u``, as the design model does.
* Continuous command (:func:`continuous_command`): with such an actuator, a
  controller whose ``continuous`` dynamics declare an output map
  (``output_C``, ``output_D``) has ``f_add(t) = output_C x_c(t) + output_D
  w(t)`` evaluated inside the integrator instead of held: at every RK4
  stage (CasADi) and, being linear in ``[x; x_c]`` and the road, folded into
  the exact step map (NumPy, :meth:`LoopModel.commanded_matrices`). Then the
  real plant is the design model in closed loop with no hold error. With a
  semi-active damper the map is ignored (the held path, unchanged).
* The damper **coefficient** ``c_k`` is held over each step
  ``[t_k, t_k + dt)``; the force ``c_k v_def(t)`` follows the motion inside
  the step, as a real damper's does. With ``c`` held the loop is linear and
  time-invariant over the step, so the step can be integrated to high order
  (no first-order error from holding a force), which is why a passive run
  matches ``scipy.signal.lsim`` of ``linear_model(c)`` to ~1e-10.
* Road: linear between samples (first-order hold), as ``lsim`` assumes.
* Controller: runs at every ``steps_per_sample``-th step on measurements
  taken at ``t_k`` with the coefficient acting just before ``t_k``
  (``c_{k-1}``); its command is held until the next sample.
* Damper (the one place the semi-active constraint is enforced,
  :func:`damper_step`): at every step the held command becomes a target
  coefficient (``damper.clip`` or ``damper.coefficient_for_added_force`` at
  the current ``v_def``) and, for an actuator that adds force, the additive
  force ``damper.added_force``; then ``damper.step_coefficient`` applies the
  optional first-order lag: ``c_k = target + (c_{k-1} - target) exp(-dt/tau)``,
  i.e. the value the lag reaches at ``t_k + dt`` is used over the step (an
  ideal damper realizes its command within the step). At ``t = 0`` the lag
  starts at the first target (no start-up transient).

The two engines integrate the step by different methods so that tests hold
them against each other: CasADi uses classical RK4 (4th order, error
~(|lambda| dt)^5 / 120 per step, < 1e-11 for the paper's plants at 10 kHz);
NumPy uses the exact matrix-exponential map of the held-coefficient step
(the additive force is one more input held over the step).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import Controller, Measurement, available_corner_signals
from controllers.ops import Ops

#: Largest spectral radius times dt accepted for RK4 (per-step relative error
#: ~(0.2)^5/120 = 3e-6 on the fastest mode; the paper's plants are at ~0.03).
MAX_RHO_DT = 0.2


@dataclass(frozen=True, eq=False)
class LoopModel:
    """Matrices of the closed loop of one plant with one controller's continuous part.

    Attributes
    ----------
    A, B_r, B_u : ndarray
        ``plant.linear_model(0)`` split into road and force inputs.
    C, D_r, D_u : ndarray
        Its outputs, shape (n_y, .).
    C_v : ndarray, shape (n_corners, n_x)
        Rows giving ``v_def`` of every corner (v_def has no feedthrough).
    K_A, K_B : ndarray
        Controller continuous states ``d x_c/dt = K_A x_c + K_B w``.
    W_x, W_r, W_f : ndarray
        ``w = W_x x + W_r r + W_f f`` (the signals ``K_B`` acts on).
    output_names, state_names : tuple of str
    corner_names : dict
        Per-corner quantity -> signal names.
    H_x, H_c, H_r, H_f : ndarray or None
        The controller's continuous command map, if declared
        (``ContinuousDynamics.output_C``): ``u = H_x x + H_c x_c + H_r r + H_f f``
        with ``H_x = D_o W_x``, ``H_c = C_o``, ``H_r = D_o W_r``,
        ``H_f = D_o W_f`` (must be 0 to be used: no algebraic loop), shape
        (n_corners, .). None without a map.
    """

    A: np.ndarray
    B_r: np.ndarray
    B_u: np.ndarray
    C: np.ndarray
    D_r: np.ndarray
    D_u: np.ndarray
    C_v: np.ndarray
    K_A: np.ndarray
    K_B: np.ndarray
    W_x: np.ndarray
    W_r: np.ndarray
    W_f: np.ndarray
    output_names: tuple[str, ...]
    state_names: tuple[str, ...]
    corner_names: Mapping[str, list[str]]
    H_x: np.ndarray | None = None
    H_c: np.ndarray | None = None
    H_r: np.ndarray | None = None
    H_f: np.ndarray | None = None

    @property
    def has_command_map(self) -> bool:
        """True if the controller declared a continuous command map."""
        return self.H_c is not None

    @property
    def n_x(self) -> int:
        return self.A.shape[0]

    @property
    def n_corners(self) -> int:
        return self.C_v.shape[0]

    @property
    def n_xc(self) -> int:
        return self.K_A.shape[0]

    @property
    def n_z(self) -> int:
        return self.n_x + self.n_xc

    @property
    def added_force_input(self) -> np.ndarray:
        """``G_f`` of ``dz/dt = F z + G r + G_f f_add``, shape (n_z, n_corners): how a held force enters."""
        if not self.n_xc:
            return self.B_u.copy()
        return np.vstack([self.B_u, self.K_B @ self.W_f])

    def held_matrices(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F, G)`` of ``dz/dt = F z + G r`` with coefficients ``c`` held, z = [x; x_c]."""
        feedback = self.B_u * c[None, :] @ self.C_v  # B_u diag(c) C_v
        n_x, n_xc = self.n_x, self.n_xc
        F = np.zeros((self.n_z, self.n_z))
        F[:n_x, :n_x] = self.A + feedback
        G = np.vstack([self.B_r, self.K_B @ self.W_r]) if n_xc else self.B_r.copy()
        if n_xc:
            F[n_x:, :n_x] = self.K_B @ (self.W_x + self.W_f * c[None, :] @ self.C_v)
            F[n_x:, n_x:] = self.K_A
        return F, G

    def commanded_matrices(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F, G)`` of ``dz/dt = F z + G r`` with ``c`` held and the continuous command added.

        ``f_add = H_z z + H_r r`` with ``H_z = [H_x, H_c]`` enters like a held force
        (:attr:`added_force_input` ``G_f``): ``F = F_c + G_f H_z``, ``G = G_c + G_f H_r``.
        """
        if not self.has_command_map:
            raise ValueError("the controller declares no continuous command map (ContinuousDynamics.output_C)")
        F, G = self.held_matrices(c)
        G_f = self.added_force_input
        return F + G_f @ np.hstack([self.H_x, self.H_c]), G + G_f @ self.H_r


def build_loop(plant: Any, controller: Controller) -> LoopModel:
    """Split ``plant.linear_model(0)`` and attach ``controller.continuous``; validate both."""
    model = plant.linear_model(0.0)
    inputs = list(model.input_labels)
    outputs = list(model.output_labels)
    road_idx = [_index(inputs, name, "plant input") for name in plant.road_inputs]
    force_idx = [_index(inputs, name, "plant input") for name in plant.force_inputs]
    A = np.asarray(model.A, dtype=float)
    B = np.asarray(model.B, dtype=float)
    C = np.asarray(model.C, dtype=float)
    D = np.asarray(model.D, dtype=float)
    v_idx = [_index(outputs, name, "plant output") for name in plant.corner_signals("v_def")]
    if np.any(D[v_idx] != 0.0):
        raise ValueError("the plant's v_def outputs must not depend directly on its inputs")
    B_r, B_u = B[:, road_idx], B[:, force_idx]
    D_r, D_u = D[:, road_idx], D[:, force_idx]
    C_v = C[v_idx]
    n_x, n_corners = A.shape[0], len(force_idx)
    continuous = controller.continuous
    if continuous is None:
        K_A = np.zeros((0, 0))
        K_B = np.zeros((0, 0))
        W_x, W_r, W_f = np.zeros((0, n_x)), np.zeros((0, n_corners)), np.zeros((0, n_corners))
    else:
        K_A, K_B = continuous.A, continuous.B
        rows_x, rows_r, rows_f = [], [], []
        road_names = list(plant.road_inputs)
        for name in continuous.inputs:
            if name in road_names:
                rows_x.append(np.zeros(n_x))
                rows_r.append(np.eye(n_corners)[road_names.index(name)])
                rows_f.append(np.zeros(n_corners))
            elif name in outputs:
                i = outputs.index(name)
                rows_x.append(C[i]), rows_r.append(D_r[i]), rows_f.append(D_u[i])
            else:
                raise ValueError(f"controller continuous input {name!r} is neither a plant output nor a "
                                 f"road input; valid: {road_names + outputs}")
        W_x = np.array(rows_x).reshape(-1, n_x)
        W_r = np.array(rows_r).reshape(-1, n_corners)
        W_f = np.array(rows_f).reshape(-1, n_corners)
    command_map = {}
    if continuous is not None and continuous.has_output:
        C_o, D_o = continuous.output_C, continuous.output_D
        if C_o.shape[0] != n_corners:
            raise ValueError(f"controller continuous output_C has {C_o.shape[0]} rows; expected one per corner "
                             f"({n_corners})")
        command_map = {"H_x": D_o @ W_x, "H_c": C_o.copy(), "H_r": D_o @ W_r, "H_f": D_o @ W_f}
    return LoopModel(A=A, B_r=B_r, B_u=B_u, C=C, D_r=D_r, D_u=D_u, C_v=C_v, K_A=K_A, K_B=K_B,
                     W_x=W_x, W_r=W_r, W_f=W_f, output_names=tuple(outputs),
                     state_names=tuple(model.state_labels), corner_names=available_corner_signals(plant),
                     **command_map)


def _index(labels: list[str], name: str, what: str) -> int:
    try:
        return labels.index(name)
    except ValueError:
        raise ValueError(f"{what} {name!r} not found in the plant's linear model") from None


def adds_force(damper: Any, controller: Controller) -> bool:
    """True if the plant force has an additive part: an actuator that ``adds_force``, a force command
    (held over the step, or continuous: :func:`continuous_command`)."""
    return bool(getattr(damper, "adds_force", False)) and controller.command == "force"


def continuous_command(loop: LoopModel, damper: Any, controller: Controller) -> bool:
    """True if the added force is the controller's continuous command map, evaluated inside the
    integrator (an actuator that adds force and a declared ``ContinuousDynamics.output_C``).

    Raises
    ------
    ValueError
        If the map would be used but its ``output_D`` acts on plant outputs that depend on the
        damper force (an algebraic loop).
    """
    if not (adds_force(damper, controller) and loop.has_command_map):
        return False
    if np.any(loop.H_f != 0.0):
        raise ValueError(f"controller {controller.name!r}: the continuous output_D acts on plant outputs that "
                         f"depend on the damper force (an algebraic loop); remove output_D from those inputs")
    return True


def held_added_force(loop: LoopModel, damper: Any, controller: Controller) -> bool:
    """True if the additive force is the command held over the step (not :func:`continuous_command`)."""
    return adds_force(damper, controller) and not continuous_command(loop, damper, controller)


def command_map_force(ops: Ops, loop: LoopModel, x: Any, xc: Any, road: Any) -> Any:
    """The continuous command ``f_add = H_x x + H_c x_c + H_r r`` (:func:`continuous_command`)."""
    return ops.matvec(loop_matrix(ops, loop.H_x), x) + ops.matvec(loop_matrix(ops, loop.H_c), xc) \
        + ops.matvec(loop_matrix(ops, loop.H_r), road)


def held_coefficient_range(damper: Any, controller: Controller, n_corners: int) -> tuple[np.ndarray, ...]:
    """Extreme coefficient vectors the loop can hold: ``c_min`` and ``c_max``, or ``nominal_damping``
    alone when the actuator adds the force (it holds the nominal coefficient)."""
    if adds_force(damper, controller):
        return (np.asarray(controller.nominal_damping, dtype=float),)
    return tuple(np.full(n_corners, float(c)) for c in (damper.c_min, damper.c_max))


def initial_coefficient(damper: Any, controller: Controller, n_corners: int) -> np.ndarray:
    """Coefficient "acting before t = 0" (no motion, so no force): ``c_min``, or the nominal
    damping when the actuator adds the force (whose ``c_min`` is not finite)."""
    return held_coefficient_range(damper, controller, n_corners)[0].copy()


def check_step_size(loop: LoopModel, damper: Any, dt: float, controller: Controller) -> None:
    """Raise ValueError (naming ``dt``) if RK4 with ``dt`` would be inaccurate on this loop."""
    rho = 0.0
    commanded = continuous_command(loop, damper, controller)
    for c in held_coefficient_range(damper, controller, loop.n_corners):
        F, _ = loop.commanded_matrices(c) if commanded else loop.held_matrices(c)
        rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(F)))) if F.size else 0.0)
    if rho * dt > MAX_RHO_DT:
        raise ValueError(f"dt={dt!r} s is too large for the fastest closed-loop mode ({rho:.4g} rad/s, "
                         f"controller states included): need dt <= {MAX_RHO_DT / rho:.3g} s")


def loop_matrix(ops: Ops, value: Any) -> Any:
    """A loop matrix in the engine's array type; a CasADi symbol is used as is (the batch path
    passes the plant's matrices as parameters: :mod:`experiments.harness.batch`)."""
    return ops.constant(value) if isinstance(value, np.ndarray) else value


# -- the per-step semantics, written once for both engines ---------------------------------------
def noise_signals(case: Any, loop: LoopModel) -> tuple[str, ...]:
    """Names of the signals ``case.sensor_noise`` acts on, in the order of its draws (() without noise)."""
    if case.sensor_noise is None:
        return ()
    return tuple(name for name, _ in case.sensor_noise.signals(loop.corner_names,
                                                               loop.output_names + loop.state_names))


def noise_samples(case: Any, loop: LoopModel) -> np.ndarray:
    """The measurement noise of every controller sample, shape (case.n_samples, len(noise_signals))."""
    if case.sensor_noise is None:
        return np.zeros((case.n_samples, 0))
    pairs = case.sensor_noise.signals(loop.corner_names, loop.output_names + loop.state_names)
    return case.sensor_noise.samples(case.n_samples, [std for _, std in pairs])


def measure(ops: Ops, loop: LoopModel, x: Any, xc: Any, road: Any, damping: Any, time: Any,
            sample_time: float, added_force: Any = None, noise: Any = None) -> Measurement:
    """Measurement at a sample instant: outputs with the force acting just before it
    (``damping * v_def + added_force``; ``added_force`` None: no additive force), plus ``noise``
    (pairs (signal name, value) added to the signals the controller reads; None: none)."""
    force = damping * ops.matvec(loop_matrix(ops, loop.C_v), x)
    if added_force is not None:
        force = force + added_force
    y = ops.matvec(loop_matrix(ops, loop.C), x) + ops.matvec(loop_matrix(ops, loop.D_r), road) \
        + ops.matvec(loop_matrix(ops, loop.D_u), force)
    signals = {name: x[i] for i, name in enumerate(loop.state_names)}
    signals.update({name: y[i] for i, name in enumerate(loop.output_names)})
    for name, value in noise or ():
        signals[name] = signals[name] + value
    return Measurement(time=time, sample_time=sample_time, signals=signals, road=road, damping=damping,
                       continuous_state=xc, ops=ops, corner_names=loop.corner_names)


@dataclass(frozen=True)
class DamperStep:
    """What the damper does with the held command over one step (:func:`damper_step`).

    Attributes
    ----------
    coefficient : vector (n_corners,)
        Realized coefficient ``c`` over the step [N s/m] (after clip and lag).
    target : vector (n_corners,)
        Coefficient demanded of the damper, before the lag [N s/m].
    force_demand : vector (n_corners,)
        Force the controller asked for at the current ``v_def`` [N].
    added_force : vector (n_corners,) or None
        Held additive force ``f_add`` [N]; None when the damper adds none
        (semi-active dampers: the force is ``c * v_def`` alone).
    """

    coefficient: Any
    target: Any
    force_demand: Any
    added_force: Any = None


def damper_step(ops: Ops, damper: Any, controller: Controller, command: Any, v_def: Any,
                previous: Any, dt: float) -> DamperStep:
    """The damper, in one place: held command -> realized force ``c * v_def + f_add`` over the step.

    For a semi-active damper this is where the constraint is enforced and
    ``f_add`` is None (no additive force). For an actuator that adds force
    (:func:`adds_force`) under a force command ``u``: ``c`` is the controller's
    nominal damping and ``f_add = damper.added_force(u, ...)``.

    Parameters
    ----------
    command : vector (n_corners,)
        Held controller command (coefficient [N s/m] or added force [N]).
    v_def : vector (n_corners,)
        Current deflection rates [m/s].
    previous : vector (n_corners,)
        Realized coefficient over the previous step (the lag's state).
    """
    added = None
    if controller.command == "damping":
        force_demand = command * v_def
        target = damper.clip(command, ops=ops)
    else:
        nominal_values = np.asarray(controller.nominal_damping, dtype=float)
        nominal = ops.constant(nominal_values)
        force_demand = nominal * v_def + command
        target = damper.coefficient_for_added_force(command, v_def, nominal_values, ops=ops)
        if adds_force(damper, controller):
            added = damper.added_force(command, v_def, nominal_values, ops=ops)
    realized = damper.step_coefficient(previous, target, dt, ops=ops)
    return DamperStep(coefficient=realized, target=target, force_demand=force_demand, added_force=added)


def derivative(ops: Ops, loop: LoopModel, x: Any, xc: Any, road: Any, damping: Any,
               added_force: Any = None, commanded: bool = False) -> tuple[Any, Any]:
    """``(dx/dt, dx_c/dt)`` with the coefficient ``damping`` and the force ``added_force`` held
    (None: no additive force) and road ``road``; plant force ``damping * v_def + added_force``.
    ``commanded``: the added force is instead the continuous command map at this ``(x, x_c, r)``
    (:func:`command_map_force`; ``added_force`` must be None)."""
    if commanded:
        added_force = command_map_force(ops, loop, x, xc, road)
    force = damping * ops.matvec(loop_matrix(ops, loop.C_v), x)
    if added_force is not None:
        force = force + added_force
    dx = ops.matvec(loop_matrix(ops, loop.A), x) + ops.matvec(loop_matrix(ops, loop.B_r), road) \
        + ops.matvec(loop_matrix(ops, loop.B_u), force)
    if loop.n_xc == 0:
        return dx, xc
    w = ops.matvec(loop_matrix(ops, loop.W_x), x) + ops.matvec(loop_matrix(ops, loop.W_r), road) \
        + ops.matvec(loop_matrix(ops, loop.W_f), force)
    dxc = ops.matvec(loop_matrix(ops, loop.K_A), xc) + ops.matvec(loop_matrix(ops, loop.K_B), w)
    return dx, dxc


def check_controller_output(controller: Controller, n_command: int, n_state: int, n_corners: int) -> None:
    """Raise ValueError if ``update`` returned a command or state of the wrong size."""
    if n_command not in (1, n_corners):
        raise ValueError(f"controller {controller.name!r} returned a command of {n_command} values; "
                         f"expected 1 or one per corner ({n_corners})")
    if n_state != int(controller.n_states):
        raise ValueError(f"controller {controller.name!r} returned a state of {n_state} values; "
                         f"its n_states is {controller.n_states}")


class SimulationDiverged(RuntimeError):
    """The integrated states became NaN or infinite (reported with the case and the time)."""


def check_finite(case: Any, history: np.ndarray, dt: float, what: str = "the plant states",
                 start: float = 0.0) -> None:
    """Raise :class:`SimulationDiverged` if ``history`` (rows = samples ``dt`` apart) has a NaN or inf.

    Commands are checked too: the damper's clip would otherwise turn an
    infinite command into a bound (and C's ``fmin`` even a NaN) silently.
    """
    bad = ~np.isfinite(history)
    if bad.any():
        k = int(np.argmax(bad.reshape(bad.shape[0], -1).any(axis=1)))
        raise SimulationDiverged(f"case {case.name!r}: {what} became non-finite at t = {start + k * dt:.6g} s "
                                 f"(an unstable or ill-conditioned controller?)")


def controller_dt_of(case: Any) -> float:
    """Controller period [s] (``dt`` when the controller runs every step)."""
    return case.dt * case.steps_per_sample
