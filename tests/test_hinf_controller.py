"""H-infinity controllers in the semi-active loop (controllers.hinf): the paper's scheme and the direct one.

Reference values and their sources
----------------------------------
* Model following (paper Figure 4): K's force command must be the output of
  the *linear* closed loop of K with the unconstrained model ``P_m =
  plant.linear_model(c_nom)`` driven by the road. The reference is
  ``scipy.signal.lsim`` of that loop assembled independently here with
  ``control.feedback`` (not with ``control.interconnect`` as the controller
  does). The harness integrates K's states exactly (NumPy engine) or by RK4
  with |lambda| dt <= 0.02 (CasADi engine, error ~1e-10), so 1e-8 relative
  is a loose bound on both.
* Real plant versus model with the damper bounds removed
  (``plants.IdealForceActuator``). K's continuous command map is declared
  (``ContinuousDynamics.output_C``), so the harness applies ``u(t)`` without
  a hold and the real plant *is* the K-P_m loop: reference the independent
  lsim of that loop (below), measured 1.4e-13 (NumPy, exact step map) and
  1.0e-11 at dt = 1e-4 s / 6.1e-13 at 5e-5 s (CasADi RK4, 4th order)
  relative, with the controller at every step or at 1 kHz alike; bounds
  1e-9 and 1e-8.
* The held path of the same device (the map removed, as for a controller
  that declares none: ``c_nom v_def(t) + u`` with ``u`` held). Reference 1: the
  real plant must *be* ``P_m`` under the command it received --
  ``scipy.signal.lsim`` of ``linear_model(c_nom)`` by superposition (road
  with linear interpolation, the logged command with ``interp=False``,
  zero-order hold); measured 3e-14 (NumPy) and 7e-12 (CasADi RK4) relative,
  bound 1e-9. Reference 2: the independent lsim of the K-P_m loop (above),
  where ``P_m`` sees K's output continuously while the real plant gets it
  sampled and held over each step: the only difference is that hold, a
  first-order error in ``dt`` (measured 1.450e-3 at dt = 1e-4 s, 7.249e-4
  at 5e-5 s, 1.450e-4 at 1e-5 s, both engines), so the test requires the
  ratio 2 +- 5 % on halving dt (the following is exact in the limit) and the
  paper's bounds to be >= 100x worse (measured 1.40).
* Discrete (Tustin / ZOH at 1 kHz) against continuous K: measured on the
  Figure 5 stand-in road, 5 s: RMS acceleration 3.346 vs 3.338 m/s^2
  (0.25 %), absorbed power 6.628 vs 6.631 W (0.05 %). Tolerance: 2 % on
  every comfort, road-holding and travel metric (the sampling delay of one
  period at 1 kHz shifts the 1.4 Hz body mode phase by 0.5 degree).
* Engines: same loop, two integrators (RK4 / matrix exponential); histories
  agree to 1e-6 of each signal's RMS, as in tests/test_harness.py.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal

import controllers
from controllers.hinf import HinfDirect, HinfModelFollowing, build_hinf, record_from_design
from experiments.harness import SimulationCase, simulate
from experiments.metrics import ride_metrics
from plants import IdealForceActuator, MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump, paper_figure5_road
from synthesis.design import shipped_design, synthesize
from synthesis.export import ControllerRecord, save_controller

CAR = QuarterCar.paper()
DAMPER = SemiActiveDamper.paper()
BUMP = CosineBump(0.05, 3.0, 1.0, 10.0)  # 5 cm, 3 m bump reached at t = 0.1 s
WEIGHTS = shipped_design("quarter_car")


@pytest.fixture(scope="module")
def design():
    return synthesize(WEIGHTS)


@pytest.fixture(scope="module")
def record(design):
    return record_from_design(design)


def rms(signal: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(signal))))


def model_loop(plant, K: control.StateSpace, c_nom) -> control.StateSpace:
    """Independent closed loop P_m + K (road -> [u; P_m states]) by control.feedback."""
    model = plant.linear_model(c_nom)
    inputs, outputs = list(model.input_labels), list(model.output_labels)
    n_r = len(plant.road_inputs)
    meas = [outputs.index(name) for name in K.input_labels]
    forces = [inputs.index(name) for name in plant.force_inputs]
    order = [list(K.output_labels).index(name) for name in plant.force_inputs]
    # G maps [road; u] to [y_meas; states]; close u = K y with positive feedback.
    C = np.vstack([model.C[meas], np.eye(model.nstates)])
    D = np.vstack([model.D[meas], np.zeros((model.nstates, model.ninputs))])
    G = control.ss(model.A, model.B[:, list(range(n_r)) + forces], C, D[:, list(range(n_r)) + forces])
    K_ordered = control.ss(K.A, K.B, K.C[order], K.D[order])
    n_y = len(meas)
    # lft with y = first n_y outputs of G, u = last inputs; outputs: u and the states
    G_aug = control.ss(G.A, G.B, np.vstack([np.zeros((len(forces), G.nstates)), G.C]),
                       np.vstack([np.hstack([np.zeros((len(forces), n_r)), np.eye(len(forces))]), G.D]))
    # reorder outputs so that measurements come last, as lft expects
    rows = list(range(len(forces))) + list(range(len(forces) + n_y, G_aug.noutputs)) + \
        list(range(len(forces), len(forces) + n_y))
    G_aug = control.ss(G_aug.A, G_aug.B, G_aug.C[rows], G_aug.D[rows])
    return G_aug.lft(K_ordered, len(forces), n_y)


def command_of(result, controller) -> np.ndarray:
    """K's force u at every step, from the logged demand c_nom v_def + u."""
    v_def = np.column_stack([result.outputs[name] for name in result.case.plant.corner_signals("v_def")])
    return result.force_demand - controller.nominal_damping[None, :] * v_def


# -- the paper's scheme: K runs with the unconstrained model --------------------------------------
@pytest.mark.parametrize("engine", ["numpy", "casadi"])
def test_model_following_command_is_the_unconstrained_loop(engine, record, design):
    controller = build_hinf(CAR, DAMPER, controller=record)
    case = SimulationCase(CAR, DAMPER, controller, BUMP, duration=0.5, controller_dt=None)
    result = simulate(case, engine=engine)[0]
    loop = model_loop(CAR, design.K, design.c_nom)
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
    u_reference = y[:, 0]
    u = command_of(result, controller)[:, 0]
    assert rms(u_reference) > 100.0  # the bump makes K act (hundreds of newtons)
    np.testing.assert_allclose(u, u_reference, rtol=0, atol=1e-8 * np.max(np.abs(u_reference)))
    # ... and the real plant does feel the damper bounds: it does not follow the model
    model_states = y[:, 1:]
    assert np.max(np.abs(result.states - model_states)) > 1e-3 * np.max(np.abs(model_states))


def test_model_following_solves_the_algebraic_loop_of_an_acceleration_measurement():
    # K measuring a_s (which depends on u directly) and with feedthrough D_K: u appears on both
    # sides of u = C_K x_K + D_K y(u). control.interconnect refuses such loops; the controller
    # solves it, and the independent lft reference (python-control's LFT formula) agrees.
    import yaml
    from synthesis.design import design_from_dict

    data = yaml.safe_load(WEIGHTS.read_text())
    data["measurements"].append({"output": "a_s", "noise": {"constant": 0.05}})
    design = synthesize(design_from_dict(data))
    # hinfsyn returns a strictly proper K when D11 = 0 (Dk = 0 loses nothing there, DGKF 1989),
    # so the feedthrough on a_s this test needs is added by hand (0.05 N per m/s^2)
    import dataclasses
    K = design.K
    D_ff = np.asarray(K.D, dtype=float).copy()
    D_ff[0, list(K.input_labels).index("a_s")] += 0.05
    K_ff = control.ss(K.A, K.B, K.C, D_ff, inputs=list(K.input_labels), outputs=list(K.output_labels),
                      name="K")
    design = dataclasses.replace(design, result=dataclasses.replace(design.result, K=K_ff))
    model = CAR.linear_model(design.c_nom)
    D_yu = model.D[list(model.output_labels).index("a_s"), list(model.input_labels).index("u")]
    # a real algebraic loop: its gain is small (~5e-6 here) but ignoring it errs by that much,
    # 500 times the tolerance below
    assert np.max(np.abs(design.K.D)) * abs(D_yu) > 1e-6
    controller = build_hinf(CAR, DAMPER, controller=record_from_design(design))
    result = simulate(SimulationCase(CAR, DAMPER, controller, BUMP, duration=0.5, controller_dt=None),
                      engine="numpy")[0]
    loop = model_loop(CAR, design.K, design.c_nom)
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
    np.testing.assert_allclose(command_of(result, controller)[:, 0], y[:, 0], rtol=0,
                               atol=1e-8 * np.max(np.abs(y[:, 0])))


def test_model_following_ignores_the_real_plant(record):
    # K never sees the real car: another damper range changes the car's motion, not K's command.
    soft = SemiActiveDamper(c_min=500.0, c_max=8000.0)
    results = [simulate(SimulationCase(CAR, damper, build_hinf(CAR, damper, controller=record), BUMP,
                                       duration=0.5))[0] for damper in (DAMPER, soft)]
    commands = [command_of(r, r.case.controller)[::10, 0] for r in results]  # at the 1 kHz samples
    np.testing.assert_allclose(commands[0], commands[1], rtol=0, atol=1e-9 * np.max(np.abs(commands[0])))
    assert rms(results[0].outputs["a_s"] - results[1].outputs["a_s"]) > 0.01 * rms(results[0].outputs["a_s"])


def test_model_plant_keeps_the_nominal_model_for_a_different_real_plant(record, design):
    # A heavier real car (the 6-axle inertia band of `reproduce` does the same): P_m stays the
    # design model, so K's command is that of the nominal loop, independent of the real car.
    import dataclasses

    heavy = dataclasses.replace(CAR, sprung_mass=2600.0, name="heavy")
    controller = HinfModelFollowing(heavy, DAMPER, record, model_plant=CAR)
    result = simulate(SimulationCase(heavy, DAMPER, controller, BUMP, duration=0.5, controller_dt=None))[0]
    loop = model_loop(CAR, design.K, design.c_nom)
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
    np.testing.assert_allclose(command_of(result, controller)[:, 0], y[:, 0], rtol=0,
                               atol=1e-8 * np.max(np.abs(y[:, 0])))
    with pytest.raises(ValueError, match="model_plant must have"):
        HinfModelFollowing(CAR, DAMPER, record, model_plant=MultiAxleVehicle.paper_six_axle())


def relative_state_error(states: np.ndarray, reference: np.ndarray) -> float:
    """Largest state error, each state relative to its largest magnitude."""
    return float(np.max(np.abs(states - reference) / np.max(np.abs(reference), axis=0)))


@pytest.mark.parametrize("engine, bound", [("numpy", 1e-9), ("casadi", 1e-8)])
@pytest.mark.parametrize("controller_dt", [None, 1e-3])
def test_without_bounds_the_real_plant_is_the_model_loop(engine, bound, controller_dt, record, design):
    # Issue 5: with the damper bounds removed the real plant follows the unconstrained model exactly.
    ideal = IdealForceActuator()
    controller = build_hinf(CAR, ideal, controller=record)
    assert controller.continuous.has_output  # K's u = C z + D r is declared continuous
    result = simulate(SimulationCase(CAR, ideal, controller, BUMP, duration=0.6, controller_dt=controller_dt),
                      engine=engine)[0]
    loop = model_loop(CAR, design.K, design.c_nom)
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
    assert rms(y[:, 0]) > 100.0
    assert relative_state_error(result.states, y[:, 1:]) < bound
    np.testing.assert_allclose(command_of(result, controller)[:, 0], y[:, 0], rtol=0,
                               atol=bound * np.max(np.abs(y[:, 0])))
    np.testing.assert_array_equal(result.damping, design.c_nom)


def held_command_controller(plant, damper, record):
    """The model-following controller with its continuous command map removed: the harness holds u."""
    import dataclasses

    controller = build_hinf(plant, damper, controller=record)
    controller.continuous = dataclasses.replace(controller.continuous, output_C=None, output_D=None)
    return controller


# the NumPy engine takes ~9 s here (the CasADi one ~1 s); the engines' agreement is tested elsewhere
@pytest.mark.parametrize("engine", [pytest.param("numpy", marks=pytest.mark.slow), "casadi"])
def test_without_bounds_a_held_command_follows_the_model_to_first_order(engine, record, design):
    ideal = IdealForceActuator()
    loop = model_loop(CAR, design.K, design.c_nom)
    model = CAR.linear_model(design.c_nom)
    n = model.nstates
    errors = {}
    for dt in (1e-4, 5e-5):
        controller = held_command_controller(CAR, ideal, record)
        result = simulate(SimulationCase(CAR, ideal, controller, BUMP, duration=0.6, dt=dt, controller_dt=None),
                          engine=engine)[0]
        np.testing.assert_array_equal(result.damping, design.c_nom)  # the nominal damper, no clip, no guard
        u = command_of(result, controller)[:, 0]
        np.testing.assert_allclose(result.force[:, 0], design.c_nom * result.outputs["v_def"] + u,
                                   rtol=1e-12, atol=1e-9)
        # Reference 1: the real plant is P_m driven by the road and the command it received
        system = lambda column: (model.A, model.B[:, [column]], np.eye(n), np.zeros((n, 1)))  # noqa: E731
        held_model = (scipy.signal.lsim(system(0), result.road[:, 0], result.t)[2]
                      + scipy.signal.lsim(system(1), u, result.t, interp=False)[2])
        assert relative_state_error(result.states, held_model) < 1e-9
        # Reference 2: the K-P_m loop, whose u is continuous
        _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
        errors[dt] = relative_state_error(result.states, y[:, 1:])
    assert errors[1e-4] < 2e-3, errors
    assert errors[1e-4] / errors[5e-5] == pytest.approx(2.0, rel=0.05), errors  # first order: the hold only
    # with the paper's damper bounds the real plant does not follow the model
    bounded = simulate(SimulationCase(CAR, DAMPER, build_hinf(CAR, DAMPER, controller=record), BUMP, duration=0.6,
                                      controller_dt=None), engine=engine)[0]
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), bounded.road, bounded.t)
    assert relative_state_error(bounded.states, y[:, 1:]) > 100 * errors[1e-4]


@pytest.mark.parametrize("scheme", ["model_following", "direct"])
def test_realized_damping_stays_within_the_bounds(scheme, record):
    controller = build_hinf(CAR, DAMPER, controller=record, scheme=scheme)
    result = simulate(SimulationCase(CAR, DAMPER, controller, paper_figure5_road(), duration=5.0))[0]
    assert np.all(result.damping >= DAMPER.c_min) and np.all(result.damping <= DAMPER.c_max)
    # the bounds are really met (else this test could not fail): K asks for more than the damper can do
    assert np.mean(result.damping == DAMPER.c_min) > 0.01
    assert np.mean(result.damping == DAMPER.c_max) > 0.001
    demand = result.force_demand[:, 0]
    realizable = DAMPER.realizable_force(demand, result.outputs["v_def"])
    assert np.mean(np.abs(realizable - demand) > 1.0) > 0.01  # the demand is often not realizable


# -- discrete against continuous K ----------------------------------------------------------------
@pytest.mark.parametrize("scheme", ["model_following", "direct"])
@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_discrete_controller_at_1khz_is_close_to_continuous(scheme, method, record):
    road = paper_figure5_road()
    continuous = build_hinf(CAR, DAMPER, controller=record, scheme=scheme)
    discrete = build_hinf(CAR, DAMPER, controller=record, scheme=scheme, discretize=method, sample_time=1e-3)
    assert discrete.n_states == record.nstates + (4 if scheme == "model_following" else 0)
    assert discrete.continuous is None and continuous.continuous is not None
    results = simulate([SimulationCase(CAR, DAMPER, k, road, duration=5.0, controller_dt=1e-3)
                        for k in (continuous, discrete)])
    a, b = (ride_metrics(r) for r in results)
    for name in ("rms_accel", "absorbed_power_paper", "wk_rms", "rms_tire_force_ratio", "max_travel"):
        assert b[name] == pytest.approx(a[name], rel=2e-2), name


def test_discrete_controller_refuses_another_sample_rate(record):
    controller = build_hinf(CAR, DAMPER, controller=record, discretize="tustin", sample_time=1e-3)
    with pytest.raises(ValueError, match="controller_dt"):
        simulate(SimulationCase(CAR, DAMPER, controller, BUMP, duration=0.1, controller_dt=2e-3))


# -- engines ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("scheme,discretize", [("model_following", None), ("model_following", "tustin"),
                                               ("direct", None), ("direct", "tustin")])
def test_engines_agree(scheme, discretize, record):
    controller = build_hinf(CAR, DAMPER, controller=record, scheme=scheme, discretize=discretize)
    case = SimulationCase(CAR, DAMPER, controller, BUMP, duration=0.4)
    compiled, reference = (simulate(case, engine=engine)[0] for engine in ("casadi", "numpy"))
    for name, signal in reference.outputs.items():
        scale = rms(signal)
        if scale > 0:
            assert np.max(np.abs(compiled.outputs[name] - signal)) < 1e-6 * scale, name
    assert np.max(np.abs(compiled.damping - reference.damping)) < 1e-6 * rms(reference.damping)


# -- one controller for every corner of a vehicle ---------------------------------------------------
def skyhook_like_record(vehicle, reverse=False) -> ControllerRecord:
    """A small MIMO K for the 6-axle vehicle: u_i = -g (v_def_i - mean over corners) through a 20 rad/s lag."""
    n = vehicle.n_corners
    gain = 2000.0 * (np.eye(n) - np.full((n, n), 1.0 / n) * 0.5)
    A, B, C = -20.0 * np.eye(n), 20.0 * np.eye(n), -gain
    outputs = list(vehicle.force_inputs)
    if reverse:  # outputs in another order than the plant's inputs: must be matched by name
        C, outputs = C[::-1], outputs[::-1]
    return ControllerRecord(A=A, B=B, C=C, D=np.zeros((n, n)), input_names=vehicle.corner_signals("v_def"),
                            output_names=outputs, c_nom=5000.0, plant_name=vehicle.name)


# the NumPy engine takes ~7 s on this 2-axle vehicle; the CasADi run checks the same property by default
@pytest.mark.parametrize("engine", ["casadi", pytest.param("numpy", marks=pytest.mark.slow)])
def test_one_controller_for_all_corners_of_a_vehicle(engine):
    vehicle = MultiAxleVehicle.paper_six_axle()
    road = CosineBump(0.04, 2.0, 1.0, 10.0, track="left")
    record = skyhook_like_record(vehicle)
    controller = build_hinf(vehicle, DAMPER, controller=record)
    result = simulate(SimulationCase(vehicle, DAMPER, controller, road, duration=0.3, controller_dt=None),
                      engine=engine)[0]
    loop = model_loop(vehicle, record.to_statespace(), 5000.0)
    _, y, _ = scipy.signal.lsim((loop.A, loop.B, loop.C, loop.D), result.road, result.t)
    u_reference = y[:, :vehicle.n_corners]
    np.testing.assert_allclose(command_of(result, controller), u_reference, rtol=0,
                               atol=1e-8 * np.max(np.abs(u_reference)))
    # outputs given in another order are matched by name
    reversed_controller = build_hinf(vehicle, DAMPER, controller=skyhook_like_record(vehicle, reverse=True))
    np.testing.assert_array_equal(reversed_controller.parameters()["C"], controller.parameters()["C"])


# -- sources: files, weights, registry --------------------------------------------------------------
@pytest.mark.parametrize("extension", [".json", ".npz", ".mat", ".yaml"])
def test_loads_every_exported_format(extension, design, tmp_path):
    path = tmp_path / f"K{extension}"
    save_controller(path, design)
    from_file = build_hinf(CAR, DAMPER, controller=path)
    from_design = build_hinf(CAR, DAMPER, controller=record_from_design(design))
    assert from_file.gamma == design.gamma and from_file.certified_norm == design.certified_norm
    np.testing.assert_array_equal(from_file.continuous.A, from_design.continuous.A)
    np.testing.assert_array_equal(from_file.parameters()["C"], from_design.parameters()["C"])
    np.testing.assert_array_equal(from_file.nominal_damping, [design.c_nom])


def test_registry_builds_hinf_from_a_weights_file():
    assert "hinf" in controllers.available()
    controller = controllers.build("hinf", {"design": str(WEIGHTS), "scheme": "direct",
                                            "discretize": "zoh"}, CAR, DAMPER)
    assert isinstance(controller, HinfDirect) and controller.sample_time == 1e-3
    assert isinstance(controllers.build("hinf", {"design": str(WEIGHTS)}, CAR, DAMPER), HinfModelFollowing)
    by_name = controllers.build("hinf", {"design": "quarter_car"}, CAR, DAMPER)  # a shipped design by name
    assert by_name.record.weights_sha256 == controller.record.weights_sha256
    assert controller.gamma > 0 and controller.certified_norm <= controller.gamma * 1.001


def test_experiment_yaml_can_include_hinf():
    from experiments.config import build_experiment, validate_experiment

    config = validate_experiment({
        "name": "with_hinf", "vehicles": [{"kind": "quarter_car"}], "roads": [{"kind": "paper_figure5"}],
        "controllers": [{"name": "hinf", "params": {"design": str(WEIGHTS), "discretize": "tustin"},
                         "label": "Hinf"}],
        "simulation": {"duration": 0.2}})
    built = build_experiment(config)
    assert isinstance(built.controllers[0].controller, HinfModelFollowing)


@pytest.mark.parametrize("params,match", [
    ({}, "exactly one of 'design'"),
    ({"design": str(WEIGHTS), "controller": "K.json"}, "exactly one of 'design'"),
    ({"design": str(WEIGHTS), "scheme": "clipped"}, "scheme must be one of"),
    ({"design": str(WEIGHTS), "discretize": "euler"}, "discretize must be"),
    ({"design": str(WEIGHTS), "sample_time": -1.0}, "sample_time"),
    ({"design": "no/such/file.yaml"}, "cannot read the weights file"),
    ({"controller": "no/such/K.json"}, "no such controller file"),
    ({"design": str(WEIGHTS), "nominal_damping": -5.0}, "nominal_damping"),
])
def test_bad_parameters_raise(params, match):
    with pytest.raises(ValueError, match=match):
        controllers.build("hinf", params, CAR, DAMPER)


def test_a_folder_named_like_a_shipped_design_does_not_shadow_it(tmp_path, monkeypatch):
    # found running `semiactive bound` in a folder holding `semiactive run -o six_axle_tuned_direct`'s
    # output: "cannot read the weights file 'six_axle_tuned_direct': Is a directory"
    from controllers.hinf import resolve_record
    from synthesis import shipped_design

    monkeypatch.chdir(tmp_path)
    (tmp_path / "quarter_car").mkdir()
    by_name = resolve_record(design="quarter_car")
    by_path = resolve_record(design=str(shipped_design("quarter_car")))
    assert np.array_equal(by_name.to_statespace().A, by_path.to_statespace().A)


def test_controller_for_another_plant_raises():
    vehicle = MultiAxleVehicle.paper_six_axle()
    with pytest.raises(ValueError, match="damper-force inputs"):
        build_hinf(CAR, DAMPER, controller=skyhook_like_record(vehicle))


def test_discrete_file_with_discretize_raises(design):
    discrete = ControllerRecord.from_statespace(control.sample_system(design.K, 1e-3, method="bilinear"),
                                                c_nom=5000.0)
    with pytest.raises(ValueError, match="already discrete"):
        build_hinf(CAR, DAMPER, controller=discrete, discretize="tustin")
    controller = build_hinf(CAR, DAMPER, controller=discrete)
    assert controller.sample_time == 1e-3 and controller.n_states == design.K.nstates + 4


def test_record_without_nominal_damping_raises(design):
    bare = ControllerRecord.from_statespace(design.K)
    with pytest.raises(ValueError, match="no c_nom"):
        build_hinf(CAR, DAMPER, controller=bare)
    assert build_hinf(CAR, DAMPER, controller=bare, nominal_damping=5000.0).nominal_damping[0] == 5000.0
