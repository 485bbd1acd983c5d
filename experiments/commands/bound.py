"""``semiactive bound EXPERIMENT.yaml -o DIR``: the achievable ride for every vehicle x road of an experiment.

For each vehicle (with its damper) and road of the experiment file, on its
simulation grid: the clairvoyant semi-active optimum (CasADi + IPOPT, or box-DDP on a vehicle), its
replay through the harness, the active lower bound (cvxpy + Clarabel), and
for every controller of the file (and with ``--mpc`` the preview MPC) the fraction of the achievable improvement
``(passive - controller) / (passive - optimum)`` on the bound's metric
(:mod:`experiments.bound`). Writes ``DIR/bound.json``,
``DIR/<vehicle>__<road>__optimal_damping.csv`` (t, c per corner) and
``DIR/<vehicle>__<road>__damping.png`` (optimal c(t) beside PDD's and the
file's other laws'), each atomically; other files in DIR are left alone.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

import numpy as np

from controllers.ride_ocp import OBJECTIVES


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "bound", help="clairvoyant semi-active optimum and active lower bound per vehicle x road",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    parser.add_argument("experiment", metavar="EXPERIMENT.yaml")
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--objective", choices=OBJECTIVES, default="rms_accel",
                        help="comfort metric minimized (default rms_accel)")
    parser.add_argument("--travel-limit", type=_positive, default=None, metavar="M",
                        help="|x_def| limit [m] (default: the passive car's maximum travel on each road)")
    parser.add_argument("--tire-load-limit", type=_positive, default=None, metavar="RATIO",
                        help="|dynamic tyre force| / static load limit (default: none)")
    parser.add_argument("--no-active", action="store_true", help="skip the active lower bound")
    parser.add_argument("--solver", choices=("ipopt", "ddp"), default=None,
                        help="solver of the semi-active OCP (default: box-DDP on a vehicle, IPOPT on a single "
                             "corner; experiments.bound.semiactive.default_solver)")
    parser.add_argument("--max-iter", type=int, default=None,
                        help="iteration limit of that solver (IPOPT: default 500, on a vehicle 120, "
                             "experiments.bound.semiactive.VEHICLE_IPOPT; box-DDP: 300, "
                             "experiments.bound.ddp.DEFAULT_DDP)")
    parser.add_argument("--mpc", action="store_true",
                        help="also run the preview MPC (0.2 s of each road ahead, the bound's objective; NumPy "
                             "engine, minutes on a vehicle) as a further law")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    import controllers as registry
    from experiments.bound.compute import compute_bound
    from experiments.bound.figure import damping_figure
    from experiments.bound.reproduce_section import MPC_LABEL
    from experiments.bound.problem import experiment_problem
    from experiments.config import build_experiment, load_experiment
    from experiments.results import atomic_write_bytes

    config = load_experiment(args.experiment)
    built = build_experiment(config)
    simulation = config.simulation
    if args.max_iter is not None and args.max_iter < 1:
        raise ValueError(f"--max-iter must be >= 1, got {args.max_iter}")
    budget = {} if args.max_iter is None else {"max_iter": args.max_iter}
    problems = []
    for vehicle in built.vehicles:  # build and validate every problem before the first solve
        for road in built.roads:
            problem = experiment_problem(vehicle, road, simulation, objective=args.objective,
                                         travel_limit=args.travel_limit, tire_load_limit=args.tire_load_limit)
            causal = {c.label: c.controller for c in built.controllers if c.vehicle == vehicle.name}
            if args.mpc:  # it needs the road ahead, so it is built per road, minimizing the bound's objective
                causal[MPC_LABEL] = registry.build("mpc", {"road": road.road, "sample_time": simulation.controller_dt,
                                                           "weights": problem.term_weights}, vehicle.plant,
                                                   vehicle.damper)
            problems.append((vehicle.name, road.name, problem, causal))
    output = Path(args.output)
    output.mkdir(parents=True, exist_ok=True)
    summaries = []
    for vehicle, road, problem, causal in problems:
        print(f"{vehicle} / {road}:", flush=True)
        result = compute_bound(problem, causal, active=not args.no_active, engine=simulation.engine,
                               ipopt_options=budget, solver=args.solver, ddp_options=budget,
                               log=lambda line: print(line, flush=True))
        summary = result.summary()
        summary.update(vehicle=vehicle, road=road)
        summaries.append(summary)
        t = np.arange(problem.n_samples) * problem.controller_dt
        c = result.semiactive.rollout.c
        table = io.StringIO()
        corners = [f"c_{corner}" if corner else "c" for corner in problem.plant.corners]
        np.savetxt(table, np.column_stack([t, c]), delimiter=",", header=",".join(["t"] + corners), comments="",
                   fmt="%.9g")
        atomic_write_bytes(output / f"{vehicle}__{road}__optimal_damping.csv", table.getvalue().encode())
        others = {label: run.damping[:, 0] for label, run in result.causal.items()}
        png = damping_figure(t, c[:, 0], others, title=f"{vehicle} on {road}: damping at corner "
                             f"{problem.plant.corners[0] or '(quarter car)'}",
                             c_range=(problem.damper.c_min, problem.damper.c_max))
        atomic_write_bytes(output / f"{vehicle}__{road}__damping.png", png)
        _print_summary(summary)
    document = {"objective": args.objective, "experiment": config.name, "bounds": summaries}
    atomic_write_bytes(output / "bound.json", (json.dumps(document, indent=2) + "\n").encode())
    print(f"wrote {output / 'bound.json'}")
    bad = [s for s in summaries if not s["replay_ok"] or s["beaten_by"]
           or (s["active_bound"] is not None and s["active_bound"] > s["semiactive_optimum"])]
    for s in bad:
        print(f"WARNING {s['vehicle']}/{s['road']}: replay {100 * s['replay_relative_difference']:+.3f} %, "
              f"beaten by {s['beaten_by']}, active {s['active_bound']} vs {s['semiactive_optimum']}", file=sys.stderr)
    return 1 if bad else 0


def _print_summary(s: dict) -> None:
    metric = s["metric"]
    active = "-" if s["active_bound"] is None else f"{s['active_bound']:.5g}"
    print(f"  {metric}: passive {s['passive']:.5g}, semi-active optimum {s['semiactive_optimum']:.5g} "
          f"(replay {100 * s['replay_relative_difference']:+.3f} %), active bound {active}; "
          f"travel limit {1e3 * s['travel_limit']:.2f} mm")
    for label, run in s["causal"].items():
        flag = "" if run["within_limits"] else " (exceeds the travel limit)"
        share = run["fraction_of_achievable"]
        share = "   - (no improvement found)" if share is None else f"{100 * share:6.1f} % of achievable"
        print(f"    {label:<16} {run['metric']:.5g}  {share}{flag}")
