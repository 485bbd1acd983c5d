"""Experiment YAML schema: valid files load, every kind of mistake names its field."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

import controllers
from experiments.config import (
    ExperimentConfig,
    build_experiment,
    load_experiment,
    registered_controllers,
    validate_experiment,
)
from plants import PAPER_PITCH_INERTIA, MultiAxleVehicle, QuarterCar

CONFIG_DIR = Path(__file__).resolve().parents[1] / "experiments" / "configs"

MINIMAL = """\
name: minimal
vehicles:
  - kind: quarter_car
roads:
  - {kind: bump, height: 0.05, length: 2.0, position: 3.0, speed: 10}
controllers:
  - {name: passive, params: {c: 5000}}
simulation:
  duration: 1.0
"""


def write(tmp_path: Path, text: str, name: str = "experiment.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def replace(text: str, old: str, new: str) -> str:
    assert old in text, old  # guards the test itself, not user input
    return text.replace(old, new)


def test_minimal_experiment_gets_documented_defaults(tmp_path):
    config = load_experiment(write(tmp_path, MINIMAL))
    assert isinstance(config, ExperimentConfig)
    vehicle = config.vehicles[0]
    # Paper §IV.A values and damper (DESIGN.md §2).
    assert (vehicle.sprung_mass, vehicle.unsprung_mass) == (2250.0, 200.0)
    assert (vehicle.suspension_stiffness, vehicle.tire_stiffness) == (180_000.0, 500_000.0)
    assert (vehicle.damper.c_min, vehicle.damper.c_max, vehicle.damper.bandwidth_hz) == (2000.0, 40_000.0, None)
    assert config.controllers[0].label == "passive"
    assert (config.simulation.dt, config.simulation.controller_dt, config.simulation.engine) == (1e-4, 1e-3, "casadi")
    # The resolved configuration is plain JSON (it goes into results.json).
    json.dumps(config.model_dump(mode="json"), allow_nan=False)


#: Shipped-experiment controllers whose build synthesizes a slow K (the 6-axle design: ~20 s on
#: 2 cores; the two tuned quarter-car designs of the LQ comparison: ~10 s together); the default test
#: builds everything else, the slow test below builds these.
SLOW_TO_BUILD = {"six_axle_comfort.yaml": ("Hinf",), "six_axle_iso_c_bound.yaml": ("Hinf", "Hinf_tuned"),
                 "quarter_car_tuned_vs_lq.yaml": ("Hinf_tuned_direct", "Mixed_tuned_direct")}


@pytest.mark.parametrize("path", sorted(CONFIG_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_experiments_load_and_build(path):
    config = load_experiment(path)  # validates every file parameter (hinf design) too
    slow = SLOW_TO_BUILD.get(path.name, ())
    assert set(slow) <= {c.label for c in config.controllers}  # guards the test itself
    fast = config.model_copy(update={"controllers": [c for c in config.controllers if c.label not in slow]})
    built = build_experiment(fast)
    assert len(built.controllers) == len(config.vehicles) * (len(config.controllers) - len(slow))
    assert [r.name for r in built.roads] == [r.name for r in config.roads]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SLOW_TO_BUILD))
def test_shipped_experiments_slow_controllers_build(name):
    config = load_experiment(CONFIG_DIR / name)
    built = build_experiment(config)
    for label in SLOW_TO_BUILD[name]:
        for vehicle in built.vehicles:
            assert built.controller(vehicle.name, label).controller.plant == vehicle.plant


@pytest.mark.parametrize("name, design", [("quarter_car_comfort.yaml", "quarter_car"),
                                          ("six_axle_comfort.yaml", "six_axle")])
def test_shipped_experiments_compare_the_paper_laws_with_hinf(name, design):
    config = load_experiment(CONFIG_DIR / name)
    assert [(c.name, c.label, dict(c.params)) for c in config.controllers] == [
        ("passive", "passive_5000", {"c": 5000}), ("add", "ADD", {}), ("pdd", "PDD", {}),
        ("skyhook", "skyhook", {}),
        # the paper's Figure 4 scheme with the shipped weights, selected by name
        ("hinf", "Hinf", {"design": design, "scheme": "model_following"})]


def test_shipped_quarter_car_experiment_is_the_papers_setup():
    config = load_experiment(CONFIG_DIR / "quarter_car_comfort.yaml")
    assert [r.kind for r in config.roads] == ["paper_figure5", "iso8608"]
    assert config.roads[1].road_class == "C"
    assert config.simulation.duration == 5.0  # paper §IV.A: 5 s
    hinf = build_experiment(config).controller("paper_quarter_car", "Hinf").controller
    assert hinf.scheme == "model_following"
    assert hinf.certified_norm is not None and hinf.certified_norm <= hinf.gamma * (1 + 1e-6)


def test_builds_the_objects(tmp_path):
    text = replace(MINIMAL, "  - kind: quarter_car\n",
                   "  - kind: quarter_car\n    sprung_mass: 500\n    damper: {c_min: 100, c_max: 3000, bandwidth_hz: 20}\n"
                   "  - {kind: six_axle, pitch_inertia: 5.0e4}\n")
    built = build_experiment(load_experiment(write(tmp_path, text)))
    quarter, six = built.vehicles
    assert isinstance(quarter.plant, QuarterCar) and quarter.plant.sprung_mass == 500.0
    assert (quarter.damper.c_min, quarter.damper.c_max, quarter.damper.bandwidth_hz) == (100.0, 3000.0, 20.0)
    assert isinstance(six.plant, MultiAxleVehicle) and six.plant.n_corners == 12
    assert six.plant.pitch_inertia == 5e4
    paper = MultiAxleVehicle.paper_six_axle()
    assert six.plant.roll_inertia == paper.roll_inertia and six.plant.axle_positions == paper.axle_positions
    assert built.roads[0].road.height == 0.05 and built.roads[0].road.speed == 10.0
    assert built.controller("six_axle", "passive").controller.plant == six.plant


def test_six_axle_resolved_config_lists_the_preset_values(tmp_path):
    text = replace(MINIMAL, "kind: quarter_car", "kind: six_axle")
    vehicle = load_experiment(write(tmp_path, text)).model_dump(mode="json")["vehicles"][0]
    assert vehicle["pitch_inertia"] == PAPER_PITCH_INERTIA
    assert vehicle["axle_positions"] == [0.0, 1.0, 1.9, 2.4, 3.0, 3.6]  # paper §IV.B
    assert vehicle["suspension_stiffness"] == [130_000.0] + [180_000.0] * 5


def test_every_registered_controller_name_is_accepted(tmp_path):
    names = registered_controllers()
    assert names == tuple(controllers.available())
    entries = "".join(f"  - {{name: {name}}}\n" for name in names)
    text = replace(MINIMAL, "  - {name: passive, params: {c: 5000}}\n", entries)
    config = load_experiment(write(tmp_path, text))
    assert [c.name for c in config.controllers] == list(names)


def test_relative_csv_path_is_resolved_against_the_yaml_folder(tmp_path, monkeypatch):
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "roads").mkdir()
    (folder / "roads" / "lane.csv").write_text("distance [m],height [m]\n0,0\n10,0.01\n20,0\n")
    text = replace(MINIMAL, "  - {kind: bump, height: 0.05, length: 2.0, position: 3.0, speed: 10}\n",
                   "  - {kind: csv, path: roads/lane.csv, speed: 10}\n")
    path = write(folder, text)
    monkeypatch.chdir(tmp_path)  # a different working folder
    config = load_experiment(Path("study") / "experiment.yaml")
    assert config.roads[0].path == str((folder / "roads" / "lane.csv").resolve())
    assert config.roads[0].name == "lane"
    assert build_experiment(config).roads[0].road.left[1] == 0.01
    (folder / "roads" / "lane.csv").unlink()
    with pytest.raises(ValueError, match=r"roads\[0\]\.path: file not found"):
        load_experiment(path)


def hinf_experiment(params: str) -> str:
    return replace(MINIMAL, "  - {name: passive, params: {c: 5000}}\n",
                   f"  - {{name: passive, params: {{c: 5000}}}}\n  - {{name: hinf, params: {params}}}\n")


def test_relative_hinf_design_and_controller_are_resolved_against_the_yaml_folder(tmp_path, monkeypatch):
    from controllers.hinf import HinfModelFollowing, resolve_record
    from synthesis.design import shipped_design
    from synthesis.export import save_controller

    folder = tmp_path / "study"
    (folder / "weights").mkdir(parents=True)
    (folder / "weights" / "qc.yaml").write_bytes(shipped_design("quarter_car").read_bytes())
    record = resolve_record(design="quarter_car")  # synthesized once per process (controllers.hinf memo)
    save_controller(folder / "K.json", record)
    write(folder, hinf_experiment("{design: weights/qc.yaml}"), "by_design.yaml")
    write(folder, hinf_experiment("{controller: K.json, scheme: direct}"), "by_controller.yaml")
    monkeypatch.chdir(tmp_path)  # a different working folder, where neither relative path exists

    by_design = load_experiment(Path("study") / "by_design.yaml")
    assert by_design.controllers[1].params["design"] == str((folder / "weights" / "qc.yaml").resolve())
    built = build_experiment(by_design).controller("quarter_car", "hinf").controller
    assert isinstance(built, HinfModelFollowing)
    # Same weights bytes as the shipped file, so the same K (the memo is keyed by the file's SHA-256).
    assert built.record.weights_sha256 == record.weights_sha256

    by_controller = load_experiment(Path("study") / "by_controller.yaml")
    assert by_controller.controllers[1].params["controller"] == str((folder / "K.json").resolve())
    direct = build_experiment(by_controller).controller("quarter_car", "hinf").controller
    assert direct.scheme == "direct" and direct.record.weights_sha256 == record.weights_sha256


def test_shipped_hinf_design_name_still_works(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = load_experiment(write(tmp_path, hinf_experiment("{design: quarter_car}")))
    assert config.controllers[1].params["design"] == "quarter_car"  # kept as the name
    assert build_experiment(config).controller("quarter_car", "hinf").controller.record.c_nom is not None


@pytest.mark.parametrize("params, pattern", [
    ("{design: weights/absent.yaml}", r"controllers\[1\]\.params\.design: no such file '.*/study/weights/absent\.yaml' "
                                      r"\(relative paths are relative to the experiment file's folder; or the name of "
                                      r"a shipped design: quarter_car, .*six_axle(, [a-z_]+)*\)"),
    ("{design: quarter_cars}", r"controllers\[1\]\.params\.design: no such file"),
    ("{controller: K.json}", r"controllers\[1\]\.params\.controller: no such file '.*/study/K\.json'"),
    ("{design: 3}", r"controllers\[1\]\.params\.design: expected a file path \(a string\), got 3"),
])
def test_missing_hinf_file_is_reported_at_load_time(tmp_path, monkeypatch, params, pattern):
    folder = tmp_path / "study"
    folder.mkdir()
    (tmp_path / "K.json").write_text("{}")  # in the working folder, not the YAML's: must not be used
    monkeypatch.chdir(tmp_path)
    path = write(folder, hinf_experiment(params))
    with pytest.raises(ValueError, match=pattern):
        load_experiment(path)


# -- every kind of mistake names the field ---------------------------------------------------

BAD_CASES = {
    "unknown top-level key": (("simulation:\n", "simulaton: 1\nsimulation:\n"),
                              r"simulaton: unknown key \(did you mean 'simulation'\?\)"),
    "unknown nested key": (("position: 3.0", "position: 3.0, sped: 4"),
                           r"roads\[0\]\.sped: unknown key \(did you mean 'speed'\?\); allowed keys: "),
    "unknown damper key": (("  - kind: quarter_car\n", "  - kind: quarter_car\n    damper: {cmax: 3}\n"),
                           r"vehicles\[0\]\.damper\.cmax: unknown key"),
    "missing field": (("  duration: 1.0\n", "  dt: 1.0e-4\n"), r"simulation\.duration: Field required"),
    "missing road field": (("length: 2.0, ", ""), r"roads\[0\]\.length: Field required"),
    "missing kind": (("kind: bump, ", ""), r"roads\[0\]\.kind: Field required \(one of 'bump'"),
    "unknown kind": (("kind: bump", "kind: bumpy"), r"roads\[0\]\.kind: unknown kind 'bumpy'"),
    "wrong type": (("duration: 1.0", "duration: one second"), r"simulation\.duration: Input should be a valid number"),
    "string number": (("speed: 10", "speed: '10'"), r"roads\[0\]\.speed: Input should be a valid number"),
    "negative duration": (("duration: 1.0", "duration: -1.0"), r"simulation\.duration: Input should be greater than 0"),
    "zero speed": (("speed: 10", "speed: 0"), r"roads\[0\]\.speed: Input should be greater than 0"),
    "not a number": (("duration: 1.0", "duration: .nan"), r"simulation\.duration: Input should be a finite number"),
    "unknown controller": (("name: passive", "name: pasive"),
                           r"controllers\[0\]\.name: unknown controller 'pasive' \(did you mean 'passive'\?\)"),
    "unknown controller parameter": (("{c: 5000}", "{cc: 5000}"),
                                     r"controllers\[0\]: params: unknown parameter\(s\) \['cc'\] for controller 'passive'"),
    "duplicate labels": (("  - {name: passive, params: {c: 5000}}\n",
                          "  - {name: passive, params: {c: 5000}}\n  - {name: passive, params: {c: 9000}}\n"),
                         r"controllers\[1\]\.label: duplicate label 'passive'"),
    "bad name": (("name: minimal", "name: my experiment"), r"name: String should match pattern"),
    "damper bounds": (("  - kind: quarter_car\n", "  - kind: quarter_car\n    damper: {c_min: 5000, c_max: 3000}\n"),
                      r"vehicles\[0\]\.damper: c_min \(5000.0\) must be <= c_max \(3000.0\)"),
    "step multiple": (("duration: 1.0", "duration: 1.00005"), r"simulation: duration .* whole multiple of dt"),
    "empty list": (("controllers:\n  - {name: passive, params: {c: 5000}}\n", "controllers: []\n"),
                   r"controllers: List should have at least 1 item"),
    "duplicate yaml key": (("  duration: 1.0\n", "  duration: 1.0\n  duration: 2.0\n"), r"duplicate key 'duration'"),
    "yaml syntax": (("roads:\n", "roads: [\n"), r"invalid YAML"),
}


@pytest.mark.parametrize("case", BAD_CASES, ids=list(BAD_CASES))
def test_bad_experiment_names_the_field(tmp_path, case):
    (old, new), pattern = BAD_CASES[case]
    path = write(tmp_path, replace(MINIMAL, old, new))
    with pytest.raises(ValueError, match=pattern) as error:
        load_experiment(path)
    assert str(path) in str(error.value)


def test_not_a_mapping_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="must be a mapping"):
        load_experiment(write(tmp_path, "- just\n- a list\n"))
    with pytest.raises(ValueError, match="cannot read"):
        load_experiment(tmp_path / "absent.yaml")


def test_yaml_1_2_floats_are_numbers(tmp_path):
    # YAML 1.1 (PyYAML) reads 3.6e4 as a string; the loader reads it as YAML 1.2 does.
    config = load_experiment(write(tmp_path, replace(MINIMAL, "duration: 1.0", "duration: 1e0")))
    assert config.simulation.duration == 1.0


def test_build_errors_name_the_entry(tmp_path):
    text = replace(MINIMAL, "  - kind: quarter_car\n", textwrap.dedent("""\
          - kind: multi_axle
            name: truck
            sprung_mass: 9000
            pitch_inertia: 3.0e4
            roll_inertia: 5.0e3
            axle_positions: [0, 2, 4]
            cg_position: 2
            track_width: 2
            suspension_stiffness: [1.0e5, 1.0e5]
            tire_stiffness: 5.0e5
            unsprung_mass: 200
        """))
    with pytest.raises(ValueError, match=r"vehicles\[0\] \(truck\): suspension_stiffness must be a scalar or have one "
                                         r"entry per axle"):
        build_experiment(load_experiment(write(tmp_path, text)))


def test_validate_experiment_from_python_data(tmp_path):
    (tmp_path / "lane.csv").write_text("time [s],height [m]\n0,0\n1,0.02\n")
    data = {"name": "from_python", "vehicles": [{"kind": "quarter_car"}],
            "roads": [{"kind": "csv", "path": "lane.csv", "speed": 5.0, "name": "lane"}],
            "controllers": [{"name": "skyhook"}], "simulation": {"duration": 0.1}}
    config = validate_experiment(data, base_dir=tmp_path)
    assert config.roads[0].path == str((tmp_path / "lane.csv").resolve())
    data["simulation"] = {"duration": 0.1, "engine": "matlab"}
    with pytest.raises(ValueError, match=r"^my_study: simulation\.engine: Input should be "
                                         r"'casadi' or 'numpy'"):
        validate_experiment(data, base_dir=tmp_path, source="my_study")
