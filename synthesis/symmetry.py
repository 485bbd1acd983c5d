"""Left/right mirror symmetry of a vehicle's generalized plant: an exact split in two halves.

A vehicle whose centre of gravity lies on the centreline, with identical left
and right corners and identical left/right weights, has a generalized plant
``P`` that commutes with the mirror (swap every left corner with its right
twin, flip the sign of roll). In the coordinates, per axle ``i`` and for
every per-corner channel (road inputs, damper forces, noises, per-corner
performance outputs, measurements, wheel and weight states)::

    s = (L + R) / sqrt(2)     (symmetric, heave-pitch)
    a = (L - R) / sqrt(2)     (antisymmetric, roll-warp)

and with the CG heave and pitch channels in the symmetric half and roll in
the antisymmetric half, ``P`` is exactly block diagonal:
``P = T_out^T blkdiag(P_s, P_a) T_in`` with orthogonal ``T_in``, ``T_out``
(the states change by a similarity). `split_mirror` finds and verifies
this; `hinfsyn_mirror` solves each half with the LMI core
(`synthesis.lmi.solve_lmi`), assembles ``K = T_u^T blkdiag(K_s, K_a) T_y``
and certifies the assembled ``K`` on the *full* plant with the independent
certificate (`synthesis.certificate`).

How the symmetry is found
-------------------------
Channels pair by name: a corner token ``<axle>L`` / ``<axle>R`` (``x_r_2L``
<-> ``x_r_2R``, ``W_z_x_def_3L_x0`` <-> ``W_z_x_def_3R_x0``); a channel
without one (``z_a_heave``, ``plant_phi``) is its own mirror image with a
sign ``+1`` (symmetric) or ``-1`` (antisymmetric) that is *computed*, not
guessed from its name: the involution ``S`` with ``S_x A = A S_x``,
``S_x B = B S_in``, ``C S_x = S_out C``, ``D S_in = S_out D`` is linear in
its unknown entries (the signs of the unpaired channels and one entry per
state, which also absorbs any diagonal state scaling of ``P``), so it is a
small least-squares problem. A plant that is not symmetric leaves a
residual; the channels whose transfer functions break the mirror are then
named in the error (and the likely cause: a lateral CG offset, or unequal
left/right weights).

Why the split is optimal
------------------------
Orthogonal changes of ``w`` and ``z`` leave ``||T_zw||_inf`` unchanged, and a
state similarity leaves the transfer function unchanged, so with a
block-diagonal ``K`` the closed loop is ``blkdiag(T_s, T_a)`` up to
orthogonal factors and its norm is ``max(||T_s||, ||T_a||)``; solving each
half optimally gives ``gamma = max(gamma_s, gamma_a)``. No coupled
controller does better: the closed loops achievable by stabilizing
controllers form an affine set ``T1 + T2 Q T3`` in the Youla parameter ``Q``
(stable), the mirror ``M`` (``T -> J_z T J_w``, orthogonal ``J``) maps it to
itself because ``P`` is mirror invariant, and the norm is convex and mirror
invariant; so for any achievable ``T``, ``(T + M(T)) / 2`` is achievable
(with ``Q`` averaged) and has a norm no larger. It commutes with the mirror,
so in the ``s``/``a`` coordinates it is block diagonal, i.e. it is the
closed loop of the two halves under a decoupled controller. Hence the
optimum over all controllers equals ``max(gamma_s*, gamma_a*)``, and since
full order suffices for each half, the block-diagonal controller of order
``n_s + n_a = n`` is a full-order optimum of the whole problem.
"""

from __future__ import annotations

import math
import re
import time
import types
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import control
import numpy as np
from threadpoolctl import threadpool_limits

from .certificate import certify_closed_loop
from .checks import (
    CertificationError,
    SynthesisWarning,
    check_imaginary_axis_zeros,
    check_stabilizable_detectable,
    partition_plant,
    warn_unstable_controller,
)

__all__ = [
    "HalfPlant",
    "MirrorSplit",
    "MirrorHalfDesign",
    "MirrorDesign",
    "SymmetryError",
    "split_mirror",
    "assemble_controller",
    "hinfsyn_mirror",
    "mirror_name",
]

#: A corner token in a signal name: axle number and side, delimited by ``_`` or the ends.
_CORNER = re.compile(r"(?<![^_])(\d+)([LR])(?![^_])")


class SymmetryError(ValueError):
    """The generalized plant is not left/right mirror symmetric (or its mirror cannot be found).

    Attributes
    ----------
    channels : tuple of str
        Channels (P's input/output names) whose transfer functions break the
        mirror, worst first (may be empty when the cause is structural).
    """

    def __init__(self, message: str, channels: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.channels = tuple(channels)


def mirror_name(name: str) -> str:
    """Name of the mirror-image channel: every corner token ``<i>L`` <-> ``<i>R``.

    ``mirror_name("w_x_r_2L") == "w_x_r_2R"``; a name without a corner token is its own image.
    """
    return _CORNER.sub(lambda m: m.group(1) + ("R" if m.group(2) == "L" else "L"), name)


def _half_name(name: str, half: str) -> str:
    """``w_x_r_2L`` -> ``w_x_r_2s`` (symmetric) / ``w_x_r_2a`` (antisymmetric); unpaired names unchanged."""
    tag = "s" if half == "symmetric" else "a"
    return _CORNER.sub(lambda m: m.group(1) + tag, name)


# ----------------------------------------------------------------------------- records
@dataclass(frozen=True)
class HalfPlant:
    """One half of a mirror-split generalized plant.

    Attributes
    ----------
    name : str
        ``"symmetric"`` (heave-pitch) or ``"antisymmetric"`` (roll-warp).
    P : control.StateSpace
        The half's generalized plant, inputs ``[w_h; u_h]``, outputs
        ``[z_h; y_h]``; a paired channel ``x_2L``/``x_2R`` appears as
        ``x_2s`` = (L + R)/sqrt(2) or ``x_2a`` = (L - R)/sqrt(2).
    nmeas, ncon : int
        Measurements and controls of the half (either may be 0).
    """

    name: str
    P: control.StateSpace
    nmeas: int
    ncon: int


@dataclass(frozen=True)
class MirrorSplit:
    """A generalized plant in mirror coordinates (see the module docstring).

    With ``v = input_transform @ [w; u]``, ``e = output_transform @ [z; y]``
    and ``x = state_transform @ xi``, the transformed plant
    (:attr:`transformed`) is block diagonal: coordinates ordered
    ``[w_s, w_a, u_s, u_a]``, ``[z_s, z_a, y_s, y_a]``, ``[xi_s, xi_a]``.

    Attributes
    ----------
    P : control.StateSpace
        The full generalized plant.
    nmeas, ncon : int
        Its partition.
    symmetric, antisymmetric : HalfPlant
        The halves.
    input_transform : ndarray, shape (n_in, n_in)
        Orthogonal ``T_in``.
    output_transform : ndarray, shape (n_out, n_out)
        Orthogonal ``T_out``.
    state_transform : ndarray, shape (n, n)
        ``T_x`` (orthogonal when P's states are unscaled; a diagonal state
        scaling of P makes it a scaled orthogonal matrix).
    control_transform : ndarray, shape (ncon, ncon)
        ``T_u``: ``[u_s; u_a] = T_u u``.
    measurement_transform : ndarray, shape (nmeas, nmeas)
        ``T_y``: ``[y_s; y_a] = T_y y``.
    transformed : control.StateSpace
        P in the mirror coordinates (its off-diagonal blocks are at most
        :attr:`coupling` relative to the blocks' norms).
    coupling : float
        Largest relative off-diagonal block of the transformed plant (round-off size).
    state_sizes : tuple of int
        ``(n_s, n_a)``.
    """

    P: control.StateSpace
    nmeas: int
    ncon: int
    symmetric: HalfPlant
    antisymmetric: HalfPlant
    input_transform: np.ndarray
    output_transform: np.ndarray
    state_transform: np.ndarray
    control_transform: np.ndarray
    measurement_transform: np.ndarray
    transformed: control.StateSpace
    coupling: float
    state_sizes: tuple

    @property
    def halves(self) -> tuple[HalfPlant, HalfPlant]:
        """``(symmetric, antisymmetric)``."""
        return (self.symmetric, self.antisymmetric)


@dataclass(frozen=True)
class MirrorHalfDesign:
    """The LMI design of one half.

    Attributes
    ----------
    half : HalfPlant
    K : control.StateSpace
        Controller of the half (``u_h = K y_h``); a static zero gain when the
        half has no control or no measurement (nothing to feed back), or when
        K = 0 is optimal (A stable and the disturbances reach z only through
        u, e.g. a roll half penalizing nothing but the force: gamma = 0).
    gamma : float
        Level the LMI guarantees for the half (the open-loop norm for a half
        solved by K = 0; 0 when its ``T_zw`` is identically 0).
    gamma_opt : float or None
        Minimum of the half's LMI (None with a target gamma or for an open
        half; the exact optimum 0 for a half where K = 0 is optimal).
    design : synthesis.lmi.LmiDesign or None
        What `synthesis.lmi.solve_lmi` returned (None when no LMI was needed).
    wall_time : float
        [s] checks, LMI solves and reconstruction of this half.
    """

    half: HalfPlant
    K: control.StateSpace
    gamma: float
    gamma_opt: float | None
    design: object
    wall_time: float


@dataclass(frozen=True)
class MirrorDesign:
    """Outcome of `hinfsyn_mirror`.

    Attributes
    ----------
    result : synthesis.hinfsyn.HinfResult
        The assembled, certified controller in the form `synthesis.hinfsyn`
        returns (``K`` named after P's measurements and controls,
        ``certified_norm`` of the full closed loop); its ``options`` record
        ``structure="mirror"``.
    split : MirrorSplit
    symmetric, antisymmetric : MirrorHalfDesign
    split_time, certify_time : float
        [s] finding the mirror, certifying the assembled K on the full plant.
    """

    result: object
    split: MirrorSplit
    symmetric: MirrorHalfDesign
    antisymmetric: MirrorHalfDesign
    split_time: float
    certify_time: float

    @property
    def gamma_symmetric(self) -> float:
        return self.symmetric.gamma

    @property
    def gamma_antisymmetric(self) -> float:
        return self.antisymmetric.gamma


# ----------------------------------------------------------------------------- pairing
def _pairing(labels: Sequence[str], what: str) -> np.ndarray:
    """Index of each label's mirror image within ``labels`` (itself when unpaired)."""
    index = {label: i for i, label in enumerate(labels)}
    if len(index) != len(labels):
        seen: set[str] = set()
        duplicate = next(label for label in labels if label in seen or seen.add(label))
        raise SymmetryError(f"{what} names must be unique to pair left and right channels; "
                            f"{duplicate!r} appears twice")
    partner = np.empty(len(labels), dtype=int)
    for i, label in enumerate(labels):
        image = mirror_name(label)
        if image not in index:
            raise SymmetryError(
                f"{what} {label!r} has no mirror image {image!r}: a left/right split needs every "
                f"per-corner channel on both sides (e.g. 'corners: all' or both corners of an axle)",
                (label,))
        partner[i] = index[image]
    return partner


def _group_pairing(labels: Sequence[str], groups: Sequence[tuple[str, int, int]]) -> np.ndarray:
    """Pairing checked group by group (w, u / z, y): a mirror must not cross a partition."""
    partner = np.empty(len(labels), dtype=int)
    for what, start, stop in groups:
        partner[start:stop] = start + _pairing(list(labels[start:stop]), what)
    return partner


# ----------------------------------------------------------------------------- the involution
@dataclass(frozen=True)
class _Involution:
    state_partner: np.ndarray
    state_value: np.ndarray      # S_x[i, partner[i]]
    in_partner: np.ndarray
    in_sign: np.ndarray          # S_in[i, partner[i]]: 1 for pairs, +-1 for unpaired channels
    out_partner: np.ndarray
    out_sign: np.ndarray


def _matrix(partner: np.ndarray, value: np.ndarray) -> np.ndarray:
    S = np.zeros((partner.size, partner.size))
    S[np.arange(partner.size), partner] = value
    return S


def _fit_involution(A, B, C, D, sp, ip, op) -> _Involution:
    """Least-squares fit of the mirror involution's free entries (module docstring).

    Unknowns: ``S_x[i, sp[i]]`` for every state, and the sign of every unpaired
    input and output. Paired channels are swapped with sign +1 (that is the
    definition of the mirror), which makes the system inhomogeneous.
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    free_in = np.flatnonzero(ip == np.arange(m))
    free_out = np.flatnonzero(op == np.arange(p))
    n_unknowns = n + free_in.size + free_out.size
    col_in = np.full(m, -1)
    col_in[free_in] = n + np.arange(free_in.size)
    col_out = np.full(p, -1)
    col_out[free_out] = n + free_in.size + np.arange(free_out.size)

    rows: list[np.ndarray] = []
    rhs: list[np.ndarray] = []

    def block(n_rows, n_cols, scale):
        return np.zeros((n_rows * n_cols, n_unknowns)), np.zeros(n_rows * n_cols), 1.0 / scale

    def norm(M):
        value = np.linalg.norm(M)
        return value if value > 0 else 1.0

    # S_x A - A S_x = 0, entry (i, k): v_i A[sp_i, k] - A[i, sp_k] v_{sp_k}
    M, r, w = block(n, n, norm(A))
    i, k = np.divmod(np.arange(n * n), n)
    np.add.at(M, (np.arange(n * n), i), w * A[sp[i], k])
    np.add.at(M, (np.arange(n * n), sp[k]), -w * A[i, sp[k]])
    rows.append(M), rhs.append(r)

    # S_x B - B S_in = 0, entry (i, j): v_i B[sp_i, j] - B[i, ip_j] s_{ip_j}
    M, r, w = block(n, m, norm(B))
    i, j = np.divmod(np.arange(n * m), m)
    e = np.arange(n * m)
    np.add.at(M, (e, i), w * B[sp[i], j])
    unknown = col_in[ip[j]] >= 0
    np.add.at(M, (e[unknown], col_in[ip[j]][unknown]), -w * B[i, ip[j]][unknown])
    r[~unknown] = w * B[i, ip[j]][~unknown]
    rows.append(M), rhs.append(r)

    # C S_x - S_out C = 0, entry (o, k): C[o, sp_k] v_{sp_k} - t_o C[op_o, k]
    M, r, w = block(p, n, norm(C))
    o, k = np.divmod(np.arange(p * n), n)
    e = np.arange(p * n)
    np.add.at(M, (e, sp[k]), w * C[o, sp[k]])
    unknown = col_out[o] >= 0
    np.add.at(M, (e[unknown], col_out[o][unknown]), -w * C[op[o], k][unknown])
    r[~unknown] = w * C[op[o], k][~unknown]
    rows.append(M), rhs.append(r)

    # S_out D - D S_in = 0, entry (o, j): t_o D[op_o, j] - D[o, ip_j] s_{ip_j}
    M, r, w = block(p, m, norm(D))
    o, j = np.divmod(np.arange(p * m), m)
    e = np.arange(p * m)
    known_value = np.zeros(p * m)
    out_unknown = col_out[o] >= 0
    in_unknown = col_in[ip[j]] >= 0
    np.add.at(M, (e[out_unknown], col_out[o][out_unknown]), w * D[op[o], j][out_unknown])
    known_value[~out_unknown] += w * D[op[o], j][~out_unknown]
    np.add.at(M, (e[in_unknown], col_in[ip[j]][in_unknown]), -w * D[o, ip[j]][in_unknown])
    known_value[~in_unknown] -= w * D[o, ip[j]][~in_unknown]
    r[:] = -known_value
    rows.append(M), rhs.append(r)

    M = np.vstack(rows)
    r = np.concatenate(rhs)
    keep = np.any(M != 0.0, axis=1) | (r != 0.0)
    theta = np.linalg.lstsq(M[keep], r[keep], rcond=None)[0]

    in_sign = np.ones(m)
    in_sign[free_in] = _snap_sign(theta[col_in[free_in]])
    out_sign = np.ones(p)
    out_sign[free_out] = _snap_sign(theta[col_out[free_out]])
    # Re-fit the state entries with the signs fixed (exact signs make the state values exact).
    value = _fit_states(A, B, C, sp, ip, in_sign, op, out_sign)
    return _Involution(sp, value, ip, in_sign, op, out_sign)


def _snap_sign(values: np.ndarray) -> np.ndarray:
    """Signs of unpaired channels; a channel decoupled from everything (value ~0) counts as symmetric."""
    return np.where(values < -0.5, -1.0, 1.0)


def _fit_states(A, B, C, sp, ip, in_sign, op, out_sign) -> np.ndarray:
    """``S_x[i, sp[i]]`` given the channel involutions, by least squares, snapped to exact values.

    Each unknown appears in its own rows of ``S_x B = B S_in`` and
    ``C S_x = S_out C``, and in pairs in ``S_x A = A S_x``; the system is
    solved jointly. A value within 1e-12 of a power of two (times a sign) is
    snapped to it: diagonal prescalings use powers of two, and an exact
    involution makes the split block diagonal to round-off.
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    S_in = _matrix(ip, in_sign)
    S_out = _matrix(op, out_sign)
    BS = B @ S_in
    SC = S_out @ C
    scale_a = 1.0 / (np.linalg.norm(A) or 1.0)
    scale_b = 1.0 / (np.linalg.norm(B) or 1.0)
    scale_c = 1.0 / (np.linalg.norm(C) or 1.0)
    rows, rhs = [], []
    # S_x B = B S_in: row i of S_x B is v_i B[sp_i, :]
    M = np.zeros((n * m, n))
    i, j = np.divmod(np.arange(n * m), m)
    M[np.arange(n * m), i] = scale_b * B[sp[i], j]
    rows.append(M), rhs.append(scale_b * BS[i, j])
    # C S_x = S_out C: column k of C S_x is C[:, sp_k] v_{sp_k}
    M = np.zeros((p * n, n))
    o, k = np.divmod(np.arange(p * n), n)
    M[np.arange(p * n), sp[k]] = scale_c * C[o, sp[k]]
    rows.append(M), rhs.append(scale_c * SC[o, k])
    # S_x A - A S_x = 0
    M = np.zeros((n * n, n))
    i, k = np.divmod(np.arange(n * n), n)
    np.add.at(M, (np.arange(n * n), i), scale_a * A[sp[i], k])
    np.add.at(M, (np.arange(n * n), sp[k]), -scale_a * A[i, sp[k]])
    rows.append(M), rhs.append(np.zeros(n * n))
    M = np.vstack(rows)
    r = np.concatenate(rhs)
    keep = np.any(M != 0.0, axis=1) | (r != 0.0)
    value = np.linalg.lstsq(M[keep], r[keep], rcond=None)[0]
    magnitude = np.abs(value)
    with np.errstate(divide="ignore"):
        power = np.exp2(np.round(np.log2(np.where(magnitude > 0, magnitude, 1.0))))
    snap = np.abs(magnitude - power) <= 1e-12 * power
    value = np.where(snap, np.sign(value) * power, value)
    return value


def _residuals(A, B, C, D, inv: _Involution) -> dict[str, float]:
    """Relative residuals of the four commutation equations."""
    S_x = _matrix(inv.state_partner, inv.state_value)
    S_in = _matrix(inv.in_partner, inv.in_sign)
    S_out = _matrix(inv.out_partner, inv.out_sign)

    def rel(E, M):
        scale = np.linalg.norm(M)
        return float(np.linalg.norm(E) / scale) if scale > 0 else float(np.linalg.norm(E))

    return {"A": rel(S_x @ A - A @ S_x, A), "B": rel(S_x @ B - B @ S_in, B),
            "C": rel(C @ S_x - S_out @ C, C), "D": rel(S_out @ D - D @ S_in, D)}


# ----------------------------------------------------------------------------- diagnosis
def _frequency_points(A: np.ndarray) -> np.ndarray:
    """A few complex frequencies spanning the plant's modes, off the imaginary axis."""
    magnitudes = np.abs(np.linalg.eigvals(A))
    magnitudes = magnitudes[magnitudes > 0]
    low, high = (magnitudes.min(), magnitudes.max()) if magnitudes.size else (1.0, 1.0)
    omegas = np.geomspace(max(low, 1e-6), max(high, low), 7)
    return omegas * (0.05 + 1j)


def _mirror_defects(A, B, C, D, inv: _Involution):
    """Per-channel relative mirror defect of the transfer function, ``|S_out G S_in - G|``."""
    S_in = _matrix(inv.in_partner, inv.in_sign)
    S_out = _matrix(inv.out_partner, inv.out_sign)
    n = A.shape[0]
    responses = []
    for s in _frequency_points(A):
        G = C @ np.linalg.solve(s * np.eye(n) - A, B) + D
        responses.append(G)
    G = np.stack(responses)
    E = np.abs(S_out @ G @ S_in - G).max(axis=0)
    size = np.abs(G).max(axis=0)
    row = size.max(axis=1)
    col = size.max(axis=0)
    # Relative to the larger of a channel pair's scales, so unit choices do not matter.
    row = np.maximum(row, row[inv.out_partner])
    col = np.maximum(col, col[inv.in_partner])
    rel = E / np.maximum(np.sqrt(np.outer(row, col)), np.finfo(float).tiny)
    out_defect = rel.max(axis=1)
    in_defect = rel.max(axis=0)
    return float(rel.max()) if rel.size else 0.0, out_defect, in_defect


def _cause_hint(plant, bad_channels: Sequence[str]) -> str:
    """The likely cause of a broken mirror, in words."""
    offset = getattr(plant, "cg_lateral_offset", 0.0)
    if offset:
        return (f"the plant's CG has a lateral offset (cg_lateral_offset = {offset:g} m), which couples "
                f"heave and pitch with roll")
    paired = [name for name in bad_channels if mirror_name(name) != name]
    if paired:
        return (f"left and right differ: the weights (or plant parameters) of {paired[0]!r} and its mirror "
                f"{mirror_name(paired[0])!r} are not equal")
    return "left and right weights or plant parameters differ"


# ----------------------------------------------------------------------------- split
def split_mirror(P, nmeas: int, ncon: int, *, tol: float = 1e-9, plant=None) -> MirrorSplit:
    """Split a left/right mirror-symmetric generalized plant into its two halves.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant with named signals (MATLAB partition: the last
        ``ncon`` inputs are controls, the last ``nmeas`` outputs
        measurements). Per-corner channels and states carry a corner token
        ``<axle>L`` / ``<axle>R`` in their names (as
        `synthesis.design.build_generalized_plant` names them).
    nmeas, ncon : int
        Partition of P.
    tol : float
        Relative tolerance of the mirror equations and of the off-diagonal
        blocks of the transformed plant.
    plant : object, optional
        The physical plant, only to name the likely cause in the error
        (e.g. its ``cg_lateral_offset``).

    Returns
    -------
    MirrorSplit

    Raises
    ------
    SymmetryError (a ValueError)
        A channel without a mirror image, or a plant that is not mirror
        symmetric to ``tol``: the message names the channels that break the
        mirror and the likely cause.
    ValueError
        Bad arguments.
    """
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise ValueError(f"tol must be a number in (0, 1), got {tol!r}")
    data = partition_plant(P, nmeas, ncon)
    A = data.A
    B = np.hstack([data.B1, data.B2])
    C = np.vstack([data.C1, data.C2])
    D = np.block([[data.D11, data.D12], [data.D21, data.D22]])
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    nw, nz = m - ncon, p - nmeas
    labels_in = list(P.input_labels)
    labels_out = list(P.output_labels)
    labels_x = list(P.state_labels)
    ip = _group_pairing(labels_in, [("disturbance input", 0, nw), ("control input", nw, m)])
    op = _group_pairing(labels_out, [("performance output", 0, nz), ("measurement", nz, p)])
    sp = _pairing(labels_x, "state")

    inv = _fit_involution(A, B, C, D, sp, ip, op)
    residual = _residuals(A, B, C, D, inv)
    worst = max(residual.values())
    if not (worst <= tol) or np.any(np.abs(inv.state_value) < 1e-8) \
            or not np.allclose(inv.state_value * inv.state_value[sp], 1.0, rtol=1e-8, atol=0.0):
        defect, out_defect, in_defect = _mirror_defects(A, B, C, D, inv)
        if defect > tol:
            order_out = np.argsort(-out_defect)
            order_in = np.argsort(-in_defect)
            bad_out = [labels_out[i] for i in order_out if out_defect[i] > tol][:6]
            bad_in = [labels_in[i] for i in order_in if in_defect[i] > tol][:6]
            cause = _cause_hint(plant, bad_out + bad_in)
            raise SymmetryError(
                f"P is not left/right mirror symmetric: its transfer function differs from its "
                f"mirror image by up to {defect:.3g} (relative; tolerance {tol:g}). Channels that "
                f"break the mirror, worst first: outputs {', '.join(bad_out) or '-'}; inputs "
                f"{', '.join(bad_in) or '-'}. Likely cause: {cause}.", bad_out + bad_in)
        raise SymmetryError(
            f"P's transfer function is mirror symmetric (defect {defect:.3g}) but its state-space "
            f"realization is not: the states named as mirror pairs do not map onto each other "
            f"(residuals {', '.join(f'{k} {v:.3g}' for k, v in residual.items())}); the split needs "
            f"a realization whose left and right states mirror each other by name")

    # --- transforms --------------------------------------------------------
    def channel_rows(partner, sign, start, stop):
        """Rows of the orthogonal channel transform for indices [start, stop), split by half."""
        sym, anti = [], []
        size = partner.size
        for i in range(start, stop):
            j = partner[i]
            if j == i:
                row = np.zeros(size)
                row[i] = 1.0
                (sym if sign[i] > 0 else anti).append((i, row))
            elif i < j:
                plus = np.zeros(size)
                plus[[i, j]] = math.sqrt(0.5)
                minus = np.zeros(size)
                minus[i], minus[j] = math.sqrt(0.5), -math.sqrt(0.5)
                sym.append((i, plus))
                anti.append((i, minus))
        return sym, anti

    w_s, w_a = channel_rows(ip, inv.in_sign, 0, nw)
    u_s, u_a = channel_rows(ip, inv.in_sign, nw, m)
    z_s, z_a = channel_rows(op, inv.out_sign, 0, nz)
    y_s, y_a = channel_rows(op, inv.out_sign, nz, p)
    T_in = np.vstack([row for _, row in (*w_s, *w_a, *u_s, *u_a)])
    T_out = np.vstack([row for _, row in (*z_s, *z_a, *y_s, *y_a)])

    x_s, x_a = [], []
    for i in range(n):
        j = sp[i]
        if j == i:
            col = np.zeros(n)
            col[i] = 1.0
            (x_s if inv.state_value[i] > 0 else x_a).append(col)
        elif i < j:
            v = inv.state_value[i]          # S_x e_j = v e_i; eigenvectors v e_i +- e_j
            r = math.hypot(v, 1.0)
            plus = np.zeros(n)
            plus[i], plus[j] = v / r, 1.0 / r
            minus = np.zeros(n)
            minus[i], minus[j] = v / r, -1.0 / r
            x_s.append(plus)
            x_a.append(minus)
    T_x = np.column_stack(x_s + x_a)
    n_s = len(x_s)

    At = np.linalg.solve(T_x, A @ T_x)
    Bt = np.linalg.solve(T_x, B @ T_in.T)
    Ct = T_out @ C @ T_x
    Dt = T_out @ D @ T_in.T

    # index sets of the halves in the transformed coordinates
    sizes_in = [len(w_s), len(w_a), len(u_s), len(u_a)]
    sizes_out = [len(z_s), len(z_a), len(y_s), len(y_a)]
    off_in = np.cumsum([0] + sizes_in)
    off_out = np.cumsum([0] + sizes_out)
    idx_in = {"symmetric": np.r_[off_in[0]:off_in[1], off_in[2]:off_in[3]],
              "antisymmetric": np.r_[off_in[1]:off_in[2], off_in[3]:off_in[4]]}
    idx_out = {"symmetric": np.r_[off_out[0]:off_out[1], off_out[2]:off_out[3]],
               "antisymmetric": np.r_[off_out[1]:off_out[2], off_out[3]:off_out[4]]}
    idx_x = {"symmetric": np.arange(n_s), "antisymmetric": np.arange(n_s, n)}

    def rel_block(M, rows_a, cols_b):
        scale = np.linalg.norm(M)
        block = M[np.ix_(rows_a, cols_b)]
        return float(np.linalg.norm(block) / scale) if scale > 0 and block.size else 0.0

    coupling = 0.0
    for one, other in (("symmetric", "antisymmetric"), ("antisymmetric", "symmetric")):
        coupling = max(coupling,
                       rel_block(At, idx_x[one], idx_x[other]),
                       rel_block(Bt, idx_x[one], idx_in[other]),
                       rel_block(Ct, idx_out[one], idx_x[other]),
                       rel_block(Dt, idx_out[one], idx_in[other]))
    if not coupling <= tol:
        raise SymmetryError(f"the mirror transform leaves a coupling of {coupling:.3g} between the halves "
                            f"(tolerance {tol:g}); P is not mirror symmetric to that tolerance")

    names_in = [_half_name(labels_in[i], half) for half, group in
                (("symmetric", w_s), ("antisymmetric", w_a), ("symmetric", u_s), ("antisymmetric", u_a))
                for i, _ in group]
    names_out = [_half_name(labels_out[i], half) for half, group in
                 (("symmetric", z_s), ("antisymmetric", z_a), ("symmetric", y_s), ("antisymmetric", y_a))
                 for i, _ in group]
    names_x = [_half_name(labels_x[int(np.flatnonzero(col)[0])], "symmetric") for col in x_s] + \
              [_half_name(labels_x[int(np.flatnonzero(col)[0])], "antisymmetric") for col in x_a]

    transformed = control.ss(At, Bt, Ct, Dt, inputs=names_in, outputs=names_out, states=names_x,
                             name=f"{P.name}_mirror" if P.name else "mirror")

    def half(name: str, n_con: int, n_meas: int) -> HalfPlant:
        ii, oo, xx = idx_in[name], idx_out[name], idx_x[name]
        sub = control.ss(At[np.ix_(xx, xx)], Bt[np.ix_(xx, ii)], Ct[np.ix_(oo, xx)], Dt[np.ix_(oo, ii)],
                         inputs=[names_in[i] for i in ii], outputs=[names_out[i] for i in oo],
                         states=[names_x[i] for i in xx], name=f"P_{name}")
        return HalfPlant(name=name, P=sub, nmeas=n_meas, ncon=n_con)

    T_u = np.vstack([row[nw:] for _, row in (*u_s, *u_a)]) if ncon else np.zeros((0, 0))
    T_y = np.vstack([row[nz:] for _, row in (*y_s, *y_a)]) if nmeas else np.zeros((0, 0))
    return MirrorSplit(
        P=P, nmeas=nmeas, ncon=ncon,
        symmetric=half("symmetric", len(u_s), len(y_s)),
        antisymmetric=half("antisymmetric", len(u_a), len(y_a)),
        input_transform=T_in, output_transform=T_out, state_transform=T_x,
        control_transform=T_u, measurement_transform=T_y, transformed=transformed,
        coupling=coupling, state_sizes=(n_s, n - n_s))


def assemble_controller(split: MirrorSplit, K_symmetric, K_antisymmetric) -> control.StateSpace:
    """``K = T_u^T blkdiag(K_s, K_a) T_y``: the full controller from the halves' controllers.

    Parameters
    ----------
    split : MirrorSplit
    K_symmetric, K_antisymmetric : control.StateSpace
        Controllers of the halves (``u_h = K_h y_h``), inputs/outputs in the
        order of the halves' measurements/controls.

    Returns
    -------
    control.StateSpace
        Inputs P's measurements, outputs P's controls (named like P's),
        states those of ``K_s`` then ``K_a``.
    """
    blocks = []
    for K, half in ((K_symmetric, split.symmetric), (K_antisymmetric, split.antisymmetric)):
        if isinstance(K, control.TransferFunction):
            K = control.ss(K)
        if not isinstance(K, control.StateSpace):
            raise ValueError(f"K_{half.name} must be a control.StateSpace, got {type(K).__name__}")
        if K.ninputs != half.nmeas or K.noutputs != half.ncon:
            raise ValueError(f"K_{half.name} must have {half.nmeas} inputs and {half.ncon} outputs "
                             f"(the {half.name} half's measurements and controls), got "
                             f"{K.ninputs} inputs and {K.noutputs} outputs")
        blocks.append(K)
    Ks, Ka = blocks
    ns, na = Ks.nstates, Ka.nstates

    def mat(K, name, shape):
        M = np.asarray(getattr(K, name), dtype=float)
        return M.reshape(shape)

    As, Bs, Cs, Ds = (mat(Ks, k, s) for k, s in (("A", (ns, ns)), ("B", (ns, Ks.ninputs)),
                                                ("C", (Ks.noutputs, ns)), ("D", (Ks.noutputs, Ks.ninputs))))
    Aa, Ba, Ca, Da = (mat(Ka, k, s) for k, s in (("A", (na, na)), ("B", (na, Ka.ninputs)),
                                                ("C", (Ka.noutputs, na)), ("D", (Ka.noutputs, Ka.ninputs))))
    Ak = np.block([[As, np.zeros((ns, na))], [np.zeros((na, ns)), Aa]])
    Bt = np.block([[Bs, np.zeros((ns, Ka.ninputs))], [np.zeros((na, Ks.ninputs)), Ba]])
    Ct = np.block([[Cs, np.zeros((Ks.noutputs, na))], [np.zeros((Ka.noutputs, ns)), Ca]])
    Dt = np.block([[Ds, np.zeros((Ks.noutputs, Ka.ninputs))], [np.zeros((Ka.noutputs, Ks.ninputs)), Da]])
    T_u, T_y = split.control_transform, split.measurement_transform
    P = split.P
    return control.ss(Ak, Bt @ T_y, T_u.T @ Ct, T_u.T @ Dt @ T_y,
                      inputs=list(P.output_labels[-split.nmeas:]), outputs=list(P.input_labels[-split.ncon:]),
                      name="K")


# ----------------------------------------------------------------------------- synthesis
#: Options of `hinfsyn_mirror` passed to `synthesis.lmi.solve_lmi` for each half.
_LMI_OPTIONS = ("gamma", "backoff", "pole_region", "cap_factor", "formulation", "scale",
                "solver_options", "time_limit")


def _zero_controller(half: HalfPlant) -> control.StateSpace:
    return control.ss(np.zeros((0, 0)), np.zeros((0, half.nmeas)), np.zeros((half.ncon, 0)),
                      np.zeros((half.ncon, half.nmeas)))


def _trivial_half(data) -> float | None:
    """``||G11||_inf`` if K = 0 is optimal for a half: A stable and the disturbances do
    not reach z without the controller (G11 = C1 (sI - A)^-1 B1 + D11 = 0 to round-off,
    e.g. a roll half whose only performance channel is the control force u); else None.

    Then gamma = 0 is the exact optimum and K = 0 attains it; the LMI would be asked for
    a level below its accuracy (gamma_opt ~ 1e-5 with ||X||, ||Y|| ~ 1e5), which is
    where the margin solve failed with a NumericalError.
    """
    A = data.A
    if np.linalg.eigvals(A).real.max() >= 0:
        return None
    n = A.shape[0]
    resolvent = float(control.linfnorm(control.ss(A, np.eye(n), np.eye(n), np.zeros((n, n))), tol=1e-6)[0])
    bound = np.linalg.norm(data.C1, 2) * resolvent * np.linalg.norm(data.B1, 2) + np.linalg.norm(data.D11, 2)
    if bound == 0.0:
        return 0.0
    g11 = control.ss(A, data.B1, data.C1, data.D11)
    norm = float(control.linfnorm(g11, tol=1e-10)[0])
    return norm if norm <= 1e-10 * bound else None


def _solve_half(half: HalfPlant, lmi_options: Mapping, rank_tol: float) -> MirrorHalfDesign:
    """LMI design of one half; a half without control, measurement, input or output is left open."""
    from .lmi import apply_scaling, compute_scaling, solve_lmi

    t0 = time.perf_counter()
    P = half.P
    nw, nz = P.ninputs - half.ncon, P.noutputs - half.nmeas
    if half.ncon == 0 or half.nmeas == 0 or nw == 0 or nz == 0 or P.nstates == 0:
        # Nothing to feed back (or nothing to shape): K_h = 0. The half must be stable on its own.
        poles = np.linalg.eigvals(np.asarray(P.A, dtype=float)) if P.nstates else np.zeros(0)
        if poles.size and poles.real.max() >= 0:
            raise SymmetryError(
                f"the {half.name} half has {half.ncon} controls and {half.nmeas} measurements, so no "
                f"controller acts on it, but it is unstable (max Re(eig) = {poles.real.max():.3g} 1/s)")
        gamma = 0.0
        if nw and nz:
            open_loop = control.ss(P.A, np.asarray(P.B)[:, :nw], np.asarray(P.C)[:nz, :],
                                   np.asarray(P.D)[:nz, :nw])
            gamma = float(control.linfnorm(open_loop, tol=1e-10)[0]) if P.nstates else \
                float(np.linalg.norm(np.asarray(P.D)[:nz, :nw], 2))
        return MirrorHalfDesign(half=half, K=_zero_controller(half), gamma=gamma, gamma_opt=None,
                                design=None, wall_time=time.perf_counter() - t0)
    data = partition_plant(P, half.nmeas, half.ncon)
    trivial = _trivial_half(data)
    region = lmi_options.get("pole_region")
    if trivial is not None and region is not None:
        from .lmi import PoleRegion

        region = PoleRegion.from_option(region)
        if region is not None and region.violations(np.linalg.eigvals(data.A)):
            trivial = None      # K = 0 leaves poles outside the region: the LMI must move them
    if trivial is not None:
        return MirrorHalfDesign(half=half, K=_zero_controller(half), gamma=trivial,
                                gamma_opt=None if lmi_options.get("gamma") is not None else trivial,
                                design=None, wall_time=time.perf_counter() - t0)
    scaled = apply_scaling(data, compute_scaling(data))
    try:
        check_stabilizable_detectable(scaled, rank_tol=rank_tol)
        check_imaginary_axis_zeros(scaled, rank_tol=rank_tol)
    except ValueError as error:
        raise type(error)(f"{half.name} half: {error}") from error
    design = solve_lmi(data, half.nmeas, half.ncon, **lmi_options)
    return MirrorHalfDesign(half=half, K=design.K, gamma=float(design.gamma), gamma_opt=design.gamma_opt,
                            design=design, wall_time=time.perf_counter() - t0)


def _solve_half_recorded(half: HalfPlant, lmi_options: Mapping, rank_tol: float):
    """`_solve_half` with its warnings recorded as ``(message, category)`` (they cross processes)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            design = _solve_half(half, lmi_options, rank_tol)
        except (ArithmeticError, RuntimeError) as error:
            raise type(error)(f"{half.name} half ({half.P.nstates} states, {half.ncon} controls, "
                              f"{half.nmeas} measurements): {error}") from error
    return design, [(str(w.message), w.category) for w in caught]


def _matrices(K: control.StateSpace) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))


def _half_payload(half: HalfPlant) -> tuple:
    """A half as plain arrays and names: python-control 0.10 StateSpace objects do not pickle."""
    P = half.P
    return (half.name, _matrices(P), list(P.input_labels), list(P.output_labels), list(P.state_labels),
            P.name, half.nmeas, half.ncon)


def _half_from_payload(payload: tuple) -> HalfPlant:
    name, (A, B, C, D), inputs, outputs, states, system_name, nmeas, ncon = payload
    P = control.ss(A, B, C, D, inputs=inputs, outputs=outputs, states=states, name=system_name)
    return HalfPlant(name=name, P=P, nmeas=nmeas, ncon=ncon)


def _worker(connection, half_payload: tuple, lmi_options: Mapping, rank_tol: float) -> None:
    """Worker process (spawned): solve one half, send back picklable parts."""
    import dataclasses

    try:
        half = _half_from_payload(half_payload)
        design, caught = _solve_half_recorded(half, lmi_options, rank_tol)
        lmi = design.design
        if lmi is not None:
            lmi = dataclasses.replace(lmi, K=None)
        connection.send(("ok", (_matrices(design.K), design.gamma, design.gamma_opt, lmi, design.wall_time,
                                caught)))
    except BaseException as error:  # report every failure to the parent, which re-raises it
        try:
            connection.send(("error", error))
        except Exception:
            connection.send(("error", RuntimeError(f"{type(error).__name__}: {error}")))
    finally:
        connection.close()


def _worker_context():
    """Multiprocessing context of the worker: ``spawn`` (a fresh interpreter), never ``fork``.

    Forking a process whose Clarabel / OpenBLAS / CasADi threads have started copies
    their locks in whatever state they are in; a forked worker was observed to hang at
    0 % CPU for 12 minutes. ``forkserver`` is not used either: its server preloads
    ``__main__`` (and so numpy's OpenBLAS threads) before it forks the workers.
    """
    import multiprocessing

    return multiprocessing.get_context("spawn")


def _solve_halves_threaded(halves, lmi_options: Mapping, rank_tol: float):
    """Both halves at once, the larger in a second thread (see `synthesis.lmi.CVXPY_LOCK`:
    cvxpy work is serialized, the Clarabel solves overlap). One Clarabel thread per half.

    The smaller half starts when the larger one is about to call Clarabel for the first
    time (`synthesis.lmi.SOLVER_STARTING`), or has ended: until then the larger half's
    Riccati iteration, cvxpy canonicalization and Clarabel set-up (which holds the GIL)
    ran interleaved with the smaller half's and took 0.95 s instead of 0.52 s on the 6-axle
    plant, all of it on the critical path. Each half computes what it did before (same
    controller bit for bit); only the interleaving changes.

    The warnings module is not thread-safe, so the halves do not record their warnings
    themselves: one ``catch_warnings`` around both collects them.
    """
    import threading

    from .lmi import SOLVER_STARTING

    solver_options = dict(lmi_options.get("solver_options") or {})
    solver_options.setdefault("max_threads", 1)
    lmi_options = {**lmi_options, "solver_options": solver_options}
    big = int(np.argmax([half.P.nstates for half in halves]))
    outcome: dict[int, tuple] = {}
    big_solving = threading.Event()

    def solve(index: int) -> None:
        half = halves[index]
        if index == big:
            SOLVER_STARTING.callback = big_solving.set
        try:
            outcome[index] = ("ok", _solve_half(half, lmi_options, rank_tol))
        except (ArithmeticError, RuntimeError) as error:
            wrapped = type(error)(f"{half.name} half ({half.P.nstates} states, {half.ncon} controls, "
                                  f"{half.nmeas} measurements): {error}")
            outcome[index] = ("error", wrapped, error)
        except BaseException as error:  # re-raised in the caller's thread
            outcome[index] = ("error", error, None)
        finally:
            if index == big:
                SOLVER_STARTING.callback = None
                big_solving.set()

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        worker = threading.Thread(target=solve, args=(big,), name=f"hinfsyn_mirror {halves[big].name} half",
                                  daemon=True)
        worker.start()
        try:
            big_solving.wait()
            solve(1 - big)
        finally:
            worker.join()
    for index in (1 - big, big):
        if outcome[index][0] == "error":
            _, error, cause = outcome[index]
            raise error from cause
    return [outcome[0][1], outcome[1][1]], [(str(w.message), w.category) for w in caught]


def _solve_halves(split: MirrorSplit, lmi_options: Mapping, rank_tol: float, parallel: bool,
                  worker_timeout: float, target=None):
    """Both halves' designs and their warnings; with ``parallel`` the larger half in a worker process.

    The worker is started by `_worker_context` (the half is pickled on the way in), is
    given ``worker_timeout`` seconds from its start, and is terminated if it exceeds them,
    dies, or if the parent's own half fails or is interrupted. ``target`` replaces
    `_worker` (tests of the failure paths).
    """
    import dataclasses
    import os

    halves = split.halves
    use_worker = bool(parallel) and (os.cpu_count() or 1) >= 2
    if not use_worker:
        results = [_solve_half_recorded(half, lmi_options, rank_tol) for half in halves]
        return [design for design, _ in results], [w for _, caught in results for w in caught]
    if parallel != "process":
        return _solve_halves_threaded(halves, lmi_options, rank_tol)

    # One Clarabel thread per half, one half per core (unless the caller chose otherwise).
    solver_options = dict(lmi_options.get("solver_options") or {})
    solver_options.setdefault("max_threads", 1)
    lmi_options = {**lmi_options, "solver_options": solver_options}
    big = int(np.argmax([half.P.nstates for half in halves]))
    context = _worker_context()
    receiver, sender = context.Pipe(duplex=False)
    child = context.Process(target=_worker if target is None else target, args=(sender, _half_payload(halves[big]), lmi_options, rank_tol),
                            name=f"hinfsyn_mirror {halves[big].name} half", daemon=True)
    started = time.monotonic()
    child.start()
    sender.close()
    received = False
    try:
        local = _solve_half_recorded(halves[1 - big], lmi_options, rank_tol)
        while not receiver.poll(0.2):
            if not child.is_alive() and not receiver.poll(0.2):
                raise RuntimeError(f"the worker process solving the {halves[big].name} half died without "
                                   f"an answer (exit code {child.exitcode})")
            if time.monotonic() - started > worker_timeout:
                raise RuntimeError(
                    f"the worker process solving the {halves[big].name} half gave no answer within "
                    f"worker_timeout={worker_timeout:g} s (it was terminated); solve with parallel=False "
                    f"or raise worker_timeout")
        try:
            status, payload = receiver.recv()
        except EOFError:
            child.join(timeout=10)
            raise RuntimeError(f"the worker process solving the {halves[big].name} half died without "
                               f"an answer (exit code {child.exitcode})") from None
        received = True
    finally:
        if not received:
            child.terminate()
        child.join(timeout=10)
        if child.is_alive():
            child.kill()
            child.join()
        receiver.close()
    if status == "error":
        raise payload
    matrices, gamma, gamma_opt, lmi, wall, caught = payload
    K = control.ss(*matrices)
    if lmi is not None:
        lmi = dataclasses.replace(lmi, K=K)
    remote = (MirrorHalfDesign(half=halves[big], K=K, gamma=gamma, gamma_opt=gamma_opt, design=lmi,
                               wall_time=wall), caught)
    results = [remote, local] if big == 0 else [local, remote]
    return [design for design, _ in results], [w for _, caught in results for w in caught]


def hinfsyn_mirror(P, nmeas: int, ncon: int, *, gamma: float | None = None, backoff: float = 0.01,
                   pole_region=None, time_limit: float | None = None, solver_options: Mapping | None = None,
                   tol: float = 1e-3, formulation: str = "auto", cap_factor: float = 1.0, scale: bool = True,
                   rank_tol: float = 1e-8, symmetry_tol: float = 1e-9, parallel: bool = False,
                   worker_timeout: float = 1800.0, plant=None, min_gamma: str = "auto",
                   feedthrough: str = "auto", stable_controller: bool = False,
                   reconstruction: str = "central") -> MirrorDesign:
    """H-infinity synthesis of a mirror-symmetric plant by its two halves, certified on the full plant.

    The options are those of `synthesis.hinfsyn` with ``method="lmi"``; each
    half is solved with them by `synthesis.lmi.solve_lmi` (a target
    ``gamma`` applies to both halves; ``time_limit`` to each solve), the
    controllers are assembled by `assemble_controller` and the assembled
    controller is certified on ``P`` itself at ``max(gamma_s, gamma_a)``.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, mirror symmetric (see `split_mirror`).
    nmeas, ncon : int
        Its partition.
    gamma, backoff, pole_region, time_limit, solver_options, tol, formulation, cap_factor, scale, rank_tol, min_gamma, feedthrough, stable_controller, reconstruction
        As in `synthesis.hinfsyn` (the feedthrough retry and ``stable_controller``
        act on each half: the assembled K is stable iff both halves' are;
        ``reconstruction`` too, the result's is "min_norm" only if both halves'
        are). Unlike `hinfsyn`, ``backoff`` stays 0.01 with "min_norm" unless given.
    symmetry_tol : float
        Tolerance of the symmetry test (`split_mirror`'s ``tol``).
    parallel : bool or {"thread", "process"}
        False (default): solve the halves one after the other. True or
        "thread": at the same time, the larger one in a second thread (cvxpy
        calls serialized by `synthesis.lmi.CVXPY_LOCK`, the Clarabel solves,
        which release the GIL, overlapping; no start-up cost; the smaller half
        starts when the larger one first calls Clarabel). "process": the
        larger one in a worker process started by ``spawn``, never ``fork``
        (forking after Clarabel / OpenBLAS / CasADi threads have started can
        deadlock the child); the half's matrices and names are pickled to it
        (StateSpace objects do not pickle); a fresh interpreter importing numpy,
        cvxpy and control costs ~2 s, and a script using it needs an
        ``if __name__ == "__main__":`` guard. Either way only on at least 2
        CPUs (else serially), and each half's Clarabel runs on one thread
        unless ``solver_options`` sets ``max_threads``. Times: ``semiactive
        bench synth``.
    worker_timeout : float
        [s] With ``parallel="process"``: the worker is terminated and a
        ``RuntimeError`` raised if it has not answered this long after its
        start (a dead worker is reported as soon as it exits). A thread
        cannot be terminated: with ``"thread"`` Clarabel's own ``time_limit``
        bounds each solve.
    plant : object, optional
        The physical plant, to name the cause if P is not symmetric.

    Returns
    -------
    MirrorDesign
        ``.result`` is a `synthesis.hinfsyn.HinfResult`.

    Raises
    ------
    SymmetryError
        P is not mirror symmetric (names the channels that break it).
    ValueError, InfeasibleError, NumericalError, SolverTimeLimitError
        As `synthesis.hinfsyn`; a half's failure names the half.
    CertificationError
        The assembled controller failed the certificate on the full plant.
    """

    t0 = time.perf_counter()
    for name, value in (("tol", tol), ("rank_tol", rank_tol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not isinstance(scale, bool):
        raise ValueError(f"scale must be True or False, got {scale!r}")
    if not (isinstance(parallel, bool) or parallel in ("thread", "process")):
        raise ValueError(f"parallel must be True, False, 'thread' or 'process', got {parallel!r}")
    if isinstance(worker_timeout, bool) or not isinstance(worker_timeout, (int, float)) or not (
            math.isfinite(worker_timeout) and worker_timeout > 0):
        raise ValueError(f"worker_timeout must be a finite number of seconds > 0, got {worker_timeout!r}")
    from .lmi import RECONSTRUCTIONS

    if reconstruction not in RECONSTRUCTIONS:   # named here, not in a half's worker
        raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, got {reconstruction!r}")
    lmi_options = dict(gamma=gamma, backoff=backoff, pole_region=pole_region, cap_factor=cap_factor,
                       formulation=formulation, scale=scale, solver_options=solver_options,
                       time_limit=time_limit, min_gamma=min_gamma, feedthrough=feedthrough,
                       stable_controller=stable_controller, reconstruction=reconstruction)
    split = split_mirror(P, nmeas, ncon, tol=symmetry_tol, plant=plant)
    split_time = time.perf_counter() - t0

    # One BLAS thread: the matrices are small, and spinning OpenBLAS threads (two processes on
    # two cores) made the certificate 25x slower here.
    with threadpool_limits(limits=1, user_api="blas"):
        return _synthesize(P, nmeas, ncon, split, split_time, t0, lmi_options, gamma, tol, rank_tol,
                           symmetry_tol, pole_region, parallel, float(worker_timeout))


def _synthesize(P, nmeas, ncon, split, split_time, t0, lmi_options, gamma, tol, rank_tol, symmetry_tol,
                pole_region, parallel, worker_timeout) -> MirrorDesign:
    from .hinfsyn import HinfResult

    halves, caught = _solve_halves(split, lmi_options, rank_tol, parallel, worker_timeout)
    inaccurate = any(issubclass(category, SynthesisWarning) and "inaccurate" in message
                     for message, category in caught)
    for message, category in caught:
        warnings.warn(message, category, stacklevel=2)
    sym, anti = halves
    level = max(sym.gamma, anti.gamma)
    opts = [h.gamma_opt for h in halves if h.design is not None]
    gamma_opt = None if gamma is not None or any(o is None for o in opts) else \
        max([*opts, *(h.gamma for h in halves if h.design is None)])

    K = assemble_controller(split, sym.K, anti.K)
    t1 = time.perf_counter()
    CL = P.lft(K, ncon, nmeas)
    CL = control.ss(CL.A, CL.B, CL.C, CL.D, inputs=list(P.input_labels[:-ncon]),
                    outputs=list(P.output_labels[:-nmeas]), name="closed_loop")
    certificate = certify_closed_loop(CL, level, tol)
    certify_time = time.perf_counter() - t1
    if not certificate.certified:
        raise CertificationError(
            f"hinfsyn_mirror: the assembled controller is not certified on the full plant: "
            f"{certificate.summary()}", certificate)
    if pole_region is not None:
        from .lmi import PoleRegion

        bad = PoleRegion.from_option(pole_region).violations(np.linalg.eigvals(CL.A))
        if bad:
            raise CertificationError(f"hinfsyn_mirror: closed-loop poles outside pole_region: "
                                     f"{'; '.join(bad)}", certificate)
    warn_unstable_controller(K, "hinfsyn_mirror")

    solves = tuple(s for h in halves if h.design is not None for s in h.design.solves)
    its = [s.iterations for s in solves]
    options = dict(method="lmi", structure="mirror", tol=tol, rank_tol=rank_tol, symmetry_tol=symmetry_tol,
                   **lmi_options)
    result = HinfResult(
        K=K, gamma=float(level), gamma_opt=gamma_opt, closed_loop=CL, certified_norm=certificate.norm,
        certificate=certificate, status="optimal_inaccurate" if inaccurate else "optimal", method="lmi",
        solver=solves[-1].solver if solves else "none",
        solve_time=float(sum(s.solve_time for s in solves)),
        compile_time=float(sum(s.build_time + s.compile_time for s in solves)),
        wall_time=time.perf_counter() - t0,
        iterations=int(sum(its)) if its and all(i is not None for i in its) else None,
        solves=solves, conditioning=_conditioning(K, halves), options=types.MappingProxyType(options),
        reconstruction="min_norm" if halves and all(
            h.design is not None and h.design.reconstruction == "min_norm" for h in halves) else "central",
        reconstruction_note="; ".join(f"{h.half.name}: {h.design.reconstruction_note}" for h in halves
                                      if h.design is not None and h.design.reconstruction_note))
    return MirrorDesign(result=result, split=split, symmetric=sym, antisymmetric=anti,
                        split_time=split_time, certify_time=certify_time)


def _conditioning(K: control.StateSpace, halves: Sequence[MirrorHalfDesign]):
    """Worst reconstruction conditioning of the halves, controller numbers of the assembled K."""
    from .lmi import Conditioning

    parts = [h.design.conditioning for h in halves if h.design is not None]
    if not parts:
        return None
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    poles = np.linalg.eigvals(Ak) if Ak.size else np.zeros(1)
    return Conditioning(
        cond_factors=max(c.cond_factors for c in parts),
        coupling_margin=min(c.coupling_margin for c in parts),
        norm_X=max(c.norm_X for c in parts), norm_Y=max(c.norm_Y for c in parts),
        controller_matrix_norm=float(np.linalg.norm(np.block([[Ak, Bk], [Ck, Dk]]), 2)),
        controller_fastest_pole=float(np.abs(poles).max()),
        controller_max_real_pole=float(poles.real.max()))
