"""Seeded family of random generalized plants by class, and the synthesis accuracy benchmark on it.

Classes (DESIGN.md §10): ``regular`` (Riccati assumptions hold), ``singular``
(D12 = 0: no direct control penalty, SB10AD's rank assumption fails),
``d11`` (D11 != 0), ``lightly_damped`` (modes at damping 0.2-2 %),
``badly_scaled`` (a regular plant in state units spanning 1e-3..1e4 and
u / y units spanning 1e-2..1e3: the same transfer functions), ``unstable``
(eigenvalues up to +2). Each plant is solved by `synthesis.hinfsyn` (LMI,
default options, certified) and by python-control's `control.hinfsyn`
(slycot SB10AD) where its assumptions hold; every achieved norm is verified
on its own closed loop (stable, AB13DD on the real Schur form and the own
Hamiltonian bisection agreeing to 1e-6), and the best verified norm is the
reference of the ratios. Speed is a ratio to slycot in the same run.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla

from plants.validation import require_nonnegative
from synthesis import SynthesisError, hinfsyn
from synthesis.certificate import hinf_norm_hamiltonian
from synthesis.checks import partition_plant, regularity
from synthesis.min_norm import balance_realization

__all__ = ["CLASSES", "FamilyRow", "random_plant", "family", "bench_family", "format_family"]

#: Plant classes of the family.
CLASSES = ("regular", "singular", "d11", "lightly_damped", "badly_scaled", "unstable")

#: State counts per class.
DEFAULT_SIZES = (2, 4, 6, 8, 12, 16, 24)


def _dims(n: int, rng) -> tuple[int, int, int, int]:
    """(nw, nz, nu, ny) for n states: 1-3 controls and measurements, nw >= ny, nz >= nu."""
    nu = int(rng.integers(1, min(3, n) + 1))
    ny = int(rng.integers(1, min(3, n) + 1))
    return ny + int(rng.integers(0, 3)), nu + int(rng.integers(0, 3)), nu, ny


def random_plant(kind: str, n: int, seed: int) -> control.StateSpace:
    """One plant of class ``kind`` with ``n`` states (deterministic in ``seed``)."""
    if kind not in CLASSES:
        raise ValueError(f"kind must be one of {', '.join(CLASSES)}, got {kind!r}")
    rng = np.random.default_rng([CLASSES.index(kind), n, seed])
    nw, nz, nu, ny = _dims(n, rng)
    if kind == "lightly_damped":
        blocks, k = [], 0
        while k < n:
            if n - k >= 2:
                w0, zeta = 10.0 ** rng.uniform(-0.5, 1.5), 10.0 ** rng.uniform(-2.7, -1.7)
                blocks.append(np.array([[0.0, 1.0], [-w0 * w0, -2 * zeta * w0]]))
                k += 2
            else:
                blocks.append(np.array([[-10.0 ** rng.uniform(-2, 0)]]))
                k += 1
        Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        A = Q @ sla.block_diag(*blocks) @ Q.T
    else:
        A = rng.standard_normal((n, n))
        top = {"unstable": rng.uniform(0.5, 2.0)}.get(kind, rng.uniform(-0.5, 0.5))
        A = A - (np.linalg.eigvals(A).real.max() - top) * np.eye(n)
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz:, :nw] = rng.standard_normal((ny, nw))
    if kind != "singular":
        D[:nz, nw:] = rng.standard_normal((nz, nu))
    if kind == "d11":
        D[:nz, :nw] = 0.5 * rng.standard_normal((nz, nw))
    if kind == "badly_scaled":
        t = 10.0 ** rng.uniform(-3, 4, n)           # x = diag(t) x_new
        su = 10.0 ** rng.uniform(-2, 3, nu)
        sy = 10.0 ** rng.uniform(-2, 3, ny)
        A = A * t[None, :] / t[:, None]
        B = B / t[:, None]
        C = C * t[None, :]
        B[:, nw:] *= su
        D[:, nw:] *= su
        C[nz:] *= sy[:, None]
        D[nz:] *= sy[:, None]
    return control.ss(A, B, C, D)


def family(sizes=DEFAULT_SIZES, seed: int = 0, classes=CLASSES):
    """``[(kind, n, nmeas, ncon, P)]`` of the seeded family."""
    out = []
    for kind in classes:
        for n in sizes:
            _, _, nu, ny = _dims(n, np.random.default_rng([CLASSES.index(kind), n, seed]))
            out.append((kind, n, ny, nu, random_plant(kind, n, seed)))
    return out


def verified_norm(P, K, nmeas: int, ncon: int) -> float:
    """Norm of lft(P, K) if the loop is stable and two independent norms agree
    (AB13DD on the real Schur form, own Hamiltonian bisection) to 1e-6; else nan."""
    try:
        CL = P.lft(K, ncon, nmeas)
    except Exception:  # python-control refuses ill-posed loops: not verified
        return math.nan
    A = np.asarray(CL.A, dtype=float)
    if not np.all(np.isfinite(A)) or (A.size and np.linalg.eigvals(A).real.max() >= 0):
        return math.nan
    T, Z = sla.schur(A, output="real")
    a = float(control.linfnorm(control.ss(T, Z.T @ CL.B, CL.C @ Z, CL.D), tol=1e-10)[0])
    b = float(hinf_norm_hamiltonian(A, CL.B, CL.C, CL.D)[0])
    return a if abs(a - b) <= 1e-6 * max(a, b) + 1e-12 else math.nan


@dataclass(frozen=True)
class FamilyRow:
    """One plant of the family.

    Attributes
    ----------
    kind : str
    n, nu, ny : int
    lmi_gamma_opt, lmi_norm : float
        LMI minimum and the certified closed-loop norm (nan if it failed).
    lmi_certified : bool
    lmi_time : float
        [s] `hinfsyn` wall time (certificate included).
    lmi_k_norm : float
        ``||[Ak Bk; Ck Dk]||`` of the LMI controller.
    lmi_pole_ratio : float
        Largest ``|eig(Ak)|`` of the LMI controller over the plant's largest ``|eig(A)|``:
        the pole that runs off as the back-off shrinks (about ``1 / backoff``) and
        makes ``||K||`` grow.
    lmi_k_norm_balanced, slycot_k_norm_balanced : float
        ``||[Ak Bk; Ck Dk]||`` after a diagonal balancing of the state coordinates
        (`synthesis.min_norm.balance_realization`): the same measure for every
        realization (the raw one depends on the coordinates each method leaves K in).
    lmi_reconstruction : str
        How the LMI controller came from its solution ("central" or "min_norm"; the
        central one also when "min_norm" was asked for and fell back).
    lmi_note : str
        Why "min_norm" fell back (`synthesis.HinfResult.reconstruction_note`).
    slycot_gamma, slycot_norm : float
        Reported gamma and verified norm of its own closed loop (nan if not verified).
    slycot_time : float
    slycot_k_norm : float
    best : float
        Best verified norm (min over the verified ones).
    error : str
    """

    kind: str
    n: int
    nu: int
    ny: int
    lmi_gamma_opt: float
    lmi_norm: float
    lmi_certified: bool
    lmi_time: float
    lmi_k_norm: float
    lmi_pole_ratio: float
    slycot_gamma: float
    slycot_norm: float
    slycot_time: float
    slycot_k_norm: float
    best: float
    error: str
    lmi_k_norm_balanced: float = math.nan
    slycot_k_norm_balanced: float = math.nan
    lmi_reconstruction: str = ""
    lmi_note: str = ""


def bench_family(sizes=DEFAULT_SIZES, seed: int = 0, classes=CLASSES, **hinfsyn_options) -> list[FamilyRow]:
    """Solve every plant of the family both ways (see the module docstring). ``hinfsyn_options``
    go to every `synthesis.hinfsyn` call (``backoff`` is checked first: a bad value would
    otherwise show up as a ValueError recorded on every plant; ``reconstruction`` too)."""
    if "backoff" in hinfsyn_options:
        hinfsyn_options = {**hinfsyn_options, "backoff": require_nonnegative("backoff", hinfsyn_options["backoff"])}
    if "reconstruction" in hinfsyn_options:
        from synthesis.lmi import RECONSTRUCTIONS

        if hinfsyn_options["reconstruction"] not in RECONSTRUCTIONS:
            raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, "
                             f"got {hinfsyn_options['reconstruction']!r}")
    rows = []
    for kind, n, ny, nu, P in family(sizes, seed, classes):
        errors = []
        start = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = hinfsyn(P, ny, nu, **hinfsyn_options)
            plant_pole = float(np.abs(np.linalg.eigvals(np.asarray(P.A, dtype=float))).max())
            lmi = (res.gamma_opt, res.certified_norm, res.certificate.certified,
                   res.conditioning.controller_matrix_norm,
                   res.conditioning.controller_fastest_pole / plant_pole if plant_pole > 0 else math.nan,
                   balanced_norm(res.K), res.reconstruction, res.reconstruction_note)
        except (SynthesisError, ValueError) as exc:
            lmi = (math.nan, math.nan, False, math.nan, math.nan, math.nan, "", "")
            errors.append(f"lmi: {type(exc).__name__}: {str(exc)[:160]}")
        lmi_time = time.perf_counter() - start
        start = time.perf_counter()
        try:
            # (python-control's hinfsyn was measured to hang on singular problems: not called)
            if not regularity(partition_plant(P, ny, nu))["regular"]:
                raise ValueError("not called: D12 / D21 rank deficient (SB10AD's assumption)")
            K, _, gam, _ = control.hinfsyn(P, ny, nu)
            s_time = time.perf_counter() - start
            s_norm = verified_norm(P, K, ny, nu)
            s_k = float(np.linalg.norm(np.block([[K.A, K.B], [K.C, K.D]]), 2))
            s_kb = balanced_norm(K)
            s_gamma = float(gam)
            if math.isnan(s_norm):
                errors.append("slycot: its closed loop is unstable or its norm not verifiable")
        except Exception as exc:  # slycot failures are data here
            s_time = time.perf_counter() - start
            s_gamma = s_norm = s_k = s_kb = math.nan
            errors.append(f"slycot: {str(exc)[:100]}")
        verified = [v for v in (lmi[1] if lmi[2] else math.nan, s_norm) if math.isfinite(v)]
        rows.append(FamilyRow(kind, n, nu, ny, lmi[0], lmi[1], lmi[2], lmi_time, lmi[3], lmi[4], s_gamma,
                              s_norm, s_time, s_k, min(verified) if verified else math.nan,
                              "; ".join(errors), lmi[5], s_kb, lmi[6], lmi[7]))
    return rows


def balanced_norm(K) -> float:
    """``||[Ak Bk; Ck Dk]||`` of K in diagonally balanced state coordinates
    (`synthesis.min_norm.balance_realization`); nan if K has non-finite entries."""
    mats = [np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D)]
    if not all(np.all(np.isfinite(M)) for M in mats):
        return math.nan
    A, B, C, D = balance_realization(*mats)
    return float(np.linalg.norm(np.block([[A, B], [C, D]]), 2))


def family_accuracy(rows: list[FamilyRow]) -> tuple[float, float, float]:
    """``(largest class median, largest worst, largest gamma_opt / best)`` of the achieved /
    best-verified ratios over the classes in ``rows`` (nan-free; inf if a class certified none)."""
    medians, worsts, gaps = [], [], []
    for kind in dict.fromkeys(r.kind for r in rows):
        rs = [r for r in rows if r.kind == kind]
        ratio = [r.lmi_norm / r.best for r in rs if r.lmi_certified]
        medians.append(_median(ratio) if ratio else math.inf)
        worsts.append(_worst(ratio) if ratio else math.inf)
        gaps += [r.lmi_gamma_opt / r.best for r in rs if math.isfinite(r.best) and math.isfinite(r.lmi_gamma_opt)]
    return max(medians, default=math.inf), max(worsts, default=math.inf), max(gaps, default=0.0)


def _median(values):
    values = [v for v in values if math.isfinite(v)]
    return float(np.median(values)) if values else math.nan


def _worst(values):
    values = [v for v in values if math.isfinite(v)]
    return float(max(values)) if values else math.nan


def format_family(rows: list[FamilyRow]) -> str:
    """Per-class table: certified %, achieved / best verified (median, worst), gamma_opt /
    best verified (worst), ||K|| (median, LMI vs slycot, as returned and balanced), K's
    fastest pole over the plant's (median), time ratio to slycot (median), and how many LMI
    controllers came from the smallest-controller solve ("min_norm")."""
    head = (f"{'class':<15}{'plants':>7}{'LMI cert':>9}{'slycot ok':>10}{'ach/best med':>13}"
            f"{'worst':>8}{'g_opt/best max':>15}{'||K|| LMI':>11}{'slycot':>9}{'bal LMI':>9}{'slycot':>9}"
            f"{'K pole/P':>9}{'t/slycot':>9}{'min_norm':>9}")
    lines = [head]
    for kind in dict.fromkeys(r.kind for r in rows):
        rs = [r for r in rows if r.kind == kind]
        cert = sum(r.lmi_certified for r in rs)
        ok = sum(math.isfinite(r.slycot_norm) for r in rs)
        ratio = [r.lmi_norm / r.best for r in rs if r.lmi_certified]
        gap = [r.lmi_gamma_opt / r.best for r in rs if math.isfinite(r.best) and math.isfinite(r.lmi_gamma_opt)]
        tr = [r.lmi_time / r.slycot_time for r in rs if math.isfinite(r.slycot_norm) and r.slycot_time > 0]
        lines.append(f"{kind:<15}{len(rs):>7}{100 * cert / len(rs):>8.0f}%{ok:>10}{_median(ratio):>13.4f}"
                     f"{_worst(ratio):>8.4f}{_worst(gap):>15.5f}{_median([r.lmi_k_norm for r in rs]):>11.3g}"
                     f"{_median([r.slycot_k_norm for r in rs]):>9.3g}"
                     f"{_median([r.lmi_k_norm_balanced for r in rs]):>9.3g}"
                     f"{_median([r.slycot_k_norm_balanced for r in rs]):>9.3g}"
                     f"{_median([r.lmi_pole_ratio for r in rs]):>9.3g}{_median(tr):>9.2f}"
                     f"{sum(r.lmi_reconstruction == 'min_norm' for r in rs):>6}/{len(rs)}")
    for r in rows:
        if r.error and (not r.lmi_certified or "lmi" in r.error):
            lines.append(f"  {r.kind} n={r.n}: {r.error}")
        if r.lmi_note:
            lines.append(f"  {r.kind} n={r.n}: central controller: {r.lmi_note[:200]}")
    return "\n".join(lines)
