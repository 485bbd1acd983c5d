"""Tests of plants.multi_axle.

The independent references are written out in this file:

* Lagrange's equations from the energy expressions, corner by corner, with
  CasADi's symbolic differentiation (not the module's geometry matrix);
* the quarter car (plants.quarter_car, itself checked against the analytic
  2-DOF solution in test_quarter_car.py) for a one-axle vehicle;
* the statics of a rigid beam on series springs (lever rule for two axles);
* the paper's vehicle data, §IV.B (DESIGN.md §2).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from plants import (GRAVITY, PAPER_PITCH_INERTIA_BAND, PAPER_ROLL_INERTIA_BAND, MultiAxleVehicle,
                    QuarterCar)
from plants.multi_axle import CORNER_OUTPUTS


def _asymmetric_vehicle(**overrides) -> MultiAxleVehicle:
    """A 4-axle vehicle with every per-axle parameter different and an off-centre CG."""
    params = dict(sprung_mass=7000.0, pitch_inertia=2.9e4, roll_inertia=5.1e3,
                  axle_positions=(0.2, 1.5, 3.1, 4.0), cg_position=1.9, track_width=1.8,
                  suspension_stiffness=(120e3, 150e3, 170e3, 190e3), tire_stiffness=(450e3, 520e3, 480e3, 600e3),
                  unsprung_mass=(180.0, 210.0, 230.0, 160.0), cg_lateral_offset=0.12, name="asym")
    params.update(overrides)
    return MultiAxleVehicle(**params)


def _dc_gain(model):
    return -model.C @ np.linalg.solve(model.A, model.B) + model.D


def _index(labels, name):
    return list(labels).index(name)


# -- independent Lagrange assembly ------------------------------------------------------

def _lagrange_matrices(vehicle: MultiAxleVehicle, c: np.ndarray):
    """M, C, K, road and force input matrices from the energies, corner by corner.

    The corner formula is the documented convention of the module docstring:
    body displacement above a corner = z - (x_axle - x_cg) theta + y phi, with y the
    corner's lateral position left of the CG.
    """
    n_c = 2 * len(vehicle.axle_positions)
    q, qd = ca.SX.sym("q", 3 + n_c), ca.SX.sym("qd", 3 + n_c)
    xr, u = ca.SX.sym("xr", n_c), ca.SX.sym("u", n_c)
    kinetic = 0.5 * (vehicle.sprung_mass * qd[0] ** 2 + vehicle.pitch_inertia * qd[1] ** 2
                     + vehicle.roll_inertia * qd[2] ** 2)
    potential, dissipation, virtual_work = 0, 0, 0
    j = 0
    for i, x_axle in enumerate(vehicle.axle_positions):
        behind_cg = x_axle - vehicle.cg_position
        for y in (vehicle.track_width / 2 - vehicle.cg_lateral_offset,      # left wheel
                  -vehicle.track_width / 2 - vehicle.cg_lateral_offset):    # right wheel
            body = q[0] - behind_cg * q[1] + y * q[2]
            body_rate = qd[0] - behind_cg * qd[1] + y * qd[2]
            wheel, wheel_rate = q[3 + j], qd[3 + j]
            kinetic += 0.5 * vehicle.unsprung_mass[i] * wheel_rate ** 2
            potential += 0.5 * vehicle.suspension_stiffness[i] * (body - wheel) ** 2
            potential += 0.5 * vehicle.tire_stiffness[i] * (wheel - xr[j]) ** 2
            dissipation += 0.5 * c[j] * (body_rate - wheel_rate) ** 2
            # Damper force u_j pushes the body down and the wheel up.
            virtual_work += -u[j] * (body - wheel)
            j += 1
    gradient_v = ca.gradient(potential, q)
    expressions = [ca.hessian(kinetic, qd)[0], ca.hessian(dissipation, qd)[0], ca.hessian(potential, q)[0],
                   -ca.jacobian(gradient_v, xr), ca.jacobian(ca.gradient(virtual_work, q), u)]
    evaluate = ca.Function("lagrange", [q, qd, xr, u], expressions)
    zeros = [np.zeros(3 + n_c), np.zeros(3 + n_c), np.zeros(n_c), np.zeros(n_c)]
    return [np.array(m) for m in evaluate(*zeros)]


def _first_order(M, C, K, E):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    B = np.vstack([np.zeros((n, E.shape[1])), np.linalg.solve(M, E)])
    return A, B


@pytest.mark.parametrize("make", [MultiAxleVehicle.paper_six_axle, _asymmetric_vehicle])
def test_state_space_matches_an_independent_lagrange_assembly(make):
    vehicle = make()
    rng = np.random.default_rng(1)
    c = rng.uniform(2000.0, 40_000.0, vehicle.n_corners)
    M, C, K, E_road, E_force = _lagrange_matrices(vehicle, c)
    A_ref, B_ref = _first_order(M, C, K, np.hstack([E_road, E_force]))
    model = vehicle.linear_model(c)
    np.testing.assert_allclose(model.A, A_ref, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(model.B, B_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(model.A)),
                               np.sort_complex(np.linalg.eigvals(A_ref)), rtol=1e-8)


def test_undamped_frequencies_match_the_lagrange_eigenproblem():
    # det(K - w^2 M) = 0 from the independent assembly vs the poles of linear_model(0).
    vehicle = MultiAxleVehicle.paper_six_axle()
    M, _, K, _, _ = _lagrange_matrices(vehicle, np.zeros(vehicle.n_corners))
    expected = np.sqrt(np.sort(scipy.linalg.eigh(K, M, eigvals_only=True)))
    eig = np.linalg.eigvals(vehicle.linear_model(0.0).A)
    assert np.allclose(eig.real, 0.0, atol=1e-8)
    np.testing.assert_allclose(np.sort(np.abs(eig.imag))[::2], expected, rtol=1e-9)
    # Body modes below 3 Hz, wheel hop near the quarter car's 9.3 Hz (DESIGN.md §2).
    hz = expected / (2 * np.pi)
    assert np.all(hz[:3] < 3.0) and np.all((hz[3:] > 8.5) & (hz[3:] < 9.6))


@pytest.mark.parametrize("n_axles", [1, 2, 3, 6])
def test_state_input_output_counts_and_names(n_axles):
    vehicle = MultiAxleVehicle(sprung_mass=3000.0 * n_axles, pitch_inertia=1e4, roll_inertia=2e3,
                               axle_positions=np.arange(n_axles) * 1.3, cg_position=0.0 if n_axles == 1 else 1.0,
                               track_width=2.0, suspension_stiffness=1.5e5, tire_stiffness=5e5, unsprung_mass=150.0)
    model = vehicle.linear_model(3000.0)
    n_c = 2 * n_axles
    assert model.nstates == 2 * (3 + n_c)
    assert list(model.state_labels[:3 + 1]) == ["z", "theta", "phi", "x_u_1L"]
    assert model.state_labels[3 + n_c] == "v_z"
    assert list(model.input_labels) == vehicle.road_inputs + vehicle.force_inputs
    assert vehicle.corners[:2] == ("1L", "1R") and vehicle.corners[-1] == f"{n_axles}R"
    for name in ("z", "theta", "phi", "v_z", "omega_theta", "omega_phi", "a_heave", "a_pitch", "a_roll"):
        assert name in model.output_labels
    for quantity in CORNER_OUTPUTS:
        assert all(name in model.output_labels for name in vehicle.corner_signals(quantity))
    assert model.noutputs == 9 + len(CORNER_OUTPUTS) * n_c


@pytest.mark.parametrize("make", [MultiAxleVehicle.paper_six_axle, _asymmetric_vehicle])
def test_constant_road_lifts_the_whole_vehicle_with_zero_deflection(make):
    vehicle = make()
    model = vehicle.linear_model(np.linspace(2000.0, 9000.0, vehicle.n_corners))
    dc = _dc_gain(model)[:, :vehicle.n_corners].sum(axis=1)   # same height under every wheel
    out = dict(zip(model.output_labels, dc))
    assert out["z"] == pytest.approx(1.0, rel=1e-10)
    for name in ("theta", "phi", "v_z", "a_heave", "a_pitch", "a_roll"):
        assert out[name] == pytest.approx(0.0, abs=1e-9), name
    for corner in vehicle.corners:
        assert out[f"x_def_{corner}"] == pytest.approx(0.0, abs=1e-9)
        assert out[f"tire_force_{corner}"] == pytest.approx(0.0, abs=1e-4)
        assert out[f"a_s_{corner}"] == pytest.approx(0.0, abs=1e-9)


def test_sign_conventions_front_bump_pitches_nose_up_left_bump_rolls_left_up():
    vehicle = MultiAxleVehicle.paper_six_axle()
    model = vehicle.linear_model(5000.0)
    dc = _dc_gain(model)
    out = list(model.output_labels)
    front = dc[:, 0] + dc[:, 1]                     # x_r_1L + x_r_1R raised
    assert front[out.index("theta")] > 0.0          # nose up
    left = dc[:, 0::2][:, :vehicle.n_axles].sum(axis=1)   # every left wheel raised
    assert left[out.index("phi")] > 0.0             # left side up
    # Positive damper force compresses its own corner's spring (pushes body down there).
    u_1L = _index(model.input_labels, "u_1L")
    assert dc[out.index("x_def_1L"), u_1L] < 0.0
    assert model.D[out.index("a_s_1L"), u_1L] < 0.0 and model.D[out.index("a_u_1L"), u_1L] > 0.0


def test_left_right_symmetric_road_excites_no_roll():
    vehicle = MultiAxleVehicle.paper_six_axle()
    model = vehicle.linear_model(5000.0)
    # Symmetric road: left and right wheels of every axle see the same bump train, delayed by axle.
    t = np.linspace(0.0, 3.0, 3001)
    rng = np.random.default_rng(7)
    track = np.cumsum(rng.normal(0.0, 1e-3, t.size))
    track -= track[0]
    delays = vehicle.wheel_delays(10.0)
    road = np.column_stack([np.interp(t - d, t, track, left=0.0) for d in delays])
    inputs = np.hstack([road, np.zeros_like(road)])
    outputs = ["phi", "omega_phi", "a_roll", "theta", "z"]
    rows = [_index(model.output_labels, name) for name in outputs]
    lti = scipy.signal.StateSpace(model.A, model.B, model.C[rows], model.D[rows])
    _, y, _ = scipy.signal.lsim(lti, inputs, t)
    phi, omega_phi, a_roll, theta, z = y.T
    assert np.max(np.abs(z)) > 1e-3 and np.max(np.abs(theta)) > 1e-4    # the road does excite the body
    # Roll stays at round-off level (the pitch it is compared with is of order 1e-3 rad).
    assert np.max(np.abs(phi)) < 1e-12 * np.max(np.abs(theta))
    assert np.max(np.abs(omega_phi)) < 1e-10 * np.max(np.abs(theta))
    assert np.max(np.abs(a_roll)) < 1e-8 * np.max(np.abs(theta))
    # Also structurally: the roll rows see a zero frequency response from every symmetric input pair
    # (road or damper force), while pitch does not.
    out = list(model.output_labels)
    n_c = vehicle.n_corners
    for f_hz in (0.5, 1.5, 5.0, 9.3):
        response = model(2j * np.pi * f_hz)
        for block in (slice(0, n_c), slice(n_c, 2 * n_c)):
            part = response[:, block]
            sym = part[:, 0::2] + part[:, 1::2]
            pitch = np.max(np.abs(sym[out.index("theta")]))
            assert pitch > 1e-9
            for name in ("phi", "omega_phi", "a_roll"):
                assert np.max(np.abs(sym[out.index(name)])) < 1e-12 * pitch * (1 + f_hz) ** 2


def test_antisymmetric_road_excites_roll_but_no_heave_or_pitch():
    vehicle = MultiAxleVehicle.paper_six_axle()
    model = vehicle.linear_model(5000.0)
    for f_hz in (0.5, 2.0, 9.3):
        response = model(2j * np.pi * f_hz)
        anti = response[:, 0:vehicle.n_corners:2] - response[:, 1:vehicle.n_corners:2]
        roll = np.min(np.abs(anti[_index(model.output_labels, "phi")]))
        assert roll > 1e-3      # rad per metre of antisymmetric road, on every axle
        for name in ("z", "theta"):
            assert np.max(np.abs(anti[_index(model.output_labels, name)])) < 1e-12 * roll
        for name in ("a_heave", "a_pitch"):
            assert np.max(np.abs(anti[_index(model.output_labels, name)])) < 1e-10 * roll * (1 + f_hz) ** 2


@pytest.mark.parametrize("c", [0.0, 2000.0, 5000.0, 40_000.0])
@pytest.mark.parametrize("roll_inertia", [500.0, 8000.0])
def test_one_axle_vehicle_reduces_to_the_quarter_car(c, roll_inertia):
    # One axle under the CG: pitch decouples completely (G's pitch column is zero). Driving both
    # wheels with the same road (and the same damper force) leaves roll unexcited, so heave of a
    # body of mass 2 m_s on two quarter-car corners is exactly the quarter car:
    #   2 m_s z'' = -2 [k_s (z - x_u) + c (z' - x_u')]  <=>  m_s z'' = -k_s x_def - c v_def.
    qc = QuarterCar.paper()
    vehicle = MultiAxleVehicle(sprung_mass=2 * qc.sprung_mass, pitch_inertia=1234.0, roll_inertia=roll_inertia,
                               axle_positions=(0.0,), cg_position=0.0, track_width=1.7,
                               suspension_stiffness=qc.suspension_stiffness, tire_stiffness=qc.tire_stiffness,
                               unsprung_mass=qc.unsprung_mass)
    model, reference = vehicle.linear_model(c), qc.linear_model(c)
    outputs = {"a_heave": "a_s", "z": "x_s", "a_s_1L": "a_s", "x_def_1R": "x_def", "tire_force_1L": "tire_force"}
    for f_hz in (0.2, 1.2, 3.0, 9.3, 25.0):
        s = 2j * np.pi * f_hz
        response, expected = model(s), reference(s)
        for vehicle_name, qc_name in outputs.items():
            row, qc_row = _index(model.output_labels, vehicle_name), _index(reference.output_labels, qc_name)
            road = response[row, 0] + response[row, 1]
            force = response[row, 2] + response[row, 3]
            assert road == pytest.approx(expected[qc_row, 0], rel=1e-9, abs=1e-12), vehicle_name
            assert force == pytest.approx(expected[qc_row, 1], rel=1e-9, abs=1e-15), vehicle_name
    # Each tyre carries half the body plus its wheel: the quarter car's static load.
    np.testing.assert_allclose(vehicle.static_tire_loads, qc.static_tire_loads[0], rtol=1e-12)


# -- static loads -------------------------------------------------------------------------

def _beam_on_series_springs(vehicle: MultiAxleVehicle) -> np.ndarray:
    """Static tyre loads of a rigid body on corner springs in series with tyres, solved here.

    Spring force F_j (compression positive) holds the body up: sum F_j = m_s g,
    sum F_j a_j = 0 and sum F_j y_j = 0 (moments about the CG, a_j behind it,
    y_j left of it). The body sinks at corner j by d_j = w - a_j t + y_j r
    (unknowns w, t, r: rigid-body sink, nose-down pitch, right-down roll); the
    wheel sinks (F_j + m_u g) / k_t and the spring shortens F_j / k_s, so
    d_j = F_j / k_s + (F_j + m_u g) / k_t, i.e. F_j = k_series (d_j - m_u g / k_t).
    Tyre load = F_j + m_u g.
    """
    a = np.repeat(np.asarray(vehicle.axle_positions) - vehicle.cg_position, 2)
    y = np.tile([vehicle.track_width / 2, -vehicle.track_width / 2], len(vehicle.axle_positions))
    y = y - vehicle.cg_lateral_offset
    ks = np.repeat(vehicle.suspension_stiffness, 2)
    kt = np.repeat(vehicle.tire_stiffness, 2)
    mu_g = np.repeat(vehicle.unsprung_mass, 2) * GRAVITY
    k_series = 1.0 / (1.0 / ks + 1.0 / kt)
    # Three equilibrium equations, linear in (w, t, r).
    basis = np.column_stack([np.ones_like(a), -a, y])
    weights = np.column_stack([np.ones_like(a), a, y])
    lhs = weights.T @ (k_series[:, None] * basis)
    rhs = np.array([vehicle.sprung_mass * GRAVITY, 0.0, 0.0]) + weights.T @ (k_series * mu_g / kt)
    w_t_r = np.linalg.solve(lhs, rhs)
    spring_forces = k_series * (basis @ w_t_r - mu_g / kt)
    return spring_forces + mu_g


@pytest.mark.parametrize("make", [MultiAxleVehicle.paper_six_axle, _asymmetric_vehicle])
def test_static_tire_loads_sum_to_weight_and_match_a_beam_on_springs(make):
    vehicle = make()
    loads = vehicle.static_tire_loads
    total = (vehicle.sprung_mass + 2 * sum(vehicle.unsprung_mass)) * GRAVITY
    assert loads.shape == (vehicle.n_corners,)
    assert loads.sum() == pytest.approx(total, rel=1e-12)
    np.testing.assert_allclose(loads, _beam_on_series_springs(vehicle), rtol=1e-10)
    # Moment balance about the CG: tyre loads minus wheel weights are the spring forces on the body.
    spring = loads - np.repeat(vehicle.unsprung_mass, 2) * GRAVITY
    assert spring @ vehicle.corner_longitudinal_positions == pytest.approx(0.0, abs=1e-6 * total)
    assert spring @ vehicle.corner_lateral_positions == pytest.approx(0.0, abs=1e-6 * total)


def test_static_loads_of_two_axles_follow_the_lever_rule():
    # Two axles: statically determinate. Front axle carries m_s g (L - x_cg) / L, split evenly
    # left/right on the centreline, plus each wheel's own weight.
    vehicle = MultiAxleVehicle(sprung_mass=1500.0, pitch_inertia=2500.0, roll_inertia=500.0,
                               axle_positions=(0.0, 2.7), cg_position=1.1, track_width=1.6,
                               suspension_stiffness=(30e3, 25e3), tire_stiffness=(200e3, 220e3),
                               unsprung_mass=(40.0, 45.0))
    front = 1500.0 * GRAVITY * (2.7 - 1.1) / 2.7 / 2 + 40.0 * GRAVITY
    rear = 1500.0 * GRAVITY * 1.1 / 2.7 / 2 + 45.0 * GRAVITY
    np.testing.assert_allclose(vehicle.static_tire_loads, [front, front, rear, rear], rtol=1e-12)


def test_lateral_cg_offset_loads_that_side():
    vehicle = _asymmetric_vehicle(cg_lateral_offset=0.2)   # toward the left wheels
    loads = vehicle.static_tire_loads
    assert np.all(loads[0::2] > loads[1::2])


# -- the paper's vehicle and the protocol -------------------------------------------------

def test_paper_six_axle_parameters():
    vehicle = MultiAxleVehicle.paper_six_axle()
    # Paper §IV.B (DESIGN.md §2).
    assert vehicle.corners == ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R", "5L", "5R", "6L", "6R")
    assert vehicle.n_corners == 12 and vehicle.n_axles == 6
    assert vehicle.sprung_mass == 9000.0
    assert vehicle.axle_positions == (0.0, 1.0, 1.9, 2.4, 3.0, 3.6)
    assert vehicle.cg_position == 1.7 and vehicle.track_width == 2.0 and vehicle.cg_lateral_offset == 0.0
    np.testing.assert_array_equal(vehicle.suspension_stiffnesses, [130e3] * 2 + [180e3] * 10)
    np.testing.assert_array_equal(vehicle.tire_stiffnesses, [500e3] * 12)
    np.testing.assert_array_equal(vehicle.unsprung_masses, [200.0] * 12)
    assert vehicle.total_mass == 9000.0 + 12 * 200.0
    # Not in the paper: documented defaults from scaled radii of gyration (DESIGN.md §2).
    assert vehicle.pitch_inertia == 3.6e4 and vehicle.roll_inertia == 4.4e3
    assert PAPER_PITCH_INERTIA_BAND == (2.5e4, 7.5e4) and PAPER_ROLL_INERTIA_BAND == (4.0e3, 6.5e3)
    # Radii of gyration about 2.0 m and 0.7 m for the 9000 kg body.
    assert np.sqrt(vehicle.pitch_inertia / 9000.0) == pytest.approx(2.0, abs=0.01)
    assert np.sqrt(vehicle.roll_inertia / 9000.0) == pytest.approx(0.7, abs=0.01)
    low = MultiAxleVehicle.paper_six_axle(pitch_inertia=PAPER_PITCH_INERTIA_BAND[0])
    assert low.pitch_inertia == 2.5e4 and low.roll_inertia == 4.4e3


def test_plant_protocol_members():
    vehicle = MultiAxleVehicle.paper_six_axle()
    assert vehicle.signal("v_def", "2R") == "v_def_2R"
    assert vehicle.corner_signals("a_s")[:3] == ["a_s_1L", "a_s_1R", "a_s_2L"]
    assert vehicle.road_inputs[0] == "x_r_1L" and vehicle.force_inputs[-1] == "u_6R"
    assert vehicle.body_acceleration_output == "a_heave" and vehicle.body_displacement_output == "z"
    assert vehicle.wheel_tracks == ("left", "right") * 6
    np.testing.assert_allclose(vehicle.wheel_delays(12.0), np.repeat([0.0, 1.0, 1.9, 2.4, 3.0, 3.6], 2) / 12.0)
    # Delays are measured from the front axle even when positions do not start at 0.
    np.testing.assert_allclose(_asymmetric_vehicle().wheel_delays(2.0), np.repeat([0.0, 1.3, 2.9, 3.8], 2) / 2.0)
    # Corner geometry: body over corner 1L moves with z, -(0 - 1.7) theta = +1.7 theta, +1 phi.
    np.testing.assert_allclose(vehicle.corner_geometry[0], [1.0, 1.7, 1.0])
    np.testing.assert_allclose(vehicle.corner_geometry[-1], [1.0, -1.9, -1.0])


def test_outputs_are_consistent_with_the_states():
    vehicle = _asymmetric_vehicle()
    model = vehicle.linear_model(np.full(vehicle.n_corners, 4000.0))
    A, B, C, D = model.A, model.B, model.C, model.D
    out = {name: i for i, name in enumerate(model.output_labels)}
    st = {name: i for i, name in enumerate(model.state_labels)}
    for acc, rate in (("a_heave", "v_z"), ("a_pitch", "omega_theta"), ("a_roll", "omega_phi")):
        np.testing.assert_array_equal(C[out[acc]], A[st[rate]])
        np.testing.assert_array_equal(D[out[acc]], B[st[rate]])
    g = vehicle.corner_geometry
    for j, corner in enumerate(vehicle.corners):
        np.testing.assert_array_equal(C[out[f"a_u_{corner}"]], A[st[f"v_u_{corner}"]])
        body_acc = g[j] @ C[[out["a_heave"], out["a_pitch"], out["a_roll"]]]
        np.testing.assert_allclose(C[out[f"a_s_{corner}"]], body_acc, rtol=1e-12, atol=1e-9)
        assert np.all(D[out[f"x_def_{corner}"]] == 0.0)
        np.testing.assert_allclose(C[out[f"v_def_{corner}"]], C[out[f"x_def_{corner}"]] @ A, atol=1e-9)
        np.testing.assert_allclose(D[out[f"v_def_{corner}"]], C[out[f"x_def_{corner}"]] @ B, atol=1e-12)
        np.testing.assert_array_equal(C[out[f"tire_force_{corner}"]],
                                      vehicle.tire_stiffnesses[j] * C[out[f"tire_defl_{corner}"]])
        # body velocity above the corner = deflection rate + wheel velocity (x_def = x_s - x_u)
        wheel_velocity = np.eye(model.nstates)[st[f"v_u_{corner}"]]
        np.testing.assert_allclose(C[out[f"v_s_{corner}"]], C[out[f"v_def_{corner}"]] + wheel_velocity,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(D[out[f"v_s_{corner}"]], 0.0)


def test_linear_damper_equals_force_input_fed_back_from_v_def():
    vehicle = _asymmetric_vehicle()
    c = np.linspace(1000.0, 30_000.0, vehicle.n_corners)
    open_loop, damped = vehicle.linear_model(0.0), vehicle.linear_model(c)
    u = [_index(open_loop.input_labels, n) for n in vehicle.force_inputs]
    v_def = [_index(open_loop.output_labels, n) for n in vehicle.corner_signals("v_def")]
    closed = open_loop.A + open_loop.B[:, u] @ np.diag(c) @ open_loop.C[v_def]
    np.testing.assert_allclose(damped.A, closed, rtol=1e-12, atol=1e-9)


def test_frozen_and_per_axle_values_are_broadcast():
    vehicle = MultiAxleVehicle.paper_six_axle()
    assert vehicle.tire_stiffness == (500e3,) * 6
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.sprung_mass = 1.0  # type: ignore[misc]


# -- validation -----------------------------------------------------------------------------

def _paper_params(**overrides):
    params = dict(sprung_mass=9000.0, pitch_inertia=3.6e4, roll_inertia=4.4e3,
                  axle_positions=(0.0, 1.0, 1.9, 2.4, 3.0, 3.6), cg_position=1.7, track_width=2.0,
                  suspension_stiffness=(130e3,) + (180e3,) * 5, tire_stiffness=500e3, unsprung_mass=200.0)
    params.update(overrides)
    return params


NAN = float("nan")


@pytest.mark.parametrize("field, bad", [
    ("sprung_mass", 0.0), ("sprung_mass", -9000.0), ("sprung_mass", NAN),
    ("pitch_inertia", 0.0), ("pitch_inertia", NAN), ("roll_inertia", -1.0), ("roll_inertia", float("inf")),
    ("track_width", 0.0), ("track_width", -2.0), ("track_width", NAN),
    ("cg_position", NAN), ("cg_lateral_offset", NAN),
    ("suspension_stiffness", 0.0), ("suspension_stiffness", (130e3, 180e3, -1.0, 180e3, 180e3, 180e3)),
    ("suspension_stiffness", (130e3, 180e3, NAN, 180e3, 180e3, 180e3)), ("suspension_stiffness", (130e3, 180e3)),
    ("tire_stiffness", -500e3), ("tire_stiffness", NAN), ("tire_stiffness", [500e3] * 7),
    ("unsprung_mass", 0.0), ("unsprung_mass", [200.0] * 5 + [NAN]), ("unsprung_mass", [[200.0] * 6]),
    ("axle_positions", (0.0, 1.0, 1.0, 2.4, 3.0, 3.6)),            # duplicate
    ("axle_positions", (0.0, 1.9, 1.0, 2.4, 3.0, 3.6)),            # not front to rear
    ("axle_positions", (0.0, 1.0, NAN, 2.4, 3.0, 3.6)),
    ("axle_positions", ()),
    ("name", 3),
])
def test_bad_parameters_raise_value_error_naming_the_field(field, bad):
    with pytest.raises(ValueError, match=field):
        MultiAxleVehicle(**_paper_params(**{field: bad}))


def test_duplicate_axle_positions_are_named_as_such():
    with pytest.raises(ValueError, match="axle_positions must not contain duplicates"):
        MultiAxleVehicle(**_paper_params(axle_positions=(0.0, 1.0, 1.9, 1.9, 3.0, 3.6)))


def test_cg_outside_the_wheelbase_is_allowed():
    vehicle = MultiAxleVehicle(**_paper_params(cg_position=-0.3))
    assert vehicle.static_tire_loads.sum() == pytest.approx(vehicle.total_mass * GRAVITY)


def test_one_axle_vehicle_needs_its_cg_over_the_axle():
    with pytest.raises(ValueError, match="cg_position"):
        MultiAxleVehicle(**_paper_params(axle_positions=(0.5,), cg_position=0.0, suspension_stiffness=1e5))
    # Round-off is snapped so that pitch decouples exactly.
    vehicle = MultiAxleVehicle(**_paper_params(axle_positions=(0.5,), cg_position=0.5 + 1e-12,
                                               suspension_stiffness=1e5))
    assert vehicle.cg_position == 0.5
    np.testing.assert_array_equal(vehicle.corner_geometry[:, 1], 0.0)


@pytest.mark.parametrize("bad", [-1.0, NAN, [5000.0] * 11, [[5000.0] * 12], [5000.0] * 11 + [-1.0]])
def test_bad_damping_raises(bad):
    with pytest.raises(ValueError, match="c must"):
        MultiAxleVehicle.paper_six_axle().linear_model(bad)


def test_bad_speed_corner_and_quantity_raise():
    vehicle = MultiAxleVehicle.paper_six_axle()
    with pytest.raises(ValueError, match="speed"):
        vehicle.wheel_delays(-3.0)
    with pytest.raises(ValueError, match="corner"):
        vehicle.signal("v_def", "7L")
    with pytest.raises(ValueError, match="quantity"):
        vehicle.corner_signals("vdef")
