"""Clipped-optimal LQ and preview MPC through the registry, on both engines where supported."""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from controllers.lq import lq_gain
from controllers.ride_ocp import RideModel
from experiments.harness import SimulationCase, simulate
from experiments.metrics import ride_metrics
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump

ROAD = CosineBump(height=0.05, length=1.0, position=0.2, speed=10.0, name="bump")


def _run(name, params, plant=None, engine="numpy", duration=0.4):
    plant = plant or QuarterCar.paper()
    damper = SemiActiveDamper.paper()
    controller = controllers.build(name, params, plant, damper)
    result = simulate(SimulationCase(plant, damper, controller, ROAD, duration=duration), engine=engine)[0]
    return controller, result, ride_metrics(result)


def test_lq_gain_is_the_riccati_solution():
    """K of the augmented model satisfies the continuous algebraic Riccati equation (cross term included)."""
    import scipy.linalg

    model = RideModel.build(QuarterCar.paper(), "absorbed_power")
    c = np.array([21_000.0])
    K = lq_gain(model, c, 100.0, 1e-8)
    F, H = model.matrices(c)
    Q = H.T @ H + 100.0 * model.C_def.T @ model.C_def
    R = model.J_u.T @ model.J_u + 1e-8 * np.eye(1)
    N = H.T @ model.J_u
    P = scipy.linalg.solve_continuous_are(F, model.G_u, Q, R, s=N)  # independent solver
    assert np.allclose(K, np.linalg.solve(R, model.G_u.T @ P + N.T), rtol=1e-6)


@pytest.mark.parametrize("params", [{}, {"measurements": ["a_s", "x_def", "v_def"]},
                                    {"objective": "absorbed_power"}])
def test_lq_runs_on_both_engines_and_beats_passive(params):
    _, numpy_result, numpy_metrics = _run("lq", params, engine="numpy")
    _, _, casadi_metrics = _run("lq", params, engine="casadi")
    assert casadi_metrics["rms_accel"] == pytest.approx(numpy_metrics["rms_accel"], rel=1e-6)
    _, _, passive = _run("passive", {"c": 5000.0}, engine="casadi")
    assert numpy_metrics["rms_accel"] < passive["rms_accel"]
    damping = numpy_result.damping
    assert np.all((damping >= 2000 - 1e-9) & (damping <= 40000 + 1e-9))


def test_lq_on_the_six_axle_vehicle():
    _, _, metrics = _run("lq", {}, plant=MultiAxleVehicle.paper_six_axle(), engine="casadi", duration=0.3)
    assert np.isfinite(metrics["rms_accel"])


def test_lq_bad_input_names_the_field():
    plant, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    with pytest.raises(ValueError, match="travel_weight"):
        controllers.build("lq", {"travel_weight": -1.0}, plant, damper)
    with pytest.raises(ValueError, match="objective"):
        controllers.build("lq", {"objective": "comfort"}, plant, damper)
    with pytest.raises(ValueError, match="measurements"):
        controllers.build("lq", {"measurements": ["no_such_output"]}, plant, damper)
    with pytest.raises(ValueError, match="unknown parameter"):
        controllers.build("lq", {"gain": 1.0}, plant, damper)


def test_mpc_with_preview_through_the_registry(monkeypatch):
    """A short horizon (interpreted NLP): runs, stays in the damper's range, beats passive; the CasADi
    engine is refused with a clear message; bad options name the field."""
    monkeypatch.setenv("SEMIACTIVE_NO_JIT", "1")
    params = {"road": ROAD, "preview": 0.04, "prediction_step": 0.01, "max_iter": 10}
    controller, result, metrics = _run("mpc", params, duration=0.35)
    assert controller.solves >= 30 and controller.fallbacks == 0
    _, _, passive = _run("passive", {"c": 5000.0}, engine="casadi", duration=0.35)
    assert metrics["rms_accel"] < passive["rms_accel"]
    assert np.all((result.damping >= 2000 - 1e-9) & (result.damping <= 40000 + 1e-9))
    with pytest.raises(ValueError, match="engine='numpy'"):
        _run("mpc", params, engine="casadi", duration=0.01)
    plant, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    with pytest.raises(ValueError, match="prediction_step"):
        controllers.build("mpc", {"prediction_step": 0.0015}, plant, damper)
    with pytest.raises(ValueError, match="max_iter"):
        controllers.build("mpc", {"max_iter": 0}, plant, damper)


def test_mpc_budget_is_iterations_only_by_default_so_runs_repeat(monkeypatch):
    """Without max_cpu_time a run depends on nothing but its inputs: two runs give the same
    schedule bit for bit and no solve is time-limited. With a CPU limit that every solve
    exceeds, each solve is counted in time_limited (its iterate is still the plan); a CPU limit
    that is not a positive number is named."""
    monkeypatch.setenv("SEMIACTIVE_NO_JIT", "1")
    params = {"road": ROAD, "preview": 0.04, "prediction_step": 0.01, "max_iter": 10}
    first, run_a, _ = _run("mpc", params, duration=0.1)
    _, run_b, _ = _run("mpc", params, duration=0.1)
    assert first.max_cpu_time is None and first.time_limited == 0 and first.solves >= 10
    assert np.array_equal(run_a.damping, run_b.damping)
    limited, _, _ = _run("mpc", {**params, "max_cpu_time": 1e-9}, duration=0.05)
    assert limited.time_limited == limited.solves >= 5
    plant, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="max_cpu_time"):
            controllers.build("mpc", {"max_cpu_time": bad}, plant, damper)


def test_mpc_on_the_six_axle_vehicle_uses_a_limited_memory_hessian(monkeypatch):
    """The 6-axle vehicle (12 corners): IPOPT's L-BFGS Hessian (its exact-Hessian NLP does not build, see
    PreviewMPC), heave, pitch and roll weighted as the bound weighs them; runs, stays in the damper's
    range, beats passive on that weighted objective; unknown weights are named."""
    monkeypatch.setenv("SEMIACTIVE_NO_JIT", "1")
    plant, damper = MultiAxleVehicle.paper_six_axle(), SemiActiveDamper.paper()
    weights = {"a_heave": 1.0, "a_pitch": 1.0, "a_roll": 1.0}
    params = {"road": ROAD, "preview": 0.04, "prediction_step": 0.01, "max_iter": 10, "max_cpu_time": 10.0,
              "weights": weights}
    controller, result, metrics = _run("mpc", params, plant=plant, duration=0.3)
    assert not controller.exact_hessian and controller.solves >= 30 and controller.fallbacks == 0
    _, _, passive = _run("passive", {"c": 5000.0}, plant=plant, engine="casadi", duration=0.3)

    def weighted(m):
        return m["rms_accel"] ** 2 + m["rms_pitch_accel"] ** 2 + m["rms_roll_accel"] ** 2

    assert weighted(metrics) < weighted(passive)
    assert np.all((result.damping >= 2000 - 1e-9) & (result.damping <= 40000 + 1e-9))
    with pytest.raises(ValueError, match=r"weights: \['a_yaw'\] are not outputs of the plant"):
        controllers.build("mpc", {"weights": {"a_heave": 1.0, "a_yaw": 1.0}}, plant, damper)
    with pytest.raises(ValueError, match="weights must be a mapping"):
        controllers.build("mpc", {"weights": [1.0, 2.0]}, plant, damper)


def test_compiled_nlpsol_compiles_once_into_the_cache(tmp_path, monkeypatch):
    """controllers.ride_ocp.compiled_nlpsol: the NLP's C code is compiled into one library per source
    hash in the cache folder and solves like IPOPT on the expressions (analytic minimum of a
    separable quadratic: x = (1, -2))."""
    import shutil

    import casadi as ca

    from controllers.ride_ocp import compiled_nlpsol

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("SEMIACTIVE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SEMIACTIVE_NO_JIT", raising=False)
    monkeypatch.setenv("CC", "gcc")
    x = ca.SX.sym("x", 2)
    options = {"ipopt": {"print_level": 0, "sb": "yes"}, "print_time": False}
    for _ in range(2):  # the second build loads the cached library
        solver = compiled_nlpsol("test_quadratic", {"x": x, "f": (x[0] - 1) ** 2 + (x[1] + 2) ** 2}, options)
        assert np.allclose(np.asarray(solver(x0=[0.0, 0.0])["x"]).ravel(), [1.0, -2.0], atol=1e-8)
    assert len(list((tmp_path / "nlp").glob("test_quadratic_*.so"))) == 1
