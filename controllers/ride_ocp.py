"""The plant and a ride-comfort filter as one linear model with the damper coefficient held.

Shared by the clairvoyant optimum (:mod:`experiments.bound`), the preview MPC
(:mod:`controllers.mpc`) and the clipped-optimal LQ law (:mod:`controllers.lq`),
so that all three optimize the same objective on the same discretization.

Model
-----
With ``c`` (one coefficient per corner) held over a step and an optional
additive force ``u`` (active suspension), the plant ``plant.linear_model(0)``
and the comfort filter of the body acceleration form one linear system in
``z = [x; x_f]``::

    dz/dt = F(c) z + G r + G_u u,    y = H(c) z + J r + J_u u

``y`` is the performance output whose mean square is the objective: the body
acceleration itself (``rms_accel``), the absorbed-power filter output
(``absorbed_power``, mean of ``y^2`` is the absorbed power) or the ISO 2631-1
Wk-weighted acceleration (``wk_rms``). These are the metrics of
:func:`experiments.metrics.ride_metrics` of the same names, computed there with
Tustin filters at the simulation step (a relative difference of order
``(omega dt)^2``) and here exactly.

Discretization
--------------
Exactly as the harness's NumPy engine does it: the coefficient is held over a
harness step ``h`` and the road is linear between the road samples. A controller
sample of ``m`` steps is ``m`` such steps with the same ``c``.

* :meth:`RideModel.step_maps` (NumPy): Van Loan's matrix exponential of the
  held system for a numeric ``c`` (with the ``G_u`` column block when a force is
  held too).
* :meth:`RideModel.casadi_step` (CasADi SX): the same step for a *symbolic* c,
  by the Taylor series of the linear ODE with a linear-in-time input, to an
  order chosen so that the truncation error is below 1e-10 per step (``rho h``
  is about 0.03 for the paper's plants at 10 kHz). It returns the next state and
  the step's cost ``h * sum_j |W y_j|^2`` over the substeps (left rectangle
  rule, the harness's samples).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from collections.abc import Iterator, Mapping
from typing import Any

import control
import numpy as np
from scipy.linalg import expm

from plants.ride_filters import absorbed_power_filter, iso2631_wk

#: Comfort metrics the objective can be; names as in experiments.metrics.
OBJECTIVES = ("rms_accel", "absorbed_power", "wk_rms")

#: Truncation error target of the Taylor step (relative, per step).
_TAYLOR_TOLERANCE = 1e-10
#: Largest ``rho * h`` for one Taylor substep (larger steps are split).
_TAYLOR_MAX_RHO_H = 0.5
#: Largest Taylor order of one segment of :meth:`RideModel.casadi_sample` (else the sample is split).
_SAMPLE_MAX_ORDER = 14
#: Degree of the road polynomial per segment of :meth:`RideModel.casadi_sample`.
_SAMPLE_ROAD_DEGREE = 3


def _rows(labels: list[str], names: list[str], what: str) -> list[int]:
    rows = []
    for name in names:
        if name not in labels:
            raise ValueError(f"{what} {name!r} not found in the plant's linear model")
        rows.append(labels.index(name))
    return rows


def objective_filter(objective: str) -> control.StateSpace | None:
    """State-space comfort filter of ``objective`` (None for plain RMS acceleration)."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if objective == "rms_accel":
        return None
    tf = absorbed_power_filter() if objective == "absorbed_power" else iso2631_wk()
    system = control.ss(tf)
    # A balanced realization: the companion form of the 8th-order Wk filter has entries up to 1e13.
    return control.balred(system, system.nstates, method="truncate")


@dataclass(frozen=True, eq=False)
class RideModel:
    """Plant plus comfort filter with held damper coefficients (module docstring).

    Attributes
    ----------
    objective : str
        One of :data:`OBJECTIVES`.
    n_x, n_f, n_corners, n_r : int
        Plant states, filter states, corners, road inputs (= corners).
    F0, G, G_u : ndarray
        ``F(c) = F0 + G_u diag(c) C_vz``; shapes (n_z, n_z), (n_z, n_r), (n_z, n_corners).
    C_vz : ndarray, shape (n_corners, n_z)
        ``v_def`` rows.
    H0, J, J_u : ndarray
        ``H(c) = H0 + J_u diag(c) C_vz``; shape (n_y, n_z), (n_y, n_r), (n_y, n_corners): one row
        per weighted output (:meth:`build`), the filtered body acceleration first.
    C_def : ndarray, shape (n_corners, n_z)
        Suspension deflection ``x_def`` rows [m].
    C_tire, D_tire : ndarray, shapes (n_corners, n_z), (n_corners, n_r)
        Dynamic tyre force ``tire_force = C_tire z + D_tire r`` [N].
    static_loads : ndarray, shape (n_corners,)
    """

    objective: str
    n_x: int
    n_f: int
    n_corners: int
    F0: np.ndarray
    G: np.ndarray
    G_u: np.ndarray
    C_vz: np.ndarray
    H0: np.ndarray
    J: np.ndarray
    J_u: np.ndarray
    C_def: np.ndarray
    C_tire: np.ndarray
    D_tire: np.ndarray
    static_loads: np.ndarray

    @classmethod
    def build(cls, plant: Any, objective: str = "rms_accel",
              weights: Mapping[str, float] | None = None) -> RideModel:
        """The model of ``plant`` (plant protocol) with the filter of ``objective``.

        Parameters
        ----------
        plant : plant protocol object
        objective : str
            One of :data:`OBJECTIVES`; its filter acts on ``plant.body_acceleration_output``.
        weights : Mapping[str, float], optional
            Performance output rows: plant output name -> weight. The body
            acceleration output's row is the filtered one; any other output (e.g.
            ``a_pitch``, ``a_roll`` of a vehicle) is a further row, weighted and
            unfiltered. Default: the filtered body acceleration alone, weight 1.
        """
        filt = objective_filter(objective)
        body = plant.body_acceleration_output
        if weights is not None and not isinstance(weights, Mapping):
            raise ValueError(f"weights must be a mapping of plant output -> weight, got {weights!r}")
        weights = {body: 1.0} if weights is None else dict(weights)
        if body not in weights:
            raise ValueError(f"weights must include the body acceleration output {body!r}, got {sorted(weights)}")
        for name, value in weights.items():
            if not (math.isfinite(float(value)) and float(value) > 0):
                raise ValueError(f"weights[{name!r}] must be a finite number > 0, got {value!r}")
        model = plant.linear_model(0.0)
        inputs, outputs = list(model.input_labels), list(model.output_labels)
        unknown = sorted(name for name in weights if name not in outputs)
        if unknown:
            raise ValueError(f"weights: {unknown} are not outputs of the plant; its outputs are {outputs}")
        road = _rows(inputs, list(plant.road_inputs), "plant input")
        force = _rows(inputs, list(plant.force_inputs), "plant input")
        A, B = np.asarray(model.A, float), np.asarray(model.B, float)
        C, D = np.asarray(model.C, float), np.asarray(model.D, float)
        B_r, B_u, D_r, D_u = B[:, road], B[:, force], D[:, road], D[:, force]
        n_x, n_c = A.shape[0], len(force)
        rows_v = _rows(outputs, list(plant.corner_signals("v_def")), "plant output")
        rows_d = _rows(outputs, list(plant.corner_signals("x_def")), "plant output")
        rows_t = _rows(outputs, list(plant.corner_signals("tire_force")), "plant output")
        (row_a,) = _rows(outputs, [plant.body_acceleration_output], "plant output")
        for rows, what in ((rows_v, "v_def"), (rows_d, "x_def"), (rows_t, "tire_force")):
            if np.any(D_u[rows] != 0.0):
                raise ValueError(f"the plant's {what} outputs must not depend directly on the damper force")
        C_a, D_ar, D_au = C[row_a:row_a + 1], D_r[row_a:row_a + 1], D_u[row_a:row_a + 1]
        if filt is None:
            n_f = 0
            Af, Bf, Cf, Df = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
        else:
            Af, Bf = np.asarray(filt.A, float), np.asarray(filt.B, float)
            Cf, Df = np.asarray(filt.C, float), np.asarray(filt.D, float)
            n_f = Af.shape[0]
        n_z = n_x + n_f
        F0 = np.zeros((n_z, n_z))
        F0[:n_x, :n_x] = A
        F0[n_x:, :n_x] = Bf @ C_a
        F0[n_x:, n_x:] = Af
        G = np.vstack([B_r, Bf @ D_ar])
        G_u = np.vstack([B_u, Bf @ D_au])
        pad = np.zeros((n_c, n_f))
        C_vz = np.hstack([C[rows_v], pad])
        H0, J, J_u = np.hstack([Df @ C_a, Cf]), Df @ D_ar, Df @ D_au
        others = [name for name in weights if name != body]
        rows_o = _rows(outputs, others, "plant output")
        w = np.array([float(weights[name]) for name in others])[:, None]
        H0 = np.vstack([float(weights[body]) * H0, w * np.hstack([C[rows_o], np.zeros((len(others), n_f))])])
        J = np.vstack([float(weights[body]) * J, w * D_r[rows_o]])
        J_u = np.vstack([float(weights[body]) * J_u, w * D_u[rows_o]])
        return cls(objective=objective, n_x=n_x, n_f=n_f, n_corners=n_c, F0=F0, G=G, G_u=G_u, C_vz=C_vz,
                   H0=H0, J=J, J_u=J_u, C_def=np.hstack([C[rows_d], pad]),
                   C_tire=np.hstack([C[rows_t], pad]), D_tire=D_r[rows_t],
                   static_loads=np.asarray(plant.static_tire_loads, float).reshape(n_c))

    # -- sizes and numeric matrices -------------------------------------------------------------
    @property
    def n_z(self) -> int:
        return self.n_x + self.n_f

    @property
    def n_r(self) -> int:
        return self.G.shape[1]

    def matrices(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F(c), H(c))`` for numeric coefficients ``c``, shape (n_corners,)."""
        c = np.broadcast_to(np.asarray(c, float), (self.n_corners,))
        feedback = c[:, None] * self.C_vz
        return self.F0 + self.G_u @ feedback, self.H0 + self.J_u @ feedback

    def spectral_radius(self, c_values: list[np.ndarray]) -> float:
        """Largest ``|eig F(c)|`` over the given coefficient vectors [rad/s]."""
        return max(float(np.max(np.abs(np.linalg.eigvals(self.matrices(c)[0])))) for c in c_values)

    def step_maps(self, c: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact step over ``h`` [s] with ``c`` and a force ``u`` held, the road linear in between.

        Returns ``(Phi, Gamma0, Gamma1, Gamma_u)``:
        ``z+ = Phi z + Gamma0 r0 + Gamma1 (r1 - r0) + Gamma_u u`` (Van Loan, as the NumPy engine).
        """
        F, _ = self.matrices(c)
        n_z, n_r, n_u = self.n_z, self.n_r, self.n_corners
        held = n_z + n_r + n_u
        M = np.zeros((held + n_r, held + n_r))
        M[:n_z, :n_z] = F
        M[:n_z, n_z:n_z + n_r] = self.G
        M[:n_z, n_z + n_r:held] = self.G_u
        M[n_z:n_z + n_r, held:] = np.eye(n_r) / h
        E = expm(M * h)
        return E[:n_z, :n_z], E[:n_z, n_z:n_z + n_r], E[:n_z, held:], E[:n_z, n_z + n_r:held]

    # -- the symbolic step ------------------------------------------------------------------------
    def taylor_plan(self, h: float, c_max: float) -> tuple[int, int]:
        """(substeps per step, Taylor order) for a step ``h`` with coefficients up to ``c_max``."""
        rho = self.spectral_radius([np.zeros(self.n_corners), np.full(self.n_corners, c_max)])
        # ||F|| can exceed rho for non-normal F; a factor 2 margin, then split if needed.
        rho_h = 2.0 * rho * h
        split = max(1, math.ceil(rho_h / _TAYLOR_MAX_RHO_H))
        x = rho_h / split
        order = 2
        while x ** (order + 1) / math.factorial(order + 1) > _TAYLOR_TOLERANCE and order < 30:
            order += 1
        return split, order

    def casadi_step(self, m: int, h: float, c_max: float, *, added_force: bool = False,
                    cost_weight: float = 1.0, options: dict | None = None) -> Any:
        """CasADi ``Function`` of one controller sample of ``m`` harness steps ``h`` with ``c`` held.

        Inputs ``z`` (n_z,), ``c`` (n_corners,), ``R`` (n_r, m + 1) the road at the
        step boundaries (and ``u`` (n_corners,) if ``added_force``). Outputs
        ``z_next`` (n_z,) and ``cost = cost_weight * h * sum_{j<m} y_j^2``.
        """
        import casadi as ca

        split, order = self.taylor_plan(h, c_max)
        z = ca.SX.sym("z", self.n_z)
        c = ca.SX.sym("c", self.n_corners)
        R = ca.SX.sym("R", self.n_r, m + 1)
        u = ca.SX.sym("u", self.n_corners) if added_force else None
        F0, G, G_u, C_v = (ca.DM(a) for a in (self.F0, self.G, self.G_u, self.C_vz))
        H0, J, J_u = ca.DM(self.H0), ca.DM(self.J), ca.DM(self.J_u)

        def force(state):
            f = c * ca.mtimes(C_v, state)
            return f + u if u is not None else f

        def flow(state):  # F(c) state
            return ca.mtimes(F0, state) + ca.mtimes(G_u, c * ca.mtimes(C_v, state))

        cost = 0
        state = z
        hs = h / split
        for j in range(m):
            r0, r1 = R[:, j], R[:, j + 1]
            y = ca.mtimes(H0, state) + ca.mtimes(J_u, force(state)) + ca.mtimes(J, r0)
            cost = cost + ca.sumsqr(y)
            slope = (r1 - r0) / h
            for s in range(split):
                r_s = r0 + slope * (s * hs)
                # Taylor series of z' = F z + G (r_s + slope t) + G_u u (u held): exact up to truncation.
                d = flow(state) + ca.mtimes(G, r_s)
                if u is not None:
                    d = d + ca.mtimes(G_u, u)
                total = state + hs * d
                term = d
                for i in range(2, order + 1):
                    term = flow(term) + (ca.mtimes(G, slope) if i == 2 else 0)
                    total = total + hs ** i / math.factorial(i) * term
                state = total
        inputs = [z, c, R] + ([u] if u is not None else [])
        names = ["z", "c", "R"] + (["u"] if u is not None else [])
        return ca.Function("ride_step", inputs, [state, cost_weight * h * cost], names, ["z_next", "cost"],
                           dict(options or {}))


    # -- the symbolic sample: one Taylor series per segment (the bound's NLP) --------------------
    def sample_plan(self, m: int, h: float, c_max: float) -> tuple[int, int]:
        """(segments per sample, Taylor order) of :meth:`casadi_sample`.

        The fewest segments (a divisor of ``m``, so segments end on harness steps)
        whose Taylor series of order at most :data:`_SAMPLE_MAX_ORDER` meets
        :data:`_TAYLOR_TOLERANCE` (with the factor 2 margin of :meth:`taylor_plan`).
        """
        rho = self.spectral_radius([np.zeros(self.n_corners), np.full(self.n_corners, c_max)])
        for segments in (d for d in range(1, m + 1) if m % d == 0):
            x = 2.0 * rho * h * (m // segments)
            order = 2
            while x ** (order + 1) / math.factorial(order + 1) > _TAYLOR_TOLERANCE and order < 40:
                order += 1
            if order <= _SAMPLE_MAX_ORDER or segments == m:
                if segments > 1 and segments < m:  # split anyway: one segment per harness step, so that
                    return self.sample_plan_per_step(rho, h, m)  # the road is the harness's linear one
                return segments, order
        raise AssertionError("unreachable")  # segments == m returns

    @staticmethod
    def sample_plan_per_step(rho: float, h: float, m: int) -> tuple[int, int]:
        """(m, order) of one Taylor segment per harness step ``h`` (spectral radius ``rho``)."""
        x, order = 2.0 * rho * h, 2
        while x ** (order + 1) / math.factorial(order + 1) > _TAYLOR_TOLERANCE and order < 40:
            order += 1
        return m, order

    def road_coefficients(self, road: np.ndarray, m: int, h: float, segments: int) -> np.ndarray:
        """Road of every segment as Taylor coefficients, the input ``P`` of :meth:`casadi_sample`.

        Parameters
        ----------
        road : ndarray, shape (N m + 1, n_r)
            The road at every harness step [m] (as the harness samples it).
        m, h, segments
            Harness steps per sample, harness step [s], segments per sample.

        Returns
        -------
        ndarray, shape (n_r, N * segments * (n_poly + 1))
            Per segment, the derivatives ``r, r', r'', ...`` at its start of the
            least-squares polynomial of degree ``n_poly = min(3, m / segments)``
            through the segment's road samples (the harness's linear
            interpolation itself when a segment is one step).
        """
        g = m // segments
        n_poly = min(_SAMPLE_ROAD_DEGREE, g)
        road = np.asarray(road, float)
        n_seg = (road.shape[0] - 1) // g
        tau = np.arange(g + 1) / g  # segment time / segment length
        V = tau[:, None] ** np.arange(n_poly + 1)[None, :]
        fit = np.linalg.pinv(V)  # (n_poly + 1, g + 1)
        index = np.arange(n_seg)[:, None] * g + np.arange(g + 1)[None, :]
        coefficients = np.einsum("pj,sjr->srp", fit, road[index])  # (n_seg, n_r, n_poly + 1)
        length = g * h
        coefficients = coefficients * np.array([math.factorial(i) / length ** i for i in range(n_poly + 1)])
        return coefficients.transpose(1, 0, 2).reshape(road.shape[1], n_seg * (n_poly + 1))

    def casadi_sample(self, m: int, h: float, c_max: float, *, cost_weight: float = 1.0,
                      output_weights: bool = False) -> Any:
        """CasADi SX ``Function`` of one controller sample, cheap enough to differentiate twice.

        One Taylor series per segment (:meth:`sample_plan`; one segment for the
        paper's plants at 1 kHz) with the road a polynomial per segment
        (:meth:`road_coefficients`), instead of :meth:`casadi_step`'s series per
        harness step. The cost is the harness's left-rectangle sum over the
        sample's ``m`` steps, written as the exact integral of ``|y|^2`` over the
        sample (``y`` is a polynomial in time within a segment) plus the
        Euler-Maclaurin corrections ``-h/2 [f] + h^2/12 [f']`` (``f = |y|^2``,
        ``[.]`` its change over the sample); the remainder is of order
        ``h^4`` times the third derivative of ``f``, per sample.

        Inputs ``z`` (n_z,), ``c`` (n_corners,), ``P`` (n_r, segments (n_poly + 1)) and, with
        ``output_weights``, ``wy`` (n_y,): weights of the rows of ``y`` given at run time (so that
        one compiled function serves every weighting).
        Outputs ``z_next`` (n_z,) and ``cost = cost_weight * sum_{j<m} h |y_j|^2``.
        """
        import casadi as ca

        segments, order = self.sample_plan(m, h, c_max)
        g = m // segments
        n_poly = min(_SAMPLE_ROAD_DEGREE, g)
        length = g * h
        x = 2.0 * self.spectral_radius([np.zeros(self.n_corners), np.full(self.n_corners, c_max)]) * length
        z = ca.SX.sym("z", self.n_z)
        c = ca.SX.sym("c", self.n_corners)
        P = ca.SX.sym("P", self.n_r, segments * (n_poly + 1))
        wy = ca.SX.sym("wy", self.H0.shape[0]) if output_weights else None
        F0, G, G_u, C_v = (ca.DM(a) for a in (self.F0, self.G, self.G_u, self.C_vz))
        H0, J, J_u = ca.DM(self.H0), ca.DM(self.J), ca.DM(self.J_u)
        powers = [length ** i / math.factorial(i) for i in range(order + 1)]

        def flow(state):  # F(c) state
            return ca.mtimes(F0, state) + ca.mtimes(G_u, c * ca.mtimes(C_v, state))

        def output(state):  # H(c) state
            return ca.mtimes(H0, state) + ca.mtimes(J_u, c * ca.mtimes(C_v, state))

        integral = 0
        state = z
        ends = []
        for s in range(segments):
            road = P[:, s * (n_poly + 1):(s + 1) * (n_poly + 1)]
            d = [state]  # Taylor coefficients: d_i = z^(i)(0)
            for i in range(1, order + 1):
                d.append(flow(d[-1]) + (ca.mtimes(G, road[:, i - 1]) if i - 1 <= n_poly else 0))
            e = [output(d[i]) + (ca.mtimes(J, road[:, i]) if i <= n_poly else 0) for i in range(order + 1)]
            if wy is not None:
                e = [wy * e_i for e_i in e]
            for i in range(order + 1):  # exact integral of |sum_i tau^i / i! e_i|^2 over the segment,
                for j in range(i, order + 1):  # without the pairs below the Taylor tolerance (|e_i| ~ x^i)
                    if x ** (i + j) / (math.factorial(i) * math.factorial(j)) < _TAYLOR_TOLERANCE:
                        continue
                    weight = length ** (i + j + 1) / (math.factorial(i) * math.factorial(j) * (i + j + 1))
                    integral = integral + (1 if i == j else 2) * weight * ca.dot(e[i], e[j])
            if s == 0:
                ends.append((e[0], e[1]))
            state = sum(powers[i] * d[i] for i in range(order + 1))
            if s == segments - 1:
                y_end = sum(powers[i] * e[i] for i in range(order + 1))
                dy_end = sum(powers[i - 1] * e[i] for i in range(1, order + 1))
                ends.append((y_end, dy_end))
        (y0, dy0), (y1, dy1) = ends
        f0, f1 = ca.sumsqr(y0), ca.sumsqr(y1)
        df0, df1 = 2 * ca.dot(y0, dy0), 2 * ca.dot(y1, dy1)
        cost = integral - 0.5 * h * (f1 - f0) + h * h / 12.0 * (df1 - df0)
        inputs, names = [z, c, P] + ([wy] if wy is not None else []), ["z", "c", "P"] + (["wy"] if wy is not None else [])
        return ca.Function("ride_sample", inputs, [state, cost_weight * cost], names, ["z_next", "cost"])


def exact_sample_map(model: RideModel, c: np.ndarray, h: float, m: int, road: np.ndarray,
                     z0: np.ndarray) -> tuple[np.ndarray, float]:
    """NumPy reference of :meth:`RideModel.casadi_step` (expm maps): ``(z_next, cost)``.

    ``road`` has shape (m + 1, n_r). Used by tests and the replay check.
    """
    Phi, Gamma0, Gamma1, _ = model.step_maps(c, h)
    _, H = model.matrices(c)
    z = np.asarray(z0, float).copy()
    cost = 0.0
    for j in range(m):
        y = H @ z + model.J @ road[j]
        cost += float(y @ y)
        z = Phi @ z + Gamma0 @ road[j] + Gamma1 @ (road[j + 1] - road[j])
    return z, h * cost


def nlp_cache_directory() -> "Path":
    """Where compiled NLPs are kept: ``$SEMIACTIVE_CACHE_DIR/nlp`` or ``~/.cache/semiactive/nlp``."""
    import os
    from pathlib import Path

    root = os.environ.get("SEMIACTIVE_CACHE_DIR")
    return (Path(root) if root else Path.home() / ".cache" / "semiactive") / "nlp"


def compiled_library(source: str, name: str, compiler: str, *, what: str) -> "Path":
    """Compile the C file ``source`` into a shared library once, cached by its content.

    The library is ``nlp_cache_directory() / f"{name}_{hash}.so"`` (SHA-256 of
    the source), written to a temporary name and renamed, so concurrent
    processes never load a half-written file. ``what`` names the code in the
    error message. Raises RuntimeError (with the compiler's message) if the
    compilation fails.
    """
    import hashlib
    import os
    import subprocess

    code = open(source, "rb").read()
    digest = hashlib.sha256(code).hexdigest()[:24]
    directory = nlp_cache_directory()
    directory.mkdir(parents=True, exist_ok=True)
    library = directory / f"{name}_{digest}.so"
    if not library.exists():
        temporary = directory / f".{library.name}.{os.getpid()}.tmp"
        try:
            subprocess.run([compiler, "-O1", "-shared", "-fPIC", "-o", str(temporary), source, "-lm"],
                           check=True, capture_output=True)
        except subprocess.CalledProcessError as error:
            temporary.unlink(missing_ok=True)
            raise RuntimeError(f"compiling {what} failed ({compiler}): "
                               f"{error.stderr.decode(errors='replace')[:500]}") from None
        os.replace(temporary, library)
    return library


def compiled_nlpsol(name: str, nlp: dict, options: dict) -> Any:
    """``casadi.nlpsol(name, "ipopt", ...)`` with the NLP's functions compiled to C and cached on disk.

    The C code CasADi generates for the NLP (objective, constraints and their
    exact derivatives; no Hessian with IPOPT's ``hessian_approximation: limited-memory``) is compiled once
    with ``gcc -O1`` into
    :func:`nlp_cache_directory` under the SHA-256 of the code, so a problem of
    the same structure (data passed as parameters) loads in milliseconds the
    next time. Without a C compiler on PATH, or with ``SEMIACTIVE_NO_JIT=1``,
    the plain (interpreted) solver is returned.
    """
    import os
    import shutil
    import tempfile

    import casadi as ca

    compiler = os.environ.get("CC", "gcc")
    if os.environ.get("SEMIACTIVE_NO_JIT") or shutil.which(compiler) is None:
        return ca.nlpsol(name, "ipopt", nlp, options)
    # the same Hessian choice as the solver's, so that a limited-memory solver's code holds no Hessian
    hessian = {key: value for key, value in options.get("ipopt", {}).items() if key == "hessian_approximation"}
    plain = ca.nlpsol(name, "ipopt", nlp, {"ipopt": {"print_level": 0, "sb": "yes", **hessian}, "print_time": False})
    with tempfile.TemporaryDirectory() as folder:
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            source = plain.generate_dependencies(f"{name}.c")
        finally:
            os.chdir(cwd)
        library = compiled_library(os.path.join(folder, source), name, compiler, what="the NLP")
    return ca.nlpsol(name, "ipopt", str(library), options)


@contextlib.contextmanager
def casadi_blas_threads(count: int = 1) -> Iterator[None]:
    """Limit the OpenBLAS that CasADi's IPOPT and MUMPS use to ``count`` threads, restored on exit.

    CasADi ships its own OpenBLAS (``libcasadi-tp-openblas``), which threadpoolctl does not
    find; it starts one thread per core. In a 6-axle bound solve that crawled (eighth session)
    its worker thread had 30 s of system time against 11 s of user time beside MUMPS on 2 cores;
    limited, the worker stays idle. The crawl itself had another cause (a bad warm start, see
    :func:`experiments.bound.semiactive.solve_semiactive`), and no speed-up from the limit was
    measured: it keeps the solve on the one core it is timed on. A no-op when the library is not
    loaded.
    """
    library = _casadi_openblas()
    if library is None:
        yield
        return
    previous = int(library.openblas_get_num_threads())
    library.openblas_set_num_threads(int(count))
    try:
        yield
    finally:
        library.openblas_set_num_threads(previous)


def _casadi_openblas() -> Any:
    """CasADi's bundled OpenBLAS as loaded in this process (through ctypes), or None if not loaded.

    The wheel ships three identical copies (``.so``, ``.so.0``, ``.so.0.3``, not links): opening
    another copy than the one IPOPT's MUMPS loaded would load a second, unused instance, so the
    path is read from ``/proc/self/maps``. None before the IPOPT plugin is loaded (the solver
    object loads it) or where the maps file does not exist.
    """
    import ctypes

    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split(None, 5)[5].strip() for line in maps
                     if "libcasadi-tp-openblas" in line and len(line.split(None, 5)) == 6}
    except OSError:
        return None
    for path in sorted(paths):
        try:
            library = ctypes.CDLL(path)
            library.openblas_get_num_threads.restype = ctypes.c_int
            library.openblas_set_num_threads.argtypes = [ctypes.c_int]
            return library
        except (OSError, AttributeError):
            continue
    return None
