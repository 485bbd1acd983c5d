"""Multi-axle vehicle: rigid sprung body (heave, pitch, roll) on two wheels per axle.

The paper's 6-axle truck (§IV.B) is :meth:`MultiAxleVehicle.paper_six_axle`.

Coordinates and sign conventions
--------------------------------
All displacements are measured from static equilibrium, positive upward [m],
as in :mod:`plants.quarter_car`. Longitudinal positions are distances *behind*
the front axle [m]; lateral positions are positive toward the *left* wheels.

Generalized coordinates ``q = (z, theta, phi, x_u_1L, x_u_1R, x_u_2L, ...)``:

* ``z`` [m]: heave of the body at its centre of gravity (CG), up positive.
* ``theta`` [rad]: pitch, **positive nose-up** (front rises, rear drops).
* ``phi`` [rad]: roll, **positive left side up** (right side drops).
* ``x_u_<corner>`` [m]: vertical displacement of each wheel.

With ``a_i = axle_positions[i] - cg_position`` the distance of axle ``i``
behind the CG (negative for axles ahead of the CG) and ``y_j`` the lateral
position of corner ``j`` relative to the CG (``+track_width/2 -
cg_lateral_offset`` for a left wheel, ``-track_width/2 - cg_lateral_offset``
for a right wheel), the body's vertical displacement above corner ``j`` on
axle ``i`` is (small angles)::

    z_j = z - a_i * theta + y_j * phi          i.e.  z_corners = G @ (z, theta, phi)

``G`` (shape ``(n_corners, 3)``) is :attr:`MultiAxleVehicle.corner_geometry`.
Pitch here is nose-up positive, the opposite of the ISO 8855 pitch sign (a
right-handed rotation about the leftward y axis is nose-*down*); roll is the
ISO 8855 sign (right-handed about the forward x axis, y to the left).

Corner quantities follow :mod:`plants.quarter_car`: ``x_def = z_j - x_u_j``,
``v_def`` its rate, the damper force ``f = c v_def + u`` acts down on the body
at the corner and up on the wheel, ``tire_force = k_t (x_u - x_r)`` is the
dynamic tyre force. Corners are named ``"1L", "1R", "2L", ...`` (axle number
from the front, 1-based) and ordered that way in every per-corner array.

The equations of motion are Lagrange's with kinetic energy
``T = 1/2 (m_s z'^2 + I_pitch theta'^2 + I_roll phi'^2 + sum m_u x_u'^2)``
(coordinates at the CG, principal axes assumed, so the mass matrix is
diagonal), potential energy ``V = 1/2 sum k_s x_def^2 + 1/2 sum k_t
(x_u - x_r)^2`` and dissipation ``1/2 sum c v_def^2``. With the deflection map
``x_def = S q``, ``S = [G, -I]``: ``K = S^T K_s S + diag(0, K_t)``,
``C = S^T C_d S``, road force ``K_t x_r`` on the wheels, damper-force input
``-S^T u``.

Pitch and roll inertia of the paper's vehicle
---------------------------------------------
The paper gives neither. The defaults :data:`PAPER_PITCH_INERTIA` =
3.6e4 kg m^2 and :data:`PAPER_ROLL_INERTIA` = 4.4e3 kg m^2 scale truck models'
radii of gyration (about 2.0 m in pitch and 0.7 m in roll) to the 9000 kg body
(design notes, DESIGN.md §2); a uniform box of the body's size gives about
3e4 / 6e3. Results that depend on them should be checked over
:data:`PAPER_PITCH_INERTIA_BAND` and :data:`PAPER_ROLL_INERTIA_BAND`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from plants.validation import require_finite, require_finite_array, require_positive
from plants.quarter_car import GRAVITY

#: Default pitch inertia of the paper's 6-axle body [kg m^2] (not given by the paper).
PAPER_PITCH_INERTIA = 3.6e4
#: Default roll inertia of the paper's 6-axle body [kg m^2] (not given by the paper).
PAPER_ROLL_INERTIA = 4.4e3
#: Plausible range of the pitch inertia for sensitivity studies [kg m^2] (DESIGN.md §2).
PAPER_PITCH_INERTIA_BAND = (2.5e4, 7.5e4)
#: Plausible range of the roll inertia for sensitivity studies [kg m^2] (DESIGN.md §2).
PAPER_ROLL_INERTIA_BAND = (4.0e3, 6.5e3)

#: Body coordinates, outputs and their rates, in state order.
BODY_COORDINATES = ("z", "theta", "phi")
BODY_RATES = ("v_z", "omega_theta", "omega_phi")
BODY_ACCELERATIONS = ("a_heave", "a_pitch", "a_roll")
#: Per-corner outputs of :meth:`MultiAxleVehicle.linear_model`, in output order.
CORNER_OUTPUTS = ("a_s", "a_u", "x_def", "v_def", "tire_defl", "tire_force", "v_s")
#: Every per-corner quantity that :meth:`MultiAxleVehicle.signal` names
#: (outputs, the inputs ``x_r``/``u`` and the wheel states ``x_u``/``v_u``).
CORNER_QUANTITIES = CORNER_OUTPUTS + ("x_r", "u", "x_u", "v_u")

_SIDES = ("L", "R")


def _per_axle(name: str, value: float | Sequence[float], n_axles: int, positive: bool) -> tuple[float, ...]:
    """Broadcast a scalar or check a per-axle sequence; return a tuple of floats."""
    array = require_finite_array(name, value)
    if array.ndim == 0:
        array = np.full(n_axles, float(array))
    elif array.shape != (n_axles,):
        raise ValueError(f"{name} must be a scalar or have one entry per axle "
                         f"({n_axles}, like axle_positions), got shape {array.shape}")
    if positive and np.any(array <= 0.0):
        raise ValueError(f"{name} must be > 0 for every axle, got {array.tolist()}")
    return tuple(float(v) for v in array)


@dataclass(frozen=True)
class MultiAxleVehicle:
    """Rigid sprung body in heave, pitch and roll on any number of two-wheel axles.

    See the module docstring for coordinates and signs. Per-axle parameters
    accept a scalar (same on every axle) or a sequence with one entry per
    axle; after construction they are stored as tuples of floats, one per axle.

    Parameters
    ----------
    sprung_mass : float
        Body mass m_s [kg].
    pitch_inertia : float
        Body moment of inertia about the lateral axis through the CG [kg m^2].
    roll_inertia : float
        Body moment of inertia about the longitudinal axis through the CG [kg m^2].
    axle_positions : sequence of float, shape (n_axles,)
        Distance of each axle behind the front axle [m], front to rear
        (strictly increasing; normally starts at 0). At least one axle.
    cg_position : float
        Distance of the CG behind the front axle [m] (same coordinate as
        ``axle_positions``; a CG outside the wheelbase is allowed). A
        one-axle vehicle needs its CG over the axle; its pitch is then a free
        rigid-body mode (two poles at 0) that no input reaches and only the
        ``theta``/``omega_theta`` outputs see.
    track_width : float
        Lateral distance between the left and right wheels [m], > 0.
    suspension_stiffness : float or sequence of float, shape (n_axles,)
        Spring rate k_s of each corner of an axle [N/m].
    tire_stiffness : float or sequence of float, shape (n_axles,)
        Tyre vertical stiffness k_t of each wheel of an axle [N/m].
    unsprung_mass : float or sequence of float, shape (n_axles,)
        Mass m_u of *each wheel* of an axle [kg].
    cg_lateral_offset : float
        Lateral offset of the CG from the centreline, positive to the left [m].
        Default 0.
    name : str
        Label used in results and reports.

    Raises
    ------
    ValueError
        Naming the field, for non-finite values, non-positive masses,
        inertias, stiffnesses or track width, per-axle sequences whose length
        differs from ``axle_positions``, duplicate or unordered axle positions,
        and a one-axle vehicle whose CG is not over the axle (it has no
        static equilibrium in pitch).
    """

    sprung_mass: float
    pitch_inertia: float
    roll_inertia: float
    axle_positions: Sequence[float]
    cg_position: float
    track_width: float
    suspension_stiffness: float | Sequence[float]
    tire_stiffness: float | Sequence[float]
    unsprung_mass: float | Sequence[float]
    cg_lateral_offset: float = 0.0
    name: str = "multi_axle"

    def __post_init__(self) -> None:
        def store(field: str, value: object) -> None:
            object.__setattr__(self, field, value)

        for field in ("sprung_mass", "pitch_inertia", "roll_inertia", "track_width"):
            store(field, require_positive(field, getattr(self, field)))
        for field in ("cg_position", "cg_lateral_offset"):
            store(field, require_finite(field, getattr(self, field)))
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")

        positions = require_finite_array("axle_positions", self.axle_positions)
        if positions.ndim != 1 or positions.size == 0:
            raise ValueError(f"axle_positions must be a non-empty 1-D sequence, got shape {positions.shape}")
        if np.unique(positions).size != positions.size:
            raise ValueError(f"axle_positions must not contain duplicates, got {positions.tolist()}")
        if np.any(np.diff(positions) <= 0.0):
            raise ValueError(f"axle_positions must be listed front to rear (increasing), got {positions.tolist()}")
        store("axle_positions", tuple(float(p) for p in positions))
        n_axles = positions.size
        for field in ("suspension_stiffness", "tire_stiffness", "unsprung_mass"):
            store(field, _per_axle(field, getattr(self, field), n_axles, positive=True))

        if n_axles == 1 and not np.isclose(self.cg_position, positions[0], rtol=0.0, atol=1e-9):
            raise ValueError(
                f"cg_position must equal the axle position ({positions[0]}) for a one-axle vehicle "
                f"(one axle gives no pitch stiffness, so the body has no static equilibrium), "
                f"got {self.cg_position}")
        if n_axles == 1:
            # Snap round-off so the pitch column of G is exactly zero (pitch then decouples exactly).
            store("cg_position", float(positions[0]))

    @classmethod
    def paper_six_axle(cls, pitch_inertia: float = PAPER_PITCH_INERTIA,
                       roll_inertia: float = PAPER_ROLL_INERTIA) -> MultiAxleVehicle:
        """The paper's 6-axle vehicle (§IV.B; DESIGN.md §2).

        9000 kg body, 12 wheels of 200 kg, k_s = 130 kN/m on the front axle and
        180 kN/m on the others, k_t = 500 kN/m, axles at 0, 1, 1.9, 2.4, 3 and
        3.6 m, CG 1.7 m behind the front axle on the centreline, track 2 m.

        Parameters
        ----------
        pitch_inertia, roll_inertia : float
            Body inertias [kg m^2]. The paper does not give them; the defaults
            are :data:`PAPER_PITCH_INERTIA` and :data:`PAPER_ROLL_INERTIA`
            (see the module docstring), plausible ranges
            :data:`PAPER_PITCH_INERTIA_BAND` and :data:`PAPER_ROLL_INERTIA_BAND`.
        """
        return cls(sprung_mass=9000.0, pitch_inertia=pitch_inertia, roll_inertia=roll_inertia,
                   axle_positions=(0.0, 1.0, 1.9, 2.4, 3.0, 3.6), cg_position=1.7, track_width=2.0,
                   suspension_stiffness=(130_000.0,) + (180_000.0,) * 5,
                   tire_stiffness=500_000.0, unsprung_mass=200.0, name="six_axle")

    # -- geometry ------------------------------------------------------------------
    @property
    def n_axles(self) -> int:
        """Number of axles."""
        return len(self.axle_positions)

    @property
    def corners(self) -> tuple[str, ...]:
        """Corner names ``("1L", "1R", "2L", ...)``: axle number from the front, side."""
        return tuple(f"{axle + 1}{side}" for axle in range(self.n_axles) for side in _SIDES)

    @property
    def n_corners(self) -> int:
        """Number of corners (wheels), ``2 * n_axles``."""
        return 2 * self.n_axles

    @property
    def corner_longitudinal_positions(self) -> np.ndarray:
        """Distance of each corner behind the CG, ``a`` [m], shape (n_corners,)."""
        return np.repeat(np.asarray(self.axle_positions) - self.cg_position, 2)

    @property
    def corner_lateral_positions(self) -> np.ndarray:
        """Lateral position of each corner relative to the CG, left positive, ``y`` [m], shape (n_corners,)."""
        half = 0.5 * self.track_width
        return np.tile([half, -half], self.n_axles) - self.cg_lateral_offset

    @property
    def corner_geometry(self) -> np.ndarray:
        """``G`` with body displacement above each corner ``= G @ (z, theta, phi)``, shape (n_corners, 3)."""
        return np.column_stack([np.ones(self.n_corners), -self.corner_longitudinal_positions,
                                self.corner_lateral_positions])

    # -- plant protocol ------------------------------------------------------------
    def signal(self, quantity: str, corner: str) -> str:
        """Name of a per-corner signal, e.g. ``signal("v_def", "2R")`` -> ``"v_def_2R"``."""
        if quantity not in CORNER_QUANTITIES:
            raise ValueError(f"quantity must be one of {CORNER_QUANTITIES}, got {quantity!r}")
        if corner not in self.corners:
            raise ValueError(f"corner must be one of {self.corners}, got {corner!r}")
        return f"{quantity}_{corner}"

    def corner_signals(self, quantity: str) -> list[str]:
        """Names of ``quantity`` at every corner, in corner order."""
        if quantity not in CORNER_QUANTITIES:
            raise ValueError(f"quantity must be one of {CORNER_QUANTITIES}, got {quantity!r}")
        return [f"{quantity}_{corner}" for corner in self.corners]

    @property
    def road_inputs(self) -> list[str]:
        """Names of the road-displacement inputs ``x_r_1L, ...`` [m], one per wheel."""
        return self.corner_signals("x_r")

    @property
    def force_inputs(self) -> list[str]:
        """Names of the damper-force inputs ``u_1L, ...`` [N], one per corner."""
        return self.corner_signals("u")

    @property
    def body_acceleration_output(self) -> str:
        """The output whose RMS is the comfort metric: heave acceleration at the CG."""
        return "a_heave"

    @property
    def body_displacement_output(self) -> str:
        """The output plotted as body displacement: heave at the CG."""
        return "z"

    @property
    def wheel_tracks(self) -> tuple[str, ...]:
        """Which road track each corner runs on: ``("left", "right", "left", ...)``."""
        return ("left", "right") * self.n_axles

    def wheel_delays(self, speed: float) -> np.ndarray:
        """Delay of each corner's road input behind the front axle [s], shape (n_corners,).

        Parameters
        ----------
        speed : float
            Forward speed [m/s], > 0.
        """
        speed = require_positive("speed", speed)
        positions = np.asarray(self.axle_positions)
        return np.repeat((positions - positions[0]) / speed, 2)

    @property
    def suspension_stiffnesses(self) -> np.ndarray:
        """k_s of every corner [N/m], shape (n_corners,)."""
        return np.repeat(np.asarray(self.suspension_stiffness), 2)

    @property
    def tire_stiffnesses(self) -> np.ndarray:
        """k_t of every wheel [N/m], shape (n_corners,)."""
        return np.repeat(np.asarray(self.tire_stiffness), 2)

    @property
    def unsprung_masses(self) -> np.ndarray:
        """m_u of every wheel [kg], shape (n_corners,)."""
        return np.repeat(np.asarray(self.unsprung_mass), 2)

    @property
    def total_mass(self) -> float:
        """Sprung plus all unsprung mass [kg]."""
        return self.sprung_mass + float(np.sum(self.unsprung_masses))

    @property
    def static_tire_loads(self) -> np.ndarray:
        """Static load of every tyre [N] (compression positive), shape (n_corners,).

        With more than two axles the load distribution is statically
        indeterminate; it is solved from the stiffness model: the static
        deflections ``q0`` under gravity solve ``K q0 = f_g`` (``K`` from
        :meth:`stiffness_matrix`, ``f_g`` the weights: ``-m_s g`` in heave at
        the CG, ``-m_u g`` on each wheel) and the tyre load is ``-k_t x_u0``.
        The loads sum to the total weight. A negative load means that wheel
        would lift off, so the linear model is not valid for that vehicle.
        For a one-axle vehicle pitch carries no load and is left at zero.
        """
        stiffness = self.stiffness_matrix()
        weights = -GRAVITY * np.concatenate([[self.sprung_mass, 0.0, 0.0], self.unsprung_masses])
        if self.n_axles == 1:
            # Pitch has no stiffness (its row and column of K are zero); solve without it.
            keep = np.array([0, 2, *range(3, 3 + self.n_corners)])
            q0 = np.zeros(weights.size)
            q0[keep] = np.linalg.solve(stiffness[np.ix_(keep, keep)], weights[keep])
        else:
            q0 = np.linalg.solve(stiffness, weights)
        return -self.tire_stiffnesses * q0[3:]

    # -- matrices of the second-order model ------------------------------------------
    def deflection_map(self) -> np.ndarray:
        """``S = [G, -I]`` with suspension deflections ``x_def = S q``, shape (n_corners, 3 + n_corners)."""
        return np.hstack([self.corner_geometry, -np.eye(self.n_corners)])

    def mass_matrix(self) -> np.ndarray:
        """Diagonal mass matrix ``M`` [kg, kg m^2] of ``q``, shape (3 + n_corners, 3 + n_corners)."""
        return np.diag(self._mass_diagonal())

    def stiffness_matrix(self) -> np.ndarray:
        """Stiffness matrix ``K = S^T K_s S + diag(0, K_t)`` of ``q``, shape (3 + n_corners, 3 + n_corners)."""
        deflection = self.deflection_map()
        stiffness = deflection.T @ (self.suspension_stiffnesses[:, None] * deflection)
        stiffness[3:, 3:] += np.diag(self.tire_stiffnesses)
        return stiffness

    def damping_matrix(self, c: float | Sequence[float] = 0.0) -> np.ndarray:
        """Damping matrix ``C = S^T diag(c) S`` of ``q``, shape (3 + n_corners, 3 + n_corners).

        Parameters
        ----------
        c : float or sequence of float, shape (n_corners,)
            Linear damping coefficient of every corner [N s/m], >= 0.
        """
        deflection = self.deflection_map()
        return deflection.T @ (self._corner_damping(c)[:, None] * deflection)

    def _mass_diagonal(self) -> np.ndarray:
        return np.concatenate([[self.sprung_mass, self.pitch_inertia, self.roll_inertia], self.unsprung_masses])

    def _corner_damping(self, c: float | Sequence[float]) -> np.ndarray:
        damping = require_finite_array("c", c)
        if damping.ndim == 0:
            damping = np.full(self.n_corners, float(damping))
        elif damping.shape != (self.n_corners,):
            raise ValueError(f"c must be a scalar or have one entry per corner "
                             f"({self.n_corners}), got shape {damping.shape}")
        if np.any(damping < 0.0):
            raise ValueError(f"c must be >= 0 at every corner, got {damping.tolist()}")
        return damping

    @property
    def state_names(self) -> list[str]:
        """``z, theta, phi, x_u_1L, ..., v_z, omega_theta, omega_phi, v_u_1L, ...``."""
        return [*BODY_COORDINATES, *self.corner_signals("x_u"), *BODY_RATES, *self.corner_signals("v_u")]

    @property
    def output_names(self) -> list[str]:
        """Outputs of :meth:`linear_model`: body outputs at the CG, then each corner quantity at every corner."""
        names = [*BODY_COORDINATES, *BODY_RATES, *BODY_ACCELERATIONS]
        for quantity in CORNER_OUTPUTS:
            names += self.corner_signals(quantity)
        return names

    def linear_model(self, c: float | Sequence[float] = 0.0) -> control.StateSpace:
        """Linear model with linear dampers ``c`` and added damper forces ``u``.

        Parameters
        ----------
        c : float or sequence of float, shape (n_corners,)
            Linear damping coefficient of every corner [N s/m], >= 0.

        Returns
        -------
        control.StateSpace
            ``2 (3 + n_corners)`` states :attr:`state_names` (coordinates
            ``q`` then their rates); inputs :attr:`road_inputs` [m] then
            :attr:`force_inputs` [N]; outputs :attr:`output_names`: ``z``
            [m], ``theta``, ``phi`` [rad], ``v_z`` [m/s], ``omega_theta``,
            ``omega_phi`` [rad/s], ``a_heave`` [m/s^2], ``a_pitch``, ``a_roll``
            [rad/s^2] at the CG, and per corner ``a_s`` (body vertical
            acceleration above the corner), ``a_u`` [m/s^2], ``x_def`` [m],
            ``v_def`` [m/s], ``tire_defl`` (x_u - x_r) [m], ``tire_force``
            (k_t * tire_defl) [N] and ``v_s`` (body vertical velocity above
            the corner, what skyhook reads and an H-infinity design may
            measure) [m/s].
        """
        n_q = 3 + self.n_corners
        n_c = self.n_corners
        deflection = self.deflection_map()
        geometry = deflection[:, :3]
        kt = self.tire_stiffnesses
        inverse_mass = 1.0 / self._mass_diagonal()
        stiffness = self.stiffness_matrix()
        damping = deflection.T @ (self._corner_damping(c)[:, None] * deflection)

        # Accelerations q'' = accel_state @ (q, q') + accel_input @ (x_r, u).
        accel_state = -inverse_mass[:, None] * np.hstack([stiffness, damping])
        input_forces = np.zeros((n_q, 2 * n_c))
        input_forces[3:, :n_c] = np.diag(kt)          # road pushes the wheels through the tyres
        input_forces[:, n_c:] = -deflection.T          # damper force: down on the body, up on the wheel
        accel_input = inverse_mass[:, None] * input_forces

        A = np.zeros((2 * n_q, 2 * n_q))
        A[:n_q, n_q:] = np.eye(n_q)
        A[n_q:] = accel_state
        B = np.zeros((2 * n_q, 2 * n_c))
        B[n_q:] = accel_input

        zeros_q = np.zeros((n_c, n_q))
        zeros_in = np.zeros((n_c, 2 * n_c))
        wheel = np.hstack([np.zeros((n_c, 3)), np.eye(n_c)])  # picks x_u from q
        tire_defl_D = np.hstack([-np.eye(n_c), np.zeros((n_c, n_c))])
        C = np.vstack([
            np.eye(3, 2 * n_q),                                   # z, theta, phi
            np.eye(3, 2 * n_q, n_q),                              # v_z, omega_theta, omega_phi
            accel_state[:3],                                      # a_heave, a_pitch, a_roll
            geometry @ accel_state[:3],                           # a_s
            accel_state[3:],                                      # a_u
            np.hstack([deflection, zeros_q]),                     # x_def
            np.hstack([zeros_q, deflection]),                     # v_def
            np.hstack([wheel, zeros_q]),                          # tire_defl
            kt[:, None] * np.hstack([wheel, zeros_q]),            # tire_force
            np.hstack([zeros_q, geometry, np.zeros((n_c, n_c))]),  # v_s = geometry @ body rates
        ])
        D = np.vstack([
            np.zeros((6, 2 * n_c)),
            accel_input[:3],
            geometry @ accel_input[:3],
            accel_input[3:],
            zeros_in,
            zeros_in,
            tire_defl_D,
            kt[:, None] * tire_defl_D,
            zeros_in,
        ])
        return control.ss(A, B, C, D, states=self.state_names, inputs=self.road_inputs + self.force_inputs,
                          outputs=self.output_names, name=self.name)
