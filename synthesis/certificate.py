"""Independent certificate of a closed loop: stability and H-infinity norm.

Nothing here uses the LMI. A controller ``K`` is *certified* to a level
``gamma`` iff the closed loop ``lft(P, K)`` is stable and its H-infinity norm
is at most ``gamma (1 + tol)``, where the norm is established two ways:

1. slycot's AB13DD (python-control `control.linfnorm`), the reference
   implementation of Bruinsma & Steinbuch (1990);
2. an own implementation: the Hamiltonian test at the threshold
   ``gamma (1 + tol)`` (no imaginary-axis eigenvalue of the Hamiltonian
   matrix and ``sigma_max(D) < threshold``, with every candidate imaginary
   eigenvalue confirmed by evaluating ``sigma_max(G(j omega))``), a
   Boyd-Balakrishnan / Bruinsma-Steinbuch bisection giving an independent
   norm value, and a dense frequency-sweep lower bound.

Both norms must agree (relative ``tol``) and all tests must pass; otherwise
the certificate lists the reasons.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla
from threadpoolctl import ThreadpoolController

__all__ = ["Certificate", "GramianCertificate", "certify", "certify_closed_loop", "certify_gramian",
           "gramian_norms", "hinf_norm_hamiltonian",
           "single_blas_thread"]

_THREADPOOLS = None


def single_blas_thread(func):
    """Run ``func`` with BLAS limited to one thread (restored afterwards).

    The dense matrices here are small (tens to a few hundred rows): with
    multi-threaded OpenBLAS on a loaded machine they ran 10-100x slower
    (measured: the synthesis tests 55 s vs 6 s, a certificate 1.8 s vs 0.01 s).
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        global _THREADPOOLS
        if _THREADPOOLS is None:
            _THREADPOOLS = ThreadpoolController()
        with _THREADPOOLS.limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper


@dataclass(frozen=True)
class Certificate:
    """Result of `certify`.

    Attributes
    ----------
    certified : bool
        Stable, and every norm estimate ``<= threshold``, and they agree.
    gamma : float
        Level checked.
    tol : float
        Relative tolerance; ``threshold = gamma * (1 + tol)``.
    threshold : float
    stable : bool
        All closed-loop eigenvalues strictly in the open left half plane.
    stability_margin : float
        ``-max Re(eig(A_cl))`` [1/s] (negative if unstable).
    fastest_pole : float
        ``max |eig(A_cl)|`` [rad/s].
    norm : float
        H-infinity norm by slycot AB13DD (``inf`` if unstable).
    peak_frequency : float
        Frequency of the peak found by AB13DD [rad/s].
    norm_hamiltonian : float
        H-infinity norm by the own Hamiltonian bisection (``inf`` if unstable).
    hamiltonian_passes : bool
        Hamiltonian test at ``threshold``: no confirmed imaginary-axis
        eigenvalue and ``sigma_max(D) < threshold``.
    sweep_lower_bound : float
        ``max sigma_max(G(j omega))`` over a dense logarithmic grid.
    reasons : tuple of str
        Why not certified (empty when certified).
    """

    certified: bool
    gamma: float
    tol: float
    threshold: float
    stable: bool
    stability_margin: float
    fastest_pole: float
    norm: float
    peak_frequency: float
    norm_hamiltonian: float
    hamiltonian_passes: bool
    sweep_lower_bound: float
    reasons: tuple

    def summary(self) -> str:
        """One-line human-readable summary with the numbers."""
        verdict = "certified" if self.certified else "NOT certified"
        text = (f"{verdict} at gamma={self.gamma:.6g} (threshold {self.threshold:.6g}): "
                f"stable={self.stable} (margin {self.stability_margin:.3g} 1/s), "
                f"||T||inf AB13DD={self.norm:.6g} at {self.peak_frequency:.4g} rad/s, "
                f"Hamiltonian={self.norm_hamiltonian:.6g}, sweep>={self.sweep_lower_bound:.6g}")
        if self.reasons:
            text += "; " + "; ".join(self.reasons)
        return text


class _FrequencyEvaluator:
    """sigma_max(C (jw I - A)^{-1} B + D) via the complex Schur form of A."""

    def __init__(self, A, B, C, D):
        T, Q = sla.schur(A.astype(complex), output="complex")
        self.T = T
        self.QhB = Q.conj().T @ B
        self.CQ = C @ Q
        self.D = D
        self.n = A.shape[0]

    def sigma_max(self, w: float) -> float:
        if self.n == 0:
            return float(np.linalg.norm(self.D, 2)) if self.D.size else 0.0
        M = 1j * w * np.eye(self.n) - self.T
        X = sla.solve_triangular(M, self.QhB, check_finite=False)
        G = self.CQ @ X + self.D
        return float(np.linalg.svd(G, compute_uv=False)[0]) if G.size else 0.0

    def sigma_max_many(self, ws, chunk: int = 512) -> np.ndarray:
        """`sigma_max` at every frequency of ``ws`` [rad/s], shape (k,).

        The same triangular solve, as one back substitution over all frequencies
        (row i of ``(jw I - T) X = Q^H B`` for every w at once) and batched SVDs:
        a frequency sweep of 400 points costs a few array operations per state
        instead of 400 solver calls (the certificate's sweep was 70 % of its
        time on the quarter car). Equal to `sigma_max` up to round-off.
        """
        ws = np.asarray(ws, dtype=float).ravel()
        if self.n == 0 or ws.size == 0 or self.D.size == 0:
            return np.array([self.sigma_max(w) for w in ws], dtype=float)
        out = np.empty(ws.size)
        diag = np.diag(self.T)
        n = self.n
        for start in range(0, ws.size, chunk):
            w = ws[start:start + chunk]
            inv_d = 1.0 / (1j * w[None, :] - diag[:, None])          # (n, k)
            X = np.empty((n, w.size, self.QhB.shape[1]), dtype=complex)
            for i in range(n - 1, -1, -1):
                rhs = self.QhB[i][None, :]
                if i < n - 1:
                    # (jw - t_ii) x_i = b_i + sum_{j > i} t_ij x_j
                    rhs = rhs + np.tensordot(self.T[i, i + 1:], X[i + 1:], axes=(0, 0))
                X[i] = rhs * inv_d[i][:, None]
            G = np.matmul(self.CQ, X.transpose(1, 0, 2)) + self.D      # (k, p, m)
            out[start:start + w.size] = np.linalg.svd(G, compute_uv=False)[:, 0]
        return out


def _hamiltonian(A, B, C, D, g):
    """Hamiltonian whose imaginary eigenvalues j w are the frequencies at which
    ``g`` is a singular value of G(j w) (Bruinsma & Steinbuch 1990), g > sigma_max(D)."""
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - g * g * np.eye(m)
    S = D @ D.T - g * g * np.eye(p)
    RinvDtC = np.linalg.solve(R, D.T @ C)
    RinvBt = np.linalg.solve(R, B.T)
    SinvC = np.linalg.solve(S, C)
    return np.block([
        [A - B @ RinvDtC, -g * B @ RinvBt],
        [g * C.T @ SinvC, -A.T + C.T @ D @ RinvBt],
    ])


def _imaginary_crossings(A, B, C, D, g, rel_tol: float = 1e-5) -> np.ndarray:
    """Frequencies w >= 0 where j w is (numerically) an eigenvalue of H(g).

    Callers scale the system so that ``g`` is of order 1 (the Hamiltonian's
    entries scale with 1/g) and confirm candidates by evaluating
    ``sigma_max(G(jw))``; the band ``|Re| <= rel_tol |lambda|`` is wide on
    purpose (a stiff loop with poles at -1e5 put true crossings at
    |Re| / |lambda| ~ 1e-6), spurious candidates only cost evaluations.
    """
    lam = np.linalg.eigvals(_hamiltonian(A, B, C, D, g))
    scale = np.maximum(1.0, np.abs(lam))
    near = lam[np.abs(lam.real) <= rel_tol * scale]
    return np.unique(np.round(np.abs(near.imag), 12))


def _refine_peak(ev: "_FrequencyEvaluator", w_peak: float, value: float):
    """Local maximization of sigma_max(G(jw)) around ``w_peak`` (+-0.3 decade)."""
    from scipy.optimize import minimize_scalar

    if not (w_peak > 0 and math.isfinite(w_peak)):
        return value, w_peak
    lw = math.log10(w_peak)
    res = minimize_scalar(lambda x: -ev.sigma_max(10.0 ** x), bounds=(lw - 0.3, lw + 0.3),
                          method="bounded", options={"xatol": 1e-9})
    if -res.fun > value:
        return float(-res.fun), float(10.0 ** res.x)
    return value, w_peak


def hinf_norm_hamiltonian(A, B, C, D, rtol: float = 1e-7, max_iter: int = 50):
    """H-infinity norm of a *stable* system by the Boyd-Balakrishnan /
    Bruinsma-Steinbuch two-step algorithm (own implementation, independent
    of slycot).

    The lower bound starts from the poles' frequencies and a coarse
    logarithmic grid; the system is scaled by that bound so the Hamiltonian
    is evaluated at levels of order 1; the peak found is refined by a local
    maximization.

    Returns
    -------
    norm : float
    peak_frequency : float
        [rad/s]
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    ev = _FrequencyEvaluator(A, B, C, D)
    sig_d = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    lam = np.linalg.eigvals(A)
    mags = np.abs(lam)
    cands = [0.0] + list(mags)
    ratio = np.abs(lam.imag) / np.maximum(np.abs(lam.real), 1e-300)
    cands.append(float(mags[np.argmax(ratio)]))
    positive = mags[mags > 0]
    if positive.size:
        cands += list(np.logspace(np.log10(positive.min()) - 1, np.log10(positive.max()) + 1, 60))
    lb, w_peak = sig_d, math.inf
    values = ev.sigma_max_many(cands)
    values[np.isnan(values)] = -math.inf
    best = int(np.argmax(values))       # the first of equal maxima, as a scan keeping s > lb
    if values[best] > lb:
        lb, w_peak = float(values[best]), float(cands[best])
    if lb == 0.0:
        return 0.0, 0.0
    c = lb
    Cs, Ds = C / c, D / c
    lbs = 1.0
    for _ in range(max_iter):
        g = (1.0 + 2.0 * rtol) * lbs
        freqs = _imaginary_crossings(A, B, Cs, Ds, g)
        if freqs.size == 0:
            break
        grid = np.concatenate([freqs, [freqs[-1]]]) if freqs.size == 1 else freqs
        mids = 0.5 * (grid[:-1] + grid[1:]) if grid.size > 1 else grid
        improved = False
        for w in np.concatenate([mids, freqs]):
            s = ev.sigma_max(w) / c
            if s > lbs * (1.0 + 0.5 * rtol):
                lbs, w_peak, improved = s, w, True
        if not improved:
            break        # candidates not confirmed by evaluation: numerical
    value, w_peak = _refine_peak(ev, w_peak, lbs * c)
    return value, w_peak


def _sweep_lower_bound(ev: _FrequencyEvaluator, poles, n_points: int = 400) -> float:
    mags = np.abs(poles)
    mags = mags[mags > 0]
    lo = max(mags.min() * 1e-2, 1e-6) if mags.size else 1e-3
    hi = (mags.max() * 1e2) if mags.size else 1e3
    grid = np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), n_points)])
    return float(np.max(ev.sigma_max_many(grid)))


@single_blas_thread
def certify_closed_loop(CL, gamma: float, tol: float = 1e-3) -> Certificate:
    """Certify a closed loop ``CL`` (python-control StateSpace, w -> z) at ``gamma``.

    Parameters
    ----------
    CL : control.StateSpace
        Continuous-time closed loop.
    gamma : float
        Level to certify, > 0.
    tol : float
        Relative tolerance, >= 0.

    Returns
    -------
    Certificate
    """
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating)) \
            or not (gamma > 0 and math.isfinite(gamma)):
        raise ValueError(f"gamma must be a finite number > 0, got {gamma!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) \
            or not (tol >= 0 and math.isfinite(tol)):
        raise ValueError(f"tol must be a finite number >= 0, got {tol!r}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (CL.A, CL.B, CL.C, CL.D))
    threshold = float(gamma) * (1.0 + tol)
    reasons = []
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        return Certificate(False, float(gamma), float(tol), threshold, False, -math.inf,
                           math.inf, math.inf, math.nan, math.inf, False, math.inf,
                           ("closed loop has non-finite entries",))
    poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
    rho = float(np.abs(poles).max()) if poles.size else 0.0
    margin = float(-poles.real.max()) if poles.size else math.inf
    stable = margin > 1e-12 * max(1.0, rho)
    if not stable:
        reasons.append(f"closed loop unstable: max Re(eig) = {-margin:.6g} 1/s")
        return Certificate(False, float(gamma), float(tol), threshold, False, margin, rho,
                           math.inf, math.nan, math.inf, False, math.inf, tuple(reasons))
    # AB13DD on the real Schur form (an orthogonal similarity): on stiff loops
    # (controller poles at -1e8..-1e9) AB13DD on the original realization
    # overestimated by up to 2.4 % (7.156 vs 6.989, exact-rational check of
    # the peak), on the Schur form it agrees with the own bisection to 1e-6
    T, Z = sla.schur(A, output="real")
    sys = control.ss(T, Z.T @ B, C @ Z, D)
    norm, w_peak = control.linfnorm(sys, tol=1e-10)
    norm, w_peak = float(norm), float(w_peak)
    norm_h, _ = hinf_norm_hamiltonian(A, B, C, D)
    ev = _FrequencyEvaluator(A, B, C, D)
    sweep = _sweep_lower_bound(ev, poles)
    sig_d = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if sig_d >= threshold:
        passes = False
    else:
        # Hamiltonian of G / threshold at level 1 (well scaled for any gamma)
        crossings = _imaginary_crossings(A, B, C / threshold, D / threshold, 1.0)
        confirmed = [w for w in crossings if ev.sigma_max(w) >= threshold * (1 - 1e-6)]
        passes = not confirmed
    if norm > threshold:
        reasons.append(f"AB13DD norm {norm:.6g} > gamma(1+tol) = {threshold:.6g}")
    if not passes:
        reasons.append(f"Hamiltonian test fails at gamma(1+tol) = {threshold:.6g}")
    if norm_h > threshold:
        reasons.append(f"Hamiltonian-bisection norm {norm_h:.6g} > {threshold:.6g}")
    if sweep > threshold:
        reasons.append(f"frequency sweep reaches {sweep:.6g} > {threshold:.6g}")
    # absolute floor: round-off level of the system's data (norms near 0)
    floor = 1e-12 * (1.0 + np.linalg.norm(B) * np.linalg.norm(C) + np.linalg.norm(D))
    # agreement relative to the larger of the norms and the threshold: far
    # below the threshold (exact-decoupling designs, norms ~1e-7 of the data)
    # round-off separates the estimates by ~0.3 % without affecting the verdict
    agree = max(tol, 1e-6) * max(norm, norm_h, threshold) + floor
    if abs(norm - norm_h) > agree:
        reasons.append(f"norm estimates disagree: AB13DD {norm:.8g} vs Hamiltonian {norm_h:.8g}")
    if sweep > max(norm, norm_h) * (1 + 1e-6) + floor:
        reasons.append(f"sweep lower bound {sweep:.8g} exceeds the computed norms")
    return Certificate(not reasons, float(gamma), float(tol), threshold, True, margin, rho,
                       norm, w_peak, float(norm_h), bool(passes), float(sweep), tuple(reasons))


@single_blas_thread
def certify(P, K, nmeas: int, ncon: int, gamma: float, tol: float = 1e-3) -> Certificate:
    """Certify that ``u = K y`` stabilizes ``P`` with ``||lft(P, K)||_inf <= gamma (1 + tol)``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant; the last ``nmeas`` outputs are ``y``, the last
        ``ncon`` inputs ``u``.
    K : control.StateSpace
        Controller, ``nmeas`` inputs, ``ncon`` outputs, positive feedback.
    nmeas, ncon : int
    gamma : float
        Level to certify.
    tol : float
        Relative tolerance.

    Returns
    -------
    Certificate
    """
    from .checks import partition_plant

    partition_plant(P, nmeas, ncon)   # validates dimensions and entries
    if isinstance(K, control.TransferFunction):
        K = control.ss(K)
    if not isinstance(K, control.StateSpace):
        raise ValueError(f"K must be a control.StateSpace, got {type(K).__name__}")
    if K.ninputs != nmeas or K.noutputs != ncon:
        raise ValueError(f"K must have nmeas={nmeas} inputs and ncon={ncon} outputs, "
                         f"got {K.ninputs} inputs and {K.noutputs} outputs")
    if K.dt not in (0, None):
        raise ValueError(f"K must be continuous time (dt=0), got dt={K.dt!r}")
    CL = P.lft(K, ncon, nmeas)
    return certify_closed_loop(CL, gamma, tol)


# --------------------------------------------------------------------------
# H2 and generalized-H2 (energy-to-peak) norms, independent of any LMI
# --------------------------------------------------------------------------

def _schur_realization(A, B, C):
    """The same system in the real Schur coordinates of A (an orthogonal similarity):
    better conditioned Lyapunov solves on stiff loops."""
    T, Z = sla.schur(A, output="real")
    return T, Z.T @ B, C @ Z


def gramian_norms(A, B, C, D):
    """H2 and generalized-H2 norms of a *stable* continuous-time system from its
    Gramians (Bartels-Stewart, scipy), two ways.

    Parameters
    ----------
    A, B, C, D : ndarray
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).

    Returns
    -------
    h2_controllability : float
        ``sqrt(trace(C Wc C'))``, ``A Wc + Wc A' + B B' = 0``; ``inf`` if D != 0
        (beyond round-off: ``||D|| > 1e-10 (1 + norm)``).
    h2_observability : float
        ``sqrt(trace(B' Wo B))``, ``A' Wo + Wo A + C' C = 0``; ``inf`` if D != 0.
    peak : float
        Componentwise energy-to-peak gain ``sqrt(max_i (C Wc C')_ii)``: the largest
        ``sup |z_i(t)|`` over unit-energy inputs (generalized H2 with the
        infinity-norm on z; for one output its H2 norm); ``inf`` if D != 0.
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    if A.size == 0:
        return 0.0, 0.0, 0.0
    T, Bs, Cs = _schur_realization(A, B, C)
    Wc = sla.solve_continuous_lyapunov(T, -Bs @ Bs.T)
    Wo = sla.solve_continuous_lyapunov(T.T, -Cs.T @ Cs)
    out = Cs @ Wc @ Cs.T
    out = 0.5 * (out + out.T)
    inp = Bs.T @ Wo @ Bs
    h2c = math.sqrt(max(float(np.trace(out)), 0.0))
    h2o = math.sqrt(max(float(np.trace(0.5 * (inp + inp.T))), 0.0))
    if not (math.isfinite(h2c) and math.isfinite(h2o)):
        return math.inf, math.inf, math.inf
    peak = math.sqrt(max(float(np.max(np.diag(out))), 0.0)) if out.size else 0.0
    # a feedthrough makes all three infinite; one at round-off level of the loop's
    # formation (D12 Dk D21 with Dk from an equality-constrained solve: ~1e-18) does not
    d_norm = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if d_norm > _FEEDTHROUGH_RTOL * (1.0 + h2c):
        return math.inf, math.inf, math.inf
    return h2c, h2o, peak


#: Feedthrough below this (relative to 1 + the H2 norm) is treated as round-off.
_FEEDTHROUGH_RTOL = 1e-10


@dataclass(frozen=True)
class GramianCertificate:
    """Certificate of an H2 or generalized-H2 (``"peak"``) bound.

    Attributes
    ----------
    certified : bool
        Stable, D = 0, norm ``<= threshold``, and (H2) both Gramians agree.
    kind : str
        ``"h2"`` or ``"peak"``.
    level, tol, threshold : float
        Level checked, relative tolerance, ``level * (1 + tol)``.
    stable : bool
    stability_margin : float
        ``-max Re(eig(A))`` [1/s].
    norm : float
        The norm (controllability Gramian), ``inf`` if unstable or D != 0.
    norm_check : float
        H2: the same norm from the observability Gramian; peak: the H2 norm
        (an upper bound of the energy-to-peak gain).
    reasons : tuple of str
    """

    certified: bool
    kind: str
    level: float
    tol: float
    threshold: float
    stable: bool
    stability_margin: float
    norm: float
    norm_check: float
    reasons: tuple

    def summary(self) -> str:
        verdict = "certified" if self.certified else "NOT certified"
        name = "||T||2" if self.kind == "h2" else "energy-to-peak gain"
        text = (f"{verdict} at {self.kind} level {self.level:.6g} (threshold {self.threshold:.6g}): "
                f"stable={self.stable} (margin {self.stability_margin:.3g} 1/s), {name} = "
                f"{self.norm:.6g} (check {self.norm_check:.6g})")
        if self.reasons:
            text += "; " + "; ".join(self.reasons)
        return text


@single_blas_thread
def certify_gramian(CL, level: float, kind: str = "h2", tol: float = 1e-3) -> GramianCertificate:
    """Certify ``||CL||_2 <= level (1 + tol)`` (``kind="h2"``) or its energy-to-peak
    gain (``kind="peak"``, generalized H2) from the closed loop's Gramians.

    Parameters
    ----------
    CL : control.StateSpace
        Continuous-time closed loop (w -> z of one channel).
    level : float
        Level to certify, >= 0.
    kind : {"h2", "peak"}
    tol : float
        Relative tolerance, >= 0 (also the allowed disagreement of the two H2 values).
    """
    if kind not in ("h2", "peak"):
        raise ValueError(f"kind must be 'h2' or 'peak', got {kind!r}")
    for name, value in (("level", level), ("tol", tol)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                or not (value >= 0 and math.isfinite(value)):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (CL.A, CL.B, CL.C, CL.D))
    threshold = float(level) * (1.0 + tol)
    reasons = []
    poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
    rho = float(np.abs(poles).max()) if poles.size else 0.0
    margin = float(-poles.real.max()) if poles.size else math.inf
    stable = margin > 1e-12 * max(1.0, rho) and all(np.all(np.isfinite(M)) for M in (A, B, C, D))
    if not stable:
        return GramianCertificate(False, kind, float(level), float(tol), threshold, False, margin,
                                  math.inf, math.inf, (f"closed loop unstable: max Re(eig) = "
                                                       f"{-margin:.6g} 1/s",))
    h2c, h2o, peak = gramian_norms(A, B, C, D)
    if not math.isfinite(h2c):
        reasons.append(f"closed loop has a direct feedthrough (||D|| = {np.linalg.norm(D, 2):.3g}): "
                       f"its {kind} norm is infinite")
    norm, check = (h2c, h2o) if kind == "h2" else (peak, h2c)
    if math.isfinite(h2c):
        floor = 1e-12 * (1.0 + np.linalg.norm(B) * np.linalg.norm(C))
        if abs(h2c - h2o) > max(tol, 1e-6) * max(h2c, h2o) + floor:
            reasons.append(f"Gramian H2 values disagree: {h2c:.8g} (controllability) vs "
                           f"{h2o:.8g} (observability)")
        if norm > threshold:
            reasons.append(f"{kind} norm {norm:.6g} > level(1+tol) = {threshold:.6g}")
    return GramianCertificate(not reasons, kind, float(level), float(tol), threshold, True, margin,
                              float(norm), float(check), tuple(reasons))
