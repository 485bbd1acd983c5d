"""The smallest controller for a fixed closed-loop Lyapunov matrix.

Why: near ``gamma_opt`` the pair (X, Y) of the LMI has ``X - Y^-1`` nearly
singular, and the central controller of the change of variables (module
`synthesis.lmi`) divides by its small singular values: one controller pole runs
off as about ``1 / backoff`` (`semiactive bench synth --random`, ``K pole/P``),
so a 1 % back-off was the price of a usable K. But the optimal controller of
such a problem has a lower order (Gahinet & Apkarian 1994: a controller of order
k exists iff ``rank(X - Y^-1) <= k``): the directions where ``X - Y^-1``
degenerates need no controller dynamics at all.
The central formula is only one of the controllers that share the closed-loop
Lyapunov matrix; fixing that matrix and choosing the controller by an LMI finds
one that leaves those directions alone.

With ``X - Y^-1 = N N'`` (``N`` its symmetric square root, full order),

    P_cl = [[X, N], [N', I]]            (Schur complement X - N N' = Y^-1 > 0)

is the closed-loop Lyapunov matrix of every controller the pair admits, and the
bounded-real lemma of the closed loop at a fixed level is an LMI in the
controller matrices ``Theta = [[Ak, Bk], [Ck, Dk]]`` alone (the "basic LMI" of
Gahinet & Apkarian 1994)::

    Psi + U' Theta V + V' Theta' U <= -s I,

solvable whenever (X, Y) satisfy the LMIs at that level. `min_norm_controller`
minimizes ``||Theta||_F`` subject to it (one PSD cone of side 2n + nw + nz and
one second-order cone). The pair comes from the coupling-margin solve at a level
below the controller's (`synthesis.lmi.solve_lmi`, ``reconstruction="min_norm"``:
the margin solve at ``(1 + backoff/2) gamma_opt``, the controller at
``(1 + backoff) gamma_opt``); the gap between the two levels is what lets the
controller stay small.

Numerics: the pair is first brought to the coordinates where ``X = Y =
diag(sigma)`` (`synthesis.lmi.balance_coupling`), with the controller's
coordinates chosen so that ``P_cl = [[S, N], [N, S]]`` (`balanced_lyapunov`,
condition number about ``4 sigma_max^2``, within 4x of the least any coordinates give); the
LMI is then written where ``P_cl = I`` (a congruence with its Cholesky factor),
so its entries are of the size of the closed-loop data rather than of ``||X||``.
`closed_loop_lyapunov` is the same matrix in the pair's own coordinates.
"""

from __future__ import annotations

import math
import time

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from .checks import NumericalError, PlantPartition

__all__ = ["closed_loop_lyapunov", "balanced_lyapunov", "min_norm_controller", "balance_realization",
           "MIN_NORM_SETTINGS", "MIN_NORM_BACKOFF"]

#: The back-off to use with ``reconstruction="min_norm"`` (`semiactive bench synth --random`:
#: with it every class of the random family is within 0.2 % of the best verified norm at the
#: median and 0.5 % at worst, see the README).
MIN_NORM_BACKOFF = 0.002

#: Clarabel settings of the smallest-controller solve: the objective is needed only
#: roughly (a small K, not the smallest to 1e-8), and the loop is checked afterwards
#: (`synthesis.lmi.solve_lmi`), so the gap tolerance is loose.
MIN_NORM_SETTINGS = {"tol_gap_rel": 1e-3, "tol_gap_abs": 1e-6, "tol_feas": 1e-8}


def closed_loop_lyapunov(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(P_cl, N)``: the full-order closed-loop Lyapunov matrix of the pair (X, Y).

    Parameters
    ----------
    X, Y : ndarray, shape (n, n)
        Symmetric, ``[[Y, I], [I, X]] > 0``.

    Returns
    -------
    P_cl : ndarray, shape (2n, 2n)
        ``[[X, N], [N', I]]``.
    N : ndarray, shape (n, n)
        Symmetric square root of ``X - Y^-1``.

    Raises
    ------
    NumericalError
        If ``X - Y^-1`` is not positive definite (the coupling is not strict).
    """
    n = X.shape[0]
    Yinv = sla.solve(Y, np.eye(n), assume_a="pos")
    E = X - Yinv
    E = 0.5 * (E + E.T)
    lam, W = np.linalg.eigh(E)
    if not lam[0] > 0:
        raise NumericalError(f"X - Y^-1 is not positive definite (smallest eigenvalue "
                             f"{lam[0]:.3g}): the coupling [[Y, I], [I, X]] > 0 is not strict")
    N = (W * np.sqrt(lam)) @ W.T
    return np.block([[X, N], [N.T, np.eye(n)]]), N


def balanced_lyapunov(sigma: np.ndarray) -> np.ndarray:
    """Closed-loop Lyapunov matrix of the balanced pair ``X = Y = diag(sigma)``.

    ``[[S, N], [N, S]]`` with ``S = diag(sigma)``, ``N = diag(sqrt(sigma^2 - 1))`` (Schur
    complement ``S - N S^-1 N = S^-1 = Y^-1``): the controller's coordinates scaled so that
    each 2x2 block ``[[s, sqrt(s^2 - 1)], [sqrt(s^2 - 1), s]]`` has eigenvalues ``s +-
    sqrt(s^2 - 1)``, condition number about ``4 s^2`` (no coordinates give less than ``s^2``,
    see `min_norm_controller`); with the corner I of
    `closed_loop_lyapunov` it is about ``s^3`` (measured, a 4-state unstable plant of the
    random family, sigma_max 6.0e3: 2.1e11, and Clarabel failed on the LMI).

    Raises
    ------
    NumericalError
        If some ``sigma <= 1`` (the coupling is not strict).
    """
    sigma = np.asarray(sigma, dtype=float)
    if not np.all(sigma > 1.0):
        raise NumericalError(f"the coupling [[Y, I], [I, X]] > 0 is not strict: smallest "
                             f"sigma(XY)^1/2 = {sigma.min():.17g} (must be > 1)")
    S = np.diag(sigma)
    N = np.diag(np.sqrt((sigma - 1.0) * (sigma + 1.0)))
    return np.block([[S, N], [N, S]])


def _basic_lmi_data(d: PlantPartition, L: np.ndarray, k: int, level: float):
    """``(Psi, U, V)`` of the basic LMI in the coordinates where P_cl = L L' is I.

    Closed loop ``x_cl = [x; x_k]``, controller ``[x_k'; u] = Theta [x_k; y]``:
    ``A_cl = A0 + Bt Theta Ct``, ``B_cl = B0 + Bt Theta D21t``,
    ``C_cl = C0 + D12t Theta Ct``, ``D_cl = D11 + D12t Theta D21t``;
    the new coordinates are ``x_cl = L^-T x_new``.
    """
    n, nw, nz, nu, ny = d.n, d.nw, d.nz, d.nu, d.ny
    A0 = np.zeros((n + k, n + k))
    A0[:n, :n] = d.A
    B0 = np.vstack([d.B1, np.zeros((k, nw))])
    C0 = np.hstack([d.C1, np.zeros((nz, k))])
    Bt = np.zeros((n + k, k + nu))
    Bt[:n, k:] = d.B2
    Bt[n:, :k] = np.eye(k)
    Ct = np.zeros((k + ny, n + k))
    Ct[:k, n:] = np.eye(k)
    Ct[k:, :n] = d.C2
    D21t = np.vstack([np.zeros((k, nw)), d.D21])
    D12t = np.hstack([np.zeros((nz, k)), d.D12])

    def right(M):           # M L^-T
        return sla.solve_triangular(L, M.T, lower=True).T

    A0n = L.T @ right(A0)
    B0n = L.T @ B0
    C0n = right(C0)
    Btn = L.T @ Bt
    Ctn = right(Ct)
    Psi = np.block([[A0n + A0n.T, B0n, C0n.T],
                    [B0n.T, -level * np.eye(nw), d.D11.T],
                    [C0n, d.D11, -level * np.eye(nz)]])
    U = np.hstack([Btn.T, np.zeros((k + nu, nw)), D12t.T])
    V = np.hstack([Ctn, D21t, np.zeros((k + ny, nz))])
    return 0.5 * (Psi + Psi.T), U, V


def min_norm_controller(d: PlantPartition, X: np.ndarray, Y: np.ndarray, level: float, *,
                        dk_zero: bool = False, stable: bool = False,
                        settings: dict | None = None, strictness: float = 0.0):
    """The controller of least ``||[[Ak, Bk], [Ck, Dk]]||_F`` that meets the
    bounded-real LMI at ``level`` with the closed-loop Lyapunov matrix of (X, Y).

    Parameters
    ----------
    d : PlantPartition
        Plant in the coordinates of X and Y (D22 ignored: apply the D22 loop
        transformation to the result).
    X, Y : ndarray, shape (n, n)
        Pair of an LMI solution at a level <= ``level``.
    level : float
        H-infinity level the controller must meet (> the pair's own level leaves
        room for a small controller).
    dk_zero : bool
        Fix ``Dk = 0`` (a strictly proper controller).
    stable : bool
        Also require ``Ak + Ak' <= 0`` (a controller without unstable poles).
    settings : dict, optional
        Clarabel settings (over `MIN_NORM_SETTINGS`).
    strictness : float
        The LMI is ``<= -strictness I`` in the coordinates where ``P_cl = I``. 0 by
        default: the pair is feasible only to the margin solve's tolerance (measured,
        4-state unstable plant of the random family: the largest attainable slack was
        -9e-4 against ||Psi|| 4.3e3), so any strictness can make the LMI infeasible;
        whether the loop meets the level is checked on the controller afterwards.

    Returns
    -------
    (Ak, Bk, Ck, Dk) : tuple of ndarray
        Shapes (n, n), (n, ny), (nu, n), (nu, ny).
    stats : synthesis.lmi.SolveStats

    Raises
    ------
    NumericalError
        Non-strict coupling, or Clarabel failed or returned no solution.
    InfeasibleError
        The basic LMI is infeasible at ``level`` (the pair does not reach it).
    """
    from .lmi import CVXPY_LOCK, _raise_for_status, _solve, _Vars, balance_coupling, transform_states

    settings = {**MIN_NORM_SETTINGS, **({} if settings is None else settings)}
    n, nu, ny = d.n, d.nu, d.ny
    # Any coordinates give cond(P_cl) >= ||X|| ||Y|| >= lambda_max(XY) = sigma_max^2 (P_cl's
    # corner is X, its inverse's Y); where X = Y = diag(sigma) balanced_lyapunov is within 4x of it. Measured, 6-state regular plant of the random family at 1.001 gamma_opt:
    # cond(P_cl) 3.6e12 in the scaled coordinates and Clarabel stalled ("InsufficientProgress").
    # K is a map y -> u, so the plant's coordinates do not enter it.
    T, T_inv, sigma = balance_coupling(X, Y)
    d = transform_states(d, T, T_inv)
    P_cl = balanced_lyapunov(sigma)
    try:
        L = np.linalg.cholesky(P_cl)
    except np.linalg.LinAlgError as exc:
        raise NumericalError(f"the closed-loop Lyapunov matrix of (X, Y) is not positive "
                             f"definite to working precision (cond {np.linalg.cond(P_cl):.3g})") from exc
    Psi, U, V = _basic_lmi_data(d, L, n, float(level))
    t0 = time.perf_counter()
    with CVXPY_LOCK:
        Ak = cp.Variable((n, n), name="Ak")
        Bk = cp.Variable((n, ny), name="Bk")
        Ck = cp.Variable((nu, n), name="Ck")
        Dk = np.zeros((nu, ny)) if dk_zero else cp.Variable((nu, ny), name="Dk")
        theta = cp.bmat([[Ak, Bk], [Ck, Dk]])
        G = U.T @ theta @ V
        side = Psi.shape[0]
        cons = [Psi + G + G.T << -strictness * np.eye(side)]
        sizes = [side]
        if stable:
            # He(Ak) <= 0 puts the numerical range of Ak, hence its poles, in the closed left
            # half plane; linear in Ak (strict stability is checked by the caller)
            cons.append(Ak + Ak.T << 0)
            sizes.append(n)
        # (a spectral-norm penalty on Ak was measured, weight 10: slower poles on the quarter car
        # at 1 %, but more fallbacks on the random family's unstable class, median ||K|| 632 vs 71)
        problem = cp.Problem(cp.Minimize(cp.norm(theta, "fro")), cons)
        v = _Vars(X=None, Y=None, Bhat=None, Chat=None, Dhat=None, Ahat=None, gamma=level,
                  psd_sizes=sizes)
    build = time.perf_counter() - t0
    stats = _solve(problem, v, settings, "min_norm", "basic", build, t0)
    _raise_for_status(stats, settings, f"smallest-controller solve at gamma={level:.6g}",
                      warn=False)
    with CVXPY_LOCK:
        values = [M if isinstance(M, np.ndarray) else M.value for M in (Ak, Bk, Ck, Dk)]
    if any(M is None or not np.all(np.isfinite(M)) for M in values):
        raise NumericalError(f"smallest-controller solve at gamma={level:.6g}: no solution "
                             f"(status {stats.status})")
    return tuple(np.asarray(M, dtype=float) for M in values), stats


def balance_realization(Ak: np.ndarray, Bk: np.ndarray, Ck: np.ndarray, Dk: np.ndarray,
                        sweeps: int = 30):
    """Diagonal state scaling of a realization (Osborne's iteration with the inputs and
    outputs held fixed): state ``i`` is scaled until the 2-norm of its row of ``[Ak, Bk]``
    equals that of its column of ``[Ak; Ck]`` (diagonal entries excluded).

    The transfer function is unchanged. Why: the smallest-controller LMI fixes the
    controller's coordinates up to an orthogonal transformation (P_cl's corner is I), and
    undoing the u / y scaling of `synthesis.lmi` then leaves ``||[[Ak, Bk], [Ck, Dk]]||`` far
    above what the same K has in balanced coordinates (measured, 6-state regular plant of the
    random family: 7.9e3 against 266). `scipy.linalg.matrix_balance` balances a square matrix
    and would rescale the inputs and outputs too.

    Returns
    -------
    (Ak, Bk, Ck, Dk) : tuple of ndarray
        The scaled realization ``(S^-1 Ak S, S^-1 Bk, Ck S, Dk)``, S diagonal (powers of two,
        so the scaling itself is exact).
    """
    n = Ak.shape[0]
    s = np.ones(n)
    for _ in range(sweeps):
        changed = False
        for i in range(n):
            scaled_row = Ak[i] * s / s[i]
            scaled_col = Ak[:, i] * s[i] / s
            row = math.hypot(np.linalg.norm(np.delete(scaled_row, i)), np.linalg.norm(Bk[i]) / s[i])
            col = math.hypot(np.linalg.norm(np.delete(scaled_col, i)), np.linalg.norm(Ck[:, i]) * s[i])
            if row > 0 and col > 0:
                f = 2.0 ** round(0.5 * math.log2(row / col))
                if f != 1.0:
                    s[i] *= f
                    changed = True
        if not changed:
            break
    return Ak * s[None, :] / s[:, None], Bk / s[:, None], Ck * s[None, :], Dk
