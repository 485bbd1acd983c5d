"""Simulation harness: against scipy's lsim, engine against engine, semantics of hold and lag.

Reference values and their sources
----------------------------------
* Passive runs are held against ``scipy.signal.lsim`` of
  ``QuarterCar.linear_model(c)`` (an independent exact first-order-hold
  discretisation). The harness holds the damper *coefficient* over a step
  and the road linear in between, so for a constant coefficient both solve
  the same LTI problem: the CasADi engine with RK4 (error ~(|lambda| dt)^5
  per step, |lambda| dt = 0.006 here, so ~1e-10 globally) and the NumPy
  engine exactly. 1e-6 relative is therefore a loose bound.
* Engine against engine: two integration methods (RK4 vs matrix
  exponential) of the same sampled loop. Switching laws take the same
  decisions as long as no switching function is within ~1e-9 of zero at a
  sample; histories are compared up to the first sample whose commanded
  coefficient differs (there are none on these roads) with tolerance 1e-6
  relative to the RMS of each signal, which leaves two decades above the
  RK4 error.
* First-order lag: the exact solution c(t) = c1 + (c0 - c1) exp(-t / tau)
  of tau dc/dt = c1 - c (analytic).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

import controllers
from controllers.base import ContinuousDynamics, Controller, ControllerOutput
from experiments.harness import SimulationCase, simulate
from experiments.harness import casadi_engine
from plants import IdealForceActuator, MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump, ISO8608Road

CAR = QuarterCar.paper()
DAMPER = SemiActiveDamper.paper()
#: Random road whose wavelengths are >= 1 m (<= 10 Hz at 10 m/s): the band
#: where semi-active comfort laws act (DESIGN.md §5 ISO 8608 class C).
ROAD = ISO8608Road(road_class="C", speed=10.0, seed=1, n_max=1.0)
ALL_LAWS = ("passive", "skyhook", "skyhook_continuous", "groundhook", "hybrid", "add", "pdd", "sh_add")


def rms(signal: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(signal))))


def case_for(law: str, params=None, plant=CAR, damper=DAMPER, road=ROAD, **options) -> SimulationCase:
    controller = controllers.build(law, params or {}, plant, damper)
    return SimulationCase(plant, damper, controller, road, **{"duration": 1.0, **options})


# -- correctness against an independent solver -------------------------------------------------
@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_passive_matches_scipy_lsim(engine):
    case = case_for("passive", {"c": 5000.0}, duration=2.0)
    result = simulate(case, engine=engine)[0]
    model = CAR.linear_model(5000.0)
    inputs = np.column_stack([result.road[:, 0], np.zeros(result.t.size)])
    _, y, x = scipy.signal.lsim((model.A, model.B, model.C, model.D), inputs, result.t)
    a_lsim = y[:, model.output_labels.index("a_s")]
    assert rms(result.outputs["a_s"]) == pytest.approx(rms(a_lsim), rel=1e-6)
    for i, name in enumerate(model.output_labels):
        scale = max(rms(y[:, i]), 1e-300)
        assert np.max(np.abs(result.outputs[name] - y[:, i])) < 1e-6 * scale, name
    np.testing.assert_allclose(result.states, x, atol=1e-6 * np.max(np.abs(x)))
    np.testing.assert_array_equal(result.damping, 5000.0)
    np.testing.assert_allclose(result.force[:, 0], 5000.0 * result.outputs["v_def"], rtol=1e-12, atol=0)


def _first_command_mismatch(a, b) -> int:
    mismatch = np.flatnonzero(np.any(np.abs(a.damping_command - b.damping_command) > 1e-6 * DAMPER.c_max, axis=1))
    return int(mismatch[0]) if mismatch.size else a.t.size


def _assert_engines_agree(compiled, reference, min_agreeing_fraction=0.5):
    stop = _first_command_mismatch(compiled, reference)
    assert stop >= min_agreeing_fraction * compiled.t.size, f"commands diverge at t={compiled.t[min(stop, compiled.t.size - 1)]}"
    for name, signal in reference.outputs.items():
        scale = rms(signal)
        if scale == 0.0:
            continue
        error = np.max(np.abs(compiled.outputs[name][:stop] - signal[:stop]))
        assert error < 1e-6 * scale, (name, error, scale)
    scale = rms(reference.damping)
    assert np.max(np.abs(compiled.damping[:stop] - reference.damping[:stop])) < 1e-6 * scale


@pytest.mark.parametrize("name", ALL_LAWS)
def test_engines_agree_quarter_car(name):
    case = case_for(name, duration=0.6)
    compiled = simulate(case, engine="casadi")[0]
    reference = simulate(case, engine="numpy")[0]
    _assert_engines_agree(compiled, reference)


def test_engines_agree_add_with_delayed_acceleration():
    case = case_for("add", {"acceleration_delay": 1}, duration=0.4)
    _assert_engines_agree(simulate(case)[0], simulate(case, engine="numpy")[0])


@pytest.mark.parametrize("name", ["add", "pdd", "skyhook"])
def test_engines_agree_six_axle(name):
    vehicle = MultiAxleVehicle.paper_six_axle()
    road = ISO8608Road(road_class="C", speed=10.0, seed=3, n_max=1.0, right_track="independent")
    case = case_for(name, plant=vehicle, road=road, duration=0.3)
    compiled = simulate(case, engine="casadi")[0]
    reference = simulate(case, engine="numpy")[0]
    _assert_engines_agree(compiled, reference)
    # every corner runs its own law: the corners do not all switch together
    assert len({tuple(column) for column in compiled.damping_command.T}) > 1


# -- physics sign checks (the paper's qualitative findings) -----------------------------------
def test_add_and_skyhook_beat_passive_on_random_road():
    cases = [case_for(name, duration=5.0) for name in ("passive", "add", "skyhook")]
    passive, add, skyhook = (rms(r.outputs["a_s"]) for r in simulate(cases))
    # Passive uses the paper's 5000 N s/m; both laws should cut RMS body acceleration.
    assert add < 0.9 * passive
    assert skyhook < 0.9 * passive


def _longest_run(mask: np.ndarray) -> int:
    best = count = 0
    for value in mask:
        count = count + 1 if value else 0
        best = max(best, count)
    return best


def test_pdd_has_intervals_of_zero_body_acceleration():
    # Paper Figure 7: when the balancing case -k_s x_def / v_def holds, the body
    # sees no suspension force. Sampled every step so the balance is kept.
    results = simulate([case_for(name, duration=3.0, controller_dt=None) for name in ("pdd", "passive", "add")])
    pdd, passive, add = results
    scale = rms(passive.outputs["a_s"])
    zero = np.abs(pdd.outputs["a_s"]) < 1e-6 * scale
    assert zero.mean() > 0.1
    assert _longest_run(zero) * pdd.case.dt > 0.02  # intervals of tens of ms, not isolated samples
    for other in (passive, add):
        assert (np.abs(other.outputs["a_s"]) < 1e-6 * scale).mean() < 0.01


@pytest.mark.parametrize("bandwidth", [None, 15.0])
def test_damping_within_damper_range(bandwidth):
    damper = SemiActiveDamper.paper(bandwidth_hz=bandwidth)
    results = simulate([case_for(name, damper=damper, duration=1.0) for name in ALL_LAWS])
    for result in results:
        assert np.all(result.damping >= damper.c_min) and np.all(result.damping <= damper.c_max), result.case.name
        assert np.all(result.damping_command >= damper.c_min)
        assert np.all(result.damping_command <= damper.c_max)


# -- semantics of the sampled loop ---------------------------------------------------------------
class StepCommand(Controller):
    """Test controller: c_low before ``switch_time``, c_high from then on."""

    name = "step_command"

    def __init__(self, plant, damper, switch_time, c_low, c_high):
        super().__init__(plant, damper)
        self.switch_time, self.c_low, self.c_high = switch_time, c_low, c_high

    def structure_key(self):
        return super().structure_key() + (self.switch_time, self.c_low, self.c_high)

    def update(self, ops, params, state, measurement):
        on = measurement.time >= self.switch_time - 1e-12
        return ControllerOutput(command=ops.where(on, self.c_high, self.c_low) + 0.0 * measurement.damping,
                                state=state)


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_bandwidth_limited_damper_is_first_order_lag(engine):
    damper = SemiActiveDamper.paper(bandwidth_hz=10.0)
    switch = 0.05
    controller = StepCommand(CAR, damper, switch, damper.c_min, damper.c_max)
    case = SimulationCase(CAR, damper, controller, ROAD, duration=0.2)
    result = simulate(case, engine=engine)[0]
    after = result.t >= switch - 1e-12
    assert np.all(result.damping[~after] == damper.c_min)
    # Exact lag solution; the value reached at t_k + dt acts over [t_k, t_k + dt)
    # (controllers.base / experiments.harness.loop).
    elapsed = result.t[after] - switch + case.dt
    expected = damper.c_max + (damper.c_min - damper.c_max) * np.exp(-elapsed / damper.time_constant)
    np.testing.assert_allclose(result.damping[after, 0], expected, rtol=1e-12)
    np.testing.assert_array_equal(result.damping_command[after], damper.c_max)
    # about one time constant after the switch the lag has covered 1 - 1/e of the step
    k = np.searchsorted(result.t, switch + damper.time_constant - case.dt)
    covered = (result.damping[k, 0] - damper.c_min) / (damper.c_max - damper.c_min)
    assert covered == pytest.approx(1 - np.exp(-1), abs=case.dt / damper.time_constant)


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_controller_sample_and_hold(engine):
    case = case_for("add", duration=0.5, controller_dt=2e-3)
    result = simulate(case, engine=engine)[0]
    changes = np.flatnonzero(np.any(np.diff(result.damping_command, axis=0) != 0, axis=1)) + 1
    assert changes.size > 10  # ADD switches often on this road
    assert np.all(changes % 20 == 0)  # only at the 2 ms sample instants (20 steps of 0.1 ms)


def test_controller_every_step_when_controller_dt_is_none():
    result = simulate(case_for("add", duration=0.5, controller_dt=None))[0]
    changes = np.flatnonzero(np.any(np.diff(result.damping_command, axis=0) != 0, axis=1)) + 1
    assert np.any(changes % 10 != 0)


class ForceThroughNominal(Controller):
    """Force-commanding test controller with a continuous state.

    ``x_c`` integrates ``v_def`` (so it equals ``x_def`` when both start at 0)
    and the added force is ``gain * (x_c - x_def)``: zero if the harness
    integrates the controller state correctly, in which case the damper must
    realize exactly the nominal coefficient.
    """

    name = "force_through_nominal"
    command = "force"

    def __init__(self, plant, damper, c_nominal, gain):
        super().__init__(plant, damper)
        self.nominal_damping = np.full(plant.n_corners, c_nominal)
        self.continuous = ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("v_def",))
        self.gain = gain

    def parameters(self):
        return {"gain": np.array([self.gain])}

    def update(self, ops, params, state, measurement):
        error = measurement.continuous_state - measurement.corner("x_def")
        return ControllerOutput(command=params["gain"] * error, state=state)


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_force_command_and_continuous_controller_state(engine):
    controller = ForceThroughNominal(CAR, DAMPER, c_nominal=5000.0, gain=1e8)
    case = SimulationCase(CAR, DAMPER, controller, ROAD, duration=0.5)
    result = simulate(case, engine=engine)[0]
    passive = simulate(case_for("passive", {"c": 5000.0}, duration=0.5), engine=engine)[0]
    # an integration error of 1e-11 m in x_c would move c by > 1 N s/m where |v_def| ~ 1e-3 m/s
    np.testing.assert_allclose(result.damping, 5000.0, atol=1.0)
    np.testing.assert_allclose(result.outputs["a_s"], passive.outputs["a_s"], atol=1e-6 * rms(passive.outputs["a_s"]))
    np.testing.assert_allclose(result.force_demand[:, 0], 5000.0 * result.outputs["v_def"],
                               atol=1e-3 * np.max(np.abs(result.force_demand)))


class RoadIntegral(Controller):
    """Test controller: x_c integrates the road; the command reveals x_c at every sample."""

    name = "road_integral"

    def __init__(self, plant, damper):
        super().__init__(plant, damper)
        self.continuous = ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=tuple(plant.road_inputs))

    def update(self, ops, params, state, measurement):
        return ControllerOutput(command=5.0e4 + 1.0e6 * measurement.continuous_state, state=state)


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_continuous_state_sees_road_between_samples(engine):
    # With the road linear between samples its exact integral is the
    # trapezoid rule (analytic), which x_c must reproduce at every sample.
    damper = SemiActiveDamper(c_min=0.0, c_max=1.0e5)
    case = SimulationCase(CAR, damper, RoadIntegral(CAR, damper), ROAD, duration=0.3)
    result = simulate(case, engine=engine)[0]
    integral = scipy.integrate.cumulative_trapezoid(result.road[:, 0], result.t, initial=0.0)
    samples = np.arange(0, result.t.size, case.steps_per_sample)
    seen = (result.damping_command[samples, 0] - 5.0e4) / 1.0e6
    np.testing.assert_allclose(seen, integral[samples], rtol=0, atol=1e-12 * np.max(np.abs(integral)) + 1e-16)


# -- batches ----------------------------------------------------------------------------------
def test_batch_matches_single_runs_and_compiles_once():
    casadi_engine._CACHE.clear()
    roads = [ISO8608Road(road_class="C", speed=speed, seed=seed, n_max=1.0)
             for speed, seed in ((8.0, 1), (12.0, 2), (16.0, 3))]
    gains = [2.0e4, 3.0e4, 4.0e4]
    cases = [case_for("skyhook_continuous", {"c_sky": g}, road=r, duration=0.5) for g, r in zip(gains, roads)]
    batch = simulate(cases)
    assert len(casadi_engine._CACHE) == 1  # one structure: compiled once, mapped over the cases
    for case, result in zip(cases, batch):
        assert result.case is case
        single = simulate(case, engine="numpy")[0]
        _assert_engines_agree(result, single)


def test_threaded_map_equals_case_by_case():
    # different durations on purpose: the mapped calls pad to the longest case
    cases = [case_for("add", road=ISO8608Road(road_class="D", speed=9.0 + k, seed=k, n_max=1.0), duration=d)
             for k, d in enumerate((0.3, 0.45, 0.2))]
    one_by_one = simulate(cases)
    threaded = simulate(cases, threads=2)
    for a, b in zip(one_by_one, threaded):
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.damping_command, b.damping_command)


def test_bump_road_and_result_shapes():
    vehicle = MultiAxleVehicle.paper_six_axle()
    bump = CosineBump(height=0.05, length=2.0, position=0.5, speed=10.0)
    result = simulate(case_for("pdd", plant=vehicle, road=bump, duration=0.6))[0]
    n_t = 6001
    assert result.t.shape == (n_t,)
    assert result.states.shape == (n_t, vehicle.linear_model(0).nstates)
    assert set(result.outputs) == set(vehicle.linear_model(0).output_labels)
    for field in ("damping", "damping_command", "force_demand", "force", "road"):
        assert getattr(result, field).shape == (n_t, vehicle.n_corners), field
    # the rear axle (3.6 m behind) meets the bump 0.36 s after the front one
    delay = (np.argmax(result.road[:, -1] > 0) - np.argmax(result.road[:, 0] > 0)) * result.case.dt
    assert delay == pytest.approx(0.36, abs=2e-4)
    with pytest.raises(ValueError):
        result.states[0, 0] = 1.0  # frozen histories


# -- validation ---------------------------------------------------------------------------------
@pytest.mark.parametrize("field, value", [
    ("duration", 0.0), ("duration", -1.0), ("duration", float("nan")), ("duration", "long"),
    ("duration", 1.00005), ("dt", 0.0), ("dt", -1e-4), ("controller_dt", 1.5e-4), ("controller_dt", 0.0),
    ("controller_dt", 5e-5), ("name", ""),
])
def test_bad_case_fields_raise_naming_the_field(field, value):
    options = {"duration": 1.0, field: value}
    with pytest.raises(ValueError, match=field):
        case_for("passive", **options)


def test_bad_objects_raise():
    controller = controllers.build("add", {}, CAR, DAMPER)
    with pytest.raises(ValueError, match="plant"):
        SimulationCase(MultiAxleVehicle.paper_six_axle(), DAMPER, controller, ROAD, duration=1.0)
    with pytest.raises(ValueError, match="damper"):
        SimulationCase(CAR, SemiActiveDamper(c_min=1000.0, c_max=9000.0), controller, ROAD, duration=1.0)
    with pytest.raises(ValueError, match="controller"):
        SimulationCase(CAR, DAMPER, "add", ROAD, duration=1.0)
    with pytest.raises(ValueError, match="road"):
        SimulationCase(CAR, DAMPER, controller, "bumpy", duration=1.0)
    case = SimulationCase(CAR, DAMPER, controller, ROAD, duration=1.0)
    with pytest.raises(ValueError, match="engine"):
        simulate(case, engine="matlab")
    with pytest.raises(ValueError, match="cases"):
        simulate([])
    with pytest.raises(ValueError, match="threads"):
        simulate(case, threads=0)
    with pytest.raises(ValueError, match="jit and threads apply to engine='casadi' only"):
        simulate(case, engine="numpy", jit=True)
    with pytest.raises(ValueError, match="dt"):
        simulate(case_for("add", dt=5e-3, controller_dt=None))


def test_wrong_road_shape_raises():
    class FlatOneWheel:
        name = "flat"

        def wheel_displacements(self, plant, t):
            return np.zeros((len(t), 1))

    vehicle = MultiAxleVehicle.paper_six_axle()
    controller = controllers.build("passive", {}, vehicle, DAMPER)
    case = SimulationCase(vehicle, DAMPER, controller, FlatOneWheel(), duration=0.01)
    with pytest.raises(ValueError, match="road"):
        simulate(case)


# -- compiled C path and the bench command ------------------------------------------------------
@pytest.mark.skipif(not any(__import__("shutil").which(c) for c in ("gcc", "cc", "clang")), reason="no C compiler")
def test_jit_matches_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("SEMIACTIVE_CACHE_DIR", str(tmp_path))
    case = case_for("pdd", duration=0.3)
    compiled = simulate(case, jit=True)[0]
    interpreted = simulate(case)[0]
    np.testing.assert_allclose(compiled.states, interpreted.states, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(compiled.damping, interpreted.damping, rtol=1e-12)
    assert list((tmp_path / "casadi").glob("sim_*.so"))  # kept for the next run


def test_bench_command_targets_and_errors(capsys):
    from experiments.cli import main
    from experiments.commands.bench import BENCH_TARGETS

    assert "sim" in BENCH_TARGETS
    assert main(["bench", "no_such_target"]) == 2
    assert "unknown benchmark target 'no_such_target'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["bench", "sim", "--repeats", "-1"])


def test_bench_synth_random_backoff_is_validated_and_passed_through(capsys, monkeypatch):
    from experiments.benchmarks import synth_family
    from experiments.cli import main

    seen = []
    monkeypatch.setattr(synth_family, "bench_family", lambda **options: seen.append(options) or [])
    for bad in ("-0.01", "nan", "inf", "half"):
        with pytest.raises(SystemExit):
            main(["bench", "synth", "--random", "--backoff", bad])
        assert "--backoff" in capsys.readouterr().err
    assert main(["bench", "synth", "--backoff", "0.005"]) == 2      # not without --random
    assert "--backoff applies only to `bench synth --random`" in capsys.readouterr().err
    assert main(["bench", "sim", "--backoff", "0.005"]) == 2
    assert "not to `bench sim`" in capsys.readouterr().err
    assert seen == []
    assert main(["bench", "synth", "--random", "--backoff", "0.005"]) == 0
    assert "backoff=0.005" in capsys.readouterr().out
    assert main(["bench", "synth", "--random"]) == 0                  # default: hinfsyn's own
    assert seen == [{"backoff": 0.005}, {}]
    # the Python API names the option too (a bad value must not become a per-plant failure)
    monkeypatch.undo()
    for bad in (-1.0, float("nan"), True, "half"):
        with pytest.raises(ValueError, match="backoff must be"):
            synth_family.bench_family(sizes=(2,), classes=("regular",), backoff=bad)
    with pytest.raises(ValueError, match="backoff must be"):
        synth_family.bench_family(sizes=(2,), classes=("regular",), backoff=-0.1)


def test_bench_family_reports_the_controller_pole_that_runs_off_as_the_backoff_shrinks():
    """The trade-off behind the default back-off: as the level nears gamma_opt, I - XY
    becomes singular (Gahinet & Apkarian 1994, the controller order drops at the optimum),
    and the LMI controller gets one pole about 1 / backoff fast. The table's `K pole/P`
    column shows it, and its ||K|| grows with it; the achieved ratio meets the level."""
    from experiments.benchmarks import synth_family

    rows = {bo: synth_family.bench_family(sizes=(2,), classes=("d11",), backoff=bo)[0] for bo in (0.01, 0.002)}
    coarse, fine = rows[0.01], rows[0.002]
    assert coarse.lmi_certified and fine.lmi_certified
    assert 3.0 < fine.lmi_pole_ratio / coarse.lmi_pole_ratio < 8.0          # 1/backoff: 5x
    assert fine.lmi_k_norm > 2.0 * coarse.lmi_k_norm
    assert fine.lmi_norm / fine.lmi_gamma_opt <= 1.002 * (1 + 1e-9)
    assert "K pole/P" in synth_family.format_family([coarse]).splitlines()[0]


@pytest.mark.slow
def test_bench_sim_runs_and_reports_targets(capsys):
    from experiments.cli import main

    status = main(["bench", "sim", "--repeats", "1"])
    out = capsys.readouterr().out
    assert "vs python-control" in out and "overall:" in out
    assert status == (0 if "overall: PASS" in out else 1)


class BlowingUp(Controller):
    """Test controller whose discrete state grows without bound (command -> inf)."""

    name = "blowing_up"

    def __init__(self, plant, damper):
        super().__init__(plant, damper)
        self.n_states = 1

    def update(self, ops, params, state, measurement):
        next_state = 1e200 * state + 1.0
        return ControllerOutput(command=5000.0 + next_state, state=next_state)


class WrongSize(Controller):
    name = "wrong_size"

    def update(self, ops, params, state, measurement):
        return ControllerOutput(command=ops.stack([1.0, 2.0, 3.0]), state=state)


@pytest.mark.filterwarnings("ignore:overflow encountered")
@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_non_finite_command_is_reported(engine):
    from experiments.harness import SimulationDiverged

    case = SimulationCase(CAR, DAMPER, BlowingUp(CAR, DAMPER), ROAD, duration=0.05)
    with pytest.raises(SimulationDiverged, match="controller command became non-finite at t = 0.002"):
        simulate(case, engine=engine)


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_wrong_command_size_raises(engine):
    case = SimulationCase(CAR, DAMPER, WrongSize(CAR, DAMPER), ROAD, duration=0.01)
    with pytest.raises(ValueError, match="command of 3 values"):
        simulate(case, engine=engine)


# -- the unconstrained actuator: plant force c_nom v_def(t) + u, u held -----------------------------
# Reference: scipy.signal.lsim of linear_model(c_nom) by superposition (the model is linear, zero
# initial state): the road response with linear interpolation (first-order hold, as the harness
# assumes) plus the response to the held command u with interp=False (zero-order hold). Both engines
# solve the same LTI problem (NumPy exactly, RK4 to ~1e-10), so 1e-9 relative is a loose bound.
IDEAL = IdealForceActuator()


class RoadForce(Controller):
    """Test force controller: ``u = gain * road`` at each sample, added to ``c_nominal * v_def``."""

    name = "road_force"
    command = "force"

    def __init__(self, plant, damper, c_nominal, gain):
        super().__init__(plant, damper)
        self.nominal_damping = np.full(plant.n_corners, c_nominal)
        self.gain = gain

    def parameters(self):
        return {"gain": np.array([self.gain])}

    def update(self, ops, params, state, measurement):
        return ControllerOutput(command=params["gain"] * measurement.road, state=state)


class AccelerationForce(Controller):
    """Test force controller: ``u = -gain * a_s`` as measured (a_s depends on the force directly)."""

    name = "acceleration_force"
    command = "force"

    def __init__(self, plant, damper, c_nominal, gain):
        super().__init__(plant, damper)
        self.nominal_damping = np.full(plant.n_corners, c_nominal)
        self.gain = gain

    def update(self, ops, params, state, measurement):
        return ControllerOutput(command=-self.gain * measurement.corner("a_s"), state=state)


def _lsim_with_held_force(plant, c_nominal, road, u, t):
    """States of ``plant.linear_model(c_nominal)``: road (n_t, n_corners) linear between samples, u held."""
    model = plant.linear_model(c_nominal)
    n = model.nstates
    states = np.zeros((t.size, n))
    for names, signal, interp in ((plant.road_inputs, road, True), (plant.force_inputs, u, False)):
        columns = [model.input_labels.index(name) for name in names]
        system = (model.A, model.B[:, columns], np.eye(n), np.zeros((n, len(columns))))
        states += scipy.signal.lsim(system, signal, t, interp=interp)[2]
    return states


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_ideal_force_actuator_realizes_nominal_damper_plus_held_force(engine):
    controller = RoadForce(CAR, IDEAL, c_nominal=5000.0, gain=2.0e5)
    case = SimulationCase(CAR, IDEAL, controller, ROAD, duration=1.0)  # controller at 1 kHz, held 10 steps
    result = simulate(case, engine=engine)[0]
    held = result.road[(np.arange(result.t.size) // case.steps_per_sample) * case.steps_per_sample, 0]
    u = 2.0e5 * held
    assert rms(u) > 100.0  # hundreds of newtons: the added force matters
    expected = _lsim_with_held_force(CAR, 5000.0, result.road, u, result.t)
    np.testing.assert_allclose(result.states, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))
    # the result's fields: c is the nominal damper, the force includes the held u
    np.testing.assert_array_equal(result.damping, 5000.0)
    np.testing.assert_array_equal(result.damping_command, 5000.0)
    v_def = result.outputs["v_def"]
    np.testing.assert_allclose(result.force[:, 0], 5000.0 * v_def + u, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(result.force_demand, result.force, rtol=1e-12, atol=1e-9)
    model = CAR.linear_model(5000.0)
    a_expected = (model.C[model.output_labels.index("a_s")] @ expected.T
                  + model.D[model.output_labels.index("a_s"), model.input_labels.index("u")] * u)
    np.testing.assert_allclose(result.outputs["a_s"], a_expected, rtol=0, atol=1e-9 * np.max(np.abs(a_expected)))


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_ideal_force_actuator_at_every_corner_of_a_vehicle(engine):
    vehicle = MultiAxleVehicle.paper_six_axle()
    road = ISO8608Road(road_class="C", speed=10.0, seed=3, n_max=1.0, right_track="independent")
    nominal = np.linspace(3000.0, 8000.0, vehicle.n_corners)  # per-corner c_nom, to catch a mix-up
    controller = RoadForce(vehicle, IDEAL, c_nominal=nominal, gain=1.0e5)
    case = SimulationCase(vehicle, IDEAL, controller, road, duration=0.3)
    result = simulate(case, engine=engine)[0]
    held = result.road[(np.arange(result.t.size) // case.steps_per_sample) * case.steps_per_sample]
    expected = _lsim_with_held_force(vehicle, nominal, result.road, 1.0e5 * held, result.t)
    np.testing.assert_allclose(result.states, expected, rtol=0, atol=1e-9 * np.max(np.abs(expected)))
    np.testing.assert_array_equal(result.damping, np.broadcast_to(nominal, result.damping.shape))


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_measurements_see_the_added_force_acting_before_the_sample(engine):
    # a_s depends on the force directly (D_u): the controller must see the force acting just before t_k,
    # c_nom v_def(t_k) + u_{k-1} (u_{-1} = 0: nothing acts before t = 0), as for a semi-active damper.
    # Recomputed here from linear_model(0) and the logged histories.
    controller = AccelerationForce(CAR, IDEAL, c_nominal=4000.0, gain=300.0)
    case = SimulationCase(CAR, IDEAL, controller, ROAD, duration=0.5, controller_dt=None)
    result = simulate(case, engine=engine)[0]
    model = CAR.linear_model(0.0)
    i_a = model.output_labels.index("a_s")
    i_r, i_u = model.input_labels.index("x_r"), model.input_labels.index("u")
    v_def = result.outputs["v_def"]
    u = result.force[:, 0] - 4000.0 * v_def
    force_before = 4000.0 * v_def + np.concatenate([[0.0], u[:-1]])
    measured = model.C[i_a] @ result.states.T + model.D[i_a, i_r] * result.road[:, 0] + model.D[i_a, i_u] * force_before
    np.testing.assert_allclose(u, -300.0 * measured, rtol=0, atol=1e-9 * np.max(np.abs(u)))
    assert rms(u) > 10.0


def test_engines_agree_with_the_ideal_force_actuator():
    controller = AccelerationForce(CAR, IDEAL, c_nominal=4000.0, gain=300.0)
    case = SimulationCase(CAR, IDEAL, controller, ROAD, duration=0.5)
    _assert_engines_agree(simulate(case)[0], simulate(case, engine="numpy")[0])


def test_ideal_force_actuator_refuses_damping_commands():
    controller = controllers.build("add", {}, CAR, IDEAL)  # ADD would switch between -inf and +inf
    with pytest.raises(ValueError, match="no finite coefficient bounds.*force commands only"):
        SimulationCase(CAR, IDEAL, controller, ROAD, duration=0.1)


# -- continuous command map (ContinuousDynamics.output_C / output_D) ----------------------------
# Reference: scipy.signal.lsim of the closed loop assembled here by hand -- linear_model(c_nom) with
# u(t) = g x_c(t) + d r(t), x_c' = -a x_c + a r (a first-order low-pass of the road) -- road linear
# between samples. With IdealForceActuator the harness must realize that u(t) continuously (no hold),
# so the NumPy engine (exact step map) agrees to rounding (bound 1e-9) and CasADi to RK4 accuracy
# (measured below 1e-10 relative; bound 1e-8).
FILTER_POLE, FILTER_GAIN, FILTER_FEEDTHROUGH = 30.0, 2.0e5, -5.0e4


class RoadFilterForce(Controller):
    """Test force controller: u = g x_c + d r with x_c' = -a x_c + a r, declared continuous (or not)."""

    name = "road_filter_force"
    command = "force"

    def __init__(self, plant, damper, c_nominal, declare=True, output_D=None):
        super().__init__(plant, damper)
        self.nominal_damping = np.full(plant.n_corners, c_nominal)
        a = FILTER_POLE
        declared = {"output_C": np.array([[FILTER_GAIN]]),
                    "output_D": np.array([[FILTER_FEEDTHROUGH]]) if output_D is None else output_D} if declare else {}
        inputs = tuple(plant.road_inputs) if output_D is None else (*plant.road_inputs, "a_s")
        B = np.array([[a]]) if output_D is None else np.array([[a, 0.0]])
        self.continuous = ContinuousDynamics(A=np.array([[-a]]), B=B, inputs=inputs, **declared)

    def update(self, ops, params, state, measurement):
        u = FILTER_GAIN * measurement.continuous_state + FILTER_FEEDTHROUGH * measurement.road
        return ControllerOutput(command=u, state=state)


def _road_filter_loop_states(c_nominal, road, t):
    """States of linear_model(c_nominal) under u = g x_c + d r, x_c' = -a (x_c - r): scipy lsim."""
    model = CAR.linear_model(c_nominal)
    i_r, i_u = model.input_labels.index("x_r"), model.input_labels.index("u")
    A, B, n = np.asarray(model.A), np.asarray(model.B), model.nstates
    A_loop = np.block([[A, FILTER_GAIN * B[:, [i_u]]], [np.zeros((1, n)), -FILTER_POLE * np.ones((1, 1))]])
    B_loop = np.vstack([B[:, [i_r]] + FILTER_FEEDTHROUGH * B[:, [i_u]], [[FILTER_POLE]]])
    _, _, states = scipy.signal.lsim((A_loop, B_loop, np.eye(n + 1), np.zeros((n + 1, 1))), road[:, 0], t)
    return states


@pytest.mark.parametrize("engine, bound", [("numpy", 1e-9), ("casadi", 1e-8)])
def test_ideal_force_actuator_applies_a_declared_continuous_command(engine, bound):
    controller = RoadFilterForce(CAR, IDEAL, c_nominal=5000.0)
    case = SimulationCase(CAR, IDEAL, controller, ROAD, duration=1.0)  # controller at 1 kHz: no hold anyway
    result = simulate(case, engine=engine)[0]
    reference = _road_filter_loop_states(5000.0, result.road, result.t)
    x = reference[:, :-1]
    u = FILTER_GAIN * reference[:, -1] + FILTER_FEEDTHROUGH * result.road[:, 0]
    assert rms(u) > 100.0
    error = np.max(np.abs(result.states - x) / np.max(np.abs(x), axis=0))
    assert error < bound, error
    np.testing.assert_allclose(result.force[:, 0], 5000.0 * result.outputs["v_def"] + u, rtol=0,
                               atol=bound * np.max(np.abs(u)))
    np.testing.assert_array_equal(result.damping, 5000.0)
    # the same controller without the declaration is held between its samples: first-order off
    held = simulate(SimulationCase(CAR, IDEAL, RoadFilterForce(CAR, IDEAL, 5000.0, declare=False), ROAD,
                                   duration=1.0), engine=engine)[0]
    assert np.max(np.abs(held.states - x) / np.max(np.abs(x), axis=0)) > 1e3 * bound


@pytest.mark.parametrize("engine", ["casadi", "numpy"])
def test_semiactive_damper_ignores_the_continuous_command_map(engine):
    damper = SemiActiveDamper(c_min=500.0, c_max=8000.0)
    runs = [simulate(SimulationCase(CAR, damper, RoadFilterForce(CAR, damper, 3000.0, declare=declare), ROAD,
                                    duration=0.5), engine=engine)[0] for declare in (True, False)]
    for field in ("states", "damping", "damping_command", "force_demand", "force"):
        np.testing.assert_array_equal(getattr(runs[0], field), getattr(runs[1], field))
    assert np.any(runs[0].damping == 500.0) and np.any(runs[0].damping == 8000.0)  # it does clip


def test_continuous_command_map_validation():
    with pytest.raises(ValueError, match="output_D needs output_C"):
        ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("x_r",), output_D=np.ones((1, 1)))
    with pytest.raises(ValueError, match="output_C must have shape"):
        ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("x_r",), output_C=np.ones((1, 2)))
    with pytest.raises(ValueError, match="output_D must have shape"):
        ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("x_r",), output_C=np.ones((1, 1)),
                           output_D=np.ones((2, 1)))
    with pytest.raises(ValueError, match="output_C and output_D must be finite"):
        ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("x_r",), output_C=[[np.nan]])
    # two command rows for one corner
    controller = RoadIntegral(CAR, IDEAL)
    controller.command = "force"
    controller.continuous = ContinuousDynamics(A=np.zeros((1, 1)), B=np.ones((1, 1)), inputs=("x_r",),
                                               output_C=np.ones((2, 1)))
    with pytest.raises(ValueError, match="output_C has 2 rows; expected one per corner"):
        simulate(SimulationCase(CAR, IDEAL, controller, ROAD, duration=0.1), engine="numpy")
    # a feedthrough from a_s, which depends on the damper force: an algebraic loop, refused with the
    # ideal actuator (where the map is used) and harmless with a semi-active damper (where it is not)
    looped = RoadFilterForce(CAR, IDEAL, 5000.0, output_D=np.array([[FILTER_FEEDTHROUGH, 1.0]]))
    for engine in ("numpy", "casadi"):
        with pytest.raises(ValueError, match="algebraic loop"):
            simulate(SimulationCase(CAR, IDEAL, looped, ROAD, duration=0.1), engine=engine)
    semiactive = RoadFilterForce(CAR, DAMPER, 5000.0, output_D=np.array([[FILTER_FEEDTHROUGH, 1.0]]))
    simulate(SimulationCase(CAR, DAMPER, semiactive, ROAD, duration=0.1), engine="numpy")
