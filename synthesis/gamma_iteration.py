"""The minimum H-infinity level of a regular plant by Riccati gamma iteration.

For a *regular* generalized plant (``D12`` full column rank, ``D21`` full
row rank, ``D11 = 0``; ``D22`` plays no part in the level) a stabilizing
controller with ``||T_zw||_inf < gamma`` exists iff (Glover & Doyle 1988;
Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, ch. 16 for
normalized ``D12``, ``D21`` and ch. 17 for the general case, reduced to it by
the invertible changes of ``u`` and ``y`` that normalize ``D12'D12`` and
``D21 D21'``):

1. the Hamiltonian ``H = [[Ab, g^-2 B1 B1' - B2 E B2'], [-C1' (I - D12 E D12') C1, -Ab']]``,
   ``Ab = A - B2 E D12' C1``, ``E = (D12' D12)^-1``, has no imaginary-axis
   eigenvalue and its stable invariant subspace ``[U1; U2]`` has ``U1``
   invertible, ``X = U2 U1^-1 >= 0``;
2. the dual ``J`` (``A -> A'``, ``B1 -> C1'``, ``B2 -> C2'``, ``C1 -> B1'``,
   ``D12 -> D21'``) gives ``Y >= 0`` likewise;
3. ``rho(X Y) < g^2``.

Each test is two ordered real Schur forms of size ``2n``: a bisection to
1e-6 relative costs ~40 of them, milliseconds where one Clarabel solve of
the minimum-gamma LMI costs seconds (the 6-axle halves) and, because the
LMI's infimum is approached with ``||X||, ||Y|| -> inf``, stops ~1e-3 above
the true optimum on some problems. `synthesis.lmi.solve_lmi` uses this
level as ``gamma_opt`` and goes straight to the coupling-margin solve at
``(1 + backoff) gamma_opt`` (see its ``min_gamma`` option); that solve
succeeding is the independent confirmation that the level is reachable.

In the LMI's variables (`synthesis.lmi`, gamma-form) the Riccati solutions
bound the size of every feasible pair: ``[[Y_lmi, I], [I, X_lmi]] >= 0``
with ``Y_lmi <= g X^-1`` and ``X_lmi <= g Y^-1`` give
``X_lmi >= Y_lmi^-1 >= X / g`` and ``Y_lmi >= Y / g``
(`GammaIteration.lmi_size`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .checks import PlantPartition

__all__ = ["RiccatiTest", "GammaIteration", "riccati_applicable", "riccati_test", "riccati_gamma_opt"]

#: Largest condition number of D12'D12 / D21 D21' for which the Riccati route is used.
_MAX_D_COND = 1e10


@dataclass(frozen=True)
class RiccatiTest:
    """Outcome of `riccati_test` at one level.

    Attributes
    ----------
    gamma : float
    feasible : bool
        All three conditions hold.
    reason : str
        Which condition failed first ("" when feasible).
    X, Y : ndarray, shape (n, n), or None
        The stabilizing Riccati solutions (None when they do not exist).
    rho : float
        ``rho(X Y) / gamma^2`` (nan when X or Y does not exist).
    """

    gamma: float
    feasible: bool
    reason: str
    X: np.ndarray | None
    Y: np.ndarray | None
    rho: float

    def lmi_size(self) -> float:
        """Smallest ``max(||X_lmi||, ||Y_lmi||)`` of any LMI-feasible pair at this level
        (``max(||X||, ||Y||) / gamma``, module docstring); nan if X or Y does not exist."""
        if self.X is None or self.Y is None:
            return math.nan
        return max(np.linalg.norm(self.X, 2), np.linalg.norm(self.Y, 2)) / self.gamma


@dataclass(frozen=True)
class GammaIteration:
    """Outcome of `riccati_gamma_opt`.

    Attributes
    ----------
    gamma : float
        Smallest level found feasible (the optimum to within ``rtol``, from above).
    lower : float
        Largest level found infeasible (the optimum is in ``(lower, gamma]``).
    tests : int
        Riccati tests made.
    best : RiccatiTest
        The test at ``gamma``.
    """

    gamma: float
    lower: float
    tests: int
    best: RiccatiTest


def riccati_applicable(d: PlantPartition) -> bool:
    """True if the plant is regular with ``D11 = 0`` (the case this module covers)."""
    if d.n == 0 or d.nu == 0 or d.ny == 0 or d.nw == 0 or d.nz == 0 or np.any(d.D11):
        return False
    for M in (d.D12.T @ d.D12, d.D21 @ d.D21.T):
        if not np.all(np.isfinite(M)) or np.linalg.cond(M) > _MAX_D_COND:
            return False
    return True


def _stable_solution(H: np.ndarray, n: int):
    """``U2 U1^-1`` of the stable invariant subspace of the Hamiltonian H, or (None, reason)."""
    scale = max(1.0, float(np.abs(H).max()))
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return None, "Schur form failed"
    eig = np.linalg.eigvals(T[:n, :n]) if n else np.zeros(0)
    # an eigenvalue this close to the axis counts as on it: the level is not above the optimum
    if sdim != n or (eig.size and np.abs(eig.real).min() <= 1e-10 * scale):
        return None, "Hamiltonian eigenvalue on the imaginary axis"
    U1, U2 = Z[:n, :n], Z[n:, :n]
    s = np.linalg.svd(U1, compute_uv=False)
    if not s[-1] > 1e-12 * s[0]:
        return None, "stable subspace not complementary (the Riccati solution is infinite)"
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        return None, "non-finite Riccati solution"
    return X, ""


def _psd(X: np.ndarray) -> bool:
    ev = np.linalg.eigvalsh(X)
    return bool(ev[0] >= -1e-9 * max(1.0, abs(ev[-1])))


def riccati_test(d: PlantPartition, gamma: float) -> RiccatiTest:
    """The three existence conditions (module docstring) at level ``gamma``; D22 is ignored.

    Parameters
    ----------
    d : PlantPartition
        A plant for which `riccati_applicable` holds.
    gamma : float
        Level > 0.
    """
    n = d.n
    g2 = 1.0 / (gamma * gamma)
    E = np.linalg.inv(d.D12.T @ d.D12)
    Ab = d.A - d.B2 @ E @ d.D12.T @ d.C1
    Qb = d.C1.T @ (d.C1 - d.D12 @ E @ (d.D12.T @ d.C1))
    H = np.block([[Ab, g2 * d.B1 @ d.B1.T - d.B2 @ E @ d.B2.T], [-Qb, -Ab.T]])
    X, why = _stable_solution(H, n)
    if X is None:
        return RiccatiTest(gamma, False, f"X: {why}", None, None, math.nan)
    if not _psd(X):
        return RiccatiTest(gamma, False, "X is not positive semidefinite", X, None, math.nan)
    F = np.linalg.inv(d.D21 @ d.D21.T)
    At = d.A - d.B1 @ d.D21.T @ F @ d.C2
    Pb = d.B1 @ (d.B1.T - d.D21.T @ F @ (d.D21 @ d.B1.T))
    J = np.block([[At.T, g2 * d.C1.T @ d.C1 - d.C2.T @ F @ d.C2], [-Pb, -At]])
    Y, why = _stable_solution(J, n)
    if Y is None:
        return RiccatiTest(gamma, False, f"Y: {why}", X, None, math.nan)
    if not _psd(Y):
        return RiccatiTest(gamma, False, "Y is not positive semidefinite", X, Y, math.nan)
    rho = float(np.abs(np.linalg.eigvals(X @ Y)).max()) * g2
    if not rho < 1.0 - 1e-12:
        return RiccatiTest(gamma, False, "rho(X Y) >= gamma^2", X, Y, rho)
    return RiccatiTest(gamma, True, "", X, Y, rho)


def riccati_gamma_opt(d: PlantPartition, *, start: float = 1.0, rtol: float = 1e-6,
                      max_tests: int = 200) -> GammaIteration | None:
    """Bisection (in log gamma) of `riccati_test` to relative width ``rtol``.

    Returns None when the plant is not covered (`riccati_applicable`) or no
    feasible level is found below ``1e12 * start`` (then the LMI decides).
    """
    if not riccati_applicable(d):
        return None
    tests = 0

    def test(g):
        nonlocal tests
        tests += 1
        return riccati_test(d, g)

    hi = float(start)
    best = test(hi)
    while not best.feasible:
        hi *= 8.0
        if hi > 1e12 * start or tests >= max_tests:
            return None
        best = test(hi)
    lo = hi
    while True:
        lo /= 8.0
        t = test(lo)
        if not t.feasible:
            break
        hi, best = lo, t
        if lo < 1e-12 * start or tests >= max_tests:
            return GammaIteration(gamma=hi, lower=0.0, tests=tests, best=best)
    while hi / lo - 1.0 > rtol and tests < max_tests:
        mid = math.sqrt(hi * lo)
        t = test(mid)
        if t.feasible:
            hi, best = mid, t
        else:
            lo = mid
    return GammaIteration(gamma=hi, lower=lo, tests=tests, best=best)
