"""Monte-Carlo studies: common random numbers, seeded draws, resume, bad input, Dask == serial.

References: the Wilson interval is held against SciPy's independent
implementation (``scipy.stats.binomtest(...).proportion_ci(method="wilson")``);
everything else is a property of the study (same draws for every controller,
same numbers however the study is chunked, resumed or distributed).
"""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from experiments.montecarlo import montecarlo, validate_study, work_folder_of
from experiments.montecarlo import runner
from experiments.montecarlo.analysis import comparisons, wilson_interval
from experiments.montecarlo.scenarios import build_objects, draw_scenario, scenario_cases
from experiments.results import read_results

STUDY = {
    "name": "tiny",
    "vehicle": {"kind": "quarter_car"},
    "controllers": [{"name": "passive", "params": {"c": 5000.0}}, {"name": "add"}, {"name": "pdd"}],
    "roads": {"count": 4, "seed": 7, "iso_class": {"distribution": "choice", "values": ["B", "C", "D"]},
              "speed": {"distribution": "uniform", "low": 8.0, "high": 20.0}},
    "variants": {"sprung_mass": {"distribution": "normal", "mean": 2250.0, "std": 150.0},
                 "tire_stiffness": {"distribution": "uniform", "low": 4.5e5, "high": 5.5e5},
                 "damper_bandwidth_hz": {"distribution": "lognormal", "median": 30.0, "sigma": 0.3}},
    "simulation": {"duration": 0.3},
    "chunk_size": 2,
}


def study(**changes):
    data = copy.deepcopy(STUDY)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    return validate_study(data)


def test_common_random_numbers_every_controller_sees_the_same_scenario():
    config = study()
    objects = build_objects(config)
    scenario = draw_scenario(config, 1)
    cases = scenario_cases(config, objects, scenario)
    assert len(cases) == 3
    t = cases[0].time()
    first = cases[0].road.wheel_displacements(cases[0].plant, t)
    for case in cases[1:]:
        assert case.road == cases[0].road and case.plant == cases[0].plant and case.damper == cases[0].damper
        np.testing.assert_array_equal(case.road.wheel_displacements(case.plant, t), first)
    assert cases[0].plant.sprung_mass == scenario.variants["sprung_mass"] != 2250.0
    assert cases[0].damper.bandwidth_hz == scenario.variants["damper_bandwidth_hz"]
    # the controllers keep the nominal vehicle they were built for
    assert all(case.controller.plant.sprung_mass == 2250.0 for case in cases)


def test_draws_are_seeded_and_independent_of_count_and_chunking():
    a, b = study(), study(roads={"count": 9}, chunk_size=4)
    assert [draw_scenario(a, i) for i in range(4)] == [draw_scenario(b, i) for i in range(4)]
    other = study(roads={"seed": 8})
    assert draw_scenario(other, 0) != draw_scenario(a, 0)
    speeds = [draw_scenario(b, i).speed for i in range(9)]
    assert all(8.0 <= s <= 20.0 for s in speeds) and len(set(speeds)) == 9


def test_bad_distributions_name_the_field():
    with pytest.raises(ValueError, match=r"variants\.sprung_mass\.normal\.std: Input should be greater than or equal to 0"):
        study(variants={"sprung_mass": {"distribution": "normal", "mean": 2250.0, "std": -1.0}})
    with pytest.raises(ValueError, match=r"roads\.iso_class.*unknown ISO 8608 class 'Z'"):
        study(roads={"iso_class": {"distribution": "choice", "values": ["C", "Z"]}})
    with pytest.raises(ValueError, match=r"variants\.wheelbase: unknown variant"):
        study(variants={"wheelbase": 3.0})
    with pytest.raises(ValueError, match=r"roads\.colour: unknown key"):
        study(roads={"colour": "red"})
    with pytest.raises(ValueError, match=r"variants\.tire_stiffness\.uniform: low \(2.0\) must be <= high"):
        study(variants={"tire_stiffness": {"distribution": "uniform", "low": 2.0, "high": 1.0}})
    # a draw that is not physical: the field and the scenario are named
    wide = study(variants={"sprung_mass": {"distribution": "normal", "mean": 100.0, "std": 1000.0}})
    with pytest.raises(ValueError, match=r"variants\.sprung_mass: scenario \d+ drew -"):
        for i in range(50):
            draw_scenario(wide, i)


def test_resume_after_a_crash_recomputes_only_the_missing_chunks(tmp_path, monkeypatch):
    config = study()
    reference = montecarlo(config, tmp_path / "reference", jit=False, progress=False).rows
    calls = []
    original = runner.run_chunk

    def crashing(study_json, chunk, **options):
        calls.append(chunk)
        if chunk == 1 and len(calls) == 2:
            raise KeyboardInterrupt("killed")
        return original(study_json, chunk, **options)

    monkeypatch.setattr(runner, "run_chunk", crashing)
    output = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        montecarlo(config, output, jit=False, progress=False)
    assert not output.exists() and (work_folder_of(output) / "chunk_00000.csv").exists()
    resumed = montecarlo(config, output, jit=False, progress=False)
    assert calls == [0, 1, 1]  # chunk 0 was kept, chunk 1 run again
    assert resumed.rows == reference
    assert not work_folder_of(output).exists()
    for name in ("cases.csv", "summary.csv", "comparisons.csv", "results.json", "report.md", "report.html",
                 "plots/rms_accel.png"):
        assert (output / name).is_file(), name
    assert (output / "cases.csv").read_bytes() == (tmp_path / "reference" / "cases.csv").read_bytes()
    results = read_results(output / "results.json")  # the run/sweep schema, one run per case
    assert len(results.runs) == 12 and results.runs[0].metrics["rms_accel"] == reference[0]["rms_accel"]


def test_a_different_study_refuses_the_partial_folder(tmp_path):
    output = tmp_path / "out"
    runner.WorkFolder(work_folder_of(output), study())
    with pytest.raises(ValueError, match="partial run of a different study"):
        montecarlo(study(roads={"seed": 99}), output, jit=False, progress=False)


def test_wilson_interval_matches_scipy():
    for wins, n in ((5, 10), (0, 20), (199, 200), (37, 50)):
        expected = scipy.stats.binomtest(wins, n).proportion_ci(method="wilson")
        low, high = wilson_interval(wins / n, n)
        assert low == pytest.approx(expected.low, abs=1e-12) and high == pytest.approx(expected.high, abs=1e-12)


def test_comparisons_are_paired_by_scenario():
    rows = [{"scenario": i, "controller": c, "rms_accel": v}
            for i, (a, b) in enumerate([(1.0, 2.0), (3.0, 2.5), (1.0, 1.0), (0.5, 4.0)])
            for c, v in (("a", a), ("b", b))]
    result = {(c.controller, c.other): c for c in comparisons(rows)}
    assert result["a", "b"].probability == pytest.approx((2 + 0.5) / 4)
    assert result["b", "a"].probability == pytest.approx(1.5 / 4)


@pytest.mark.slow
def test_resume_after_kill_of_the_command(tmp_path):
    """The command killed (SIGKILL) after its first chunk, then rerun: the same output as one clean run."""
    path = tmp_path / "study.yaml"
    import yaml

    data = copy.deepcopy(STUDY)
    data["roads"]["count"] = 8
    data["chunk_size"] = 1
    path.write_text(yaml.safe_dump(data))
    command = [sys.executable, "-m", "experiments", "montecarlo", str(path), "--no-jit", "-q"]
    output = tmp_path / "out"
    process = subprocess.Popen([*command, "-o", str(output)])
    partial = work_folder_of(output)
    deadline = time.monotonic() + 300
    while not (partial / "chunk_00001.csv").exists():
        assert process.poll() is None and time.monotonic() < deadline, "the study ended before it could be killed"
        time.sleep(0.02)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    kept = sorted(p.name for p in partial.glob("chunk_*.csv"))
    assert 2 <= len(kept) < 8 and not output.exists()
    subprocess.run([*command, "-o", str(output)], check=True)
    subprocess.run([*command, "-o", str(tmp_path / "clean")], check=True)
    assert (output / "cases.csv").read_bytes() == (tmp_path / "clean" / "cases.csv").read_bytes()


@pytest.mark.slow
def test_dask_local_cluster_gives_the_serial_numbers(tmp_path):
    pytest.importorskip("dask.distributed")
    config = study()
    serial = montecarlo(config, tmp_path / "serial", jit=False, progress=False)
    distributed = montecarlo(config, tmp_path / "dask", scheduler="local:2", jit=False, progress=False)
    assert distributed.rows == serial.rows
    assert Path(tmp_path / "dask" / "cases.csv").read_bytes() == Path(tmp_path / "serial" / "cases.csv").read_bytes()


def test_sensor_noise_is_drawn_per_scenario_and_shared_by_every_controller(tmp_path):
    noise = {"a_s": {"distribution": "uniform", "low": 0.05, "high": 0.2}, "v_def": 0.004}
    config = study(sensor_noise=noise)
    # a study without noise keeps its draws: the noise is drawn after everything else
    plain = draw_scenario(study(), 2)
    noisy = draw_scenario(config, 2)
    assert (noisy.iso_class, noisy.speed, noisy.road_seed, noisy.variants) == \
        (plain.iso_class, plain.speed, plain.road_seed, plain.variants)
    assert 0.05 <= noisy.noise["a_s"] <= 0.2 and noisy.noise["v_def"] == 0.004 and noisy.noise_seed is not None
    assert draw_scenario(config, 3).noise_seed != noisy.noise_seed
    cases = scenario_cases(config, build_objects(config), noisy)
    assert all(case.sensor_noise == cases[0].sensor_noise for case in cases)
    assert dict(cases[0].sensor_noise.std) == noisy.noise and cases[0].sensor_noise.seed == noisy.noise_seed
    rows = runner.run_chunk(config.model_dump_json(), 1)
    clean = runner.run_chunk(study().model_dump_json(), 1)
    by = lambda table: {(r["scenario"], r["controller"]): r for r in table}  # noqa: E731
    noisy_rows, clean_rows = by(rows), by(clean)
    assert noisy_rows[2, "passive"]["rms_accel"] == clean_rows[2, "passive"]["rms_accel"]  # reads no sensor
    assert noisy_rows[2, "add"]["rms_accel"] != clean_rows[2, "add"]["rms_accel"]
    assert noisy_rows[2, "add"]["noise_a_s"] == noisy.noise["a_s"]
    assert runner.rows_from_csv(runner.rows_to_csv(rows).decode()) == rows


def test_bad_sensor_noise_names_the_field():
    with pytest.raises(ValueError, match=r"sensor_noise\.jerk: unknown measured quantity"):
        study(sensor_noise={"jerk": 0.1})
    config = study(sensor_noise={"a_s": {"distribution": "normal", "mean": 0.0, "std": 1.0}})
    with pytest.raises(ValueError, match=r"sensor_noise\.a_s: scenario \d+ drew a standard deviation of -"):
        for i in range(20):
            draw_scenario(config, i)


def test_parquet_table_reads_back_as_the_csv_rows(monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")
    import io

    from experiments.montecarlo import outputs

    config = study(sensor_noise={"a_s": 0.1})
    rows = runner.run_chunk(config.model_dump_json(), 0)
    table = pq.read_table(io.BytesIO(outputs.parquet_table(rows)))
    assert table.column_names == list(rows[0])
    assert str(table.schema.field("controller").type) == "string"
    assert str(table.schema.field("noise_seed").type) == "int64"
    assert table.to_pylist() == rows == runner.rows_from_csv(runner.rows_to_csv(rows).decode())
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if it were not installed
    with pytest.raises(ValueError, match=r"parquet: writing cases.parquet needs pyarrow"):
        outputs.parquet_table(rows)


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[1] / "experiments" / "configs"
                                         / "montecarlo").glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_study_files_are_valid(path):
    """Every shipped study file validates, and its controllers have unique labels (the results' keys)."""
    from experiments.montecarlo.study import load_study

    config = load_study(path)
    assert config.roads.count >= 100  # a distribution, not a handful of roads
