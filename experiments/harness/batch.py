"""Batch path: many cases of one structure as one compiled computation, ride metrics streamed.

:func:`simulate_metrics` returns, for every case, the dictionary
``experiments.metrics.ride_metrics(simulate(case)[0])`` would return, without
keeping any trajectory:

* The loop is the compiled engine's (:mod:`experiments.harness.casadi_engine`,
  same period function, same RK4 step, same damper map), with the metrics
  accumulated at every integration step in extra states of the period
  (:class:`MetricStream`): running sums for the trapezoidal means, the
  Tustin filters of :mod:`experiments.metrics` as second-order sections in
  the same direct form II transposed as ``scipy.signal.sosfilt``, the
  running absorbed power and its final window, the maximum travel and the
  switch counter's hysteresis gate. Memory is the road of the cases being
  run, independent of the number of cases.
* Shared graph: the plant's matrices (and those of the controller's
  continuous part), the damper lag, the static tyre loads and the run
  length are *inputs* of the compiled function, not constants. Cases whose
  plants differ only in parameter values (a sprung-mass or tyre-stiffness
  variant: same sparsity), whose dampers differ only in bandwidth, and whose
  controllers differ only in ``Controller.parameters`` share one function.
* Batch dimension, two backends. ``"lanes"`` (default with a C compiler):
  the period's instructions written as C over lanes of cases, SIMD across
  cases, a whole sub-batch over the whole run in one C call per job
  (:mod:`experiments.harness.lanes`); with ``threads > 1`` sub-batches of
  every group run as independent jobs on a thread pool (the C call
  releases the GIL). ``"casadi"``: a chunk of :data:`PERIODS_PER_CALL`
  controller periods (an MX function calling the period) ``map``-ped over a
  sub-batch of cases, ``"thread"`` with ``threads > 1`` (CasADi's own
  threads), chained over the run; ``jit`` compiles the chunk to C once per
  structure and machine (:func:`experiments.harness.casadi_engine.compile_to_c`).
  Both compute the same instructions in the same order: equal to the bit.
* Sensor noise (``SimulationCase.sensor_noise``) is data: the period's road
  input ends with the sample's noise, so noise variants share the function.

The controller a case runs may have been built for a *nominal* plant and
damper of the same layout (``SimulationCase`` allows it): a robustness study
keeps the law's nominal constants while the simulated vehicle varies.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
import threading
import weakref
from concurrent.futures import Future, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from experiments.harness import lanes
from experiments.harness.case import SimulationCase
from experiments.harness.casadi_engine import (PERIODS_PER_CALL, _evaluate, _identity, _build_period,
                                               compile_to_c, initial_state, parameter_vector)
from experiments.harness.loop import LoopModel, SimulationDiverged, build_loop, check_step_size, noise_samples
from experiments.metrics import PAPER_WINDOW, SWITCH_THRESHOLD_FRACTION, tustin_sos
from plants.damper import SemiActiveDamper

#: Matrices of :class:`LoopModel` passed to the compiled batch function as inputs.
_LOOP_FIELDS = ("A", "B_r", "B_u", "C", "D_r", "D_u", "C_v", "K_A", "K_B", "W_x", "W_r", "W_f",
                "H_x", "H_c", "H_r", "H_f")
#: Road samples of one sub-batch held at once [float64 entries, ~64 MB]; bounds memory.
_MAX_ROAD_ENTRIES = 8 * 1024 * 1024
_CACHE_SIZE = 16
#: Lane-kernel jobs per thread a group is cut into (with ``threads > 1``; see :func:`_batches`).
_JOBS_PER_THREAD = 4
_FUNCTIONS: OrderedDict[Hashable, Any] = OrderedDict()


# -- the metrics, accumulated inside the compiled period ----------------------------------------
@dataclass(frozen=True)
class _Layout:
    """Offsets of the accumulators in the metric state (see :class:`MetricStream`)."""

    n_q: int
    n_ap: int
    n_wk: int
    n_c: int

    def slices(self) -> dict[str, slice]:
        sizes = [("q_sum", self.n_q), ("z_ap", self.n_ap),
                 ("z_wk", self.n_wk), ("integral", 1), ("p_prev", 1), ("window_sum", 1), ("max_travel", 1), ("variation", 1), ("direction", self.n_c), ("low", self.n_c),
                 ("high", self.n_c), ("extreme", self.n_c), ("count", self.n_c), ("bad", 1)]
        out, start = {}, 0
        for name, size in sizes:
            out[name] = slice(start, start + size)
            start += size
        return out

    @property
    def size(self) -> int:
        return max(piece.stop for piece in self.slices().values())


class MetricStream:
    """Ride metrics of :func:`experiments.metrics.ride_metrics`, accumulated step by step in CasADi.

    Trapezoidal means over the record are ``dt sum_k w_k q_k`` (``w_k`` 1/2 at
    both ends, 1 inside): running weighted sums of every integrand ``q``
    (body acceleration squared, pitch and roll squared for vehicles,
    absorbed power, Wk-weighted acceleration squared and to the fourth,
    summed squared tyre-force ratios, damper power). The switch counter is
    the hysteresis gate of :func:`experiments.metrics.count_switches` run on
    every sample (equivalent to running it on the turning points: inside a
    monotone run the gate can only act once, and the extreme it keeps is the
    run's end). Steps past the last sample (``k > N``, padding of the last
    chunk) are masked out.

    Parameters
    ----------
    loop : LoopModel
        The (symbolic) loop; its ``C``, ``D_r``, ``D_u``, ``C_v`` give the outputs.
    rows : dict
        Output row indices: ``accel``, ``pitch``/``roll`` (or None), ``tire_force``, ``x_def`` (per corner).
    dt : float
        Integration step [s].
    threshold : float
        Switch hysteresis width [N s/m].
    symbols : dict
        Per-case symbols: ``inverse_load`` (n_corners,), ``last`` (N), ``window`` (first window index).
    """

    def __init__(self, loop: LoopModel, rows: dict[str, Any], dt: float, threshold: float,
                 symbols: dict[str, Any]) -> None:
        self.loop, self.rows, self.dt, self.threshold, self.symbols = loop, rows, dt, threshold, symbols
        self.sos_ap = tustin_sos("absorbed_power", dt)
        self.sos_wk = tustin_sos("wk", dt)
        n_q = 6 + sum(rows[name] is not None for name in ("pitch", "roll"))
        self.layout = _Layout(n_q=n_q, n_ap=2 * len(self.sos_ap), n_wk=2 * len(self.sos_wk), n_c=loop.n_corners)
        self.size = self.layout.size
        self.slices = self.layout.slices()

    @staticmethod
    def _sosfilt(sos: np.ndarray, value: Any, z: Any) -> tuple[Any, Any]:
        """One sample through cascaded sections, direct form II transposed (as ``scipy.signal.sosfilt``)."""
        states = []
        for i, (b0, b1, b2, a0, a1, a2) in enumerate(sos):
            b0, b1, b2, a1, a2 = b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0
            z0, z1 = z[2 * i], z[2 * i + 1]
            out = b0 * value + z0
            states += [b1 * value - a1 * out + z1, b2 * value - a2 * out]
            value = out
        return value, ca.vertcat(*states)

    def _outputs(self, rows: Any, x: Any, road: Any, force: Any) -> Any:
        loop = self.loop
        return ca.mtimes(loop.C[rows, :], x) + ca.mtimes(loop.D_r[rows, :], road) + ca.mtimes(loop.D_u[rows, :], force)

    def step(self, acc: Any, k: Any, x: Any, c: Any, added: Any, road: Any, previous: Any, *,
             repeated: bool = False, may_start: bool = True) -> Any:
        """Accumulators after sample ``k`` (state ``x``, coefficient ``c`` over the step, added force,
        road at ``t_k``, coefficient of the step before).

        ``repeated``: ``c`` is known to equal ``previous`` (the same expression): then the switch
        gate and the total variation are left as they are, which is what their updates would give
        (the gate has already seen ``c``: its extremes contain it, and it cannot switch on a value
        it did not switch on; the variation would add ``|c - previous| = 0``). A third of the
        metric instructions of such a step are saved. ``may_start`` False: ``k`` is known to be > 0
        (a period's later steps), so the first-sample terms are left out.

        Masks are arithmetic (0/1 weights), not ``if_else``: every instruction here runs
        ``n_steps`` times per case, and the metrics would otherwise cost more than the loop.
        """
        get = {name: acc[piece] for name, piece in self.slices.items()}
        dt, rows = self.dt, self.rows
        last, window, inverse_load = self.symbols["last"], self.symbols["window"], self.symbols["inverse_load"]
        valid, final = k <= last, k == last
        first = (k == 0) if may_start else 0.0
        # trapezoid weights over the record and over the paper's final window (0 past the end); k = 0,
        # k = last and k = window are valid samples (window <= last), so a weight is a mask minus its
        # halved ends (exact: all terms are 0, 1/2 or 1)
        half_final = 0.5 * final
        weight = valid - half_final if not may_start else valid - 0.5 * first - half_final
        window_weight = (k >= window) * valid - 0.5 * (k == window) - half_final
        v_def = ca.mtimes(self.loop.C_v, x)
        force = c * v_def if added is None else c * v_def + added
        accel = self._outputs([rows["accel"]], x, road, force)
        tire = self._outputs(rows["tire_force"], x, road, force)
        travel = self._outputs(rows["x_def"], x, road, force)
        p_out, z_ap = self._sosfilt(self.sos_ap, accel, get["z_ap"])
        w_out, z_wk = self._sosfilt(self.sos_wk, accel, get["z_wk"])
        power = p_out ** 2
        w_squared = w_out ** 2
        q = [accel ** 2]
        for name in ("pitch", "roll"):
            if rows[name] is not None:
                q.append(self._outputs([rows[name]], x, road, force) ** 2)
        q += [power, w_squared, w_squared ** 2, ca.sumsqr(tire * inverse_load), ca.dot(force, v_def)]
        new = dict(get)
        new["q_sum"] = get["q_sum"] + weight * ca.vertcat(*q)
        new["z_ap"], new["z_wk"] = z_ap, z_wk
        # running absorbed power AP(t_k) = (1/t_k) int_0^t_k p (cumulative trapezoid), AP(0) = p(0)
        integral = get["integral"] + 0.5 * dt * (get["p_prev"] + power)
        if may_start:
            integral = (1.0 - first) * integral
            running = ca.if_else(first, power, integral / ca.fmax(k * dt, dt))
        else:
            running = integral / (k * dt)  # k >= 1
        new["integral"], new["p_prev"] = integral, power
        new["window_sum"] = get["window_sum"] + window_weight * running
        new["max_travel"] = ca.fmax(get["max_travel"], valid * ca.mmax(ca.fabs(travel)))
        if repeated:
            return ca.vertcat(*(new[name] for name in self.slices))
        change = ca.sum1(ca.fabs(c - previous))
        new["variation"] = get["variation"] + (valid * (1.0 - first) * change if may_start else valid * change)
        # the hysteresis gate of count_switches, per corner; low/high start at +-inf (initial_accumulators)
        # and only matter while the direction is 0; past the end only the (masked) count matters
        thr, direction, extreme = self.threshold, get["direction"], get["extreme"]
        low, high = ca.fmin(get["low"], c), ca.fmax(get["high"], c)
        rest, rising = direction == 0, direction == 1
        falling = 1.0 - rest - rising
        up0 = c - low > thr
        down0 = (1.0 - up0) * (high - c > thr)
        extend_up = c > extreme
        switch_down = (1.0 - extend_up) * (extreme - c > thr)
        extend_down = c < extreme
        switch_up = (1.0 - extend_down) * (c - extreme > thr)
        left_rest = up0 + down0
        switched = rest * left_rest + rising * switch_down + falling * switch_up
        moved = rest * left_rest + rising * (extend_up + switch_down) + falling * (extend_down + switch_up)
        new["direction"] = rest * (up0 - down0) + rising * (1.0 - 2.0 * switch_down) + falling * (2.0 * switch_up - 1.0)
        new["low"], new["high"] = low, high
        new["extreme"] = ca.if_else(moved, c, extreme)  # exactly c (extreme + moved * (c - extreme) is not)
        new["count"] = get["count"] + valid * switched
        return ca.vertcat(*(new[name] for name in self.slices))

    def finish(self, acc: Any, x: Any, xc: Any, command: Any) -> Any:
        """Accumulators at the end of a period: ``bad`` sums the states and commands, so it stops being
        finite once one of them does (``0 * x`` would be simplified away by CasADi)."""
        piece = self.slices["bad"]
        total = ca.sum1(x) + (ca.sum1(xc) if xc.numel() else 0) + ca.sum1(command)
        return ca.vertcat(acc[:piece.start], acc[piece] + total, acc[piece.stop:])

    def initial(self) -> np.ndarray:
        """Accumulators at t = 0: zeros, but the gate's running minimum and maximum start at +inf / -inf."""
        acc = np.zeros(self.size)
        acc[self.slices["low"]], acc[self.slices["high"]] = np.inf, -np.inf
        return acc

    def metrics(self, acc: np.ndarray, case: SimulationCase, window: int, has: dict[str, bool]) -> dict[str, float]:
        """The metrics dictionary (keys and order of ``ride_metrics``) from the final accumulators."""
        get = {name: acc[piece] for name, piece in self.slices.items()}
        n, dt, n_c = case.n_steps, case.dt, self.loop.n_corners
        duration = n * dt  # t[-1] - t[0] of case.time() (t_k = k * dt), without building it
        trapezoid = dt * get["q_sum"]
        names = ["accel"] + [name for name in ("pitch", "roll") if has[name]] + \
            ["power", "w2", "w4", "tire", "energy"]
        integral = dict(zip(names, trapezoid))
        metrics = {"rms_accel": float(np.sqrt(integral["accel"] / duration))}
        for name in ("pitch", "roll"):
            if has[name]:
                metrics[f"rms_{name}_accel"] = float(np.sqrt(integral[name] / duration))
        ap_last = float(integral["power"] / duration)  # AP(T): the running mean at the last sample
        metrics["absorbed_power"] = ap_last
        inside = n + 1 - window
        if inside < 2:
            metrics["absorbed_power_paper"] = ap_last
        else:
            window_integral = dt * get["window_sum"][0]
            metrics["absorbed_power_paper"] = float(window_integral / (n * dt - window * dt))
        metrics["wk_rms"] = float(np.sqrt(integral["w2"] / duration))
        metrics["vdv"] = float(integral["w4"] ** 0.25)
        metrics["rms_tire_force_ratio"] = float(np.sqrt(integral["tire"] / duration / n_c))
        metrics["max_travel"] = float(get["max_travel"][0])
        metrics["damper_energy"] = float(integral["energy"])
        metrics["switches_per_s"] = float(np.sum(get["count"]) / duration / n_c)
        metrics["damping_total_variation"] = float(get["variation"][0] / duration / n_c)
        return metrics


# -- the shared graph ---------------------------------------------------------------------------
def _pattern(matrix: np.ndarray) -> ca.Sparsity:
    return ca.sparsify(ca.DM(np.asarray(matrix, dtype=float))).sparsity()


@dataclass(frozen=True, eq=False)
class _Pattern:
    """Structure of one loop matrix in the batch graph: its nonzeros, and which of them are the
    constants +-1 (kinematic identities such as ``dx/dt = v``, the same in every variant; kept as
    constants so the compiled code need not multiply by them), the others being inputs."""

    sparsity: ca.Sparsity
    units: np.ndarray  # per nonzero (CasADi order): +-1 for a constant entry, 0 for an input

    @property
    def free(self) -> int:
        return int(np.count_nonzero(self.units == 0))

    def symbolic(self, name: str) -> tuple[Any, Any]:
        """(the matrix as SX with its inputs in place, the column of those inputs)."""
        free = ca.SX.sym(name, self.free)
        entries, j = [], 0
        for unit in self.units:
            if unit:
                entries.append(ca.SX(float(unit)))
            else:
                entries.append(free[j])
                j += 1
        return ca.SX(self.sparsity, ca.vertcat(*entries)), free


def _loop_values(loop: LoopModel, patterns: dict[str, _Pattern]) -> np.ndarray:
    """The loop's input entries (nonzeros other than the constant +-1) in CasADi's column-major order."""
    parts = []
    for name, pattern in patterns.items():
        sparsity = pattern.sparsity
        matrix = np.asarray(getattr(loop, name), dtype=float).reshape(sparsity.size1(), sparsity.size2())
        rows, cols = sparsity.get_triplet()
        parts.append(matrix[rows, cols][pattern.units == 0])
    return np.concatenate(parts) if parts else np.zeros(0)


def _loop_signature(loop: LoopModel) -> tuple[Hashable, dict[str, _Pattern]]:
    """Sparsity and constant entries of every loop matrix (the batch graph's structure), and the patterns."""
    patterns, signature = {}, []
    for name in _LOOP_FIELDS:
        value = getattr(loop, name)
        if value is None:
            signature.append((name, None))
            continue
        value = np.asarray(value, dtype=float)
        if value.size == 0:  # stays a (constant) empty matrix
            signature.append((name, value.shape))
            continue
        sparsity = _pattern(value)
        rows, cols = sparsity.get_triplet()
        nonzeros = value[rows, cols]
        units = np.where(np.abs(nonzeros) == 1.0, nonzeros, 0.0)
        patterns[name] = _Pattern(sparsity, units)
        signature.append((name, value.shape, tuple(rows), tuple(cols), units.tobytes()))
    signature += [loop.output_names, loop.state_names]
    return tuple(signature), patterns


class _SymbolicLag:
    """A :class:`SemiActiveDamper` whose lag pole ``exp(-dt / tau)`` is a symbol (0 for an ideal damper:
    ``target + (c - target) * 0`` is ``target``, what the ideal damper returns)."""

    def __init__(self, damper: SemiActiveDamper, pole: Any) -> None:
        self._damper, self._pole = damper, pole

    def __getattr__(self, name: str) -> Any:
        return getattr(self._damper, name)

    def step_coefficient(self, c_realized: Any, c_command: Any, dt: float, *, ops: Any = None) -> Any:
        target = self._damper.clip(c_command, ops=ops)
        return target + (c_realized - target) * self._pole


def _damper_key(damper: Any) -> Hashable:
    if type(damper) is SemiActiveDamper:  # lagged dampers share a graph (the pole is an input); ideal ones
        # have their own, in which a held command gives the same coefficient at every step of a period
        return ("semi-active", float(damper.c_min), float(damper.c_max), damper.bandwidth_hz is None)
    return _identity(damper)


def _rows(case: SimulationCase, loop: LoopModel) -> dict[str, Any]:
    names = list(loop.output_names)
    plant = case.plant
    index = {name: i for i, name in enumerate(names)}
    try:
        rows = {"accel": index[plant.body_acceleration_output],
                "tire_force": [index[name] for name in plant.corner_signals("tire_force")],
                "x_def": [index[name] for name in plant.corner_signals("x_def")]}
    except KeyError as error:
        raise ValueError(f"plant {getattr(plant, 'name', plant)!r} has no output {error.args[0]!r} "
                         f"(needed by the ride metrics)") from None
    rows["pitch"], rows["roll"] = index.get("a_pitch"), index.get("a_roll")
    return rows


@dataclass
class _Group:
    """One compiled batch function and what its inputs are made of."""

    chunk: ca.Function | None  # CasADi's chunk of PERIODS_PER_CALL periods (None when a lane kernel runs)
    stream: MetricStream
    patterns: dict[str, _Pattern]
    n_loop: int
    n_s: int
    has: dict[str, bool]
    kernel: Any = None  # lanes.LaneKernel when the period is compiled over lanes of cases
    #: :func:`_loop_values` of the loops run so far (a loop's values do not change: it is frozen)
    values: weakref.WeakKeyDictionary = field(default_factory=weakref.WeakKeyDictionary)


def _key(case: SimulationCase, loop: LoopModel, mode: Hashable,
         signature: tuple[Hashable, dict[str, _Pattern]] | None = None) -> tuple[Hashable, dict[str, _Pattern]]:
    signature, patterns = _loop_signature(loop) if signature is None else signature
    controller = case.controller
    key = (signature, controller.structure_key(), _identity(controller.plant), _identity(controller.damper),
           _damper_key(case.damper), type(case.plant).__qualname__, tuple(case.plant.corners),
           case.plant.body_acceleration_output, case.dt, case.steps_per_sample,
           () if case.sensor_noise is None else tuple(name for name, _ in case.sensor_noise.std), mode)
    return key, patterns


def _group(case: SimulationCase, loop: LoopModel, key: Hashable, patterns: dict[str, _Pattern],
           jit: bool, backend: str) -> _Group:
    entry = _FUNCTIONS.get(key)
    if entry is not None:
        _FUNCTIONS.move_to_end(key)
        return entry
    built = {name: pattern.symbolic(name) for name, pattern in patterns.items()}
    symbolic = replace(loop, **{name: matrix for name, (matrix, _) in built.items()})
    n_c = loop.n_corners
    pole = ca.SX.sym("pole")
    per_case = {"inverse_load": ca.SX.sym("inverse_load", n_c), "last": ca.SX.sym("last"),
                "window": ca.SX.sym("window")}
    lagged = type(case.damper) is SemiActiveDamper and case.damper.bandwidth_hz is not None
    damper = _SymbolicLag(case.damper, pole) if lagged else case.damper  # ideal: pole 0, an unused input
    threshold = SWITCH_THRESHOLD_FRACTION * (float(case.damper.c_max) - float(case.damper.c_min)) \
        if np.isfinite(float(case.damper.c_max) - float(case.damper.c_min)) else 0.0
    rows = _rows(case, loop)
    stream = MetricStream(symbolic, rows, case.dt, threshold, per_case)
    extra = [*(free for _, free in built.values()), pole, per_case["inverse_load"], per_case["last"],
             per_case["window"]]
    period = _build_period(case, symbolic, ca.SX, damper=damper, extra_params=extra, stream=stream)
    n_s = period.size1_in(0)
    kernel = None
    if backend == "lanes":
        try:
            kernel = lanes.compile_kernel(period, steps_per_sample=case.steps_per_sample, dt=case.dt, n_corners=n_c)
        except lanes.UnsupportedPeriod:
            kernel = None  # an operation the lane generator does not write: CasADi's compiled chunk
    chunk = None if kernel is not None else _chunk(period, jit)
    entry = _Group(chunk=chunk, stream=stream, patterns=patterns, n_loop=n_s - stream.size, n_s=n_s,
                   has={"pitch": rows["pitch"] is not None, "roll": rows["roll"] is not None}, kernel=kernel)
    _FUNCTIONS[key] = entry
    while len(_FUNCTIONS) > _CACHE_SIZE:
        _FUNCTIONS.popitem(last=False)
    return entry


def _chunk(period: ca.Function, jit: bool) -> ca.Function:
    """:data:`PERIODS_PER_CALL` periods in a row (an MX function), the state handed from one to the next."""
    s = ca.MX.sym("s", period.size1_in(0))
    R = ca.MX.sym("R", period.size1_in(1), PERIODS_PER_CALL)
    T = ca.MX.sym("T", 1, PERIODS_PER_CALL)
    p = ca.MX.sym("p", period.size1_in(3))
    state = s
    for j in range(PERIODS_PER_CALL):
        state = period(state, R[:, j], T[0, j], p)
    chunk = ca.Function("chunk", [s, R, T, p], [state], ["s", "R", "T", "p"], ["s_end"])
    return compile_to_c(chunk) if jit else chunk


def _window_start(case: SimulationCase) -> int:
    """First sample of the paper's final absorbed-power window: the first ``k`` with
    ``t_k >= t_N - window (1 + 1e-9)``, as ``metrics.final_window_mean`` selects it on ``case.time()``
    (``t_k = k * dt`` in the same floating-point arithmetic; no time array is built)."""
    n, dt = case.n_steps, case.dt
    threshold = n * dt - PAPER_WINDOW * (1.0 + 1e-9)
    k = max(0, int(np.floor(threshold / dt)) - 2)  # below the answer: k dt < threshold
    while k < n and k * dt < threshold:
        k += 1
    return k


def _case_parameters(case: SimulationCase, loop: LoopModel, group: _Group, window: int) -> np.ndarray:
    pole = case.damper.discrete_pole(case.dt) if type(case.damper) is SemiActiveDamper else 0.0
    loads = np.asarray(case.plant.static_tire_loads, dtype=float).reshape(-1)
    values = group.values.get(loop)
    if values is None:  # ~0.3 ms a loop: once per loop, not per case
        values = group.values[loop] = _loop_values(loop, group.patterns)
    return np.concatenate([parameter_vector(case), values, [pole], 1.0 / loads,
                           [float(case.n_steps), float(window)]])


def default_jit() -> bool:
    """True when a C compiler is available (the batch path then compiles its function to C)."""
    return lanes.compiler() is not None


def simulate_metrics(cases: SimulationCase | Sequence[SimulationCase], *, threads: int = 1,
                     jit: bool | None = None, batch_size: int | None = None,
                     progress: Callable[[int], None] | None = None,
                     backend: str | None = None) -> list[dict[str, float]]:
    """Ride metrics of many cases, simulated as batches of one compiled function; no trajectory kept.

    Parameters
    ----------
    cases : SimulationCase or sequence of SimulationCase
    threads : int
        Threads, >= 1: lane-kernel jobs running side by side (each a C call
        that releases the GIL, with its own road sampling), or with the
        ``"casadi"`` backend the threads of CasADi's ``map`` (roads sampled
        on as many Python threads).
    jit : bool or None
        Compile the batch function to C (None: if a C compiler is found).
    batch_size : int or None
        Cases run side by side (default: as many as keep the roads of a
        batch under ~64 MB, at least ``4 * threads``).
    progress : callable or None
        Called with the number of cases finished after every batch.
    backend : {"lanes", "casadi"} or None
        ``"lanes"``: the period compiled over lanes of cases
        (:mod:`experiments.harness.lanes`, SIMD across cases, one C call per
        thread for the whole run; needs a C compiler, ``jit`` is then
        implied); a period with an operation it does not write falls back
        to ``"casadi"``: CasADi's chunk function ``map``-ped over the cases
        (compiled to C with ``jit``). None: ``"lanes"`` if ``jit`` (or, with
        ``jit`` None, a C compiler is found), else ``"casadi"``.

    Returns
    -------
    list of dict
        One per case, in order: the keys and values of
        ``experiments.metrics.ride_metrics`` of the case's trajectory (equal
        to rounding; the tests hold them to 1e-9 relative).

    Raises
    ------
    ValueError
        Invalid arguments or cases (as :func:`experiments.harness.simulate`).
    SimulationDiverged
        A state or command became NaN or infinite.
    """
    from experiments.harness import _blas_controller, road_samples

    if isinstance(cases, SimulationCase):
        cases = [cases]
    cases = list(cases)
    if not cases:
        raise ValueError("cases must contain at least one SimulationCase")
    for i, case in enumerate(cases):
        if not isinstance(case, SimulationCase):
            raise ValueError(f"cases[{i}] must be a SimulationCase, got {type(case).__name__}")
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or batch_size < 1):
        raise ValueError(f"batch_size must be an integer >= 1 or None, got {batch_size!r}")
    if backend not in (None, "lanes", "casadi"):
        raise ValueError(f"backend must be 'lanes', 'casadi' or None, got {backend!r}")
    jit = default_jit() if jit is None else bool(jit)
    if backend is None:
        backend = "lanes" if jit else "casadi"
    if backend == "lanes" and lanes.compiler() is None:
        raise ValueError("backend='lanes' needs a C compiler (gcc, cc or clang on PATH, or $CC); none found")

    with _blas_controller().limit(limits=1, user_api="blas"):
        loops: dict[Hashable, LoopModel] = {}
        checked: set[Hashable] = set()
        signatures: dict[int, tuple[Hashable, dict[str, _Pattern]]] = {}  # per loop (kept alive by `loops`)
        groups: dict[Hashable, list[int]] = {}
        case_loops: list[LoopModel] = []
        patterns_of: dict[Hashable, dict[str, _Pattern]] = {}
        for index, case in enumerate(cases):
            loop_key = (_identity(case.plant), id(case.controller.continuous))
            loop = loops.get(loop_key)
            if loop is None:
                loop = loops[loop_key] = build_loop(case.plant, case.controller)
            step_key = (loop_key, _identity(case.damper), case.dt, case.controller.command,
                        np.asarray(case.controller.nominal_damping, dtype=float).tobytes())
            if step_key not in checked:
                check_step_size(loop, case.damper, case.dt, case.controller)
                checked.add(step_key)
            if id(loop) not in signatures:
                signatures[id(loop)] = _loop_signature(loop)
            key, patterns = _key(case, loop, (jit, backend), signatures[id(loop)])
            groups.setdefault(key, []).append(index)
            patterns_of[key] = patterns
            case_loops.append(loop)
        results: list[dict[str, float] | None] = [None] * len(cases)
        compiled = {}
        for key, members in groups.items():
            first = members[0]
            compiled[key] = _group(cases[first], case_loops[first], key, patterns_of[key], jit, backend)
        # Lane kernels run whole sub-batches as independent jobs on the threads (one C call each, GIL
        # released); CasADi's map runs one sub-batch at a time, threaded inside the map.
        concurrent = threads > 1 and all(group.kernel is not None for group in compiled.values())
        plan = []  # (group key, sub-batch), the groups' j-th sub-batches side by side
        per_group = {key: _batches(cases, members, batch_size, threads,
                                   compiled[key].kernel.lanes if concurrent else None)
                     for key, members in groups.items()}
        for j in range(max(len(parts) for parts in per_group.values())):
            plan += [(key, parts[j]) for key, parts in per_group.items() if j < len(parts)]
        # The j-th sub-batches of every group usually cover the same scenarios (a study builds its
        # cases scenario by scenario), so running them close together lets them share the sampled
        # roads (common random numbers) while the cache stays small.
        road_cache = _RoadCache()
        pool = ThreadPoolExecutor(threads) if threads > 1 else None
        run = lambda key, part, inner: _run_batch(  # noqa: E731
            compiled[key], [cases[i] for i in part], [case_loops[i] for i in part], inner, pool if inner > 1 else None,
            road_samples, part, results, road_cache)
        done = 0
        try:
            if concurrent:
                futures = {pool.submit(run, key, part, 1): len(part) for key, part in plan}
                try:
                    for future in as_completed(futures):
                        future.result()
                        done += futures[future]
                        if progress is not None:
                            progress(done)
                finally:
                    for future in futures:
                        future.cancel()
            else:
                for key, part in plan:
                    run(key, part, threads)
                    done += len(part)
                    if progress is not None:
                        progress(done)
        finally:
            if pool is not None:
                pool.shutdown()
    return results  # type: ignore[return-value]


def _batches(cases: Sequence[SimulationCase], members: list[int], batch_size: int | None,
             threads: int, lanes: int | None = None) -> list[list[int]]:
    """Sub-batches of a group: ``batch_size`` cases, or as many as keep their roads under the memory
    bound; with ``lanes`` (concurrent lane-kernel jobs) also at most a :data:`_JOBS_PER_THREAD`-th of
    an equal share per thread, in whole lane groups: the threads get work of similar size, and the
    Python part of a job (its inputs, its metrics; it holds the GIL) overlaps another job's C call
    instead of every thread doing its Python part at the same time."""
    if batch_size is None:
        case = cases[members[0]]
        per_case = (case.n_steps + 1) * case.plant.n_corners * 2
        if lanes is None:
            batch_size = max(4 * threads, _MAX_ROAD_ENTRIES // per_case)
        else:
            share = lanes * -(-len(members) // (threads * _JOBS_PER_THREAD * lanes))
            batch_size = max(lanes, min(share, _MAX_ROAD_ENTRIES // per_case // threads // lanes * lanes))
    return [members[i:i + batch_size] for i in range(0, len(members), batch_size)]


class _RoadCache:
    """Sampled roads by :func:`_road_key`, the most recent kept up to :data:`_MAX_ROAD_ENTRIES` entries.

    Thread-safe: a road requested by several jobs at once is sampled by the first, the others wait
    for it (a placeholder ``Future`` per road being sampled).
    """

    def __init__(self) -> None:
        self._roads: OrderedDict[Hashable, np.ndarray] = OrderedDict()
        self._pending: dict[Hashable, Future] = {}
        self._entries = 0  # float64 entries of the roads held
        self._lock = threading.Lock()

    def roads(self, wanted: dict[Hashable, int], sample: Callable[[int], np.ndarray],
              pool: ThreadPoolExecutor | None) -> dict[Hashable, np.ndarray]:
        """The road of every key of ``wanted`` (key -> index of a case that sees it, for ``sample``)."""
        found: dict[Hashable, np.ndarray] = {}
        waiting: dict[Hashable, Future] = {}
        mine: dict[Hashable, Future] = {}
        with self._lock:
            for key in wanted:
                if key in self._roads:
                    self._roads.move_to_end(key)
                    found[key] = self._roads[key]
                elif key in self._pending:
                    waiting[key] = self._pending[key]
                else:
                    mine[key] = self._pending[key] = Future()
        try:
            firsts = [wanted[key] for key in mine]
            sampled = list(pool.map(sample, firsts)) if pool is not None else [sample(i) for i in firsts]
        except BaseException as error:
            with self._lock:
                for key, future in mine.items():
                    del self._pending[key]
                    future.set_exception(error)
            raise
        with self._lock:
            for (key, future), road in zip(mine.items(), sampled):
                del self._pending[key]
                future.set_result(road)
                if key not in self._roads:
                    self._entries += road.size
                self._roads[key] = found[key] = road
            while len(self._roads) > len(mine) and self._entries > _MAX_ROAD_ENTRIES:
                self._entries -= self._roads.popitem(last=False)[1].size
        found.update({key: future.result() for key, future in waiting.items()})
        return found


def _road_key(case: SimulationCase) -> Hashable:
    """Cases that see the same road samples (common random numbers: one road, several controllers)."""
    delays = np.asarray(case.plant.wheel_delays(getattr(case.road, "speed", 0.0)), dtype=float).tobytes() \
        if hasattr(case.road, "speed") else None
    return (_identity(case.road), delays, tuple(getattr(case.plant, "wheel_tracks", ())), case.plant.n_corners,
            case.n_steps, case.dt)


def _run_batch(group: _Group, cases: list[SimulationCase], loops: list[LoopModel], threads: int,
               pool: ThreadPoolExecutor | None, road_samples: Callable, indices: list[int],
               results: list, road_cache: _RoadCache) -> None:
    # roads: one per distinct (road, wheel layout), sampled on threads, shared through the cache
    keys = [_road_key(case) for case in cases]
    wanted: dict[Hashable, int] = {}
    for i, key in enumerate(keys):
        wanted.setdefault(key, i)
    found = road_cache.roads(wanted, lambda i: road_samples(cases[i]), pool)
    windows = [_window_start(case) for case in cases]
    n_s = group.n_s
    state = np.asfortranarray(np.hstack([initial_state(case, loop, group.stream.size)
                                         for case, loop in zip(cases, loops)]))
    state[group.n_loop:, :] = group.stream.initial()[:, None]
    if state.shape[0] != n_s:
        raise RuntimeError(f"batch state has {state.shape[0]} rows, the compiled function {n_s}")
    params = np.asfortranarray(np.column_stack([_case_parameters(case, loop, group, window)
                                                for case, loop, window in zip(cases, loops, windows)]))
    noise = [noise_samples(case, loop) for case, loop in zip(cases, loops)]  # (n_samples, n_noise) each
    if group.kernel is not None:
        final = _run_lanes(group.kernel, cases, [found[key] for key in keys], noise, state, params, threads, pool)
    else:
        final = _run_chunks(group, cases, [found[key] for key in keys], noise, state, params, threads)
    stream = group.stream
    for b, (case, window) in enumerate(zip(cases, windows)):
        acc = final[group.n_loop:, b]
        if not np.all(np.isfinite(acc)):
            raise SimulationDiverged(f"case {case.name!r}: the states or the controller command became non-finite "
                                     f"(an unstable or ill-conditioned controller?)")
        results[indices[b]] = stream.metrics(acc, case, window, group.has)


def _run_lanes(kernel: lanes.LaneKernel, cases: list[SimulationCase], roads: list[np.ndarray],
               noise: list[np.ndarray], state: np.ndarray, params: np.ndarray, threads: int,
               pool: ThreadPoolExecutor | None) -> np.ndarray:
    """Final states (n_s, n_cases) by the lane kernel: the cases in groups of ``kernel.lanes`` (the last
    group padded with copies of the last case), the groups shared among ``threads`` C calls."""
    n_cases, width = len(cases), kernel.lanes
    n_groups = -(-n_cases // width)
    pad = n_groups * width - n_cases
    order = list(range(n_cases)) + [n_cases - 1] * pad
    roads = [np.ascontiguousarray(roads[i], dtype=float) for i in order]
    noise = [np.ascontiguousarray(noise[i], dtype=float) for i in order]
    last = np.array([roads[i].shape[0] - 1 for i in range(len(order))], dtype=np.int64)
    # (n, n_cases) -> (n_groups, n, lanes)
    grouped = lambda a: np.ascontiguousarray(a[:, order].reshape(a.shape[0], n_groups, width).transpose(1, 0, 2))  # noqa: E731
    s0, p = grouped(state), grouped(params)
    m = cases[0].steps_per_sample
    n_periods = max(-(-(case.n_steps + 1) // m) for case in cases)
    shares = np.array_split(np.arange(n_groups), min(threads, n_groups))
    lanes_of = lambda g: slice(g[0] * width, (g[-1] + 1) * width)  # noqa: E731
    run = lambda g: kernel.run(s0[g[0]:g[-1] + 1], p[g[0]:g[-1] + 1], roads[lanes_of(g)],  # noqa: E731
                               last[lanes_of(g)], n_periods, noise[lanes_of(g)])
    parts = list(pool.map(run, shares)) if pool is not None and len(shares) > 1 else [run(g) for g in shares]
    final = np.concatenate(parts, axis=0)  # (n_groups, n_s, lanes)
    return final.transpose(1, 0, 2).reshape(final.shape[1], n_groups * width)[:, :n_cases]


def _run_chunks(group: _Group, cases: list[SimulationCase], sampled: list[np.ndarray], noise: list[np.ndarray],
                state: np.ndarray, params: np.ndarray, threads: int) -> np.ndarray:
    """Final states (n_s, n_cases) by CasADi's chunk function mapped over the cases."""
    n_cases = len(cases)
    m = cases[0].steps_per_sample
    n_calls = max(-(-(-(-(case.n_steps + 1) // m)) // PERIODS_PER_CALL) for case in cases)
    n_needed = n_calls * PERIODS_PER_CALL * m + 1
    roads = [np.vstack([road, np.repeat(road[-1:], n_needed - road.shape[0], axis=0)]) for road in sampled]
    n_periods = n_calls * PERIODS_PER_CALL
    noise = [np.vstack([rows, np.zeros((n_periods - rows.shape[0], rows.shape[1]))]) for rows in noise]
    n_s = state.shape[0]
    mapped = _mapped(group.chunk, n_cases, threads)
    W = PERIODS_PER_CALL
    index = np.arange(W)[:, None] * m + np.arange(m + 1)[None, :]  # step indices of a chunk's road blocks
    times_all = np.arange(n_calls * W) * m * cases[0].dt
    n_r = group.chunk.size1_in(1)
    n_road = (m + 1) * roads[0].shape[1]
    blocks = np.empty((n_cases, W, n_r))  # per case and period: the road of its steps, then the sample's noise
    out = np.zeros((n_s, n_cases), order="F")
    times = np.empty((n_cases, W))
    for j in range(n_calls):
        for b, road in enumerate(roads):
            blocks[b, :, :n_road] = road[j * W * m + index].reshape(W, n_road)
            blocks[b, :, n_road:] = noise[b][j * W:(j + 1) * W]
        times[:] = times_all[j * W:(j + 1) * W]
        _evaluate(mapped, (state, _as_fortran(blocks, n_r, n_cases * W), times.reshape(1, -1), params), (out,))
        state, out = out, state
    return state


def _as_fortran(blocks: np.ndarray, rows: int, columns: int) -> np.ndarray:
    """The C-ordered (cases, periods, (m + 1) corners + noise) road blocks seen as the (rows, columns) Fortran
    matrix the mapped function reads (column = case * periods + period, corner fastest): no copy."""
    return np.ndarray((rows, columns), dtype=float, buffer=blocks, order="F")


_MAP_CACHE: OrderedDict[Hashable, Any] = OrderedDict()


def _mapped(chunk: ca.Function, size: int, threads: int) -> ca.Function:
    key = (id(chunk), size, threads)
    entry = _MAP_CACHE.get(key)
    if entry is None or entry[0] is not chunk:
        entry = (chunk, chunk.map(size, "thread" if threads > 1 else "serial", threads))
        _MAP_CACHE[key] = entry
        while len(_MAP_CACHE) > _CACHE_SIZE:
            _MAP_CACHE.popitem(last=False)
    return entry[1]


__all__ = ["MetricStream", "default_jit", "simulate_metrics"]
