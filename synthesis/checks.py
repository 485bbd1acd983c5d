"""Pre-solve checks for H-infinity synthesis and the synthesis error classes.

A generalized plant ``P`` (python-control ``StateSpace``) is partitioned the
MATLAB / python-control way: the last ``ncon`` inputs are the controls ``u``,
the last ``nmeas`` outputs the measurements ``y``::

    dx/dt = A x + B1 w + B2 u
    z     = C1 x + D11 w + D12 u
    y     = C2 x + D21 w + D22 u

Every check raises an error a user can act on: argument errors are
``ValueError`` naming the argument; a plant that no controller can stabilize
raises `PlantError` (also a ``ValueError``) naming the mode. Conditions under
which the LMI still solves but the Riccati method does not (imaginary-axis
zeros of ``(A, B2, C1, D12)`` or ``(A, B1, C2, D21)``, rank-deficient ``D12`` /
``D21``) are reported as a `SynthesisWarning`, not an error: the LMI
formulation does not need the regularity assumptions, but near such zeros the
optimal controller tends to be fast and large, which the back-off step of
`synthesis.hinfsyn` is there to tame.
"""

from __future__ import annotations

import contextvars
import warnings
from dataclasses import dataclass
from numbers import Integral

import control
import numpy as np
import scipy.linalg as sla

__all__ = [
    "SynthesisError",
    "PlantError",
    "InfeasibleError",
    "NumericalError",
    "SolverTimeLimitError",
    "CertificationError",
    "SynthesisWarning",
    "PlantPartition",
    "partition_plant",
    "check_stabilizable_detectable",
    "check_imaginary_axis_zeros",
    "regularity",
    "UnstableControllerError",
    "DESIGN_LABEL",
    "unstable_poles",
    "warn_unstable_controller",
    "fixed_modes",
    "check_region_fixed_modes",
]


class SynthesisError(RuntimeError):
    """Base class of every error raised by H-infinity synthesis."""


class PlantError(SynthesisError, ValueError):
    """The generalized plant admits no stabilizing controller (not stabilizable
    by ``u`` or not detectable from ``y``), or violates a method's assumption."""


class InfeasibleError(SynthesisError):
    """The LMI is infeasible (e.g. a target ``gamma`` below the achievable level)."""


class NumericalError(SynthesisError):
    """The solver or the controller reconstruction failed numerically."""


class SolverTimeLimitError(NumericalError):
    """The solver stopped at its time limit before converging."""


class CertificationError(SynthesisError):
    """A controller failed the independent closed-loop certificate.

    Attributes
    ----------
    certificate : synthesis.certificate.Certificate or None
        The failed certificate, with every number it computed.
    """

    def __init__(self, message, certificate=None):
        super().__init__(message)
        self.certificate = certificate


class UnstableControllerError(SynthesisError):
    """``stable_controller=True`` and no stable controller was found (what was tried is
    in the message)."""


class SynthesisWarning(UserWarning):
    """A condition that does not stop the LMI method but deserves attention."""


#: What the unstable-controller warning calls the problem being solved: set by
#: `synthesis.design.synthesize` to the design's name and file for the duration of its solve.
DESIGN_LABEL: contextvars.ContextVar[str] = contextvars.ContextVar("design_label", default="")


def unstable_poles(K) -> int:
    """Number of poles of the controller K (a StateSpace) with a positive real part."""
    A = np.asarray(K.A, dtype=float)
    if A.size == 0:
        return 0
    return int(np.sum(np.linalg.eigvals(A).real > 0))


def warn_unstable_controller(K, function: str, stacklevel: int = 3) -> None:
    """SynthesisWarning if K is unstable: certified in lft(P, K), but around a saturating
    or switched actuator (a semi-active damper clips the force) an unstable K is not safe."""
    count = unstable_poles(K)
    if not count:
        return
    label = DESIGN_LABEL.get()
    where = f"{label}: " if label else ""
    top = float(np.linalg.eigvals(np.asarray(K.A, dtype=float)).real.max())
    warnings.warn(
        f"{where}{function}: the controller K has {count} unstable pole(s) (largest real part "
        f"{top:.4g} 1/s). It is certified in the linear loop lft(P, K), but around a saturating "
        f"actuator (a semi-active damper clips the force) an unstable K is not safe. Remedy: "
        f"stable_controller=True (in a weights file: solver: {{stable_controller: true}}), which "
        f"re-solves with the other controller feedthrough and at raised levels until K is "
        f"stable, or feedthrough='free'", SynthesisWarning, stacklevel=stacklevel)


@dataclass(frozen=True)
class PlantPartition:
    """Partitioned real matrices of a continuous-time generalized plant.

    Shapes: ``A`` (n, n), ``B1`` (n, nw), ``B2`` (n, nu), ``C1`` (nz, n),
    ``C2`` (ny, n), ``D11`` (nz, nw), ``D12`` (nz, nu), ``D21`` (ny, nw),
    ``D22`` (ny, nu).
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    @property
    def n(self) -> int:
        """Number of plant states."""
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        """Number of exogenous inputs ``w``."""
        return self.B1.shape[1]

    @property
    def nu(self) -> int:
        """Number of control inputs ``u``."""
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        """Number of performance outputs ``z``."""
        return self.C1.shape[0]

    @property
    def ny(self) -> int:
        """Number of measured outputs ``y``."""
        return self.C2.shape[0]

    def replace(self, **changes) -> "PlantPartition":
        """Return a copy with some matrices replaced."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(changes)
        return PlantPartition(**fields)


def _check_count(value, name: str, upper: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    value = int(value)
    if value < 1 or value >= upper:
        raise ValueError(
            f"{name}={value} is out of range: P has {upper} {what}, and at least "
            f"one must remain for the exogenous/performance channel "
            f"(expected 1 <= {name} <= {upper - 1})"
        )
    return value


def partition_plant(P, nmeas, ncon) -> PlantPartition:
    """Validate a generalized plant and split it into its blocks.

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant (``dt`` 0 or None), at least one state.
    nmeas : int
        Number of measurements ``y`` (the last ``nmeas`` outputs of ``P``).
    ncon : int
        Number of controls ``u`` (the last ``ncon`` inputs of ``P``).

    Returns
    -------
    PlantPartition

    Raises
    ------
    ValueError
        Wrong type, discrete time, dimension mismatch or non-finite entries,
        with the argument named.
    """
    if isinstance(P, control.TransferFunction):
        P = control.ss(P)
    if not isinstance(P, control.StateSpace):
        raise ValueError(f"P must be a control.StateSpace, got {type(P).__name__}")
    if P.dt not in (0, None):
        raise ValueError(f"P must be continuous time (dt=0), got dt={P.dt!r}")
    nmeas = _check_count(nmeas, "nmeas", P.noutputs, "outputs")
    ncon = _check_count(ncon, "ncon", P.ninputs, "inputs")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    if A.shape[0] == 0:
        raise ValueError("P must have at least one state (static plants are not supported)")
    for label, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        bad = ~np.isfinite(M)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise ValueError(
                f"P.{label} has {int(bad.sum())} non-finite entries "
                f"(first at [{i}, {j}] = {M[i, j]!r}); all entries must be finite"
            )
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    return PlantPartition(
        A=A.copy(),
        B1=B[:, :nw].copy(),
        B2=B[:, nw:].copy(),
        C1=C[:nz, :].copy(),
        C2=C[nz:, :].copy(),
        D11=D[:nz, :nw].copy(),
        D12=D[:nz, nw:].copy(),
        D21=D[nz:, :nw].copy(),
        D22=D[nz:, nw:].copy(),
    )


def _critical_eigenvalues(A: np.ndarray, axis_tol: float) -> np.ndarray:
    """Eigenvalues of A in the closed right half plane (within ``axis_tol``)."""
    lam = np.linalg.eigvals(A)
    scale = np.maximum(1.0, np.abs(lam))
    return lam[lam.real >= -axis_tol * scale]


def _pbh_measure(A: np.ndarray, lam: complex, M: np.ndarray, left: bool) -> float:
    """Scale-invariant PBH measure of the mode ``lam`` for input matrix ``M``
    (``left=True``: controllability by ``B = M``) or output matrix
    (``left=False``: observability by ``C = M``).

    With ``W`` an orthonormal basis of the left (right) null space of
    ``A - lam I`` (its near-zero singular vectors), the mode is controllable
    iff ``W^H B`` has full row rank (observable iff ``C W`` has full column
    rank). Returns ``sigma_min(W^H B) / ||B||`` (resp. ``C W``), 0 if the
    null space is larger than the number of channels. Unlike
    ``sigma_min([A - lam I, B]) / ||[A, B]||`` it does not fall to ~1e-12
    when B is tiny next to A in the chosen units.
    """
    n = A.shape[0]
    norm_m = np.linalg.norm(M, 2) if M.size else 0.0
    if norm_m == 0.0:
        return 0.0
    U, sv, Vh = np.linalg.svd(A - lam * np.eye(n))
    g = max(1, int(np.sum(sv <= 1e-8 * max(1.0, sv[0]))))
    channels = M.shape[1] if left else M.shape[0]
    if g > channels:
        return 0.0
    P = U[:, -g:].conj().T @ M if left else M @ Vh[-g:, :].conj().T
    return float(np.linalg.svd(P, compute_uv=False)[-1] / norm_m)


def check_stabilizable_detectable(data: PlantPartition, *, rank_tol: float = 1e-8,
                                  axis_tol: float = 1e-9) -> None:
    """PBH test of stabilizability of (A, B2) and detectability of (A, C2).

    Each eigenvalue ``lam`` of ``A`` with ``Re(lam) >= -axis_tol*max(1, |lam|)``
    must be controllable from u and observable from y: with ``W`` the left
    (``V`` the right) eigenspace of ``lam``, ``sigma_min(W^H B2) / ||B2||``
    and ``sigma_min(C2 V) / ||C2||`` must exceed ``rank_tol`` (a
    scale-invariant form of ``rank [A - lam I, B2] = n``).

    Raises
    ------
    PlantError
        Naming the offending eigenvalue and the measure found.
    """
    for lam in _critical_eigenvalues(data.A, axis_tol):
        m_b = _pbh_measure(data.A, lam, data.B2, left=True)
        if m_b <= rank_tol:
            raise PlantError(
                f"(A, B2) is not stabilizable: the mode at s = {lam:.6g} is not "
                f"controllable from u (PBH: sigma_min(W' B2) / ||B2|| = {m_b:.3g} <= "
                f"rank_tol = {rank_tol:g}, W its left eigenvectors). No controller can "
                f"stabilize it; check the control inputs (ncon) and the weights."
            )
        m_c = _pbh_measure(data.A, lam, data.C2, left=False)
        if m_c <= rank_tol:
            raise PlantError(
                f"(A, C2) is not detectable: the mode at s = {lam:.6g} is not "
                f"observable from y (PBH: sigma_min(C2 V) / ||C2|| = {m_c:.3g} <= "
                f"rank_tol = {rank_tol:g}, V its right eigenvectors). No controller can "
                f"stabilize it; check the measurements (nmeas) and unstable weights."
            )


def fixed_modes(data: PlantPartition, *, rank_tol: float = 1e-8) -> np.ndarray:
    """Eigenvalues of A that are closed-loop poles for every controller: not controllable
    from u or not observable from y (PBH measure as in `check_stabilizable_detectable`),
    e.g. the poles of a performance weight that the measurements do not see."""
    lam = np.linalg.eigvals(data.A) if data.n else np.zeros(0, dtype=complex)
    fixed = [l for l in lam
             if _pbh_measure(data.A, l, data.B2, left=True) <= rank_tol
             or _pbh_measure(data.A, l, data.C2, left=False) <= rank_tol]
    return np.array(fixed, dtype=complex)


def check_region_fixed_modes(data: PlantPartition, region, *, rank_tol: float = 1e-8) -> None:
    """InfeasibleError if a fixed mode (`fixed_modes`) lies outside the pole region: no
    controller moves it, so the region LMI is infeasible (Clarabel reports that as a
    numerical failure, not as infeasibility: measured on quarter_car_mixed.yaml with
    max_magnitude 600, whose force weight has its pole at -6538 rad/s)."""
    if region is None:
        return
    fixed = fixed_modes(data, rank_tol=rank_tol)
    bad = region.violations(fixed)
    if bad:
        outside = [l for l in fixed if region.violations(np.array([l]))]
        listed = ", ".join(f"{l:.6g}" for l in outside[:6])
        raise InfeasibleError(
            f"pole_region cannot be met: the closed loop keeps the plant's fixed poles at "
            f"s = {listed} (not controllable from u or not observable from y, e.g. a weight "
            f"filter's own poles), and {'; '.join(bad)}. No controller moves them: widen the "
            f"region or move those poles (e.g. the weight's corner).")


def _typical_frequency(A: np.ndarray) -> float:
    lam = np.abs(np.linalg.eigvals(A))
    lam = lam[lam > 0]
    return float(np.exp(np.mean(np.log(lam)))) if lam.size else 1.0


def _normal_rank_deficient(A, B, C, D, rank_tol: float, rng) -> bool:
    """True if the pencil [[A - sI, B], [C, D]] lacks full (column if tall, row
    if wide) rank at every s, i.e. G(s) = C (sI - A)^-1 B + D does.

    Tested at two random points of the typical modulus of eig(A), on G with
    normalized columns (tall) or rows (wide), so that the test does not
    depend on the units of the channels (the pencil itself can have
    sigma_min / sigma_max ~ 1e-9 at every s on a well-posed suspension plant).
    A zero column / row of G means that channel is dead: deficient.
    """
    p, m = C.shape[0], B.shape[1]
    tall = p >= m
    w0 = _typical_frequency(A)
    n = A.shape[0]
    for _ in range(2):
        s0 = w0 * np.exp(1j * rng.uniform(0.3, 1.3))
        G = C @ np.linalg.solve(s0 * np.eye(n) - A, B) + D
        norms = np.linalg.norm(G, axis=0 if tall else 1)
        if np.any(norms <= rank_tol * max(norms.max(), np.finfo(float).tiny)):
            continue
        G = G / norms[None, :] if tall else G / norms[:, None]
        sv = np.linalg.svd(G, compute_uv=False)
        if sv[-1] > rank_tol * sv[0]:
            return False
    return True


def _imaginary_zeros(A, B, C, D, rank_tol: float, axis_tol: float, rng) -> list[complex] | None:
    """Zeros on the imaginary axis of the tall or wide system (A, B, C, D),
    or None if its pencil is rank deficient at every s.

    The Rosenbrock pencil is squared by a random projection (its zeros are a
    superset of the true ones); a candidate near the axis is a zero if the
    smallest singular value of the original pencil at ``s = j w`` is tiny
    compared with its value at ``j w`` shifted by 1 % of ``max(|w|, w0)``
    (a zero makes it vanish; scale-invariant, unlike an absolute threshold).
    """
    if _normal_rank_deficient(A, B, C, D, rank_tol, rng):
        return None
    n = A.shape[0]
    R = np.vstack([np.hstack([A, B]), np.hstack([C, D])])
    E = np.zeros_like(R)
    E[:n, :n] = np.eye(n)
    rows, cols = R.shape
    if rows > cols:
        T = rng.standard_normal((cols, rows))
        Rs, Es = T @ R, T @ E
    elif cols > rows:
        T = rng.standard_normal((cols, rows))
        Rs, Es = R @ T, E @ T
    else:
        Rs, Es = R, E
    cand = sla.eigvals(Rs, Es)
    cand = cand[np.isfinite(cand)]
    w0 = _typical_frequency(A)

    def sigma_min(s):
        return np.linalg.svd(R - s * E, compute_uv=False)[-1]

    found = []
    for s in cand:
        if abs(s.real) > (axis_tol + 1e-6) * max(1.0, abs(s)):
            continue
        jw = 1j * s.imag
        shift = 1e-2 * max(abs(s.imag), w0)
        reference = min(sigma_min(jw + shift), sigma_min(jw + 1j * shift))
        if sigma_min(jw) <= 1e-4 * reference and not any(abs(jw - z) < shift for z in found):
            found.append(jw)
    return found


def check_imaginary_axis_zeros(data: PlantPartition, *, rank_tol: float = 1e-8,
                               axis_tol: float = 1e-9, warn: bool = True) -> dict:
    """Find imaginary-axis zeros of (A, B2, C1, D12) and (A, B1, C2, D21).

    These violate the assumptions of the Riccati (Glover-Doyle) formulas, not
    those of the LMI; the LMI still solves, but the optimum may not be
    attained. Reported as `SynthesisWarning` when ``warn``.

    Returns
    -------
    dict
        ``{"control": [...], "measurement": [...]}`` lists of zeros ``j*omega``,
        or None for a system whose pencil is rank deficient at every s.
    """
    rng = np.random.default_rng(0)
    found = {
        "control": _imaginary_zeros(data.A, data.B2, data.C1, data.D12, rank_tol, axis_tol, rng),
        "measurement": _imaginary_zeros(data.A, data.B1, data.C2, data.D21, rank_tol, axis_tol, rng),
    }
    if warn:
        labels = {"control": "(A, B2, C1, D12)", "measurement": "(A, B1, C2, D21)"}
        for key, zeros in found.items():
            if zeros is None:
                what = ("some control direction reaches neither the state nor z"
                        if key == "control" else
                        "some measurement direction sees neither the state nor w")
                warnings.warn(
                    f"{labels[key]} is rank deficient at every s ({what}); the LMI method "
                    f"still applies, the Riccati method does not", SynthesisWarning, stacklevel=3)
            elif zeros:
                freqs = ", ".join(f"{z.imag:.4g}" for z in zeros[:5])
                warnings.warn(
                    f"{labels[key]} has zeros on the imaginary axis at omega = {freqs} "
                    f"rad/s; the LMI method still applies (the Riccati method does "
                    f"not), but the optimal controller may be large and fast",
                    SynthesisWarning,
                    stacklevel=3,
                )
    return found


def regularity(data: PlantPartition, *, rank_tol: float = 1e-8) -> dict:
    """Rank of ``D12`` and ``D21`` against what the Riccati method requires.

    Returns
    -------
    dict
        ``rank_D12``, ``rank_D21`` and ``regular`` (True iff ``D12`` has full
        column rank and ``D21`` full row rank).
    """
    def rank(M):
        if M.size == 0:
            return 0
        s = np.linalg.svd(M, compute_uv=False)
        return int(np.sum(s > rank_tol * max(1.0, s[0]))) if s.size else 0

    r12, r21 = rank(data.D12), rank(data.D21)
    return {"rank_D12": r12, "rank_D21": r21,
            "regular": r12 == data.nu and r21 == data.ny}
