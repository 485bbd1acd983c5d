"""Sensor noise on the sampled measurements (experiments.harness.case.SensorNoise).

References: the noise a law reads is checked against its definition
(``default_rng(seed).standard_normal((n_samples, n_signals)) * std`` added to
the true signal, recomputed here with NumPy from the noise-free outputs of
the same run); the two engines (RK4 in CasADi, exact step maps in NumPy)
are held against each other with noise; the batch path (lane kernel and
CasADi map) against case-by-case simulation to 1e-9 relative.
"""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from controllers.base import CornerLaw
from experiments.harness import SimulationCase, simulate, simulate_metrics
from experiments.harness import lanes
from experiments.harness.case import SensorNoise
from experiments.metrics import ride_metrics
from plants import QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import ISO8608Road

CAR = QuarterCar.paper()
DAMPER = SemiActiveDamper.paper()
NOISE = {"a_s": 0.3, "v_def": 0.01}


def road(seed: int) -> ISO8608Road:
    return ISO8608Road(road_class="C", speed=12.0, seed=seed, n_max=1.0)


class _Recorder(CornerLaw):
    """Constant damping; records what it measures (NumPy engine only: a Python side effect)."""

    name = "recorder"
    measures = ("a_s", "v_def")

    def __init__(self, plant, damper):
        super().__init__(plant, damper)
        self.seen = []

    def law(self, ops, params, measurement):
        self.seen.append((float(measurement.signals["a_s"]), float(measurement.signals["v_def"])))
        return np.full(1, 3000.0)


def test_the_law_reads_the_true_signal_plus_the_declared_noise():
    law = _Recorder(CAR, DAMPER)
    noise = SensorNoise(NOISE, seed=7)
    case = SimulationCase(CAR, DAMPER, law, road(1), duration=0.2, sensor_noise=noise)
    result = simulate(case, engine="numpy")[0]
    seen = np.array(law.seen)
    samples = np.arange(0, case.n_steps + 1, case.steps_per_sample)
    # constant c: the output before and after the sample instant's coefficient are the same
    true = np.column_stack([result.outputs["a_s"][samples], result.outputs["v_def"][samples]])
    draws = np.random.default_rng(7).standard_normal((samples.size, 2)) * np.array([0.3, 0.01])
    np.testing.assert_allclose(seen - true, draws, rtol=0, atol=1e-9)
    clean = simulate(SimulationCase(CAR, DAMPER, _Recorder(CAR, DAMPER), road(1), duration=0.2), engine="numpy")[0]
    np.testing.assert_array_equal(clean.states, result.states)  # the plant never sees the noise


@pytest.mark.parametrize("law", ["add", "skyhook"])
def test_engines_agree_with_noise_and_the_seed_matters(law):
    controller = controllers.build(law, {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, road(1), duration=0.5, sensor_noise=SensorNoise(NOISE, seed=s))
             for s in (1, 1, 2)]
    compiled = [ride_metrics(r) for r in simulate(cases)]
    reference = [ride_metrics(r) for r in simulate(cases, engine="numpy")]
    for a, b in zip(compiled, reference):
        for name, value in b.items():
            assert a[name] == pytest.approx(value, rel=1e-6, abs=1e-12), name
    assert compiled[0] == compiled[1]
    assert compiled[0]["rms_accel"] != compiled[2]["rms_accel"]
    clean = ride_metrics(simulate(SimulationCase(CAR, DAMPER, controller, road(1), duration=0.5))[0])
    assert clean["rms_accel"] != compiled[0]["rms_accel"]


@pytest.mark.parametrize("backend", ["casadi", pytest.param("lanes", marks=pytest.mark.skipif(
    lanes.compiler() is None, reason="the lane kernel needs a C compiler"))])
def test_batch_with_noise_equals_case_by_case(backend):
    controller = controllers.build("sh_add", {}, CAR, DAMPER)
    cases = [SimulationCase(CAR, DAMPER, controller, road(s % 2), duration=0.4 + 0.1 * (s % 2),
                            sensor_noise=SensorNoise(NOISE, seed=s)) for s in range(5)]
    metrics = simulate_metrics(cases, backend=backend, jit=backend == "lanes", threads=2)
    for values, result in zip(metrics, simulate(cases)):
        for name, value in ride_metrics(result).items():
            assert abs(values[name] - value) <= 1e-9 * max(abs(value), 1e-12), name


def test_bad_noise():
    controller = controllers.build("add", {}, CAR, DAMPER)
    with pytest.raises(ValueError, match=r"sensor_noise.std.a_s"):
        SensorNoise({"a_s": -0.1})
    with pytest.raises(ValueError, match="sensor_noise.seed"):
        SensorNoise({"a_s": 0.1}, seed=-1)
    with pytest.raises(ValueError, match="sensor_noise must be a SensorNoise"):
        SimulationCase(CAR, DAMPER, controller, road(0), duration=0.1, sensor_noise={"a_s": 0.1})
    case = SimulationCase(CAR, DAMPER, controller, road(0), duration=0.1, sensor_noise=SensorNoise({"jerk": 0.1}))
    with pytest.raises(ValueError, match="sensor_noise: unknown signal 'jerk'"):
        simulate(case)
