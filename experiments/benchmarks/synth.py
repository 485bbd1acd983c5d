"""Synthesis benchmark: this toolkit's LMI designs against slycot's Riccati, from one run.

``semiactive bench synth`` prints, for

* random regular plants (rows of `experiments.benchmarks.synth_random`),
* the shipped quarter-car weights file (``synthesis/designs/quarter_car.yaml``),
* the shipped 6-axle weights file (``synthesis/designs/six_axle.yaml``),
  solved by its left/right mirror split (`synthesis.symmetry`),

the time and gamma of this toolkit and of python-control's ``control.hinfsyn``
(slycot SB10AD) on the same generalized plant (every method with one BLAS
thread, its fastest setting on the shared 2-core machine), and whether each gamma is
confirmed by its own closed loop (`synthesis.certify` at the gamma the
method reports). Speed is printed as a ratio to slycot measured in the same
run; the targets are checked with PASS/FAIL:

* quarter car: the whole design (build P, solve, certificate) <= 0.3 s (issue 10);
* 6-axle: the whole design <= 8 s on 2 cores (issue 10; best of 2 runs;
  1 with ``--repeats 0``), and its certified
  closed-loop norm within 0.5 % of the best certified value among this
  toolkit's, slycot's (only if its certificate holds) and, with ``--full``,
  the unstructured full-order LMI on all 45 states (takes minutes);
* mixed H2/H-inf quarter car (``synthesis/designs/quarter_car_mixed.yaml``):
  its H2 norm (road -> comfort output) <= the H-inf design's, its H-inf norm
  <= the file's bound; `synthesis.h2syn` against slycot SB10HD.

``--discrete`` runs instead `experiments.discrete_comparison` (the discrete-time
design against Tustin of the continuous K in the semi-active loop, quarter car,
1 kHz and 200 Hz; the generalized plant sampled by its performance energy, then,
for the record, by ``c2d(..., "zoh")``).

``--random`` runs instead the seeded random-plant family of
`experiments.benchmarks.synth_family` (classes regular, singular, D11 != 0,
lightly damped, badly scaled, unstable; 2-24 states) and prints per class the
certified %, the achieved / best-verified ratio and the time ratio to slycot;
``--backoff DELTA`` solves it at that `synthesis.hinfsyn` back-off instead of the
default (one run measures one back-off), ``--reconstruction`` with that way of
reconstructing K (`synthesis.hinfsyn`'s ``reconstruction``). Its targets: every
returned controller certified, and per class the achieved / best-verified ratio
<= 1.002 at the median and <= 1.005 at worst with ``gamma_opt`` never more than
0.1 % above a verified norm (issue 10's accuracy goal).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from threadpoolctl import threadpool_limits

from synthesis import SynthesisError, SynthesisWarning, certify, hinfsyn
from synthesis.design import build_generalized_plant, load_design, shipped_design, synthesize
from synthesis.symmetry import MirrorDesign, hinfsyn_mirror

#: Targets of issue 10 (issue 4's were 1 s and 30 s, aim 10 s).
QUARTER_CAR_SECONDS = 0.3
SIX_AXLE_SECONDS = 8.0
SIX_AXLE_AIM_SECONDS = 8.0
GAMMA_RELATIVE_GAP = 5e-3


@dataclass(frozen=True)
class PeerResult:
    """slycot SB10AD on a generalized plant.

    Attributes
    ----------
    gamma : float
        Gamma slycot reports (nan on failure).
    norm : float
        H-infinity norm of its own closed loop (certificate's AB13DD value).
    confirmed : bool
        Its closed loop is stable with norm <= reported gamma (1 + 1e-3).
    time : float
        [s] wall time of ``control.hinfsyn``.
    error : str
    """

    gamma: float
    norm: float
    confirmed: bool
    time: float
    error: str = ""


def slycot_peer(P, nmeas: int, ncon: int) -> PeerResult:
    """Time ``control.hinfsyn`` (slycot SB10AD) and certify its controller at the gamma it reports."""
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            K, _, gamma, _ = control.hinfsyn(P, nmeas, ncon)
    except Exception as error:  # slycot failures are data here
        return PeerResult(math.nan, math.nan, False, time.perf_counter() - start, f"slycot: {error}")
    elapsed = time.perf_counter() - start
    certificate = certify(P, K, nmeas, ncon, float(gamma))
    return PeerResult(float(gamma), certificate.norm, certificate.certified, elapsed)


def _timed(function: Callable[[], object], runs: int):
    """(best wall time, first wall time, last value) of ``runs`` >= 1 calls."""
    best, first, _, value = _timed_cpu(function, runs)
    return best, first, value


def _timed_cpu(function: Callable[[], object], runs: int):
    """(best wall time, first wall time, CPU time of the best run, last value) of ``runs`` >= 1
    calls. CPU time (this process, all threads) does not grow with other users' load the way
    wall time does: on a shared machine it is the better measure of the work done."""
    times, cpus, value = [], [], None
    for _ in range(runs):
        start, cpu = time.perf_counter(), time.process_time()
        value = function()
        times.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    best = int(np.argmin(times))
    return times[best], times[0], cpus[best], value


def _load_note() -> str:
    """The 1-minute load average against the core count (wall times are only comparable on a
    quiet machine)."""
    import os

    try:
        load = os.getloadavg()[0]
    except OSError:
        return ""
    cores = os.cpu_count() or 1
    quiet = "quiet" if load < 0.5 * cores else "LOADED: wall times are inflated, compare CPU times"
    return f"load average {load:.1f} on {cores} cores ({quiet})"


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def _random_section(print_fn) -> bool:
    from experiments.benchmarks.synth_random import bench_random_plants, format_rows

    print_fn("random regular plants (LMI = synthesis.hinfsyn with back-off and certificate; "
             "SB10AD = control.hinfsyn; ok = gamma confirmed by its own closed loop):")
    rows = bench_random_plants()
    for line in format_rows(rows).splitlines():
        print_fn("  " + line)
    return all(row.lmi_confirmed for row in rows)


def _quarter_car_section(repeats: int, print_fn) -> bool:
    path = shipped_design("quarter_car")
    best, first, cpu, design = _timed_cpu(lambda: synthesize(path), repeats + 1)
    earlier, earlier_first, earlier_cpu, earlier_design = _timed_cpu(
        lambda: synthesize(path, min_gamma="lmi", feedthrough="free"), repeats + 1)
    result = design.result
    generalized = design.generalized_plant
    peer = slycot_peer(generalized.P, generalized.nmeas, generalized.ncon)
    P = generalized.P
    print_fn(f"quarter car ({path.name}: P {P.nstates} states, {P.ninputs - generalized.ncon} w, "
             f"{P.noutputs - generalized.nmeas} z, {generalized.ncon} u, {generalized.nmeas} y); "
             f"whole design = read + build P + LMI + certificate, best of {repeats + 1}; "
             f"earlier = gamma_opt by the minimum-gamma LMI, Dk free (min_gamma='lmi', feedthrough='free'); {_load_note()}:")
    _print_table(print_fn, [
        ("this toolkit (LMI)", best, first, result.gamma_opt, result.gamma, result.certified_norm,
         result.certificate.certified, cpu, result.conditioning.controller_matrix_norm),
        ("earlier (min-gamma LMI)", earlier, earlier_first, earlier_design.result.gamma_opt,
         earlier_design.result.gamma, earlier_design.result.certified_norm,
         earlier_design.result.certificate.certified, earlier_cpu,
         earlier_design.result.conditioning.controller_matrix_norm),
        ("slycot SB10AD", peer.time, peer.time, math.nan, peer.gamma, peer.norm, peer.confirmed),
    ], peer.time)
    print_fn(f"    vs earlier: {best / earlier:.2f}x the wall time, {cpu / earlier_cpu:.2f}x the CPU time")
    print_fn(f"    unstable controller poles: this toolkit {result.unstable_controller_poles}, earlier "
             f"{earlier_design.result.unstable_controller_poles}")
    if peer.error:
        print_fn(f"    {peer.error}")
    ok = best <= QUARTER_CAR_SECONDS and result.certificate.certified
    print_fn(f"  target: quarter-car design <= {QUARTER_CAR_SECONDS:g} s including the certificate: "
             f"{best:.3f} s ({best / QUARTER_CAR_SECONDS:.2f} of the target) -> {_verdict(ok)}")
    return ok


def _six_axle_design(path, parallel: bool = False, **options) -> tuple[MirrorDesign, object]:
    """The 6-axle design by its mirror split: (MirrorDesign, GeneralizedPlant).

    ``parallel`` solves the two halves at once (the larger in a second thread).
    """
    spec = load_design(path)
    if getattr(spec, "structure", "mirror") == "mirror":
        design = synthesize(path, parallel=parallel, **options)
        details = design.details if isinstance(getattr(design, "details", None), MirrorDesign) else None
        if details is not None:
            return details, design.generalized_plant
    generalized = build_generalized_plant(spec)
    return hinfsyn_mirror(generalized.P, generalized.nmeas, generalized.ncon, plant=generalized.plant,
                          **{**spec.solver, "parallel": parallel, **options}), generalized


def _six_axle_section(runs: int, full: bool, print_fn) -> bool:
    path = shipped_design("six_axle")
    # the shipped file pins the earlier route (its record was measured with it): the "today" rows
    # override it with the defaults, the "earlier" row is the file as shipped
    today = dict(min_gamma="auto", feedthrough="auto")
    serial_elapsed, serial_first, serial_cpu, (serial, _) = _timed_cpu(lambda: _six_axle_design(path, **today),
                                                                       runs)
    elapsed, first, cpu, (mirror, generalized) = _timed_cpu(
        lambda: _six_axle_design(path, parallel=True, **today), runs)
    old_elapsed, old_first, old_cpu, (old, _) = _timed_cpu(
        lambda: _six_axle_design(path, min_gamma="lmi", feedthrough="free"), 1)
    # the Riccati route with Dk free from the start: no strictly proper solve to discard when
    # its K comes out unstable (the default's retry; see synthesis.lmi._stabilize)
    free_elapsed, free_first, free_cpu, (free, _) = _timed_cpu(
        lambda: _six_axle_design(path, parallel=True, min_gamma="auto", feedthrough="free"), runs)
    result = mirror.result
    P = generalized.P
    peer = slycot_peer(P, generalized.nmeas, generalized.ncon)
    print_fn(f"6-axle vehicle ({path.name}: P {P.nstates} states, {P.ninputs - generalized.ncon} w, "
             f"{P.noutputs - generalized.nmeas} z, {generalized.ncon} u, {generalized.nmeas} y); "
             f"whole design = read + build P + mirror split + two LMIs (serial, the default, or "
             f"parallel=True: two threads) + certificate of the assembled K on the full plant, best of "
             f"{runs} (halves: last parallel run; the target is checked on the parallel time); earlier = "
             f"gamma_opt by the minimum-gamma LMI, Dk free (the shipped file's pins), serial, 1 run; {_load_note()}:")
    rows = [("this toolkit (mirror, serial)", serial_elapsed, serial_first, serial.result.gamma_opt,
             serial.result.gamma, serial.result.certified_norm, serial.result.certificate.certified,
             serial_cpu, serial.result.conditioning.controller_matrix_norm),
            ("this toolkit (mirror, parallel)", elapsed, first, result.gamma_opt, result.gamma,
             result.certified_norm, result.certificate.certified, cpu,
             result.conditioning.controller_matrix_norm),
            ("Riccati route, Dk free (parallel)", free_elapsed, free_first, free.result.gamma_opt,
             free.result.gamma, free.result.certified_norm, free.result.certificate.certified, free_cpu,
             free.result.conditioning.controller_matrix_norm),
            ("earlier (min-gamma LMI, serial)", old_elapsed, old_first, old.result.gamma_opt, old.result.gamma,
             old.result.certified_norm, old.result.certificate.certified, old_cpu,
             old.result.conditioning.controller_matrix_norm),
            ("slycot SB10AD", peer.time, peer.time, math.nan, peer.gamma, peer.norm, peer.confirmed)]
    full_result = None
    if full:
        start = time.perf_counter()
        try:
            full_result = hinfsyn(P, generalized.nmeas, generalized.ncon)
            full_time = time.perf_counter() - start
            rows.append(("unstructured full-order LMI", full_time, full_time, full_result.gamma_opt,
                         full_result.gamma, full_result.certified_norm, full_result.certificate.certified))
        except SynthesisError as error:
            print_fn(f"    unstructured full-order LMI failed: {error}")
    _print_table(print_fn, rows, peer.time)
    if peer.error:
        print_fn(f"    {peer.error}")
    print_fn(f"    vs earlier: serial {serial_elapsed / old_elapsed:.2f}x / parallel {elapsed / old_elapsed:.2f}x "
             f"the wall time; serial {serial_cpu / old_cpu:.2f}x the CPU time")
    for half in (mirror.symmetric, mirror.antisymmetric):
        solves = half.design.solves if half.design is not None else ()
        detail = ", ".join(f"{s.stage} {s.formulation} {s.wall_time:.2f} s" +
                           (f" ({s.iterations} it, cones {list(s.psd_sizes)})" if s.psd_sizes else "")
                           for s in solves)
        print_fn(f"    {half.half.name:<13} half: {half.half.P.nstates:>2} states, {half.half.ncon} u, "
                 f"{half.half.nmeas} y; gamma_opt {_fmt(half.gamma_opt)}, gamma {half.gamma:.6g}; "
                 f"{half.wall_time:.2f} s [{detail}]")
    print_fn(f"    unstable controller poles: serial {serial.result.unstable_controller_poles}, parallel "
             f"{result.unstable_controller_poles}, Dk free {free.result.unstable_controller_poles}, earlier "
             f"{old.result.unstable_controller_poles}; halves' "
             f"feedthrough (parallel run): " + ", ".join(
                 f"{h.half.name} {h.design.feedthrough}" for h in (mirror.symmetric, mirror.antisymmetric)
                 if h.design is not None))
    print_fn(f"    split {mirror.split_time:.3f} s (coupling {mirror.split.coupling:.1e}), certificate on the "
             f"full plant {mirror.certify_time:.3f} s; controller order {result.K.nstates}")

    candidates = [result.certified_norm]
    names = ["this toolkit"]
    if peer.confirmed:
        candidates.append(peer.norm)
        names.append("slycot")
    if full_result is not None and full_result.certificate.certified:
        candidates.append(full_result.certified_norm)
        names.append("full LMI")
    best_norm = min(candidates)
    gap = result.certified_norm / best_norm - 1.0
    ok_time = elapsed <= SIX_AXLE_SECONDS and result.certificate.certified
    ok_gamma = gap <= GAMMA_RELATIVE_GAP and result.certificate.certified
    print_fn(f"  target: 6-axle design <= {SIX_AXLE_SECONDS:g} s (aim {SIX_AXLE_AIM_SECONDS:g} s) on 2 cores: "
             f"{elapsed:.2f} s ({elapsed / SIX_AXLE_SECONDS:.2f} of the target, "
             f"{elapsed / SIX_AXLE_AIM_SECONDS:.2f} of the aim) -> {_verdict(ok_time)}")
    print_fn(f"  target: certified norm within {GAMMA_RELATIVE_GAP:.1%} of the best certified value "
             f"({best_norm:.6g}, best of {', '.join(names)}): {result.certified_norm:.6g}, "
             f"{gap:+.3%} -> {_verdict(ok_gamma)}")
    if not full:
        print_fn("    (run with --full to add the unstructured full-order LMI on all states; it takes minutes)")
    return ok_time and ok_gamma


def _mixed_section(print_fn) -> bool:
    """The shipped mixed H2/H-inf quarter car against the shipped H-inf design, and
    `synthesis.h2syn` against slycot SB10HD on the H2 channel's plant."""
    from synthesis import h2syn
    from synthesis.certificate import gramian_norms

    hinf = synthesize(shipped_design("quarter_car"))
    start = time.perf_counter()
    mixed = synthesize(shipped_design("quarter_car_mixed"))
    mixed_time = time.perf_counter() - start
    h2ch, hch = mixed.result.channel("h2"), mixed.result.channel("hinf")
    P = hinf.generalized_plant.P
    cols = [P.input_labels.index(name) for name in h2ch.inputs]
    rows = [P.output_labels.index(name) for name in h2ch.outputs]
    CL = hinf.result.closed_loop
    h2_of_hinf = gramian_norms(CL.A, CL.B[:, cols], CL.C[rows], CL.D[rows][:, cols])[0]
    bound = hch.bound
    print_fn("mixed H2/H-inf quarter car (quarter_car_mixed.yaml: minimize ||road -> z_a_s||_2 s.t. "
             f"||w -> z||_inf <= {bound:g}) vs the H-inf design (quarter_car.yaml):")
    print_fn(f"  {'design':<22}{'H2 road->z_a_s':>16}{'H-inf w->z':>12}{'time [s]':>10}")
    print_fn(f"  {'H-inf (quarter_car)':<22}{h2_of_hinf:>16.6g}{hinf.certified_norm:>12.6g}{hinf.elapsed:>10.3f}")
    print_fn(f"  {'mixed':<22}{h2ch.certified_norm:>16.6g}{mixed.certified_norm:>12.6g}{mixed_time:>10.3f}")
    ok = h2ch.certified_norm <= h2_of_hinf and mixed.certified_norm <= bound * (1 + 1e-3)
    print_fn(f"  target: mixed H2 <= H-inf design's H2 and mixed H-inf <= {bound:g}: "
             f"{h2ch.certified_norm / h2_of_hinf - 1:+.2%} / {mixed.certified_norm:.6g} -> {_verdict(ok)}")
    # h2syn (LMI) vs slycot SB10HD on the whole quarter-car plant (regular: D12, D21 full rank)
    Q = P
    nm, nc = hinf.generalized_plant.nmeas, hinf.generalized_plant.ncon
    start = time.perf_counter()
    lmi = h2syn(Q, nm, nc)
    lmi_time = time.perf_counter() - start
    try:
        ric = h2syn(Q, nm, nc, method="riccati")
        ric_norm, ric_time = ric.certified_norm, ric.solve_time
    except SynthesisError as error:
        ric_norm, ric_time = math.nan, math.nan
        print_fn(f"    slycot SB10HD: {error}")
    print_fn(f"  h2syn on the whole plant (w -> z): LMI gamma_opt {lmi.gamma_opt:.6g}, certified {lmi.certified_norm:.6g} "
             f"({lmi_time:.3f} s); slycot SB10HD closed loop {ric_norm:.6g} ({ric_time:.3f} s); "
             f"gamma_opt / slycot {lmi.gamma_opt / ric_norm:.5f}")
    return ok


#: Accuracy goal of the random-plant family (issue 10): per class, achieved / best verified
#: at the median and at worst, and gamma_opt / best verified at most.
FAMILY_MEDIAN_RATIO, FAMILY_WORST_RATIO, FAMILY_GAMMA_OPT_RATIO = 1.002, 1.005, 1.001


def _family_section(print_fn, backoff: float | None = None, reconstruction: str | None = None) -> bool:
    from experiments.benchmarks.synth_family import bench_family, family_accuracy, format_family

    options = {} if backoff is None else {"backoff": backoff}
    if reconstruction is not None:
        options["reconstruction"] = reconstruction
    what = ("synthesis.hinfsyn defaults" if not options else
            "synthesis.hinfsyn, " + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                              for k, v in options.items()))
    print_fn(f"seeded random-plant family ({what} vs control.hinfsyn / slycot SB10AD; "
             "best = best verified closed-loop norm; ||K|| = norm of [Ak Bk; Ck Dk], median):")
    start = time.perf_counter()
    rows = bench_family(**options)
    elapsed = time.perf_counter() - start
    for line in format_family(rows).splitlines():
        print_fn("  " + line)
    returned = [r for r in rows if math.isfinite(r.lmi_norm)]
    ok = all(r.lmi_certified for r in returned)
    print_fn(f"  returned controllers certified: {sum(r.lmi_certified for r in returned)}/{len(returned)} "
             f"-> {_verdict(ok)}; plants solved: {len(returned)}/{len(rows)}")
    worst_median, worst_worst, worst_gap = family_accuracy(rows)
    accurate = not rows or (worst_median <= FAMILY_MEDIAN_RATIO and worst_worst <= FAMILY_WORST_RATIO
                            and worst_gap <= FAMILY_GAMMA_OPT_RATIO)
    print_fn(f"  accuracy goal: achieved / best verified <= {FAMILY_MEDIAN_RATIO:g} at the median and "
             f"<= {FAMILY_WORST_RATIO:g} at worst in every class, gamma_opt / best <= "
             f"{FAMILY_GAMMA_OPT_RATIO:g}: largest class median {worst_median:.4f}, worst {worst_worst:.4f}, "
             f"gamma_opt / best {worst_gap:.5f} -> {_verdict(accurate)}")
    ok = ok and accurate
    print_fn(f"  ({elapsed:.0f} s in all; LMI {sum(r.lmi_time for r in rows):.0f} s, slycot "
             f"{sum(r.slycot_time for r in rows):.0f} s)")
    return ok


def _fmt(value) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.6g}"


def _print_table(print_fn, rows, peer_time: float) -> None:
    """Rows ``(label, best, first, gamma_opt, gamma, norm, confirmed[, cpu, ||K||])``."""
    print_fn(f"  {'method':<32}{'time [s]':>10}{'first [s]':>11}{'CPU [s]':>9}{'gamma_opt':>12}{'gamma':>12}"
             f"{'CL norm':>12}{'confirmed':>11}{'||K||':>10}{'time/slycot':>13}")
    for row in rows:
        label, best, first, gamma_opt, gamma, norm, confirmed = row[:7]
        cpu, knorm = (row[7], row[8]) if len(row) > 7 else (math.nan, math.nan)
        ratio = best / peer_time if peer_time > 0 else math.inf
        print_fn(f"  {label:<32}{best:>10.3f}{first:>11.3f}{_fmt3(cpu):>9}{_fmt(gamma_opt):>12}{_fmt(gamma):>12}"
                 f"{_fmt(norm):>12}{'yes' if confirmed else 'NO':>11}{_fmt3(knorm):>10}{ratio:>12.2f}x")


def _fmt3(value) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.3g}"


def _discrete_section(print_fn) -> bool:
    """`experiments.discrete_comparison` on the shipped quarter car at 1 kHz and 200 Hz, with the
    generalized plant sampled by its performance energy (the default) and, for the record, by
    ``c2d(P, Ts, "zoh")`` (the performance output's value at the sampling instants)."""
    from experiments.discrete_comparison import compare_discrete, format_comparison
    from synthesis.design import load_design, shipped_design

    backoff = float(dict(load_design(shipped_design("quarter_car")).solver).get("backoff", 0.01))
    ok = True
    for sampling, what in (("energy", "the energy of the performance output over each period (default)"),
                           ("zoh", "c2d(P, Ts, 'zoh'): the performance output at the sampling instants")):
        start = time.perf_counter()
        rows = compare_discrete("quarter_car", (1000.0, 200.0), sampling=sampling)
        print_fn(f"discrete-time design (dhinfsyn) vs Tustin of the continuous K, quarter car (quarter_car.yaml), "
                 f"model-following scheme, paper damper, Figure 5 stand-in road, 5 s; P sampled by {what}; "
                 f"||lft(Pd,K)|| = discrete-time H-inf norm on that sampled P; comfort H2 = energy-sampled "
                 f"H2 norm road -> absorbed-power output:")
        for line in format_comparison(rows).splitlines():
            print_fn("  " + line)
        print_fn(f"  ({time.perf_counter() - start:.1f} s; fastest pole of the continuous K "
                 f"{rows[0].fastest_pole_hz:.3g} Hz)")
        for rate in dict.fromkeys(r.rate_hz for r in rows):
            t, d = (next(r for r in rows if r.rate_hz == rate and r.method == m) for m in ("tustin", "dhinfsyn"))
            # the discrete design is optimal for the sampled problem: nothing beats its gamma_opt, and
            # it sits within its back-off of it
            ok &= t.discrete_norm >= d.discrete_gamma_opt * (1 - 1e-6) and \
                d.discrete_norm <= (1 + backoff) * d.discrete_gamma_opt * (1 + 1e-3)
    print_fn(f"  check: at every rate and sampling, Tustin's sampled-loop norm >= the discrete gamma_opt and the "
             f"discrete design's <= (1 + backoff) gamma_opt -> {_verdict(ok)} (the ride metrics are reported, "
             f"not judged)")
    return ok


def run(repeats: int = 3, full: bool = False, print_fn: Callable[[str], None] = print,
        random: bool = False, discrete: bool = False, backoff: float | None = None,
        reconstruction: str | None = None) -> bool:
    """Run the benchmark, print the report, return True if every target passes
    (``random``: the random-plant family only, solved at ``backoff`` and with
    ``reconstruction`` if given, else at `synthesis.hinfsyn`'s defaults; ``discrete``: the
    discrete-vs-Tustin comparison only)."""
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 0:
        raise ValueError(f"repeats must be a whole number >= 0, got {repeats!r}")
    if backoff is not None:
        if not random:
            raise ValueError("backoff applies only to the random-plant family (random=True)")
        from plants.validation import require_nonnegative

        backoff = require_nonnegative("backoff", backoff)
    if reconstruction is not None:
        from synthesis.lmi import RECONSTRUCTIONS

        if not random:
            raise ValueError("reconstruction applies only to the random-plant family (random=True)")
        if reconstruction not in RECONSTRUCTIONS:
            raise ValueError(f"reconstruction must be one of {RECONSTRUCTIONS}, got {reconstruction!r}")
    print_fn("semiactive bench synth: H-infinity synthesis, this toolkit (cvxpy + Clarabel LMI, certified) "
             "vs slycot SB10AD (python-control control.hinfsyn); every method with one BLAS thread")
    # One BLAS thread for everyone: on a loaded 2-core machine OpenBLAS's spinning threads made
    # slycot 2-4x and the certificate 25x slower; the mirror design uses the cores by processes.
    with threadpool_limits(limits=1, user_api="blas"), warnings.catch_warnings():
        warnings.simplefilter("ignore", SynthesisWarning)
        if random or discrete:
            passed = _family_section(print_fn, backoff, reconstruction) if random else True
            if discrete:
                passed &= _discrete_section(print_fn)
            print_fn(f"overall: {_verdict(passed)}")
            return passed
        passed = _random_section(print_fn)
        passed &= _quarter_car_section(repeats, print_fn)
        passed &= _mixed_section(print_fn)
        passed &= _six_axle_section(1 + min(repeats, 1), full, print_fn)
    print_fn(f"overall: {_verdict(passed)}")
    return passed


def main(args) -> bool:
    """Entry point of ``semiactive bench synth`` (``args.repeats`` warm repeats, ``args.full``)."""
    return run(repeats=args.repeats, full=bool(getattr(args, "full", False)),
               random=bool(getattr(args, "random", False)), discrete=bool(getattr(args, "discrete", False)),
               backoff=getattr(args, "backoff", None), reconstruction=getattr(args, "reconstruction", None))
