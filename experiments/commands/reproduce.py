"""``semiactive reproduce -o DIR [--quick] [--no-cache]``: the paper's comparison, with a report.

Synthesizes (or reads from the cache) the H-infinity controllers of the
shipped weights files, simulates Passive, ADD, PDD and H-infinity on the
quarter car and the 6-axle vehicle (:mod:`experiments.reproduce`), and writes

* ``DIR/report.md`` and ``DIR/report.html`` (self-contained, figures embedded),
* ``DIR/results.json`` (every metric of every run, the schema of ``semiactive run``),
* ``DIR/config.json`` (resolved configuration, package versions, timings),
* ``DIR/figures/*.png``.

Everything is computed in memory first; then the folder switches from the old
generation to the new one in one step
(:func:`experiments.output_folder.write_output_folder`): no stale figure of
an earlier run remains, and a failed or killed run leaves the old complete
output.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from experiments.cli import CommandError

#: Entries of the output folder reproduce owns (replaced as a whole, even if a run writes none of them).
OWNED = ("report.md", "report.html", "results.json", "config.json", "figures")


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "reproduce", help="reproduce the paper's comparison (Tables 1, 2, Figures 5-12) and write a report",
        description="Synthesize the shipped H-infinity designs (cached by the SHA-256 of the weights file), "
                    "simulate Passive, ADD, PDD and H-infinity on the quarter car and the 6-axle vehicle, check "
                    "the paper's claims against the numbers and write DIR/report.md, DIR/report.html, "
                    "DIR/results.json, DIR/config.json and DIR/figures/.")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                        help="output folder (created if absent; files of the same names are replaced)")
    parser.add_argument("--quick", action="store_true",
                        help="short roads (1 s) and a coarse step (0.25 ms): a smoke test, not the paper's numbers")
    parser.add_argument("--no-cache", action="store_true",
                        help="synthesize the H-infinity controllers afresh; do not read or write the cache")
    parser.add_argument("--cache-dir", type=Path, default=None, metavar="DIR",
                        help="controller cache folder (default $SEMIACTIVE_CACHE_DIR/controllers or "
                             "~/.cache/semiactive/controllers)")
    parser.add_argument("--design", action="append", default=[], metavar="NAME=WEIGHTS.yaml",
                        help="use another weights file for a vehicle's H-infinity design (quarter_car, six_axle), "
                             "a fair design (e.g. six_axle_vs) or a tuned design (e.g. six_axle_tuned); repeatable")
    parser.add_argument("--engine", choices=("casadi", "numpy"), default="casadi",
                        help="simulation engine (default casadi; numpy is the slow reference)")
    parser.add_argument("--no-inertia-band", action="store_true",
                        help="skip the 6-axle runs at the ends of the pitch/roll inertia band")
    parser.add_argument("--no-baselines", action="store_true",
                        help="skip the skyhook family, the fair H-infinity designs and the verdicts against the "
                             "best causal law")
    parser.add_argument("--bound", nargs="*", default=None, metavar="VEHICLE",
                        help="also the clairvoyant semi-active optimum, the active lower bound and the preview MPC "
                             "per design-vehicle scenario, with each law's fraction of the achievable improvement "
                             "(slow: minutes per scenario, the 6-axle's longest); optionally only for the named "
                             "vehicles (quarter_car, six_axle)")
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    parser.set_defaults(func=main)
    return parser


def _designs(entries: list[str]) -> dict[str, str]:
    designs = {}
    for entry in entries:
        vehicle, sep, path = entry.partition("=")
        if not sep or not vehicle or not path:
            raise CommandError(f"--design {entry!r}: expected NAME=WEIGHTS.yaml (a vehicle such as six_axle, "
                               f"or a fair or tuned design name)")
        designs[vehicle] = path
    return designs


def main(args: argparse.Namespace) -> int:
    from experiments.commands.run import write_output
    from experiments.reproduce import ReproduceSettings, reproduce
    from synthesis.checks import SynthesisError

    from experiments.output_folder import check_output_location

    output = check_output_location(args.output)
    try:
        settings = ReproduceSettings.create(quick=args.quick, designs=_designs(args.design), engine=args.engine,
                                            use_cache=not args.no_cache, cache_dir=args.cache_dir,
                                            inertia_band=not args.no_inertia_band,
                                            baselines=not args.no_baselines, bound=args.bound is not None,
                                            bound_vehicles=tuple(args.bound or ()))
    except ValueError as error:
        raise CommandError(str(error)) from None
    start = time.perf_counter()
    log = (lambda message: None) if args.quiet else \
        (lambda message: print(f"[{time.perf_counter() - start:6.1f} s] {message}", file=sys.stderr, flush=True))
    try:
        produced = reproduce(settings, log=log)
    except SynthesisError as error:
        raise CommandError(f"H-infinity synthesis failed: {error}") from None
    write_output(output, produced.files, replace_folders=OWNED, command="reproduce")
    if not args.quiet:
        print(f"wrote {output / 'report.md'}, {output / 'report.html'}, {output / 'results.json'} and "
              f"{sum(1 for name in produced.files if name.startswith('figures/'))} figures in "
              f"{time.perf_counter() - start:.1f} s")
    return 0
