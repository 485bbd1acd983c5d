"""Every registered law declares what it reads, and reads nothing else.

Each law is built on the quarter car (and the 6-axle vehicle) and run for one
sample on a Measurement that holds *only* the declared signals (any other name
raises) and, unless the law declares that it needs the road, a road of NaN (a
law reading it returns NaN). Its continuous dynamics may be driven only by
declared signals (and road inputs if it needs the road).
"""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from controllers.base import InformationStructure, Measurement, available_corner_signals, corner_quantities
from controllers.ops import NUMPY
from plants import MultiAxleVehicle, QuarterCar
from plants.damper import SemiActiveDamper

#: Parameters a registered law needs to be built (none for most).
_REQUIRED = {"hinf": {"design": "quarter_car"}}
#: Laws left to their own (slow) tests: building 'mpc' compiles an NLP over the road ahead (minutes of
#: CPU the first time), and it re-plans with IPOPT at every sample; test_mpc_declares_the_preview checks it.
_SLOW_LAWS = {"mpc"}
#: Extra variants worth checking: every law that can estimate v_s, with the estimator.
_VARIANTS = [("hinf", {"design": "quarter_car", "scheme": "direct"})]


def _cases(plant_name: str):
    cases = []
    for name in controllers.available():
        if name in _SLOW_LAWS:
            continue
        params = dict(_REQUIRED.get(name, {}))
        if name == "hinf" and plant_name != "quarter_car":
            continue  # one K per design vehicle; the 6-axle design is slow to synthesize
        cases.append((name, params))
        if "body_velocity" in controllers.parameter_names(name):
            cases.append((name, {**params, "body_velocity": "estimated"}))
    if plant_name == "quarter_car":
        cases.extend(_VARIANTS)
    return cases


def _declared_names(plant, information: InformationStructure) -> list[str]:
    available = available_corner_signals(plant)
    names = []
    for quantity in information.signals:
        if quantity in available:
            names.extend(available[quantity])
        elif quantity == "v_s":  # a plant without v_s outputs: Measurement.corner derives it
            names.extend(available["v_def"] + available["v_u"])
        else:
            names.append(quantity)
    return names


def _restricted_measurement(plant, information: InformationStructure, n_c: int, rng) -> Measurement:
    names = _declared_names(plant, information)
    signals = {name: float(rng.normal()) for name in names}
    road = rng.normal(size=plant.n_corners) * 0.01 if information.road else np.full(plant.n_corners, np.nan)
    return Measurement(time=0.1, sample_time=1e-3, signals=signals, road=road,
                       damping=np.full(plant.n_corners, 5000.0), continuous_state=rng.normal(size=n_c) * 0.1,
                       ops=NUMPY, corner_names=available_corner_signals(plant))


@pytest.mark.parametrize("plant_name", ["quarter_car", "six_axle"])
def test_every_registered_law_reads_only_what_it_declares(plant_name):
    plant = QuarterCar.paper() if plant_name == "quarter_car" else MultiAxleVehicle.paper_six_axle()
    damper = SemiActiveDamper.paper()
    rng = np.random.default_rng(14)
    checked = set()
    for name, params in _cases(plant_name):
        law = controllers.build(name, params, plant, damper)
        information = law.information()
        assert isinstance(information, InformationStructure), name
        assert len(set(information.signals)) == len(information.signals), (name, information)
        declared = set(_declared_names(plant, information))
        if law.continuous is not None:
            allowed = declared | (set(plant.road_inputs) if information.road else set())
            assert set(law.continuous.inputs) <= allowed, (name, params, law.continuous.inputs, information)
        n_c = 0 if law.continuous is None else law.continuous.n_states
        for _ in range(3):
            measurement = _restricted_measurement(plant, information, n_c, rng)
            output = law.update(NUMPY, law.parameters(), law.initial_state(), measurement)
            assert np.all(np.isfinite(np.asarray(output.command, dtype=float))), (name, params, information)
        checked.add(name)
    assert checked == set(controllers.available()) - _SLOW_LAWS - ({"hinf"} if plant_name != "quarter_car" else set())


@pytest.mark.slow
def test_mpc_declares_the_preview():
    plant, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    information = controllers.build("mpc", {}, plant, damper).information()
    assert information.road and "v_def" in information.signals and not information.production


def test_declarations_state_the_idealizations():
    plant, damper = QuarterCar.paper(), SemiActiveDamper.paper()
    info = {label: controllers.build(name, params, plant, damper).information() for label, name, params in (
        ("sky", "skyhook", {}), ("sky_est", "skyhook", {"body_velocity": "estimated"}),
        ("hybrid_est", "hybrid", {"body_velocity": "estimated"}), ("pdd", "pdd", {}),
        ("hinf", "hinf", {"design": "quarter_car"}),
        ("hinf_direct", "hinf", {"design": "quarter_car", "scheme": "direct"}))}
    assert info["sky"].signals == ("v_s", "v_def") and info["sky"].ideal == ("v_s",) and not info["sky"].production
    assert info["sky_est"].signals == ("a_s", "v_def") and info["sky_est"].production
    assert "0.2 Hz" in info["sky_est"].estimator
    assert info["hybrid_est"].signals == ("a_s", "v_def") and "v_u = v_hat - v_def" in info["hybrid_est"].estimator
    assert info["pdd"].production
    assert info["hinf"].road and info["hinf"].signals == () and not info["hinf"].production
    assert info["hinf_direct"].signals == ("x_def", "v_def") and info["hinf_direct"].production


def test_corner_quantities_groups_whole_corners_only():
    truck = MultiAxleVehicle.paper_six_axle()
    names = [truck.signal("x_def", c) for c in truck.corners] + ["a_heave", truck.signal("v_def", "1L")]
    assert corner_quantities(truck, names) == ("x_def", "a_heave", "v_def_1L")


def test_a_law_without_a_declaration_is_reported():
    class Undeclared(controllers.CornerLaw):
        def law(self, ops, params, measurement):
            return measurement.corner("v_def")

    with pytest.raises(NotImplementedError, match="does not declare"):
        Undeclared(QuarterCar.paper(), SemiActiveDamper.paper()).information()
