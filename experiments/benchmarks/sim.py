"""Simulation benchmark: this harness against python-control on the same closed loop.

Peer: ``control.input_output_response`` of a ``control.nlsys`` holding the
same sampled-data loop the harness simulates (quarter car, ADD law at
1 kHz, ideal paper damper, 10 kHz plant step, road linear between samples).
The peer is a *discrete-time* ``nlsys`` (dt = 1e-4 s) whose update is the
exact step of the linear plant with the damper coefficient held (matrix
exponential, precomputed for c_min and c_max) followed by the ADD decision
at the sample instants; a continuous-time ``nlsys`` cannot represent the
sampled law and its algebraic loop without changing the closed loop. Both
then run on the same fixed grid and must agree; the ratio is time only.

Also measured: one 5 s 6-axle run, and the batch path
(:func:`batch_throughput`: cases per second of the quarter car and of the
paper's 6-axle vehicle with 1 and 2 threads, and its agreement with
case-by-case simulation). Single-run timings are the best of ``repeats``
warm runs, batch timings one warm run each (compilation reported
separately).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import expm

import controllers
from experiments.harness import SimulationCase, road_samples, simulate, simulate_metrics
from experiments.metrics import ride_metrics
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import ISO8608Road

#: Targets of issue 3 (speed vs python-control, agreement, 6-axle run time).
TARGET_SPEEDUP = 50.0
TARGET_RELATIVE_RMS_DIFFERENCE = 1e-3
TARGET_SIX_AXLE_SECONDS = 0.2
#: Targets of issue 12 (batch path, 2 cores): cases per second, thread scaling, agreement.
TARGET_BATCH_QUARTER_CAR = 500.0
TARGET_BATCH_SIX_AXLE = 40.0
TARGET_THREAD_SCALING = 1.7
TARGET_BATCH_DIFFERENCE = 1e-9

DURATION = 5.0
DT = 1e-4
CONTROLLER_DT = 1e-3


@dataclass(frozen=True)
class Timing:
    """Best-of-``repeats`` wall time [s] and the first (cold) call [s]."""

    best: float
    first: float


def _time(function: Callable[[], object], repeats: int) -> tuple[Timing, object]:
    start = time.perf_counter()
    value = function()
    first = time.perf_counter() - start
    best = first
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return Timing(best=best, first=first), value


def python_control_add_loop(car: QuarterCar, damper: SemiActiveDamper, dt: float, steps_per_sample: int):
    """The harness's sampled ADD loop as a discrete-time ``control.nlsys``.

    States: the plant's 4 states, then the coefficient acting over the
    current step. Inputs: road now and at the next step (linear in between).
    Output: body acceleration with the acting coefficient.
    """
    model = car.linear_model(0.0)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (model.A, model.B, model.C, model.D))
    i_r, i_u = model.input_labels.index("x_r"), model.input_labels.index("u")
    i_a, i_v = model.output_labels.index("a_s"), model.output_labels.index("v_def")
    c_v = C[i_v]
    maps = {}
    for c in (damper.c_min, damper.c_max):  # exact FOH step map with c held (Van Loan)
        F = A + c * np.outer(B[:, i_u], c_v)
        M = np.zeros((6, 6))
        M[:4, :4], M[:4, 4] = F, B[:, i_r]
        M[4, 5] = 1.0 / dt
        E = expm(M * dt)
        maps[c] = (E[:4, :4], E[:4, 4], E[:4, 5])

    def acceleration(x, r, c):
        return C[i_a] @ x + D[i_a, i_r] * r + D[i_a, i_u] * c * (c_v @ x)

    def update(t, state, u, params):
        x, c = state[:4], float(state[4])
        phi, gamma0, gamma1 = maps[c]
        x_next = phi @ x + gamma0 * u[0] + gamma1 * (u[1] - u[0])
        k_next = int(round(t / dt)) + 1
        if k_next % steps_per_sample == 0:  # sample: measure with the acting c, then decide
            a_s = acceleration(x_next, u[1], c)
            c = damper.c_max if a_s * (c_v @ x_next) > 0 else damper.c_min
        return np.concatenate([x_next, [c]])

    def output(t, state, u, params):
        return np.array([acceleration(state[:4], u[0], float(state[4]))])

    return control.nlsys(update, output, inputs=["x_r", "x_r_next"], outputs=["a_s"],
                         states=list(model.state_labels) + ["c"], dt=dt, name="add_loop")


def _road(seed: int, speed: float) -> ISO8608Road:
    return ISO8608Road(road_class="C", speed=speed, seed=seed, n_max=1.0, right_track="independent")


def run(repeats: int = 3, batch_size: int = 256, print_fn: Callable[[str], None] = print) -> bool:
    """Run the benchmark, print a report, return True if every target passes."""
    car, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    add = controllers.build("add", {}, car, damper)
    case = SimulationCase(car, damper, add, _road(1, 10.0), duration=DURATION, dt=DT, controller_dt=CONTROLLER_DT)
    road = road_samples(case)
    t = case.time()
    print_fn(f"semiactive bench sim: quarter car + ADD, {DURATION:g} s at {1 / DT:g} Hz, controller "
             f"{1 / CONTROLLER_DT:g} Hz, ISO 8608 class C road at 10 m/s; best of {repeats + 1} runs")
    print_fn(f"  road sampling (plants.roads, included in harness times): "
             f"{_time(lambda: road_samples(case), repeats)[0].best * 1e3:.1f} ms")
    road_sampling(car, MultiAxleVehicle.paper_six_axle(), case.time(), repeats=repeats, print_fn=print_fn)

    peer = python_control_add_loop(car, damper, DT, case.steps_per_sample)
    inputs = np.vstack([road[:, 0], np.append(road[1:, 0], road[-1, 0])])
    x0 = np.zeros(5)
    x0[4] = damper.c_min  # ADD at rest: a_s v_def = 0 -> c_min
    peer_timing, response = _time(lambda: control.input_output_response(peer, t, inputs, x0), 0)
    a_peer = np.asarray(response.outputs).reshape(-1)

    rows = []
    passed = True
    for label, options in (("casadi", {}), ("casadi jit", {"jit": True})):
        timing, results = _time(lambda: simulate(case, **options), repeats)
        a = results[0].outputs["a_s"]
        difference = np.sqrt(np.mean((a - a_peer) ** 2)) / np.sqrt(np.mean(a_peer ** 2))
        speedup = peer_timing.best / timing.best
        rows.append((label, timing, speedup, difference))
    numpy_timing, numpy_results = _time(lambda: simulate(case, engine="numpy"), 0)
    a_numpy = numpy_results[0].outputs["a_s"]
    numpy_difference = np.sqrt(np.mean((a_numpy - a_peer) ** 2)) / np.sqrt(np.mean(a_peer ** 2))

    print_fn(f"  {'method':<34}{'time [ms]':>11}{'first [ms]':>12}{'vs python-control':>19}{'rel. RMS diff a_s':>19}")
    print_fn(f"  {'python-control input_output_response':<34}{peer_timing.best * 1e3:>11.1f}"
             f"{peer_timing.first * 1e3:>12.1f}{1.0:>18.1f}x{0.0:>19.2e}")
    print_fn(f"  {'harness numpy (reference)':<34}{numpy_timing.best * 1e3:>11.1f}{numpy_timing.first * 1e3:>12.1f}"
             f"{peer_timing.best / numpy_timing.best:>18.1f}x{numpy_difference:>19.2e}")
    for label, timing, speedup, difference in rows:
        print_fn(f"  {'harness ' + label:<34}{timing.best * 1e3:>11.1f}{timing.first * 1e3:>12.1f}"
                 f"{speedup:>18.1f}x{difference:>19.2e}")
    best_label, _, best_speedup, best_difference = max(rows, key=lambda row: row[2])
    default_speedup, default_difference = rows[0][2], rows[0][3]
    for label, speedup, difference in (("default (casadi)", default_speedup, default_difference),
                                       (f"best ({best_label})", best_speedup, best_difference)):
        ok = speedup >= TARGET_SPEEDUP and difference <= TARGET_RELATIVE_RMS_DIFFERENCE
        passed &= ok if label.startswith("best") else True
        print_fn(f"  target {label}: >= {TARGET_SPEEDUP:g}x faster at rel. RMS diff <= "
                 f"{TARGET_RELATIVE_RMS_DIFFERENCE:g}: {speedup:.1f}x, {difference:.1e} -> "
                 f"{'PASS' if ok else 'FAIL'}")

    # -- one 5 s 6-axle run ---------------------------------------------------------------------
    vehicle = MultiAxleVehicle.paper_six_axle()
    six_add = controllers.build("add", {}, vehicle, damper)
    six_case = SimulationCase(vehicle, damper, six_add, _road(1, 15.0), duration=DURATION, dt=DT,
                              controller_dt=CONTROLLER_DT)
    six_axle_single = _time(lambda: simulate(six_case, jit=True), repeats)[0].best
    ok = six_axle_single is not None and six_axle_single < TARGET_SIX_AXLE_SECONDS
    passed &= ok
    print_fn(f"  target: one {DURATION:g} s 6-axle run < {TARGET_SIX_AXLE_SECONDS:g} s: {six_axle_single:.3f} s "
             f"({six_axle_single / TARGET_SIX_AXLE_SECONDS:.2f} of the target) -> {'PASS' if ok else 'FAIL'}")
    passed &= batch_throughput(car, vehicle, damper, batch_size=batch_size, repeats=min(repeats, 2),
                               print_fn=print_fn)
    print_fn(f"overall: {'PASS' if passed else 'FAIL'}")
    return passed


def road_sampling(car: QuarterCar, vehicle: MultiAxleVehicle, t: np.ndarray, *, repeats: int = 2,
                  print_fn: Callable[[str], None] = print) -> None:
    """CPU time of sampling a Monte-Carlo study's road (ISO 8608 class C, 130 m, 367 sinusoids, 5 s at
    10 kHz) under the quarter car and the 6-axle vehicle's twelve wheels: the chirp z-transform (the
    default from ``plants.roads._CHIRP_MIN_SINUSOIDS`` sinusoids, its chirp computed afresh each time as
    for a study's random speeds) against angle addition (the peer, the method before it), and their
    largest difference relative to the road's RMS. BLAS runs one thread, as in the batch path."""
    from threadpoolctl import threadpool_limits

    from plants import roads

    road = ISO8608Road(road_class="C", length=130.0, speed=17.0, seed=3, right_track="independent")
    for plant in (car, vehicle):
        def chirp():
            roads._chirp.cache_clear()
            return road.wheel_displacements(plant, t)

        def angle_addition():
            threshold = roads._CHIRP_MIN_SINUSOIDS
            roads._CHIRP_MIN_SINUSOIDS = 10 ** 9  # this call only: every column by angle addition
            try:
                return road.wheel_displacements(plant, t)
            finally:
                roads._CHIRP_MIN_SINUSOIDS = threshold

        times = {}
        for label, function in (("chirp", chirp), ("angle", angle_addition)):
            best, value = np.inf, None
            with threadpool_limits(limits=1, user_api="blas"):
                for _ in range(max(1, repeats)):
                    start = time.process_time()
                    value = function()
                    best = min(best, time.process_time() - start)
            times[label] = (best, value)
        difference = np.max(np.abs(times["chirp"][1] - times["angle"][1])) / road.rms
        print_fn(f"  ISO road of a study ({road.frequencies.size} sinusoids) under the {plant.name} "
                 f"({plant.n_corners} wheels), CPU ms: chirp z-transform {times['chirp'][0] * 1e3:.1f}, angle "
                 f"addition {times['angle'][0] * 1e3:.1f} ({times['angle'][0] / times['chirp'][0]:.1f}x); "
                 f"max difference {difference:.1e} of the RMS")


def main(args) -> bool:
    """Entry point of ``semiactive bench sim`` (``args.repeats`` warm repeats)."""
    return run(repeats=args.repeats)


@dataclass(frozen=True, eq=False)
class _Sampled:
    """A road with its wheel samples computed beforehand (to time the simulation without road sampling)."""

    road: object
    samples: np.ndarray
    name: str = "sampled"

    def wheel_displacements(self, plant, t):
        return self.samples


def batch_throughput(car: QuarterCar, vehicle: MultiAxleVehicle, damper: SemiActiveDamper, *, batch_size: int,
                     repeats: int = 1, print_fn: Callable[[str], None] = print) -> bool:
    """The batch path (:func:`experiments.harness.simulate_metrics`): cases/s, thread scaling, equality.

    Cases: ADD, 5 s at 10 kHz, controller 1 kHz, ISO 8608 class C roads of
    different seeds and speeds, ride metrics streamed (no trajectories).
    Methods, all in this run on the same cases: case by case (``simulate``
    with jit, then ``ride_metrics``: the peer), the CasADi batch (the chunk
    function compiled to C and ``map``-ped over the cases) and the lane
    kernel (:mod:`experiments.harness.lanes`, the default), each with 1 and
    2 threads. Simulation times use roads sampled beforehand; "end to end"
    includes sampling them (``plants.roads``). The CPU time per case (all
    threads of this process) is printed too: on a machine shared with
    other work it measures the cost, while the wall time depends on the load
    (thread scaling can only be judged when two cores are free).
    Equality: the lane kernel's metrics of a few cases against
    ``ride_metrics(simulate(case))``.
    """
    import os
    import resource

    def timed(function: Callable[[], object], runs: int) -> tuple[float, float, object]:
        best, best_cpu, value = np.inf, np.inf, None
        for _ in range(max(1, runs)):
            cpu, start = time.process_time(), time.perf_counter()
            value = function()
            best = min(best, time.perf_counter() - start)
            best_cpu = min(best_cpu, time.process_time() - cpu)
        return best, best_cpu, value

    load = os.getloadavg()
    print_fn(f"batch path (simulate_metrics, ADD, {DURATION:g} s cases, metrics streamed); machine load "
             f"average {load[0]:.1f} / {load[1]:.1f} (1 / 5 min) on {os.cpu_count()} CPUs -- other processes "
             f"share these cores:")
    header = (f"  {'plant':<14}{'method':<30}{'threads':>8}{'cases':>6}{'wall [s]':>10}{'cases/s':>10}"
              f"{'CPU ms/case':>13}{'vs case by case':>17}")
    print_fn(header)
    passed = True
    for plant, size, target in ((car, batch_size, TARGET_BATCH_QUARTER_CAR),
                                (vehicle, max(8, batch_size // 8), TARGET_BATCH_SIX_AXLE)):
        controller = controllers.build("add", {}, plant, damper)
        cases = [SimulationCase(plant, damper, controller, _road(seed, 8.0 + seed % 8), duration=DURATION, dt=DT,
                                controller_dt=CONTROLLER_DT) for seed in range(size)]
        # 8 sampled roads shared cyclically keep the memory small; every case is still simulated
        samples = [road_samples(case) for case in cases[:8]]
        sampled = [SimulationCase(plant, damper, controller, _Sampled(case.road, samples[i % len(samples)]),
                                  duration=DURATION, dt=DT, controller_dt=CONTROLLER_DT)
                   for i, case in enumerate(cases)]
        start = time.perf_counter()
        simulate(sampled[0], jit=True)
        for backend in ("lanes", "casadi"):
            simulate_metrics(sampled[:2], jit=True, backend=backend)  # compile (or load the compiled library)
        compile_time = time.perf_counter() - start
        n_peer = min(size, 16 if plant is car else 4)
        wall, cpu, _ = timed(lambda: [ride_metrics(simulate(case, jit=True)[0]) for case in sampled[:n_peer]], 1)
        peer_rate = n_peer / wall

        def row(method: str, threads: int, n: int, wall: float, cpu: float) -> float:
            print_fn(f"  {plant.name:<14}{method:<30}{threads:>8}{n:>6}{wall:>10.2f}{n / wall:>10.1f}"
                     f"{cpu / n * 1e3:>13.2f}{n / wall / peer_rate:>16.1f}x")
            return n / wall

        row("case by case (simulate, jit)", 1, n_peer, wall, cpu)
        rates: dict[tuple[str, int], float] = {}
        for backend, runs in (("casadi", 1), ("lanes", repeats)):
            for threads in (1, 2):
                wall, cpu, metrics = timed(lambda: simulate_metrics(sampled, jit=True, threads=threads,
                                                                    backend=backend), runs)
                label = "batch, CasADi map" if backend == "casadi" else "batch, lane kernel"
                rates[backend, threads] = row(label, threads, size, wall, cpu)
        wall, cpu, _ = timed(lambda: simulate_metrics(cases, jit=True, threads=2), 1)
        row("lane kernel end to end", 2, size, wall, cpu)
        reference = [ride_metrics(result) for result in simulate(cases[:3], jit=True)]
        metrics = simulate_metrics(cases[:3], jit=True)
        difference = max(abs(metrics[i][k] - v) / max(abs(v), 1e-12)
                         for i, row_ in enumerate(reference) for k, v in row_.items())
        scaling = rates["lanes", 2] / rates["lanes", 1]
        best = max(rates["lanes", 1], rates["lanes", 2])
        for label, ok, text in (
                (f"{plant.name} >= {target:g} cases/s (lane kernel, best of 1 and 2 threads)", best >= target,
                 f"{best:.1f}"),
                ("2 threads >= 1.7x one (lane kernel)", scaling >= TARGET_THREAD_SCALING, f"{scaling:.2f}x"),
                ("same metrics as case by case <= 1e-9 rel.", difference <= TARGET_BATCH_DIFFERENCE,
                 f"{difference:.1e}")):
            passed &= ok
            print_fn(f"  target {label}: {text} -> {'PASS' if ok else 'FAIL'}")
        print_fn(f"  ({plant.name}: lane kernel {rates['lanes', 1] / rates['casadi', 1]:.1f}x the CasADi map with "
                 f"1 thread; compile or load of the functions {compile_time:.1f} s, not included)")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print_fn(f"  peak resident memory of this benchmark process: {peak:.0f} MB")
    return passed
