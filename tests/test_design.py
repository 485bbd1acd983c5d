"""Tests of synthesis.design: the weights-file schema, its errors and the generalized plant.

The generalized plant is checked against an independent construction: the
product of the weight transfer functions (synthesis.weights) and the plant's
transfer functions (plant.linear_model(c_nom) evaluated with control.evalfr),
at a few frequencies, channel by channel.
"""

from __future__ import annotations

import copy
import hashlib
import importlib.util
from pathlib import Path

import control
import numpy as np
import pytest
import yaml

from plants import QuarterCar
from plants.multi_axle import MultiAxleVehicle
from synthesis import weights
import synthesis.design as design_module
from synthesis.design import (DesignFileError, DesignSpec, build_generalized_plant, design_from_dict,
                              interconnect_lti, load_design, shipped_design, shipped_designs, synthesize)

DESIGNS = Path(__file__).resolve().parents[1] / "synthesis" / "designs"
QUARTER_CAR = DESIGNS / "quarter_car.yaml"
SIX_AXLE = DESIGNS / "six_axle.yaml"
FREQUENCIES = (0.3, 2 * np.pi * 1.4, 2 * np.pi * 9.3, 300.0)  # rad/s: low, body mode, wheel hop, high

#: A small quarter-car design whose weights the tests know exactly.
SMALL = {
    "plant": {"kind": "quarter_car"},
    "nominal_damping": 4000.0,
    "disturbances": [{"input": "x_r", "weight": {"integrator": {"gain": 0.05, "corner": 0.6}}}],
    "performance": [
        {"output": "a_s", "weight": {"absorbed_power": {"gain": 1.0}}},
        {"output": "x_def", "weight": {"makeweight": {"dcgain": 10.0, "crossover": 20.0, "hfgain": 0.1}}},
        {"output": "u", "weight": {"makeweight": {"dcgain": 1e-4, "crossover": [300.0, 2.5e-4], "hfgain": 5e-3}}},
    ],
    "measurements": [
        {"output": "x_def", "noise": {"constant": 1e-3}},
        {"output": "v_def", "noise": {"tf": {"num": [0.02, 0.1], "den": [1.0, 10.0]}}},
    ],
}


def response(system, output, input, w):
    """Frequency response of one named channel at s = j w."""
    i, o = list(system.input_labels).index(input), list(system.output_labels).index(output)
    return complex(np.asarray(control.evalfr(system, 1j * w))[o, i])


def at(tf, w):
    return complex(control.evalfr(tf, 1j * w))


def error_of(data):
    with pytest.raises(DesignFileError) as info:
        design_from_dict(data)
    return info.value


# ----------------------------------------------------------------------------- generalized plant
def test_generalized_plant_partition_and_names():
    g = build_generalized_plant(design_from_dict(SMALL))
    assert g.P.input_labels == ["w_x_r", "n_x_def", "n_v_def", "u"]
    assert g.P.output_labels == ["z_a_s", "z_x_def", "z_u", "x_def", "v_def"]
    assert (g.nmeas, g.ncon) == (2, 1)
    assert g.measurements == ("x_def", "v_def") and g.controls == ("u",)
    assert g.disturbances == ("w_x_r", "n_x_def", "n_v_def") and g.performance == ("z_a_s", "z_x_def", "z_u")
    assert g.c_nom == 4000.0
    # states: 4 plant + 1 road + 3 absorbed power + 1 x_def weight + 1 force weight + 1 noise weight
    assert g.P.nstates == 11
    np.testing.assert_allclose(g.design_model.A, QuarterCar.paper().linear_model(4000.0).A)


@pytest.mark.parametrize("w", FREQUENCIES)
def test_generalized_plant_matches_weights_times_plant(w):
    g = build_generalized_plant(design_from_dict(SMALL))
    G = QuarterCar.paper().linear_model(4000.0)           # independent: the plant alone
    W_road = weights.integrator(0.05, 0.6)
    W_ap = weights.absorbed_power_weight(1.0)
    W_def = weights.makeweight(10.0, 20.0, 0.1)
    W_u = weights.makeweight(1e-4, (300.0, 2.5e-4), 5e-3)
    W_nv = weights.transfer_function([0.02, 0.1], [1.0, 10.0])
    P = g.P
    expected = {
        ("z_a_s", "w_x_r"): at(W_ap, w) * response(G, "a_s", "x_r", w) * at(W_road, w),
        ("z_a_s", "u"): at(W_ap, w) * response(G, "a_s", "u", w),
        ("z_x_def", "w_x_r"): at(W_def, w) * response(G, "x_def", "x_r", w) * at(W_road, w),
        ("z_x_def", "u"): at(W_def, w) * response(G, "x_def", "u", w),
        ("z_u", "u"): at(W_u, w),
        ("z_u", "w_x_r"): 0.0,
        ("x_def", "w_x_r"): response(G, "x_def", "x_r", w) * at(W_road, w),
        ("x_def", "n_x_def"): 1e-3,
        ("x_def", "n_v_def"): 0.0,
        ("v_def", "n_v_def"): at(W_nv, w),
        ("v_def", "u"): response(G, "v_def", "u", w),
        ("z_a_s", "n_x_def"): 0.0,
    }
    for (output, input), value in expected.items():
        assert response(P, output, input, w) == pytest.approx(value, rel=1e-9, abs=1e-12 * (1 + abs(value))), \
            (output, input)


@pytest.mark.parametrize("path", [QUARTER_CAR, SIX_AXLE])
def test_prescaling_is_a_similarity_that_narrows_the_spread_of_A(path):
    spec = load_design(path)
    scaled, raw = build_generalized_plant(spec).P, build_generalized_plant(spec, prescale=False).P
    for w in (0.7, 30.0):
        np.testing.assert_allclose(np.asarray(control.evalfr(scaled, 1j * w)),
                                   np.asarray(control.evalfr(raw, 1j * w)), rtol=1e-9, atol=1e-13)
    # Measured (not a bound from theory): the 6-axle A goes from cond 1e4 to ~2e2.
    assert np.linalg.cond(scaled.A) <= np.linalg.cond(raw.A) * (1 + 1e-9)
    spread = lambda M: np.abs(M[np.abs(M) > 1e-12]).max() / np.abs(M[np.abs(M) > 1e-12]).min()
    assert spread(scaled.A) <= spread(raw.A) * (1 + 1e-9)


def test_generalized_plant_poles_are_those_of_its_blocks():
    g = build_generalized_plant(design_from_dict(SMALL))
    # Block-triangular interconnection, scaled by a similarity: the poles are the plant's and the weights'.
    expected = np.concatenate([QuarterCar.paper().linear_model(4000.0).poles(), [-0.6],
                               weights.absorbed_power_weight().poles(),
                               weights.makeweight(10.0, 20.0, 0.1).poles(),
                               weights.makeweight(1e-4, (300.0, 2.5e-4), 5e-3).poles(), [-10.0]])
    np.testing.assert_allclose(np.sort_complex(g.P.poles()), np.sort_complex(expected), rtol=1e-8)


def _numeric_interconnect(blocks, *, connections, inplist, outlist, inputs, outputs, name):
    """The reference of `interconnect_lti`: python-control's interconnect (numerical linearization)."""
    system = control.interconnect(blocks, connections=connections, inplist=inplist, outlist=outlist,
                                  inputs=inputs, outputs=outputs, check_unused=False, warn_duplicate=False,
                                  name=name)
    return control.ss(system.A, system.B, system.C, system.D, inputs=list(inputs), outputs=list(outputs),
                      states=list(system.state_labels), name=name)


def assert_same_system(new, reference, rtol=0.0):
    """Same names and matrices: bit for bit (``rtol=0``), else to ``rtol`` (Frobenius, relative)."""
    assert new.state_labels == reference.state_labels
    assert new.input_labels == reference.input_labels and new.output_labels == reference.output_labels
    for name in "ABCD":
        M, R = np.asarray(getattr(new, name)), np.asarray(getattr(reference, name))
        assert M.shape == R.shape, name
        if rtol == 0.0:
            assert np.array_equal(M, R), (name, np.abs(M - R).max())
        else:
            assert np.linalg.norm(M - R) <= rtol * np.linalg.norm(R), (name, np.linalg.norm(M - R))


def _force_disturbed_small():
    data = copy.deepcopy(SMALL)
    data["disturbances"].append({"input": "u", "weight": {"constant": 500.0}})
    return design_from_dict(data)


@pytest.mark.parametrize("spec", [lambda: design_from_dict(SMALL), _force_disturbed_small,
                                  *[lambda name=name: load_design(shipped_design(name)) for name in shipped_designs()]],
                         ids=["small", "force_disturbance", *shipped_designs()])
def test_generalized_plant_is_python_controls_interconnect_bit_for_bit(spec, monkeypatch):
    # interconnect_lti against python-control's interconnect (which linearizes numerically,
    # 0.3 s on the 6-axle plant): the same matrices bit for bit, state order and names. Bit
    # for bit because the synthesis does not return the same K for a P one ulp away
    # (interconnect_lti's docstring)
    spec = spec()
    fast = build_generalized_plant(spec, prescale=False).P
    monkeypatch.setattr(design_module, "interconnect_lti", _numeric_interconnect)
    reference = build_generalized_plant(spec, prescale=False).P
    assert_same_system(fast, reference)


def _random_block(rng, name, n, m, p):
    return control.ss(rng.standard_normal((n, n)) - 3 * np.eye(n), rng.standard_normal((n, m)),
                      rng.standard_normal((p, n)), rng.standard_normal((p, m)), name=name,
                      inputs=[f"in{i}" for i in range(m)], outputs=[f"out{i}" for i in range(p)],
                      states=[f"x{i}" for i in range(n)])


def test_interconnect_lti_propagates_feedthrough_and_sums_like_interconnect():
    # feedthrough along a chain of connections (G1 -> G2 -> static gain S), a block input fed by
    # the sum of two outputs, one external input driving two block inputs, an output summing two;
    # dense blocks, so products of several nonzero terms: equal to round-off, not bit for bit
    rng = np.random.default_rng(3)
    blocks = [_random_block(rng, "G1", 3, 2, 2), _random_block(rng, "G2", 2, 1, 2), _random_block(rng, "S", 0, 2, 1)]
    options = dict(connections=[["G2.in0", "G1.out0", "G1.out1"], ["S.in0", "G2.out0"], ["S.in1", "G1.out1"]],
                   inplist=["G1.in0", ["G1.in1", "S.in1"]], outlist=[["G2.out1", "S.out0"], "G1.out0"],
                   inputs=["r0", "r1"], outputs=["y0", "y1"], name="chain")
    assert_same_system(interconnect_lti(blocks, **options), _numeric_interconnect(blocks, **options), rtol=1e-12)


def test_interconnect_lti_refuses_an_algebraic_loop_like_interconnect():
    rng = np.random.default_rng(4)
    blocks = [_random_block(rng, "G", 2, 1, 1), _random_block(rng, "S", 0, 1, 1)]
    options = dict(connections=[["S.in0", "G.out0"], ["G.in0", "S.out0"]], inplist=["S.in0"], outlist=["G.out0"],
                   inputs=["r"], outputs=["y"], name="loop")
    with pytest.raises(RuntimeError, match="algebraic loop"):
        _numeric_interconnect(blocks, **options)
    with pytest.raises(RuntimeError, match="algebraic loop"):
        interconnect_lti(blocks, **options)


def test_disturbance_on_a_force_input_adds_to_the_control():
    data = copy.deepcopy(SMALL)
    data["disturbances"].append({"input": "u", "weight": {"constant": 500.0}})
    g = build_generalized_plant(design_from_dict(data))
    G = QuarterCar.paper().linear_model(4000.0)
    w = 5.0
    assert response(g.P, "v_def", "w_u", w) == pytest.approx(500.0 * response(G, "v_def", "u", w))
    # the force weight sees the controller's u only, not the disturbance
    assert response(g.P, "z_u", "w_u", w) == 0.0


def test_shipped_quarter_car_design_builds():
    spec = load_design(QUARTER_CAR)
    g = build_generalized_plant(spec)
    assert g.controls == ("u",)
    assert set(g.measurements) <= set(QuarterCar.paper().linear_model(0.0).output_labels)
    assert g.P.nstates <= 12   # small enough for a sub-second LMI (DESIGN.md §6: 8 states 0.13 s)
    assert np.all(g.P.poles().real < 0)


# ----------------------------------------------------------------------------- vehicles
def mirror(name: str) -> str:
    """The left/right mirror image of a signal name (v_def_2L <-> v_def_2R; body roll flips sign)."""
    if name.endswith("L") or name.endswith("R"):
        return name[:-1] + ("R" if name.endswith("L") else "L")
    return name


ANTISYMMETRIC = ("phi", "omega_phi", "a_roll")


def test_six_axle_design_builds_and_is_left_right_symmetric():
    spec = load_design(SIX_AXLE)
    g = build_generalized_plant(spec)
    vehicle = MultiAxleVehicle.paper_six_axle()
    assert g.controls == tuple(vehicle.force_inputs) and g.ncon == 12
    assert len(set(g.measurements)) == g.nmeas
    # Mirror symmetry: swapping left and right on inputs and outputs (and flipping roll
    # signals) leaves P unchanged: M_out P(s) M_in = P(s) with signed permutations.
    inputs, outputs = list(g.P.input_labels), list(g.P.output_labels)

    def signed_permutation(labels):
        M = np.zeros((len(labels), len(labels)))
        for i, name in enumerate(labels):
            sign = -1.0 if any(name.endswith(q) for q in ANTISYMMETRIC) else 1.0
            M[labels.index(mirror(name)), i] = sign
        return M

    M_in, M_out = signed_permutation(inputs), signed_permutation(outputs)
    assert all(mirror(name) in inputs for name in inputs) and all(mirror(name) in outputs for name in outputs)
    for w in (2.0, 40.0):
        H = np.asarray(control.evalfr(g.P, 1j * w))
        np.testing.assert_allclose(M_out @ H @ M_in.T, H, rtol=1e-9, atol=1e-12 * np.abs(H).max())


def test_corners_all_expands_per_corner_and_corner_lists_select():
    data = {
        "plant": {"kind": "six_axle"},
        "nominal_damping": 5000.0,
        "disturbances": [{"input": "x_r", "corners": "all", "weight": {"integrator": {"gain": 0.05, "corner": 0.6}}}],
        "performance": [{"output": "a_heave", "weight": 1.0}, {"output": "u", "corners": "all", "weight": 1e-4}],
        "measurements": [{"output": "v_def", "corners": ["1L", "1R"], "noise": 0.01}],
    }
    g = build_generalized_plant(design_from_dict(data))
    vehicle = MultiAxleVehicle.paper_six_axle()
    assert g.disturbances == tuple(f"w_x_r_{c}" for c in vehicle.corners) + ("n_v_def_1L", "n_v_def_1R")
    assert g.performance == ("z_a_heave",) + tuple(f"z_u_{c}" for c in vehicle.corners)
    assert g.measurements == ("v_def_1L", "v_def_1R")
    G = vehicle.linear_model(5000.0)
    w = 7.0
    assert response(g.P, "v_def_1R", "w_x_r_3L", w) == pytest.approx(
        response(G, "v_def_1R", "x_r_3L", w) * at(weights.integrator(0.05, 0.6), w), rel=1e-9)


def test_six_axle_parameter_overrides_and_per_corner_nominal_damping():
    data = yaml.safe_load(SIX_AXLE.read_text())
    data["plant"]["parameters"] = {"pitch_inertia": 5.0e4}
    data["nominal_damping"] = [4000.0 + 100 * i for i in range(12)]
    g = build_generalized_plant(design_from_dict(data))
    assert g.plant.pitch_inertia == 5.0e4
    np.testing.assert_allclose(g.c_nom, data["nominal_damping"])
    expected = MultiAxleVehicle.paper_six_axle(pitch_inertia=5.0e4).linear_model(data["nominal_damping"])
    np.testing.assert_allclose(g.design_model.A, expected.A)


def test_multi_axle_kind_takes_full_parameters():
    parameters = dict(sprung_mass=4000.0, pitch_inertia=8000.0, roll_inertia=2000.0, axle_positions=[0.0, 3.0],
                      cg_position=1.5, track_width=1.8, suspension_stiffness=60000.0, tire_stiffness=4e5,
                      unsprung_mass=80.0)
    data = {**copy.deepcopy(SMALL), "plant": {"kind": "multi_axle", "parameters": parameters}}
    data["disturbances"][0]["corners"] = "all"
    data["performance"] = [{"output": "a_heave", "weight": 1.0}, {"output": "u", "corners": "all", "weight": 1e-4}]
    data["measurements"] = [{"output": "v_def", "corners": "all", "noise": 0.01}]
    g = build_generalized_plant(design_from_dict(data))
    assert g.ncon == 4 and g.nmeas == 4 and g.plant.sprung_mass == 4000.0


# ----------------------------------------------------------------------------- errors
def with_change(path, value):
    data = copy.deepcopy(SMALL)
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


DELETE = object()


@pytest.mark.parametrize("path, value, field, words", [
    (("colour",), "red", "colour", "unknown key"),
    (("plant", "kind"), "bicycle", "plant.kind", "quarter_car"),
    (("plant", "wheels"), 4, "plant.wheels", "unknown key"),
    (("plant", "parameters"), {"spring": 1.0}, "plant.parameters.spring", "sprung_mass"),
    (("plant", "parameters"), {"sprung_mass": -5.0}, "plant.parameters.sprung_mass", "> 0"),
    (("nominal_damping",), -1.0, "nominal_damping", ">= 0"),
    (("nominal_damping",), [1.0, 2.0], "nominal_damping", "one value per corner"),
    (("nominal_damping",), "soft", "nominal_damping", "number"),
    (("disturbances",), DELETE, "disturbances", "missing"),
    (("disturbances",), [], "disturbances", "at least 1"),
    (("disturbances", 0, "input"), "x_road", "disturbances[0].input", "x_r, u"),
    (("performance", 1, "output"), "x_deff", "performance[1].output", "valid: a_s"),
    (("performance", 1, "weight"), {"makeweight": {"dcgain": "big", "crossover": 1.0, "hfgain": 2.0}},
     "performance[1].weight.makeweight.dcgain", "number"),
    (("performance", 1, "weight"), {"makeweight": {"dcgain": 0.1, "crossover": 1.0}},
     "performance[1].weight.makeweight.hfgain", "missing"),
    (("performance", 2, "weight"), {"makeweight": {"dcgain": 2.0, "crossover": 1.0, "hfgain": 3.0}},
     "performance[2].weight.makeweight", "strictly between"),
    (("performance", 2, "weight"), {"makeweight": {"dcgain": 0.1, "crossover": [1.0, 2.0, 3.0], "hfgain": 3.0}},
     "performance[2].weight.makeweight.crossover", "[freq, mag]"),
    (("performance", 2, "weight"), {"makeweight": {"dcgain": 0.1, "crossover": 1.0, "hfgain": 3.0, "order": 0}},
     "performance[2].weight.makeweight.order", "greater than or equal to 1"),
    (("performance", 2, "weight"), {"makeweight": {"dcgain": 0.1, "crossover": 1.0, "hfgain": 3.0, "Order": 2}},
     "performance[2].weight.makeweight.Order", "unknown key"),
    (("performance", 0, "weight"), {"constant": 1.0, "wk": {"gain": 1.0}}, "performance[0].weight", "exactly one"),
    (("performance", 0, "weight"), {}, "performance[0].weight", "exactly one"),
    (("performance", 0, "weight"), "heavy", "performance[0].weight", "a weight must be"),
    (("performance", 0, "weight"), {"wk": {"gain": -1.0}}, "performance[0].weight.wk.gain", "greater than 0"),
    (("performance", 0, "weight"), {"tf": {"num": [1.0], "den": [1.0, -2.0]}}, "performance[0].weight.tf.den",
     "stable"),
    (("performance", 0, "weight"), {"tf": {"num": [1.0, 0.0, 0.0], "den": [1.0, 2.0]}}, "performance[0].weight.tf",
     "proper"),
    (("performance", 0, "weight"), {"integrator": {"gain": 1.0}}, "performance[0].weight.integrator.corner",
     "missing"),
    (("performance", 0, "corners"), ["1L"], "performance[0].corners[0]", "unknown corner"),
    (("performance", 0, "name"), "z_x_def", "performance[0].name", "used twice"),
    (("measurements", 0, "output"), "u", "measurements[0].output", "unknown signal"),
    (("measurements", 1, "noise"), {"constant": float("nan")}, "measurements[1].noise.constant", "finite"),
    (("measurements", 1, "output"), "x_def", "measurements[1].output", "second measurement"),
    (("solver",), "fast", "solver", "dictionary"),
    (("solver",), {"backof": 0.1}, "solver.backof", "unknown hinfsyn option; valid: method, gamma, backoff"),
])
def test_every_design_error_names_the_field(path, value, field, words):
    error = error_of(with_change(path, value))
    assert error.field == field
    assert str(error).startswith(f"<dict>: {field}: ")
    assert words in str(error)
    assert isinstance(error, ValueError)


def test_vehicle_per_corner_signal_without_corners_hints_at_corners():
    data = yaml.safe_load(SIX_AXLE.read_text())
    data["measurements"] = [{"output": "v_def", "noise": 0.01}]
    error = error_of(data)
    assert error.field == "measurements[0].output"
    assert "corners: all" in str(error) and "v_def_1L" in str(error)


def test_load_design_errors_carry_the_file_path(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(with_change(("performance", 1, "output"), "nope")))
    with pytest.raises(DesignFileError, match=rf"^{path}: performance\[1\].output: unknown signal 'nope'"):
        load_design(path)
    path.write_text("plant: {kind: quarter_car\n")
    with pytest.raises(DesignFileError, match="not valid YAML"):
        load_design(path)
    path.write_text("- just\n- a list\n")
    with pytest.raises(DesignFileError, match="must be a mapping"):
        load_design(path)
    with pytest.raises(DesignFileError, match="cannot read"):
        load_design(tmp_path / "missing.yaml")


def test_module_docstring_example_is_a_valid_design():
    import synthesis.design as module

    text = module.__doc__.split("::\n", 1)[1].split("\n\n", 1)[0]
    spec = design_from_dict(yaml.safe_load(text))
    g = build_generalized_plant(spec)
    assert g.measurements == ("v_def",) and g.performance == ("z_a_s", "z_u")


def test_bare_number_is_a_constant_weight():
    data = with_change(("performance", 1, "weight"), 7.0)
    spec = design_from_dict(data)
    assert spec.performance[1].weight.constant == 7.0


def test_spec_is_frozen():
    spec = design_from_dict(SMALL)
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="frozen"):
        spec.nominal_damping = 1.0  # type: ignore[misc]
    assert isinstance(spec, DesignSpec)


# ----------------------------------------------------------------------------- synthesis
requires_hinfsyn = pytest.mark.skipif(importlib.util.find_spec("synthesis.hinfsyn") is None,
                                      reason="synthesis.hinfsyn is not available")


@requires_hinfsyn
def test_synthesize_quarter_car_certifies_and_hashes_the_file():
    design = synthesize(QUARTER_CAR)
    assert design.weights_sha256 == hashlib.sha256(QUARTER_CAR.read_bytes()).hexdigest()
    assert design.weights_text == QUARTER_CAR.read_text()
    result = design.result
    K = design.controller
    assert list(K.input_labels) == list(design.measurements)
    assert list(K.output_labels) == list(design.controls)
    # Certificate, recomputed here independently of hinfsyn: lft(P, K) stable and
    # its H-infinity norm (slycot AB13DD via control.norm) within gamma.
    P = design.generalized_plant.P
    closed = P.lft(K, nu=design.generalized_plant.ncon, ny=design.generalized_plant.nmeas)
    assert np.all(closed.poles().real < 0)
    norm = control.norm(closed, "inf")
    assert norm == pytest.approx(result.certified_norm, rel=1e-3)
    assert norm <= result.gamma * (1 + 1e-3)
    assert result.gamma_opt <= result.gamma * (1 + 1e-9)


@requires_hinfsyn
def test_synthesize_spec_object_hashes_its_canonical_text():
    spec = design_from_dict(SMALL)
    design = synthesize(spec)
    assert design.weights_sha256 == hashlib.sha256(design.weights_text.encode()).hexdigest()
    assert yaml.safe_load(design.weights_text) == spec.model_dump(mode="json")


@requires_hinfsyn
def test_synthesize_options_override_the_file_and_unknown_ones_raise(tmp_path):
    data = copy.deepcopy(SMALL)
    data["solver"] = {"backoff": 0.2}
    spec = design_from_dict(data)
    backed_off = synthesize(spec)
    assert backed_off.result.gamma == pytest.approx(1.2 * backed_off.result.gamma_opt, rel=1e-6)
    optimal = synthesize(spec, backoff=0.0)
    assert optimal.options["backoff"] == 0.0
    assert optimal.result.gamma == pytest.approx(optimal.result.gamma_opt, rel=1e-6)
    with pytest.raises(ValueError, match="bakoff"):
        synthesize(spec, bakoff=0.1)
    data["solver"] = {"backoff": -1.0}
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(DesignFileError, match=rf"^{path}: solver.backoff: "):
        synthesize(path)


@requires_hinfsyn
def test_synthesize_hashes_the_exact_bytes_of_a_crlf_file(tmp_path):
    path = tmp_path / "crlf.yaml"
    path.write_bytes(yaml.safe_dump(SMALL).replace("\n", "\r\n").encode())
    design = synthesize(path)
    assert design.weights_sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert design.weights_text.encode() == path.read_bytes()


def test_exponent_numbers_without_a_dot_read_as_numbers(tmp_path):
    # PyYAML (YAML 1.1) reads "1e-4" and "5e3" as strings; a MATLAB user writes them that way.
    path = tmp_path / "w.yaml"
    text = yaml.safe_dump(SMALL).replace("4000.0", "4e3").replace("300.0", "3e2").replace("0.0001", "1e-4")
    assert "nominal_damping: 4e3" in text and "dcgain: 1e-4" in text
    path.write_text(text)
    spec = load_design(path)
    assert spec.nominal_damping == 4000.0
    assert spec.performance[2].weight.makeweight.crossover == (300.0, 2.5e-4)
    assert spec.performance[2].weight.makeweight.dcgain == 1e-4


#: A small left/right symmetric two-axle vehicle (18-state P): halves of 9 states solve in ~1 s.
TWO_AXLE = {
    "plant": {"kind": "multi_axle", "parameters": dict(
        sprung_mass=4000.0, pitch_inertia=8000.0, roll_inertia=2000.0, axle_positions=[0.0, 3.0], cg_position=1.5,
        track_width=1.8, suspension_stiffness=60000.0, tire_stiffness=4e5, unsprung_mass=80.0)},
    "nominal_damping": 3000.0,
    "disturbances": [{"input": "x_r", "corners": "all", "weight": {"integrator": {"gain": 0.05, "corner": 0.6}}}],
    "performance": [{"output": "a_heave", "weight": 1.0}, {"output": "a_roll", "weight": 0.5},
                    {"output": "x_def", "corners": "all", "weight": 5.0},
                    {"output": "u", "corners": "all", "weight": 1e-4}],
    "measurements": [{"output": "v_def", "corners": "all", "noise": 0.01}],
    "structure": "mirror",
}

requires_symmetry = pytest.mark.skipif(importlib.util.find_spec("synthesis.symmetry") is None,
                                       reason="synthesis.symmetry is not available")


@requires_hinfsyn
@requires_symmetry
def test_mirror_structure_solves_the_halves_and_certifies_the_whole():
    design = synthesize(design_from_dict(TWO_AXLE))
    halves = design.details
    assert design.result.gamma == pytest.approx(max(halves.gamma_symmetric, halves.gamma_antisymmetric), rel=1e-9)
    assert list(design.controller.input_labels) == [f"v_def_{c}" for c in ("1L", "1R", "2L", "2R")]
    # Independent certificate of the assembled K on the full P (slycot AB13DD).
    g = design.generalized_plant
    closed = g.P.lft(design.controller, nu=g.ncon, ny=g.nmeas)
    assert np.all(closed.poles().real < 0)
    assert control.norm(closed, "inf") <= design.result.gamma * (1 + 1e-3)


@requires_symmetry
def test_mirror_structure_checks_its_own_options():
    data = copy.deepcopy(TWO_AXLE)
    data["solver"] = {"symmetry_tol": 1e-8, "method": "riccati"}   # method is hinfsyn's, not hinfsyn_mirror's
    error = error_of(data)
    assert error.field == "solver.method" and "symmetry_tol" in str(error)


@pytest.mark.slow
@requires_hinfsyn
@requires_symmetry
def test_mirror_structure_reaches_the_full_lmi_optimum():
    # The split is exact (synthesis.symmetry docstring), so both routes find the same gamma_opt.
    mirror = synthesize(design_from_dict(TWO_AXLE))
    full = synthesize(design_from_dict({**TWO_AXLE, "structure": "full"}))
    assert mirror.result.gamma_opt == pytest.approx(full.result.gamma_opt, rel=1e-4)
