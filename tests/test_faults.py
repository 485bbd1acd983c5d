"""Faults of the real commands: SIGKILL at each step of the final write of run, sweep and reproduce --quick,
and two concurrent runs into one folder.

The kill is deterministic: ``SEMIACTIVE_FAULT_KILL_AT=<step>`` (a step of
:data:`experiments.output_folder.WRITE_STEPS`) makes the command SIGKILL
itself right after that step of its final write. Expected, by the writer's
design: before the swap the folder is the earlier complete output, from the
swap on the new complete one; after the next run it is the new one with no
staging entry left, beside it or inside it. "Complete" is checked against
the manifest (every file present with its SHA-256, no file of another
generation) and by reading results.json.

In the default run: one kill point each side of the swap for ``run`` and
the concurrent runs; every step, ``sweep`` and ``reproduce --quick`` are
marked slow.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from experiments.output_folder import (FAULT_ENVIRONMENT_VARIABLE, MANIFEST_FILENAME, WRITE_STEPS, read_manifest,
                                       verify_output_folder)
from experiments.results import read_results
from synthesis.design import shipped_design

STEPS_AFTER_LOCK = [step for step in WRITE_STEPS if step != "aside"]  # "aside": two-rename fallback only

EXPERIMENT = """\
name: {name}
vehicles:
  - kind: quarter_car
roads:
  - {{kind: bump, name: {road}, height: 0.05, length: 2.0, position: 1.0, speed: 10}}
controllers:
  - {{name: passive, params: {{c: 5000}}}}
  - {{name: pdd}}
simulation: {{duration: 0.2, dt: 5.0e-4, controller_dt: 1.0e-3, engine: numpy}}
"""


def _command(argv: list[str], kill_at: str | None = None, cache: Path | None = None) -> subprocess.CompletedProcess:
    environment = {key: value for key, value in os.environ.items() if key != FAULT_ENVIRONMENT_VARIABLE}
    if kill_at:
        environment[FAULT_ENVIRONMENT_VARIABLE] = kill_at
    if cache is not None:
        environment["SEMIACTIVE_CACHE_DIR"] = str(cache)
    return subprocess.run([sys.executable, "-c", "import sys; from experiments.cli import main; "
                                                 "sys.exit(main(sys.argv[1:]))", *argv],
                          env=environment, capture_output=True, text=True, timeout=900)


def _litter(output: Path) -> list[str]:
    beside = [p.name for p in output.parent.iterdir() if p.name.startswith(f".{output.name}.")]
    inside = [p.name for p in output.iterdir() if p.name.startswith(".") and p.name != MANIFEST_FILENAME] \
        if output.is_dir() else []
    return beside + inside


def _generation(output: Path) -> str:
    assert verify_output_folder(output) == [], verify_output_folder(output)
    return read_manifest(output)["generation"]


def _experiments(tmp_path: Path) -> tuple[Path, Path]:
    old, new = tmp_path / "old.yaml", tmp_path / "new.yaml"
    old.write_text(EXPERIMENT.format(name="old_experiment", road="old_bump"))
    new.write_text(EXPERIMENT.format(name="new_experiment", road="new_bump"))
    return old, new


def _run_kill_case(tmp_path: Path, step: str) -> None:
    old, new = _experiments(tmp_path)
    output = tmp_path / "out"
    assert _command(["run", str(old), "-o", str(output), "-q"]).returncode == 0
    (output / "notes.txt").write_text("mine")
    first = _generation(output)
    killed = _command(["run", str(new), "-o", str(output), "-q"], kill_at=step)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    generation = _generation(output)
    results = read_results(output)
    plots = sorted(p.name for p in (output / "plots").iterdir())
    if WRITE_STEPS.index(step) < WRITE_STEPS.index("swapped"):
        assert generation == first and results.experiment == "old_experiment"
    else:
        assert generation != first and results.experiment == "new_experiment"
    road = results.runs[0].road
    assert plots and all(name.startswith(f"quarter_car__{road}__") for name in plots), plots  # one experiment's
    assert (output / "notes.txt").read_text() == "mine"
    again = _command(["run", str(new), "-o", str(output), "-q"])
    assert again.returncode == 0, again.stderr
    assert read_results(output).experiment == "new_experiment" and _generation(output) != first
    assert (output / "notes.txt").read_text() == "mine"
    assert _litter(output) == []


@pytest.mark.parametrize("step", [pytest.param(step, marks=() if step == "swapped" else
                                               (pytest.mark.slow,)) for step in STEPS_AFTER_LOCK])
def test_run_killed_at_each_write_step_leaves_one_complete_output(tmp_path, step):
    _run_kill_case(tmp_path, step)


@pytest.mark.slow  # ~17 s: two real runs side by side
def test_two_concurrent_runs_into_one_new_folder_end_with_one_complete_output(tmp_path):
    old, new = _experiments(tmp_path)
    output = tmp_path / "out"
    code = "import sys; from experiments.cli import main; sys.exit(main(sys.argv[1:]))"
    processes = [subprocess.Popen([sys.executable, "-c", code, "run", str(path), "-o", str(output), "-q"],
                                  stderr=subprocess.PIPE, text=True) for path in (old, new)]
    errors = [process.communicate(timeout=600)[1] for process in processes]
    assert [process.returncode for process in processes] == [0, 0], errors
    assert not any("Traceback" in error for error in errors)
    _generation(output)
    results = read_results(output)
    road = results.runs[0].road
    assert all(name.startswith(f"quarter_car__{road}__") for name in os.listdir(output / "plots"))
    assert _litter(output) == []


# -- sweep ----------------------------------------------------------------------------------------------
SWEEP = """\
name: fault_sweep
weights: {weights}
roads:
  - {{kind: bump, height: 0.05, length: 2.0, position: 0.5, speed: 10.0}}
parameters:
  nominal_damping: [{damping}]
simulation: {{duration: 0.2, dt: 5.0e-4, controller_dt: 1.0e-3, engine: numpy}}
references: []
"""


@pytest.mark.slow
@pytest.mark.parametrize("step", STEPS_AFTER_LOCK)
def test_sweep_killed_at_each_write_step_leaves_one_complete_output(tmp_path, step):
    weights = shipped_design("quarter_car")
    old, new = tmp_path / "old.yaml", tmp_path / "new.yaml"
    old.write_text(SWEEP.format(weights=weights, damping="5000.0"))
    new.write_text(SWEEP.format(weights=weights, damping="7000.0"))
    output = tmp_path / "out"
    assert _command(["sweep", str(old), "-o", str(output), "-q"]).returncode == 0
    assert (output / "pareto.png").is_file()
    first = _generation(output)
    killed = _command(["sweep", str(new), "-o", str(output), "-q", "--no-plot"], kill_at=step)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    generation = _generation(output)
    damping = json.loads((output / "results.json").read_text())["runs"][0]["parameters"]["nominal_damping"]
    if WRITE_STEPS.index(step) < WRITE_STEPS.index("swapped"):
        assert generation == first and damping == 5000.0 and (output / "pareto.png").is_file()
    else:
        assert generation != first and damping == 7000.0 and not (output / "pareto.png").exists()
    assert _command(["sweep", str(new), "-o", str(output), "-q", "--no-plot"]).returncode == 0
    assert not (output / "pareto.png").exists()  # no stale figure of the earlier sweep (item 8)
    assert _litter(output) == []


# -- reproduce --quick ----------------------------------------------------------------------------------
def _small_design(folder: Path) -> Path:
    text = Path(__file__).with_name("test_reproduce.py").read_text()
    start = text.index('SMALL_SIX_AXLE = """\\\n') + len('SMALL_SIX_AXLE = """\\\n')
    path = folder / "six_axle_small.yaml"
    path.write_text(text[start:text.index('"""', start)])
    return path


@pytest.mark.slow
@pytest.mark.parametrize("step", STEPS_AFTER_LOCK)
def test_reproduce_quick_killed_at_each_write_step_leaves_one_complete_output(tmp_path, step):
    design = _small_design(tmp_path)
    output = tmp_path / "out"
    base = ["reproduce", "--quick", "-q", "--design", f"six_axle={design}", "--design", f"six_axle_vs={design}",
            "--design", f"six_axle_tuned={design}", "--design", f"six_axle_tuned_direct={design}",
            "--no-inertia-band", "-o", str(output)]
    cache = tmp_path / "cache"
    assert _command(base, cache=cache).returncode == 0
    first = _generation(output)
    old_figures = set(read_manifest(output)["files"])
    killed = _command(base, kill_at=step, cache=cache)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    generation = _generation(output)
    assert (generation == first) == (WRITE_STEPS.index(step) < WRITE_STEPS.index("swapped"))
    config = json.loads((output / "config.json").read_text())
    assert read_results(output).runs and config  # report, results and config of one generation
    assert set(read_manifest(output)["files"]) == old_figures
    assert _command(base, cache=cache).returncode == 0
    assert _generation(output) not in (first, generation)
    assert _litter(output) == []
