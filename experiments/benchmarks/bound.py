"""Bound benchmark: the clairvoyant semi-active optimum on the paper's stand-in roads.

Cases (5 s, 10 kHz harness step, 1 kHz decision grid, RMS body acceleration,
travel limited to the passive car's):

* quarter car on the Figure 5 stand-in, target <= 60 s;
* ``--full``: the 6-axle vehicle on the Figure 9 stand-in (12 corners x
  5000 samples), target <= 10 min, by box-DDP (:mod:`experiments.bound.ddp`;
  ``--solver ipopt``: IPOPT under :data:`experiments.bound.semiactive.VEHICLE_IPOPT`'s
  iteration budget); the status line says whether the solver converged or
  stopped at its budget (then the value is achievable, not a local optimum).

Timed: the warm-start simulations (PDD, SH-ADD, passive), building and
compiling the sample functions, the solve, and the replay through the harness;
printed with the solver's iteration count. The peer is the best causal law (the warm start):
its metric is printed with the optimum's so the ratio says how much the
solve buys. Both wall and process CPU time are printed (the compiler's
included). The targets are judged on wall time, as "on 2 cores" asks: IPOPT
and MUMPS run sequentially here, box-DDP on two threads (its CPU time exceeds
its wall time); on a shared machine the wall time includes waiting for the
CPU, so run it on an idle one (the load average is printed).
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


def _case(label: str, problem: Any, target: float, solver: str | None = None) -> bool:
    from experiments.bound.compute import compute_bound

    load_before = os.getloadavg()
    wall, cpu = time.perf_counter(), _cpu_seconds()
    result = compute_bound(problem, active=False, solver=solver)
    wall, cpu = time.perf_counter() - wall, _cpu_seconds() - cpu
    load_after = os.getloadavg()
    s = result.semiactive
    best = min((run.metrics[problem.metric], name) for name, run in result.causal.items())
    # "solved in <= target on 2 cores": converged (not stopped at a budget), wall time (box-DDP runs two
    # threads, so its CPU time exceeds its wall time; on a loaded machine the wall time is inflated)
    passed = wall <= target and s.converged
    print(f"{label}: {problem.n_samples} samples x {problem.plant.n_corners} corners, "
          f"{problem.model.n_z} states")
    print(f"  {s.method}: {s.status}, {s.iterations} iterations, solve {s.seconds:.1f} s wall "
          f"(from {s.warm_start})")
    print(f"  total {wall:.1f} s wall, {cpu:.1f} s CPU (target: converged within {target:.0f} s wall on 2 cores): {'PASS' if passed else 'FAIL'}; "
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

    if getattr(args, "levers", False):
        return levers(args)
    damper = SemiActiveDamper.paper()
    solver = getattr(args, "solver", None)
    ok = _case("quarter car, Figure 5 stand-in",
               BoundProblem(QuarterCar.paper(), damper, paper_figure5_road(), duration=5.0,
                            name="quarter_car/paper_figure5"), TARGET_QUARTER_CAR_SECONDS, solver)
    if getattr(args, "full", False):
        if getattr(args, "six_axle_road", "figure9") == "iso_c":
            ok = _case("6-axle vehicle, ISO 8608 C coherent road (reproduce's)", _iso_c_problem(),
                       TARGET_SIX_AXLE_SECONDS, solver) and ok
        else:
            ok = _case("6-axle vehicle, Figure 9 stand-in",
                       BoundProblem(MultiAxleVehicle.paper_six_axle(), damper, paper_figure9_road(), duration=5.0,
                                    name="six_axle/paper_figure9"), TARGET_SIX_AXLE_SECONDS, solver) and ok
    else:
        print("6-axle vehicle: skipped (pass --full; takes minutes)")
    return ok


def _iso_c_problem() -> Any:
    """The 6-axle problem of ``experiments/configs/six_axle_iso_c_bound.yaml`` (reproduce's ISO C coherent road)."""
    from pathlib import Path

    from experiments.bound.problem import experiment_problem
    from experiments.config import build_experiment, load_experiment

    config = load_experiment(Path(__file__).resolve().parents[1] / "configs" / "six_axle_iso_c_bound.yaml")
    built = build_experiment(config.model_copy(update={"controllers": []}))
    return experiment_problem(built.vehicles[0], built.roads[0], config.simulation)


#: The 6-axle levers of ``bench bound --levers``: (road seconds, start, IPOPT overrides, windows).
#: Starts: the passive car or the continuous skyhook at c_max (the best causal law on the Figure 9
#: stand-in); windows: ``(window, keep)`` samples of :mod:`experiments.bound.windows`, else one NLP.
LEVERS: tuple[tuple[float, str, dict, tuple[int, int] | None], ...] = (
    (0.25, "passive", {"max_iter": 400}, None),
    (0.25, "skyhook_cmax", {"max_iter": 400}, None),
    (0.25, "passive", {"max_iter": 400, "mu_init": 0.1}, None),
    (0.25, "passive", {"max_iter": 400, "mu_init": 1e-2}, None),
    (0.25, "passive", {"max_iter": 400, "mu_init": 1e-4}, None),
    (0.25, "passive", {"max_iter": 400, "mu_init": 1e-5}, None),
    (0.25, "passive", {"max_iter": 400, "mu_strategy": "adaptive", "mu_oracle": "probing"}, None),
    (0.25, "passive", {"max_iter": 400, "tol": 1e-6, "mu_init": 1e-4}, None),
    # sixth session: the linear solver, the fraction-to-boundary rule, the multiplier step, the barrier's decrease
    (0.25, "passive", {"max_iter": 400, "linear_solver": "spral"}, None),
    (0.25, "passive", {"max_iter": 400, "tau_min": 0.999}, None),
    (0.25, "passive", {"max_iter": 400, "alpha_for_y": "full"}, None),
    (0.25, "passive", {"max_iter": 400, "mu_superlinear_decrease_power": 1.2, "mu_linear_decrease_factor": 0.1}, None),
    (0.5, "passive", {"max_iter": 300}, None),
    (0.5, "skyhook_cmax", {"max_iter": 200}, None),
    (0.5, "passive", {"max_iter": 200}, (200, 125)),
)

#: Other algorithms on the same problems (:mod:`experiments.bound.reduced`): (road seconds, method).
#: ``reduced_vdef`` / ``reduced_none``: single shooting with the adjoint gradient, L-BFGS-B from the passive
#: car, coefficients scaled by the passive car's suspension speed or not; ``ipopt_from_reduced``: IPOPT
#: (shipped options, warm-start pushes, barrier from 1e-6) started from the scaled L-BFGS-B solution's
#: primal point: how many iterations an interior point needs from a nearly optimal schedule.
SOLVER_LEVERS: tuple[tuple[float, str], ...] = (
    (0.25, "reduced_none"),
    (0.25, "reduced_vdef"),
    (0.25, "ipopt_from_reduced"),
    (0.5, "reduced_vdef"),
)

#: FATROP (:mod:`experiments.bound.fatrop`: the same scaled NLP, stage-wise, Riccati recursion instead of
#: MUMPS) from the passive car: (road seconds, overrides of :data:`experiments.bound.fatrop.DEFAULT_FATROP`).
FATROP_LEVERS: tuple[tuple[float, dict], ...] = (
    (0.25, {}),
    (0.25, {"mu_init": 1e-1}),
    (0.25, {"mu_init": 1e-2}),
    (0.25, {"mu_init": 1e-5}),
    (0.25, {"tol": 1e-6, "mu_init": 1e-4}),
    (0.5, {}),
    (0.5, {"mu_init": 1e-2}),
)


#: Box-DDP (:mod:`experiments.bound.ddp`) from the passive car on the same problems: (road seconds,
#: overrides of :data:`experiments.bound.ddp.DEFAULT_DDP`).
DDP_LEVERS: tuple[tuple[float, dict], ...] = (
    (0.25, {}),
    (0.5, {}),
    (0.5, {"hessian": "value"}),
)


def levers(args: Any) -> bool:
    """The 6-axle IPOPT levers on the Figure 9 stand-in cut to 0.25 s and 0.5 s (:data:`LEVERS`), then the
    other algorithms of :data:`SOLVER_LEVERS`, :data:`FATROP_LEVERS` and :data:`DDP_LEVERS` on the same problems.

    Prints, per lever, IPOPT's status and iterations, the CPU time of the solve and the ride index
    reached (passive = 1), so that the choices of :data:`experiments.bound.semiactive.VEHICLE_IPOPT`
    and of the warm start can be re-checked. The sample functions are compiled (the library of the
    full road is the same and cached). Returns True (a measurement, no target).
    """
    import controllers
    from experiments.bound.compute import _causal_run
    from experiments.bound.problem import BoundProblem
    from experiments.bound.semiactive import solve_semiactive, stepper
    from experiments.bound.windows import WindowPlan, solve_windowed
    from plants import MultiAxleVehicle, paper_figure9_road
    from plants.damper import SemiActiveDamper

    damper, plant, road = SemiActiveDamper.paper(), MultiAxleVehicle.paper_six_axle(), paper_figure9_road()
    laws = {"passive": ("passive", {"c": 5000.0}), "skyhook_cmax": ("skyhook_continuous", {"c_sky": damper.c_max})}
    problems: dict[float, Any] = {}
    print(f"6-axle levers on the Figure 9 stand-in; load average {os.getloadavg()[0]:.1f} (2 cores)")
    for duration, start, overrides, windows in LEVERS:
        if duration not in problems:
            problem = BoundProblem(plant, damper, road, duration=duration, name=f"six_axle/paper_figure9_{duration:g}s")
            stepper(problem, compile=True)
            passive, _ = _causal_run(problem, "passive", controllers.build(*laws["passive"], plant, damper), None,
                                     "casadi")
            runs = {"passive": passive}
            runs["skyhook_cmax"], _ = _causal_run(problem, "skyhook_cmax",
                                                  controllers.build(*laws["skyhook_cmax"], plant, damper),
                                                  passive.metrics["max_travel"], "casadi")
            problems[duration] = (problem, passive.metrics["max_travel"], runs)
            print(f"{duration:g} s road ({problem.n_samples} samples): travel limit "
                  f"{1e3 * passive.metrics['max_travel']:.2f} mm; start ride index: "
                  + ", ".join(f"{k} {r.metrics[problem.metric]:.4f}" for k, r in runs.items()))
        problem, limit, runs = problems[duration]
        cpu = _cpu_seconds()
        if windows is None:
            found = solve_semiactive(problem, {start: runs[start].damping}, limit, ipopt_options=overrides)
        else:
            s = stepper(problem)
            found = solve_windowed(problem, start, s.rollout(runs[start].damping), limit,
                                   WindowPlan(*windows, polish_options=overrides))
        cpu = _cpu_seconds() - cpu
        how = "one NLP" if windows is None else found.method
        print(f"  {duration:g} s, from {start}, {overrides or 'shipped options'}, {how}: {found.status}, "
              f"{found.iterations} iterations, {cpu:.1f} s CPU, ride index "
              f"{problem.metric_of(found.rollout.mean_square):.5f}")
    for duration, method in SOLVER_LEVERS:
        problem, limit, runs = problems[duration]
        _solver_lever(problem, limit, runs["passive"].damping, method)
    for duration, overrides in FATROP_LEVERS:
        problem, limit, runs = problems[duration]
        _fatrop_lever(problem, limit, runs["passive"].damping, overrides)
    for duration, overrides in DDP_LEVERS:
        problem, limit, runs = problems[duration]
        _ddp_lever(problem, limit, runs["passive"].damping, overrides)
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    return True


def _fatrop_lever(problem: Any, limit: float, passive_damping: Any, overrides: dict) -> None:
    """One entry of :data:`FATROP_LEVERS`, printed like the IPOPT levers (the library compile, once per
    plant and cached, is outside the timed solve: :func:`experiments.bound.fatrop.sample_function` first)."""
    from experiments.bound.fatrop import sample_function, solve_semiactive_fatrop

    sample_function(problem)
    cpu = _cpu_seconds()
    found = solve_semiactive_fatrop(problem, passive_damping, limit, fatrop_overrides=overrides, label="passive")
    cpu = _cpu_seconds() - cpu
    print(f"  {problem.duration:g} s, from passive, FATROP {overrides or 'default options'}: {found.status}, "
          f"{found.iterations} iterations, {cpu:.1f} s CPU, "
          f"ride index {problem.metric_of(found.rollout.mean_square):.5f}")


def _ddp_lever(problem: Any, limit: float, passive_damping: Any, overrides: dict) -> None:
    """One entry of :data:`DDP_LEVERS`, printed like the IPOPT levers (CPU and wall: box-DDP runs two threads)."""
    from experiments.bound.ddp import solve_semiactive_ddp

    cpu, wall = _cpu_seconds(), time.perf_counter()
    found = solve_semiactive_ddp(problem, passive_damping, limit, label="passive", ddp_overrides=overrides)
    cpu, wall = _cpu_seconds() - cpu, time.perf_counter() - wall
    print(f"  {problem.duration:g} s, from passive, box-DDP {overrides or 'default options'}: {found.status}, "
          f"{found.iterations} iterations, {cpu:.1f} s CPU, {wall:.1f} s wall, "
          f"ride index {problem.metric_of(found.rollout.mean_square):.5f}")


def _solver_lever(problem: Any, limit: float, passive_damping: Any, method: str) -> None:
    """One entry of :data:`SOLVER_LEVERS`, printed like the IPOPT levers."""
    from experiments.bound.reduced import solve_reduced
    from experiments.bound.semiactive import checked_optimum, solve_nlp, solver_options, state_scales, stepper
    from experiments.bound.windows import POLISH_IPOPT

    cpu = _cpu_seconds()
    if method.startswith("reduced_"):
        found = solve_reduced(problem, passive_damping, limit, scale=method.split("_", 1)[1])
        cpu = _cpu_seconds() - cpu
        print(f"  {problem.duration:g} s, from passive, L-BFGS-B ({method}): "
              f"{'converged' if found.converged else 'not converged'} ({found.message}), {found.iterations} "
              f"iterations, {found.evaluations} evaluations, {cpu:.1f} s CPU, ride index "
              f"{problem.metric_of(found.rollout.mean_square):.5f}, projected gradient {found.projected_gradient:.1e}")
        return
    if method != "ipopt_from_reduced":
        raise ValueError(f"unknown solver lever {method!r}")
    start = solve_reduced(problem, passive_damping, limit, scale="vdef").rollout
    cpu = _cpu_seconds()
    s = stepper(problem)
    options = solver_options(problem, {"max_iter": 400, **POLISH_IPOPT})
    passive = s.rollout(passive_damping)
    solution = solve_nlp(problem, 0, start, limit, options, scale_z=state_scales(passive.z),
                         J_ref=passive.mean_square * problem.duration)
    found = checked_optimum(problem, solution, "L-BFGS-B", limit)
    cpu = _cpu_seconds() - cpu
    print(f"  {problem.duration:g} s, IPOPT from the L-BFGS-B schedule (ride index "
          f"{problem.metric_of(start.mean_square):.5f}; primal point only, barrier from 1e-6): {found.status}, "
          f"{found.iterations} iterations, {cpu:.1f} s CPU, ride index {problem.metric_of(found.rollout.mean_square):.5f}")
