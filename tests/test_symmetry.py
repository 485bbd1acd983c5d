"""Tests of synthesis.symmetry (left/right mirror split of a vehicle's generalized plant).

Independent references used here:

* the full plant's own frequency response (python-control evaluates P(s)),
  combined by hand as (L + R)/sqrt(2) and (L - R)/sqrt(2): the halves must
  reproduce it (analytic definition of the split);
* the counts of the halves' states from the vehicle's degrees of freedom
  (heave, pitch and one wheel per axle vs roll and one wheel per axle, two
  states each, plus one road-filter state per wheel);
* the unstructured full-order LMI on the whole plant (`synthesis.hinfsyn`)
  and slycot's Riccati controller (python-control `control.hinfsyn`), both
  certified by their own closed loops, for the optimal level;
* the orthogonal invariance of the H-infinity norm: the closed loop of the
  assembled controller has the norm max(norm of the symmetric half's closed
  loop, norm of the antisymmetric half's), each computed by slycot AB13DD.
"""

from __future__ import annotations

import copy

import control
import numpy as np
import pytest

from synthesis.certificate import certify
from synthesis.design import build_generalized_plant, design_from_dict
from synthesis.symmetry import (SymmetryError, assemble_controller, hinfsyn_mirror, mirror_name,
                                split_mirror)

#: A small left/right symmetric two-axle vehicle: P has 14 plant + 4 road-filter states.
TWO_AXLE = {
    "plant": {"kind": "multi_axle", "parameters": {
        "sprung_mass": 1800.0, "pitch_inertia": 2600.0, "roll_inertia": 650.0,
        "axle_positions": [0.0, 2.6], "cg_position": 1.15, "track_width": 1.6,
        "suspension_stiffness": [32000.0, 36000.0], "tire_stiffness": 210000.0,
        "unsprung_mass": [40.0, 46.0], "name": "two_axle"}},
    "nominal_damping": 1800.0,
    "disturbances": [{"input": "x_r", "corners": "all", "weight": {"integrator": {"gain": 0.05, "corner": 0.6}}}],
    "performance": [
        {"output": "a_heave", "weight": {"constant": 1.0}},
        {"output": "a_pitch", "weight": {"constant": 0.8}},
        {"output": "a_roll", "weight": {"constant": 0.5}},
        {"output": "x_def", "corners": "all", "weight": {"constant": 5.0}},
        {"output": "u", "corners": "all", "weight": {"constant": 1.0e-3}},
    ],
    "measurements": [{"output": "v_def", "corners": "all", "noise": {"constant": 0.01}}],
}


def _plant(data=None, **parameters):
    data = copy.deepcopy(TWO_AXLE if data is None else data)
    data["plant"]["parameters"].update(parameters)
    return build_generalized_plant(design_from_dict(data))


@pytest.fixture(scope="module")
def two_axle():
    return _plant()


@pytest.fixture(scope="module")
def split(two_axle):
    return split_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon)


@pytest.fixture(scope="module")
def mirror_design(two_axle):
    return hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, plant=two_axle.plant)


def _frequency_response(system, s):
    A, B, C, D = (np.asarray(M, dtype=float) for M in (system.A, system.B, system.C, system.D))
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D


# ----------------------------------------------------------------------------- naming
def test_mirror_name_swaps_every_corner_token_and_nothing_else():
    assert mirror_name("w_x_r_2L") == "w_x_r_2R"
    assert mirror_name("W_z_x_def_12R_x0") == "W_z_x_def_12L_x0"
    assert mirror_name("z_a_heave") == "z_a_heave"
    assert mirror_name("plant_phi") == "plant_phi"
    assert mirror_name("LR_1L") == "LR_1R"       # only delimited <axle><side> tokens


# ----------------------------------------------------------------------------- the split
def test_split_is_block_diagonal_and_orthogonal(two_axle, split):
    # Exactness: the transformed plant's off-diagonal blocks vanish to round-off.
    assert split.coupling <= 1e-12
    for T in (split.input_transform, split.output_transform, split.control_transform,
              split.measurement_transform):
        np.testing.assert_allclose(T @ T.T, np.eye(T.shape[0]), atol=1e-15)
    # Degrees of freedom: symmetric = heave, pitch, 2 wheels (x2 for rates) + 2 road filters;
    # antisymmetric = roll, 2 wheels (x2) + 2 road filters.
    assert split.state_sizes == (10, 8)
    sym, anti = split.symmetric, split.antisymmetric
    assert (sym.ncon, sym.nmeas, anti.ncon, anti.nmeas) == (2, 2, 2, 2)
    assert "z_a_heave" in sym.P.output_labels and "z_a_pitch" in sym.P.output_labels
    assert "z_a_roll" in anti.P.output_labels
    assert list(sym.P.input_labels[-2:]) == ["u_1s", "u_2s"]
    assert list(anti.P.output_labels[-2:]) == ["v_def_1a", "v_def_2a"]


def test_halves_reproduce_the_full_frequency_response(two_axle, split):
    P = two_axle.P
    inputs, outputs = list(P.input_labels), list(P.output_labels)
    sym, anti = split.symmetric.P, split.antisymmetric.P
    for s in (0.3j, 2.0j + 0.1, 9.0j, 60.0j):
        G = _frequency_response(P, s)
        transformed = split.output_transform @ G @ split.input_transform.T
        np.testing.assert_allclose(_frequency_response(split.transformed, s), transformed,
                                   atol=1e-12 * np.abs(G).max())
        # By hand from P's own response: road 1s -> heave is (1L + 1R)/sqrt(2), road 2a -> roll (2L - 2R)/sqrt(2).
        heave = G[outputs.index("z_a_heave")]
        roll = G[outputs.index("z_a_roll")]
        Gs = _frequency_response(sym, s)
        Ga = _frequency_response(anti, s)
        by_hand = (heave[inputs.index("w_x_r_1L")] + heave[inputs.index("w_x_r_1R")]) / np.sqrt(2)
        assert Gs[list(sym.output_labels).index("z_a_heave"), list(sym.input_labels).index("w_x_r_1s")] == \
            pytest.approx(by_hand, rel=1e-12)
        by_hand = (roll[inputs.index("w_x_r_2L")] - roll[inputs.index("w_x_r_2R")]) / np.sqrt(2)
        assert Ga[list(anti.output_labels).index("z_a_roll"), list(anti.input_labels).index("w_x_r_2a")] == \
            pytest.approx(by_hand, rel=1e-12)
        # Roll does not see symmetric roads, heave does not see antisymmetric ones.
        assert abs(roll[inputs.index("w_x_r_1L")] + roll[inputs.index("w_x_r_1R")]) <= 1e-12 * np.abs(roll).max()
        # The halves are the diagonal blocks of the transformed response; the rest vanishes.
        n_in_s = sym.ninputs - split.symmetric.ncon
        n_out_s = sym.noutputs - split.symmetric.nmeas
        n_w = P.ninputs - two_axle.ncon
        n_z = P.noutputs - two_axle.nmeas
        rows_s = np.r_[0:n_out_s, n_z:n_z + split.symmetric.nmeas]
        cols_s = np.r_[0:n_in_s, n_w:n_w + split.symmetric.ncon]
        rows_a = np.setdiff1d(np.arange(P.noutputs), rows_s)
        cols_a = np.setdiff1d(np.arange(P.ninputs), cols_s)
        scale = np.abs(G).max()
        np.testing.assert_allclose(transformed[np.ix_(rows_s, cols_s)], Gs, atol=1e-12 * scale)
        np.testing.assert_allclose(transformed[np.ix_(rows_a, cols_a)], Ga, atol=1e-12 * scale)
        assert np.abs(transformed[np.ix_(rows_s, cols_a)]).max() <= 1e-12 * scale
        assert np.abs(transformed[np.ix_(rows_a, cols_s)]).max() <= 1e-12 * scale


# ----------------------------------------------------------------------------- refusals
def test_lateral_cg_offset_is_refused_naming_the_cause():
    asymmetric = _plant(cg_lateral_offset=0.05)
    with pytest.raises(SymmetryError, match=r"cg_lateral_offset = 0\.05") as info:
        split_mirror(asymmetric.P, asymmetric.nmeas, asymmetric.ncon, plant=asymmetric.plant)
    assert "not left/right mirror symmetric" in str(info.value)
    assert info.value.channels            # the channels that break the mirror are listed
    # Without the plant object the channels are still named.
    with pytest.raises(SymmetryError, match="Channels that break the mirror"):
        split_mirror(asymmetric.P, asymmetric.nmeas, asymmetric.ncon)


def test_unequal_left_right_weights_are_refused_naming_the_channel():
    data = copy.deepcopy(TWO_AXLE)
    data["performance"][3] = {"output": "x_def", "corners": ["1L", "2L", "2R"], "weight": {"constant": 5.0}}
    data["performance"].append({"output": "x_def", "corners": ["1R"], "weight": {"constant": 7.0}})
    plant = _plant(data)
    with pytest.raises(SymmetryError, match=r"z_x_def_1[LR]") as info:
        split_mirror(plant.P, plant.nmeas, plant.ncon, plant=plant.plant)
    assert "left and right differ" in str(info.value)
    assert {"z_x_def_1L", "z_x_def_1R"} & set(info.value.channels)


def test_a_channel_without_mirror_image_is_refused():
    data = copy.deepcopy(TWO_AXLE)
    data["performance"][3] = {"output": "x_def", "corners": ["1L", "2L", "2R"], "weight": {"constant": 5.0}}
    plant = _plant(data)
    with pytest.raises(SymmetryError, match=r"performance output 'z_x_def_1L' has no mirror image 'z_x_def_1R'"):
        split_mirror(plant.P, plant.nmeas, plant.ncon)


def test_bad_arguments_raise_value_error(two_axle):
    with pytest.raises(ValueError, match="tol"):
        split_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, tol=0)
    with pytest.raises(ValueError, match="parallel"):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel="yes")
    with pytest.raises(ValueError, match="parallel"):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel=1)
    with pytest.raises(ValueError, match="worker_timeout"):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel=True, worker_timeout=0)
    with pytest.raises(ValueError, match="nmeas"):
        split_mirror(two_axle.P, 0, two_axle.ncon)
    with pytest.raises(TypeError):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, method="riccati")


# ----------------------------------------------------------------------------- synthesis
def test_structured_design_matches_the_unstructured_full_order_design(two_axle, mirror_design):
    from synthesis.hinfsyn import hinfsyn

    full = hinfsyn(two_axle.P, two_axle.nmeas, two_axle.ncon)          # one LMI on all 18 states
    result = mirror_design.result
    assert full.certificate.certified and result.certificate.certified
    # The optimum of the whole problem is the larger half's optimum (module docstring).
    assert result.gamma_opt == pytest.approx(full.gamma_opt, rel=5e-3)
    assert result.certified_norm == pytest.approx(full.certified_norm, rel=5e-3)
    assert result.gamma == pytest.approx(max(mirror_design.gamma_symmetric, mirror_design.gamma_antisymmetric),
                                         rel=1e-12)
    # slycot's Riccati controller, certified by its own closed loop, cannot beat the optimum.
    _, closed_loop, _, _ = control.hinfsyn(two_axle.P, two_axle.nmeas, two_axle.ncon)
    slycot_norm = float(control.linfnorm(closed_loop)[0])
    assert result.certified_norm <= slycot_norm * (1 + 5e-3)
    assert result.K.nstates == two_axle.P.nstates
    assert list(result.K.input_labels) == list(two_axle.P.output_labels[-two_axle.nmeas:])
    assert list(result.K.output_labels) == list(two_axle.P.input_labels[-two_axle.ncon:])


def test_assembled_controller_is_certified_on_the_full_plant(two_axle, mirror_design):
    result = mirror_design.result
    split = mirror_design.split
    certificate = certify(two_axle.P, result.K, two_axle.nmeas, two_axle.ncon, result.gamma)
    assert certificate.certified, certificate.summary()
    # Orthogonal invariance: the full closed loop's norm is the larger of the halves' closed-loop norms.
    norms = []
    for half_design in (mirror_design.symmetric, mirror_design.antisymmetric):
        half = half_design.half
        loop = half.P.lft(half_design.K, half.ncon, half.nmeas)
        norms.append(float(control.linfnorm(loop, tol=1e-10)[0]))
        assert norms[-1] <= half_design.gamma * (1 + 1e-3)
    full_norm = float(control.linfnorm(result.closed_loop, tol=1e-10)[0])
    assert full_norm == pytest.approx(max(norms), rel=1e-6)
    # K is block diagonal in mirror coordinates: T_u K(s) T_y^T has no s/a coupling.
    K_mirror = split.control_transform @ _frequency_response(result.K, 3.0j) @ split.measurement_transform.T
    n_us, n_ys = split.symmetric.ncon, split.symmetric.nmeas
    scale = np.abs(K_mirror).max()
    assert np.abs(K_mirror[:n_us, n_ys:]).max() <= 1e-12 * scale
    assert np.abs(K_mirror[n_us:, :n_ys]).max() <= 1e-12 * scale
    # Reassembling from the halves' controllers gives the same K.
    again = assemble_controller(split, mirror_design.symmetric.K, mirror_design.antisymmetric.K)
    np.testing.assert_array_equal(np.asarray(again.D), np.asarray(result.K.D))


@pytest.mark.slow  # ~10 s: a second mirror synthesis in worker processes
def test_serial_and_parallel_solves_agree(two_axle, mirror_design):
    import inspect
    import multiprocessing

    # serial is the default (the fixture); True solves the larger half in a second thread,
    # "process" in a spawned (not forked) worker: the same numbers either way
    assert inspect.signature(hinfsyn_mirror).parameters["parallel"].default is False
    for mode in (True, "process"):
        parallel = hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel=mode)
        assert parallel.result.gamma == pytest.approx(mirror_design.result.gamma, rel=1e-9)
        assert parallel.result.certified_norm == pytest.approx(mirror_design.result.certified_norm, rel=1e-9)
        assert not multiprocessing.active_children()


def test_threaded_halves_start_the_smaller_once_the_larger_calls_clarabel(two_axle, monkeypatch):
    import threading

    from cvxpy.reductions.solvers.solving_chain import SolvingChain

    import synthesis.symmetry as symmetry

    # parallel=True: the smaller half waits until the larger one (in the worker thread) is about
    # to call Clarabel, so the larger half's cvxpy work and solver set-up are not interleaved
    # with the smaller half's (they are on the critical path)
    events = []
    solve_half, solve_via_data = symmetry._solve_half, SolvingChain.solve_via_data

    def recording_solve_half(half, *args):
        events.append(("half", half.name, threading.current_thread() is threading.main_thread()))
        return solve_half(half, *args)

    def recording_solve_via_data(self, *args, **kwargs):
        events.append(("clarabel", None, threading.current_thread() is threading.main_thread()))
        return solve_via_data(self, *args, **kwargs)

    monkeypatch.setattr(symmetry, "_solve_half", recording_solve_half)
    monkeypatch.setattr(SolvingChain, "solve_via_data", recording_solve_via_data)
    hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel=True)
    main_half = next(k for k, (kind, _, main) in enumerate(events) if kind == "half" and main)
    worker_clarabel = next(k for k, (kind, _, main) in enumerate(events) if kind == "clarabel" and not main)
    assert worker_clarabel < main_half
    assert not any(main for _, _, main in events[:worker_clarabel])


def test_threaded_halves_do_not_wait_for_a_larger_half_that_fails_before_clarabel(two_axle, monkeypatch):
    import synthesis.symmetry as symmetry

    solve_half = symmetry._solve_half
    larger = max(split_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon).halves, key=lambda h: h.P.nstates).name

    def failing_solve_half(half, *args):
        if half.name == larger:
            raise RuntimeError("no Clarabel call")
        return solve_half(half, *args)

    monkeypatch.setattr(symmetry, "_solve_half", failing_solve_half)
    with pytest.raises(RuntimeError, match=f"{larger} half .*no Clarabel call"):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, parallel=True)


def _hanging_worker(connection, *args):
    """Stands in for a deadlocked worker: never answers."""
    import time
    time.sleep(3600)


def test_worker_context_is_never_fork():
    from synthesis.symmetry import _worker_context

    assert _worker_context().get_start_method() == "spawn"


def test_a_hanging_or_dead_worker_is_reported_and_reaped(split):
    import multiprocessing
    import os

    from synthesis.symmetry import _solve_halves

    options = dict(gamma=None, backoff=0.01, pole_region=None, cap_factor=1.0, formulation="auto",
                   scale=True, solver_options=None, time_limit=None)
    if (os.cpu_count() or 1) < 2:
        pytest.skip("the worker runs only with 2 CPUs")
    with pytest.raises(RuntimeError, match=r"no answer within worker_timeout=1 s"):
        _solve_halves(split, options, 1e-8, "process", 1.0, target=_hanging_worker)
    assert not multiprocessing.active_children()
    # os._exit(connection, half, ...) raises TypeError in the worker, which exits with status 1
    with pytest.raises(RuntimeError, match=r"died without an answer \(exit code 1\)"):
        _solve_halves(split, options, 1e-8, "process", 600.0, target=os._exit)
    assert not multiprocessing.active_children()


def test_a_half_without_measurements_is_left_open_and_certified():
    # Measuring only heave-type signals leaves the roll-warp half without feedback.
    data = copy.deepcopy(TWO_AXLE)
    data["measurements"] = [{"output": "a_heave", "noise": {"constant": 0.01}},
                            {"output": "a_pitch", "noise": {"constant": 0.01}}]
    plant = _plant(data)
    design = hinfsyn_mirror(plant.P, plant.nmeas, plant.ncon)
    anti = design.antisymmetric
    assert anti.half.nmeas == 0 and anti.design is None and anti.K.nstates == 0
    # gamma of the open half = its own open-loop norm (AB13DD on the half's w -> z block).
    P_a = anti.half.P
    nw, nz = P_a.ninputs - anti.half.ncon, P_a.noutputs
    open_loop = control.ss(P_a.A, np.asarray(P_a.B)[:, :nw], np.asarray(P_a.C)[:nz], np.asarray(P_a.D)[:nz, :nw])
    assert anti.gamma == pytest.approx(float(control.linfnorm(open_loop, tol=1e-10)[0]), rel=1e-9)
    assert design.result.certificate.certified
    assert design.result.gamma == pytest.approx(max(design.gamma_symmetric, anti.gamma), rel=1e-12)


def test_a_half_penalizing_only_the_force_gets_the_exact_optimum_k_zero():
    # Regression (six_axle.yaml variants without the roll output): with only heave, pitch and
    # force penalized, the roll-warp half's z is W_u u_a alone, so K_a = 0 gives T_zw = 0:
    # gamma_a = 0 exactly (analytic). The LMI was asked for a level below its accuracy and
    # the margin solve failed with a NumericalError.
    data = copy.deepcopy(TWO_AXLE)
    data["performance"] = [p for p in data["performance"] if p["output"] in ("a_heave", "a_pitch", "u")]
    plant = _plant(data)
    design = hinfsyn_mirror(plant.P, plant.nmeas, plant.ncon)
    anti, sym = design.antisymmetric, design.symmetric
    assert anti.half.ncon == 2 and anti.half.nmeas == 2          # a controllable, measured half
    assert anti.design is None and anti.K.nstates == 0 and not np.asarray(anti.K.D).any()
    assert anti.gamma == 0.0 and anti.gamma_opt == 0.0
    assert design.result.certificate.certified
    assert design.result.gamma == sym.gamma and design.result.gamma_opt == sym.gamma_opt
    # orthogonal invariance: the full loop's norm is the symmetric half's loop norm (AB13DD)
    loop = sym.half.P.lft(sym.K, sym.half.ncon, sym.half.nmeas)
    assert design.result.certified_norm == pytest.approx(float(control.linfnorm(loop, tol=1e-10)[0]), rel=1e-6)


@pytest.mark.slow
def test_six_axle_design_matches_slycot_and_is_certified():
    from synthesis.design import load_design, shipped_design

    generalized = build_generalized_plant(load_design(shipped_design("six_axle")))
    design = hinfsyn_mirror(generalized.P, generalized.nmeas, generalized.ncon, plant=generalized.plant)
    assert design.split.state_sizes == (25, 20)
    assert design.result.certificate.certified
    _, closed_loop, _, _ = control.hinfsyn(generalized.P, generalized.nmeas, generalized.ncon)
    slycot_norm = float(control.linfnorm(closed_loop)[0])
    assert design.result.certified_norm <= slycot_norm * (1 + 5e-3)


def test_a_failing_half_is_named_and_the_worker_is_reaped(two_axle, mirror_design):
    from synthesis.checks import SynthesisError

    # Below the optimum no controller exists: the half that fails first is named (Clarabel reports
    # this plant's infeasible margin problem as a numerical failure, hence SynthesisError).
    target = 0.5 * min(mirror_design.symmetric.gamma_opt, mirror_design.antisymmetric.gamma_opt)
    for mode in (True, "process"):
        with pytest.raises(SynthesisError, match=r"(symmetric|antisymmetric) half \(\d+ states"):
            hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, gamma=target, parallel=mode)
    import multiprocessing
    assert not multiprocessing.active_children()


def test_mirror_min_norm_reaches_the_smaller_backoff_on_both_halves(two_axle, mirror_design):
    """reconstruction="min_norm" acts on each half (synthesis.min_norm): at back-off 0.2 % the
    assembled controller is certified on the full plant at the level the halves guarantee, within
    0.2 % of the larger half's gamma_opt, and the result says both halves used it."""
    res = hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, plant=two_axle.plant,
                         reconstruction="min_norm", backoff=0.002).result
    assert res.reconstruction == "min_norm" and res.reconstruction_note == ""
    assert res.certificate.certified
    assert res.certified_norm <= 1.002 * res.gamma_opt * (1 + 1e-6)
    assert res.gamma_opt == pytest.approx(mirror_design.result.gamma_opt, rel=1e-4)
    with pytest.raises(ValueError, match="reconstruction must be one of"):
        hinfsyn_mirror(two_axle.P, two_axle.nmeas, two_axle.ncon, plant=two_axle.plant, reconstruction="x")
