"""Discrete-time H-infinity synthesis by LMI at a sample rate: `dhinfsyn`.

For a discrete generalized plant (x[k+1] = A x + B1 w + B2 u, ...; e.g. the
zero-order-hold discretization of the continuous one at the ECU rate, which is
exact at the sampling instants for a controller that holds its output), the
discrete bounded-real lemma ``||T||_inf < gamma`` iff some ``P > 0`` has

    [[P^-1, A, B, 0], [A', P, 0, C'], [B', 0, gamma I, D'], [0, C, D, gamma I]] > 0

becomes, with the change of variables of `synthesis.lmi` (Scherer, Gahinet &
Chilali 1997; the discrete case in Gahinet & Apkarian 1994, §5), the LMI

    [[PP, AA, BB, 0], [AA', PP, 0, CC'], [BB', 0, gamma I, DD'], [0, CC, DD, gamma I]] > 0

in (X, Y, Ahat, Bhat, Chat, Dhat, gamma), ``PP = [[Y, I], [I, X]]`` and AA, BB,
CC, DD as in `synthesis.mixed`; the controller is reconstructed by the same
formulas (`synthesis.lmi.reconstruct_controller`). Stages as in
`synthesis.lmi.solve_lmi`: minimize gamma, then at ``(1 + backoff) gamma_opt``
maximize the coupling margin under a cap on ``||X||, ||Y||``.

Certificate (`certify_discrete`), independent of the LMI: the loop is stable
(``|eig| < 1``) and its norm, by slycot AB13DD in discrete time, and again via
the bilinear map ``z = (1 + s) / (1 - s)`` (which preserves the H-infinity
norm exactly) by the continuous certificate (AB13DD and the own Hamiltonian
bisection), is at most ``gamma (1 + tol)``.
"""

from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass

import control
import cvxpy as cp
import numpy as np

from .certificate import Certificate, certify_closed_loop, single_blas_thread
from .checks import CertificationError, InfeasibleError, NumericalError, PlantPartition, partition_plant
from .lmi import (_RELAXED_SETTINGS, LmiSolution, _raise_for_status, _solve, _Vars, apply_scaling,
                  clarabel_settings, compute_scaling, finish_controller)

__all__ = ["DiscreteCertificate", "DiscreteHinfResult", "SAMPLINGS", "certify_discrete", "dhinfsyn",
           "sample_generalized_plant", "tustin_inverse"]

#: Ways `sample_generalized_plant` turns the continuous performance output into a discrete one.
SAMPLINGS = ("energy", "zoh")


@dataclass(frozen=True)
class DiscreteCertificate:
    """Certificate of a discrete-time closed loop.

    Attributes
    ----------
    certified : bool
    gamma, tol, threshold : float
    stable : bool
        ``max |eig| < 1``.
    spectral_radius : float
    norm : float
        AB13DD in discrete time (``inf`` if unstable).
    continuous : Certificate or None
        The continuous certificate of the bilinear-mapped loop (same norm exactly).
    reasons : tuple of str
    """

    certified: bool
    gamma: float
    tol: float
    threshold: float
    stable: bool
    spectral_radius: float
    norm: float
    continuous: Certificate | None
    reasons: tuple

    def summary(self) -> str:
        verdict = "certified" if self.certified else "NOT certified"
        other = "n/a" if self.continuous is None else f"{self.continuous.norm_hamiltonian:.6g}"
        text = (f"{verdict} at gamma={self.gamma:.6g} (threshold {self.threshold:.6g}): spectral radius "
                f"{self.spectral_radius:.6g}, ||T||inf AB13DD (discrete) = {self.norm:.6g}, "
                f"bilinear-mapped Hamiltonian = {other}")
        return text + ("; " + "; ".join(self.reasons) if self.reasons else "")


def sample_generalized_plant(P: control.StateSpace, Ts: float, nmeas: int, ncon: int, *,
                             performance: str = "energy", rtol: float = 1e-6) -> control.StateSpace:
    """Discrete generalized plant of a continuous one at the sample time ``Ts`` for held inputs.

    The state and the measurements are sampled exactly for inputs ``v = [w; u]`` held over
    each period (zero-order hold: ``x[k+1] = Phi x[k] + Gamma v[k]``, ``y[k] = C2 x[k] + D2 v[k]``,
    read at the sampling instant as the harness's ECU does). The performance output is either

    ``"energy"`` (default)
        ``z_d[k] = L [x[k]; v[k]]`` with ``L' L = (1/Ts) int_0^Ts Psi(t)' [C1 D1]' [C1 D1] Psi(t) dt``,
        ``Psi(t)`` the map from ``(x[k], v[k])`` to ``(x(kTs + t), v[k])``: the energy of the
        continuous z over the whole period (Van Loan's matrix exponential), so that
        ``||z_d||^2 = ||z||^2_L2 / Ts`` and the discrete H-infinity norm is the continuous
        L2 gain for held inputs. ``z_d`` has ``rank(L' L)`` entries (up to ``n + nw + nu``), a
        basis of the weighted outputs, not the outputs themselves.
    ``"zoh"``
        ``z[k] = C1 x[k] + D1 v[k]``, the instantaneous value at the sampling instant
        (``control.c2d(P, Ts, "zoh")``). It misweights a weight much faster than the period: a
        held step of u moves the output of a first-order force weight ``W(s)`` at once by its
        high-frequency gain, and the sample counts that spike (over in ``1 / pole`` seconds)
        as if it lasted the whole period (`experiments.discrete_comparison`).

    Parameters
    ----------
    P : control.StateSpace
        Continuous generalized plant, partition of `synthesis.hinfsyn`.
    Ts : float
        [s] sample time.
    nmeas, ncon : int
    performance : {"energy", "zoh"}
    rtol : float
        Directions of the energy matrix (after scaling it to a unit diagonal) whose eigenvalue
        is below ``rtol`` times the largest are dropped: each keeps ``n + nw + nu`` rows at most,
        of which the last few carry round-off or < 1e-6 of the energy. Measured on the quarter
        car: with 1e-9 the LMI failed in Clarabel at 200 Hz (9 rows), with 1e-6 (8 rows) it
        solves at 1 kHz and 200 Hz.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = Ts``), inputs as P's, outputs ``z_d`` then P's measurements.
    """
    if not isinstance(P, control.StateSpace) or P.dt not in (0, None):
        raise ValueError("P must be a continuous-time control.StateSpace")
    if isinstance(Ts, bool) or not isinstance(Ts, (int, float)) or not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts must be a positive sample time [s], got {Ts!r}")
    if performance not in SAMPLINGS:
        raise ValueError(f"performance must be one of {', '.join(SAMPLINGS)}, got {performance!r}")
    d = partition_plant(P, nmeas, ncon)
    Pz = control.c2d(P, float(Ts), "zoh")
    if performance == "zoh":
        return control.ss(Pz.A, Pz.B, Pz.C, Pz.D, float(Ts), inputs=list(P.input_labels),
                          outputs=list(P.output_labels))
    n, m = d.n, d.nw + d.nu
    A = np.asarray(P.A, dtype=float)
    B = np.asarray(P.B, dtype=float)
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    CD = np.hstack([d.C1, d.D11, d.D12])                      # z = CD [x; v]
    G = CD.T @ CD
    Q = _gramian_integral(F, G, float(Ts)) / float(Ts)
    L = _energy_factor(Q, rtol)
    nzd = L.shape[0]
    Cd = np.vstack([L[:, :n], np.asarray(Pz.C)[-nmeas:]])
    Dd = np.vstack([L[:, n:], np.asarray(Pz.D)[-nmeas:]])
    return control.ss(Pz.A, Pz.B, Cd, Dd, float(Ts), inputs=list(P.input_labels),
                      outputs=[f"z_energy_{i}" for i in range(nzd)] + list(P.output_labels[-nmeas:]))


def _gramian_integral(F: np.ndarray, G: np.ndarray, T: float) -> np.ndarray:
    """``int_0^T expm(F' t) G expm(F t) dt`` (G symmetric).

    Van Loan (1978): ``expm([[-F', G], [0, F]] h) = [[., E12], [0, E22]]`` gives the integral over
    ``h`` as ``E22' E12``, on a step ``h = T / 2^j`` with ``||F|| h <= 1/2``; then doubled j times,
    ``Q(2h) = Q(h) + expm(F h)' Q(h) expm(F h)``. On the whole period at once the ``-F'`` block
    grows like ``exp(|eig| T)`` (a force-weight pole at -6538 rad/s over 5 ms: e^32.7) and the
    product loses every digit (measured: a DC gain 1.5x the weight's).
    """
    import scipy.linalg as sla

    k = F.shape[0]
    norm = float(np.linalg.norm(F, 1))
    j = max(0, int(math.ceil(math.log2(max(norm * T / 0.5, 1.0)))))
    h = T / 2 ** j
    M = np.zeros((2 * k, 2 * k))
    M[:k, :k], M[:k, k:], M[k:, k:] = -F.T, G, F
    E = sla.expm(M * h)
    Phi = E[k:, k:]
    Q = Phi.T @ E[:k, k:]
    Q = 0.5 * (Q + Q.T)
    for _ in range(j):
        Q = Q + Phi.T @ Q @ Phi
        Q = 0.5 * (Q + Q.T)
        Phi = Phi @ Phi
    return Q


def _energy_factor(Q: np.ndarray, rtol: float) -> np.ndarray:
    """``L`` with ``L' L = Q`` (PSD), largest rows first. The rank is decided on the unit-diagonal
    ``S Q S`` (``S = diag(Q)^-1/2``, zero for entries of inputs that never reach z, e.g. sensor
    noises): eigenvalues above ``rtol`` times the largest are kept. Deciding it on Q itself
    dropped the force weight's direction at 200 Hz (state and force units differ by 1e10 in
    Q); a triangular (Cholesky) factor, which would keep a row that weighs u alone, was
    measured to make Clarabel fail on the quarter car at 200 Hz."""
    diag = np.diag(Q).copy()
    s = np.zeros_like(diag)
    s[diag > 0] = 1.0 / np.sqrt(diag[diag > 0])
    lam, V = np.linalg.eigh(s[:, None] * Q * s[None, :])
    keep = lam > rtol * max(lam.max(initial=0.0), 0.0)
    inv = np.where(s > 0, np.sqrt(np.maximum(diag, 0.0)), 0.0)
    return (np.sqrt(lam[keep])[:, None] * V[:, keep].T * inv[None, :])[::-1]


def _bilinear_to_continuous(A, B, C, D):
    """Continuous system with the same H-infinity norm: z = (1 + s) / (1 - s)."""
    n = A.shape[0]
    E = A + np.eye(n)
    EiB = np.linalg.solve(E, B)
    Ac = np.linalg.solve(E, A - np.eye(n))
    Cc = math.sqrt(2.0) * np.linalg.solve(E.T, C.T).T
    return control.ss(Ac, math.sqrt(2.0) * EiB, Cc, D - C @ EiB)


@single_blas_thread
def certify_discrete(CL, gamma: float, tol: float = 1e-3) -> DiscreteCertificate:
    """Certify a discrete-time closed loop ``CL`` (``dt > 0``) at ``gamma`` (see the module docstring)."""
    if not (isinstance(CL, control.StateSpace) and CL.dt not in (0, None, True)):
        raise ValueError("CL must be a discrete-time control.StateSpace with a sample time dt > 0")
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating)) \
            or not (gamma > 0 and math.isfinite(gamma)):
        raise ValueError(f"gamma must be a finite number > 0, got {gamma!r}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (CL.A, CL.B, CL.C, CL.D))
    threshold = float(gamma) * (1.0 + tol)
    rho = float(np.abs(np.linalg.eigvals(A)).max()) if A.size else 0.0
    if not rho < 1.0:
        return DiscreteCertificate(False, float(gamma), float(tol), threshold, False, rho, math.inf, None,
                                   (f"closed loop unstable: spectral radius {rho:.6g} >= 1",))
    norm = float(control.linfnorm(CL, tol=1e-10)[0])
    cont = certify_closed_loop(_bilinear_to_continuous(A, B, C, D), gamma, tol)
    reasons = []
    if norm > threshold:
        reasons.append(f"AB13DD (discrete) norm {norm:.6g} > {threshold:.6g}")
    if not cont.certified:
        reasons.append(f"bilinear-mapped loop: {cont.summary()}")
    if abs(norm - cont.norm_hamiltonian) > max(tol, 1e-6) * max(norm, cont.norm_hamiltonian) + 1e-12:
        reasons.append(f"discrete AB13DD {norm:.8g} and the mapped Hamiltonian norm "
                       f"{cont.norm_hamiltonian:.8g} disagree")
    return DiscreteCertificate(not reasons, float(gamma), float(tol), threshold, True, rho, norm, cont,
                               tuple(reasons))


@dataclass(frozen=True)
class DiscreteHinfResult:
    """Certified discrete-time H-infinity controller (`dhinfsyn`).

    Attributes
    ----------
    K : control.StateSpace
        Discrete controller (``dt`` of P), ``u[k] = K y[k]``.
    gamma, gamma_opt : float
        Certified level ``(1 + backoff) gamma_opt`` and the LMI minimum.
    closed_loop : control.StateSpace
    certified_norm : float
    certificate : DiscreteCertificate
    dt : float
        [s] sample time.
    solve_time, wall_time : float
    solves : tuple
    options : mapping
    """

    K: control.StateSpace
    gamma: float
    gamma_opt: float
    closed_loop: control.StateSpace
    certified_norm: float
    certificate: DiscreteCertificate
    dt: float
    solve_time: float
    wall_time: float
    solves: tuple
    options: types.MappingProxyType


def _constraints(d: PlantPartition, v: _Vars, gamma, strictness: float = 0.0):
    n, nw, nz = d.n, d.nw, d.nz
    X, Y, Ah, Bh, Ch, Dh = v.X, v.Y, v.Ahat, v.Bhat, v.Chat, v.Dhat
    A, B1, B2, C1, C2 = d.A, d.B1, d.B2, d.C1, d.C2
    I = np.eye(n)
    Z = np.zeros
    PP = cp.bmat([[Y, I], [I, X]])
    AA = cp.bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, X @ A + Bh @ C2]])
    BB = cp.vstack([B1 + B2 @ Dh @ d.D21, X @ B1 + Bh @ d.D21])
    CC = cp.hstack([C1 @ Y + d.D12 @ Ch, C1 + d.D12 @ Dh @ C2])
    DD = d.D11 + d.D12 @ Dh @ d.D21
    # lower-block-triangular form (cvxpy constrains the symmetric part; see synthesis.lmi)
    M = cp.bmat([[PP, Z((2 * n, 2 * n)), Z((2 * n, nw)), Z((2 * n, nz))],
                 [2 * AA.T, PP, Z((2 * n, nw)), Z((2 * n, nz))],
                 [2 * BB.T, Z((nw, 2 * n)), gamma * np.eye(nw), Z((nw, nz))],
                 [Z((nz, 2 * n)), 2 * CC, 2 * DD, gamma * np.eye(nz)]])
    v.psd_sizes.append(4 * n + nw + nz)
    return [M >> strictness * np.eye(4 * n + nw + nz)], PP


def _new(d: PlantPartition, gamma) -> _Vars:
    n = d.n
    return _Vars(X=cp.Variable((n, n), symmetric=True), Y=cp.Variable((n, n), symmetric=True),
                 Bhat=cp.Variable((n, d.ny)), Chat=cp.Variable((d.nu, n)), Dhat=cp.Variable((d.nu, d.ny)),
                 Ahat=cp.Variable((n, n)), gamma=gamma)


def _solution(v: _Vars, stats) -> LmiSolution:
    if v.X.value is None:
        raise NumericalError(f"{stats.stage}: solver returned no solution (status {stats.status})")
    X, Y = (0.5 * (M.value + M.value.T) for M in (v.X, v.Y))
    n = X.shape[0]
    mu = float(np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))[0])
    return LmiSolution(X=X, Y=Y, Ahat=v.Ahat.value, Bhat=v.Bhat.value, Chat=v.Chat.value, Dhat=v.Dhat.value,
                       gamma=math.nan, mu=mu, lmi_max_eig=math.nan, stats=stats)


def tustin_inverse(P: control.StateSpace) -> control.StateSpace:
    """The continuous system whose Tustin discretization (``s = (2/dt)(z - 1)/(z + 1)``,
    python-control's ``c2d(..., "tustin")``) is the discrete ``P``; same H-infinity norm
    and the same stability, for every interconnection (an exact change of variable)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    alpha = 2.0 / float(P.dt)
    n = A.shape[0]
    E = A + np.eye(n)
    if np.linalg.cond(E) > 1e12:
        raise ValueError("P has an eigenvalue at z = -1: no Tustin pre-image")
    EiB = np.linalg.solve(E, B)
    Ac = alpha * np.linalg.solve(E, A - np.eye(n))
    Cc = math.sqrt(2 * alpha) * np.linalg.solve(E.T, C.T).T
    Dc = D - C @ EiB
    # entries at round-off level of that product are zeros (a D11 of 1e-18 would cost the
    # D11 = 0 simplifications of synthesis.lmi and measured to make Clarabel fail)
    Dc[np.abs(Dc) <= 1e-13 * (np.abs(D).max(initial=0) + np.abs(C).max(initial=0) * np.abs(EiB).max(initial=0))] = 0
    return control.ss(Ac, math.sqrt(2 * alpha) * EiB, Cc, Dc,
                      inputs=list(P.input_labels), outputs=list(P.output_labels))


@single_blas_thread
def dhinfsyn(P, nmeas: int, ncon: int, *, method: str = "bilinear", tol: float = 1e-3,
             **options) -> DiscreteHinfResult:
    """Discrete-time H-infinity synthesis at the sample time of P, with a discrete certificate.

    Parameters
    ----------
    P : control.StateSpace
        Discrete-time generalized plant (``dt > 0``; e.g. ``control.c2d(P_c, Ts, "zoh")``),
        partition of `synthesis.hinfsyn`.
    nmeas, ncon : int
    method : {"bilinear", "lmi"}
        ``"bilinear"`` (default): the discrete problem mapped exactly to a continuous one
        by the inverse Tustin map at the sample time (`tustin_inverse`: the unit circle
        onto the imaginary axis, norms and stability preserved), solved by
        `synthesis.hinfsyn` (all its options apply), K mapped back by Tustin. ``"lmi"``:
        the discrete bounded-real LMI directly (options ``backoff``, ``cap_factor``,
        ``solver_options``, ``time_limit``); measured to fail in Clarabel on the
        quarter car at 1 kHz (slow poles crowd z = 1), fine on well-scaled plants.
    tol : float
        Relative certificate tolerance.
    """
    t0 = time.perf_counter()
    if not isinstance(P, control.StateSpace) or P.dt in (0, None, True):
        raise ValueError("P must be a discrete-time control.StateSpace with a sample time dt > 0 "
                         "(e.g. control.c2d(P, Ts, 'zoh'))")
    if method == "lmi":
        return _dhinfsyn_lmi(P, nmeas, ncon, tol=tol, **options)
    if method != "bilinear":
        raise ValueError(f"method must be 'bilinear' or 'lmi', got {method!r}")
    from .hinfsyn import hinfsyn

    Pc = tustin_inverse(P)
    try:
        res = hinfsyn(Pc, nmeas, ncon, tol=tol, **options)
    except NumericalError as exc:
        # measured: the quarter car's Tustin pre-image at 1 kHz makes Clarabel fail in the
        # reduced form (and solves in the full one): retry once, saying so if both fail
        if "formulation" in options:
            raise
        try:
            res = hinfsyn(Pc, nmeas, ncon, tol=tol, formulation="full", **options)
        except NumericalError as exc2:
            # measured: the energy-sampled quarter car at 1 kHz (sample_generalized_plant) fails
            # in both forms with Clarabel's default static regularization (1e-8) and solves in
            # the full form on the LMI route with 1e-7
            if "solver_options" in options or "min_gamma" in options:
                raise NumericalError(f"dhinfsyn: {exc}; retried with formulation='full': {exc2}") from exc
            try:
                res = hinfsyn(Pc, nmeas, ncon, tol=tol, formulation="full", min_gamma="lmi",
                              solver_options={"static_regularization_constant": 1e-7}, **options)
            except NumericalError as exc3:
                raise NumericalError(f"dhinfsyn: {exc}; retried with formulation='full': {exc2}; and "
                                     f"with static_regularization_constant=1e-7 on the LMI route: "
                                     f"{exc3}") from exc
    Kd = control.c2d(res.K, float(P.dt), "tustin")
    K = control.ss(Kd.A, Kd.B, Kd.C, Kd.D, float(P.dt), inputs=list(P.output_labels[-nmeas:]),
                   outputs=list(P.input_labels[-ncon:]), name="K")
    CL = P.lft(K, ncon, nmeas)
    cert = certify_discrete(CL, res.gamma, tol)
    if not cert.certified:
        raise CertificationError(f"dhinfsyn: the controller is not certified: {cert.summary()}", cert)
    return DiscreteHinfResult(
        K=K, gamma=res.gamma, gamma_opt=res.gamma_opt, closed_loop=CL, certified_norm=cert.norm,
        certificate=cert, dt=float(P.dt), solve_time=res.solve_time, wall_time=time.perf_counter() - t0,
        solves=res.solves, options=types.MappingProxyType(dict(res.options, method="bilinear")))


def _dhinfsyn_lmi(P, nmeas: int, ncon: int, *, backoff: float = 0.01, cap_factor: float = 1.0,
                  tol: float = 1e-3, solver_options=None, time_limit=None) -> DiscreteHinfResult:
    """Discrete-time H-infinity synthesis by the discrete bounded-real LMI (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Discrete-time generalized plant (``dt > 0``; e.g. ``control.c2d(P_c, Ts, "zoh")``),
        partition of `synthesis.hinfsyn`.
    nmeas, ncon : int
    backoff : float
        Relative back-off from gamma_opt (> 0: the coupling-margin re-solve).
    cap_factor : float
        Cap on ``||X||, ||Y||`` relative to the minimum-gamma solution's.
    tol : float
        Relative certificate tolerance.
    solver_options, time_limit
        As for `synthesis.hinfsyn`.

    Returns
    -------
    DiscreteHinfResult

    Raises
    ------
    ValueError
        Continuous-time P, bad options.
    InfeasibleError, NumericalError, CertificationError
    """
    t0 = time.perf_counter()
    for name, value in (("backoff", backoff), ("cap_factor", cap_factor), ("tol", tol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value < 0 or (name == "cap_factor" and value == 0):
            raise ValueError(f"{name} must be a finite number >= 0 (cap_factor > 0), got {value!r}")
    settings = clarabel_settings(solver_options, time_limit)
    data = partition_plant(control.ss(P.A, P.B, P.C, P.D), nmeas, ncon)
    # (the diagonal scaling is a similarity, valid in discrete time too)
    sc = compute_scaling(data)
    ds = apply_scaling(data, sc)
    d0 = ds.replace(D22=np.zeros_like(ds.D22))
    solves = []
    g = cp.Variable()
    v = _new(d0, g)
    cons, PP = _constraints(d0, v, g)
    problem = cp.Problem(cp.Minimize(g), cons + [PP >> 0])
    stats = _solve(problem, v, settings, "min_gamma", "discrete", 0.0, time.perf_counter())
    solves.append(stats)
    _raise_for_status(stats, settings, "discrete minimum-gamma solve", warn=False)
    gamma_opt = float(g.value)
    sol = _solution(v, stats)
    level = gamma_opt
    if backoff > 0:
        cap = cap_factor * max(np.linalg.norm(sol.X, 2), np.linalg.norm(sol.Y, 2), 1.0)
        level = (1.0 + backoff) * gamma_opt
        v = _new(d0, level)
        mu = cp.Variable()
        n = d0.n
        cons, PP = _constraints(d0, v, level)
        cons += [PP >> mu * np.eye(2 * n), v.X << cap * np.eye(n), v.Y << cap * np.eye(n)]
        problem = cp.Problem(cp.Maximize(mu), cons)
        rs = {**_RELAXED_SETTINGS, **settings}
        stats = _solve(problem, v, rs, "max_margin", "discrete", 0.0, time.perf_counter())
        solves.append(stats)
        _raise_for_status(stats, rs, f"discrete coupling-margin solve at gamma={level:.6g}", warn=False)
        if not (mu.value is not None and mu.value > 0):
            raise InfeasibleError(f"discrete back-off: no (X, Y) within the cap reaches gamma={level:.6g}")
        sol = _solution(v, stats)
    K0, _ = finish_controller(d0, ds, sc, sol)
    K = control.ss(K0.A, K0.B, K0.C, K0.D, P.dt, inputs=list(P.output_labels[-nmeas:]),
                   outputs=list(P.input_labels[-ncon:]), name="K")
    CL = P.lft(K, ncon, nmeas)
    cert = certify_discrete(CL, level, tol)
    if not cert.certified:
        raise CertificationError(f"dhinfsyn: the controller is not certified: {cert.summary()}", cert)
    return DiscreteHinfResult(
        K=K, gamma=float(level), gamma_opt=gamma_opt, closed_loop=CL, certified_norm=cert.norm,
        certificate=cert, dt=float(P.dt), solve_time=float(sum(s.solve_time for s in solves)),
        wall_time=time.perf_counter() - t0, solves=tuple(solves),
        options=types.MappingProxyType(dict(backoff=backoff, cap_factor=cap_factor, tol=tol)))
