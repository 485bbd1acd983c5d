"""Compiled engine: the closed loop as one CasADi function, mapped over a batch.

Construction (once per *structure*: plant, damper, controller structure,
dt, steps per sample -- not the duration):

1. ``period``: an ``SX`` function of one controller period -- measure,
   ``controller.update``, then ``steps_per_sample`` integration steps, each
   ``damper_step`` + one classical RK4 step of the held-coefficient loop
   (road linear in between: its midpoint value is the mean of the ends).
   A continuous command (:func:`experiments.harness.loop.continuous_command`)
   is evaluated at every RK4 stage instead of held.
2. ``period.mapaccum(PERIODS_PER_CALL)``: a stretch of the run with the
   state fed back; a run is a few such calls in a row.
3. A batch: cases of one structure differ only in road samples and
   controller parameters (``Controller.parameters``), so a gain sweep or a
   batch of roads and speeds reuses the compiled function. With
   ``threads > 1`` it is ``.map(batch, "thread", threads)`` (parallel
   evaluation); with one thread the same function is applied case by case,
   which measured faster than a serial map (no extra copies).

Functions are kept in a small in-memory cache keyed by that structure and
evaluated through CasADi's buffer interface (NumPy memory in and out, no
``DM`` conversions). With ``jit=True`` the run is generated as C, compiled
with the system compiler and cached on disk (:func:`compile_to_c`): about
4-7x faster evaluation, at a one-time compile per structure and machine
(quarter car ~0.4 s, 6-axle vehicle ~5 s).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Hashable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from controllers.ops import CASADI, NUMPY
from experiments.harness.case import SimulationCase
from experiments.harness.loop import (LoopModel, loop_matrix, check_controller_output, check_finite, command_map_force,
                                      continuous_command, controller_dt_of, damper_step, derivative,
                                      held_added_force, initial_coefficient, measure, noise_samples, noise_signals)
from experiments.harness.result import SimulationResult, assemble

#: Compiled (structure -> CasADi function) entries kept.
_CACHE_SIZE = 32
_CACHE: OrderedDict[Hashable, Any] = OrderedDict()
_MAP_CACHE: OrderedDict[Hashable, Any] = OrderedDict()
_BUFFER_CACHE: OrderedDict[Hashable, Any] = OrderedDict()
#: Flags for compiled simulations. -O1: most of -O3's speed on these long
#: straight-line functions at half the compile time (6-axle: ~5 s vs ~15 s).
_C_FLAGS = ("-shared", "-fPIC", "-O1")
#: Controller periods per call of the compiled function; longer runs are a
#: few calls in a row (the state is handed over). Building a mapaccum grows
#: faster than linearly with its length (6-axle, measured: 64 periods
#: 0.01-0.03 s, 1024 periods 0.5-1.6 s, 5001 periods 1.3-1.6 s), while a
#: call costs tens of microseconds; 128 keeps both small and makes the
#: compiled function independent of the duration.
PERIODS_PER_CALL = 128
#: Largest record buffer of one threaded group of cases [float64 entries, ~256 MB].
_MAX_GROUP_ENTRIES = 32 * 1024 * 1024


def structure_key(case: SimulationCase, jit: bool) -> Hashable:
    """What a compiled function depends on (everything except roads and controller parameters)."""
    controller = case.controller  # with the plant and damper it was built for (their constants are in the graph)
    noisy = () if case.sensor_noise is None else tuple(name for name, _ in case.sensor_noise.std)
    return (_identity(case.plant), _identity(case.damper), controller.structure_key(),
            _identity(controller.plant), _identity(controller.damper), case.dt, case.steps_per_sample, noisy,
            bool(jit))


def _identity(value: Any) -> Hashable:
    """``value`` itself if hashable (frozen parameter dataclasses), else its id (compiled per object)."""
    try:
        hash(value)
    except TypeError:
        return ("object", id(value))
    return value


def _parameter_layout(case: SimulationCase) -> list[tuple[str, tuple[int, int]]]:
    layout = []
    for name, value in sorted(case.controller.parameters().items()):
        array = np.asarray(value, dtype=float)
        shape = (array.size, 1) if array.ndim <= 1 else array.shape
        if len(shape) != 2:
            raise ValueError(f"controller parameter {name!r} must be a scalar, vector or matrix")
        layout.append((name, (int(shape[0]), int(shape[1]))))
    return layout


def parameter_vector(case: SimulationCase) -> np.ndarray:
    """Controller parameters flattened in the compiled function's order (column-major)."""
    values = case.controller.parameters()
    parts = [np.asarray(values[name], dtype=float).reshape(shape, order="F").ravel(order="F")
             for name, shape in _parameter_layout(case)]
    return np.concatenate(parts) if parts else np.zeros(0)


def _build_period(case: SimulationCase, loop: LoopModel, kind: Any = ca.SX, *, damper: Any = None,
                  extra_params: Sequence[Any] = (), stream: Any = None) -> ca.Function:
    """One controller period as an SX function: (s, roads, t0, p) -> (s_next, record, command).

    The batch path (:mod:`experiments.harness.batch`) passes a ``loop`` whose
    matrices are symbols, a ``damper`` stand-in with a symbolic lag, the
    symbols they use as ``extra_params`` (appended to ``p``) and a ``stream``
    that accumulates the ride metrics at every step in extra states appended
    to ``s``; the function then returns ``s_next`` only (no record).

    ``s`` = [plant states, controller continuous states, controller discrete
    states, realized damping, held additive force (only if the actuator adds
    a held force), started flag]; ``record`` = [x, c] of every integration
    step of the period (the additive force is recomputed from the command
    afterwards), [x, c, f_add] with a continuous command; ``command`` = the
    held command.
    """
    controller, dt = case.controller, case.dt
    damper = case.damper if damper is None else damper
    m, n_c, n_x, n_xc = case.steps_per_sample, loop.n_corners, loop.n_x, loop.n_xc
    n_d = int(controller.n_states)
    n_f = n_c if held_added_force(loop, damper, controller) else 0
    commanded = continuous_command(loop, damper, controller)
    n_s = loop.n_z + n_d + n_c + n_f + 1
    n_loop = n_s
    if stream is not None:
        n_s += stream.size
    noisy = noise_signals(case, loop)
    s = kind.sym("s", n_s)
    roads = kind.sym("r", n_c * (m + 1) + len(noisy))  # road at the period's steps, then the sample's noise
    t0 = kind.sym("t0")
    layout = _parameter_layout(case)
    symbols, params = [], {}
    for name, shape in layout:
        symbol = kind.sym(name, *shape)
        symbols.append(ca.vec(symbol))
        params[name] = symbol
    symbols += [ca.vertcat(*symbol.nonzeros()) for symbol in extra_params]  # structural nonzeros only
    p = ca.vertcat(*symbols) if symbols else kind(0, 1)
    x, xc = s[:n_x], s[n_x:loop.n_z]
    state = s[loop.n_z:loop.n_z + n_d]
    previous = s[loop.n_z + n_d:loop.n_z + n_d + n_c]
    added = s[loop.n_z + n_d + n_c:loop.n_z + n_d + n_c + n_f] if n_f else None
    started = s[n_loop - 1]
    accumulators = s[n_loop:]
    k0 = ca.floor(t0 / dt + 0.5)  # index of the period's first step (t0 = k0 dt exactly)
    road = [roads[i * n_c:(i + 1) * n_c] for i in range(m + 1)]

    if commanded:  # the force acting at t_k is the continuous command there
        added = command_map_force(CASADI, loop, x, xc, road[0])
    noise = tuple((name, roads[n_c * (m + 1) + q]) for q, name in enumerate(noisy))
    measurement = measure(CASADI, loop, x, xc, road[0], previous, t0, controller_dt_of(case), added, noise)
    output = controller.update(CASADI, params, state, measurement)
    command = kind(output.command)
    next_state = kind(output.state) if n_d else kind(0, 1)
    check_controller_output(controller, command.numel(), next_state.numel(), n_c)
    if command.numel() == 1 and n_c > 1:
        command = ca.repmat(command, n_c, 1)
    command = ca.reshape(command, n_c, 1)
    next_state = ca.reshape(next_state, n_d, 1)

    records = []
    v_mat = loop_matrix(CASADI, loop.C_v)
    for i in range(m):
        v_def = ca.mtimes(v_mat, x)
        # a continuous command: the damper sees its value at t_k + i dt (for c and the logs)
        held = command_map_force(CASADI, loop, x, xc, road[i]) if commanded else command
        if i == 0:  # the lag starts at the first target: no start-up transient
            first_target = damper_step(CASADI, damper, controller, held, v_def, previous, dt).target
            previous = ca.if_else(started > 0.5, previous, first_target)
        step = damper_step(CASADI, damper, controller, held, v_def, previous, dt)
        c, added = step.coefficient, step.added_force
        if commanded:
            records += [x, c, added]  # the step's f_add is not the held command: record it
            added = None  # derivative evaluates the command map at every stage
        else:
            records += [x, c]  # target, demand and added force are recomputed from the command afterwards
        if stream is not None:
            # c the same expression as over the step before (a held command through an ideal damper):
            # the metrics that only see c changing (switch gate, total variation) need no update
            repeated = i > 0 and _same_expression(c, previous)
            accumulators = stream.step(accumulators, k0 + i, x, c, step.added_force, road[i], previous,
                                       repeated=repeated, may_start=i == 0)  # k0 >= 0: only i = 0 can be k = 0
        r_mid = 0.5 * (road[i] + road[i + 1])
        k1x, k1c = derivative(CASADI, loop, x, xc, road[i], c, added, commanded)
        k2x, k2c = derivative(CASADI, loop, x + 0.5 * dt * k1x, xc + 0.5 * dt * k1c, r_mid, c, added, commanded)
        k3x, k3c = derivative(CASADI, loop, x + 0.5 * dt * k2x, xc + 0.5 * dt * k2c, r_mid, c, added, commanded)
        k4x, k4c = derivative(CASADI, loop, x + dt * k3x, xc + dt * k3c, road[i + 1], c, added, commanded)
        x = x + (dt / 6.0) * (k1x + 2 * k2x + 2 * k3x + k4x)
        if n_xc:
            xc = xc + (dt / 6.0) * (k1c + 2 * k2c + 2 * k3c + k4c)
        previous = c
    s_next = ca.vertcat(x, xc, next_state, previous, *([added] if n_f else []), kind(1.0))
    if stream is not None:
        s_next = ca.vertcat(s_next, stream.finish(accumulators, x, xc, command))
        return ca.Function("period", [s, roads, t0, p], [s_next], ["s", "r", "t0", "p"], ["s_next"], {"cse": True})
    record = ca.vertcat(*records)
    # cse: merge repeated subexpressions (6-axle period: 19 925 -> 17 460 instructions)
    return ca.Function("period", [s, roads, t0, p], [s_next, record, command], ["s", "r", "t0", "p"],
                       ["s_next", "rec", "command"], {"cse": True})


def _same_expression(a: Any, b: Any) -> bool:
    """True if the SX vectors ``a`` and ``b`` are the same expression of the same symbols (structurally,
    to a depth that covers a clipped command), hence the same value."""
    return isinstance(a, ca.SX) and isinstance(b, ca.SX) and a.shape == b.shape \
        and all(ca.is_equal(a[j], b[j], 16) for j in range(a.numel()))


def _compiled(case: SimulationCase, loop: LoopModel, jit: bool) -> ca.Function:
    """``(s0, R, T, P) -> (S, rec, commands)`` over :data:`PERIODS_PER_CALL` periods (cached by structure)."""
    key = structure_key(case, jit)
    entry = _CACHE.get(key)
    if entry is not None:
        _CACHE.move_to_end(key)
        return entry
    period = _build_period(case, loop)
    if jit:
        period = compile_to_c(period)
    entry = period.mapaccum("run", PERIODS_PER_CALL, [0], [0], {})
    _CACHE[key] = entry
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return entry


def cache_directory() -> Path:
    """Where compiled simulations are kept: ``$SEMIACTIVE_CACHE_DIR`` or ``~/.cache/semiactive``."""
    root = os.environ.get("SEMIACTIVE_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "semiactive")
    return Path(root) / "casadi"


def compile_to_c(function: ca.Function) -> ca.Function:
    """``function`` generated as C, compiled with the system C compiler, loaded back.

    The shared library is cached on disk under :func:`cache_directory`,
    named by the SHA-256 of the generated source and the compiler flags, so
    a structure is compiled once per machine, not once per run.

    Raises
    ------
    RuntimeError
        If no C compiler is found or compilation fails (with its message).
    """
    compiler = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")
    if compiler is None:
        raise RuntimeError("jit=True needs a C compiler (gcc, cc or clang on PATH, or $CC); none found")
    directory = cache_directory()
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory) as scratch:
        generator = ca.CodeGenerator("simulation.c", {"with_header": False})
        generator.add(function)
        generator.generate(scratch + os.sep)
        source = Path(scratch, "simulation.c")
        digest = hashlib.sha256(source.read_bytes() + " ".join(_C_FLAGS).encode()).hexdigest()[:24]
        library = directory / f"sim_{digest}.so"
        if not library.exists():
            partial = Path(scratch, "simulation.so")
            process = subprocess.run([compiler, *_C_FLAGS, "-o", str(partial), str(source)],
                                     capture_output=True, text=True)
            if process.returncode != 0:
                raise RuntimeError(f"compiling the simulation failed ({compiler}):\n{process.stderr[-2000:]}")
            os.replace(partial, library)  # atomic: concurrent runs never load a half-written library
    return ca.external(function.name(), str(library))


def initial_state(case: SimulationCase, loop: LoopModel, extra: int = 0) -> np.ndarray:
    """The period function's state at t = 0, shape (n_s + extra, 1), Fortran order (``extra`` zeros
    appended: the batch path's metric accumulators)."""
    n_c = loop.n_corners
    n_f = n_c if held_added_force(loop, case.damper, case.controller) else 0  # the held additive force starts at 0
    s0 = np.zeros((loop.n_z + int(case.controller.n_states) + n_c + n_f + 1 + extra, 1), order="F")
    if loop.n_xc:
        s0[loop.n_x:loop.n_z, 0] = case.controller.continuous.initial_state
    n_d = int(case.controller.n_states)
    s0[loop.n_z:loop.n_z + n_d, 0] = np.asarray(case.controller.initial_state(), dtype=float).reshape(-1)
    # before t = 0 (no motion: no force)
    s0[loop.n_z + n_d:loop.n_z + n_d + n_c, 0] = initial_coefficient(case.damper, case.controller, n_c)
    return s0


def _inputs(case: SimulationCase, loop: LoopModel, road: np.ndarray, n_periods: int) -> tuple[np.ndarray, ...]:
    """Initial state (n_s, 1) and per-period road blocks, times and parameters (., n_periods), Fortran order."""
    m, n_c = case.steps_per_sample, loop.n_corners
    n_needed = n_periods * m + 1
    padded = np.vstack([road, np.repeat(road[-1:], n_needed - road.shape[0], axis=0)])
    # Column j holds r_{jm} ... r_{jm+m}, corner-fastest.
    index = np.arange(n_periods)[:, None] * m + np.arange(m + 1)[None, :]
    noise = noise_samples(case, loop)  # one row per sample, zeros past the last
    noise = np.vstack([noise, np.zeros((n_periods - noise.shape[0], noise.shape[1]))])
    blocks = np.asfortranarray(np.hstack([padded[index].reshape(n_periods, (m + 1) * n_c), noise]).T)
    s0 = initial_state(case, loop)
    times = np.asfortranarray((np.arange(n_periods) * m * case.dt)[None, :])
    params = np.asfortranarray(np.repeat(parameter_vector(case)[:, None], n_periods, axis=1))
    return s0, blocks, times, params


def _mapped(run: ca.Function, size: int, threads: int) -> ca.Function:
    """``run`` mapped over ``size`` cases (cached per size and thread count)."""
    key = (id(run), size, threads)
    function = _MAP_CACHE.get(key)
    if function is None or function[0] is not run:
        function = (run, run.map(size, "thread" if threads > 1 else "serial", threads))
        _MAP_CACHE[key] = function
        while len(_MAP_CACHE) > _CACHE_SIZE:
            _MAP_CACHE.popitem(last=False)
    return function[1]


def _evaluate(function: ca.Function, inputs: Sequence[np.ndarray], outputs: Sequence[np.ndarray]) -> None:
    """Call ``function`` through CasADi's buffer interface: NumPy memory in and out, no conversions.

    Every array must be Fortran-contiguous with the function's shape (a
    column slice of a Fortran array is).
    """
    key = (id(function), threading.get_ident())  # a buffer is work memory: one per thread
    entry = _BUFFER_CACHE.get(key)
    if entry is None or entry[0] is not function:
        entry = (function, *function.buffer())
        _BUFFER_CACHE[key] = entry
        while len(_BUFFER_CACHE) > _CACHE_SIZE:
            _BUFFER_CACHE.popitem(last=False)
    _, buffer, trigger = entry
    for i, argument in enumerate(inputs):
        buffer.set_arg(i, memoryview(argument.reshape(-1, order="F")))
    for i, result in enumerate(outputs):
        buffer.set_res(i, memoryview(result.reshape(-1, order="F")))
    trigger()


def _run_calls(function: ca.Function, inputs: Sequence[np.ndarray], n_calls: int, width: int,
               n_cases: int) -> tuple[np.ndarray, np.ndarray]:
    """Chain ``n_calls`` calls of ``function`` (``width`` periods each, ``n_cases`` side by side).

    ``inputs[1:]`` are (., n_cases * n_calls * width) with case ``b``'s call
    ``j`` at columns ``(j * n_cases + b) * width ...``; returns the records and
    commands in the same layout.
    """
    s, blocks, times, params = inputs
    n_s = s.shape[0]
    total = n_calls * width * n_cases
    record = np.zeros((function.size1_out(1), total), order="F")
    command = np.zeros((function.size1_out(2), total), order="F")
    states = np.zeros((n_s, width * n_cases), order="F")
    for j in range(n_calls):
        columns = slice(j * width * n_cases, (j + 1) * width * n_cases)
        _evaluate(function, (s, blocks[:, columns], times[:, columns], params[:, columns]),
                  (states, record[:, columns], command[:, columns]))
        s = np.asfortranarray(states[:, width - 1::width])  # last state of every case
    return record, command


def simulate_casadi(cases: Sequence[SimulationCase], roads: Sequence[np.ndarray], loops: Sequence[LoopModel],
                    *, jit: bool = False, threads: int = 1) -> list[SimulationResult]:
    """Simulate cases with the compiled engine; cases of one structure share one compiled function."""
    groups: dict[Hashable, list[int]] = {}
    for index, case in enumerate(cases):
        groups.setdefault(structure_key(case, jit), []).append(index)
    results: list[SimulationResult | None] = [None] * len(cases)
    width = PERIODS_PER_CALL
    for members in groups.values():
        run = _compiled(cases[members[0]], loops[members[0]], jit)
        if threads == 1:
            # One compiled function applied case after case: measured faster than
            # a serial CasADi map, which copies every case's data once more.
            for i in members:
                n_calls = -(-(-(-(cases[i].n_steps + 1) // cases[i].steps_per_sample)) // width)
                inputs = _inputs(cases[i], loops[i], roads[i], n_calls * width)
                record, command = _run_calls(run, inputs, n_calls, width, 1)
                results[i] = _unpack(cases[i], loops[i], roads[i], record, command)
            continue
        # Parallel: the function mapped over the cases ("thread"), case b of call j side by side,
        # in groups whose records stay below _MAX_GROUP_ENTRIES.
        n_calls = max(-(-(-(-(cases[i].n_steps + 1) // cases[i].steps_per_sample)) // width) for i in members)
        group = max(1, _MAX_GROUP_ENTRIES // (run.size1_out(1) * n_calls * width))
        for start in range(0, len(members), group):
            part = members[start:start + group]
            packed = [_inputs(cases[i], loops[i], roads[i], n_calls * width) for i in part]
            interleave = lambda arrays: np.asfortranarray(  # noqa: E731
                np.stack([a.reshape(a.shape[0], n_calls, width) for a in arrays], axis=2)
                .reshape(arrays[0].shape[0], n_calls * len(arrays) * width))
            inputs = (np.asfortranarray(np.hstack([pack[0] for pack in packed])),
                      *(interleave([pack[j] for pack in packed]) for j in (1, 2, 3)))
            record, command = _run_calls(_mapped(run, len(part), threads), inputs, n_calls, width, len(part))
            for b, i in enumerate(part):
                take = lambda a: a.reshape(a.shape[0], n_calls, len(part), width)[:, :, b, :].reshape(  # noqa: E731
                    a.shape[0], n_calls * width)
                results[i] = _unpack(cases[i], loops[i], roads[i], take(record), take(command))
    return results  # type: ignore[return-value]


def _unpack(case: SimulationCase, loop: LoopModel, road: np.ndarray, record: np.ndarray,
            command: np.ndarray) -> SimulationResult:
    m, n_c, n_x = case.steps_per_sample, loop.n_corners, loop.n_x
    n_t = case.n_steps + 1
    commanded = continuous_command(loop, case.damper, case.controller)
    rows = record.T.reshape(-1, n_x + (2 if commanded else 1) * n_c)[:n_t]  # view: step k is row k
    check_finite(case, command.T, m * case.dt, "the controller command")
    states = np.ascontiguousarray(rows[:, :n_x])
    check_finite(case, states, case.dt)
    damping = np.ascontiguousarray(rows[:, n_x:n_x + n_c])
    # the command the damper held over each step (a continuous command: its value at t_k)
    held = rows[:, n_x + n_c:] if commanded else np.repeat(command.T, m, axis=0)[:n_t]
    # The damper map of the compiled loop, re-evaluated on the histories (same
    # function, NumPy ops): what was demanded and what the clip made of it.
    step = damper_step(NUMPY, case.damper, case.controller, held, states @ loop.C_v.T, damping, case.dt)
    added = None if step.added_force is None else np.broadcast_to(step.added_force, held.shape)
    return assemble(case, loop, road, states, damping, np.broadcast_to(step.target, held.shape),
                    step.force_demand, added)
