"""H-infinity controllers in the semi-active loop: the paper's model-following scheme and the direct one.

K (from :func:`synthesis.synthesize` or any file :func:`synthesis.export.save_controller`
wrote) maps measured outputs of the design model ``plant.linear_model(c_nom)``
to the forces ``u`` added to the nominal damper ``c_nom`` (one per corner; a
single K serves every corner of a vehicle). The damper realizes
``c = clip(c_nom + u / v_def, c_min, c_max)`` with the small-``|v_def|``
guard of :meth:`plants.SemiActiveDamper.coefficient_for_added_force` (the
harness does this conversion at every integration step, see
:mod:`controllers.base`).

Schemes
-------
``model_following`` (paper Figure 4, DESIGN.md §3)
    K runs in closed loop with an *unconstrained* copy ``P_m`` of the design
    model, driven by the same road as the real plant. Its force command is
    applied, saturated, to the real plant, whose motion never feeds back into
    K: the loop K-P_m is linear and stable by design whatever the damper
    does, at the price of K not seeing the real car. (In a vehicle the road
    under the wheels is not measured; the scheme as the paper states it
    needs it, so this is a simulation idealization or needs a road
    estimator.)
``direct`` (clipped-optimal)
    K is fed by the real plant's measurements (noise-free here) and its
    output clipped by the damper: the standard scheme, which the paper warns
    is not guaranteed stable under saturation.

Time
----
``discretize=None`` keeps K continuous: its states (and, for
``model_following``, those of ``P_m``) are integrated by the harness with the
plant (:class:`controllers.base.ContinuousDynamics`) and its output is
sampled every controller period (for ``model_following`` with
``plants.IdealForceActuator`` the declared output map is applied
continuously instead, so that the real plant is exactly the K-P_m loop). ``discretize="tustin"`` or ``"zoh"``
samples K at ``sample_time`` with :func:`synthesis.transform.discretize`
(which warns if a pole is beyond Nyquist) and runs it in the controller's
discrete state, as an ECU would; for ``model_following`` the ECU also runs
``P_m``, sampled exactly for held inputs (zero-order hold on ``u`` and on the
road samples). A controller file that is already discrete runs at its own
sample time. The harness's ``controller_dt`` must equal ``sample_time``
(checked at the first sample).

>>> K = build_hinf(plant, damper, design="synthesis/designs/quarter_car.yaml")
>>> K = build_hinf(plant, damper, controller="K.json", scheme="direct", discretize="tustin")
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Hashable, Mapping
from pathlib import Path
from typing import Any

import control
import numpy as np

from controllers.base import (ContinuousDynamics, Controller, ControllerOutput, InformationStructure, Measurement,
                              corner_quantities)
from controllers.ops import Ops
from synthesis.export import ControllerRecord, load_controller
from plants.validation import require_positive

__all__ = ["DISCRETIZATIONS", "SCHEMES", "HinfController", "HinfDirect", "HinfModelFollowing", "build_hinf",
           "record_from_design", "resolve_record"]

#: Valid values of the ``scheme`` parameter.
SCHEMES = ("model_following", "direct")
#: Valid values of the ``discretize`` parameter (None: continuous K).
DISCRETIZATIONS = (None, "tustin", "zoh")
#: Relative tolerance when comparing the harness's controller period with ``sample_time``.
_SAMPLE_TIME_RTOL = 1e-9

# Controllers synthesized from weights files in this process, by SHA-256 of the file's bytes
# (a memo so that an experiment building one H-infinity controller per vehicle and road does
# not solve the same LMI twice; the on-disk cache is experiments.cache).
_SYNTHESIZED: dict[str, ControllerRecord] = {}


# ----------------------------------------------------------------------------- sources
def record_from_design(design: Any) -> ControllerRecord:
    """A :class:`ControllerRecord` of a :class:`synthesis.Design` (K, gamma, certificate, weights, c_nom)."""
    return ControllerRecord.from_statespace(
        design.K, gamma=design.gamma, certified_norm=design.certified_norm, weights_text=design.weights_text,
        c_nom=design.c_nom, plant_name=design.plant_name, method=getattr(design.result, "method", None))


def resolve_record(design: Any = None, controller: Any = None) -> ControllerRecord:
    """The controller record named by exactly one of ``design`` and ``controller``.

    Parameters
    ----------
    design : str, Path, synthesis.DesignSpec or synthesis.Design, optional
        A weights file (synthesized here, memoized per process by the SHA-256
        of its bytes; a relative path is relative to the working folder), the
        name of a shipped one (``"quarter_car"``, ``"six_axle"``), a validated
        spec, or a finished design.
    controller : str, Path, ControllerRecord or control.StateSpace, optional
        A controller file (``.json``, ``.yaml``, ``.npz``, ``.mat``) or a record.
        A bare StateSpace carries no ``c_nom``.

    Raises
    ------
    ValueError
        Neither or both given, a file that cannot be read, a failed synthesis.
    """
    if (design is None) == (controller is None):
        raise ValueError("give exactly one of 'design' (a weights YAML file) and 'controller' "
                         "(an exported controller file)")
    if controller is not None:
        if isinstance(controller, ControllerRecord):
            return controller
        if isinstance(controller, control.StateSpace):
            return ControllerRecord.from_statespace(controller)
        if isinstance(controller, (str, os.PathLike)):
            return load_controller(controller)
        raise ValueError(f"controller must be a controller file path or a ControllerRecord, got "
                         f"{type(controller).__name__}")
    from synthesis.design import Design, DesignSpec, synthesize

    if isinstance(design, Design):
        return record_from_design(design)
    if isinstance(design, DesignSpec):
        return record_from_design(synthesize(design))
    if not isinstance(design, (str, os.PathLike)):
        raise ValueError(f"design must be a weights file path, a DesignSpec or a Design, got {type(design).__name__}")
    path = Path(design)
    # a bare name that is not a file here is a shipped design's name (a folder named like one, e.g. a
    # run's output folder `semiactive run ... -o six_axle_tuned_direct`, does not shadow it)
    if isinstance(design, str) and not path.is_file() and path.suffix == "" and len(path.parts) == 1:
        from synthesis.design import shipped_design, shipped_designs

        if design in shipped_designs():  # a shipped weights file by name: design: quarter_car
            path = shipped_design(design)
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as error:
        raise ValueError(f"design: cannot read the weights file {str(path)!r}: {error.strerror or error}") from None
    record = _SYNTHESIZED.get(digest)
    if record is None:
        record = record_from_design(synthesize(path))
        _SYNTHESIZED[digest] = record
    return record


# ----------------------------------------------------------------------------- helpers


def _nominal_damping(plant: Any, record: ControllerRecord, override: Any) -> np.ndarray:
    value = record.c_nom if override is None else override
    if value is None:
        raise ValueError("the controller has no c_nom (nominal damping of its design model); export it with "
                         "c_nom or pass nominal_damping [N s/m]")
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.size == 1:
        array = np.full(plant.n_corners, float(array[0]))
    if array.shape != (plant.n_corners,) or not np.all(np.isfinite(array)) or np.any(array < 0):
        raise ValueError(f"nominal_damping must be a number >= 0 or {plant.n_corners} of them [N s/m], got {value!r}")
    return array


def _ordered_controller(plant: Any, record: ControllerRecord) -> control.StateSpace:
    """K with its outputs in ``plant.force_inputs`` order; its inputs checked against the plant's outputs."""
    forces = list(plant.force_inputs)
    outputs = list(record.output_names)
    if sorted(outputs) != sorted(forces):
        raise ValueError(f"controller outputs {outputs} must be the plant's damper-force inputs {forces} "
                         f"(controller designed for plant {record.plant_name!r}, simulated on {plant.name!r})")
    model_outputs = set(plant.linear_model(0.0).output_labels)
    unknown = [name for name in record.input_names if name not in model_outputs]
    if unknown:
        raise ValueError(f"controller inputs {unknown} are not outputs of plant {plant.name!r}; "
                         f"valid: {sorted(model_outputs)}")
    order = [outputs.index(name) for name in forces]
    return control.ss(record.A, record.B, record.C[order], record.D[order], record.dt,
                      inputs=list(record.input_names), outputs=forces, name="K")


def _named_model(plant: Any, c_nom: np.ndarray, dt: float = 0.0) -> control.StateSpace:
    c = float(c_nom[0]) if plant.n_corners == 1 else c_nom
    model = plant.linear_model(c)
    Pm = control.ss(model.A, model.B, model.C, model.D, inputs=list(model.input_labels),
                    outputs=list(model.output_labels), states=list(model.state_labels), name="P_m")
    if dt > 0:
        Pm = control.sample_system(Pm, dt, method="zoh", name="P_m")
    return Pm


def _close_model_loop(Pm: control.StateSpace, K: control.StateSpace, roads: list[str], forces: list[str],
                      dt: float) -> control.StateSpace:
    """The loop K-P_m from the road to ``u``, states ``[x_m; x_K]`` (continuous or both sampled at ``dt``).

    ``y = C_y x_m + D_yr r + D_yu u`` and ``u = C_K x_K + D_K y``: when both K and the
    measured outputs have feedthrough (e.g. K reads a body acceleration), the loop is
    algebraic and is solved exactly, ``u = (I - D_K D_yu)^{-1} (C_K x_K + D_K (C_y x_m + D_yr r))``.

    Raises
    ------
    ValueError
        If ``I - D_K D_yu`` is singular (an ill-posed feedback loop).
    """
    outputs, inputs = list(Pm.output_labels), list(Pm.input_labels)
    rows = [outputs.index(name) for name in K.input_labels]
    r_cols = [inputs.index(name) for name in roads]
    u_cols = [inputs.index(name) for name in forces]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (Pm.A, Pm.B, Pm.C, Pm.D))
    Ak, Bk, Ck, Dk = (np.asarray(m, dtype=float) for m in (K.A, K.B, K.C, K.D))
    C_y, D_yr, D_yu = C[rows], D[rows][:, r_cols], D[rows][:, u_cols]
    n_m, n_k = A.shape[0], Ak.shape[0]
    M = np.eye(len(forces)) - Dk @ D_yu
    if np.linalg.cond(M) > 1e12:
        raise ValueError("the loop of K with the model P_m is ill-posed: I - D_K D_yu is singular "
                         "(K's feedthrough cancels the measured outputs' dependence on u)")
    # u = C_u z + D_u r with z = [x_m; x_K]
    C_u = np.linalg.solve(M, np.hstack([Dk @ C_y, Ck]))
    D_u = np.linalg.solve(M, Dk @ D_yr)
    A0 = np.block([[A, np.zeros((n_m, n_k))], [Bk @ C_y, Ak]])
    Bu0 = np.vstack([B[:, u_cols], Bk @ D_yu])
    Br0 = np.vstack([B[:, r_cols], Bk @ D_yr])
    states = [f"P_m_{name}" for name in Pm.state_labels] + [f"K_{name}" for name in K.state_labels]
    return control.ss(A0 + Bu0 @ C_u, Br0 + Bu0 @ D_u, C_u, D_u, dt if dt > 0 else 0,
                      inputs=roads, outputs=forces, states=states, name="K_P_m")


# ----------------------------------------------------------------------------- controllers
class HinfController(Controller):
    """Common part of both schemes: K, its certificate, c_nom, the time base.

    Attributes
    ----------
    record : ControllerRecord
        The controller as loaded (gamma, certified norm, weights hash, ...).
    K : control.StateSpace
        The controller run (outputs in ``plant.force_inputs`` order), continuous
        or sampled at :attr:`sample_time`.
    scheme : str
        ``"model_following"`` or ``"direct"``.
    sample_time : float or None
        Period of a discrete K [s]; None for a continuous K.
    discretization : synthesis.transform.DiscretizationResult or None
        How K was sampled (None if continuous or loaded discrete).
    """

    command = "force"
    scheme = ""

    def __init__(self, plant: Any, damper: Any, record: ControllerRecord, *, discretize: str | None = None,
                 sample_time: float = 1e-3, nominal_damping: Any = None) -> None:
        super().__init__(plant, damper)
        if not isinstance(record, ControllerRecord):
            raise ValueError(f"record must be a synthesis.export.ControllerRecord, got {type(record).__name__}")
        if discretize not in DISCRETIZATIONS:
            raise ValueError(f"discretize must be null (continuous K), 'tustin' or 'zoh', got {discretize!r}")
        sample_time = require_positive("sample_time", sample_time)
        self.record = record
        self.nominal_damping = _nominal_damping(plant, record, nominal_damping)
        K = _ordered_controller(plant, record)
        self.discretization = None
        if record.is_discrete:
            if discretize is not None:
                raise ValueError(f"discretize={discretize!r}: the controller file is already discrete "
                                 f"(dt = {record.dt} s); use discretize: null")
            self.sample_time: float | None = record.dt
        elif discretize is not None:
            from synthesis.transform import discretize as sample

            self.discretization = sample(K, sample_time, method=discretize)
            K = self.discretization.K
            self.sample_time = sample_time
        else:
            self.sample_time = None
        self.K = K
        self.measurements = tuple(record.input_names)

    # -- what reports read -------------------------------------------------------------------
    @property
    def gamma(self) -> float | None:
        """Design level of K (from the record)."""
        return self.record.gamma

    @property
    def certified_norm(self) -> float | None:
        """Closed-loop norm certified independently of the synthesis (from the record)."""
        return self.record.certified_norm

    def _check_sample_time(self, measurement: Measurement) -> None:
        if self.sample_time is None:
            return
        if abs(measurement.sample_time - self.sample_time) > _SAMPLE_TIME_RTOL * self.sample_time:
            raise ValueError(f"the discrete H-infinity controller runs at sample_time = {self.sample_time} s but "
                             f"the simulation's controller_dt is {measurement.sample_time} s; make them equal")

    def structure_key(self) -> Hashable:
        return (*super().structure_key(), self.scheme, self.sample_time, self.measurements)

    def parameters(self) -> dict[str, np.ndarray]:
        """K's (or the K-P_m loop's) matrices: C, D, and A, B when sampled."""
        params = {"C": self._C, "D": self._D}
        if self.sample_time is not None:
            params.update({"A": self._A, "B": self._B})
        return params


class HinfModelFollowing(HinfController):
    """The paper's scheme (Figure 4): K in closed loop with an unconstrained model copy P_m.

    Continuous K: the closed loop ``lft(P_m, K)`` from the road inputs to
    ``u`` is :attr:`continuous` (integrated by the harness, driven by the
    same road samples as the real plant); the command at ``t_k`` is its
    output ``C z(t_k) + D r(t_k)``, and that output map is declared
    continuous (:class:`controllers.base.ContinuousDynamics` ``output_C``,
    ``output_D``), so that with ``plants.IdealForceActuator`` the real plant
    gets ``u(t)`` without the hold and is exactly ``P_m`` in the loop. Discrete K: ``P_m`` sampled by ZOH at
    :attr:`sample_time`, K sampled by ``discretize``; their discrete closed
    loop (an algebraic loop through feedthrough solved exactly, see
    :func:`_close_model_loop`) is the controller's discrete state.
    """

    name = "hinf"
    scheme = "model_following"

    def __init__(self, plant: Any, damper: Any, record: ControllerRecord, *, model_plant: Any = None,
                 **options: Any) -> None:
        """``model_plant``: the plant whose ``linear_model(c_nom)`` is P_m (default ``plant``); pass the
        nominal design plant to simulate a real plant that differs from the controller's model."""
        super().__init__(plant, damper, record, **options)
        model_plant = plant if model_plant is None else model_plant
        for attribute in ("road_inputs", "force_inputs"):
            if list(getattr(model_plant, attribute)) != list(getattr(plant, attribute)):
                raise ValueError(f"model_plant must have the simulated plant's {attribute} "
                                 f"{list(getattr(plant, attribute))}, got {list(getattr(model_plant, attribute))}")
        self.model_plant = model_plant
        dt = 0.0 if self.sample_time is None else self.sample_time
        Pm = _named_model(model_plant, self.nominal_damping, dt)
        forces = list(plant.force_inputs)
        loop = _close_model_loop(Pm, self.K, list(plant.road_inputs), forces, dt)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (loop.A, loop.B, loop.C, loop.D))
        self.closed_loop = loop
        self._C, self._D = C, D
        if self.sample_time is None:
            # u = C z + D r holds at every instant: declared, so that a device realizing the force
            # exactly (IdealForceActuator) gets it continuously, as P_m does inside the loop
            self.continuous = ContinuousDynamics(A=A, B=B, inputs=tuple(plant.road_inputs), output_C=C, output_D=D)
            self._A = self._B = None
        else:
            self._A, self._B = A, B
            self.n_states = A.shape[0]

    def information(self) -> InformationStructure:
        """Nothing from the real vehicle: K reads the model P_m, which the road drives."""
        return InformationStructure((), road=True,
                                    model=f"K with P_m (c_nom), K measuring {', '.join(self.measurements)} of P_m")

    def update(self, ops: Ops, params: Mapping[str, Any], state: Any, measurement: Measurement) -> ControllerOutput:
        road = measurement.road
        if self.sample_time is None:
            z = measurement.continuous_state
            return ControllerOutput(command=ops.matvec(params["C"], z) + ops.matvec(params["D"], road), state=state)
        self._check_sample_time(measurement)
        u = ops.matvec(params["C"], state) + ops.matvec(params["D"], road)
        return ControllerOutput(command=u, state=ops.matvec(params["A"], state) + ops.matvec(params["B"], road))


class HinfDirect(HinfController):
    """Clipped-optimal scheme: K fed by the real plant's measured outputs, its force clipped by the damper.

    Continuous K: :attr:`continuous` integrates ``x_K' = A_K x_K + B_K y``
    with the real plant's outputs ``y``; the command is ``C_K x_K + D_K y`` at
    ``t_k``. Discrete K: ``x[k+1] = A x[k] + B y_k``, ``u_k = C x[k] + D y_k``.
    """

    name = "hinf"
    scheme = "direct"

    def __init__(self, plant: Any, damper: Any, record: ControllerRecord, **options: Any) -> None:
        super().__init__(plant, damper, record, **options)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (self.K.A, self.K.B, self.K.C, self.K.D))
        self._A, self._B, self._C, self._D = A, B, C, D
        if self.sample_time is None:
            self.continuous = ContinuousDynamics(A=A, B=B, inputs=self.measurements)
        else:
            self.n_states = A.shape[0]

    def information(self) -> InformationStructure:
        """K's measured outputs of the real vehicle (noise-free in the simulation)."""
        return InformationStructure(corner_quantities(self.plant, self.measurements))

    def update(self, ops: Ops, params: Mapping[str, Any], state: Any, measurement: Measurement) -> ControllerOutput:
        y = ops.stack([measurement.signal(name) for name in self.measurements])
        if self.sample_time is None:
            x = measurement.continuous_state
            return ControllerOutput(command=ops.matvec(params["C"], x) + ops.matvec(params["D"], y), state=state)
        self._check_sample_time(measurement)
        u = ops.matvec(params["C"], state) + ops.matvec(params["D"], y)
        return ControllerOutput(command=u, state=ops.matvec(params["A"], state) + ops.matvec(params["B"], y))


def build_hinf(plant: Any, damper: Any, design: Any = None, controller: Any = None,
               scheme: str = "model_following", discretize: str | None = None, sample_time: float = 1e-3,
               nominal_damping: Any = None) -> HinfController:
    """The registry's ``hinf`` controller.

    Parameters
    ----------
    plant, damper
        The simulated plant and its semi-active damper.
    design : str or Path, optional
        Weights YAML file (relative to the working folder) or the name of a
        shipped one (``quarter_car``, ``six_axle``); K is synthesized from it
        (memoized in the process by the SHA-256 of the file; ``semiactive
        reproduce`` caches on disk, :mod:`experiments.cache`). Exactly one of
        ``design`` and ``controller``.
    controller : str or Path, optional
        Exported controller file (``semiactive synth ... -o K.json``; any
        format of :func:`synthesis.export.load_controller`).
    scheme : {"model_following", "direct"}
        The paper's Figure 4 scheme, or K fed by the real plant's measurements.
    discretize : {None, "tustin", "zoh"}
        None runs K in continuous time; otherwise K is sampled at ``sample_time``.
    sample_time : float
        Period of a discretized K [s] (default 1e-3 s); must equal the
        simulation's ``controller_dt``.
    nominal_damping : float or sequence, optional
        Override of the record's ``c_nom`` [N s/m] (the damper ``u`` adds to).
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    record = resolve_record(design=design, controller=controller)
    cls = HinfModelFollowing if scheme == "model_following" else HinfDirect
    return cls(plant, damper, record, discretize=discretize, sample_time=sample_time,
               nominal_damping=nominal_damping)
