"""LMI formulations of full-order H-infinity synthesis (cvxpy + Clarabel).

Scherer, Gahinet & Chilali (1997), "Multiobjective output-feedback control
via LMI optimization", IEEE TAC 42(7): with the change of variables

    Ahat = N Ak M' + N Bk C2 Y + X B2 Ck M' + X (A + B2 Dk C2) Y
    Bhat = N Bk + X B2 Dk,   Chat = Ck M' + Dk C2 Y,   Dhat = Dk,
    N M' = I - X Y,

the bounded-real lemma of the closed loop becomes an LMI in
(X, Y, Ahat, Bhat, Chat, Dhat, gamma) (rows: Y-block, X-block, w, z)::

    [ He(AY + B2 Chat)        *                     *        *   ]
    [ Ahat + (A+B2 Dhat C2)'  He(XA + Bhat C2)      *        *   ]
    [ (B1 + B2 Dhat D21)'     (X B1 + Bhat D21)'    -gamma I  *   ]  <= 0
    [ C1 Y + D12 Chat         C1 + D12 Dhat C2      Dcl      -gamma I]

with ``Dcl = D11 + D12 Dhat D21`` and ``[[Y, I], [I, X]] >= 0``. This is the
gamma-form (linear in gamma; ``||T_zw||_inf < gamma``), not the gamma^2 form.

Formulations:

``"reduced"`` (default)
    ``Ahat`` enters only the (2,1) block, so it is eliminated (projection
    lemma with the Y- and X-rows): the LMI holds for some ``Ahat`` iff the
    two ``(n + nw + nz)``-square LMIs obtained by deleting the X-rows resp.
    the Y-rows hold. ``Ahat`` is then recovered in closed form,
    ``Ahat = Phi_2q Phi_qq^{-1} Phi_q1 - (A + B2 Dhat C2)'`` (q = the w, z
    rows), which makes the Schur complement w.r.t. the ``-gamma`` blocks
    block diagonal. Two cones of size n + nw + nz instead of one of
    2n + nw + nz: the interior-point cost, dominated by dense factorizations
    of size (cone side)^2/2, drops several fold, and n^2 variables go away.
``"full"``
    The LMI above with ``Ahat`` a variable; needed for pole-region
    (Chilali-Gahinet D-stability) constraints, which involve ``Ahat``.
``"projected"`` (minimum-gamma stage only, on request)
    Gahinet & Apkarian (1994): all controller variables eliminated, LMIs in
    (X, Y, gamma) of sizes n + nz + nw - rank[B2; D12] and
    n + nw + nz - rank[C2 D21]; the controller then comes from the back-off
    re-solve in the reduced form.

All build the LMIs as block-lower-triangular cvxpy expressions (upper
blocks zero, lower off-diagonal blocks doubled, diagonal blocks 2*(M)):
cvxpy constrains the *symmetric part* of a PSD argument (documented in
``cvxpy.constraints.PSD``), so this halves the expression graph without
adding symmetry equalities.

Measured (random dense plants, Clarabel 0.11.1, 2 shared cores): 16
states, minimum-gamma solve 0.76 s reduced vs 2.9 s full; 34 states (24 w,
16 z, 12 u, 24 y) 185 s per solve reduced (cones 74, 74, 68) on a loaded
machine, where DESIGN.md §6 reports 251 s for the full form. cvxpy build +
canonicalization is 0.02-0.5 s per solve (25 % of the total at 9 states,
< 1 % at 34): Clarabel's dense factorizations of the PSD cone blocks
(cost ~ side^6 / 24 per iteration) dominate, so the lever is the cone size.

Back-off (DESIGN.md §6): gamma-optimal solutions sit where the coupling
matrix ``[[Y, I], [I, X]]`` turns singular, so K is huge and fast. At
``(1 + backoff) gamma_opt`` the coupling margin ``mu`` is maximized under
``X, Y <= cap I``, ``cap = cap_factor * max(||X_opt||, ||Y_opt||, 1)``
(quarter-car weights: ||[Ak Bk; Ck Dk]|| 1.35e5 -> 7.6e3, fastest controller
pole 8.1e4 -> 150 rad/s for a 1 % higher level).

Balancing: the diagonal scaling balances the plant data, not the solution;
with a weight realized in companion form (the 8-state ISO Wk filter) the
first minimum-gamma solution had cond(X), cond(Y) ~ 1e7..1e8, Clarabel
stopped with gamma_opt 12-60 % above the optimum, and the capped margin
problem was infeasible at every back-off level. `solve_lmi` therefore
re-solves the minimum-gamma problem in the coordinates where ``X = Y =
diag(sigma)`` (`balance_coupling` of the first solution; cond 30..1e3) and
does the back-off there, when the first solve is inaccurate or the first
margin solve fails (one extra solve: 0.1-1 s on the quarter car; the
balanced plant is dense, so it is not used when not needed).

`solve_lmi` is the reusable core (scaling, minimum-gamma solve, back-off
re-solve, reconstruction, D22 loop transformation, unscaling); it does not
certify. `synthesis.hinfsyn` adds the checks and the certificate. A block
decomposition (e.g. left/right symmetry of a vehicle) can call `solve_lmi`
per block and certify the assembled controller on the full plant.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from dataclasses import dataclass, field, replace
from numbers import Real
from typing import Mapping

import control
import cvxpy as cp
import numpy as np

from .certificate import single_blas_thread
from .checks import (
    InfeasibleError,
    NumericalError,
    PlantPartition,
    SolverTimeLimitError,
    SynthesisWarning,
    UnstableControllerError,
    check_region_fixed_modes,
    partition_plant,
    unstable_poles,
)

__all__ = [
    "PoleRegion",
    "SolveStats",
    "LmiRoute",
    "Scaling",
    "LmiSolution",
    "Conditioning",
    "LmiDesign",
    "compute_scaling",
    "apply_scaling",
    "balance_coupling",
    "transform_states",
    "solve_min_gamma",
    "solve_max_margin",
    "coupling_factors",
    "reconstruct_controller",
    "loop_transform_d22",
    "finish_controller",
    "solve_lmi",
    "clarabel_settings",
]


# --------------------------------------------------------------------------
# options and result records
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class PoleRegion:
    """Closed-loop pole region (Chilali & Gahinet 1996, LMI regions).

    All fields optional; the region is the intersection of those given.

    Attributes
    ----------
    max_magnitude : float or None
        Disk ``|s| <= r`` [rad/s]: bounds the fastest closed-loop pole, so the
        controller is implementable at a sample rate (e.g. r << pi * f_s).
    min_damping : float or None
        Conic sector: damping ratio of every pole ``>= zeta``, 0 <= zeta < 1.
    min_decay : float or None
        Half plane ``Re(s) <= -alpha`` [1/s], alpha >= 0.
    """

    max_magnitude: float | None = None
    min_damping: float | None = None
    min_decay: float | None = None

    def __post_init__(self):
        for name in ("max_magnitude", "min_damping", "min_decay"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, Real):
                raise ValueError(f"pole_region.{name} must be a number or None, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"pole_region.{name} must be finite, got {value!r}")
        if self.max_magnitude is not None and not self.max_magnitude > 0:
            raise ValueError(f"pole_region.max_magnitude must be > 0 [rad/s], got {self.max_magnitude}")
        if self.min_damping is not None and not 0 <= self.min_damping < 1:
            raise ValueError(f"pole_region.min_damping must be in [0, 1), got {self.min_damping}")
        if self.min_decay is not None and not self.min_decay >= 0:
            raise ValueError(f"pole_region.min_decay must be >= 0 [1/s], got {self.min_decay}")
        if self.max_magnitude is not None and self.min_decay is not None \
                and self.min_decay >= self.max_magnitude:
            raise ValueError("pole_region is empty: min_decay >= max_magnitude")

    @classmethod
    def from_option(cls, value) -> "PoleRegion | None":
        """Accept None, a `PoleRegion` or a mapping with its field names."""
        if value is None or isinstance(value, cls):
            return value if (value is None or value.active) else None
        if isinstance(value, Mapping):
            unknown = set(value) - set(cls.__dataclass_fields__)
            if unknown:
                raise ValueError(
                    f"pole_region: unknown key(s) {sorted(unknown)}; expected some of "
                    f"{sorted(cls.__dataclass_fields__)}")
            region = cls(**value)
            return region if region.active else None
        raise ValueError(f"pole_region must be None, a PoleRegion or a dict, got {type(value).__name__}")

    @property
    def active(self) -> bool:
        """True if at least one constraint is set."""
        return any(v is not None for v in (self.max_magnitude, self.min_damping, self.min_decay))

    def violations(self, poles, rtol: float = 1e-6) -> list[str]:
        """Describe the poles outside the region (empty list if all inside)."""
        poles = np.asarray(poles, dtype=complex)
        out = []
        if self.max_magnitude is not None:
            bad = np.abs(poles) > self.max_magnitude * (1 + rtol)
            if bad.any():
                out.append(f"|s| up to {np.abs(poles).max():.6g} > max_magnitude {self.max_magnitude:g}")
        if self.min_decay is not None:
            bad = poles.real > -self.min_decay + rtol * max(1.0, self.min_decay)
            if bad.any():
                out.append(f"Re(s) up to {poles.real.max():.6g} > -min_decay {-self.min_decay:g}")
        if self.min_damping is not None:
            mag = np.abs(poles)
            zeta = np.where(mag > 0, -poles.real / np.where(mag > 0, mag, 1), 1.0)
            if (zeta < self.min_damping - rtol).any():
                out.append(f"damping down to {zeta.min():.6g} < min_damping {self.min_damping:g}")
        return out


@dataclass(frozen=True)
class SolveStats:
    """Statistics of one cvxpy/Clarabel solve.

    Attributes
    ----------
    stage : str
        ``"min_gamma"``, ``"max_margin"`` (back-off or target level).
    formulation : str
        ``"reduced"`` or ``"full"``.
    solver : str
        Solver name (``"CLARABEL"``).
    status : str
        cvxpy status string.
    build_time, compile_time, solve_time, wall_time : float
        [s] building the cvxpy expressions, cvxpy canonicalization,
        Clarabel's own solve time, and the total.
    iterations : int or None
        Interior-point iterations.
    n_variables : int
        Scalar decision variables.
    psd_sizes : tuple of int
        Side lengths of the PSD cones.
    """

    stage: str
    formulation: str
    solver: str
    status: str
    build_time: float
    compile_time: float
    solve_time: float
    wall_time: float
    iterations: int | None
    n_variables: int
    psd_sizes: tuple


@dataclass(frozen=True)
class Scaling:
    """Exact (powers of two) diagonal scalings applied before solving.

    ``x = diag(state) x_s``, ``u = diag(u) u_s``, ``y_s = diag(y) y``; the
    closed-loop map w -> z is unchanged, and the controller of the scaled
    plant ``K_s`` gives ``K = diag(u) K_s diag(y)``.
    """

    state: np.ndarray
    u: np.ndarray
    y: np.ndarray


@dataclass(frozen=True)
class LmiSolution:
    """Values of the LMI variables (scaled coordinates).

    ``Ahat`` is the variable (full formulation) or its closed-form recovery
    (reduced formulation). ``mu`` is the coupling margin
    ``lambda_min([[Y, I], [I, X]])`` of the values.
    """

    X: np.ndarray
    Y: np.ndarray
    Ahat: np.ndarray
    Bhat: np.ndarray
    Chat: np.ndarray
    Dhat: np.ndarray
    gamma: float
    mu: float
    lmi_max_eig: float
    stats: SolveStats


@dataclass(frozen=True)
class Conditioning:
    """Conditioning of the controller reconstruction.

    Attributes
    ----------
    cond_factors : float
        Condition number of M and N (equal, SVD factors of I - X Y).
    coupling_margin : float
        ``lambda_min([[Y, I], [I, X]])`` (scaled coordinates).
    norm_X, norm_Y : float
        Spectral norms of X and Y (scaled coordinates).
    controller_matrix_norm : float
        Spectral norm of ``[[Ak, Bk], [Ck, Dk]]`` of the returned K.
    controller_fastest_pole : float
        Largest ``|eig(Ak)|`` [rad/s].
    controller_max_real_pole : float
        Largest real part of ``eig(Ak)`` (> 0 means K itself is unstable,
        which is allowed).
    """

    cond_factors: float
    coupling_margin: float
    norm_X: float
    norm_Y: float
    controller_matrix_norm: float
    controller_fastest_pole: float
    controller_max_real_pole: float


@dataclass(frozen=True)
class LmiDesign:
    """Outcome of `solve_lmi` (not yet certified).

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (positive feedback), in P's units.
    gamma : float
        Level the LMI guarantees for K: ``(1 + backoff) gamma_opt``, or the
        target, or ``gamma_opt`` when backoff is 0.
    gamma_opt : float or None
        Minimum of the LMI (None when a target gamma was given).
    solution : LmiSolution
        The solution K was reconstructed from.
    solves : tuple of SolveStats
        Every solve, in order.
    conditioning : Conditioning
    scaling : Scaling
    formulation : str
    balancing : ndarray, shape (n, n), or None
        State transformation ``x_s = T x_b`` from the scaled coordinates to
        those the final solves ran in (the balanced coordinates of the first
        minimum-gamma solution, see `balance_coupling`); None if none was
        applied. ``solution`` and ``conditioning`` are in these coordinates.
    gamma_opt_method : {"lmi", "riccati"} or None
        How ``gamma_opt`` was found (see `solve_lmi`'s ``min_gamma``); None
        with a target gamma.
    feedthrough : {"zero", "free"}
        Whether K came from a solve with ``Dk`` fixed to 0 or free.
    stabilization : tuple of str
        The re-solves made because a controller came out unstable (see
        `solve_lmi`), one line each; empty if none were needed.
    reconstruction : {"central", "min_norm"}
        How K was obtained from ``solution`` (see `solve_lmi`).
    reconstruction_note : str
        Why ``"min_norm"`` was asked for and the central controller returned;
        empty otherwise.
    """

    K: control.StateSpace
    gamma: float
    gamma_opt: float | None
    solution: LmiSolution
    solves: tuple
    conditioning: Conditioning
    scaling: Scaling
    formulation: str
    balancing: np.ndarray | None = None
    gamma_opt_method: str | None = None
    feedthrough: str = "free"
    stabilization: tuple = ()
    reconstruction: str = "central"
    reconstruction_note: str = ""


# --------------------------------------------------------------------------
# scaling
# --------------------------------------------------------------------------

def _pow2(x: np.ndarray) -> np.ndarray:
    return np.exp2(np.round(np.log2(x)))


def compute_scaling(data: PlantPartition, sweeps: int = 20, passes: int = 2) -> Scaling:
    """Powers-of-two scalings of the state (Osborne balancing of
    ``[[A, B], [C, 0]]`` row vs column norms per state) and of u, y (unit
    column/row norms of the control and measurement channels).

    The u / y scalings are recomputed from the *state-scaled* ``B2``, ``C2``
    after each state balancing (``passes`` rounds): derived from the unscaled
    plant, a state measured in tiny units (a row of B2 at 1e4) sets the u
    scaling, and after the state scaling shrinks that row the scaled D12 / D21
    are ~1e-4 of their size (DESIGN.md §10: the 3 badly scaled plants of the
    random family whose D terms reached 1e7..1e8 in the solver's coordinates).
    """
    def norms(M, axis):
        v = np.linalg.norm(M, axis=axis)
        return np.where(v > 0, v, 1.0)

    t = np.ones(data.n)
    absA = np.abs(data.A - np.diag(np.diag(data.A)))
    for _ in range(max(1, passes)):
        su = _pow2(1.0 / norms(np.vstack([data.B2 / t[:, None], data.D12]), 0))
        sy = _pow2(1.0 / norms(np.hstack([data.C2 * t[None, :], data.D21]), 1))
        absB = np.abs(np.hstack([data.B1, data.B2 * su]))
        absC = np.abs(np.vstack([data.C1, sy[:, None] * data.C2]))
        for _ in range(sweeps):
            changed = False
            for i in range(data.n):
                # row i of T^-1 [A, B] scales by 1/t_i, column i of [A; C] T by t_i
                r = math.sqrt(np.sum((absA[i, :] * t / t[i]) ** 2) + np.sum((absB[i, :] / t[i]) ** 2))
                c = math.sqrt(np.sum((absA[:, i] * t[i] / t) ** 2) + np.sum((absC[:, i] * t[i]) ** 2))
                if r == 0 or c == 0:
                    continue
                f = float(_pow2(np.array([math.sqrt(r / c)]))[0])
                if f != 1.0 and (r / f + c * f) < 0.95 * (r + c):
                    t[i] *= f
                    changed = True
            if not changed:
                break
    su = _pow2(1.0 / norms(np.vstack([data.B2 / t[:, None], data.D12]), 0))
    sy = _pow2(1.0 / norms(np.hstack([data.C2 * t[None, :], data.D21]), 1))
    return Scaling(state=t, u=su, y=sy)


def apply_scaling(data: PlantPartition, sc: Scaling) -> PlantPartition:
    """Plant in scaled coordinates (see `Scaling`)."""
    t, su, sy = sc.state, sc.u, sc.y
    return PlantPartition(
        A=data.A * t[None, :] / t[:, None],
        B1=data.B1 / t[:, None],
        B2=data.B2 * su[None, :] / t[:, None],
        C1=data.C1 * t[None, :],
        C2=sy[:, None] * data.C2 * t[None, :],
        D11=data.D11.copy(),
        D12=data.D12 * su[None, :],
        D21=sy[:, None] * data.D21,
        D22=sy[:, None] * data.D22 * su[None, :],
    )


def balance_coupling(X: np.ndarray, Y: np.ndarray):
    """Contragredient (balancing) state transformation of an LMI solution.

    Returns ``(T, T_inv, sigma)`` with ``T' X T = T^-1 Y T^-T = diag(sigma)``,
    ``sigma`` the square roots of the eigenvalues of ``X Y`` (all >= 1 when
    ``[[Y, I], [I, X]] >= 0``), computed from Cholesky factors and one SVD
    (``Y = Lc Lc'``, ``X = Lo Lo'``, ``Lo' Lc = U S V'``, ``T = Lc V S^-1/2``)
    as in balanced truncation, without inverses.

    In the new coordinates ``x = T x_b`` the plant is ``(T^-1 A T, T^-1 B, C T)``
    and the solution is ``(X_b, Y_b) = (T' X T, T^-1 Y T^-T)``; the coupling
    identity blocks and the controller's transfer function are unchanged.

    Raises
    ------
    NumericalError
        If X or Y is not numerically positive definite.
    """
    try:
        Lc = np.linalg.cholesky(0.5 * (Y + Y.T))
        Lo = np.linalg.cholesky(0.5 * (X + X.T))
    except np.linalg.LinAlgError as exc:
        raise NumericalError("balancing: X or Y is not positive definite") from exc
    U, s, Vt = np.linalg.svd(Lo.T @ Lc)
    if not (np.all(np.isfinite(s)) and s[-1] > 0):
        raise NumericalError("balancing: X Y is singular")
    T = (Lc @ Vt.T) / np.sqrt(s)[None, :]
    T_inv = (U.T @ Lo.T) / np.sqrt(s)[:, None]
    return T, T_inv, s


def transform_states(data: PlantPartition, T: np.ndarray, T_inv: np.ndarray) -> PlantPartition:
    """Plant in the state coordinates ``x = T x_new`` (``T_inv`` = T^-1)."""
    return data.replace(A=T_inv @ data.A @ T, B1=T_inv @ data.B1, B2=T_inv @ data.B2,
                        C1=data.C1 @ T, C2=data.C2 @ T)


#: Re-solve the minimum-gamma problem in balanced coordinates when X or Y of
#: the first solve has a condition number above this (see `solve_lmi`).
_BALANCE_COND = 1e3


# --------------------------------------------------------------------------
# solver settings
# --------------------------------------------------------------------------

_CLARABEL_KEYS = None

#: Clarabel settings of the coupling-margin solves, whose objective is only
#: needed roughly (mu steers towards a well-conditioned point; the certificate
#: re-checks the level with a 1e-3 tolerance). With Clarabel's 1e-8 defaults
#: they end in a slow tail where the primal residual stalls at 1e-8..1e-7
#: ("AlmostSolved"), e.g. 39 iterations where 20 reach gap 1e-7. The
#: minimum-gamma solve keeps the defaults: relaxed, its gamma_opt moved up by
#: 1.3e-4 relative on a 16-state benchmark (the infimum is approached with
#: ||X|| -> inf), for 20 % fewer iterations. The gap tolerance 1e-4 (mu to ~1e-4)
#: saves a further ~20 % of the iterations on the 6-axle halves (mu moved by 1e-3
#: relative); feasibility keeps 1e-7. User solver_options override.
_RELAXED_SETTINGS = {"tol_gap_rel": 1e-4, "tol_gap_abs": 1e-6, "tol_feas": 1e-7}


def clarabel_settings(solver_options: Mapping | None, time_limit: float | None) -> dict:
    """Validated Clarabel settings (unknown names raise ValueError)."""
    global _CLARABEL_KEYS
    if _CLARABEL_KEYS is None:
        import clarabel

        _CLARABEL_KEYS = frozenset(a for a in dir(clarabel.DefaultSettings())
                                   if not a.startswith("_") and a != "default")
    opts = {}
    if solver_options is not None:
        if not isinstance(solver_options, Mapping):
            raise ValueError(f"solver_options must be a dict, got {type(solver_options).__name__}")
        unknown = sorted(set(solver_options) - _CLARABEL_KEYS)
        if unknown:
            raise ValueError(f"solver_options: unknown Clarabel setting(s) {unknown}")
        opts.update(solver_options)
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(time_limit, Real) \
                or not time_limit > 0:
            raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
        if "time_limit" in opts:
            raise ValueError("give the time limit either as time_limit= or in solver_options, not both")
        opts["time_limit"] = float(time_limit)
    return opts


# --------------------------------------------------------------------------
# LMI construction
# --------------------------------------------------------------------------

@dataclass
class _Vars:
    X: cp.Variable
    Y: cp.Variable
    Bhat: cp.Variable
    Chat: cp.Variable
    Dhat: cp.Variable
    Ahat: cp.Variable | None
    gamma: object
    mu: object = None
    psd_sizes: list = field(default_factory=list)


def _lmi_constraints(d: PlantPartition, v: _Vars, formulation: str,
                     region: PoleRegion | None, strictness: float = 0.0,
                     route: "LmiRoute | None" = None) -> list:
    """PSD constraints of the bounded-real LMI (``<= -strictness I``) and of
    the pole region (``route``: see `LmiRoute`; None is its default)."""
    route = _DEFAULT_ROUTE if route is None else route
    n, nw, nz = d.n, d.nw, d.nz
    A, B1, B2, C1, C2 = d.A, d.B1, d.B2, d.C1, d.C2
    D11, D12, D21 = d.D11, d.D12, d.D21
    X, Y, Bh, Ch, Dh, g = v.X, v.Y, v.Bhat, v.Chat, v.Dhat, v.gamma
    Z = np.zeros
    Dcl = D11 + D12 @ Dh @ D21
    BY = B1 + B2 @ Dh @ D21                 # n x nw
    CY = C1 @ Y + D12 @ Ch                  # nz x n
    BX = X @ B1 + Bh @ D21                  # n x nw
    CX = C1 + D12 @ Dh @ C2                 # nz x n
    HY = 2 * (A @ Y + B2 @ Ch)              # symmetric part = He(AY + B2 Chat)
    HX = 2 * (X @ A + Bh @ C2)
    gw = g * np.eye(nw)
    gz = g * np.eye(nz)
    cons = []
    if formulation == "reduced":
        wy = [j for j in range(nw) if np.any(B1[:, j])]
        zx = [i for i in range(nz) if np.any(C1[i, :])]
        dh_zero = isinstance(Dh, np.ndarray) and not np.any(Dh)
        # With D11 = 0 only, and with Dhat free only in the "eliminated" form (`LmiRoute.eliminate_free`:
        # formulation="eliminated", or "auto" with feedthrough="auto"). The eliminations with
        # Dhat free (or D11 != 0) are as exact, but the margin solve's optimum is a face (the
        # coupling margin does not fix Ahat, Bhat, Chat, Dhat), and the interior-point method
        # returns another point of it for another formulation: another K at the same gamma and
        # margin. The semi-active loop tells those apart (the tuned direct quarter car lost
        # 6-8 % RMS acceleration on reproduce's roads with them), and the shipped Dk-free
        # designs (solver: {feedthrough: free}) were recorded with the unreduced LMIs, which
        # formulation "auto" keeps for them.
        if isinstance(g, Real) and g > strictness and not np.any(D11) \
                and (dh_zero or route.eliminate_free):
            # A fixed level (margin solves): a w column of LY whose entries below the Y rows
            # are constant with Dcl's column 0 (B_Y = B1 there: any column when Dhat = 0,
            # a column with D21 = 0 -- a road input -- when Dhat is free) and a z row of LX
            # likewise (C_X = C1: any row when Dhat = 0, a row with D12 = 0 -- travel, tyre
            # force -- when Dhat is free) have exact, linear Schur complements:
            # [[M, B], [B', -g I]] <= -s I  <=>  M + B B' / (g - s) <= -s I. With Dhat = 0
            # the cones are n + nz and n + nw instead of n + nw + nz (6-axle halves: 45, 43
            # instead of 51, 57); with Dhat free the road columns and the travel / tyre rows
            # go (6-axle symmetric half: 57, 51 instead of 63, 63). The interior-point cost
            # grows with a high power of the cone side.
            r = 1.0 / (g - strictness)
            no_d11_col = ~np.any(D11, axis=0)
            no_d11_row = ~np.any(D11, axis=1)
            if dh_zero:
                elim_w, elim_z = no_d11_col, no_d11_row
            else:
                elim_w = no_d11_col & ~np.any(D21, axis=0)
                elim_z = no_d11_row & ~np.any(D12, axis=1)
            kw = np.flatnonzero(~elim_w)
            kz = np.flatnonzero(~elim_z)
            Bw, Cz = B1[:, elim_w], C1[elim_z, :]
            LY = _schur_reduced(HY + r * (Bw @ Bw.T), BY[:, kw].T, CY, Dcl[:, kw], g)
            LX = _schur_reduced(HX + r * (Cz.T @ Cz), BX.T, CX[kz, :], Dcl[kz, :], g)
            sizes = [n + len(kw) + nz, n + nw + len(kz)]
        elif isinstance(Dh, np.ndarray) and not np.any(Dh) and not np.any(D11) and wy and zx:
            # Dcl = 0: a w column with B1 = 0 (a sensor noise) is a lone -gamma I block
            # of LY, a z row with C1 = 0 (a control-force weight) one of LX: dropped
            LY = cp.bmat([[HY, Z((n, len(wy))), Z((n, nz))],
                          [2 * B1[:, wy].T, -g * np.eye(len(wy)), Z((len(wy), nz))],
                          [2 * CY, Z((nz, len(wy))), -gz]])
            LX = cp.bmat([[HX, Z((n, nw)), Z((n, len(zx)))],
                          [2 * BX.T, -gw, Z((nw, len(zx)))],
                          [2 * C1[zx, :], Z((len(zx), nw)), -g * np.eye(len(zx))]])
            sizes = [n + len(wy) + nz, n + nw + len(zx)]
        else:
            LY = cp.bmat([[HY, Z((n, nw)), Z((n, nz))],
                          [2 * BY.T, -gw, Z((nw, nz))],
                          [2 * CY, 2 * Dcl, -gz]])
            LX = cp.bmat([[HX, Z((n, nw)), Z((n, nz))],
                          [2 * BX.T, -gw, Z((nw, nz))],
                          [2 * CX, 2 * Dcl, -gz]])
            sizes = [n + nw + nz, n + nw + nz]
        cons += [LY << -strictness * np.eye(sizes[0]), LX << -strictness * np.eye(sizes[1])]
        v.psd_sizes += sizes
    else:
        Ah = v.Ahat
        L = cp.bmat([[HY, Z((n, n)), Z((n, nw)), Z((n, nz))],
                     [2 * (Ah + (A + B2 @ Dh @ C2).T), HX, Z((n, nw)), Z((n, nz))],
                     [2 * BY.T, 2 * BX.T, -gw, Z((nw, nz))],
                     [2 * CY, 2 * CX, 2 * Dcl, -gz]])
        cons.append(L << -strictness * np.eye(2 * n + nw + nz))
        v.psd_sizes.append(2 * n + nw + nz)
    if region is not None:
        cons += region_constraints(d, v, region)
    return cons


def _schur_reduced(H, W, Zr, Dcl, g):
    """Block-lower-triangular ``[[H, 0, 0], [2 W, -g I, 0], [2 Zr, 2 Dcl, -g I]]``
    (see the module docstring's convention); the middle or last block row may be
    empty (``W`` or ``Zr`` with 0 rows)."""
    n = H.shape[0]
    nw, nz = W.shape[0], Zr.shape[0]
    Z = np.zeros
    rows = [[H] + ([Z((n, nw))] if nw else []) + ([Z((n, nz))] if nz else [])]
    if nw:
        rows.append([2 * W, -g * np.eye(nw)] + ([Z((nw, nz))] if nz else []))
    if nz:
        rows.append([2 * Zr] + ([2 * Dcl] if nw else []) + [-g * np.eye(nz)])
    return cp.bmat(rows) if len(rows) > 1 else H


def region_constraints(d: PlantPartition, v, region: PoleRegion) -> list:
    """Chilali-Gahinet D-stability LMIs of the closed loop in the change of variables
    (needs ``v.Ahat``): ``Q = [[AY + B2 Chat, A + B2 Dhat C2], [Ahat, XA + Bhat C2]]`` and
    ``Pm = [[Y, I], [I, X]]`` are the closed-loop ``Xcl Acl`` and ``Xcl`` after the
    congruence, shared with the performance LMIs (conservative)."""
    n = d.n
    A, B2, C2 = d.A, d.B2, d.C2
    X, Y, Bh, Ch, Dh, Ah = v.X, v.Y, v.Bhat, v.Chat, v.Dhat, v.Ahat
    cons = []
    I = np.eye(n)
    Pm = cp.bmat([[Y, I], [I, X]])
    Q = cp.bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, X @ A + Bh @ C2]])
    Z2 = np.zeros((2 * n, 2 * n))
    if region.min_decay is not None:
        # Re(s) < -alpha:  He(Q) + 2 alpha Pm <= 0
        cons.append(2 * Q + 2 * region.min_decay * Pm << 0)
        v.psd_sizes.append(2 * n)
    if region.max_magnitude is not None:
        r = region.max_magnitude
        # |s| < r:  [[-r Pm, Q], [Q', -r Pm]] <= 0, divided by r (exact): unscaled, its
        # diagonal blocks are r times the others', and Clarabel failed in its first
        # iteration on the mixed quarter car (h2hinfsyn) at r = 600 .. 1e5 (the r Pm blocks
        # against Q ~ A ~ 1e4); scaled, it solves.
        cons.append(cp.bmat([[-Pm, Z2], [(2.0 / r) * Q.T, -Pm]]) << 0)
        v.psd_sizes.append(4 * n)
    if region.min_damping is not None:
        theta = math.acos(region.min_damping)
        s, c = math.sin(theta), math.cos(theta)
        # sector |Im s| < tan(theta) |Re s|, i.e. damping >= cos(theta)
        cons.append(cp.bmat([[2 * s * Q, Z2], [2 * c * (Q.T - Q), 2 * s * Q]]) << 0)
        v.psd_sizes.append(4 * n)
    return cons


#: Fix ``Dhat = Dk = 0`` when ``D11 = 0`` (see `_dhat_zero`) unless a solve asks for
#: ``feedthrough="free"``; a switch for measurements.
DHAT_ZERO_WHEN_D11_ZERO = True

FEEDTHROUGH_MODES = ("auto", "free")


@dataclass(frozen=True)
class LmiRoute:
    """How the LMIs of one `solve_lmi` call are formed: passed down to every solve of
    the call (`solve_min_gamma`, `solve_max_margin`); `solve_lmi` derives it from its
    ``feedthrough`` and ``formulation`` options and the plant size.

    Attributes
    ----------
    feedthrough : {"auto", "free"}
        ``"auto"``: ``Dhat = Dk = 0`` when ``D11 = 0`` (see `_dhat_zero` and
        `DHAT_ZERO_WHEN_D11_ZERO`); ``"free"``: Dk is a variable. The strictly proper K
        reaches the same gamma but not the same semi-active loop -- in the direct scheme
        a design that measures v_s wants a feedthrough (skyhook *is* a static v_s -> force
        gain); the tuned designs were tuned with Dk free and pin it
        (solver: {feedthrough: free}).
    eliminate_free : bool
        Reduce the margin LMI with Dhat free by the exact Schur eliminations of
        `_lmi_constraints` (road columns, travel / tyre rows): formulation="eliminated",
        and "auto" with feedthrough="auto" (the default route, whose Dk-free solves no
        shipped design pins). "reduced", and "auto" with feedthrough="free", keep the form
        the pinned designs were recorded with.
    free_first : bool
        The auto route on a plant above `AUTO_DK_ZERO_MAX_STATES` states: Dk free first,
        Dk = 0 the retry if that K is unstable, margin gaps `AUTO_MARGIN_GAP_SETTINGS`.
    """

    feedthrough: str = "auto"
    eliminate_free: bool = False
    free_first: bool = False

    def __post_init__(self):
        if self.feedthrough not in FEEDTHROUGH_MODES:
            raise ValueError(f"feedthrough must be one of {FEEDTHROUGH_MODES}, got {self.feedthrough!r}")

    def with_feedthrough(self, feedthrough: str) -> "LmiRoute":
        """The same route with another ``feedthrough``."""
        return replace(self, feedthrough=feedthrough)


_DEFAULT_ROUTE = LmiRoute()

#: Largest plant (states) on which ``feedthrough="auto"`` solves with ``Dk = 0`` first. On a
#: larger one it solves with Dk free first and with Dk = 0 only if that K is unstable: there a
#: margin solve takes seconds, fixing Dk = 0 saves only ~15-20 % of one (6-axle halves, 20 and
#: 25 states: 9.7 s against 12.0 s wall for the symmetric half, loaded machine; `bench synth`),
#: and the strictly proper max-margin K of the shipped 6-axle weights is unstable on both
#: halves, so Dk = 0 first cost a discarded solve (the default route took 15.8 s instead of
#: ~9 s). Every shipped design solved on the default route has 9 states (quarter cars, whose
#: strictly proper K is stable) and keeps Dk = 0 first, so its controller is unchanged.
AUTO_DK_ZERO_MAX_STATES = 16

#: Clarabel's gap tolerances of the margin solves on the large-plant auto route (see
#: AUTO_DK_ZERO_MAX_STATES; the solver_options given win). The margin mu is a conditioning
#: objective, maximized to keep K small and slow, not a performance level: 1 % of it does
#: not matter, and the level itself is held by the feasibility tolerance (unchanged, 1e-7),
#: the loop check of every margin solve and the certificate. Measured on the 6-axle
#: symmetric half (loaded machine): 17 -> 14 iterations, CPU 9.1 -> 7.6 s, ||[Ak Bk; Ck Dk]||
#: 1.62e5 -> 1.56e5, K stable.
AUTO_MARGIN_GAP_SETTINGS = {"tol_gap_rel": 1e-2}

def _dhat_zero(d: PlantPartition, route: LmiRoute | None = None) -> bool:
    """With ``D11 = 0`` (and D22 = 0, which the loop transformation provides) strictly
    proper controllers lose nothing: every level above the optimum is reached with
    ``Dk = 0`` (Doyle-Glover-Khargonekar-Francis 1989: the central controller is
    strictly proper; Gahinet 1996, explicit controller formulas: ``Dk = 0`` is
    admissible when D11 = 0). Then Dhat is the constant 0: nu * ny fewer
    variables, and in the reduced form the w columns with ``B1 = 0`` (sensor
    noises) and the z rows with ``C1 = 0`` (control-force weights) decouple and
    are dropped (`_lmi_constraints`)."""
    route = _DEFAULT_ROUTE if route is None else route
    return route.feedthrough == "auto" and DHAT_ZERO_WHEN_D11_ZERO and not np.any(d.D11)


def _new_vars(d: PlantPartition, formulation: str, gamma, route: LmiRoute | None = None) -> _Vars:
    n = d.n
    return _Vars(
        X=cp.Variable((n, n), symmetric=True, name="X"),
        Y=cp.Variable((n, n), symmetric=True, name="Y"),
        Bhat=cp.Variable((n, d.ny), name="Bhat"),
        Chat=cp.Variable((d.nu, n), name="Chat"),
        Dhat=np.zeros((d.nu, d.ny)) if _dhat_zero(d, route) else cp.Variable((d.nu, d.ny), name="Dhat"),
        Ahat=cp.Variable((n, n), name="Ahat") if formulation == "full" else None,
        gamma=gamma,
    )


def _coupling(v: _Vars, n: int):
    I = np.eye(n)
    return cp.bmat([[v.Y, I], [I, v.X]])


#: cvxpy is not thread-safe (cvxpy issue #1021; e.g. its expression ids come from an
#: unlocked global counter): every cvxpy call -- building expressions, canonicalization,
#: unpacking -- holds this lock. Clarabel's own solve releases the GIL (measured: a Python
#: loop keeps running during a solve), so it runs outside the lock and two LMIs solve
#: concurrently in two threads (`synthesis.symmetry.hinfsyn_mirror(parallel=True)`).
CVXPY_LOCK = threading.RLock()

#: Per-thread notification: ``SOLVER_STARTING.callback`` (if set in a thread) is called by
#: `_solve` in that thread once the problem is canonicalized, just before Clarabel is called.
#: `synthesis.symmetry` uses it to start the smaller half only when the larger one has done
#: its cvxpy work (see `synthesis.symmetry._solve_halves_threaded`).
SOLVER_STARTING = threading.local()


def _solve(problem: cp.Problem, v: _Vars, settings: dict, stage: str, formulation: str,
           build_time: float, t_start: float) -> SolveStats:
    def run(opts):
        # problem.solve() split into its documented steps (cvxpy's Problem.get_problem_data)
        # so that only the Clarabel call runs without the lock
        with CVXPY_LOCK:
            data, chain, inverse = problem.get_problem_data(cp.CLARABEL, solver_opts=opts)
        notify = getattr(SOLVER_STARTING, "callback", None)
        if notify is not None:
            notify()
        raw = chain.solve_via_data(problem, data, False, False, opts)
        with CVXPY_LOCK, warnings.catch_warnings():
            # cvxpy's generic "may be inaccurate" warning: reported by _raise_for_status
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.unpack_results(raw, chain, inverse)

    try:
        run(settings)
    except cp.error.SolverError as exc:
        # Clarabel's chordal decomposition (on by default) halves the solve time
        # on structured plants (quarter car: 0.11 vs 0.20 s) but was measured
        # to fail outright on some sparse random plants that solve without it
        if "chordal_decomposition_enable" in settings:
            raise NumericalError(f"{stage} LMI ({formulation}): Clarabel failed: {exc}") from exc
        try:
            run({**settings, "chordal_decomposition_enable": False})
        except cp.error.SolverError as exc2:
            raise NumericalError(f"{stage} LMI ({formulation}): Clarabel failed with and "
                                 f"without chordal decomposition: {exc2}") from exc2
    wall = time.perf_counter() - t_start
    st = problem.solver_stats
    compile_time = getattr(problem, "compilation_time", None) or float("nan")
    return SolveStats(
        stage=stage, formulation=formulation, solver=str(st.solver_name),
        status=str(problem.status), build_time=build_time, compile_time=float(compile_time),
        solve_time=float(st.solve_time) if st.solve_time is not None else float("nan"),
        wall_time=wall, iterations=st.num_iters,
        n_variables=int(sum(x.size for x in problem.variables())),
        psd_sizes=tuple(v.psd_sizes),
    )


def _raise_for_status(stats: SolveStats, settings: dict, what: str, warn: bool = True) -> None:
    status = stats.status
    if status in (cp.OPTIMAL,):
        return
    if status == cp.OPTIMAL_INACCURATE:
        if warn:
            warnings.warn(f"{what}: Clarabel returned an inaccurate solution "
                      f"(status {status}); the certificate decides", SynthesisWarning, stacklevel=4)
        return
    tried = (f"{stats.stage} LMI, {stats.formulation} formulation, PSD cones "
             f"{list(stats.psd_sizes)}, {stats.n_variables} variables, "
             f"{stats.iterations} iterations in {stats.solve_time:.3g} s")
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleError(f"{what}: the LMI is infeasible (status {status}; tried {tried})")
    if status == cp.USER_LIMIT:
        limit = settings.get("time_limit")
        if limit is not None and stats.solve_time >= 0.9 * limit:
            raise SolverTimeLimitError(
                f"{what}: Clarabel stopped at time_limit={limit:g} s before converging ({tried})")
        raise NumericalError(f"{what}: Clarabel stopped at its iteration limit "
                             f"(max_iter={settings.get('max_iter', 200)}; tried {tried})")
    raise NumericalError(f"{what}: Clarabel failed with status {status} (tried {tried})")


def _values(d: PlantPartition, v: _Vars, gamma: float, formulation: str, stats: SolveStats) -> LmiSolution:
    def sym(M):
        return 0.5 * (M + M.T)

    X, Y = sym(v.X.value), sym(v.Y.value)
    n = d.n
    if formulation == "projected":
        if X is None or Y is None:
            raise NumericalError(f"{stats.stage} LMI: solver returned no solution")
        mu = float(np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))[0])
        return LmiSolution(X=X, Y=Y, Ahat=None, Bhat=None, Chat=None, Dhat=None,
                           gamma=float(gamma), mu=mu, lmi_max_eig=math.nan, stats=stats)
    Bh, Ch = v.Bhat.value, v.Chat.value
    Dh = v.Dhat if isinstance(v.Dhat, np.ndarray) else v.Dhat.value
    if any(M is None for M in (X, Y, Bh, Ch, Dh)):
        raise NumericalError(f"{stats.stage} LMI: solver returned no solution (status {stats.status})")
    A, B1, B2, C1, C2 = d.A, d.B1, d.B2, d.C1, d.C2
    Dcl = d.D11 + d.D12 @ Dh @ d.D21
    Acl_t = (A + B2 @ Dh @ C2).T
    Phi_q1 = np.vstack([(B1 + B2 @ Dh @ d.D21).T, C1 @ Y + d.D12 @ Ch])
    Phi_2q = np.hstack([X @ B1 + Bh @ d.D21, (C1 + d.D12 @ Dh @ C2).T])
    Phi_qq = np.block([[-gamma * np.eye(d.nw), Dcl.T], [Dcl, -gamma * np.eye(d.nz)]])
    if formulation == "full":
        Ah = v.Ahat.value
    else:
        # closed-form Ahat: makes the (2,1) block of the Schur complement zero
        try:
            Ah = Phi_2q @ np.linalg.solve(Phi_qq, Phi_q1) - Acl_t
        except np.linalg.LinAlgError as exc:
            raise NumericalError(
                f"Ahat recovery: [[-gamma I, Dcl'], [Dcl, -gamma I]] is singular at "
                f"gamma={gamma:.6g} (||Dcl|| = {np.linalg.norm(Dcl, 2):.6g}); use backoff > 0") from exc
    full = np.block([
        [A @ Y + Y @ A.T + B2 @ Ch + (B2 @ Ch).T, (Ah + Acl_t).T, Phi_q1.T],
        [Ah + Acl_t, X @ A + A.T @ X + Bh @ C2 + (Bh @ C2).T, Phi_2q],
        [Phi_q1, Phi_2q.T, Phi_qq],
    ])
    lmi_max = float(np.linalg.eigvalsh(sym(full))[-1])
    mu = float(np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))[0])
    return LmiSolution(X=X, Y=Y, Ahat=Ah, Bhat=Bh, Chat=Ch, Dhat=Dh, gamma=float(gamma),
                       mu=mu, lmi_max_eig=lmi_max, stats=stats)


def _choose_formulation(formulation: str, region: PoleRegion | None) -> str:
    """Formulation of the solves that produce controller variables."""
    if formulation not in ("auto", "reduced", "full", "projected"):
        raise ValueError(f"formulation must be 'auto', 'projected', 'reduced', 'eliminated' or 'full', "
                         f"got {formulation!r}")
    if formulation in ("auto", "projected"):
        if formulation == "projected" and region is not None:
            raise ValueError("formulation='projected' cannot impose pole_region (it eliminates "
                             "Ahat); use 'full' or 'auto'")
        return "full" if region is not None else "reduced"
    if formulation == "reduced" and region is not None:
        raise ValueError("formulation='reduced' cannot impose pole_region (it eliminates Ahat); "
                         "use 'full' or 'auto'")
    return formulation


def _min_gamma_formulation(formulation: str, region: PoleRegion | None,
                           need_controller: bool) -> str:
    """Formulation of the minimum-gamma solve: 'projected' only on request.

    Measured (random plants, 8 and 16 states): the projected minimum-gamma
    solve is at most ~20 % faster (the 2n coupling cone dominates), and the
    back-off re-solve started from its (X, Y) cap took up to 3x more
    iterations, so "auto" does not use it.
    """
    margin = _choose_formulation(formulation, region)
    if formulation == "projected":
        if need_controller:
            raise ValueError("formulation='projected' has no controller variables: it needs "
                             "backoff > 0 (the controller comes from the back-off re-solve)")
        return "projected"
    return margin


def _null_basis(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis of ker(M) (columns), by SVD."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    _, s, Vt = np.linalg.svd(M)
    rank = int(np.sum(s > 1e-12 * max(1.0, s[0]))) if s.size else 0
    return Vt[rank:].T


def _projected_constraints(d: PlantPartition, v: _Vars) -> list:
    """Gahinet & Apkarian (1994) projected bounded-real LMIs in (X, Y, gamma) only:
    the controller variables are eliminated by the projection lemma with the
    null spaces of ``[B2', D12']`` (Y side) and ``[C2, D21]`` (X side)."""
    n, nw, nz = d.n, d.nw, d.nz
    X, Y, g = v.X, v.Y, v.gamma
    Z = np.zeros
    NY = _null_basis(np.hstack([d.B2.T, d.D12.T]))      # (n + nz, k1)
    NX = _null_basis(np.hstack([d.C2, d.D21]))          # (n + nw, k2)
    # a w column with B1 = 0 and D11 = 0 (a sensor noise) is a lone -gamma I block of LY
    # after the projection, a z row with C1 = 0 and D11 = 0 (a force weight) one of LX:
    # the selections below drop them (exact)
    wy = [j for j in range(nw) if np.any(d.B1[:, j]) or np.any(d.D11[:, j])] or list(range(nw))
    zx = [i for i in range(nz) if np.any(d.C1[i, :]) or np.any(d.D11[i, :])] or list(range(nz))
    TY = np.block([[NY, Z((n + nz, len(wy)))], [Z((nw, NY.shape[1])), np.eye(nw)[:, wy]]])
    TX = np.block([[NX, Z((n + nw, len(zx)))], [Z((nz, NX.shape[1])), np.eye(nz)[:, zx]]])
    LY = cp.bmat([[2 * (d.A @ Y), Z((n, nz)), Z((n, nw))],
                  [2 * (d.C1 @ Y), -g * np.eye(nz), Z((nz, nw))],
                  [2 * d.B1.T, 2 * d.D11.T, -g * np.eye(nw)]])
    LX = cp.bmat([[2 * (X @ d.A), Z((n, nw)), Z((n, nz))],
                  [2 * (d.B1.T @ X), -g * np.eye(nw), Z((nw, nz))],
                  [2 * d.C1, 2 * d.D11, -g * np.eye(nz)]])
    v.psd_sizes += [TY.shape[1], TX.shape[1]]
    return [TY.T @ LY @ TY << 0, TX.T @ LX @ TX << 0]


def _loop_meets_level(d: PlantPartition, sol: LmiSolution, level: float) -> bool:
    """Quick check (AB13DD on the real Schur form) that the controller
    reconstructed from ``sol`` gives a stable closed loop with norm <=
    level (1 + 1e-4); the independent certificate comes later."""
    try:
        matrices = reconstruct_controller(d, sol)
    except NumericalError:
        return False
    return _controller_meets_level(d, matrices, level)


def _controller_meets_level(d: PlantPartition, matrices, level: float) -> bool:
    """`_loop_meets_level` for given controller matrices ``(Ak, Bk, Ck, Dk)`` (D22 ignored)."""
    import scipy.linalg as sla

    K = control.ss(*matrices)
    P = control.ss(d.A, np.hstack([d.B1, d.B2]), np.vstack([d.C1, d.C2]),
                   np.block([[d.D11, d.D12], [d.D21, np.zeros((d.ny, d.nu))]]))
    CL = P.lft(K, d.nu, d.ny)
    A = np.asarray(CL.A, dtype=float)
    if not np.all(np.isfinite(A)) or np.linalg.eigvals(A).real.max() >= 0:
        return False
    T, Z = sla.schur(A, output="real")
    norm = control.linfnorm(control.ss(T, Z.T @ CL.B, CL.C @ Z, CL.D), tol=1e-8)[0]
    return bool(norm <= level * (1 + 1e-4))


#: Smallest back-off level relative to `_open_loop_size` (see solve_lmi).
_LEVEL_FLOOR = 1e-4


def _open_loop_size(d: PlantPartition) -> float:
    """Size of the uncontrolled map w -> z: max sigma_max(G11(j w)) over w in
    {0, w0/10, w0, 10 w0}, w0 the typical modulus of eig(A) (points where
    ``jw I - A`` is singular are skipped); 1 if that map is zero."""
    lam = np.abs(np.linalg.eigvals(d.A))
    lam = lam[lam > 0]
    w0 = float(np.exp(np.mean(np.log(lam)))) if lam.size else 1.0
    best = float(np.linalg.norm(d.D11, 2)) if d.D11.size else 0.0
    eye = np.eye(d.n)
    for w in (0.0, 0.1 * w0, w0, 10 * w0):
        M = 1j * w * eye - d.A
        if np.linalg.cond(M) > 1e12:
            continue
        G = d.C1 @ np.linalg.solve(M, d.B1) + d.D11
        best = max(best, float(np.linalg.norm(G, 2)))
    return best if best > 0 else 1.0


def solve_min_gamma(d: PlantPartition, *, region: PoleRegion | None = None,
                    formulation: str = "auto", settings: dict | None = None,
                    warn_inaccurate: bool = True, route: LmiRoute | None = None) -> LmiSolution:
    """Minimize gamma subject to the bounded-real LMI (scaled plant, D22 ignored;
    ``route``: how the LMIs are formed, see `LmiRoute`, None its defaults).

    The infimum is typically approached with ``||X||, ||Y|| -> inf`` and a
    singular coupling matrix, so Clarabel often ends "AlmostSolved"
    (``optimal_inaccurate``) with gamma converged to ~1e-5 relative; the
    warning is skipped with ``warn_inaccurate=False`` (used when the
    controller comes from the back-off re-solve, not from this solution).

    Raises
    ------
    InfeasibleError, NumericalError, SolverTimeLimitError
    """
    settings = {} if settings is None else settings
    if formulation != "projected":
        formulation = _choose_formulation(formulation, region)
    elif region is not None:
        raise ValueError("formulation='projected' cannot impose pole_region")
    t0 = time.perf_counter()
    with CVXPY_LOCK:
        gamma = cp.Variable(name="gamma")
        if formulation == "projected":
            n = d.n
            v = _Vars(X=cp.Variable((n, n), symmetric=True, name="X"),
                      Y=cp.Variable((n, n), symmetric=True, name="Y"),
                      Bhat=None, Chat=None, Dhat=None, Ahat=None, gamma=gamma)
            cons = _projected_constraints(d, v)
        else:
            v = _new_vars(d, formulation, gamma, route)
            cons = _lmi_constraints(d, v, formulation, region, route=route)
        cons.append(_coupling(v, d.n) >> 0)
        v.psd_sizes.append(2 * d.n)
        problem = cp.Problem(cp.Minimize(gamma), cons)
    build = time.perf_counter() - t0
    stats = _solve(problem, v, settings, "min_gamma", formulation, build, t0)
    _raise_for_status(stats, settings, "minimum-gamma solve", warn=warn_inaccurate)
    with CVXPY_LOCK:
        return _values(d, v, float(gamma.value), formulation, stats)


def solve_max_margin(d: PlantPartition, gamma: float, cap: float, *,
                     region: PoleRegion | None = None, formulation: str = "auto",
                     settings: dict | None = None, strictness: float = 0.0,
                     route: LmiRoute | None = None) -> LmiSolution:
    """At a fixed level ``gamma`` maximize the coupling margin ``mu``:
    ``[[Y, I], [I, X]] >= mu I`` with ``X <= cap I``, ``Y <= cap I``, and the
    bounded-real LMI ``<= -strictness I`` (``route``: see `LmiRoute`).

    Raises
    ------
    InfeasibleError
        If no (X, Y) within the cap reaches ``gamma``.
    """
    settings = {**_RELAXED_SETTINGS, **({} if settings is None else settings)}
    formulation = _choose_formulation(formulation, region)
    t0 = time.perf_counter()
    with CVXPY_LOCK:
        mu = cp.Variable(name="mu")
        v = _new_vars(d, formulation, float(gamma), route)
        cons = _lmi_constraints(d, v, formulation, region, strictness, route)
        I = np.eye(d.n)
        cons.append(_coupling(v, d.n) >> mu * np.eye(2 * d.n))
        v.psd_sizes.append(2 * d.n)
        # spectral caps (two n-cones); a trace cap (linear) was measured to give a
        # 2-6x larger ||K|| for no reliable speed gain
        cons += [v.X << cap * I, v.Y << cap * I]
        v.psd_sizes += [d.n, d.n]
        problem = cp.Problem(cp.Maximize(mu), cons)
    build = time.perf_counter() - t0
    stats = _solve(problem, v, settings, "max_margin", formulation, build, t0)
    _raise_for_status(stats, settings, f"coupling-margin solve at gamma={gamma:.6g}")
    with CVXPY_LOCK:
        sol = _values(d, v, float(gamma), formulation, stats)
    # mu is free, so the problem is always feasible: a level that no positive
    # definite closed-loop Lyapunov matrix reaches shows up as mu <= 0. The test is on the
    # coupling margin of the returned values (what the reconstruction needs), against a
    # threshold far above round-off in eigenvalues of a matrix of size cap (~eps cap). It was
    # mu > 1e-10 cap, which at the caps of tight levels (a random 2-state plant: ||X|| 1.2e7)
    # rejected feasible solutions (mu 8.7e-4 against a threshold of 1.2e-3) at every cap.
    if not (mu.value > 0 and sol.mu > 1e-12 * max(1.0, cap)):
        raise InfeasibleError(
            f"no (X, Y) with [[Y, I], [I, X]] > 0 and ||X||, ||Y|| <= {cap:.4g} reaches "
            f"gamma={gamma:.6g}: the best coupling margin is mu = {float(mu.value):.3g} "
            f"({formulation} formulation, {stats.iterations} iterations)")
    return sol


# --------------------------------------------------------------------------
# reconstruction
# --------------------------------------------------------------------------

def coupling_factors(X: np.ndarray, Y: np.ndarray, *, transposed: bool = False):
    """SVD factors of ``I - X Y = N M'`` with ``N = U S^1/2``, ``M = V S^1/2``.

    Returns ``(U, s, V)`` with ``N = U diag(sqrt(s))`` and ``M = V diag(sqrt(s))``.
    ``transposed=True`` factors ``I - Y X`` instead (the wrong orientation,
    which gives an unstable closed loop in general; kept to test that).
    """
    S = np.eye(X.shape[0]) - (Y @ X if transposed else X @ Y)
    U, s, Vt = np.linalg.svd(S)
    if s[-1] <= np.finfo(float).eps * max(1.0, s[0]) * X.shape[0]:
        raise NumericalError(f"I - XY is singular (sigma_min/sigma_max = {s[-1] / s[0]:.3g}); "
                             f"the coupling constraint [[Y, I], [I, X]] > 0 is not strict")
    return U, s, Vt.T


def reconstruct_controller(d: PlantPartition, sol: LmiSolution, factors=None):
    """Controller matrices ``(Ak, Bk, Ck, Dk)`` from the LMI variables.

    Inverts the change of variables (module docstring) with the SVD factors
    of ``I - XY``; "solves" by N and M' are products with orthogonal factors
    and divisions by ``sqrt(s)``, so no inverse is formed.
    """
    X, Y = sol.X, sol.Y
    U, s, V = coupling_factors(X, Y) if factors is None else factors
    rs = 1.0 / np.sqrt(s)

    def n_solve(Z):     # N^{-1} Z
        return rs[:, None] * (U.T @ Z)

    def mt_solve(Z):    # Z M'^{-1}
        return (Z @ V) * rs[None, :]

    A, B2, C2 = d.A, d.B2, d.C2
    Dk = sol.Dhat
    Bk = n_solve(sol.Bhat - X @ B2 @ Dk)
    Ck = mt_solve(sol.Chat - Dk @ C2 @ Y)
    inner = (sol.Ahat - X @ A @ Y - sol.Bhat @ C2 @ Y - X @ B2 @ sol.Chat
             + X @ B2 @ Dk @ C2 @ Y)
    Ak = n_solve(mt_solve(inner))
    return Ak, Bk, Ck, Dk


def loop_transform_d22(Ak, Bk, Ck, Dk, D22):
    """Controller for a plant with ``D22 != 0`` from the one for ``D22 = 0``:
    ``K = K0 (I + D22 K0)^{-1}`` (u = K0 (y - D22 u)).

    Raises
    ------
    NumericalError
        If the loop is ill-posed (``I + Dk D22`` singular).
    """
    nu = Dk.shape[0]
    E = np.eye(nu) + Dk @ D22
    cond = np.linalg.cond(E)
    if not np.isfinite(cond) or cond > 1e12:
        raise NumericalError(f"D22 loop transformation is ill-posed: cond(I + Dk D22) = {cond:.3g}")
    Einv_Ck = np.linalg.solve(E, Ck)
    Einv_Dk = np.linalg.solve(E, Dk)
    Ak2 = Ak - Bk @ D22 @ Einv_Ck
    Bk2 = Bk - Bk @ D22 @ Einv_Dk
    return Ak2, Bk2, Einv_Ck, Einv_Dk


def finish_controller(d0: PlantPartition, ds: PlantPartition, sc: Scaling, sol: LmiSolution,
                      matrices=None, balance: bool = False):
    """The controller of an LMI solution in the plant's units, and its conditioning.

    Reconstructs K for the scaled plant with D22 = 0 (``d0``, the coordinates ``sol``
    is in; ``matrices``: its ``(Ak, Bk, Ck, Dk)`` found otherwise, e.g. by
    `synthesis.min_norm.min_norm_controller`), applies the D22 loop transformation of
    the scaled plant ``ds`` and undoes the u / y scaling ``K = diag(su) K_s diag(sy)``;
    ``balance``: then scales K's states diagonally (`synthesis.min_norm.balance_realization`).

    Returns
    -------
    K : control.StateSpace
    conditioning : Conditioning

    Raises
    ------
    NumericalError
        Non-finite controller matrices, singular ``I - XY`` or an ill-posed D22 loop.
    """
    Ak, Bk, Ck, Dk = reconstruct_controller(d0, sol) if matrices is None else matrices
    if np.any(ds.D22 != 0):
        Ak, Bk, Ck, Dk = loop_transform_d22(Ak, Bk, Ck, Dk, ds.D22)
    Bk = Bk * sc.y[None, :]
    Ck = sc.u[:, None] * Ck
    Dk = sc.u[:, None] * Dk * sc.y[None, :]
    if balance:
        from .min_norm import balance_realization

        Ak, Bk, Ck, Dk = balance_realization(Ak, Bk, Ck, Dk)
    for label, M in (("Ak", Ak), ("Bk", Bk), ("Ck", Ck), ("Dk", Dk)):
        if not np.all(np.isfinite(M)):
            raise NumericalError(f"controller reconstruction produced non-finite {label}")
    _, s, _ = coupling_factors(sol.X, sol.Y)
    poles = np.linalg.eigvals(Ak) if Ak.size else np.zeros(1)
    cond = Conditioning(
        cond_factors=float(math.sqrt(s[0] / s[-1])), coupling_margin=sol.mu,
        norm_X=float(np.linalg.norm(sol.X, 2)), norm_Y=float(np.linalg.norm(sol.Y, 2)),
        controller_matrix_norm=float(np.linalg.norm(np.block([[Ak, Bk], [Ck, Dk]]), 2)),
        controller_fastest_pole=float(np.abs(poles).max()),
        controller_max_real_pole=float(poles.real.max()))
    return control.ss(Ak, Bk, Ck, Dk), cond


# --------------------------------------------------------------------------
# the reusable core
# --------------------------------------------------------------------------

@single_blas_thread
def solve_lmi(P, nmeas: int, ncon: int, *, feedthrough: str = "auto", **options) -> LmiDesign:
    """`_solve_lmi` with the controller's feedthrough ``Dk`` chosen by ``feedthrough``.

    ``"auto"``: ``Dk = 0`` when ``D11 = 0`` (lossless for gamma, fewer
    variables, smaller cones), and if that controller is unstable the margin
    solve is repeated at the same level with ``Dk`` free and the controller
    with fewer unstable poles kept. On plants with more than
    `AUTO_DK_ZERO_MAX_STATES` states the order is reversed: ``Dk`` free first
    and ``Dk = 0`` only if that K is unstable (the 6-axle halves: the
    strictly proper max-margin K has 4 and 13 unstable poles, the one with a
    feedthrough none; see `_stabilize`). The Dk-free solves of the auto route
    use the eliminated form (see ``formulation``). ``"free"``: ``Dk`` is
    always a variable, in the form the pinned designs were recorded with.
    The other options are `_solve_lmi`'s.
    """
    if feedthrough not in FEEDTHROUGH_MODES:
        raise ValueError(f"feedthrough must be one of {FEEDTHROUGH_MODES}, got {feedthrough!r}")
    formulation = options.get("formulation", "auto")
    eliminate = formulation == "eliminated" or (formulation == "auto" and feedthrough == "auto")
    if formulation == "eliminated":
        if PoleRegion.from_option(options.get("pole_region")) is not None:
            raise ValueError("formulation='eliminated' cannot impose pole_region (it eliminates "
                             "Ahat); use 'full' or 'auto'")
        options = {**options, "formulation": "reduced"}
    data = P if isinstance(P, PlantPartition) else partition_plant(P, nmeas, ncon)
    # the auto route on a large plant: Dk free first (see AUTO_DK_ZERO_MAX_STATES), Dk = 0 the retry
    free_first = (feedthrough == "auto" and DHAT_ZERO_WHEN_D11_ZERO and not np.any(data.D11)
                  and data.n > AUTO_DK_ZERO_MAX_STATES)
    route = LmiRoute(feedthrough="free" if free_first else feedthrough, eliminate_free=eliminate,
                     free_first=free_first)
    return _solve_lmi(data, nmeas, ncon, route=route, **options)


def _solve_lmi(P, nmeas: int, ncon: int, *, gamma: float | None = None,
               backoff: float = 0.01, pole_region=None, cap_factor: float = 1.0,
               formulation: str = "auto", scale: bool = True,
               solver_options: Mapping | None = None,
               time_limit: float | None = None, min_gamma: str = "auto",
               stable_controller: bool = False, route: LmiRoute | None = None,
               reconstruction: str = "central") -> LmiDesign:
    """LMI synthesis and reconstruction of a full-order controller (no certificate).

    Parameters
    ----------
    P : control.StateSpace or PlantPartition
        Generalized plant (see `synthesis.checks`).
    nmeas, ncon : int
        Measurement and control counts (ignored when P is a PlantPartition).
    gamma : float, optional
        Target level: skip the minimization and solve the coupling-margin
        problem at this level (InfeasibleError if it is not reachable).
    backoff : float
        Relative back-off ``delta >= 0`` (must stay at its default with a
        target gamma): re-solve at ``(1 + delta) gamma_opt``
        maximizing the coupling margin. 0 keeps the gamma-optimal solution.
    pole_region : PoleRegion or dict, optional
        Closed-loop pole region (forces the full formulation).
    cap_factor : float
        Cap on ``||X||, ||Y||`` in the margin problem, relative to
        ``max(||X_opt||, ||Y_opt||, 1)`` of the minimum-gamma solution. With
        a target gamma: relative to 1e3 first, and if that fails relative to
        ``max(||X_opt||, ||Y_opt||, 1e3)`` after a minimum-gamma solve. ``>= 1``
        keeps the minimum-gamma solution inside the cap, so the re-solve is
        feasible up to solver accuracy.
    formulation : {"auto", "reduced", "eliminated", "full", "projected"}
        "auto": "reduced", or "full" with a pole region; with
        ``feedthrough="auto"`` the Dk-free margin solves are "eliminated".
        "eliminated": "reduced" plus the exact Schur eliminations of the road
        columns and travel / tyre rows also with Dk free (smaller cones; the
        same level, another point of the optimal face, so another K than
        "reduced" gives: designs pinned to ``feedthrough="free"`` keep
        "reduced"). "projected": the
        minimum-gamma solve uses the Gahinet-Apkarian projected LMIs in
        (X, Y, gamma) only, the back-off re-solve "reduced" (needs backoff > 0).
    scale : bool
        Scale states, u and y (powers of two, exactly undone) before solving.
    solver_options : dict, optional
        Clarabel settings (names checked).
    time_limit : float, optional
        Seconds, passed to Clarabel's ``time_limit`` for each solve.
    min_gamma : {"auto", "lmi", "riccati"}
        How ``gamma_opt`` is found (with ``backoff > 0`` and no target gamma).
        "lmi": the minimum-gamma LMI solve. "riccati": the Riccati gamma
        iteration of `synthesis.gamma_iteration` (regular plants with
        ``D11 = 0`` only, no pole region, formulation "auto"/"reduced"), then
        the coupling-margin solve at ``(1 + backoff) gamma_opt`` directly,
        with ``||X||, ||Y||`` capped at ``cap_factor * RICCATI_CAP_FACTOR``
        times the smallest size any LMI-feasible pair has at the optimum
        (`synthesis.gamma_iteration.RiccatiTest.lmi_size`; raised 8x, twice,
        if infeasible). "auto": "riccati" where it applies, falling back to
        "lmi" if its margin solves fail.
    stable_controller : bool
        Require a stable K: if the controller is unstable after the
        feedthrough retry of ``feedthrough="auto"``, re-solve with the other
        feedthrough and at the raised levels ``(1 + backoff)^2`` and
        ``(1 + backoff)^4`` times ``gamma_opt`` until one is stable;
        `UnstableControllerError` (naming what was tried) if none is.
    route : LmiRoute, optional
        How the LMIs are formed (`solve_lmi` sets it); None: `LmiRoute`'s defaults.

    reconstruction : {"central", "min_norm"}
        How K comes from the margin solve's (X, Y). ``"central"``: the inverse of
        the change of variables at the margin solve's level ``(1 + backoff)
        gamma_opt``. ``"min_norm"`` (`synthesis.min_norm`): the margin solve at
        ``(1 + backoff/2) gamma_opt`` (its ladder continued to at least
        ``1.01^8 gamma_opt``), then the controller of least ``||[[Ak, Bk], [Ck,
        Dk]]||_F`` that meets ``(1 + backoff) gamma_opt`` with the closed-loop
        Lyapunov matrix of that pair (raised rungs: the same ratio of the two levels).
        It falls back to the central controller of the same pair, with the reason in
        `LmiDesign.reconstruction_note`, where the smallest-controller solve fails,
        its loop misses the level, it has more unstable poles than the central one,
        or it does not apply (a target gamma, a pole region, backoff 0, gamma_opt
        ~ 0).

    Returns
    -------
    LmiDesign
    """
    route = _DEFAULT_ROUTE if route is None else route
    if reconstruction not in RECONSTRUCTIONS:
        raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, got {reconstruction!r}")
    if isinstance(P, PlantPartition):
        data = P
    else:
        data = partition_plant(P, nmeas, ncon)
    region = PoleRegion.from_option(pole_region)
    settings = clarabel_settings(solver_options, time_limit)
    if isinstance(backoff, bool) or not isinstance(backoff, Real) \
            or not (backoff >= 0 and math.isfinite(backoff)):
        raise ValueError(f"backoff must be a finite number >= 0, got {backoff!r}")
    if not isinstance(stable_controller, bool):
        raise ValueError(f"stable_controller must be True or False, got {stable_controller!r}")
    if isinstance(cap_factor, bool) or not isinstance(cap_factor, Real) \
            or not (cap_factor > 0 and math.isfinite(cap_factor)):
        raise ValueError(f"cap_factor must be a finite number > 0, got {cap_factor!r}")
    if gamma is not None:
        if isinstance(gamma, bool) or not isinstance(gamma, Real) \
                or not (gamma > 0 and math.isfinite(gamma)):
            raise ValueError(f"gamma must be a finite number > 0, got {gamma!r}")
        if backoff != 0.01:
            raise ValueError(f"backoff={backoff!r} does not apply with a target gamma (the "
                             f"controller is designed at gamma={gamma!r} directly)")
    formulation_option = formulation
    if min_gamma not in ("auto", "lmi", "riccati"):
        raise ValueError(f"min_gamma must be 'auto', 'lmi' or 'riccati', got {min_gamma!r}")
    formulation = _choose_formulation(formulation, region)
    if formulation_option == "projected" and gamma is None and backoff == 0:
        raise ValueError("formulation='projected' has no controller variables: it needs "
                         "backoff > 0 (the controller comes from the back-off re-solve)")

    sc = compute_scaling(data) if scale else Scaling(np.ones(data.n), np.ones(data.nu), np.ones(data.ny))
    ds = apply_scaling(data, sc)
    d0 = ds.replace(D22=np.zeros_like(ds.D22))
    # (pole regions are invariant under the diagonal state scaling)
    check_region_fixed_modes(d0, region)

    solves = []
    # the large-plant auto route: the coupling margin to ~1 % (see AUTO_MARGIN_GAP_SETTINGS)
    margin_settings = {**AUTO_MARGIN_GAP_SETTINGS, **settings} if route.free_first else settings

    def margin_solve(level, cap, fallback: bool, route: LmiRoute = route):
        """Margin solve, checked on the reconstructed closed loop: if it is
        unstable or its norm exceeds the level by more than 1e-4 (possible at
        the relaxed tolerances on ill-conditioned problems: measured LMI
        violation +6.6e-5, norm 1.03e-3 above the level), re-solve once with
        the LMI <= -10 * max(violation, 1e-9 level). If that is infeasible:
        keep the first solution when ``fallback`` (the certificate decides),
        else raise InfeasibleError."""
        sol = solve_max_margin(d0, level, cap, region=region, formulation=formulation,
                               settings=margin_settings, route=route)
        if _loop_meets_level(d0, sol, level):
            return sol
        solves.append(sol.stats)
        try:
            return solve_max_margin(d0, level, cap, region=region, formulation=formulation,
                                    settings=margin_settings,
                                    strictness=10 * max(sol.lmi_max_eig, 1e-9 * level),
                                    route=route)
        except InfeasibleError as exc:
            if fallback:
                return sol
            raise InfeasibleError(
                f"the margin solve at gamma={level:.6g} gives a closed loop above that level "
                f"(LMI violated by {sol.lmi_max_eig:.3g}) and the strict re-solve is "
                f"infeasible: {exc}") from exc

    balancing = None
    riccati = None
    final_cap = None        # cap of the margin solve K comes from (None: no margin solve)
    min_norm_note = _min_norm_applies(reconstruction, gamma, backoff, region)
    # the margin solve's back-off: half of it with "min_norm" (the controller takes the rest)
    margin_backoff = backoff * MIN_NORM_MARGIN_SHARE if min_norm_note is None else backoff
    tiny = False
    if gamma is None and min_gamma != "lmi":
        riccati = _riccati_margin(d0, margin_backoff, cap_factor, region, formulation_option,
                                  margin_solve, forced=min_gamma == "riccati")
    if riccati is not None:
        gamma_opt, level, sol, ric_stats, final_cap = riccati
        solves += [ric_stats, sol.stats]
    elif gamma is None:
        min_formulation = _min_gamma_formulation(formulation_option, region,
                                                 need_controller=backoff == 0)
        try:
            opt = solve_min_gamma(d0, region=region, settings=settings, warn_inaccurate=False,
                                  formulation=min_formulation, route=route)
        except SolverTimeLimitError:
            raise
        except NumericalError as exc:
            # Measured (quarter car, ISO Wk weight x3, cond(X) ~ 1e8): Clarabel fails
            # outright with its default static regularization (1e-8) and ends
            # "inaccurate" with 1e-7; that rough solution is enough to balance from.
            if "static_regularization_constant" in settings:
                raise
            try:
                opt = solve_min_gamma(d0, region=region, warn_inaccurate=False,
                                      settings={**settings, "static_regularization_constant": 1e-7},
                                      formulation=min_formulation, route=route)
            except NumericalError as exc2:
                raise NumericalError(f"{exc}; retried with static_regularization_constant=1e-7: "
                                     f"{exc2}") from exc
        solves.append(opt.stats)
        # The diagonal scaling balances the plant data, not the Lyapunov matrices:
        # measured on quarter-car weights, cond(X), cond(Y) of the first solve are
        # 1e6..6e8; with the ISO Wk weight Clarabel then stops "inaccurate" with
        # gamma_opt 12-60 % above the level the balanced re-solve reaches (and its
        # controller confirms), and the first solution violates the LMI by ~1e-4 in
        # directions no higher level repairs, so the capped margin problem failed at
        # every level of the ladder. In the coordinates where X = Y = diag(sigma)
        # (contragredient balancing of the first solution) cond(X) is 30..1e3 and
        # both solves are accurate. The balanced plant is dense, which costs
        # Clarabel's chordal decomposition (6-axle halves: 2-3x slower solves), so
        # it is used when the first solve is inaccurate, or when the first margin
        # solve fails.
        def rebalance():
            nonlocal d0, opt, balancing, gamma_opt
            rebalanced = _balanced_resolve(d0, opt, region, settings, min_formulation, route)
            if rebalanced is None:
                return False
            d0, opt, balancing = rebalanced
            solves.append(opt.stats)
            gamma_opt = opt.gamma
            return True

        gamma_opt = opt.gamma
        if opt.stats.status != "optimal":
            rebalance()
        if backoff == 0 and opt.stats.status != "optimal":
            warnings.warn(f"minimum-gamma solve: Clarabel returned an inaccurate solution "
                          f"(status {opt.stats.status}); the certificate decides",
                          SynthesisWarning, stacklevel=3)
        if backoff > 0:
            # The margin solve can fail at (1 + backoff) gamma_opt when the
            # minimum-gamma solve was inaccurate (gamma_opt below the true
            # optimum: measured up to ~4 % on ill-conditioned random plants)
            # or when gamma_opt ~ 0 (exact decoupling: the level is below the
            # solver's accuracy and the gamma_opt solution's ||X||, ||Y|| ~ 1e7
            # make a useless cap). After the balanced re-solve (above), the
            # ladder: level (1 + backoff)^(2^k) gamma_opt, k = 0..3; for
            # gamma_opt ~ 0 the level is floored at 1e-4 of the open-loop size of
            # w -> z, with caps 1e3, 1e6 (x cap_factor) and that of the gamma_opt
            # solution, then at 10x and 100x the floor, last at the floor with cap
            # 1e9 (x cap_factor): the 16-state badly scaled plant of the random family
            # (exact decoupling, gamma_opt ~ 4e-7; its unscaled twin solves at the first
            # rung) failed every other rung -- infeasible up to cap 1e6, an inaccurate
            # solve at 1e6, the iteration limit at the gamma_opt solution's 2.2e9 -- and
            # solves there (certified 2.8e-5, ||K|| 50). Last, so that no plant solved
            # by an earlier rung changes its controller.
            def make_ladder():
                floor = _LEVEL_FLOOR * _open_loop_size(d0)
                tiny = (1.0 + margin_backoff) * gamma_opt < floor
                cap = cap_factor * max(np.linalg.norm(opt.X, 2), np.linalg.norm(opt.Y, 2), 1.0)
                if tiny:
                    return tiny, [(floor, cap_factor * 1e3), (floor, cap_factor * 1e6), (floor, cap),
                                  (10 * floor, cap_factor * 1e3), (100 * floor, cap_factor * 1e3),
                                  (floor, cap_factor * 1e9)]
                rungs = 4 if min_norm_note is not None else _ladder_rungs(margin_backoff)
                return tiny, [((1.0 + margin_backoff) ** (2 ** k) * gamma_opt, cap) for k in range(rungs)]

            tiny, ladder = make_ladder()
            tried = []
            sol, last_error, k = None, None, 0
            while k < len(ladder):
                level, cap = ladder[k]
                try:
                    sol = margin_solve(level, cap, fallback=False)
                    final_cap = cap
                    break
                except SolverTimeLimitError:
                    raise
                except (InfeasibleError, NumericalError) as exc:
                    tried.append(f"gamma={level:.6g}, cap {cap:.3g}: {exc}")
                    last_error = exc
                if balancing is None and k == 0 and rebalance():
                    tried.append(f"re-solved the minimum-gamma problem in balanced coordinates: "
                                 f"gamma_opt = {gamma_opt:.6g} (status {opt.stats.status})")
                    tiny, ladder = make_ladder()
                    continue
                k += 1
            if sol is None:
                raise type(last_error)(
                    f"back-off failed after gamma_opt = {gamma_opt:.6g} (status "
                    f"{opt.stats.status}); tried " + "; ".join(tried)) from last_error
            if tiny:
                warnings.warn(
                    f"gamma_opt = {gamma_opt:.3g} is ~0 (the disturbance can be decoupled "
                    f"exactly); the controller is designed at gamma = {level:.3g} (>= 1e-4 of "
                    f"the open-loop size of w -> z), the smallest level the solver resolves",
                    SynthesisWarning, stacklevel=3)
            elif k > 0:
                warnings.warn(
                    f"the back-off level had to be raised to gamma = {level:.6g} = "
                    f"{level / gamma_opt:.4f} gamma_opt: gamma_opt = {gamma_opt:.6g} (status "
                    f"{opt.stats.status}) is likely below the true optimum",
                    SynthesisWarning, stacklevel=3)
            solves.append(sol.stats)
        else:
            level, sol = gamma_opt, opt
    else:
        gamma_opt = None
        level = float(gamma)
        cap = cap_factor * 1e3
        try:
            sol = margin_solve(level, cap, fallback=True)
            final_cap = cap
        except (InfeasibleError, NumericalError) as exc:
            # Find out why: below the optimum, or only the cap too small? Clarabel
            # often stalls ("failed", a NumericalError) rather than certifying
            # infeasibility when the target is below gamma_opt, so both go here.
            try:
                opt = solve_min_gamma(d0, region=region, settings=settings,
                                      warn_inaccurate=False,
                                      formulation=_min_gamma_formulation(
                                          formulation_option, region, need_controller=False),
                                      route=route)
            except (InfeasibleError, NumericalError) as exc2:
                raise InfeasibleError(f"target gamma={level:.6g} is not achievable: {exc}; the "
                                      f"minimum-gamma problem failed too: {exc2}") from exc
            solves.append(opt.stats)
            size_opt = max(np.linalg.norm(opt.X, 2), np.linalg.norm(opt.Y, 2))
            if opt.gamma >= level:
                raise InfeasibleError(
                    f"target gamma={level:.6g} is not achievable: the minimum achievable level "
                    f"is gamma_opt = {opt.gamma:.6g} (tried the coupling-margin LMI at the "
                    f"target: {exc})") from exc
            cap2 = cap_factor * max(size_opt, 1e3)
            try:
                sol = margin_solve(level, cap2, fallback=True)
                final_cap = cap2
            except InfeasibleError as exc3:
                raise InfeasibleError(
                    f"target gamma={level:.6g} is above gamma_opt = {opt.gamma:.6g} but not "
                    f"reached within ||X||, ||Y|| <= {cap2:.3g} (the gamma_opt solution has "
                    f"||X||, ||Y|| up to {size_opt:.3g}); raise cap_factor: {exc3}") from exc3
        solves.append(sol.stats)

    K, cond = finish_controller(d0, ds, sc, sol)
    dk_zero = isinstance(sol.Dhat, np.ndarray) and _dhat_zero(d0, route)
    tried = []
    free_first = route.free_first
    if final_cap is not None and unstable_poles(K) and (dk_zero or stable_controller or free_first):
        K, cond, sol, level, dk_zero = _stabilize(
            d0, ds, sc, K, cond, sol, level, gamma_opt, backoff, final_cap, dk_zero,
            margin_solve, solves, tried, ladder=stable_controller and gamma is None,
            retry_zero=free_first, route=route)
    if min_norm_note is None and tiny:
        min_norm_note = "gamma_opt ~ 0: the level is floored, no room between the two levels"
    used = "central"
    if min_norm_note is None:
        # the controller's level: the margin level raised by the same ratio as on the first rung
        k_level = level * (1.0 + backoff) / (1.0 + margin_backoff)
        # Dk free even after a Dk = 0 margin solve: near gamma_opt the degenerate directions of
        # X - Y^-1 act as a static gain, which a strictly proper K can only mimic by a fast pole
        # (measured, 4-state regular plant of the random family at 0.2 %: ||K|| 3.7e3, fastest pole
        # 952x the plant's with Dk = 0; 47.7 and 2.0x with Dk free)
        found, stats, min_norm_note = _min_norm_step(d0, ds, sc, sol, k_level, settings,
                                                     unstable_poles(K))
        solves += stats
        if found is not None:
            K, cond = found
            level, used, dk_zero = k_level, "min_norm", False
    if stable_controller and unstable_poles(K):
        p = np.linalg.eigvals(K.A)
        raise UnstableControllerError(
            f"stable_controller=True: every controller found is unstable (the last has "
            f"{unstable_poles(K)} poles in the right half plane, largest real part "
            f"{p.real.max():.4g} 1/s); tried " + ("; ".join(tried) or "nothing else (no "
            f"margin solve: backoff=0)") + ". A plant whose control-to-measurement map violates "
            f"the parity interlacing property (an odd number of real poles between two real "
            f"right-half-plane zeros, infinity included) has no stable stabilizing controller "
            f"at all (Youla, Bongiorno & Lu 1974)")
    return LmiDesign(K=K, gamma=float(level), gamma_opt=gamma_opt, solution=sol,
                     solves=tuple(solves), conditioning=cond, scaling=sc,
                     formulation=formulation, balancing=balancing,
                     feedthrough="zero" if dk_zero else "free", stabilization=tuple(tried),
                     reconstruction=used, reconstruction_note=min_norm_note or "",
                     gamma_opt_method="riccati" if riccati is not None else
                     ("lmi" if gamma_opt is not None else None))


#: With ``reconstruction="min_norm"``: the margin solve's back-off as a share of ``backoff``.
MIN_NORM_MARGIN_SHARE = 0.5

#: Ways K comes from (X, Y) (see `solve_lmi`'s ``reconstruction``).
RECONSTRUCTIONS = ("central", "min_norm")


def _ladder_rungs(margin_backoff: float) -> int:
    """Rungs ``k = 0..`` of the "min_norm" back-off ladder ``(1 + b)^(2^k)``: 4 (k = 0..3) as
    for "central", more while the top rung stays below ``1.01^8`` (the reach of the 1 %
    ladder: the 0.1 % margin back-off of "min_norm" would otherwise stop at 1.008)."""
    rungs = 4
    while margin_backoff > 0 and (1.0 + margin_backoff) ** (2 ** (rungs - 1)) < 1.01 ** 8 and rungs < 12:
        rungs += 1
    return rungs


def _min_norm_applies(reconstruction: str, gamma, backoff: float, region) -> str | None:
    """None if ``reconstruction="min_norm"`` applies, else why not ("" for "central")."""
    if reconstruction == "central":
        return ""
    if gamma is not None:
        return "a target gamma: the controller is designed at the target directly"
    if not backoff > 0:
        return "backoff=0 takes the controller of the minimum-gamma solve"
    if region is not None:
        return "a pole region is imposed by the margin solve only"
    return None


def _min_norm_step(d0: PlantPartition, ds: PlantPartition, sc: Scaling, sol: LmiSolution,
                   level: float, settings: dict, central_unstable: int):
    """``(found, stats, note)``: the smallest controller (Dk free) at ``level`` for the pair of
    ``sol`` (`synthesis.min_norm`) as ``found = (K, cond)``, or ``found = None`` and the reason; ``stats``
    lists the solves. A controller with more unstable poles than the central one (which
    `solve_lmi` may already have re-solved for) is tried again with ``Ak + Ak' <= 0``."""
    from .min_norm import min_norm_controller

    def attempt(stable: bool):
        try:
            matrices, stats = min_norm_controller(d0, sol.X, sol.Y, level, stable=stable,
                                                  settings=settings)
        except SolverTimeLimitError:
            raise
        except (InfeasibleError, NumericalError) as exc:
            return None, None, f"the smallest-controller solve failed ({exc})"
        if not _controller_meets_level(d0, matrices, level):
            return None, stats, f"the smallest controller's loop is unstable or above gamma={level:.6g}"
        try:
            K, cond = finish_controller(d0, ds, sc, sol, matrices, balance=True)
        except NumericalError as exc:
            return None, stats, str(exc)
        if unstable_poles(K) > central_unstable:
            return None, stats, (f"the smallest controller has {unstable_poles(K)} unstable "
                                 f"poles, the central one {central_unstable}")
        return (K, cond), stats, None

    found, stats, why = attempt(stable=False)
    all_stats = [stats] if stats is not None else []
    if found is None and why.startswith("the smallest controller has"):
        # measured, 8-state unstable plant of the random family: 4 unstable poles
        found, stats, why_stable = attempt(stable=True)
        all_stats += [stats] if stats is not None else []
        if found is None:
            why = f"{why}; with Ak + Ak' <= 0: {why_stable}"
    return found, all_stats, None if found is not None else f"{why}; central controller kept"


def _stabilize(d0: PlantPartition, ds: PlantPartition, sc: Scaling, K, cond, sol, level,
               gamma_opt, backoff, cap, dk_zero, margin_solve, solves: list, tried: list,
               ladder: bool, retry_zero: bool = False, route: LmiRoute = _DEFAULT_ROUTE):
    """Re-solves for a stable controller after the margin solve gave an unstable K.

    Why K comes out unstable (measured on the shipped 6-axle weights, both halves,
    on the Riccati and on the LMI route alike): the margin solve picks, among the many
    controllers that reach the level, the one whose Lyapunov pair has the largest
    coupling margin, and nothing in the LMI asks for a stable K. With ``Dk = 0`` that
    controller has 4 (heave-pitch half) and 13 (roll-warp half) unstable poles; with
    ``Dk`` free none (its large static gain does what the strictly proper K does with
    unstable dynamics). Not a reconstruction artefact: every factorization ``N M' = I -
    XY`` gives the same transfer function. A stable strictly proper K exists at the same
    level (the Glover-Doyle central controller of the halves is stable), but not at the
    max-margin point, and the margin of the bounded-real LMI left there is too small
    (a shift of the controller's poles by more than 2e-3 1/s leaves it) to move the poles
    of this K into the left half plane.

    Attempts, in order: the other feedthrough at the same level (always, when D11 = 0 and
    Dk was 0, and with ``retry_zero``: the auto route solved a large plant with Dk free
    first); with ``ladder`` (``stable_controller=True``) also the other feedthrough when
    Dk was free and D11 = 0, then levels ``(1 + backoff)^2`` and ``(1 + backoff)^4``
    ``gamma_opt`` with Dk free and, when D11 = 0, Dk = 0. The first stable controller
    ends the search; otherwise the one with the fewest unstable poles is kept.

    Returns ``(K, cond, sol, level, dk_zero)``; appends each solve's stats to ``solves``
    and a line per attempt to ``tried``.
    """
    can_zero = not np.any(d0.D11) and DHAT_ZERO_WHEN_D11_ZERO
    attempts = []
    if dk_zero:
        attempts.append((level, False))
    elif (ladder or retry_zero) and can_zero:
        attempts.append((level, True))
    if ladder and gamma_opt is not None and backoff > 0:
        for k in (1, 2):
            raised = (1.0 + backoff) ** (2 ** k) * gamma_opt
            attempts += [(raised, False)] + ([(raised, True)] if can_zero else [])
    best = (unstable_poles(K), K, cond, sol, level, dk_zero)
    tried.append(f"gamma={level:.6g}, Dk {'0' if dk_zero else 'free'}: {best[0]} unstable "
                 f"pole(s)")
    for lvl, zero in attempts:
        try:
            sol2 = margin_solve(lvl, cap, fallback=False,
                                route=route.with_feedthrough("auto" if zero else "free"))
        except SolverTimeLimitError:
            raise
        except (InfeasibleError, NumericalError) as exc:
            tried.append(f"gamma={lvl:.6g}, Dk {'0' if zero else 'free'}: {str(exc)[:160]}")
            continue
        solves.append(sol2.stats)
        try:
            K2, cond2 = finish_controller(d0, ds, sc, sol2)
        except NumericalError as exc:
            tried.append(f"gamma={lvl:.6g}, Dk {'0' if zero else 'free'}: {exc}")
            continue
        count = unstable_poles(K2)
        tried.append(f"gamma={lvl:.6g}, Dk {'0' if zero else 'free'}: {count} unstable pole(s)")
        if count < best[0]:
            best = (count, K2, cond2, sol2, lvl, zero)
        if count == 0:
            break
    if best[4] != level and best[0] == 0:
        warnings.warn(f"stable_controller: the first stable controller was found at the raised "
                      f"level gamma = {best[4]:.6g} = {best[4] / gamma_opt:.4f} gamma_opt (tried: "
                      f"{'; '.join(tried)})", SynthesisWarning, stacklevel=4)
    return best[1], best[2], best[3], best[4], best[5]


#: Cap of the margin solve after a Riccati gamma_opt, relative to the smallest
#: ``max(||X||, ||Y||)`` of any LMI-feasible pair at the optimum
#: (`synthesis.gamma_iteration.RiccatiTest.lmi_size`; the "lmi" route's cap is the size
#: of its minimum-gamma solution, 2.3-2.7x that bound on the quarter car and the 6-axle
#: halves). Chosen against the "lmi" route's controllers on the shipped designs
#: (quarter_car, _tuned, _tuned_direct, six_axle): smaller factors lower mu and raise the
#: fastest controller pole of quarter_car_tuned_direct (2.5x: 640 rad/s against 144),
#: larger ones raise the 6-axle's ||K|| and fastest pole (4x: 4.7e4 and 272 rad/s
#: against 2.8e4 and 196); at 3.2x the fastest poles are 174-267 rad/s (the "lmi"
#: route: 144-234) and ||K|| within 0.97-1.16x of the "lmi" route's.
RICCATI_CAP_FACTOR = 3.2


def _riccati_margin(d0: PlantPartition, backoff: float, cap_factor: float, region,
                    formulation: str, margin_solve, forced: bool):
    """``(gamma_opt, level, solution, stats)`` of the Riccati route (see `solve_lmi`'s
    ``min_gamma``), or None where it does not apply or its margin solve fails
    (``forced``: raise instead)."""
    from .gamma_iteration import riccati_applicable, riccati_gamma_opt, riccati_test

    why = None
    if region is not None:
        why = "a pole region needs the LMI route"
    elif formulation not in ("auto", "reduced"):
        why = f"formulation={formulation!r} needs the LMI route"
    elif not backoff > 0:
        why = "backoff=0 takes the controller of the minimum-gamma LMI solve"
    elif not riccati_applicable(d0):
        why = "the plant is not regular with D11 = 0"
    if why is not None:
        if forced:
            raise ValueError(f"min_gamma='riccati' does not apply: {why}")
        return None
    t0 = time.perf_counter()
    iteration = riccati_gamma_opt(d0, start=_open_loop_size(d0))
    if iteration is None:
        if forced:
            raise NumericalError("min_gamma='riccati': the Riccati gamma iteration found no "
                                 "feasible level")
        return None
    level = (1.0 + backoff) * iteration.gamma
    # the size a pair needs at the optimum itself (the cap of the "lmi" route is the size of
    # the minimum-gamma solution), or at the level if that is larger
    size = max(iteration.best.lmi_size(), riccati_test(d0, level).lmi_size())
    elapsed = time.perf_counter() - t0
    stats = SolveStats(stage="min_gamma", formulation="riccati", solver="riccati", status="optimal",
                       build_time=0.0, compile_time=0.0, solve_time=elapsed, wall_time=elapsed,
                       iterations=0, n_variables=0, psd_sizes=())
    if not math.isfinite(size):
        if forced:
            raise NumericalError(f"min_gamma='riccati': no Riccati solution at the back-off "
                                 f"level {level:.6g}")
        return None
    # size is a lower bound of what a feasible pair needs, not an estimate: a plant may
    # need 50x more (a random 4-state plant: lower bound 2.1, the minimum-gamma LMI
    # solution 426), so the cap rises by 8x twice before the LMI route takes over
    sol, error = None, None
    for k in range(3):
        cap = cap_factor * RICCATI_CAP_FACTOR * 8.0 ** k * max(size, 1.0)
        try:
            sol = margin_solve(level, cap, fallback=False)
            break
        except SolverTimeLimitError:
            raise
        except (InfeasibleError, NumericalError) as exc:
            error = exc
    if sol is None:
        if forced:
            raise error
        return None
    return iteration.gamma, level, sol, stats, cap


def _balanced_resolve(d: PlantPartition, opt: LmiSolution, region, settings: dict,
                      formulation: str, route: LmiRoute | None = None):
    """Minimum-gamma re-solve in the balanced coordinates of ``opt`` (see
    `balance_coupling`) when cond(X) or cond(Y) exceeds `_BALANCE_COND`.

    Returns ``(d_b, opt_b, T)`` or None (well conditioned already, balancing
    impossible, or the re-solve failed or came out higher than ``opt``: the
    first solve is kept).
    """
    cond = max(np.linalg.cond(opt.X), np.linalg.cond(opt.Y))
    if not cond > _BALANCE_COND:
        return None
    try:
        T, T_inv, _ = balance_coupling(opt.X, opt.Y)
        db = transform_states(d, T, T_inv)
        opt_b = solve_min_gamma(db, region=region, settings=settings, warn_inaccurate=False,
                                formulation=formulation, route=route)
    except SolverTimeLimitError:
        raise
    except (InfeasibleError, NumericalError):
        return None
    if not opt_b.gamma <= opt.gamma * (1 + 1e-3) + 1e-12:
        return None
    return db, opt_b, T
