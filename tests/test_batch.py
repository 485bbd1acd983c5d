"""Batch path (experiments.harness.batch.simulate_metrics) against case-by-case simulation.

Reference: ``experiments.metrics.ride_metrics(simulate(case)[0])`` -- the
trajectory of the compiled engine run case by case, with the metrics
computed afterwards by NumPy/SciPy (``scipy.signal.sosfilt``,
``scipy.integrate.trapezoid``, the Python hysteresis loop of
``count_switches``). The batch path integrates the same period function but
accumulates every metric inside the compiled graph, with the plant's
matrices, the damper lag and the tyre loads as inputs, so the two are
independent in how the metrics are formed; they must agree to 1e-9 relative
(the issue's bound; measured differences are ~1e-14, rounding).
"""

from __future__ import annotations

import dataclasses

import pytest

import controllers
from experiments.harness import SimulationCase, SimulationDiverged, simulate
from experiments.harness import batch, lanes
from experiments.harness.batch import simulate_metrics
from experiments.metrics import ride_metrics
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump, ISO8608Road

CAR = QuarterCar.paper()
DAMPER = SemiActiveDamper.paper()
TOLERANCE = 1e-9


def road(seed: int, speed: float = 10.0) -> ISO8608Road:
    return ISO8608Road(road_class="C", speed=speed, seed=seed, n_max=1.0, right_track="independent")


def assert_same(batch_metrics, cases):
    for metrics, result in zip(batch_metrics, simulate(cases)):
        reference = ride_metrics(result)
        assert list(metrics) == list(reference)
        for name, value in reference.items():
            scale = max(abs(value), 1e-12)
            assert abs(metrics[name] - value) <= TOLERANCE * scale, (result.case.name, name, metrics[name], value)


@pytest.mark.parametrize("law", ["passive", "add", "pdd", "sh_add", "skyhook_continuous"])
def test_batch_equals_case_by_case(law):
    controller = controllers.build(law, {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, road(seed, 8.0 + seed), duration=0.6) for seed in range(3)]
    assert_same(simulate_metrics(cases, jit=False), cases)


def test_hinf_model_following_and_a_lagged_damper():
    lagged = SemiActiveDamper.paper(bandwidth_hz=20.0)
    controller = controllers.build("hinf", {"design": "quarter_car"}, CAR, lagged)
    cases = [SimulationCase(CAR, lagged, controller, road(seed), duration=0.6) for seed in range(2)]
    assert_same(simulate_metrics(cases, jit=False), cases)


def test_vehicle_variants_share_one_compiled_function():
    """Sprung mass, tyre stiffness and damper bandwidth vary; the law (built for the nominal car and an
    ideal damper) and the compiled function do not. An ideal damper has a function of its own (in which
    the coefficient of a held command repeats over the period, so the switch metrics skip those steps)."""
    controller = controllers.build("add", {}, CAR, DAMPER)
    variants = [(dataclasses.replace(CAR, sprung_mass=2250.0 * f, tire_stiffness=5e5 / f),
                 SemiActiveDamper.paper(bandwidth_hz=bandwidth))
                for f, bandwidth in ((0.9, 25.0), (1.1, 15.0), (1.25, 40.0), (1.0, None), (1.2, None))]
    cases = [SimulationCase(plant, damper, controller, road(i), duration=0.6)
             for i, (plant, damper) in enumerate(variants)]
    batch._FUNCTIONS.clear()
    metrics = simulate_metrics(cases, jit=False)
    assert len(batch._FUNCTIONS) == 2
    assert_same(metrics, cases)
    assert metrics[0]["rms_accel"] != metrics[1]["rms_accel"]
    assert metrics[3]["switches_per_s"] > 0 and metrics[3]["damping_total_variation"] > 0


@pytest.mark.parametrize("bandwidth, law, expected", [(None, "add", [False] + [True] * 9),
                                                     (20.0, "add", [False] * 10),
                                                     (None, "skyhook_continuous", [False] + [True] * 9)])
def test_switch_metrics_skip_steps_whose_coefficient_repeats(monkeypatch, bandwidth, law, expected):
    """Over a controller period of 10 steps, an ideal damper holds the clipped command: steps 1-9 repeat
    step 0's coefficient (the same expression), a lagged one moves it every step. The exactness of the
    skip is held against count_switches by the other tests (assert_same on ideal dampers)."""
    damper = SemiActiveDamper.paper(bandwidth_hz=bandwidth)
    case = SimulationCase(CAR, damper, controllers.build(law, {}, CAR, damper), road(0), duration=0.1,
                          controller_dt=1e-3)
    flags = []
    original = batch.MetricStream.step
    monkeypatch.setattr(batch.MetricStream, "step",
                        lambda self, *args, repeated=False, **options: flags.append(repeated)
                        or original(self, *args, repeated=repeated, **options))
    batch._FUNCTIONS.clear()
    simulate_metrics(case, jit=False)
    batch._FUNCTIONS.clear()
    assert flags == expected


def test_threads_give_the_same_numbers_and_the_order_is_kept():
    controller = controllers.build("pdd", {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, road(seed, 6.0 + seed), duration=0.4) for seed in range(5)]
    one = simulate_metrics(cases, jit=False, batch_size=2)
    two = simulate_metrics(cases, jit=False, threads=2)
    assert one == two
    assert one[1] == simulate_metrics(cases[1], jit=False)[0]


def test_six_axle_vehicle():
    vehicle = MultiAxleVehicle.paper_six_axle()
    controller = controllers.build("add", {}, vehicle, DAMPER)
    cases = [SimulationCase(vehicle, DAMPER, controller, road(seed, 15.0), duration=0.3) for seed in range(2)]
    metrics = simulate_metrics(cases, jit=False)
    assert "rms_pitch_accel" in metrics[0]
    assert_same(metrics, cases)


def test_short_record_and_bump():
    """A record shorter than the paper's 0.5 s window (the whole record is the window)."""
    controller = controllers.build("add", {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, CosineBump(height=0.05, length=2.0, position=1.0, speed=10.0),
                            duration=0.3, controller_dt=None)]
    assert_same(simulate_metrics(cases, jit=False), cases)


def test_divergence_is_reported():
    case = SimulationCase(CAR, DAMPER, _Unstable(CAR, DAMPER), road(0), duration=0.2)
    with pytest.raises(SimulationDiverged, match="non-finite"):
        simulate_metrics(case, jit=False)


def test_bad_arguments():
    controller = controllers.build("add", {}, CAR, DAMPER)
    case = SimulationCase(CAR, DAMPER, controller, road(0), duration=0.1)
    with pytest.raises(ValueError, match="threads"):
        simulate_metrics(case, threads=0)
    with pytest.raises(ValueError, match="batch_size"):
        simulate_metrics(case, batch_size=0)
    with pytest.raises(ValueError, match="at least one"):
        simulate_metrics([])


class _Unstable(controllers.base.Controller):
    """Its discrete state grows without bound (command -> inf), as tests/test_harness.py's BlowingUp."""

    name = "unstable"
    command = "damping"

    def __init__(self, plant, damper):
        super().__init__(plant, damper)
        self.n_states = 1

    def update(self, ops, params, state, measurement):
        next_state = 1e200 * state + 1.0
        return controllers.base.ControllerOutput(command=5000.0 + next_state, state=next_state)


def test_a_road_seen_by_several_controllers_is_sampled_once(monkeypatch):
    import experiments.harness as harness

    calls = []
    original = harness.road_samples
    monkeypatch.setattr(harness, "road_samples", lambda case: calls.append(case.road) or original(case))
    laws = [controllers.build(law, {}, CAR, DAMPER) for law in ("passive", "add")]
    cases = [SimulationCase(CAR, DAMPER, law, road(seed), duration=0.1) for seed in range(3) for law in laws]
    simulate_metrics(cases, jit=False)
    assert len(calls) == 3


# -- the lane kernel (experiments.harness.lanes): SIMD across cases, one C call per thread ----------
needs_compiler = pytest.mark.skipif(lanes.compiler() is None, reason="the lane kernel needs a C compiler")


def _kernels_used():
    return [entry.kernel is not None for entry in batch._FUNCTIONS.values()]


@needs_compiler
@pytest.mark.parametrize("law", ["passive", "add", "pdd", "sh_add", "skyhook_continuous"])
def test_lanes_equal_case_by_case_and_the_casadi_batch(law):
    """9 cases: full lane groups and one padded (4 lanes with AVX2, 2 without); the lanes compute CasADi's
    instructions in CasADi's order with IEEE rounding, so they equal the CasADi batch (its SX virtual
    machine) exactly."""
    controller = controllers.build(law, {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, road(seed % 3, 8.0 + seed), duration=0.4) for seed in range(9)]
    batch._FUNCTIONS.clear()
    metrics = simulate_metrics(cases, backend="lanes")
    assert _kernels_used() == [True]
    assert_same(metrics, cases)
    assert metrics == simulate_metrics(cases, jit=False, backend="casadi")


@needs_compiler
def test_lanes_hinf_lagged_variants_mixed_durations_and_threads():
    """Plant and damper-lag variants, records of different lengths in one lane group (the shorter one's
    road is held at its last sample and its metrics masked), two threads with a group each."""
    lagged = SemiActiveDamper.paper(bandwidth_hz=20.0)
    controller = controllers.build("hinf", {"design": "quarter_car"}, CAR, lagged)
    variants = [dataclasses.replace(CAR, sprung_mass=2250.0 * f, tire_stiffness=5e5 / f) for f in (0.9, 1.0, 1.2)]
    cases = [SimulationCase(variants[i % 3], SemiActiveDamper.paper(bandwidth_hz=(20.0, 35.0)[i % 2]), controller,
                            road(i), duration=(0.3, 0.5)[i % 2]) for i in range(6)]
    batch._FUNCTIONS.clear()
    one = simulate_metrics(cases, backend="lanes")
    assert _kernels_used() == [True]
    assert_same(one, cases)
    assert simulate_metrics(cases, backend="lanes", threads=2) == one
    assert simulate_metrics(cases[3], backend="lanes")[0] == one[3]


@needs_compiler
@pytest.mark.parametrize("width, n_lanes", [(2, 2), (2, 6), (4, 8)])
def test_lanes_layouts_compute_the_same(monkeypatch, width, n_lanes):
    """Other vector widths, and groups of several interleaved vectors (``generate(lanes=k * width)``),
    run the same instructions per lane: the same metrics to the bit as the default layout (which the
    other tests hold to the CasADi batch and to case by case); 7 cases leave a padded group in each."""
    controller = controllers.build("sh_add", {}, CAR, SemiActiveDamper.paper(bandwidth_hz=30.0))
    cases = [SimulationCase(CAR, SemiActiveDamper.paper(bandwidth_hz=30.0), controller, road(seed % 3, 8.0 + seed),
                            duration=0.3) for seed in range(7)]
    batch._FUNCTIONS.clear()
    default = simulate_metrics(cases, backend="lanes")
    monkeypatch.setattr(lanes, "vector_width", lambda cpu=None: width)
    monkeypatch.setattr(lanes, "lanes_for", lambda work_size, width=None: n_lanes)
    batch._FUNCTIONS.clear()
    assert simulate_metrics(cases, backend="lanes") == default
    assert [entry.kernel.lanes for entry in batch._FUNCTIONS.values()] == [n_lanes]
    batch._FUNCTIONS.clear()


def test_vector_width_from_the_cpu_flags():
    assert lanes.vector_width("x86_64\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 avx avx2 fma\n") == 4
    assert lanes.vector_width("x86_64\nflags\t\t: fpu sse2 sse4_1\n") == 2
    assert lanes.vector_width("aarch64\nFeatures\t: fp asimd\n") == 2
    assert lanes.vector_width() in (2, 4)
    with pytest.raises(ValueError, match="multiple of the vector width"):
        lanes.generate(None, lanes=6, steps_per_sample=1, dt=1e-3, n_corners=1, width=4)


@pytest.mark.parametrize("duration, dt", [(5.0, 1e-4), (0.3, 1e-4), (0.4, 1e-3), (0.5, 1e-3), (0.51, 1e-3),
                                          (1.0, 2e-4), (0.1, 1e-4), (2.0, 5e-4)])
def test_window_start_matches_the_time_grid(duration, dt):
    """The paper's final window starts where ``metrics.final_window_mean`` starts it on ``case.time()``."""
    import numpy as np

    from experiments.metrics import PAPER_WINDOW

    case = SimulationCase(CAR, DAMPER, controllers.build("passive", {}, CAR, DAMPER), road(0), duration=duration,
                          dt=dt)
    t = case.time()
    assert batch._window_start(case) == int(np.argmax(t >= t[-1] - PAPER_WINDOW * (1.0 + 1e-9)))


@needs_compiler
def test_lanes_report_divergence():
    case = SimulationCase(CAR, DAMPER, _Unstable(CAR, DAMPER), road(0), duration=0.2)
    with pytest.raises(SimulationDiverged, match="non-finite"):
        simulate_metrics(case, backend="lanes")


@needs_compiler
@pytest.mark.slow  # the 6-axle kernel's first compile takes ~30 s (then cached on disk)
def test_lanes_six_axle_vehicle():
    vehicle = MultiAxleVehicle.paper_six_axle()
    controller = controllers.build("add", {}, vehicle, DAMPER)
    cases = [SimulationCase(vehicle, DAMPER, controller, road(seed, 15.0), duration=0.3) for seed in range(5)]
    metrics = simulate_metrics(cases, backend="lanes", threads=2)
    assert_same(metrics, cases)
    assert metrics == simulate_metrics(cases, jit=False, backend="casadi")


def test_backend_argument():
    case = SimulationCase(CAR, DAMPER, controllers.build("add", {}, CAR, DAMPER), road(0), duration=0.1)
    with pytest.raises(ValueError, match="backend"):
        simulate_metrics(case, backend="gpu")
