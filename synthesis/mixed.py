"""H2 and mixed H2/H-infinity synthesis by LMI (Scherer, Gahinet & Chilali 1997).

Scherer, Gahinet & Chilali (1997), "Multiobjective output-feedback control
via LMI optimization", IEEE TAC 42(7), treat several performance channels
``w_j -> z_j`` of one generalized plant with one change of variables and a
*common* closed-loop Lyapunov matrix (conservative, convex). With the
variables of `synthesis.lmi` (X, Y, Ahat, Bhat, Chat, Dhat) and

    AA   = [[A Y + B2 Chat, A + B2 Dhat C2], [Ahat, X A + Bhat C2]]
    BB_j = [[B1_j + B2 Dhat D21_j], [X B1_j + Bhat D21_j]]
    CC_j = [C1_j Y + D12_j Chat, C1_j + D12_j Dhat C2]
    DD_j = D11_j + D12_j Dhat D21_j,        PP = [[Y, I], [I, X]]

(the congruence images of ``Xcl Acl``, ``Xcl Bcl``, ``Ccl``, ``Dcl`` and
``Xcl``), each channel gets an LMI in ``s_j`` = (its norm)^2:

``hinf`` (bounded-real lemma, ``||T_j||_inf^2 < s_j``)
    ``[[He(AA), BB_j, CC_j'], [BB_j', -s_j I, DD_j'], [CC_j, DD_j, -I]] < 0``
``h2`` (``||T_j||_2^2 < s_j``, observability form)
    ``[[He(AA), CC_j'], [CC_j, -I]] < 0``, ``[[PP, BB_j], [BB_j', Q_j]] > 0``,
    ``trace(Q_j) < s_j``, ``DD_j = 0``
``peak`` (generalized H2, componentwise: ``max_i sup |z_ji(t)|`` over unit-
energy ``w_j``, squared ``< s_j``; the form for suspension-travel and
tyre-load limits. For one output it equals the H2 norm of that row, so it is
the ``h2`` LMI per output with a common ``s_j``)

plus ``PP > 0`` and an optional pole region (`synthesis.lmi.region_constraints`).
The objective is ``sum_j weight_j s_j`` (MATLAB's ``h2hinfsyn`` weighting of
squared norms) under ``s_j <= bound_j^2`` for the channels with a bound,
e.g. "minimize H2 subject to H-inf <= gamma".

Stages, as in `synthesis.lmi.solve_lmi`: minimize the objective (``J*``),
then re-solve at ``J <= (1 + backoff)^2 J*`` maximizing the coupling margin
of PP under a cap on ``||X||, ||Y||`` (a well-conditioned K); reconstruct
with `synthesis.lmi.reconstruct_controller`. Every channel's norm is then
certified on the returned K independently of the LMI: H-inf by
`synthesis.certificate.certify_closed_loop`, H2 and peak by the Gramians
(`synthesis.certificate.certify_gramian`).
"""

from __future__ import annotations

import math
import time
import types
import warnings
from dataclasses import dataclass
from numbers import Real
from typing import Mapping, Sequence

import control
import cvxpy as cp
import numpy as np

from .certificate import certify_closed_loop, certify_gramian, single_blas_thread
from .checks import (CertificationError, InfeasibleError, NumericalError, PlantError,
                     PlantPartition, SolverTimeLimitError, SynthesisWarning,
                     check_region_fixed_modes, check_stabilizable_detectable, partition_plant,
                     regularity)
from .lmi import (_BALANCE_COND, _RELAXED_SETTINGS, Conditioning, LmiSolution, PoleRegion, Scaling,
                  _raise_for_status, _solve, _Vars, apply_scaling, balance_coupling, clarabel_settings,
                  compute_scaling, finish_controller, loop_transform_d22, region_constraints,
                  transform_states)

__all__ = ["Channel", "ChannelResult", "MixedResult", "H2Result", "NORMS", "h2hinfsyn", "h2syn"]

#: Balanced re-solves of the minimum-objective problem (see `_solve_mixed`).
_BALANCE_ROUNDS = 3

#: Channel tags.
NORMS = ("hinf", "h2", "peak")


# --------------------------------------------------------------------------
# channels
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Channel:
    """One performance channel ``w[inputs] -> z[outputs]`` of a mixed design.

    Attributes
    ----------
    norm : {"hinf", "h2", "peak"}
        H-infinity norm, H2 norm, or generalized H2 (energy-to-peak) gain.
    inputs, outputs : tuple of int or str, or None
        Disturbance inputs (indices into w, or P's input names) and
        performance outputs (indices into z, or P's output names); None = all.
    bound : float or None
        Constraint ``norm <= bound``.
    weight : float
        Weight of ``norm^2`` in the objective (>= 0).
    name : str
        Label for results (default ``"<norm>[<index>]"``).
    """

    norm: str
    inputs: tuple | None = None
    outputs: tuple | None = None
    bound: float | None = None
    weight: float = 0.0
    name: str = ""

    @classmethod
    def from_option(cls, value, index: int) -> "Channel":
        """Accept a `Channel` or a mapping with its field names."""
        where = f"channels[{index}]"
        if isinstance(value, cls):
            data = {f: getattr(value, f) for f in cls.__dataclass_fields__}
        elif isinstance(value, Mapping):
            unknown = set(value) - set(cls.__dataclass_fields__)
            if unknown:
                raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; expected some of "
                                 f"{sorted(cls.__dataclass_fields__)}")
            if "norm" not in value:
                raise ValueError(f"{where}.norm: missing (one of {', '.join(NORMS)})")
            data = dict(value)
        else:
            raise ValueError(f"{where} must be a Channel or a dict, got {type(value).__name__}")
        norm = data["norm"]
        if norm not in NORMS:
            raise ValueError(f"{where}.norm must be one of {', '.join(NORMS)}, got {norm!r}")
        for key in ("bound", "weight"):
            v = data.get(key)
            if v is None and key == "bound":
                continue
            if v is None:
                data[key] = v = 0.0
            if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) \
                    or v < 0 or (key == "bound" and v == 0):
                rule = "> 0" if key == "bound" else ">= 0"
                raise ValueError(f"{where}.{key} must be a finite number {rule}, got {v!r}")
        for key in ("inputs", "outputs"):
            v = data.get(key)
            if v is None:
                continue
            if isinstance(v, (str, int)) and not isinstance(v, bool):
                v = (v,)
            if not isinstance(v, Sequence) or not v:
                raise ValueError(f"{where}.{key} must be a non-empty list of indices or names, "
                                 f"got {v!r}")
            data[key] = tuple(v)
        name = data.get("name") or f"{norm}[{index}]"
        if not isinstance(name, str):
            raise ValueError(f"{where}.name must be a string, got {name!r}")
        data["name"] = name
        return cls(**data)


def _select(spec, labels: Sequence[str], where: str) -> tuple[int, ...]:
    if spec is None:
        return tuple(range(len(labels)))
    out = []
    for item in spec:
        if isinstance(item, str):
            if item not in labels:
                raise ValueError(f"{where}: unknown signal {item!r}; expected one of {list(labels)}")
            out.append(list(labels).index(item))
        elif isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            if not 0 <= item < len(labels):
                raise ValueError(f"{where}: index {item} out of range 0..{len(labels) - 1}")
            out.append(int(item))
        else:
            raise ValueError(f"{where}: expected an index or a signal name, got {item!r}")
    if len(set(out)) != len(out):
        raise ValueError(f"{where}: repeated signal in {list(spec)}")
    return tuple(out)


@dataclass(frozen=True)
class _Resolved:
    channel: Channel
    rows: tuple          # indices into z
    cols: tuple          # indices into w


def _resolve_channels(channels, P: control.StateSpace, nw: int, nz: int) -> list[_Resolved]:
    if isinstance(channels, (Mapping, Channel)) or not isinstance(channels, Sequence) or not channels:
        raise ValueError("channels must be a non-empty list of channel dicts or Channel objects")
    w_labels = list(P.input_labels[:nw])
    z_labels = list(P.output_labels[:nz])
    out, names = [], set()
    for i, raw in enumerate(channels):
        ch = Channel.from_option(raw, i)
        if ch.name in names:
            raise ValueError(f"channels[{i}].name: duplicate channel name {ch.name!r}")
        names.add(ch.name)
        out.append(_Resolved(ch, _select(ch.outputs, z_labels, f"channels[{i}].outputs"),
                             _select(ch.inputs, w_labels, f"channels[{i}].inputs")))
    return out


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class ChannelResult:
    """Certified norm of one channel of the returned K.

    Attributes
    ----------
    name, norm : str
        Channel label and tag (``"hinf"``, ``"h2"``, ``"peak"``).
    inputs, outputs : tuple of str
        Names of the channel's w inputs and z outputs.
    bound : float or None
        The constraint given.
    weight : float
        Objective weight of ``norm^2``.
    level : float
        Bound the LMI guarantees for this channel (``sqrt(s_j)``).
    certified_norm : float
        Norm of the closed loop's channel, computed independently of the LMI.
    certificate : Certificate or GramianCertificate
    """

    name: str
    norm: str
    inputs: tuple
    outputs: tuple
    bound: float | None
    weight: float
    level: float
    certified_norm: float
    certificate: object


@dataclass(frozen=True)
class MixedResult:
    """Certified multi-objective controller (`h2hinfsyn`).

    Attributes
    ----------
    K : control.StateSpace
        Controller ``u = K y`` (positive feedback), named like `HinfResult`'s.
    channels : tuple of ChannelResult
        In the order given.
    objective : float
        ``sum weight_j level_j^2`` at the returned K's LMI solution.
    objective_opt : float or None
        Minimum of the objective over the LMI (None without weights).
    closed_loop : control.StateSpace
        ``lft(P, K)``, inputs w, outputs z.
    status : str
        ``"optimal"`` or ``"optimal_inaccurate"``.
    solver : str
    solve_time, compile_time, wall_time : float
        [s] in Clarabel, building + canonicalizing, total (certificates included).
    iterations : int or None
    solves : tuple of SolveStats
    conditioning : Conditioning
    options : mapping
    hinf_certificate : Certificate
        H-infinity norm of the whole closed loop w -> z (AB13DD and the own
        Hamiltonian bisection, agreeing), what ``gamma`` / ``certified_norm``
        report so that a mixed design reads like an `HinfResult` where one is
        expected (``gamma_opt`` is None).
    """

    K: control.StateSpace
    channels: tuple
    objective: float
    objective_opt: float | None
    closed_loop: control.StateSpace
    status: str
    solver: str
    solve_time: float
    compile_time: float
    wall_time: float
    iterations: int | None
    solves: tuple
    conditioning: Conditioning
    options: types.MappingProxyType
    hinf_certificate: object = None

    @property
    def gamma(self) -> float:
        """H-infinity norm of the whole closed loop (certified, see ``hinf_certificate``)."""
        return self.hinf_certificate.norm

    @property
    def certified_norm(self) -> float:
        return self.hinf_certificate.norm

    @property
    def gamma_opt(self) -> None:
        return None

    def channel(self, name: str) -> ChannelResult:
        """The channel called ``name`` (ValueError if none)."""
        for ch in self.channels:
            if ch.name == name:
                return ch
        raise ValueError(f"no channel {name!r}; channels are {[c.name for c in self.channels]}")

    def summary(self) -> str:
        """A few lines with the numbers a user checks first."""
        lines = [f"mixed H2/H-infinity controller (lmi, {self.solver}, status {self.status}): "
                 f"{self.K.nstates} states, {self.K.ninputs} inputs, {self.K.noutputs} outputs"]
        for ch in self.channels:
            bound = "" if ch.bound is None else f", bound {ch.bound:.6g}"
            lines.append(f"  {ch.name} ({ch.norm}): certified {ch.certified_norm:.6g} <= LMI level "
                         f"{ch.level:.6g}{bound}, weight {ch.weight:g}")
        opt = "n/a" if self.objective_opt is None else f"{self.objective_opt:.6g}"
        lines.append(f"  objective {self.objective:.6g} (optimum {opt}); time {self.wall_time:.3g} s "
                     f"total, {self.solve_time:.3g} s in the solver")
        return "\n".join(lines)


@dataclass(frozen=True)
class H2Result:
    """Certified H2 controller (`h2syn`); the fields mirror `HinfResult`.

    Attributes
    ----------
    K : control.StateSpace
    gamma : float
        Certified level of ``||lft(P, K)||_2``: ``(1 + backoff) gamma_opt`` (LMI),
        or the H2 norm slycot's closed loop has (``method="riccati"``).
    gamma_opt : float or None
        LMI minimum of the H2 norm (for riccati: the same as ``gamma``).
    closed_loop : control.StateSpace
    certified_norm : float
        H2 norm from the closed loop's controllability Gramian (the
        observability Gramian agrees, see the certificate).
    certificate : GramianCertificate
    status, method, solver : str
    solve_time, compile_time, wall_time : float
    iterations : int or None
    solves : tuple
    conditioning : Conditioning or None
    options : mapping
    """

    K: control.StateSpace
    gamma: float
    gamma_opt: float | None
    closed_loop: control.StateSpace
    certified_norm: float
    certificate: object
    status: str
    method: str
    solver: str
    solve_time: float
    compile_time: float
    wall_time: float
    iterations: int | None
    solves: tuple
    conditioning: Conditioning | None
    options: types.MappingProxyType

    def summary(self) -> str:
        opt = "n/a" if self.gamma_opt is None else f"{self.gamma_opt:.6g}"
        return (f"H2 controller ({self.method}, {self.solver}, status {self.status}): "
                f"{self.K.nstates} states\n  gamma = {self.gamma:.6g} (certified), gamma_opt = {opt}, "
                f"||T_zw||2 = {self.certified_norm:.6g}\n  time: {self.wall_time:.3g} s total")


# --------------------------------------------------------------------------
# the LMIs
# --------------------------------------------------------------------------

class _Problem:
    """Variables and constraints of one multi-objective LMI (scaled plant, D22 = 0)."""

    def __init__(self, d: PlantPartition, channels: list[_Resolved], region, dhat_zero: bool):
        n = d.n
        self.d = d
        self.X = cp.Variable((n, n), symmetric=True, name="X")
        self.Y = cp.Variable((n, n), symmetric=True, name="Y")
        # Ahat enters only the (2,1) blocks of the Lyapunov LMIs: with a single one
        # (one H2 channel, one single-output peak channel) and no pole region it is
        # eliminated (projection lemma, as the "reduced" form of synthesis.lmi):
        # two LMIs of side n + nz instead of one of 2n + nz, Ahat recovered in
        # closed form in `solution`
        out_sets = {tuple(r.rows) if r.channel.norm == "h2" else (i,)
                    for r in channels if r.channel.norm != "hinf" for i in
                    (r.rows if r.channel.norm == "peak" else r.rows[:1])}
        self.reduced = (region is None and len(out_sets) == 1
                        and all(r.channel.norm != "hinf" for r in channels))
        self._recover = None
        self.Ahat = None if self.reduced else cp.Variable((n, n), name="Ahat")
        self.Bhat = cp.Variable((n, d.ny), name="Bhat")
        self.Chat = cp.Variable((d.nu, n), name="Chat")
        self.Dhat = np.zeros((d.nu, d.ny)) if dhat_zero else cp.Variable((d.nu, d.ny), name="Dhat")
        self.s = [cp.Variable(nonneg=True, name=f"s_{r.channel.name}") for r in channels]
        self.psd_sizes: list[int] = []
        self.cons: list = []
        X, Y, Ah, Bh, Ch, Dh = self.X, self.Y, self.Ahat, self.Bhat, self.Chat, self.Dhat
        A, B2, C2 = d.A, d.B2, d.C2
        Z = np.zeros
        I = np.eye(n)
        AY = A @ Y + B2 @ Ch
        XA = X @ A + Bh @ C2
        Acl0t = (A + B2 @ Dh @ C2).T
        self.PP = cp.bmat([[Y, I], [I, X]])
        lyap_done = set()
        for r, s in zip(channels, self.s):
            rows, cols = list(r.rows), list(r.cols)
            B1, C1 = d.B1[:, cols], d.C1[rows, :]
            D11, D12, D21 = d.D11[np.ix_(rows, cols)], d.D12[rows, :], d.D21[:, cols]
            nwj, nzj = len(cols), len(rows)
            BBy = B1 + B2 @ Dh @ D21
            BBx = X @ B1 + Bh @ D21
            CCy = C1 @ Y + D12 @ Ch
            CCx = C1 + D12 @ Dh @ C2
            DD = D11 + D12 @ Dh @ D21
            kind = r.channel.norm
            # lower-block-triangular expressions: cvxpy constrains the symmetric part
            # (as in synthesis.lmi): diagonal blocks 2*M for He(M), lower blocks doubled
            if kind == "hinf":
                L = cp.bmat([[2 * AY, Z((n, n)), Z((n, nwj)), Z((n, nzj))],
                             [2 * (Ah + Acl0t), 2 * XA, Z((n, nwj)), Z((n, nzj))],
                             [2 * BBy.T, 2 * BBx.T, -s * np.eye(nwj), Z((nwj, nzj))],
                             [2 * CCy, 2 * CCx, 2 * DD, -np.eye(nzj)]])
                self.cons.append(L << 0)
                self.psd_sizes.append(2 * n + nwj + nzj)
                continue
            if isinstance(DD, cp.Expression):
                self.cons.append(DD == 0)
            # observability form (Xcl >= observability Gramian, the direction the
            # bounded-real LMI bounds too): measured on the quarter car, the H2-optimal
            # loop's controllability Gramian is singular (cond 7e16: the LMI optimum of
            # the controllability form is an infimum at ||X|| -> inf, Clarabel stopped
            # 2 % above it), its observability Gramian is not (cond 7e9)
            out_sets = [rows] if kind == "h2" else [[i] for i in rows]   # peak: per output
            for k, out in enumerate(out_sets):
                sel = [rows.index(i) for i in out]
                CCy_k, CCx_k = CCy[sel, :], CCx[sel, :]
                if tuple(out) not in lyap_done and self.reduced:
                    lyap_done.add(tuple(out))
                    m = len(out)
                    self.cons += [cp.bmat([[2 * AY, Z((n, m))], [2 * CCy_k, -np.eye(m)]]) << 0,
                                  cp.bmat([[2 * XA, Z((n, m))], [2 * CCx_k, -np.eye(m)]]) << 0]
                    self.psd_sizes += [n + m, n + m]
                    # Ahat + (A + B2 Dhat C2)' = -CCx' CCy zeroes the (2,1) block of the
                    # Schur complement w.r.t. the -I block
                    self._recover = (C1[sel, :], D12[sel, :])
                if tuple(out) not in lyap_done:    # one Lyapunov LMI per output set
                    lyap_done.add(tuple(out))
                    L = cp.bmat([[2 * AY, Z((n, n)), Z((n, len(out)))],
                                 [2 * (Ah + Acl0t), 2 * XA, Z((n, len(out)))],
                                 [2 * CCy_k, 2 * CCx_k, -np.eye(len(out))]])
                    self.cons.append(L << 0)
                    self.psd_sizes.append(2 * n + len(out))
                Q = cp.Variable((nwj, nwj), symmetric=True, name=f"Q_{r.channel.name}_{k}")
                M = cp.bmat([[Y, I, Z((n, nwj))], [I, X, Z((n, nwj))], [2 * BBy.T, 2 * BBx.T, Q]])
                self.cons += [M >> 0, cp.trace(Q) <= s]
                self.psd_sizes.append(2 * n + nwj)
        if region is not None:
            v = _Vars(X=X, Y=Y, Bhat=Bh, Chat=Ch, Dhat=Dh, Ahat=Ah, gamma=None)
            self.cons += region_constraints(d, v, region)
            self.psd_sizes += v.psd_sizes

    def objective(self, channels):
        terms = [r.channel.weight * s for r, s in zip(channels, self.s) if r.channel.weight > 0]
        return sum(terms) if terms else None

    def bounds(self, channels):
        return [s <= r.channel.bound ** 2 for r, s in zip(channels, self.s) if r.channel.bound is not None]

    def solve(self, problem, settings, stage):
        t0 = time.perf_counter()
        v = _Vars(X=self.X, Y=self.Y, Bhat=self.Bhat, Chat=self.Chat, Dhat=self.Dhat, Ahat=self.Ahat,
                  gamma=None, psd_sizes=list(self.psd_sizes))
        stats = _solve(problem, v, settings, stage, "reduced" if self.reduced else "full", 0.0, t0)
        return stats

    def solution(self, stats, mu=None) -> LmiSolution:
        def sym(M):
            return 0.5 * (M + M.T)

        values = [self.X.value, self.Y.value, None, self.Bhat.value, self.Chat.value]
        if not self.reduced:
            values[2] = self.Ahat.value
        if any(v is None for i, v in enumerate(values) if i != 2 or not self.reduced):
            raise NumericalError(f"{stats.stage} LMI: solver returned no solution (status {stats.status})")
        X, Y = sym(values[0]), sym(values[1])
        Dh = self.Dhat if isinstance(self.Dhat, np.ndarray) else self.Dhat.value
        if self.reduced:
            d = self.d
            C1, D12 = self._recover
            CCy = C1 @ Y + D12 @ values[4]
            CCx = C1 + D12 @ Dh @ d.C2
            values[2] = -CCx.T @ CCy - (d.A + d.B2 @ Dh @ d.C2).T
        n = X.shape[0]
        margin = float(np.linalg.eigvalsh(np.block([[Y, np.eye(n)], [np.eye(n), X]]))[0])
        return LmiSolution(X=X, Y=Y, Ahat=values[2], Bhat=values[3], Chat=values[4], Dhat=Dh,
                           gamma=math.nan, mu=margin, lmi_max_eig=math.nan, stats=stats)


def _levels(prob: _Problem) -> list[float]:
    return [math.sqrt(max(float(s.value), 0.0)) for s in prob.s]


def _dhat_feasible(d: PlantPartition, channels: list[_Resolved]) -> bool:
    """Whether the H2 / peak channels force ``Dhat = Dk = 0``: each has
    ``D11_j = 0`` and ``D12_j Dk D21_j = 0`` (stacked over the channels) has only
    the zero solution (D12_j full column rank and D21_j full row rank for one of
    them, e.g.). Then Dhat is the constant 0 (exact, no round-off feedthrough
    in the returned loop, fewer variables)."""
    blocks = []
    for r in channels:
        if r.channel.norm == "hinf":
            continue
        if np.any(d.D11[np.ix_(r.rows, r.cols)]):
            return False
        blocks.append(np.kron(d.D21[:, list(r.cols)].T, d.D12[list(r.rows), :]))
    if not blocks:
        return False
    M = np.vstack(blocks)
    return bool(np.linalg.matrix_rank(M) == d.nu * d.ny)


def _check_feedthrough(d: PlantPartition, channels: list[_Resolved]) -> None:
    """H2 / peak channels need ``D11_j + D12_j Dk D21_j = 0`` for some Dk."""
    for i, r in enumerate(channels):
        if r.channel.norm == "hinf":
            continue
        D11 = d.D11[np.ix_(r.rows, r.cols)]
        if not np.any(D11):
            continue
        D12, D21 = d.D12[list(r.rows), :], d.D21[:, list(r.cols)]
        M = np.kron(D21.T, D12)            # vec(D12 Dk D21) = (D21' kron D12) vec(Dk)
        x, *_ = np.linalg.lstsq(M, -D11.ravel(order="F"), rcond=None)
        residual = np.linalg.norm(M @ x + D11.ravel(order="F"))
        if residual > 1e-9 * max(1.0, np.linalg.norm(D11)):
            raise PlantError(
                f"channels[{i}] ({r.channel.name!r}, norm {r.channel.norm}): D11 of the channel "
                f"cannot be cancelled by D12 Dk D21, so its {r.channel.norm} norm is infinite for "
                f"every controller (residual {residual:.3g}); use norm: hinf for this channel")


def _alone_minimum(d, r: _Resolved, region, settings) -> float:
    """Smallest level of channel ``r`` on its own (a lower bound on what the
    common-Lyapunov problem can reach), for error messages; nan if unknown."""
    alone = _Resolved(Channel(norm=r.channel.norm, weight=1.0, name=r.channel.name), r.rows, r.cols)
    prob = _Problem(d, [alone], region, dhat_zero=False)
    problem = cp.Problem(cp.Minimize(prob.s[0]), prob.cons + [prob.PP >> 0])
    try:
        stats = prob.solve(problem, settings, "min_objective")
        _raise_for_status(stats, settings, "channel alone", warn=False)
    except (InfeasibleError, NumericalError):
        return math.nan
    return _levels(prob)[0]


def _solve_mixed(d0: PlantPartition, channels, region, settings, backoff, cap_factor, dhat_zero):
    """Both stages; returns (plant the solution is in, solution, levels, objective,
    objective_opt, solves, status)."""
    solves = []
    weighted = any(r.channel.weight > 0 for r in channels)
    J_opt = None
    cap = cap_factor * 1e3
    status = "optimal"
    if weighted:
        def min_objective(d):
            prob = _Problem(d, channels, region, dhat_zero)
            problem = cp.Problem(cp.Minimize(prob.objective(channels)),
                                 prob.cons + prob.bounds(channels) + [prob.PP >> 0])
            stats = prob.solve(problem, settings, "min_objective")
            solves.append(stats)
            _raise_for_status(stats, settings, "minimum-objective solve", warn=False)
            return prob.solution(stats), _levels(prob), float(problem.value), stats.status

        try:
            best = min_objective(d0)
        except InfeasibleError as exc:
            raise _infeasible(d0, channels, region, settings, exc) from exc
        except SolverTimeLimitError:
            raise
        except NumericalError as exc:
            # A bound far below what its channel reaches even alone often makes Clarabel fail
            # rather than certify infeasibility (seen in the mixed quarter-car tuning study):
            # tell a bound that cannot be met from a numerical failure.
            minima = {id(r): _alone_minimum(d0, r, region, settings) for r in channels if r.channel.bound is not None}
            if any(minima[id(r)] > r.channel.bound for r in channels if id(r) in minima):
                raise _infeasible(d0, channels, region, settings, exc, minima) from exc
            raise
        # Re-solve in the balanced coordinates of the solution (X = Y = diag), as
        # synthesis.lmi does for H-inf: measured on the quarter car (H2), the first
        # solve ends "inaccurate" 2.7 % above the optimum with cond(X), cond(Y) ~ 1e6;
        # the first balanced re-solve comes within 0.2 %, the second within 0.05 %
        d_best = d0
        for _ in range(_BALANCE_ROUNDS):
            sol = best[0]
            if best[3] == "optimal" and max(np.linalg.cond(sol.X), np.linalg.cond(sol.Y)) < _BALANCE_COND:
                break
            try:
                T, T_inv, _ = balance_coupling(sol.X, sol.Y)
                db = transform_states(d_best, T, T_inv)
                again = min_objective(db)
            except SolverTimeLimitError:
                raise
            except (InfeasibleError, NumericalError):
                break
            if not again[2] <= best[2] * (1 + 1e-3) + 1e-14:
                break
            improved = again[2] < best[2] * (1 - 1e-4)
            best, d_best = again, db
            if not improved:
                break
        d0 = d_best
        J_opt = best[2]
        status = "optimal" if best[3] == "optimal" else "optimal_inaccurate"
        first = best[:3]
        if backoff == 0:
            return d0, first[0], first[1], J_opt, J_opt, solves, status
        cap = cap_factor * max(np.linalg.norm(first[0].X, 2), np.linalg.norm(first[0].Y, 2), 1.0)
    last = None
    for k in range(3 if weighted else 1):
        prob = _Problem(d0, channels, region, dhat_zero)
        mu = cp.Variable(name="mu")
        n = d0.n
        cons = prob.cons + prob.bounds(channels) + [prob.PP >> mu * np.eye(2 * n),
                                                    prob.X << cap * np.eye(n), prob.Y << cap * np.eye(n)]
        if weighted:
            J_level = (1.0 + backoff) ** (2 * 2 ** k) * J_opt + 1e-12
            cons.append(prob.objective(channels) <= J_level)
        problem = cp.Problem(cp.Maximize(mu), cons)
        rs = {**_RELAXED_SETTINGS, **settings}
        stats = prob.solve(problem, rs, "max_margin")
        solves.append(stats)
        try:
            _raise_for_status(stats, rs, "coupling-margin solve", warn=False)
            if not (mu.value is not None and mu.value > 1e-10 * max(1.0, cap)):
                raise InfeasibleError(f"best coupling margin mu = {mu.value} <= 0 within "
                                      f"||X||, ||Y|| <= {cap:.3g}")
        except SolverTimeLimitError:
            raise
        except (InfeasibleError, NumericalError) as exc:
            last = exc
            if not weighted:
                raise _infeasible(d0, channels, region, settings, exc) from exc
            continue
        if stats.status != "optimal":
            status = "optimal_inaccurate"
        if k > 0:
            warnings.warn(f"h2hinfsyn: the back-off had to be raised to (1 + backoff)^{2 ** k} "
                          f"on the norms", SynthesisWarning, stacklevel=4)
        levels = _levels(prob)
        J = sum(r.channel.weight * lv ** 2 for r, lv in zip(channels, levels))
        return d0, prob.solution(stats), levels, J, J_opt, solves, status
    # the margin solves failed: keep the minimum-objective solution, the certificate decides
    warnings.warn(f"h2hinfsyn: every coupling-margin re-solve failed ({last}); the controller "
                  f"comes from the minimum-objective solution (ill-conditioned K likely)",
                  SynthesisWarning, stacklevel=4)
    return d0, first[0], first[1], J_opt, J_opt, solves, "optimal_inaccurate"


def _infeasible(d0, channels, region, settings, exc, minima=None) -> InfeasibleError:
    """The error of a problem whose bounds cannot be met, naming each bounded channel's smallest
    level on its own (``minima``: already computed ones, by ``id`` of the channel)."""
    parts = []
    for r in channels:
        if r.channel.bound is None:
            continue
        alone = (minima or {}).get(id(r))
        if alone is None:
            alone = _alone_minimum(d0, r, region, settings)
        verdict = ("unreachable even alone" if alone > r.channel.bound
                   else "reachable alone, not with a common Lyapunov matrix and the other constraints")
        parts.append(f"{r.channel.name!r} ({r.channel.norm}) <= {r.channel.bound:.6g}: smallest level "
                     f"of that channel alone {alone:.6g} ({verdict})")
    detail = "; ".join(parts) if parts else "no channel has a bound"
    return InfeasibleError(f"h2hinfsyn: the constraints cannot be met together: {detail} ({exc})")


# --------------------------------------------------------------------------
# front ends
# --------------------------------------------------------------------------

def _named(P, K, nmeas, ncon):
    return control.ss(K.A, K.B, K.C, K.D, inputs=list(P.output_labels[-nmeas:]),
                      outputs=list(P.input_labels[-ncon:]), name="K")


def _as_plant(P, nmeas, ncon):
    if isinstance(P, control.TransferFunction):
        P = control.ss(P)
    if not isinstance(P, control.StateSpace):
        raise ValueError(f"P must be a control.StateSpace, got {type(P).__name__}")
    data = partition_plant(P, nmeas, ncon)
    return P, data


def _closed_loop(P, K, nmeas, ncon):
    CL = P.lft(K, ncon, nmeas)
    return control.ss(CL.A, CL.B, CL.C, CL.D, inputs=list(P.input_labels[:-ncon]),
                      outputs=list(P.output_labels[:-nmeas]), name="closed_loop")


def _certify_channel(CL, r: _Resolved, level: float, tol: float):
    sub = control.ss(CL.A, CL.B[:, list(r.cols)], CL.C[list(r.rows), :],
                     CL.D[np.ix_(r.rows, r.cols)])
    if r.channel.norm == "hinf":
        cert = certify_closed_loop(sub, max(level, 1e-300), tol)
        return cert, cert.norm, cert.certified
    cert = certify_gramian(sub, level, r.channel.norm, tol)
    return cert, cert.norm, cert.certified


def _whole_loop_certificate(CL, tol):
    """Certificate of the whole loop's H-infinity norm at that norm (both methods agree)."""
    import scipy.linalg as sla

    T, Z = sla.schur(np.asarray(CL.A, dtype=float), output="real")
    norm = float(control.linfnorm(control.ss(T, Z.T @ CL.B, CL.C @ Z, CL.D), tol=1e-10)[0])
    return certify_closed_loop(CL, max(norm, 1e-300), max(tol, 1e-6))


def _check_number(value, name, *, positive=False):
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or value < 0 or (positive and value == 0):
        raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}, got {value!r}")
    return float(value)


@single_blas_thread
def h2hinfsyn(P, nmeas: int, ncon: int, channels, *, backoff: float = 0.01, pole_region=None,
              cap_factor: float = 1.0, tol: float = 1e-3, scale: bool = True,
              solver_options: Mapping | None = None, time_limit: float | None = None,
              rank_tol: float = 1e-8) -> MixedResult:
    """Multi-objective (mixed H2 / H-infinity / generalized H2) output feedback by LMI.

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``
        (the partition of `synthesis.hinfsyn`).
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    channels : list of dict or Channel
        Each ``{norm: "hinf"|"h2"|"peak", inputs: [...], outputs: [...],
        bound: b, weight: w, name: ...}`` (see `Channel`); ``inputs`` /
        ``outputs`` index or name w and z (default all). The objective is
        ``sum weight_j ||T_j||^2``; channels with ``bound`` are constraints.
        "minimize H2 subject to H-inf <= gamma" is ``[{norm: h2, weight: 1},
        {norm: hinf, bound: gamma}]``. Without any weight the problem is a
        feasibility problem (the bounds, maximizing the coupling margin).
    backoff : float
        Relative back-off on the norms: the controller comes from the re-solve
        at ``objective <= (1 + backoff)^2 objective_opt`` maximizing the
        coupling margin (well-conditioned K). 0 keeps the optimal solution.
    pole_region : dict or PoleRegion, optional
        Closed-loop pole region (shared Lyapunov matrix), checked afterwards.
    cap_factor : float
        Cap on ``||X||, ||Y||`` in the re-solve relative to the optimal
        solution's (without weights: relative to 1e3).
    tol : float
        Relative tolerance of every channel's certificate.
    scale : bool
        Diagonal scaling of states, u, y before solving (exactly undone).
    solver_options, time_limit
        Clarabel settings / seconds per solve, as for `synthesis.hinfsyn`.
    rank_tol : float
        Tolerance of the stabilizability / detectability test.

    Returns
    -------
    MixedResult

    Raises
    ------
    ValueError
        Bad channels (unknown ``norm`` tag, signal, key) or options;
        `PlantError` for an H2 / peak channel whose feedthrough no controller
        cancels, or a plant no controller stabilizes.
    InfeasibleError
        The bounds cannot be met together (each bounded channel's smallest
        level on its own is in the message).
    CertificationError
        A channel's certified norm exceeds its LMI level (1 + tol), or the
        loop is unstable, or poles leave the region.
    """
    t0 = time.perf_counter()
    P, data = _as_plant(P, nmeas, ncon)
    resolved = _resolve_channels(channels, P, data.nw, data.nz)
    backoff = _check_number(backoff, "backoff")
    cap_factor = _check_number(cap_factor, "cap_factor", positive=True)
    tol = _check_number(tol, "tol")
    rank_tol = _check_number(rank_tol, "rank_tol", positive=True)
    if not isinstance(scale, bool):
        raise ValueError(f"scale must be True or False, got {scale!r}")
    region = PoleRegion.from_option(pole_region)
    settings = clarabel_settings(solver_options, time_limit)
    options = dict(channels=tuple(r.channel for r in resolved), backoff=backoff, pole_region=region,
                   cap_factor=cap_factor, tol=tol, scale=scale, time_limit=time_limit,
                   solver_options=None if solver_options is None else
                   types.MappingProxyType(dict(solver_options)), rank_tol=rank_tol)
    sc = compute_scaling(data) if scale else Scaling(np.ones(data.n), np.ones(data.nu), np.ones(data.ny))
    ds = apply_scaling(data, sc)
    check_stabilizable_detectable(ds, rank_tol=rank_tol)
    d0 = ds.replace(D22=np.zeros_like(ds.D22))
    _check_feedthrough(d0, resolved)
    check_region_fixed_modes(d0, region, rank_tol=rank_tol)
    d0, sol, levels, J, J_opt, solves, status = _solve_mixed(
        d0, resolved, region, settings, backoff, cap_factor, _dhat_feasible(d0, resolved))
    K, cond = finish_controller(d0, ds, sc, sol)
    K = _named(P, K, nmeas, ncon)
    CL = _closed_loop(P, K, nmeas, ncon)
    results, failures = [], []
    w_labels, z_labels = list(P.input_labels), list(P.output_labels)
    for r, level in zip(resolved, levels):
        cert, norm, ok = _certify_channel(CL, r, level, tol)
        if not ok:
            failures.append(f"{r.channel.name} ({r.channel.norm}): {cert.summary()}")
        results.append(ChannelResult(
            name=r.channel.name, norm=r.channel.norm, inputs=tuple(w_labels[i] for i in r.cols),
            outputs=tuple(z_labels[i] for i in r.rows), bound=r.channel.bound,
            weight=r.channel.weight, level=float(level), certified_norm=float(norm), certificate=cert))
    if failures:
        raise CertificationError("h2hinfsyn: the controller is not certified: " + "; ".join(failures),
                                 results[0].certificate)
    if region is not None:
        bad = region.violations(np.linalg.eigvals(CL.A))
        if bad:
            raise CertificationError(f"h2hinfsyn: closed-loop poles outside pole_region: "
                                     f"{'; '.join(bad)}", results[0].certificate)
    solve_time = float(sum(s.solve_time for s in solves))
    compile_time = float(sum(s.build_time + s.compile_time for s in solves))
    its = [s.iterations for s in solves]
    whole = _whole_loop_certificate(CL, tol)
    return MixedResult(hinf_certificate=whole,
        K=K, channels=tuple(results), objective=float(J), objective_opt=J_opt, closed_loop=CL,
        status=status, solver=solves[0].solver, solve_time=solve_time, compile_time=compile_time,
        wall_time=time.perf_counter() - t0,
        iterations=int(sum(its)) if all(i is not None for i in its) else None,
        solves=tuple(solves), conditioning=cond, options=types.MappingProxyType(options))


def _riccati_h2(P, data: PlantPartition, nmeas, ncon):
    reg = regularity(data)
    if not reg["regular"]:
        raise PlantError(
            f"method='riccati' needs D12 with full column rank ({data.nu}) and D21 with full row "
            f"rank ({data.ny}); got rank(D12)={reg['rank_D12']}, rank(D21)={reg['rank_D21']}. "
            f"Use method='lmi' for singular problems.")
    if np.any(data.D11):
        raise PlantError("method='riccati' (slycot SB10HD) needs D11 = 0; use method='lmi'")
    P0 = control.ss(data.A, np.hstack([data.B1, data.B2]), np.vstack([data.C1, data.C2]),
                    np.block([[data.D11, data.D12], [data.D21, np.zeros_like(data.D22)]]))
    t0 = time.perf_counter()
    try:
        K0 = control.h2syn(P0, nmeas, ncon)
    except Exception as exc:  # slycot raises its own error types
        raise NumericalError(f"slycot SB10HD failed: {exc}") from exc
    elapsed = time.perf_counter() - t0
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (K0.A, K0.B, K0.C, K0.D))
    if np.any(data.D22 != 0):
        Ak, Bk, Ck, Dk = loop_transform_d22(Ak, Bk, Ck, Dk, data.D22)
    return control.ss(Ak, Bk, Ck, Dk), elapsed


@single_blas_thread
def h2syn(P, nmeas: int, ncon: int, *, method: str = "lmi", backoff: float = 0.01,
          pole_region=None, tol: float = 1e-3, **options) -> H2Result:
    """H2-optimal output feedback, with an independent (Gramian) certificate.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (partition of `synthesis.hinfsyn`); the closed loop
        needs ``D11 + D12 Dk D21 = 0`` for a finite H2 norm.
    nmeas, ncon : int
    method : {"lmi", "riccati"}
        ``"lmi"``: the H2 channel of `h2hinfsyn` over all of w -> z (handles
        singular problems and pole regions). ``"riccati"``: slycot SB10HD
        through ``control.h2syn`` (regular problems with D11 = 0; no options).
    backoff : float
        Relative back-off on the H2 norm (LMI), as in `h2hinfsyn`.
    pole_region : dict or PoleRegion, optional
    tol : float
        Relative certificate tolerance.
    **options
        Further `h2hinfsyn` options (``cap_factor``, ``scale``,
        ``solver_options``, ``time_limit``, ``rank_tol``).

    Returns
    -------
    H2Result
    """
    t0 = time.perf_counter()
    if method not in ("lmi", "riccati"):
        raise ValueError(f"method must be 'lmi' or 'riccati', got {method!r}")
    if method == "riccati":
        given = dict(backoff=backoff, pole_region=pole_region, **options)
        extra = {k: v for k, v in given.items()
                 if not (k == "backoff" and v == 0.01) and not (k == "pole_region" and v is None)}
        if extra:
            raise ValueError(f"option(s) {sorted(extra)} do not apply to method='riccati' "
                             f"(slycot SB10HD has no such setting)")
        tol = _check_number(tol, "tol")
        P, data = _as_plant(P, nmeas, ncon)
        K, elapsed = _riccati_h2(P, data, nmeas, ncon)
        K = _named(P, K, nmeas, ncon)
        CL = _closed_loop(P, K, nmeas, ncon)
        from .certificate import gramian_norms
        norm = gramian_norms(CL.A, CL.B, CL.C, CL.D)[0] if \
            np.linalg.eigvals(CL.A).real.max() < 0 else math.inf
        cert = certify_gramian(CL, norm if math.isfinite(norm) else 0.0, "h2", tol)
        if not cert.certified:
            raise CertificationError(f"h2syn(method='riccati'): {cert.summary()}", cert)
        return H2Result(K=K, gamma=float(norm), gamma_opt=float(norm), closed_loop=CL,
                        certified_norm=cert.norm, certificate=cert, status="optimal",
                        method="riccati", solver="SB10HD", solve_time=elapsed, compile_time=0.0,
                        wall_time=time.perf_counter() - t0, iterations=None, solves=(),
                        conditioning=None,
                        options=types.MappingProxyType(dict(method="riccati", tol=tol)))
    res = h2hinfsyn(P, nmeas, ncon, [Channel(norm="h2", weight=1.0, name="h2")], backoff=backoff,
                    pole_region=pole_region, tol=tol, **options)
    ch = res.channels[0]
    return H2Result(
        K=res.K, gamma=ch.level, gamma_opt=math.sqrt(res.objective_opt), closed_loop=res.closed_loop,
        certified_norm=ch.certified_norm, certificate=ch.certificate, status=res.status, method="lmi",
        solver=res.solver, solve_time=res.solve_time, compile_time=res.compile_time,
        wall_time=time.perf_counter() - t0, iterations=res.iterations, solves=res.solves,
        conditioning=res.conditioning, options=types.MappingProxyType(dict(res.options, method="lmi")))
