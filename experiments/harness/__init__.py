"""Simulation harness: closed-loop runs of plant + semi-active damper + controller on a road.

>>> results = simulate([SimulationCase(plant, damper, controller, road, duration=5.0)])

Two engines share one definition of the loop (:mod:`experiments.harness.loop`):
``"casadi"`` (default) compiles it once per structure and maps it over the
batch; ``"numpy"`` is the independent reference (exact step maps, a plain
loop). See :mod:`experiments.harness.loop` for the time discretisation.

Many cases, metrics only: :func:`simulate_metrics` (:mod:`experiments.harness.batch`)
runs batches of one compiled function with the ride metrics accumulated inside
it, keeping no trajectory (memory flat in the number of cases), on threads
that scale.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from threadpoolctl import ThreadpoolController

from experiments.harness.case import SensorNoise, SimulationCase
from experiments.harness.loop import LoopModel, SimulationDiverged, build_loop, check_step_size
from experiments.harness.result import SimulationResult

ENGINES = ("casadi", "numpy")


def road_samples(case: SimulationCase) -> np.ndarray:
    """Road under every wheel at the case's sample times, shape (n_steps + 1, n_corners) [m]."""
    t = case.time()
    road = np.asarray(case.road.wheel_displacements(case.plant, t), dtype=float)
    expected = (t.size, case.plant.n_corners)
    if road.shape != expected:
        raise ValueError(f"road {getattr(case.road, 'name', case.road)!r}: wheel_displacements returned shape "
                         f"{road.shape}, expected {expected} (samples x corners)")
    if not np.all(np.isfinite(road)):
        raise ValueError(f"road {getattr(case.road, 'name', case.road)!r} has non-finite displacements")
    return road


def simulate(cases: SimulationCase | Sequence[SimulationCase], engine: str = "casadi", *,
             jit: bool = False, threads: int = 1) -> list[SimulationResult]:
    """Simulate one case or a batch.

    Parameters
    ----------
    cases : SimulationCase or sequence of SimulationCase
    engine : {"casadi", "numpy"}
        Compiled engine (fast, batched) or the NumPy reference.
    jit : bool
        CasADi only: compile the simulation to C (faster runs, a compile of a
        few seconds per new structure; worth it for large batches).
    threads : int
        CasADi only: threads evaluating a batch (>= 1).

    Returns
    -------
    list of SimulationResult
        One per case, in order.

    Raises
    ------
    ValueError
        Invalid arguments, a road of the wrong shape, a ``dt`` too large for
        the loop's fastest mode, a controller returning the wrong sizes.
    SimulationDiverged
        The states became NaN or infinite.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if isinstance(cases, SimulationCase):
        cases = [cases]
    cases = list(cases)
    if not cases:
        raise ValueError("cases must contain at least one SimulationCase")
    for i, case in enumerate(cases):
        if not isinstance(case, SimulationCase):
            raise ValueError(f"cases[{i}] must be a SimulationCase, got {type(case).__name__}")
    if not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if engine == "numpy" and (jit or threads != 1):
        raise ValueError("jit and threads apply to engine='casadi' only (the numpy reference is a plain loop)")
    # All matrices here are small or skinny: BLAS threads only cost. On a
    # busy 2-core machine OpenBLAS's spinning threads made expm ~50x and the
    # output products ~10x slower (measured), so run BLAS single-threaded.
    with _blas_controller().limit(limits=1, user_api="blas"):
        return _simulate(cases, engine, jit, threads)


_BLAS: list[ThreadpoolController] = []


def _blas_controller() -> ThreadpoolController:
    """One ThreadpoolController per process (finding the BLAS libraries costs a few ms)."""
    if not _BLAS:
        _BLAS.append(ThreadpoolController())
    return _BLAS[0]


def _simulate(cases: list[SimulationCase], engine: str, jit: bool, threads: int) -> list[SimulationResult]:
    loops: list[LoopModel] = []
    built: dict[tuple[int, int], LoopModel] = {}
    checked: set[tuple] = set()
    for case in cases:
        key = (id(case.plant), id(case.controller.continuous))  # all the loop depends on
        loop = built.get(key)
        if loop is None:
            loop = build_loop(case.plant, case.controller)
            built[key] = loop
        # the held coefficients depend on the damper and, for an actuator that adds force, on c_nom
        step_key = (id(loop), id(case.damper), case.dt, case.controller.command,
                    np.asarray(case.controller.nominal_damping, dtype=float).tobytes())
        if step_key not in checked:
            check_step_size(loop, case.damper, case.dt, case.controller)
            checked.add(step_key)
        loops.append(loop)
    roads = [road_samples(case) for case in cases]
    if engine == "numpy":
        from experiments.harness.numpy_engine import simulate_numpy

        return [simulate_numpy(case, road, loop) for case, road, loop in zip(cases, roads, loops)]
    from experiments.harness.casadi_engine import simulate_casadi

    return simulate_casadi(cases, roads, loops, jit=jit, threads=threads)


def simulate_metrics(cases, **options):
    """Ride metrics of many cases without trajectories: :func:`experiments.harness.batch.simulate_metrics`."""
    from experiments.harness.batch import simulate_metrics as batch_metrics

    return batch_metrics(cases, **options)


__all__ = ["ENGINES", "SensorNoise", "SimulationCase", "SimulationDiverged", "SimulationResult", "road_samples", "simulate",
           "simulate_metrics"]
