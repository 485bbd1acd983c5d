"""Bound benchmark: the clairvoyant semi-active optimum on the paper's stand-in roads.

Cases (5 s, 10 kHz harness step, 1 kHz decision grid, RMS body acceleration,
travel limited to the passive car's):

* quarter car on the Figure 5 stand-in, target <= 60 s;
* ``--full``: the 6-axle vehicle on the Figure 9 stand-in (12 corners x
  5000 samples), target <= 10 min; its solve runs under
  :data:`experiments.bound.semiactive.VEHICLE_IPOPT`'s iteration budget, and
  the status line says whether IPOPT converged or stopped at the budget (then
  the value is achievable, not a local optimum).

Timed: the warm-start simulations (PDD, SH-ADD, passive), building and
compiling the NLP, IPOPT, and the replay through the harness; printed with
IPOPT's iteration count. The peer is the best causal law (the warm start):
its metric is printed with the optimum's so the ratio says how much the
solve buys. Both wall and process CPU time are printed; on a shared machine
the wall time includes waiting for the CPU, so the targets are judged on CPU
time, the compiler's included (the process runs on one core; MUMPS and IPOPT are sequential here).
"""

from __future__ import annotations

import os
import time
from typing import Any

#: Targets of issue 9 [s].
TARGET_QUARTER_CAR_SECONDS = 60.0
TARGET_SIX_AXLE_SECONDS = 600.0


def _cpu_seconds() -> float:
    """CPU time of this process and its finished children (the C compiler of the JIT) [s]."""
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def _case(label: str, problem: Any, target: float) -> bool:
    from experiments.bound.compute import compute_bound

    load_before = os.getloadavg()
    wall, cpu = time.perf_counter(), _cpu_seconds()
    result = compute_bound(problem, active=False)
    wall, cpu = time.perf_counter() - wall, _cpu_seconds() - cpu
    load_after = os.getloadavg()
    s = result.semiactive
    best = min((run.metrics[problem.metric], name) for name, run in result.causal.items())
    passed = cpu <= target
    print(f"{label}: {problem.n_samples} samples x {problem.plant.n_corners} corners, "
          f"{problem.model.n_z} states")
    print(f"  IPOPT {s.status}: {s.iterations} iterations, solve {s.seconds:.1f} s wall "
          f"(from {s.warm_start})")
    print(f"  total {wall:.1f} s wall, {cpu:.1f} s CPU (target {target:.0f} s CPU): {'PASS' if passed else 'FAIL'}; "
          f"load average {load_before[0]:.1f} before, {load_after[0]:.1f} after (2 cores: above 2 the wall time "
          f"includes waiting for the CPU and the CPU time is inflated by sharing the caches)")
    print(f"  {problem.metric}: passive {result.passive.metrics[problem.metric]:.4g}, best causal "
          f"{best[1]} {best[0]:.4g}, optimum {result.optimum:.4g} (ratio {result.optimum / best[0]:.3f}); "
          f"replay {100 * result.replay.relative_difference:+.4f} %")
    return passed and result.replay_ok


def main(args: Any) -> bool:
    from experiments.bound.problem import BoundProblem
    from plants import MultiAxleVehicle, QuarterCar, paper_figure5_road, paper_figure9_road
    from plants.damper import SemiActiveDamper

    damper = SemiActiveDamper.paper()
    ok = _case("quarter car, Figure 5 stand-in",
               BoundProblem(QuarterCar.paper(), damper, paper_figure5_road(), duration=5.0,
                            name="quarter_car/paper_figure5"), TARGET_QUARTER_CAR_SECONDS)
    if getattr(args, "full", False):
        ok = _case("6-axle vehicle, Figure 9 stand-in",
                   BoundProblem(MultiAxleVehicle.paper_six_axle(), damper, paper_figure9_road(), duration=5.0,
                                name="six_axle/paper_figure9"), TARGET_SIX_AXLE_SECONDS) and ok
    else:
        print("6-axle vehicle: skipped (pass --full; takes minutes)")
    return ok
