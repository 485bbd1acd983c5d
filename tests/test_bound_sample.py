"""The bound's per-sample Taylor step, its compiled-derivative NLP assembly, and the vehicles' ride index."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.ride_ocp import RideModel, exact_sample_map
from experiments.bound.problem import RIDE_INDEX, BoundProblem
from experiments.bound.sample_functions import build_sample_functions, mapped_nlp_functions
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump

_VEHICLE_WEIGHTS = {"a_heave": 1.0, "a_pitch": 0.5, "a_roll": 2.0}


def _smooth_road(model: RideModel, t: np.ndarray) -> np.ndarray:
    return np.stack([0.02 * np.sin(2 * np.pi * 3 * t + k) + 0.01 * np.cos(2 * np.pi * 11 * t + 2 * k)
                     for k in range(model.n_r)], axis=1)


def _chain(model, m, h, road, samples, seed=1):
    """Three samples by the Taylor sample function and by the expm maps (the NumPy engine's)."""
    f = model.casadi_sample(m, h, 40_000.0)
    segments, _ = model.sample_plan(m, h, 40_000.0)
    P = model.road_coefficients(road, m, h, segments)
    width = P.shape[1] // samples
    rng = np.random.default_rng(seed)
    z_ref = z = rng.normal(size=model.n_z) * 1e-2
    cost_ref = cost = 0.0
    for k in range(samples):
        c = rng.uniform(2000, 40_000, model.n_corners)
        z_ref, a = exact_sample_map(model, c, h, m, road[k * m:(k + 1) * m + 1], z_ref)
        z_next, b = f(z, c, P[:, k * width:(k + 1) * width])
        z, cost_ref, cost = np.asarray(z_next).ravel(), cost_ref + a, cost + float(b)
    return z, z_ref, cost, cost_ref


_PLANTS = [(QuarterCar.paper(), None), (MultiAxleVehicle.paper_six_axle(), _VEHICLE_WEIGHTS)]


@pytest.mark.parametrize("plant, weights", _PLANTS)
@pytest.mark.parametrize("objective, m, h, segments, z_rtol", [
    # 1 ms harness steps, 5 per sample: one Taylor segment per step with the road linear in it, as the
    # NumPy engine: the state to 1e-9
    ("absorbed_power", 5, 1e-3, 5, 1e-9),
    # the bound's default grid (0.1 ms steps, 1 kHz samples): one Taylor series per sample with a cubic
    # road; against the harness's piecewise-linear road the difference is the road's interpolation error
    ("rms_accel", 10, 1e-4, 1, 1e-4)])
def test_sample_function_equals_the_expm_maps(plant, weights, objective, m, h, segments, z_rtol):
    """Three samples of the Taylor sample function against the expm maps on a 3 Hz + 11 Hz road: the
    state to ``z_rtol``, the cost sum (exact integral + Euler-Maclaurin) to 1e-4."""
    model = RideModel.build(plant, objective, weights)
    assert model.sample_plan(m, h, 40_000.0)[0] == segments
    z, z_ref, cost, cost_ref = _chain(model, m, h, _smooth_road(model, np.arange(3 * m + 1) * h), 3)
    assert np.max(np.abs(z - z_ref)) <= z_rtol * np.max(np.abs(z_ref))
    assert cost == pytest.approx(cost_ref, rel=1e-4)


@pytest.mark.parametrize("plant, N", [(QuarterCar.paper(), 4), (MultiAxleVehicle.paper_six_axle(), 2)])
def test_assembled_derivatives_equal_casadi_ad(plant, N):
    """grad_f, jac_g and hess_lag assembled from the mapped per-sample functions equal CasADi's own
    derivatives of the NLP's expressions (the uncompiled SX functions are differentiable)."""
    import casadi as ca
    import scipy.sparse as sp

    model = RideModel.build(plant, "rms_accel", None if plant.n_corners == 1 else _VEHICLE_WEIGHTS)
    functions = build_sample_functions(model, 10, 1e-4, 40_000.0, compile=False)
    rng = np.random.default_rng(0)
    n_w = model.n_z + model.n_corners
    n_x = n_w * N + model.n_z
    P = rng.normal(size=(model.n_r, N * functions.n_p)) * 1e-2
    S = rng.uniform(0.5, 2.0, model.n_z) * 1e-2
    wy = rng.uniform(0.5, 2.0, model.H0.shape[0])
    A = sp.random(3, n_x, density=0.3, random_state=1, format="csc")
    nlp = mapped_nlp_functions(functions, N, P, S, wy, 0.7, A)
    x = rng.normal(size=n_x)
    x[np.arange(N)[:, None] * n_w + model.n_z + np.arange(model.n_corners)] = rng.uniform(2, 40, (N, model.n_corners))
    lam_f, lam_g = 1.3, rng.normal(size=nlp.g.shape[0])
    reference = ca.Function("reference", [nlp.x], [ca.gradient(nlp.f, nlp.x), ca.jacobian(nlp.g, nlp.x),
                                                    ca.triu(ca.hessian(lam_f * nlp.f + ca.dot(ca.DM(lam_g), nlp.g),
                                                                       nlp.x)[0])])
    grad_ref, jac_ref, hess_ref = (np.asarray(ca.densify(v)) for v in reference(x))
    _, grad = nlp.grad_f(x, [])
    _, jac = nlp.jac_g(x, [])
    hess = nlp.hess_lag(x, [], lam_f, lam_g)
    assert np.allclose(np.asarray(grad).ravel(), grad_ref.ravel(), rtol=1e-9, atol=1e-9 * np.abs(grad_ref).max())
    assert np.allclose(np.asarray(ca.densify(jac)), jac_ref, rtol=1e-9, atol=1e-9 * np.abs(jac_ref).max())
    hess = np.asarray(ca.densify(hess))
    assert np.allclose(hess, hess_ref, rtol=1e-8, atol=1e-9 * np.abs(hess_ref).max())
    assert np.all(np.tril(hess, -1) == 0)  # IPOPT takes the upper triangle


def test_weights_are_validated():
    with pytest.raises(ValueError, match="weights"):
        RideModel.build(MultiAxleVehicle.paper_six_axle(), "rms_accel", {"a_pitch": 1.0})
    with pytest.raises(ValueError, match=r"weights\['a_roll'\]"):
        RideModel.build(MultiAxleVehicle.paper_six_axle(), "rms_accel", {"a_heave": 1.0, "a_roll": -1.0})


def test_vehicle_ride_index_weighs_heave_pitch_and_roll_against_passive():
    """The 6-axle bound's metric is sqrt(mean over heave, pitch, roll of (RMS / passive RMS)^2), computed
    here independently from two harness runs; passive scores 1."""
    import controllers
    from experiments.harness import simulate
    from experiments.metrics import ride_metrics

    truck, damper = MultiAxleVehicle.paper_six_axle(), SemiActiveDamper.paper()
    road = CosineBump(height=0.05, length=1.0, position=0.3, speed=10.0, track="left", name="left_bump")
    problem = BoundProblem(truck, damper, road, duration=0.3)
    assert problem.metric == RIDE_INDEX and problem.terms == ("a_heave", "a_pitch", "a_roll")
    runs = {name: ride_metrics(simulate(problem.case(controllers.build(name, params, truck, damper)))[0])
            for name, params in (("passive", {"c": 5000.0}), ("pdd", {}))}
    keys = ("rms_accel", "rms_pitch_accel", "rms_roll_accel")
    expected = np.sqrt(np.mean([(runs["pdd"][k] / runs["passive"][k]) ** 2 for k in keys]))
    assert problem.with_metric(runs["pdd"])[RIDE_INDEX] == pytest.approx(expected, rel=1e-9)
    assert problem.with_metric(runs["passive"])[RIDE_INDEX] == pytest.approx(1.0, rel=1e-9)
    # the weighted model's mean square is the index squared: rows a_heave, a_pitch, a_roll
    assert problem.model.H0.shape[0] == 3
    assert QuarterCar.paper().n_corners == 1 and BoundProblem(QuarterCar.paper(), damper, road).metric == "rms_accel"


def test_bracket_verdict_flags_every_violation():
    """reproduce's bracket check: active <= optimum <= every causal law within the limits; laws beyond the
    travel limit are listed, not compared."""
    from types import SimpleNamespace

    from experiments.bound.reproduce_section import bracket

    def run(value, within=True):
        return SimpleNamespace(metrics={"rms_accel": value}, within_limits=within)

    result = SimpleNamespace(metric="rms_accel", optimum=2.6, active_bound=0.5,
                             causal={"Passive": run(5.3), "PDD": run(3.4), "LQ": run(2.9), "far": run(2.0, False)})
    check = bracket(result, {})
    assert check["holds"] and check["best_causal"] == ("LQ", 2.9) and check["outside_limits"] == ["far"]
    result.causal["lucky"] = run(2.5)
    result.active_bound = 2.7
    check = bracket(result, {})
    assert not check["holds"] and len(check["violations"]) == 2
    assert any("lucky" in v for v in check["violations"]) and any("active" in v for v in check["violations"])


@pytest.mark.slow
def test_six_axle_bound_on_a_short_road_brackets_and_replays():
    """The 6-axle vehicle end to end on 0.2 s over a left-track bump: active <= optimum <= PDD and SH-ADD
    (when within the limit) on the ride index, replay within 0.5 % (interpreted functions, N = 200)."""
    from experiments.bound.compute import REPLAY_TOLERANCE, compute_bound

    truck, damper = MultiAxleVehicle.paper_six_axle(), SemiActiveDamper.paper()
    road = CosineBump(height=0.05, length=1.0, position=0.2, speed=10.0, track="left", name="left_bump")
    result = compute_bound(BoundProblem(truck, damper, road, duration=0.2))
    assert result.metric == RIDE_INDEX and result.semiactive.success, result.semiactive.status
    assert abs(result.replay.relative_difference) <= REPLAY_TOLERANCE
    assert result.active_bound <= result.optimum < result.passive.metrics[RIDE_INDEX]
    assert result.beaten_by() == []


def test_vehicle_solves_get_the_monotone_barrier_and_an_iteration_budget():
    """The quarter car keeps the defaults; a vehicle gets VEHICLE_IPOPT; explicit options win over both."""
    from experiments.bound.semiactive import DEFAULT_IPOPT, VEHICLE_IPOPT, solver_options

    damper = SemiActiveDamper.paper()
    road = CosineBump(height=0.05, length=1.0, position=0.3, speed=10.0, name="bump")
    car = solver_options(BoundProblem(QuarterCar.paper(), damper, road, duration=0.3))
    assert car == DEFAULT_IPOPT and car["mu_strategy"] == "adaptive"
    truck = BoundProblem(MultiAxleVehicle.paper_six_axle(), damper, road, duration=0.3)
    options = solver_options(truck)
    assert options["mu_strategy"] == "monotone" and options["max_iter"] == VEHICLE_IPOPT["max_iter"]
    assert options["mumps_pivot_order"] == DEFAULT_IPOPT["mumps_pivot_order"]
    assert solver_options(truck, {"max_iter": 7})["max_iter"] == 7


def test_report_says_when_the_solve_stopped_at_its_budget():
    """A budget-stopped solve is an achievable schedule, not a local optimum: the verdict and the table say so."""
    from types import SimpleNamespace

    from experiments.bound.reproduce_section import ScenarioBound, add_report_section

    class Section:
        def __init__(self):
            self.texts = []

        def section(self, title):
            return self

        def paragraph(self, text):
            self.texts.append(text)

        def table(self, header, rows, caption=""):
            self.texts.extend(" ".join(map(str, row)) for row in rows)

        def verdicts(self, items):
            self.texts.extend(item.text for item in items)

        def bullets(self, items):
            self.texts.extend(items)

        def image(self, *args):
            pass

    metrics = {"ride_index": 0.5, "rms_accel": 1.0, "absorbed_power": 1.0, "wk_rms": 1.0, "max_travel": 0.01}
    run = SimpleNamespace(metrics=dict(metrics, ride_index=0.8), within_limits=True)
    problem = SimpleNamespace(metric="ride_index", objective="rms_accel", with_metric=lambda values: dict(values))
    result = SimpleNamespace(
        metric="ride_index", problem=problem, optimum=0.3, active_bound=0.05, travel_limit=0.01,
        passive=SimpleNamespace(metrics=dict(metrics, ride_index=1.0)), causal={"PDD": run},
        replay=SimpleNamespace(relative_difference=1e-5, metrics=dict(metrics, ride_index=0.3)), replay_ok=True,
        semiactive=SimpleNamespace(converged=False, status="Maximum_Iterations_Exceeded", iterations=120,
                                   seconds=500.0, method="whole road, box-DDP"))
    section = Section()
    add_report_section(SimpleNamespace(section=lambda title: section),
                       [ScenarioBound("six_axle", "road", result, {"PDD": run.metrics}, b"", frozenset({"PDD"}))])
    text = "\n".join(section.texts)
    assert "budget reached" in text and "not a local optimum" in text and "Maximum_Iterations_Exceeded" in text
    assert "box-DDP stopped at its budget" in text and "box-DDP: 120 / 500 s" in text  # the solver is named


def test_compiled_sample_functions_are_cached_and_equal_the_interpreted_ones(tmp_path, monkeypatch):
    """The C-compiled sample functions (controllers.ride_ocp.compiled_library: one library per
    source hash in the cache folder) evaluate like CasADi's interpreted SX functions; a failing
    compiler is reported with what was being compiled, and no half-written library is left."""
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("SEMIACTIVE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SEMIACTIVE_NO_JIT", raising=False)
    monkeypatch.setenv("CC", "gcc")
    model = RideModel.build(QuarterCar.paper(), "rms_accel")
    plain = build_sample_functions(model, 10, 1e-4, 40_000.0, compile=False)
    compiled = build_sample_functions(model, 10, 1e-4, 40_000.0, compile=True)
    libraries = list((tmp_path / "nlp").glob("*.so"))
    assert compiled.compiled and [str(p) for p in libraries] == [compiled.library]
    rng = np.random.default_rng(3)
    args = [rng.normal(size=model.n_z) * 1e-2, rng.uniform(2, 40, model.n_corners),
            rng.normal(size=(model.n_r, plain.n_p)) * 1e-2, rng.uniform(0.5, 2.0, model.n_z) * 1e-2,
            rng.uniform(0.5, 2.0, model.H0.shape[0])]
    for a, b in zip(plain.eval(*args), compiled.eval(*args), strict=True):
        assert np.allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-15)
    # a compiler that fails: a clear RuntimeError, nothing left behind (another name: not cached)
    fake = tmp_path / "broken-cc"
    fake.write_text("#!/bin/sh\necho 'broken compiler' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    other = RideModel.build(QuarterCar.paper(), "absorbed_power")
    with pytest.raises(RuntimeError, match=r"compiling the bound's sample functions failed .*broken compiler"):
        build_sample_functions(other, 10, 1e-4, 40_000.0, compile=True)
    assert not list((tmp_path / "nlp").glob(".*.tmp"))


@pytest.mark.parametrize("file, road_name", [("six_axle_iso_c_bound.yaml", "iso8608_C_coherent"),
                                             ("six_axle_figure9_bound.yaml", "paper_figure9")])
def test_six_axle_bound_experiments_are_reproduces_scenarios(file, road_name):
    """The shipped 6-axle bound experiments are reproduce's scenarios: the same road heights (source:
    :func:`experiments.reproduce.scenarios`), the same vehicle model, the same grid, the same H-inf designs."""
    from pathlib import Path

    from experiments.config import build_experiment, load_experiment
    from experiments.reproduce import ReproduceSettings, scenarios

    path = Path(__file__).resolve().parents[1] / "experiments" / "configs" / file
    config = load_experiment(path)
    fast = config.model_copy(update={"controllers": [c for c in config.controllers if c.name != "hinf"]})
    built = build_experiment(fast)
    settings = ReproduceSettings()
    scenario = next(s for s in scenarios(settings) if s.vehicle == "six_axle" and s.road_name == road_name)
    t = np.linspace(0.0, settings.duration, 2001)
    ours_road = np.asarray(built.roads[0].road.wheel_displacements(built.vehicles[0].plant, t))
    assert np.ptp(ours_road) > 0.01  # both tracks under every wheel, not a flat stretch
    assert np.array_equal(ours_road, np.asarray(scenario.road.wheel_displacements(scenario.plant, t)))
    ours, theirs = built.vehicles[0].plant.linear_model(0.0), scenario.plant.linear_model(0.0)
    assert np.array_equal(ours.A, theirs.A) and np.array_equal(ours.B, theirs.B)
    simulation = config.simulation
    assert (simulation.duration, simulation.dt, simulation.controller_dt) == (
        settings.duration, settings.dt, settings.controller_dt)
    # the H-inf designs reproduce runs on the 6-axle vehicle: the shipped one and every tuned one
    from experiments.reproduce import TUNED_DESIGNS

    expected = {("six_axle", "model_following")} | {(name, scheme) for vehicle, name, scheme in TUNED_DESIGNS.values()
                                                     if vehicle == "six_axle"}
    assert {(c.params.get("design"), c.params.get("scheme")) for c in config.controllers if c.name == "hinf"} == expected


def test_bench_bound_iso_c_problem_is_the_experiments():
    """``bench bound --full --six-axle-road iso_c`` solves six_axle_iso_c_bound.yaml's problem."""
    from experiments.benchmarks.bound import _iso_c_problem

    problem = _iso_c_problem()
    assert (problem.name, problem.n_samples, problem.plant.n_corners) == ("six_axle/iso8608_C_coherent", 5000, 12)
    assert (problem.damper.c_min, problem.damper.c_max) == (2000.0, 40000.0)
