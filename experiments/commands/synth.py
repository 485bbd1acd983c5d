"""``semiactive synth WEIGHTS.yaml [-o controller.json]``: H-infinity synthesis from a weights file.

Prints gamma_opt, the (backed-off) gamma of the returned controller, its
certified closed-loop norm, its order, its fastest pole and the time spent,
and writes the controller with :func:`synthesis.export.save_controller` (the
format follows the extension: ``.json``, ``.yaml``/``.yml``, ``.npz``,
``.mat``). A bad weights file, a bad output path or a failed synthesis exits
with status 2 and writes nothing.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from experiments.cli import CommandError


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "synth", help="synthesize an H-infinity controller from a YAML weights file",
        description="Build the generalized plant of a YAML weights file, solve the H-infinity LMI, "
                    "certify the closed loop and write the controller.")
    parser.add_argument("weights", metavar="WEIGHTS.yaml",
                        help="weights file, or the name of a shipped one (quarter_car, six_axle; "
                             "see synthesis/designs/)")
    parser.add_argument("-o", "--output", metavar="CONTROLLER",
                        help="controller file to write: .json, .yaml, .npz or .mat (default: write nothing)")
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    from synthesis.checks import SynthesisError
    from synthesis.design import synthesize
    from synthesis.export import CONTROLLER_FILE_EXTENSIONS, save_controller
    from synthesis.mixed import MixedResult

    weights = _weights_path(args.weights)
    output = Path(args.output) if args.output else None
    if output is not None:  # check the destination before spending time on the solve
        if output.suffix.lower() not in CONTROLLER_FILE_EXTENSIONS:
            raise CommandError(f"--output {str(output)!r}: unknown controller file extension "
                               f"{output.suffix!r}; expected one of {', '.join(CONTROLLER_FILE_EXTENSIONS)}")
        from experiments.output_folder import check_output_location

        folder = output.parent if str(output.parent) else Path(".")
        if output.is_dir():
            raise CommandError(f"--output {str(output)!r} is an existing folder; give a controller file name")
        if not folder.is_dir():
            raise CommandError(f"--output {str(output)!r}: folder {str(folder)!r} does not exist"
                               + (" (it is a file)" if folder.exists() else ""))
        check_output_location(output, what="--output", folder=False)

    start = time.perf_counter()
    try:
        design = synthesize(weights)
    except SynthesisError as error:
        raise CommandError(f"{weights}: synthesis failed: {error}") from None
    elapsed = time.perf_counter() - start

    result = design.result
    generalized = design.generalized_plant
    K = design.controller
    P = generalized.P
    poles = np.asarray(K.poles()) if K.nstates else np.zeros(0)
    fastest = float(np.max(np.abs(poles))) if poles.size else math.nan
    lines = [
        ("design", f"{design.spec.name} ({weights}, sha256 {design.weights_sha256[:12]})"),
        ("plant", f"{generalized.plant.name}: P has {P.nstates} states, {P.ninputs} inputs "
                  f"({_count(generalized.ncon, 'control')}), {P.noutputs} outputs "
                  f"({_count(generalized.nmeas, 'measurement')})"),
        ("gamma_opt", _number(result.gamma_opt)),
        ("gamma", _number(result.gamma)),
        ("certified", f"{_number(result.certified_norm)}  (closed-loop H-inf norm computed independently)"),
        ("status", str(result.status)),
    ]
    if isinstance(result, MixedResult):  # gamma above is the whole loop w -> z: say it per channel
        lines[3:5] = [("gamma", f"{_number(result.gamma)}  (certified H-inf norm of the whole closed loop w -> z)")]
        lines[4:4] = [(f"channel {ch.name}", f"{ch.norm}: certified {_number(ch.certified_norm)} <= LMI level "
                                             f"{_number(ch.level)}" + (f", bound {_number(ch.bound)}"
                                                                       if ch.bound is not None else ""))
                      for ch in result.channels]
    lines += [
        ("controller", f"order {K.nstates}, fastest pole {_number(fastest)} rad/s "
                       f"({_number(fastest / (2 * math.pi))} Hz); inputs {_names(design.measurements)}; "
                       f"outputs {_names(design.controls)}"),
        ("time", f"{elapsed:.3f} s (build + solve + certificate)"),
    ]
    if output is not None:
        save_controller(output, result, weights_text=design.weights_text, weights_sha256=design.weights_sha256,
                        c_nom=design.c_nom if np.ndim(design.c_nom) == 0 else tuple(np.ravel(design.c_nom)),
                        plant_name=generalized.plant.name, method="lmi")
        lines.append(("wrote", str(output)))
    width = max(len(label) for label, _ in lines)
    for label, value in lines:
        print(f"{label:<{width}}  {value}")
    return 0


def _weights_path(argument: str) -> Path:
    """The file named on the command line; a bare name of a shipped design selects it."""
    from synthesis.design import shipped_design, shipped_designs

    path = Path(argument)
    if not path.exists() and not path.suffix and argument in shipped_designs():
        return shipped_design(argument)
    return path


def _names(names: tuple[str, ...]) -> str:
    """A list of signal names, elided in the middle when long."""
    if len(names) <= 6:
        return ", ".join(names)
    return f"{len(names)}: {', '.join(names[:2])}, ..., {', '.join(names[-2:])}"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _number(value: float | None) -> str:
    if value is None:
        return "n/a"
    return f"{value:.6g}"
