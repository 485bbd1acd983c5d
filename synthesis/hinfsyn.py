"""Front end of H-infinity synthesis: `hinfsyn` and its result `HinfResult`.

Conventions are MATLAB's and python-control's: the last ``nmeas`` outputs of
``P`` are the measurements ``y``, the last ``ncon`` inputs the controls
``u``; the controller closes ``u = K y`` (positive feedback) and the closed
loop is ``lft(P, K)``; continuous time.

Pipeline: `synthesis.checks` (dimensions, finiteness, stabilizability and
detectability, imaginary-axis zeros -> warning), `synthesis.lmi.solve_lmi`
(or `synthesis.riccati` for ``method="riccati"``), then the independent
`synthesis.certificate`. A controller that fails its certificate is never
returned: `CertificationError` carries the failed certificate.
"""

from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass

import control
import numpy as np

from .certificate import Certificate, certify_closed_loop, single_blas_thread
from .checks import (
    CertificationError,
    check_imaginary_axis_zeros,
    check_stabilizable_detectable,
    partition_plant,
    unstable_poles,
    warn_unstable_controller,
)
from .lmi import RECONSTRUCTIONS, Conditioning, PoleRegion, apply_scaling, compute_scaling, solve_lmi
from .min_norm import MIN_NORM_BACKOFF
from .riccati import riccati_synthesis

__all__ = ["HinfResult", "hinfsyn", "STATUSES"]

#: Canonical statuses of a returned result (failures raise instead).
STATUSES = ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class HinfResult:
    """Certified H-infinity controller.

    Attributes
    ----------
    K : control.StateSpace
        Controller ``u = K y``; inputs named after P's measurement outputs,
        outputs after P's control inputs.
    gamma : float
        Level K is certified to: the LMI level K was designed at --
        ``(1 + backoff) * gamma_opt`` (raised to ``(1 + backoff)^(2^k)
        gamma_opt`` if the margin solve failed there, floored at 1e-4 of the
        open-loop size of w -> z when gamma_opt ~ 0; both warned), or the
        target ``gamma``, or ``gamma_opt`` when ``backoff=0``; for
        ``method="riccati"`` the gamma slycot reports. Guarantee: the closed
        loop is stable and ``certified_norm <= gamma * (1 + tol)``, checked
        independently of the solver.
    gamma_opt : float or None
        The best level of any full-order controller: from the Riccati gamma
        iteration (regular plants with D11 = 0, to 1e-6 relative, from above)
        or the minimum of the LMI (to solver accuracy); None with a target
        gamma. For ``method="riccati"``, slycot's gamma.
    closed_loop : control.StateSpace
        ``lft(P, K)``, inputs w, outputs z.
    certified_norm : float
        H-infinity norm of the closed loop (slycot AB13DD, confirmed by the
        own Hamiltonian bisection).
    certificate : Certificate
    status : str
        ``"optimal"`` or ``"optimal_inaccurate"`` (a solve was inaccurate but
        the certificate passed; a warning was issued).
    method : str
        ``"lmi"`` or ``"riccati"``.
    solver : str
        ``"CLARABEL"`` or ``"SB10AD"``.
    solve_time : float
        [s] time inside the solver(s).
    compile_time : float
        [s] cvxpy build + canonicalization (0 for riccati).
    wall_time : float
        [s] total of `hinfsyn`, certificate included.
    iterations : int or None
        Interior-point iterations, summed over the solves.
    solves : tuple
        `synthesis.lmi.SolveStats` of each solve (empty for riccati).
    conditioning : Conditioning or None
        Reconstruction conditioning (None for riccati).
    options : mapping
        The options used (read-only; ``pole_region`` normalized to a
        `synthesis.lmi.PoleRegion` or None).
    reconstruction : {"central", "min_norm"}
        How K came from the LMI solution (see `hinfsyn`'s ``reconstruction``).
    reconstruction_note : str
        Why ``"min_norm"`` was asked for and the central controller returned; empty
        otherwise.
    """

    K: control.StateSpace
    gamma: float
    gamma_opt: float | None
    closed_loop: control.StateSpace
    certified_norm: float
    certificate: Certificate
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
    reconstruction: str = "central"
    reconstruction_note: str = ""

    @property
    def unstable_controller_poles(self) -> int:
        """Number of poles of K in the open right half plane. Certified or not, an
        unstable K is unsafe around a saturating actuator (hinfsyn warns; see its
        ``stable_controller`` option)."""
        return unstable_poles(self.K)

    def summary(self) -> str:
        """A few lines with the numbers a user checks first."""
        opt = "n/a" if self.gamma_opt is None else f"{self.gamma_opt:.6g}"
        lines = [
            f"H-infinity controller ({self.method}, {self.solver}, status {self.status}): "
            f"{self.K.nstates} states, {self.K.ninputs} inputs, {self.K.noutputs} outputs",
            f"  gamma = {self.gamma:.6g} (certified), gamma_opt = {opt}, "
            f"||T_zw||inf = {self.certified_norm:.6g}",
            f"  closed loop: stability margin {self.certificate.stability_margin:.4g} 1/s, "
            f"fastest pole {self.certificate.fastest_pole:.4g} rad/s",
            f"  time: {self.wall_time:.3g} s total, {self.solve_time:.3g} s in the solver, "
            f"{self.compile_time:.3g} s building",
            f"  controller: {self.unstable_controller_poles} unstable pole(s)"
            + ("" if self.reconstruction == "central" else f", {self.reconstruction} reconstruction"),
        ]
        if self.reconstruction_note:
            lines.append(f"  reconstruction: {self.reconstruction_note}")
        if self.conditioning is not None:
            c = self.conditioning
            lines.append(
                f"  conditioning: cond(M, N) = {c.cond_factors:.3g}, coupling margin "
                f"{c.coupling_margin:.3g}, ||[Ak Bk; Ck Dk]|| = {c.controller_matrix_norm:.3g}, "
                f"fastest controller pole {c.controller_fastest_pole:.4g} rad/s")
        return "\n".join(lines)


def _number(value, name, *, positive=False, allow_none=False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value) or (positive and not value > 0) or value < 0:
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")
    return float(value)


def _named(P, K, nmeas, ncon):
    """Name K's signals after P's measurements (inputs) and controls (outputs)."""
    inputs = list(P.output_labels[-nmeas:])
    outputs = list(P.input_labels[-ncon:])
    return control.ss(K.A, K.B, K.C, K.D, inputs=inputs, outputs=outputs, name="K")


@single_blas_thread
def hinfsyn(P, nmeas, ncon, *, method="lmi", gamma=None, backoff=None, pole_region=None,
            time_limit=None, solver_options=None, tol=1e-3, formulation="auto",
            cap_factor=1.0, scale=True, rank_tol=1e-8, min_gamma="auto", feedthrough="auto",
            stable_controller=False, reconstruction="central"):
    """H-infinity synthesis of a full-order controller, with a certificate.

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas : int
        Number of measurements (last outputs of P).
    ncon : int
        Number of controls (last inputs of P).
    method : {"lmi", "riccati"}
        ``"lmi"``: Scherer-Gahinet-Chilali LMI (cvxpy + Clarabel), handles
        singular problems and pole regions. ``"riccati"``: slycot SB10AD
        cross-check (regular problems only; none of the LMI options apply).
    gamma : float, optional
        Target level; the LMI is solved as a feasibility problem at this
        level (maximizing the coupling margin). `InfeasibleError` if not
        achievable, with the achievable minimum in the message.
    backoff : float, optional
        Relative back-off ``delta`` (not with a target ``gamma``): K is certified at
        ``(1 + delta) gamma_opt``. After minimizing gamma, re-solve at ``(1 + delta)
        gamma_opt`` (``(1 + delta/2) gamma_opt`` with ``reconstruction="min_norm"``)
        maximizing the coupling margin ``mu`` in ``[[Y, I], [I, X]] >= mu I`` under a
        cap on ``||X||, ||Y||``, which makes K far better conditioned. 0 returns the
        gamma-optimal solution. Default: 0.01 with "central",
        `synthesis.min_norm.MIN_NORM_BACKOFF` (0.2 %) with "min_norm".
    pole_region : dict or PoleRegion, optional
        Closed-loop pole constraints (keys ``max_magnitude`` [rad/s],
        ``min_damping`` [-], ``min_decay`` [1/s]), imposed by D-stability
        LMIs with the shared Lyapunov matrix (conservative). Every
        closed-loop pole is checked after the solve.
    time_limit : float, optional
        [s] Clarabel ``time_limit`` for each solve; `SolverTimeLimitError` if hit.
    solver_options : dict, optional
        Further Clarabel settings (unknown names raise ValueError).
    tol : float
        Relative certificate tolerance: certified iff stable and
        ``||lft(P, K)||_inf <= gamma (1 + tol)``.
    formulation : {"auto", "reduced", "eliminated", "full", "projected"}
        LMI formulation (see `synthesis.lmi`); "auto" uses "reduced" unless a
        pole region needs "full" (and "eliminated" for the Dk-free solves of
        ``feedthrough="auto"``); "eliminated" also shrinks the Dk-free margin
        LMI by exact Schur complements (`synthesis.lmi.solve_lmi`);
        "projected" solves the minimum-gamma stage
        in (X, Y, gamma) only (Gahinet-Apkarian), needs backoff > 0.
    cap_factor : float
        Cap on ``||X||, ||Y||`` in the back-off problem relative to the
        minimum-gamma solution (>= 1 keeps it feasible).
    scale : bool
        Scale states, u and y before solving (exactly undone).
    rank_tol : float
        Relative tolerance of the PBH and zero tests in `synthesis.checks`.
    min_gamma : {"auto", "lmi", "riccati"}
        How ``gamma_opt`` is found (`synthesis.lmi.solve_lmi`): "auto" uses
        the Riccati gamma iteration on regular plants with ``D11 = 0`` (exact
        and fast; the margin solve at ``(1 + backoff) gamma_opt`` confirms it)
        and the minimum-gamma LMI otherwise.
    feedthrough : {"auto", "free"}
        The controller's ``Dk``: "auto" fixes it to 0 when ``D11 = 0`` (no
        loss in gamma, a smaller LMI); "free" keeps it a variable. The two
        give different controllers at the same gamma, and the semi-active loop
        tells them apart (a direct-scheme design measuring v_s wants "free").
        With "auto", a strictly proper K that comes out unstable is re-solved
        once with Dk free at the same level (`synthesis.lmi.solve_lmi`).
    reconstruction : {"central", "min_norm"}
        How K comes from the LMI solution (`synthesis.lmi.solve_lmi`). "central"
        (default): the inverse of the change of variables at ``(1 + backoff)
        gamma_opt``; one controller pole runs off as about ``1 / backoff``, so its
        back-off cannot be small. "min_norm" (`synthesis.min_norm`): the pair (X, Y)
        at ``(1 + backoff/2) gamma_opt``, then the controller of least
        ``||[[Ak, Bk], [Ck, Dk]]||_F`` meeting ``(1 + backoff) gamma_opt`` with that
        pair's closed-loop Lyapunov matrix (Dk free whatever ``feedthrough`` says),
        realization diagonally balanced: on the random-plant family at 0.2 % it is
        within 0.2 % of the best verified norm with a smaller K than "central" at 1 %,
        but on the quarter-car weights its fastest pole is faster (README, "Synthesis
        accuracy"), which is why it is not the default. It falls back to the central
        controller of the same pair with the reason in `HinfResult.reconstruction_note`
        (a target gamma, a pole region, backoff 0, or a failed or worse
        smallest-controller solve).
    stable_controller : bool
        Require a stable K (for a loop around a saturating or switched
        actuator): further re-solves with the other feedthrough and at raised
        levels (`synthesis.lmi.solve_lmi`); `UnstableControllerError` if none
        is stable. Without it an unstable K is returned with a
        `SynthesisWarning`; `HinfResult.unstable_controller_poles` counts
        its unstable poles.

    Returns
    -------
    HinfResult

    Raises
    ------
    ValueError
        Bad arguments or plant (dimension mismatch, non-finite entries); its
        subclass `PlantError` for a plant no controller can stabilize.
    InfeasibleError, NumericalError, SolverTimeLimitError
        Solver failures, with what was tried.
    CertificationError
        The controller failed the certificate (the certificate is attached).
    UnstableControllerError
        ``stable_controller=True`` and no stable controller was found.

    Notes
    -----
    BLAS is limited to one thread during the call (see
    `synthesis.certificate.single_blas_thread`). If ``gamma_opt`` is ~0
    (the disturbance can be decoupled exactly), the level is floored (see
    ``gamma`` of `HinfResult`); with ``backoff=0`` the certificate then
    usually fails: keep a back-off or give a target ``gamma``.
    """
    t0 = time.perf_counter()
    if isinstance(P, control.TransferFunction):
        P = control.ss(P)
    if method not in ("lmi", "riccati"):
        raise ValueError(f"method must be 'lmi' or 'riccati', got {method!r}")
    tol = _number(tol, "tol")
    if reconstruction not in RECONSTRUCTIONS:
        raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, got {reconstruction!r}")
    # (0.01, the default before it depended on the reconstruction, is accepted as "not given")
    if gamma is not None and backoff is not None and backoff != 0.01:
        raise ValueError(f"backoff={backoff!r} does not apply with a target gamma (the "
                         f"controller is designed at gamma={gamma!r} directly)")
    backoff_given = backoff
    if backoff is None:
        backoff = MIN_NORM_BACKOFF if reconstruction == "min_norm" and gamma is None else 0.01
    backoff = _number(backoff, "backoff")
    rank_tol = _number(rank_tol, "rank_tol", positive=True)
    if not isinstance(scale, bool):
        raise ValueError(f"scale must be True or False, got {scale!r}")
    options = dict(method=method, gamma=gamma, backoff=backoff,
                   pole_region=PoleRegion.from_option(pole_region),
                   time_limit=time_limit,
                   solver_options=None if solver_options is None else
                   types.MappingProxyType(dict(solver_options)),
                   tol=tol, formulation=formulation, cap_factor=cap_factor, scale=scale,
                   rank_tol=rank_tol, min_gamma=min_gamma, feedthrough=feedthrough,
                   stable_controller=stable_controller, reconstruction=reconstruction)
    data = partition_plant(P, nmeas, ncon)
    if method == "riccati":
        given = dict(gamma=gamma, backoff=None if backoff_given == 0.01 else backoff_given,
                     pole_region=pole_region,
                     time_limit=time_limit, solver_options=solver_options,
                     formulation=formulation, cap_factor=cap_factor, scale=scale,
                     min_gamma=min_gamma, feedthrough=feedthrough,
                     stable_controller=stable_controller, reconstruction=reconstruction)
        lmi_only = dict(gamma=None, backoff=None, pole_region=None, time_limit=None,
                        solver_options=None, formulation="auto", cap_factor=1.0, scale=True,
                        min_gamma="auto", feedthrough="auto", stable_controller=False,
                        reconstruction="central")
        for name, default in lmi_only.items():
            if given[name] != default:
                raise ValueError(f"option {name}={given[name]!r} does not apply to "
                                 f"method='riccati' (slycot SB10AD has no such setting)")
    sc = compute_scaling(data)
    check_stabilizable_detectable(apply_scaling(data, sc), rank_tol=rank_tol)
    check_imaginary_axis_zeros(apply_scaling(data, sc), rank_tol=rank_tol)

    if method == "riccati":
        design = riccati_synthesis(P, nmeas, ncon)
        K = design.K
        level = gamma_opt = design.gamma_claimed
        solver, solve_time, compile_time, iterations, solves, cond = \
            "SB10AD", design.solve_time, 0.0, None, (), None
        status = "optimal"
        region = None
    else:
        design = solve_lmi(data, nmeas, ncon, gamma=gamma, backoff=backoff,
                           pole_region=pole_region, cap_factor=cap_factor,
                           formulation=formulation, scale=scale,
                           solver_options=solver_options, time_limit=time_limit,
                           min_gamma=min_gamma, feedthrough=feedthrough,
                           stable_controller=stable_controller, reconstruction=reconstruction)
        # status of the solve K was reconstructed from (solve_lmi warned if inaccurate)
        inaccurate = design.solution.stats.status != "optimal"
        K = design.K
        level, gamma_opt = design.gamma, design.gamma_opt
        solves = design.solves
        solver = design.solution.stats.solver
        solve_time = float(sum(s.solve_time for s in solves))
        compile_time = float(sum(s.build_time + s.compile_time for s in solves))
        its = [s.iterations for s in solves]
        iterations = int(sum(its)) if all(i is not None for i in its) else None
        cond = design.conditioning
        status = "optimal_inaccurate" if inaccurate else "optimal"
        region = options["pole_region"]

    K = _named(P, K, nmeas, ncon)
    CL = P.lft(K, ncon, nmeas)
    CL = control.ss(CL.A, CL.B, CL.C, CL.D, inputs=list(P.input_labels[:-ncon]),
                    outputs=list(P.output_labels[:-nmeas]), name="closed_loop")
    cert = certify_closed_loop(CL, level, tol)
    if not cert.certified:
        hint = ""
        data_scale = 1.0 + np.linalg.norm(P.D) + np.linalg.norm(P.B) * np.linalg.norm(P.C)
        if gamma_opt is not None and cert.stable and gamma_opt < 1e-6 * data_scale:
            hint = (" (gamma_opt is at round-off level: the disturbance can be decoupled "
                    "exactly; keep backoff > 0 or give a target gamma= well above the "
                    "solver tolerance)")
        raise CertificationError(
            f"hinfsyn(method={method!r}): the controller is not certified: "
            f"{cert.summary()}{hint}", cert)
    if region is not None:
        bad = region.violations(np.linalg.eigvals(CL.A))
        if bad:
            raise CertificationError(
                f"hinfsyn: closed-loop poles outside pole_region: {'; '.join(bad)}", cert)
    warn_unstable_controller(K, f"hinfsyn(method={method!r})")
    return HinfResult(
        K=K, gamma=float(level), gamma_opt=gamma_opt, closed_loop=CL,
        certified_norm=cert.norm, certificate=cert, status=status, method=method,
        solver=solver, solve_time=solve_time, compile_time=compile_time,
        wall_time=time.perf_counter() - t0, iterations=iterations, solves=tuple(solves),
        conditioning=cond, options=types.MappingProxyType(options),
        reconstruction=getattr(design, "reconstruction", "central"),
        reconstruction_note=getattr(design, "reconstruction_note", ""),
    )
