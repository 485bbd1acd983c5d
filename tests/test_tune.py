"""Tuning studies (experiments.tune, in experiments.weightspace.tuner): space, objectives, failures, resume,
executors, the CLI.

Short simulations (0.5 s of a 5 cm bump at 2 kHz) keep a trial at about a
second; the numbers checked are properties of the study (counts, order,
feasibility, equality between runs), the metrics themselves are the sweep's
and the harness's, tested there.
"""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from experiments.weightspace.objectives import (Constraint, aggregate_metric, constraint_values,
                                                parse_constraints, parse_objectives)
from experiments.weightspace.search_space import parse_search_space
from experiments.weightspace.tuner import TrialRecord, best_trials, tune
from synthesis.design import load_design, shipped_design

WEIGHTS = shipped_design("quarter_car")
ROAD = {"kind": "bump", "name": "short_bump", "height": 0.05, "length": 2.0, "position": 0.5, "speed": 10.0}
HELD_OUT = {"kind": "bump", "name": "held_out_bump", "height": 0.03, "length": 1.0, "position": 0.4, "speed": 8.0}
SIMULATION = {"duration": 0.5, "dt": 5e-4, "controller_dt": 1e-3}
DCGAIN = "performance[u].weight.makeweight.dcgain"
SPACE = {"nominal_damping": {"log_uniform": [4000.0, 15000.0]}, DCGAIN: {"log_uniform": [1e-5, 1e-4]}}
OBJECTIVES = [{"metric": "rms_accel", "reference": "pdd"}]
REPO = Path(__file__).resolve().parents[1]


def small_study(**options):
    settings = dict(objectives=OBJECTIVES, roads=[ROAD], sim_options=SIMULATION, progress=False, n_trials=4,
                    batch_size=2, include_reference=["pdd"], validate_top=0,
                    sampler_options={"n_startup_trials": 2})
    settings.update(options)
    return tune(WEIGHTS, settings.pop("space", SPACE), **settings)


# ----------------------------------------------------------------------------- validation before any work
@pytest.mark.parametrize("space, message", [
    ({"nominal_dampingg": {"uniform": [1, 2]}}, "nominal_dampingg"),
    ({"nominal_damping": {"uniform": [5000, 3000]}}, r"space\['nominal_damping'\].uniform: needs low < high"),
    ({"nominal_damping": {"log_uniform": [0, 3000]}}, "bounds must be > 0"),
    ({"nominal_damping": {"normal": [0, 1]}}, "unknown form 'normal'"),
    ({"nominal_damping": [3000, 5000]}, "expected"),
    ({"performance[u].weight.makeweight.order": {"int": [1.5, 3]}}, "bounds must be integers"),
    # the base's crossover gain is 2.5e-4: a DC gain above it is not a valid makeweight
    ({DCGAIN: {"log_uniform": [1e-5, 1e-3]}}, r"space\['performance\[u\]\.weight\.makeweight\.dcgain'\]: the value "
                                             r"0\.001 makes the base weights invalid"),
    ({"performance[nope].weight.constant": {"uniform": [1, 2]}}, "nope"),
    ({"measurements": {"categorical": [[1, 2]]}}, "labelled"),
    ({"performance[u]": {"categorical": {"a": {"output": "u", "weight": {"constant": 1e-4}}}},
      DCGAIN: {"log_uniform": [1e-5, 1e-4]}}, "overlap"),
])
def test_bad_search_space_names_the_field(space, message):
    with pytest.raises(ValueError, match=message):
        parse_search_space(space, load_design(WEIGHTS))


def test_categorical_labels_stand_for_structural_choices():
    base = load_design(WEIGHTS)
    two = [{"output": "x_def", "noise": {"constant": 1e-3}}, {"output": "v_def", "noise": {"constant": 1e-2}}]
    (parameter,) = parse_search_space({"measurements": {"categorical": {"two": two, "three": two + [
        {"output": "v_s", "noise": {"constant": 1e-2}}]}}}, base)
    assert parameter.choices == ("two", "three")
    assert [m["output"] for m in parameter.value_of("three")] == ["x_def", "v_def", "v_s"]


@pytest.mark.parametrize("entries, message", [
    ([{"metric": "rms_acel"}], r"objectives\[0\]\.metric: unknown metric 'rms_acel'"),
    ([{"metric": "rms_accel", "reference": "PDD"}], r"objectives\[0\]\.reference: 'PDD' is not a reference"),
    ([{"metric": "rms_accel", "aggregate": "median"}], r"objectives\[0\]\.aggregate"),
    ([{"metric": "rms_accel", "weight": 2}], r"objectives\[0\]: unknown key"),
    ([], "non-empty"),
])
def test_bad_objectives_name_the_field(entries, message):
    with pytest.raises(ValueError, match=message):
        parse_objectives(entries, ["pdd"])


@pytest.mark.parametrize("entries, message", [
    ([{"metric": "max_travel", "reference": "pdd"}], r"constraints\[0\]\.max"),
    ([{"design": "poles", "max": 1}], r"constraints\[0\]\.design"),
    ([{"design": "gamma", "metric": "rms_accel", "max": 1}], "exactly one of"),
    ([{"design": "gamma", "aggregate": "max", "max": 1}], "metric constraints only"),
])
def test_bad_constraints_name_the_field(entries, message):
    with pytest.raises(ValueError, match=message):
        parse_constraints(entries, ["pdd"])


def test_best_causal_is_the_best_reference_per_road_and_metric():
    # hand-made numbers: on road r1 skyhook is best (2.0), on r2 pdd (3.0)
    references = {"pdd": {"r1": {"rms_accel": 4.0}, "r2": {"rms_accel": 3.0}},
                  "skyhook": {"r1": {"rms_accel": 2.0}, "r2": {"rms_accel": 6.0}}}
    metrics = {"r1": {"rms_accel": 3.0}, "r2": {"rms_accel": 2.4}}
    assert aggregate_metric("rms_accel", "best_causal", "mean", metrics, references) == pytest.approx((1.5 + 0.8) / 2)
    assert aggregate_metric("rms_accel", "best_causal", "max", metrics, references) == pytest.approx(1.5)
    assert aggregate_metric("rms_accel", "pdd", "mean", metrics, references) == pytest.approx((0.75 + 0.8) / 2)
    assert aggregate_metric("rms_accel", None, "max", metrics, references) == pytest.approx(3.0)
    row = {"metrics": metrics, "controller_fastest_pole": 2500.0, "gamma": None}
    limits = constraint_values([Constraint(max=1.0, metric="rms_accel", reference="pdd"),
                                Constraint(max=2000.0, design="controller_fastest_pole"),
                                Constraint(max=1.0, design="gamma")], row, references)
    assert limits[0] == pytest.approx(0.8 - 1.0) and limits[1] == pytest.approx(500.0) and limits[2] < 0


def test_pareto_set_keeps_feasible_non_dominated_trials():
    def record(number, objectives, feasible=True):
        return TrialRecord(number, "complete", {}, {}, objectives, (), feasible)

    trials = [record(0, (1.0, 2.0)), record(1, (2.0, 1.0)), record(2, (2.0, 2.0)), record(3, (0.5, 0.5), False),
              record(4, (1.0, 2.0))]
    assert [t.number for t in best_trials(trials, 2)] == [0, 1]  # 4 duplicates 0, 3 infeasible, 2 dominated
    assert [t.number for t in best_trials(trials, 1)] == [0]
    assert best_trials([record(0, (1.0,), False)], 1) == ()


# ----------------------------------------------------------------------------- studies
@pytest.fixture(scope="module")
def serial_study():
    return small_study()


def test_seeded_study_runs_and_finds_a_feasible_best(serial_study):
    assert len(serial_study.trials) == 4 and not serial_study.failed
    assert [t.number for t in serial_study.trials] == [0, 1, 2, 3]
    for t in serial_study.trials:
        low, high = SPACE["nominal_damping"]["log_uniform"]
        assert low <= t.values["nominal_damping"] <= high
        # objective = H-inf RMS / PDD RMS on the one road, recomputed from the stored metrics
        hinf = t.row["metrics"]["short_bump"]["rms_accel"]
        pdd = serial_study.references["pdd"]["short_bump"]["rms_accel"]
        assert t.objectives[0] == pytest.approx(hinf / pdd, rel=1e-12)
    (best,) = serial_study.best
    assert best.objectives[0] == min(t.objectives[0] for t in serial_study.trials)


def test_process_pool_gives_the_serial_trials(serial_study):
    from experiments.weightspace.evaluation import process_pool

    with process_pool(2) as executor:
        parallel = small_study(executor=executor)
    assert [t.params for t in parallel.trials] == [t.params for t in serial_study.trials]
    assert [t.objectives for t in parallel.trials] == [t.objectives for t in serial_study.trials]


@pytest.mark.slow
def test_dask_client_gives_the_serial_trials(serial_study):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        with distributed.Client(cluster) as client:
            clustered = small_study(executor=client)
    finally:
        cluster.close()
    assert [t.params for t in clustered.trials] == [t.params for t in serial_study.trials]
    assert [t.objectives for t in clustered.trials] == [t.objectives for t in serial_study.trials]


def test_failed_synthesis_is_a_failed_trial_and_the_study_goes_on():
    # solver.gamma 0.01 is below gamma_opt (~0.2 for these weights, tests/test_sweep.py): InfeasibleError
    result = small_study(space={"solver": {"categorical": {"impossible": {"gamma": 0.01},
                                                           "default": {"backoff": 0.05}}}},
                         n_trials=6, batch_size=2, sampler="random", sampler_options={})
    assert len(result.trials) == 6
    assert result.failed and result.complete  # seed 0 draws both choices
    for t in result.failed:
        assert t.stage == "synthesis" and "Infeasible" in t.error
    for t in result.complete:
        assert t.params["solver"] == "default" and t.feasible


def test_constraint_violation_is_infeasible_not_penalized():
    # a bound no design meets: every trial completes, none is feasible, no best design
    result = small_study(constraints=[{"metric": "rms_accel", "reference": "pdd", "max": 1e-6}], n_trials=2)
    assert len(result.complete) == 2 and not any(t.feasible for t in result.trials)
    assert result.best == ()


def test_resume_requeues_interrupted_trials_and_reaches_the_budget(tmp_path):
    import optuna

    storage = tmp_path / "study.db"
    first = small_study(storage=storage, n_trials=2)
    assert len(first.trials) == 2
    # a killed run leaves a trial RUNNING (asked, never told)
    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{storage}")
    orphan = study.ask({"nominal_damping": optuna.distributions.FloatDistribution(4000.0, 15000.0, log=True),
                        DCGAIN: optuna.distributions.FloatDistribution(1e-5, 1e-4, log=True)})
    resumed = small_study(storage=storage, n_trials=4, resume=True)
    assert len(resumed.trials) == 4  # the interrupted trial does not count
    assert [t.number for t in resumed.trials][:2] == [0, 1]
    assert any(t.params == orphan.params for t in resumed.trials[2:])  # its point was evaluated again
    with pytest.raises(ValueError, match="already holds study"):
        small_study(storage=storage, n_trials=4)
    with pytest.raises(ValueError, match="other settings"):
        small_study(storage=storage, n_trials=4, resume=True, seed=5)


# ----------------------------------------------------------------------------- the command line
def write_tune_file(folder: Path, **overrides) -> Path:
    data = {"weights": str(WEIGHTS), "space": SPACE, "objectives": OBJECTIVES,
            "constraints": [{"design": "controller_fastest_pole", "max": 1e5}],
            "roads": [ROAD], "validation_roads": [HELD_OUT], "references": ["passive", "pdd"],
            "simulation": SIMULATION, "sampler": "tpe", "sampler_options": {"n_startup_trials": 2},
            "batch_size": 2, "budget": {"trials": 3}, "validate_top": 1}
    data.update(overrides)
    path = folder / "tune.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_cli_writes_best_weights_trials_results_plots_and_report(tmp_path, capsys):
    from experiments.cli import main
    from experiments.results import read_results
    from synthesis.design import synthesize

    path = write_tune_file(tmp_path)
    out = tmp_path / "out"
    assert main(["tune", str(path), "-o", str(out), "-q"]) == 0
    names = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"study.db", "best/tune.yaml", "trials.csv", "results.json", "report.md", "report.html",
            "figures/history.png"} <= names
    assert not [n for n in names if (n.startswith(".") or "/." in n)
                and n != ".semiactive-manifest.json"]  # no staging litter (the manifest is the output's own)
    best = load_design(out / "best" / "tune.yaml")  # loads as it is
    assert synthesize(best).result.certificate.certified
    text = (out / "best" / "tune.yaml").read_text()
    assert text.startswith("# Tuned by `semiactive tune") and "held_out_bump [validation]" in text
    results = read_results(out / "results.json")
    roads = {(run.controller, run.road) for run in results.runs}
    assert ("pdd", "held_out_bump") in roads and ("Hinf (base weights)", "held_out_bump") in roads
    assert sum(1 for line in (out / "trials.csv").read_text().splitlines()[1:]) == 3
    report = (out / "report.md").read_text()
    assert "held_out_bump (held out)" in report and "short_bump (tuning)" in report
    # a second run without --resume or --force refuses to touch the study
    assert main(["tune", str(path), "-o", str(out), "-q"]) == 2
    assert "pass --resume" in capsys.readouterr().err
    # --resume with a larger budget continues the study
    assert main(["tune", str(path), "-o", str(out), "-q", "--resume", "--trials", "4"]) == 0
    assert sum(1 for line in (out / "trials.csv").read_text().splitlines()[1:]) == 4


@pytest.mark.parametrize("overrides, message", [
    ({"budget": {"trials": 0}}, r"budget\.trials"),
    ({"spaces": {}}, r"spaces: unknown key \(did you mean 'space'\?\)"),
    ({"objectives": [{"metric": "rms_accel", "reference": "PDD"}]}, r"objectives\[0\]\.reference"),
    ({"space": {"nominal_damping": {"uniform": [1, 0]}}}, r"space\['nominal_damping'\]"),
    ({"weights": "no_such_design"}, "weights file not found"),
    ({"sampler": "cmaes", "objectives": [{"metric": "rms_accel"}, {"metric": "max_travel"}]}, "cmaes optimizes one"),
])
def test_cli_bad_tune_file_writes_nothing(tmp_path, capsys, overrides, message):
    from experiments.cli import main

    path = write_tune_file(tmp_path, **overrides)
    out = tmp_path / "out"
    assert main(["tune", str(path), "-o", str(out), "-q"]) == 2
    assert re_search(message, capsys.readouterr().err)
    assert not out.exists() or not any(out.iterdir())


def re_search(pattern: str, text: str) -> bool:
    import re

    return re.search(pattern, text) is not None


def _finished(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db) as connection:
            return connection.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow  # ~20 s in subprocesses; test_resume_requeues_interrupted_trials_... covers resume by default
def test_sigkill_then_resume_ends_with_the_budget(tmp_path):
    path = write_tune_file(tmp_path, budget={"trials": 6}, validate_top=0)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    command = [sys.executable, "-m", "experiments", "tune", str(path), "-o", str(out), "-q", "--no-plots"]
    process = subprocess.Popen(command, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _finished(out / "study.db") < 2 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, process.stderr.read().decode()[-2000:]
    process.send_signal(signal.SIGKILL)
    process.wait()
    killed_at = _finished(out / "study.db")
    assert 2 <= killed_at < 6
    done = subprocess.run(command + ["--resume"], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = (out / "trials.csv").read_text().splitlines()[1:]
    assert len(lines) == 6 and all(",complete," in line for line in lines)
    assert math.isfinite(float(lines[-1].split(",")[5]))


def test_controller_scheme_is_a_search_parameter():
    result = small_study(space={**SPACE, "controller.scheme": {"categorical": ["model_following", "direct"]}},
                         n_trials=4, sampler="random", sampler_options={}, seed=3)
    schemes = {t.values["controller.scheme"] for t in result.trials}
    assert schemes <= {"model_following", "direct"}
    spec = result.best_spec(result.trials[0])  # the weights file has no controller field
    assert "controller" not in spec.model_dump()
    with pytest.raises(ValueError, match=r"space\['controller.scheme'\]: the value 'clipped' is not a valid hinf"):
        small_study(space={"controller.scheme": {"categorical": ["clipped"]}})


@pytest.mark.parametrize("path", sorted((REPO / "experiments" / "configs" / "tune").glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_shipped_tune_files_are_valid(path):
    from experiments.commands.tune import load_tune
    from experiments.weightspace.objectives import BEST_CAUSAL

    config, _ = load_tune(path)
    base = load_design(config.weights)
    parameters = parse_search_space(config.space, base)
    labels = [entry if isinstance(entry, str) else entry.label or entry.name for entry in config.references]
    objectives = parse_objectives(config.objectives, labels)
    parse_constraints(config.constraints, labels)
    # issue 14: comfort is tuned against the best causal law (an objective may also target the paper's
    # own comparison, e.g. the 6-axle refinements' worst pitch, absorbed power, travel against PDD, issue 8)
    assert all(o.reference == BEST_CAUSAL for o in objectives if o.metric == "rms_accel")
    assert all(o.reference in (BEST_CAUSAL, "PDD") for o in objectives)
    assert parameters and config.validation_roads  # held-out roads are declared
    tuning = {road.name for road in config.roads}
    assert not tuning & {road.name for road in config.validation_roads}
    # and no held-out road is a tuning road under another name (same class, speed and seed)
    def key(road):
        return tuple(getattr(road, field, None) for field in ("kind", "road_class", "speed", "seed"))

    assert not {key(road) for road in config.roads} & {key(road) for road in config.validation_roads}


def test_shipped_six_axle_direct_design_is_its_studys_trial():
    # issue 8: synthesis/designs/six_axle_tuned_direct.yaml is trial 5 of six_axle_direct_refine.yaml
    # (its record); schema and provenance only -- synthesizing the 6-axle K takes minutes (semiactive
    # run experiments/configs/six_axle_tuned_direct.yaml measures it against PDD on every road)
    from experiments.commands.tune import load_tune
    from experiments.reproduce import TUNED_DESIGNS, shipped_tuned_designs

    path = shipped_design("six_axle_tuned_direct")
    spec = load_design(path)
    config, _ = load_tune(REPO / "experiments" / "configs" / "tune" / "six_axle_direct_refine.yaml")
    assert load_design(config.weights).plant == spec.plant and spec.structure == "mirror"
    assert {m.output for m in spec.measurements} == {"x_def", "v_def", "v_s"}
    # the route it was tuned with (the default route gives another K at the same gamma)
    assert (spec.solver["min_gamma"], spec.solver["feedthrough"]) == ("auto", "free")
    assert "trial 5 of 8 finished" in path.read_text()
    assert TUNED_DESIGNS["Hinf_direct_tuned_six_axle"] == ("six_axle", "six_axle_tuned_direct", "direct")
    assert shipped_tuned_designs()["Hinf_direct_tuned_six_axle"] == path
    # reproduce's 6-axle ISO C coherent road is one of the study's held-out roads, not a tuning road
    reproduce_road = ("iso8608", "C", 20.0, 2)
    held_out = {(r.kind, r.road_class, r.speed, r.seed) for r in config.validation_roads if r.kind == "iso8608"}
    assert reproduce_road in held_out


def test_bad_validation_roads_name_the_field():
    with pytest.raises(ValueError, match=r"^validation_roads\[0\]"):
        small_study(validation_roads=[{"kind": "bump", "height": -1.0}])
