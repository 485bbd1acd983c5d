"""``semiactive montecarlo STUDY.yaml -o DIR``: controllers x random roads x vehicle variants.

Runs the study (:mod:`experiments.montecarlo`) in resumable chunks -- in this
process, on a Dask ``LocalCluster`` (``--scheduler local:2``) or on a running
Dask scheduler (``--scheduler tcp://HOST:8786``) -- and writes ``DIR/cases.csv``,
``summary.csv``, ``comparisons.csv``, ``results.json``, ``plots/`` and
``report.md`` / ``report.html`` (``--parquet``: ``cases.parquet`` too), all at once
when every chunk is done.
Finished chunks are kept in ``DIR.partial/`` until then: rerunning the same
command after an interruption resumes there.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.cli import CommandError


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "montecarlo", help="Monte-Carlo robustness study: controllers x random roads x vehicle variants",
        description="Run every controller of STUDY.yaml on the same random scenarios (common random numbers) "
                    "and write per-case metrics, distributions, P(A beats B) with 95%% intervals, results.json "
                    "and a report to DIR. Resumable: finished chunks are kept in DIR.partial/.")
    parser.add_argument("study", type=Path, metavar="STUDY.yaml", help="the study file")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run the chunks on Dask: 'local:N' starts a LocalCluster of N worker processes, "
                             "anything else is a scheduler address (tcp://host:8786); default: this process")
    parser.add_argument("--threads", type=_positive_int, default=1,
                        help="simulation threads in this process (default 1; not used with --scheduler)")
    parser.add_argument("--no-jit", action="store_true",
                        help="do not compile the simulation to C (slower; for machines without a C compiler)")
    parser.add_argument("--parquet", action="store_true",
                        help="also write the per-case table as DIR/cases.parquet (needs pyarrow)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or messages")
    parser.set_defaults(func=main)
    return parser


def main(args: argparse.Namespace) -> int:
    from experiments.montecarlo import montecarlo

    if not args.study.is_file():
        raise CommandError(f"study file {str(args.study)!r} not found")
    log = None if args.quiet else (lambda message: print(message, file=sys.stderr))
    output = montecarlo(args.study, args.output, scheduler=args.scheduler, threads=args.threads,
                        jit=False if args.no_jit else None, progress=False if args.quiet else None, log=log,
                        parquet=args.parquet)
    if not args.quiet:
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
        print(f"{len(output.rows)} cases in {output.wall_seconds:.1f} s (peak memory of this process "
              f"{peak:.0f} MB) -> {output.directory}")
    return 0
