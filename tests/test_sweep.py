"""Weights sweeps (experiments.sweep, in experiments.weightspace.sweeper): points, order, executors, failures, validation, the CLI.

Reference values here are not published numbers: each sweep row is checked
against an independent path to the same number -- the weights file edited by
hand (``yaml.safe_load`` + item assignment, not the sweep's path walker),
synthesized with :func:`synthesis.synthesize`, simulated with
:func:`controllers.build` + :func:`experiments.harness.simulate` and measured
with :func:`experiments.metrics.ride_metrics` -- and serial runs are held
against executor runs.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import pickle
import re

import numpy as np
import pytest

from experiments.output_folder import MANIFEST_FILENAME
import yaml

import controllers
from experiments.harness import SimulationCase, simulate
from experiments.metrics import ride_metrics
from experiments.weightspace.evaluation import process_pool
from experiments.weightspace.sweeper import sweep
from experiments.weightspace.space import parse_path, sweep_points
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump
from synthesis.checks import SynthesisError
from synthesis.design import design_from_dict, shipped_design, synthesize

WEIGHTS = shipped_design("quarter_car")
#: A short bump: 0.5 s at 5 kHz keeps a point at ~0.5 s (synthesis) + ~0.1 s (simulation). (2 kHz was
#: too coarse once gamma_opt came from the Riccati iteration: at the exact optimum the point
#: dcgain 2e-4 / 3000 N s/m, coupling-limited, has a controller pole at ~880 rad/s.)
ROAD = {"kind": "bump", "name": "short_bump", "height": 0.05, "length": 2.0, "position": 0.5, "speed": 10.0}
SIMULATION = {"duration": 0.5, "dt": 2e-4, "controller_dt": 1e-3}
DCGAIN = "performance[u].weight.makeweight.dcgain"
GRID = {DCGAIN: [5e-5, 2e-4], "nominal_damping": [3000.0, 5000.0]}
TIMING_FIELDS = ("synthesis_time", "simulation_time")


def run_grid(**options):
    return sweep(WEIGHTS, GRID, roads=[ROAD], sim_options=SIMULATION, progress=False, **options)


def comparable(result):
    """Records without the wall times (which differ between runs)."""
    return [{key: value for key, value in record.items() if key not in TIMING_FIELDS}
            for record in result.to_records()]


@pytest.fixture(scope="module")
def serial_grid():
    return run_grid()


def test_grid_rows_in_point_order(serial_grid):
    expected = [{DCGAIN: 5e-5, "nominal_damping": 3000.0}, {DCGAIN: 5e-5, "nominal_damping": 5000.0},
                {DCGAIN: 2e-4, "nominal_damping": 3000.0}, {DCGAIN: 2e-4, "nominal_damping": 5000.0}]
    assert [row.index for row in serial_grid.rows] == [0, 1, 2, 3]
    assert [dict(row.parameters) for row in serial_grid.rows] == expected
    assert serial_grid.parameters == (DCGAIN, "nominal_damping")
    assert serial_grid.roads == ("short_bump",)
    for row in serial_grid.rows:
        assert row.ok, row.error_message
        assert row.certified
        # HinfResult's guarantee: certified_norm <= gamma (1 + tol), tol = 1e-3 by default; gamma_opt <= gamma.
        assert row.certified_norm <= row.gamma * (1 + 1e-3)
        assert row.gamma_opt <= row.gamma
        assert set(row.metrics) == {"short_bump"}
        assert row.metric("rms_accel") > 0
    # The swept fields really change the design: distinct gammas at distinct force weights.
    assert len({row.gamma for row in serial_grid.rows}) == 4
    assert [ref.label for ref in serial_grid.references] == ["passive", "add", "pdd"]


def test_point_matches_a_hand_edited_weights_file(serial_grid):
    # Independent path: edit the YAML document by hand (entry 3 is the force weight u).
    document = yaml.safe_load(WEIGHTS.read_text(encoding="utf-8"))
    assert document["performance"][3]["output"] == "u"
    document["performance"][3]["weight"]["makeweight"]["dcgain"] = 2e-4
    document["nominal_damping"] = 3000.0
    design = synthesize(design_from_dict(document))
    row = serial_grid.rows[2]
    assert row.gamma == pytest.approx(design.gamma, rel=1e-9)
    plant = design.generalized_plant.plant
    damper = SemiActiveDamper(2000.0, 40000.0)
    road = CosineBump(height=0.05, length=2.0, position=0.5, speed=10.0, name="short_bump")
    controller = controllers.build("hinf", {"design": design}, plant, damper)
    result = simulate([SimulationCase(plant, damper, controller, road, **SIMULATION)])[0]
    expected = ride_metrics(result)
    for name, value in expected.items():
        assert row.metric(name) == pytest.approx(value, rel=1e-9, abs=1e-12), name
    # The reference rows are plain runs of the registry laws on the same road.
    passive = controllers.build("passive", {}, plant, damper)
    reference = ride_metrics(simulate([SimulationCase(plant, damper, passive, road, **SIMULATION)])[0])
    assert serial_grid.references[0].metric("rms_accel") == pytest.approx(reference["rms_accel"], rel=1e-12)


def test_thread_pool_gives_the_serial_rows(serial_grid):
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as executor:
        threaded = run_grid(executor=executor)
    assert comparable(threaded) == comparable(serial_grid)


@pytest.mark.slow  # ~9 s of process start-up; the thread-pool and Dask executors are checked by default
def test_process_pool_gives_the_serial_rows(serial_grid):
    with process_pool(max_workers=2) as executor:  # forkserver; plain fork of this process can hang
        parallel = run_grid(executor=executor)
    assert comparable(parallel) == comparable(serial_grid)


@pytest.mark.slow  # each spawned worker re-imports everything (~5 s here)
def test_spawned_process_pool_gives_the_serial_rows(serial_grid):
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context) as executor:
        parallel = sweep(WEIGHTS, {DCGAIN: [5e-5], "nominal_damping": [3000.0, 5000.0]}, roads=[ROAD],
                         sim_options=SIMULATION, progress=False, executor=executor)
    assert comparable(parallel) == comparable(serial_grid)[:2] + comparable(serial_grid)[4:]


def test_dask_client_executor_gives_the_serial_rows(serial_grid):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    try:
        with distributed.Client(cluster) as client:
            result = run_grid(executor=client.get_executor())
            # A Client itself is accepted too (its get_executor() is used).
            single = sweep(WEIGHTS, {DCGAIN: [5e-5], "nominal_damping": [3000.0]}, roads=[ROAD],
                           sim_options=SIMULATION, progress=False, include_reference=None, executor=client)
    finally:
        cluster.close()
    assert comparable(result) == comparable(serial_grid)
    assert comparable(single) == comparable(serial_grid)[:1]


def test_failed_point_is_recorded_and_the_others_succeed():
    # solver.gamma = 0.01 is far below the achievable level (gamma_opt ~ 0.207 for these weights,
    # see test_grid_rows_in_point_order's gamma_opt); backoff 0 gives the gamma-optimal K whose
    # fastest pole (~8e4 rad/s) the 2 kHz simulation step cannot integrate.
    result = sweep(WEIGHTS, {"solver": [{"gamma": 0.01}, {"backoff": 0.05}, {"backoff": 0.0}]}, roads=[ROAD],
                   sim_options=SIMULATION, progress=False, include_reference=None)
    infeasible, good, too_fast = result.rows
    assert infeasible.status == "failed" and infeasible.stage == "synthesis"
    import synthesis.checks

    assert issubclass(getattr(synthesis.checks, infeasible.error_type), SynthesisError)
    assert infeasible.error_message and infeasible.gamma is None and not infeasible.certified
    assert dict(infeasible.metrics) == {}
    assert good.ok and good.certified and good.metric("rms_accel") > 0
    assert too_fast.status == "failed" and too_fast.stage == "simulation"
    assert too_fast.error_type == "ValueError" and "dt=" in too_fast.error_message
    assert too_fast.certified and too_fast.gamma == pytest.approx(too_fast.gamma_opt)  # synthesis did succeed
    assert result.failed == (infeasible, too_fast) and result.succeeded == (good,)
    assert result.pareto_front() == (good,)
    records = result.to_records()
    assert records[0]["error_type"] == infeasible.error_type and records[0]["short_bump/rms_accel"] is None


def test_unknown_parameter_path_names_it_and_the_valid_fields():
    with pytest.raises(ValueError, match=r"'performance\[0\]\.weight\.absorbed_power\.gian'.*valid there: gain"):
        sweep(WEIGHTS, {"performance[0].weight.absorbed_power.gian": [1.0]}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"'nominal_dampin'.*valid there: name, description, plant, "
                                         r"nominal_damping"):
        sweep(WEIGHTS, {"nominal_dampin": [1.0]}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"performance has no entry named 'w'.*a_s, x_def, tire_force, u"):
        sweep(WEIGHTS, {"performance[w].weight": [1.0]}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"performance has 4 entries \(valid positions 0..3\), got \[7\]"):
        sweep(WEIGHTS, {"performance[7].weight": [1.0]}, roads=[ROAD], progress=False)
    # The weight of entry 1 is a constant: it has no makeweight to sweep.
    with pytest.raises(ValueError, match=r"performance\[1\]\.weight\.makeweight is not set.*constant"):
        sweep(WEIGHTS, {"performance[1].weight.makeweight.dcgain": [1.0]}, roads=[ROAD], progress=False)


def test_every_point_is_validated_before_any_work(monkeypatch):
    import synthesis.design

    def forbidden(*args, **kwargs):
        raise AssertionError("synthesize must not run when a point is invalid")

    monkeypatch.setattr(synthesis.design, "synthesize", forbidden)
    # The second value makes makeweight's dcgain negative: point 1 is invalid.
    with pytest.raises(ValueError, match=r"sweep point 1 .*dcgain=-1.0.*performance\[3\]\.weight"):
        sweep(WEIGHTS, {DCGAIN: [1e-4, -1.0]}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"sweep point 0 .*nominal_damping"):
        sweep(WEIGHTS, {"nominal_damping": [-5.0]}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"synth_options: unknown option\(s\) \['bakoff'\]"):
        sweep(WEIGHTS, GRID, roads=[ROAD], progress=False, synth_options={"bakoff": 0.1})
    with pytest.raises(ValueError, match=r"sim_options\.dt"):
        sweep(WEIGHTS, GRID, roads=[ROAD], progress=False, sim_options={"dt": -1.0})
    with pytest.raises(ValueError, match=r"sim_options.*jit applies to engine 'casadi' only"):
        sweep(WEIGHTS, GRID, roads=[ROAD], progress=False, sim_options={"jit": True, "engine": "numpy"})
    with pytest.raises(ValueError, match=r"roads\[0\]\.hieght: unknown key"):
        sweep(WEIGHTS, GRID, roads=[{**ROAD, "hieght": 1.0}], progress=False)
    with pytest.raises(ValueError, match=r"hinf_options: unknown option\(s\) \['shceme'\]"):
        sweep(WEIGHTS, GRID, roads=[ROAD], progress=False, hinf_options={"shceme": "direct"})
    with pytest.raises(ValueError, match=r"n_samples applies to mode 'random' only"):
        sweep(WEIGHTS, GRID, roads=[ROAD], progress=False, n_samples=3)
    with pytest.raises(ValueError, match=r"unknown form 'log_uniform' for mode 'grid'"):
        sweep(WEIGHTS, {DCGAIN: {"log_uniform": [1e-5, 1e-3]}}, roads=[ROAD], progress=False)
    with pytest.raises(ValueError, match=r"'performance\[3\]\.weight' and '.*dcgain' overlap"):
        sweep(WEIGHTS, {"performance[3].weight": [{"constant": 1.0}], DCGAIN: [1e-4]}, roads=[ROAD],
              progress=False)


def test_random_points_are_reproducible_by_seed():
    parameters = {DCGAIN: {"log_uniform": [3e-5, 3e-4]}, "nominal_damping": {"uniform": [3000.0, 6000.0]},
                  "solver.backoff": {"choice": [0.05, 0.1]}}
    _, first = sweep_points(parameters, "random", n_samples=5, seed=7)
    _, again = sweep_points(parameters, "random", n_samples=5, seed=7)
    _, other = sweep_points(parameters, "random", n_samples=5, seed=8)
    assert first == again and first != other
    for point in first:
        assert 3e-5 <= point[DCGAIN] < 3e-4 and 3000.0 <= point["nominal_damping"] < 6000.0
        assert point["solver.backoff"] in (0.05, 0.1)
    # Independent draw with the documented recipe: one default_rng(seed), point by point, parameters in order.
    rng = np.random.default_rng(7)
    for point in first:
        assert point[DCGAIN] == float(np.exp(rng.uniform(np.log(3e-5), np.log(3e-4))))
        assert point["nominal_damping"] == float(rng.uniform(3000.0, 6000.0))
        assert point["solver.backoff"] == (0.05, 0.1)[int(rng.integers(2))]
    result = sweep(WEIGHTS, parameters, roads=[ROAD], mode="random", n_samples=2, seed=7, progress=False,
                   sim_options=SIMULATION, include_reference=None)
    assert [dict(row.parameters) for row in result.rows] == list(first[:2])
    assert result.mode == "random" and result.seed == 7


def test_paths_and_values_parse():
    assert parse_path("performance[u].weight.makeweight.crossover[1]").parts == (
        "performance", ("select", "u"), "weight", "makeweight", "crossover", 1)
    with pytest.raises(ValueError, match="malformed segment"):
        parse_path("performance..weight")
    _, points = sweep_points({"a": {"geomspace": [1.0, 100.0, 3]}, "b": [1, 2]})
    assert [tuple(p.values()) for p in points] == [(1.0, 1), (1.0, 2), (10.0, 1), (10.0, 2), (100.0, 1), (100.0, 2)]


def test_csv_round_trip_and_pareto(serial_grid, tmp_path):
    import csv

    path = tmp_path / "sweep.csv"
    text = serial_grid.to_csv(path)
    assert path.read_text(encoding="utf-8") == text
    rows = list(csv.DictReader(text.splitlines()))
    assert [r["kind"] for r in rows] == ["point"] * 4 + ["reference"] * 3
    assert [float(r["gamma"]) for r in rows[:4]] == [row.gamma for row in serial_grid.rows]  # repr: exact
    assert float(rows[4]["short_bump/rms_accel"]) == serial_grid.references[0].metric("rms_accel")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind
    # Pareto front by brute force over the definition.
    objectives = ("rms_accel", "max_travel")
    values = {row.index: tuple(row.metric(name) for name in objectives) for row in serial_grid.rows}
    expected = [i for i, v in values.items()
                if not any(all(o <= x for o, x in zip(w, v)) and w != v for w in values.values())]
    assert [row.index for row in serial_grid.pareto_front(objectives)] == expected
    with pytest.raises(ValueError, match="unknown metric"):
        serial_grid.pareto_front(("comfort",))
    assert pickle.loads(pickle.dumps(serial_grid)).rows == serial_grid.rows


# ----------------------------------------------------------------------------- the command line
def write_sweep_file(folder, **overrides):
    """A tiny sweep next to a copy of the shipped weights (referenced relative to the sweep file)."""
    (folder / "weights").mkdir(exist_ok=True)
    (folder / "weights" / "qc.yaml").write_text(WEIGHTS.read_text(encoding="utf-8"), encoding="utf-8")
    document = {"name": "tiny", "weights": "weights/qc.yaml", "roads": [ROAD],
                "parameters": {"nominal_damping": [3000.0, 5000.0]}, "simulation": dict(SIMULATION),
                "references": ["passive", {"name": "pdd", "label": "PDD"}]}
    document.update(overrides)
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return path


def test_cli_writes_csv_results_and_plot(tmp_path, capsys):
    import csv

    from experiments.cli import main
    from experiments.results import read_results

    path = write_sweep_file(tmp_path)
    output = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(output), "-q"]) == 0
    assert sorted(p.name for p in output.iterdir() if p.name != MANIFEST_FILENAME) == [
        "pareto.png", "report.html", "report.md", "results.json", "sweep.csv"]
    rows = list(csv.DictReader((output / "sweep.csv").read_text(encoding="utf-8").splitlines()))
    assert [(r["kind"], r["label"]) for r in rows] == [("point", "point_0"), ("point", "point_1"),
                                                       ("reference", "passive"), ("reference", "PDD")]
    assert [float(r["nominal_damping"]) for r in rows[:2]] == [3000.0, 5000.0]
    assert all(r["status"] == "ok" and float(r["short_bump/rms_accel"]) > 0 for r in rows)
    assert (output / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    results = read_results(output)
    assert results.experiment == "tiny"
    point = results.select(controller="point_1")[0]
    assert point.parameters["nominal_damping"] == 5000.0 and point.parameters["certified"] is True
    assert point.metrics["rms_accel"] == float(rows[1]["short_bump/rms_accel"])
    assert results.metric("quarter_car", "PDD", "short_bump", "rms_accel") == float(rows[3]["short_bump/rms_accel"])
    # the report (experiments.sweep_report): bottom line, the plot, the points divided by passive
    report = (output / "report.md").read_text(encoding="utf-8")
    passive = float(rows[2]["short_bump/rms_accel"])
    best = min(rows[:2], key=lambda r: float(r["short_bump/rms_accel"]))
    assert f"{float(best['short_bump/rms_accel']) / passive:.2f}× passive" in report
    assert "![Comfort against road holding" in report and "✔ **2 of 2 succeeded**" in report
    assert f"{float(rows[3]['short_bump/rms_accel']) / passive:.3f}×" in report  # PDD ÷ passive
    page = (output / "report.html").read_text(encoding="utf-8")
    assert page.count('src="data:image/png;base64,') == 1


@pytest.mark.parametrize("overrides, message", [
    ({"parameter": {"nominal_damping": [1.0]}}, r"parameter: unknown key \(did you mean 'parameters'\?\)"),
    ({"parameters": {"performance[0].weight.constant": [1.0]}},
     r"performance\[0\]\.weight.*exactly one"),
    ({"parameters": {"nominal_dampng": [1.0]}}, r"'nominal_dampng'.*valid there: name, description"),
    ({"parameters": {"nominal_damping": [-1.0]}}, r"sweep point 0 .*nominal_damping"),
    ({"weights": "missing.yaml"}, r"weights: weights file not found"),
    ({"roads": [{**ROAD, "speed": -1.0}]}, r"roads\[0\]\.speed: Input should be greater than 0"),
    ({"simulation": {"duration": 0.5, "dt": 3e-4}}, r"simulation: .*whole multiple of dt"),
    ({"mode": "random"}, r"n_samples: required with mode 'random'"),
    ({"references": ["passive", "nope"]}, r"references\[1\].*unknown controller 'nope'"),
    ({"synthesis": {"bakoff": 0.1}}, r"synthesis: unknown option\(s\) \['bakoff'\]"),
    ({"controller": {"scheme": "sideways"}}, r"controller: scheme must be one of model_following, direct"),
    ({"controller": {"discretize": "euler"}}, r"controller: .*discretize"),
])
def test_cli_bad_sweep_writes_nothing(tmp_path, capsys, overrides, message):
    from experiments.cli import main

    path = write_sweep_file(tmp_path, **overrides)
    output = tmp_path / "out"
    status = main(["sweep", str(path), "-o", str(output), "-q"])
    error = capsys.readouterr().err
    assert status == 2, error
    assert re.search(message, error), error
    assert not output.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.yaml", "weights"]  # no stray temporaries


def test_cli_bad_sweep_leaves_an_existing_folder_alone(tmp_path, capsys):
    from experiments.cli import main

    output = tmp_path / "out"
    output.mkdir()
    (output / "sweep.csv").write_text("old", encoding="utf-8")
    path = write_sweep_file(tmp_path, parameters={"nominal_damping": [-1.0]})
    assert main(["sweep", str(path), "-o", str(output), "-q"]) == 2
    assert sorted(p.name for p in output.iterdir() if p.name != MANIFEST_FILENAME) == ["sweep.csv"]
    assert (output / "sweep.csv").read_text(encoding="utf-8") == "old"


def test_shipped_sweep_is_a_valid_two_parameter_grid():
    from pathlib import Path

    from experiments.commands.sweep import load_sweep
    from experiments.weightspace.evaluation import point_specs
    from synthesis.design import load_design

    path = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "sweeps" / "quarter_car.yaml"
    config = load_sweep(path)
    assert config.mode == "grid" and len(config.parameters) == 2
    paths, points = sweep_points(config.parameters, config.mode)
    specs = point_specs(load_design(config.weights), points, paths)
    assert len(specs) == 9 and len({spec.model_dump_json() for spec in specs}) == 9


def test_explicit_vehicle_keeps_the_design_model_as_p_m():
    from controllers.hinf import HinfModelFollowing, record_from_design
    from plants import QuarterCar
    from synthesis.design import load_design

    vehicle = {"kind": "quarter_car", "name": "heavy", "sprung_mass": 2600.0,
               "damper": {"c_min": 2000.0, "c_max": 40000.0}}
    c_nom = load_design(WEIGHTS).nominal_damping  # the file's value: the point is the shipped design
    result = sweep(WEIGHTS, {"nominal_damping": [c_nom]}, roads=[ROAD], vehicle=vehicle, sim_options=SIMULATION,
                   progress=False, include_reference=["passive"])
    row = result.rows[0]
    assert row.ok and result.vehicle == "heavy"
    design = synthesize(WEIGHTS)
    heavy = dataclasses.replace(QuarterCar.paper(), sprung_mass=2600.0, name="heavy")
    damper = SemiActiveDamper(2000.0, 40000.0, name="heavy_damper")
    road = CosineBump(height=0.05, length=2.0, position=0.5, speed=10.0, name="short_bump")

    def rms_accel(controller):
        return ride_metrics(simulate([SimulationCase(heavy, damper, controller, road, **SIMULATION)])[0])["rms_accel"]

    record = record_from_design(design)
    nominal = rms_accel(HinfModelFollowing(heavy, damper, record, model_plant=design.generalized_plant.plant))
    assert row.metric("rms_accel") == pytest.approx(nominal, rel=1e-9)
    # P_m from the heavy car instead (the registry's default) is a different controller: the test can fail.
    assert abs(rms_accel(HinfModelFollowing(heavy, damper, record)) - nominal) > 1e-6 * nominal
    passive = rms_accel(controllers.build("passive", {}, heavy, damper))
    assert result.references[0].metric("rms_accel") == pytest.approx(passive, rel=1e-12)


def test_sweep_is_reachable_as_experiments_sweep():
    # issue 5 names the API experiments.sweep(...)
    import experiments
    from experiments.weightspace.sweeper import sweep as sweep_function
    assert experiments.sweep is sweep_function


def test_jit_simulation_gives_the_interpreted_metrics():
    """``simulation.jit`` compiles the loop to C (once per structure): same metrics as CasADi's VM.

    Reference: the interpreted CasADi run of the same point (the harness's own tests hold the
    compiled and interpreted paths to rounding).
    """
    grid = {"nominal_damping": [5000.0]}
    plain = sweep(WEIGHTS, grid, roads=[ROAD], sim_options=SIMULATION, progress=False, include_reference=None)
    compiled = sweep(WEIGHTS, grid, roads=[ROAD], sim_options={**SIMULATION, "jit": True}, progress=False,
                     include_reference=None)
    expected = plain.rows[0].metrics[ROAD["name"]]
    got = compiled.rows[0].metrics[ROAD["name"]]
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
