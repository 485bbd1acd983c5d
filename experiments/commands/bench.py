"""``semiactive bench TARGET``: shipped benchmarks, each timed against a peer in the same run.

Targets are registered in :data:`BENCH_TARGETS` (name -> module and function,
imported only when that target runs). A target function receives the parsed
arguments and returns True when every target it checks passes; the command
exits with status 0 then, 1 otherwise.
"""

from __future__ import annotations

import argparse
import importlib
from dataclasses import dataclass

from experiments.cli import CommandError


@dataclass(frozen=True)
class BenchTarget:
    """A benchmark: ``module.function(args) -> bool`` (True = all targets pass).

    Attributes
    ----------
    module : str
        Module imported lazily when the target runs.
    function : str
        Name of the function in ``module``.
    help : str
        One line for ``--help``.
    """

    module: str
    function: str
    help: str


#: Benchmark targets by name. Add a target by adding an entry here.
BENCH_TARGETS: dict[str, BenchTarget] = {
    "sim": BenchTarget("experiments.benchmarks.sim", "main",
                       "simulation harness vs python-control input_output_response; batch throughput"),
    "synth": BenchTarget("experiments.benchmarks.synth", "main",
                         "H-infinity synthesis (random plants, quarter car, 6-axle) vs slycot; --full adds "
                         "the unstructured 6-axle LMI"),
    "bound": BenchTarget("experiments.benchmarks.bound", "main",
                         "clairvoyant semi-active optimum, quarter car Figure 5 stand-in (<= 60 s); --full adds "
                         "the 6-axle vehicle on the Figure 9 stand-in (<= 10 min)"),
}


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def _backoff(text: str) -> float:
    from plants.validation import require_nonnegative

    try:
        return require_nonnegative("--backoff", text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"{error} (e.g. 0.005)") from None


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    targets = "; ".join(f"{name}: {target.help}" for name, target in BENCH_TARGETS.items())
    parser = subparsers.add_parser(
        "bench", help="run a shipped benchmark (prints ratios against a peer and PASS/FAIL per target)",
        description=f"Run a shipped benchmark. Targets -- {targets}.")
    parser.add_argument("target", metavar="TARGET", help=f"one of: {', '.join(BENCH_TARGETS)}")
    parser.add_argument("--repeats", type=_non_negative_int, default=3,
                        help="warm repetitions per timing; the best is reported (default 3)")
    parser.add_argument("--full", action="store_true",
                        help="synth: also solve the 6-axle design as one unstructured LMI; bound: also the "
                             "6-axle vehicle (each takes minutes)")
    parser.add_argument("--levers", action="store_true",
                        help="bound: instead, the 6-axle IPOPT levers (warm starts, barrier options, overlapping "
                             "windows), the reduced-space L-BFGS-B route, FATROP and box-DDP on 0.25 s and 0.5 s "
                             "roads (about 28 CPU-min)")
    parser.add_argument("--six-axle-road", choices=("figure9", "iso_c"), default="figure9",
                        help="bound --full: the 6-axle road, the Figure 9 stand-in (default) or reproduce's ISO 8608 "
                             "class C coherent road (experiments/configs/six_axle_iso_c_bound.yaml's)")
    parser.add_argument("--solver", choices=("ipopt", "ddp"), default=None,
                        help="bound: the semi-active OCP's solver (default: box-DDP on the 6-axle vehicle, IPOPT "
                             "on the quarter car)")
    parser.add_argument("--random", action="store_true",
                        help="synth: run the seeded random-plant family (6 classes, 2-24 states) instead")
    parser.add_argument("--backoff", type=_backoff, default=None, metavar="DELTA",
                        help="synth --random: the hinfsyn back-off to measure the family at (relative, "
                             "e.g. 0.005 for 0.5 %%; default: hinfsyn's default)")
    parser.add_argument("--reconstruction", choices=("central", "min_norm"), default=None,
                        help="synth --random: how K comes from the LMI solution (default: hinfsyn's; see "
                             "synthesis.hinfsyn's reconstruction)")
    parser.add_argument("--discrete", action="store_true",
                        help="synth: compare the discrete-time design (dhinfsyn) with Tustin of the continuous K "
                             "in the semi-active loop at 1 kHz and 200 Hz instead")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    target = BENCH_TARGETS.get(args.target)
    if target is None:
        raise CommandError(f"unknown benchmark target {args.target!r}; valid: {', '.join(BENCH_TARGETS)}")
    if getattr(args, "backoff", None) is not None and not (args.target == "synth" and args.random):
        where = f"bench {args.target}" + (" without --random" if args.target == "synth" else "")
        raise CommandError(f"--backoff applies only to `bench synth --random` (the random-plant family), "
                           f"not to `{where}`")
    if getattr(args, "reconstruction", None) is not None and not (args.target == "synth" and args.random):
        raise CommandError(f"--reconstruction applies only to `bench synth --random`, not to `bench {args.target}`")
    module = importlib.import_module(target.module)
    passed = getattr(module, target.function)(args)
    return 0 if passed else 1
