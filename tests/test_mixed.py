"""H2 and mixed H2/H-infinity synthesis (synthesis.mixed) and the Gramian certificate."""

import math
import warnings

import control
import numpy as np
import pytest
import scipy.linalg as sla

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import (CertificationError, H2Result, InfeasibleError, MixedResult, PlantError, h2hinfsyn,
                       h2syn, hinfsyn)
from synthesis.certificate import certify_gramian, gramian_norms


def normalized_plant(seed=0, n=4):
    """Random plant in the DGKF normalization: D12 = [0; I], C1 = [C1a; 0] (D12'C1 = 0),
    D21 = [0, I], B1 = [B1a, 0] (B1 D21' = 0), D11 = 0, D22 = 0; one u, one y."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + 0.3) * np.eye(n)     # open-loop unstable
    B1a = rng.standard_normal((n, 2))
    C1a = rng.standard_normal((2, n))
    B2 = rng.standard_normal((n, 1))
    C2 = rng.standard_normal((1, n))
    B1 = np.hstack([B1a, np.zeros((n, 1))])
    C1 = np.vstack([C1a, np.zeros((1, n))])
    D12 = np.array([[0.0], [0.0], [1.0]])
    D21 = np.array([[0.0, 0.0, 1.0]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((3, 3)), D12], [D21, np.zeros((1, 1))]])
    return control.ss(A, B, C, D), (A, B1, B2, C1, C2)


def dgkf_h2_optimum(A, B1, B2, C1, C2):
    """Optimal H2 norm of the normalized problem from the two Riccati equations
    (Doyle, Glover, Khargonekar & Francis 1989; Zhou, Doyle & Glover, Robust and
    Optimal Control, Thm 14.7): ||T||2^2 = tr(B1' X2 B1) + tr(F2 Y2 F2'),
    F2 = -B2' X2; scipy's CARE solver, independent of slycot and of the LMI."""
    X2 = sla.solve_continuous_are(A, B2, C1.T @ C1, np.eye(B2.shape[1]))
    Y2 = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, np.eye(C2.shape[0]))
    F2 = -B2.T @ X2
    return math.sqrt(np.trace(B1.T @ X2 @ B1) + np.trace(F2 @ Y2 @ F2.T))


@pytest.fixture(scope="module")
def normalized():
    return normalized_plant()


@pytest.fixture(scope="module")
def h2_lmi(normalized):
    P, _ = normalized
    return h2syn(P, 1, 1)


def test_gramian_norms_match_python_control():
    """Both Gramian H2 values agree with python-control's h2 norm (control.norm, p=2)."""
    sys = control.rss(6, 2, 3, strictly_proper=True)
    sys = control.ss(sys.A - 0.1 * np.eye(6), sys.B, sys.C, sys.D)
    h2c, h2o, peak = gramian_norms(sys.A, sys.B, sys.C, sys.D)
    ref = control.norm(sys, p=2)
    assert h2c == pytest.approx(ref, rel=1e-8)
    assert h2o == pytest.approx(ref, rel=1e-8)
    # componentwise peak: the largest H2 norm of one output row
    rows = [control.norm(control.ss(sys.A, sys.B, sys.C[i:i + 1], sys.D[i:i + 1]), p=2) for i in range(2)]
    assert peak == pytest.approx(max(rows), rel=1e-8)


def test_gramian_certificate_rejects_feedthrough_and_instability():
    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.5]])
    cert = certify_gramian(sys, 10.0)
    assert not cert.certified and "feedthrough" in cert.summary()
    unstable = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])
    assert not certify_gramian(unstable, 10.0).certified
    with pytest.raises(ValueError, match="kind"):
        certify_gramian(sys, 1.0, kind="hinf")


def test_h2syn_reaches_the_dgkf_optimum(normalized, h2_lmi):
    """LMI gamma_opt within 1e-4 of the analytic Riccati optimum; the returned K is
    certified within the 1 % back-off."""
    _, mats = normalized
    ref = dgkf_h2_optimum(*mats)
    assert isinstance(h2_lmi, H2Result)
    assert h2_lmi.gamma_opt == pytest.approx(ref, rel=1e-4)
    assert ref * (1 - 1e-6) <= h2_lmi.certified_norm <= h2_lmi.gamma * (1 + 1e-3)
    assert h2_lmi.gamma <= 1.01 * h2_lmi.gamma_opt * (1 + 1e-9)
    assert h2_lmi.certificate.certified


def test_h2syn_riccati_cross_check(normalized):
    """slycot SB10HD (control.h2syn) reaches the same analytic optimum."""
    P, mats = normalized
    ric = h2syn(P, 1, 1, method="riccati")
    assert ric.certified_norm == pytest.approx(dgkf_h2_optimum(*mats), rel=1e-6)
    with pytest.raises(ValueError, match="do not apply"):
        h2syn(P, 1, 1, method="riccati", backoff=0.1)


def test_h2syn_random_plant_matches_slycot():
    P = random_regular_plant(6, 3, 3, 2, 2, seed=1)
    lmi = h2syn(P, 2, 2, backoff=0.0)
    ric = h2syn(P, 2, 2, method="riccati")
    assert lmi.gamma_opt == pytest.approx(ric.certified_norm, rel=1e-4)
    assert lmi.certified_norm <= lmi.gamma * (1 + 1e-3)


def test_h2syn_d11_not_cancellable_is_a_plant_error():
    P = random_regular_plant(3, 2, 2, 1, 1, seed=0)
    D = P.D.copy()
    D[0, 0] = 1.0        # D11 != 0 with one u and one y: D12 Dk D21 is rank one
    D[1, 1] = 1.0
    with pytest.raises(PlantError, match="infinite"):
        h2syn(control.ss(P.A, P.B, P.C, D), 1, 1)


@pytest.fixture(scope="module")
def small():
    return random_regular_plant(4, 2, 2, 1, 1, seed=3)


def test_mixed_h2_subject_to_hinf(small):
    """minimize H2 s.t. H-inf <= bound: the bound holds (certified), the H2 norm is
    between the pure H2 optimum and the H2 norm at the H-inf bound's own design."""
    hinf = hinfsyn(small, 1, 1)
    h2 = h2syn(small, 1, 1)
    bound = 1.2 * hinf.gamma_opt
    res = h2hinfsyn(small, 1, 1, [{"norm": "h2", "weight": 1.0, "name": "rms"},
                                  {"norm": "hinf", "bound": bound, "name": "worst"}])
    assert isinstance(res, MixedResult)
    worst, rms = res.channel("worst"), res.channel("rms")
    assert worst.certified_norm <= bound * (1 + 1e-3)
    assert rms.certified_norm >= h2.gamma_opt * (1 - 1e-4)
    assert worst.certificate.certified and rms.certificate.certified
    # independent recomputation on the returned K
    CL = small.lft(res.K, 1, 1)
    assert control.linfnorm(CL)[0] == pytest.approx(worst.certified_norm, rel=1e-5)
    assert control.norm(CL, p=2) == pytest.approx(rms.certified_norm, rel=1e-6)
    # the H-inf bound costs H2 only when it is active: a loose one gives the H2 optimum
    loose = h2hinfsyn(small, 1, 1, [{"norm": "h2", "weight": 1.0},
                                    {"norm": "hinf", "bound": 100 * h2.certified_norm}])
    assert math.sqrt(loose.objective_opt) == pytest.approx(h2.gamma_opt, rel=1e-3)


def test_mixed_peak_channel(small):
    """A peak (generalized H2) bound on one output is certified on the returned K."""
    res = h2hinfsyn(small, 1, 1, [{"norm": "h2", "weight": 1.0, "outputs": [0]},
                                  {"norm": "peak", "outputs": [1], "bound": 50.0, "name": "travel"}])
    travel = res.channel("travel")
    assert travel.certified_norm <= travel.level * (1 + 1e-3) <= 50.0 * (1 + 1e-3)
    CL = small.lft(res.K, 1, 1)
    row = control.ss(CL.A, CL.B, CL.C[1:2], CL.D[1:2])
    assert control.norm(row, p=2) == pytest.approx(travel.certified_norm, rel=1e-6)


def test_mixed_infeasible_hinf_bound(small):
    hinf = hinfsyn(small, 1, 1)
    with pytest.raises(InfeasibleError, match="unreachable even alone"):
        h2hinfsyn(small, 1, 1, [{"norm": "h2", "weight": 1.0},
                                {"norm": "hinf", "bound": 0.5 * hinf.gamma_opt}])


@pytest.mark.parametrize("channel, match", [
    ({"norm": "h3", "weight": 1.0}, r"channels\[0\]\.norm must be one of hinf, h2, peak"),
    ({"weight": 1.0}, r"channels\[0\]\.norm: missing"),
    ({"norm": "h2", "weight": -1.0}, r"channels\[0\]\.weight"),
    ({"norm": "h2", "bound": 0.0}, r"channels\[0\]\.bound"),
    ({"norm": "h2", "weights": 1.0}, r"unknown key"),
    ({"norm": "h2", "outputs": ["nope"]}, r"channels\[0\]\.outputs: unknown signal 'nope'"),
    ({"norm": "h2", "inputs": [7]}, r"channels\[0\]\.inputs: index 7 out of range"),
])
def test_mixed_bad_channels(small, channel, match):
    with pytest.raises(ValueError, match=match):
        h2hinfsyn(small, 1, 1, [channel])


def test_mixed_channels_must_be_a_list(small):
    with pytest.raises(ValueError, match="non-empty list"):
        h2hinfsyn(small, 1, 1, {"norm": "h2"})
    with pytest.raises(ValueError, match="duplicate channel name"):
        h2hinfsyn(small, 1, 1, [{"norm": "h2", "name": "a", "weight": 1}, {"norm": "hinf", "name": "a"}])


# ----------------------------------------------------------------------------- weights files
import yaml  # noqa: E402

from synthesis import DesignFileError, design_from_dict, shipped_design, synthesize  # noqa: E402
from synthesis.design import mixed_channels, build_generalized_plant  # noqa: E402


def quarter_car_dict():
    return yaml.safe_load(shipped_design("quarter_car").read_text())


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["performance"][0].update(norm="h2"), "performance[0].norm"),
    (lambda d: d["performance"][0].update(norm="h3"), "performance[0].norm"),
    (lambda d: (d["performance"][0].update(norm=["h2", "hinf"]),
                d.update(objective={"minimize": {"h2": 1}, "bounds": {"peak": 1.0}})), "objective.bounds.peak"),
    (lambda d: (d["performance"][0].update(norm="h2"),
                d.update(objective={"minimize": {"h2": 1}, "bounds": {"hinf": -1.0}})), "objective.bounds.hinf"),
    (lambda d: (d["performance"][0].update(norm="h2"), d.update(objective={"minimize": {"h2": 1}})),
     "objective"),      # the hinf entries are neither minimized nor bounded
    (lambda d: (d["performance"][0].update(norm="h2"),
                d.update(objective={"minimize": {"h2": 1, "hinf": 1}, "colour": 1})), "objective.colour"),
])
def test_mixed_weights_file_errors_name_the_field(edit, field):
    data = quarter_car_dict()
    edit(data)
    with pytest.raises(DesignFileError) as info:
        design_from_dict(data)
    assert info.value.field == field, str(info.value)


def test_mixed_weights_file_channels():
    data = quarter_car_dict()
    data["performance"][0]["norm"] = ["h2", "hinf"]
    data["objective"] = {"minimize": {"h2": 1.0}, "bounds": {"hinf": 0.3}, "inputs": {"h2": ["x_r"]}}
    data["solver"] = {}
    spec = design_from_dict(data)
    channels = {c["name"]: c for c in mixed_channels(spec, build_generalized_plant(spec))}
    assert channels["h2"]["outputs"] == ["z_a_s"] and channels["h2"]["inputs"] == ["w_x_r"]
    assert channels["hinf"]["outputs"] == ["z_a_s", "z_x_def", "z_tire_force", "z_u"]
    assert channels["hinf"]["bound"] == 0.3 and channels["hinf"]["inputs"] is None
    data["objective"]["inputs"] = {"h2": ["x_q"]}
    with pytest.raises(DesignFileError, match=r"objective\.inputs\.h2\[0\]: unknown disturbance 'x_q'"):
        synthesize(design_from_dict(data))
    data["objective"]["inputs"] = {}
    data["solver"] = {"formulation": "full"}      # an hinfsyn option h2hinfsyn does not have
    with pytest.raises(DesignFileError, match=r"solver\.formulation"):
        synthesize(design_from_dict(data))


@pytest.mark.slow
def test_shipped_mixed_quarter_car_beats_the_hinf_design_in_h2():
    """The issue's acceptance check: the mixed design's H2 norm (road -> z_a_s) is at most
    the pure H-inf design's, its H-inf norm at most the file's bound."""
    hinf = synthesize(shipped_design("quarter_car"))
    mixed = synthesize(shipped_design("quarter_car_mixed"))
    bound = mixed.spec.objective.bounds["hinf"]
    assert mixed.result.channel("hinf").certified_norm <= bound * (1 + 1e-3)
    CL = hinf.result.closed_loop
    h2_hinf_design = control.norm(control.ss(CL.A, CL.B[:, :1], CL.C[:1], CL.D[:1, :1]), p=2)
    assert mixed.result.channel("h2").certified_norm <= h2_hinf_design
    assert mixed.certified_norm <= bound * (1 + 1e-3)


def test_mixed_design_file_with_an_unreachable_hinf_bound_is_infeasible():
    """A tuning trial of quarter_car_mixed_direct.yaml (trial 1 of its first study): the H-inf bound
    0.4616 is below the 0.87 that channel reaches alone, and Clarabel fails in the minimum-objective
    solve instead of certifying infeasibility. Either way the design file gets an InfeasibleError
    naming the channel and its smallest level alone, not a solver failure."""
    import yaml

    from synthesis.design import design_from_dict, shipped_design, synthesize

    spec = yaml.safe_load(shipped_design("quarter_car_mixed_vs").read_text())
    spec["nominal_damping"] = 1.857e4
    for entry in spec["performance"]:
        if entry.get("name") == "z_a_s":
            entry["weight"]["absorbed_power"]["gain"] = 4.213
        if entry.get("name") == "z_x_def_h2":
            entry["weight"]["constant"] = 6.478
        if entry.get("name") == "z_u_h2":
            entry["weight"]["constant"] = 1.368e-4
    spec["disturbances"][0]["weight"]["integrator"]["corner"] = 0.269
    for entry, noise in zip(spec["measurements"], (1.098e-4, 0.01698, 0.01411)):
        entry["noise"]["constant"] = noise
    spec["objective"]["bounds"]["hinf"] = 0.4616
    spec["solver"] = {"backoff": 0.1928}
    with pytest.raises(InfeasibleError, match=r"'hinf' \(hinf\) <= 0\.4616: smallest level of that channel "
                                              r"alone 0\.8\d+ \(unreachable even alone\)"):
        synthesize(design_from_dict(spec))
