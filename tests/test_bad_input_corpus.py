"""Bad-input corpus (issue 11): every case exits 2 with one line naming the field or path, writing nothing.

Each case is tagged with the class of defect it belongs to:

* ``traceback``  -- issue 11 item 2: was a traceback (exit 1), must be a message (exit 2);
* ``silent``     -- item 3: was silently accepted (duplicate YAML keys);
* ``misleading`` -- item 6: was refused with a message naming the wrong thing;
* ``csv``        -- item 7: ambiguous or unusable CSV columns keep a clear error;
* ``handled``    -- input that was already refused well (kept as regression cases).

Plausibility flags (item 3's physically doubtful but runnable input) and the
CSV headers that must now be *accepted* (item 7) are at the end: they exit 0
and say what they flagged or read.

Reference for every expectation: the issue's description of the case, and
for the accepted CSV headers the numbers written into the file.
"""

from __future__ import annotations

import json
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest

from experiments import cli
from synthesis.design import shipped_design

WEIGHTS_TEXT = shipped_design("quarter_car").read_text()

EXPERIMENT = """\
name: corpus
vehicles:
  - kind: quarter_car
roads:
  - {kind: bump, name: bump, height: 0.05, length: 2.0, position: 1.0, speed: 10}
controllers:
  - {name: passive, params: {c: 5000}}
simulation: {duration: 0.2, dt: 5.0e-4, controller_dt: 1.0e-3, engine: numpy}
"""

SWEEP = """\
name: corpus_sweep
weights: weights.yaml
roads:
  - {kind: bump, height: 0.05, length: 2.0, position: 0.5, speed: 10.0}
parameters:
  nominal_damping: [5000.0]
simulation: {duration: 0.2, dt: 5.0e-4, controller_dt: 1.0e-3, engine: numpy}
references: []
"""


def _controller_file(folder: Path, a: float, c_nom: float = 10000.0, gain: float = 1.0) -> Path:
    """A hand-made one-state K (input v_def, output u) with pole ``a`` [1/s] and output gain ``gain`` [N]."""
    from synthesis.export import ControllerRecord, save_controller

    path = folder / f"K_{a:g}_{c_nom:g}.json"
    save_controller(path, ControllerRecord(A=[[a]], B=[[1.0]], C=[[gain]], D=[[0.0]], input_names=("v_def",),
                                           output_names=("u",), c_nom=c_nom, plant_name="quarter_car"))
    return path


def _experiment(folder: Path, text: str = EXPERIMENT, **replace: str) -> Path:
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "experiment.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def _with_road(folder: Path, road: str) -> Path:
    return _experiment(folder, EXPERIMENT.replace(
        "  - {kind: bump, name: bump, height: 0.05, length: 2.0, position: 1.0, speed: 10}", f"  - {road}"))


def _with_controller(folder: Path, controller: str) -> Path:
    text = EXPERIMENT.replace("  - {name: passive, params: {c: 5000}}", f"  - {controller}")
    return _experiment(folder, text)


def _csv(folder: Path, text: str, name: str = "road.csv") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _weights(folder: Path, text: str) -> Path:
    path = folder / "weights.yaml"
    path.write_text(text)
    return path


def _loop(folder: Path, name: str) -> Path:
    path = folder / name
    os.symlink(path, path)  # a link to itself: resolving it loops
    return path


def _below_file(folder: Path) -> Path:
    (folder / "plain_file").write_text("x")
    return folder / "plain_file" / "out"


# -- the CLI corpus: (class, id, builder(inputs folder, output path) -> (argv, expected substrings)) ----------
def _cases():
    c = []

    def case(kind, name, build, slow=False):
        c.append(pytest.param(kind, build, id=f"{kind}-{name}", marks=(pytest.mark.slow,) if slow else ()))

    # ---- item 2: tracebacks -> messages
    case("traceback", "synth-o-existing-folder", lambda d, o: (
        ["synth", str(shipped_design("quarter_car")), "-o", str(_mkdir(d / "K.json"))], ["K.json", "folder"]))
    case("traceback", "synth-o-below-file", lambda d, o: (
        ["synth", str(shipped_design("quarter_car")), "-o", str(_below_file(d) / "K.json")], ["plain_file"]))
    case("traceback", "synth-weights-symlink-loop", lambda d, o: (
        ["synth", str(_loop(d, "loop.yaml"))], ["loop.yaml"]))
    case("traceback", "run-o-below-file", lambda d, o: (
        ["run", str(_experiment(d)), "-o", str(_below_file(d))], ["plain_file", "not a folder"]))
    case("traceback", "run-o-unwritable", lambda d, o: (
        ["run", str(_experiment(d)), "-o", "/proc/semiactive_out"], ["/proc"]))
    case("traceback", "run-experiment-symlink-loop", lambda d, o: (
        ["run", str(_loop(d, "loop.yaml")), "-o", str(o)], ["loop.yaml"]))
    case("traceback", "run-csv-symlink-loop", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_loop(d, "loop.csv")) + ", speed: 10}")),
         "-o", str(o)], ["roads[0].path", "loop.csv"]))
    case("traceback", "run-diverging-controller", lambda d, o: (  # K's pole at +300 1/s: e^(300 t) overflows
        ["run", str(_experiment(_with_controller(d, "{name: hinf, params: {controller: "
                                                 + str(_controller_file(d, 300.0)) + "}}").parent,
                                (d / "experiment.yaml").read_text(), **{"duration: 0.2": "duration: 3.0"})),
         "-o", str(o), "-q"], ["diverged", "quarter_car/bump/hinf"]), slow=True)  # a 3 s simulation
    case("traceback", "run-duration-too-long", lambda d, o: (
        ["run", str(_experiment(d, **{"duration: 0.2": "duration: 1.0e+5"})), "-o", str(o)],
        ["simulation", "duration", "limit"]))
    case("traceback", "run-iso-n-sinusoids-too-many", lambda d, o: (
        ["run", str(_with_road(d, "{kind: iso8608, road_class: C, n_sinusoids: 1000000000}")), "-o", str(o)],
        ["roads[0]", "n_sinusoids", "limit"]))
    case("traceback", "run-iso-length-too-long", lambda d, o: (
        ["run", str(_with_road(d, "{kind: iso8608, road_class: C, length: 1.0e+9}")), "-o", str(o)],
        ["roads[0]", "length", "limit"]))
    case("traceback", "reproduce-o-below-file", lambda d, o: (
        ["reproduce", "--quick", "-o", str(_below_file(d))], ["plain_file"]))
    case("traceback", "sweep-o-below-file", lambda d, o: (
        ["sweep", str(_sweep(d)), "-o", str(_below_file(d))], ["plain_file"]))
    case("traceback", "sweep-o-unwritable", lambda d, o: (
        ["sweep", str(_sweep(d)), "-o", "/proc/semiactive_out"], ["/proc"]))
    # ---- item 3: silently accepted -> refused
    case("silent", "run-duplicate-key", lambda d, o: (
        ["run", str(_experiment(d, EXPERIMENT + "name: again\n")), "-o", str(o)], ["duplicate key 'name'"]))
    case("silent", "sweep-duplicate-key", lambda d, o: (
        ["sweep", str(_sweep(d, SWEEP + "mode: grid\nmode: random\n")), "-o", str(o)], ["duplicate key 'mode'"]))
    case("silent", "synth-duplicate-key", lambda d, o: (
        ["synth", str(_weights(d, WEIGHTS_TEXT + "\nnominal_damping: 5000.0\n"))],
        ["duplicate key 'nominal_damping'"]))
    # ---- item 6: misleading messages
    case("misleading", "synth-misspelt-weight-key", lambda d, o: (
        ["synth", str(_weights(d, WEIGHTS_TEXT.replace("dcgain:", "dcgian:", 1)))], ["dcgian", "unknown key"]))
    case("misleading", "synth-nan-target-gamma", lambda d, o: (
        ["synth", str(_weights(d, _replace_once(WEIGHTS_TEXT, "solver:\n  backoff: 0.05", "solver:\n  gamma: .nan")))],
        ["gamma", "finite"]))
    case("misleading", "synth-mass-1e300", lambda d, o: (
        ["synth", str(_weights(d, _replace_once(WEIGHTS_TEXT, "  parameters: {}", "  parameters: {sprung_mass: 1.0e+300}")))],
        ["sprung_mass", "physically meaningful range"]))
    case("misleading", "run-folder-as-csv", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_mkdir(d / "roads")) + ", speed: 10}")),
         "-o", str(o)], ["roads[0].path", "is a folder"]))
    case("misleading", "run-field-on-first-line", lambda d, o: (
        ["run", str(_experiment(d, **{"engine: numpy": "engine: matlab"})), "-o", str(o)],
        ["simulation.engine"]))
    case("misleading", "sweep-field-on-first-line", lambda d, o: (
        ["sweep", str(_sweep(d, SWEEP.replace("mode", "mdoe") + "mdoe: grid\n")), "-o", str(o)], ["mdoe"]))
    # ---- item 7: CSV columns that stay errors (ambiguous or unknown), clearly
    case("csv", "two-height-columns", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_csv(d, "x,z,height\n0,0,0\n1,0,0\n"))
                               + ", speed: 10}")), "-o", str(o)], ["road.csv", "two left height columns"]))
    case("csv", "unknown-unit", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_csv(d, "x [ft],z\n0,0\n1,0\n")) + ", speed: 10}")),
         "-o", str(o)], ["road.csv", "unknown unit 'ft'"]))
    case("csv", "named-column-missing", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_csv(d, "a,b\n0,0\n1,0\n"))
                               + ", speed: 10, columns: {distance: a, left: c}}")), "-o", str(o)],
        ["columns.left", "no column 'c'"]))
    case("csv", "unknown-column", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_csv(d, "x,z,speed\n0,0,1\n1,0,1\n"))
                               + ", speed: 10}")), "-o", str(o)], ["road.csv", "unknown column 'speed'"]))
    # ---- already handled before issue 11 (regressions)
    case("handled", "run-unknown-top-key", lambda d, o: (
        ["run", str(_experiment(d, EXPERIMENT + "colour: red\n")), "-o", str(o)], ["colour", "unknown key"]))
    case("handled", "run-negative-speed", lambda d, o: (
        ["run", str(_experiment(d, **{"speed: 10}": "speed: -10}"})), "-o", str(o)], ["roads[0].speed"]))
    case("handled", "run-unknown-road-kind", lambda d, o: (
        ["run", str(_with_road(d, "{kind: gravel}")), "-o", str(o)], ["roads[0].kind", "gravel"]))
    case("handled", "run-unknown-controller", lambda d, o: (
        ["run", str(_with_controller(d, "{name: fuzzy}")), "-o", str(o)], ["controllers[0]", "fuzzy"]))
    case("handled", "run-missing-file", lambda d, o: (
        ["run", str(d / "nowhere.yaml"), "-o", str(o)], ["nowhere.yaml"]))
    case("handled", "run-invalid-yaml", lambda d, o: (
        ["run", str(_experiment(d, "name: [unclosed\n")), "-o", str(o)], ["experiment.yaml", "line"]))
    case("handled", "run-not-a-mapping", lambda d, o: (
        ["run", str(_experiment(d, "- a\n- b\n")), "-o", str(o)], ["experiment.yaml", "mapping"]))
    case("handled", "run-duration-not-multiple", lambda d, o: (
        ["run", str(_experiment(d, **{"duration: 0.2": "duration: 0.20025"})), "-o", str(o)],
        ["duration", "multiple of dt"]))
    case("handled", "run-o-is-a-file", lambda d, o: (
        ["run", str(_experiment(d)), "-o", str(_file(d / "out.txt"))], ["out.txt", "not a folder"]))
    case("handled", "run-missing-csv", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: nowhere.csv, speed: 10}")), "-o", str(o)],
        ["roads[0].path", "nowhere.csv"]))
    case("handled", "run-bad-csv-value", lambda d, o: (
        ["run", str(_with_road(d, "{kind: csv, path: " + str(_csv(d, "x,z\n0,0\n1,abc\n")) + ", speed: 10}")),
         "-o", str(o)], ["road.csv", "line 3", "abc"]))
    case("handled", "run-threads-zero", lambda d, o: (
        ["run", str(_experiment(d)), "-o", str(o), "--threads", "0"], ["--threads"]))
    case("handled", "synth-unknown-extension", lambda d, o: (
        ["synth", str(shipped_design("quarter_car")), "-o", str(d / "K.txt")], ["K.txt", "extension"]))
    case("handled", "synth-missing-weights", lambda d, o: (
        ["synth", str(d / "nowhere.yaml")], ["nowhere.yaml"]))
    case("handled", "synth-unknown-signal", lambda d, o: (
        ["synth", str(_weights(d, WEIGHTS_TEXT.replace("output: x_def", "output: x_deff", 1)))], ["x_deff"]))
    case("handled", "sweep-unknown-parameter-path", lambda d, o: (
        ["sweep", str(_sweep(d, SWEEP.replace("nominal_damping: [5000.0]", "nominal_dampin: [5000.0]"))),
         "-o", str(o)], ["nominal_dampin"]))
    case("handled", "sweep-missing-weights", lambda d, o: (
        ["sweep", str(_sweep(d, SWEEP.replace("weights: weights.yaml", "weights: nowhere.yaml"))), "-o", str(o)],
        ["weights", "nowhere.yaml"]))
    case("handled", "reproduce-bad-design-option", lambda d, o: (
        ["reproduce", "--quick", "-o", str(o), "--design", "six_axle"], ["NAME=WEIGHTS.yaml"]))
    case("handled", "reproduce-o-is-a-file", lambda d, o: (
        ["reproduce", "--quick", "-o", str(_file(d / "out.txt"))], ["out.txt", "not a folder"]))
    return c


def _replace_once(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


def _file(path: Path) -> Path:
    path.write_text("not a folder")
    return path


def _sweep(folder: Path, text: str = SWEEP) -> Path:
    _weights(folder, WEIGHTS_TEXT)
    path = folder / "sweep.yaml"
    path.write_text(text)
    return path


CLI_CASES = _cases()


def _snapshot(folder: Path) -> dict[str, bytes | None]:
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() and not p.is_symlink() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize(("kind", "build"), CLI_CASES)
def test_cli_bad_input_exits_2_with_one_line_and_writes_nothing(kind, build, tmp_path, capsys):
    inputs = tmp_path / "in"
    inputs.mkdir()
    output = tmp_path / "out"
    argv, expected = build(inputs, output)
    before = _snapshot(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("semiactive: error: ")]
    assert len(errors) == 1 and errors[0] == lines[-1], err
    assert "Traceback" not in err
    for text in expected:
        assert text in errors[0], (text, errors[0])
    assert not output.exists()
    assert _snapshot(tmp_path) == before  # nothing written anywhere, no staging litter
    assert not Path("/proc/semiactive_out").exists()


# -- the Python API corpus ----------------------------------------------------------------------------------
def _api_cases():
    from experiments.config import validate_experiment
    from plants.roads import ISO8608Road, ProfileRoad

    def from_csv(text, **options):
        def call(d):
            return ProfileRoad.from_csv(_csv(d, text), speed=10.0, **options)
        return call

    def case(kind, name, call, *expected):
        return pytest.param(kind, call, expected, id=f"{kind}-{name}")

    def experiment(mutate):
        def call(d):
            import yaml
            data = yaml.safe_load(EXPERIMENT)
            mutate(data)
            return validate_experiment(data, base_dir=d, source="exp")
        return call

    def simulation_case(duration):
        def call(d):
            from controllers import build
            from experiments.harness import SimulationCase
            from plants import QuarterCar, SemiActiveDamper, paper_figure5_road
            car, damper = QuarterCar.paper(), SemiActiveDamper.paper()
            return SimulationCase(car, damper, build("passive", {"c": 5000}, car, damper), paper_figure5_road(),
                                  duration=duration)
        return call

    def write_folder(files, target="out"):
        def call(d):
            from experiments.output_folder import write_output_folder
            return write_output_folder(d / target if isinstance(target, str) else target(d), files)
        return call

    def synthesize_text(text):
        def call(d):
            from synthesis.design import synthesize
            return synthesize(_weights(d, text))
        return call

    return [
        case("traceback", "from_csv-empty-delimiter", from_csv("x,z\n0,0\n1,0\n", delimiter=""), "delimiter"),
        case("traceback", "case-duration-too-long", simulation_case(1e5), "duration", "limit"),
        case("traceback", "iso-n-sinusoids", lambda d: ISO8608Road(road_class="C", n_sinusoids=10**9),
             "n_sinusoids", "limit"),
        case("traceback", "write-below-file", write_folder({"a": b"1"}, lambda d: _below_file(d)), "plain_file"),
        case("silent", "weights-duplicate-key", synthesize_text(WEIGHTS_TEXT + "\nname: again\n"),
             "duplicate key 'name'"),
        case("misleading", "weights-misspelt-key", synthesize_text(WEIGHTS_TEXT.replace("dcgain:", "dcgian:", 1)),
             "dcgian", "unknown key"),
        case("misleading", "from_csv-folder", lambda d: ProfileRoad.from_csv(_mkdir(d / "roads"), speed=10.0),
             "roads", "is a folder"),
        case("misleading", "experiment-field-first", experiment(lambda e: e["simulation"].update(engine="matlab")),
             "exp: simulation.engine"),
        case("csv", "from_csv-ambiguous", from_csv("x,z,height\n0,0,0\n1,0,0\n"), "two left height columns"),
        case("csv", "from_csv-bad-role", from_csv("x,z\n0,0\n1,0\n", columns={"distance": "x", "up": "z"}),
             "columns", "'up'"),
        case("handled", "from_csv-not-increasing", from_csv("x,z\n0,0\n0,0\n"), "line 3", "not greater"),
        case("handled", "experiment-unknown-key", experiment(lambda e: e.update(colour="red")), "colour"),
        case("handled", "write-escaping-name", write_folder({"../x": b""}), "inside the folder"),
    ]


@pytest.mark.parametrize(("kind", "call", "expected"), _api_cases())
def test_api_bad_input_raises_a_one_line_error_naming_the_field(kind, call, expected, tmp_path):
    before = _snapshot(tmp_path)
    with pytest.raises((ValueError, OSError)) as info:
        call(tmp_path)
    message = info.value.strerror if isinstance(info.value, OSError) and info.value.strerror else str(info.value)
    assert "\n" not in message.strip(), message
    for text in expected:
        assert text in message, (text, message)
    after = _snapshot(tmp_path)
    assert {k: v for k, v in after.items() if k not in before and not k.endswith(("road.csv", "weights.yaml"))
            and k not in ("roads", "plain_file")} == {}


# -- plausibility flags: runs, but says so on stderr and in results.json -------------------------------------
def _flag_cases():
    return [
        pytest.param(lambda d: _with_road(d, "{kind: bump, name: km_bump, height: 1000.0, length: 2.0, "
                                             "position: 1.0, speed: 10}"),
                     ["road km_bump: peak height 1000 m", "max_travel"], id="road-1-km-high"),
        pytest.param(lambda d: _with_controller(d, "{name: hinf, params: {controller: "
                                                   + str(_controller_file(d, 1.0)) + "}}"),
                     ["K itself is unstable"], id="unstable-K-file"),
        pytest.param(lambda d: _with_controller(d, "{name: hinf, params: {controller: "
                                                   + str(_controller_file(d, -50.0, c_nom=1000.0)) + "}}"),
                     ["c_nom = 1000", "outside the damper's [c_min, c_max]"], id="c_nom-outside-damper"),
    ]


@pytest.mark.parametrize(("build", "expected"), _flag_cases())
def test_implausible_input_is_flagged_in_results_and_on_stderr(build, expected, tmp_path, capsys):
    from experiments.results import read_results

    inputs = tmp_path / "in"
    inputs.mkdir()
    assert cli.main(["run", str(build(inputs)), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 0
    err = capsys.readouterr().err
    warnings = read_results(tmp_path / "out").warnings
    for text in expected:
        assert any(text in w for w in warnings), (text, warnings)
        assert any(text in line and line.startswith("semiactive: warning: ") for line in err.splitlines()), err


def test_plausible_input_has_no_flags(tmp_path):
    from experiments.results import read_results

    assert cli.main(["run", str(_experiment(tmp_path)), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 0
    assert read_results(tmp_path / "out").warnings == ()
    assert "warnings" not in json.loads((tmp_path / "out" / "results.json").read_text())


# -- CSV headers that must now be accepted (item 7) ----------------------------------------------------------
@pytest.mark.parametrize(("text", "distance", "left", "right", "options"), [
    ("s,z_r\n0,0.01\n2,0.02\n", [0, 2], [0.01, 0.02], None, {}),
    ("distance,x_r\n0,0.01\n2,0.02\n", [0, 2], [0.01, 0.02], None, {}),
    ("x,z\n0,0.01\n2,0.02\n", [0, 2], [0.01, 0.02], None, {}),
    ("distance [m],height [m]\n0,0.01\n2,0.02\n", [0, 2], [0.01, 0.02], None, {}),
    ("x [m],height [mm]\n0,10\n2,20\n", [0, 2], [0.01, 0.02], None, {}),
    ("time [ms],z [cm]\n0,1\n200,2\n", [0, 2], [0.01, 0.02], None, {}),  # 0.2 s at 10 m/s = 2 m
    ("x,z_left,z_right\n0,0.01,0.03\n2,0.02,0.04\n", [0, 2], [0.01, 0.02], [0.03, 0.04], {}),
    ("pos,a,b,note\n0,0.01,9,x\n2,0.02,9,y\n", [0, 2], [0.01, 0.02], None,
     {"columns": {"distance": "pos", "left": "a"}}),
], ids=["s-z_r", "distance-x_r", "x-z", "units-m", "height-mm", "time-ms-z-cm", "z_left-z_right",
        "named-columns"])
def test_usual_csv_headers_and_units_are_read(tmp_path, text, distance, left, right, options):
    from plants.roads import ProfileRoad

    road = ProfileRoad.from_csv(_csv(tmp_path, text), speed=10.0, **options)
    np.testing.assert_allclose(road.distance, distance, rtol=1e-12)
    np.testing.assert_allclose(road.left, left, rtol=1e-12)
    if right is not None:
        np.testing.assert_allclose(road.right, right, rtol=1e-12)


def test_road_entry_names_the_columns_in_an_experiment(tmp_path, capsys):
    from experiments.results import read_results

    _csv(tmp_path, "pos [m],a [mm],b\n0,0,9\n1,10,9\n2,0,9\n")
    path = _with_road(tmp_path, "{kind: csv, path: road.csv, speed: 10, columns: {distance: 'pos [m]', "
                                "left: 'a [mm]'}}")
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 0
    assert read_results(tmp_path / "out").runs[0].metrics["max_travel"] > 0
