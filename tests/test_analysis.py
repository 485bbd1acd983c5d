"""synthesis.analyze / analyze_design: one K over a set of plants."""

import math

import control
import numpy as np
import pytest

from experiments.benchmarks.synth_random import random_regular_plant
from synthesis import DesignFileError, analyze, analyze_design, hinfsyn, shipped_design, synthesize


@pytest.fixture(scope="module")
def design():
    P = random_regular_plant(4, 2, 2, 1, 1, seed=3)
    return P, hinfsyn(P, 1, 1)


def test_nominal_member_reproduces_the_certificate(design):
    P, res = design
    # the same plant in other state coordinates is the same member (I/O only)
    T = np.random.default_rng(0).standard_normal((4, 4)) + 4 * np.eye(4)
    Ti = np.linalg.inv(T)
    P2 = control.ss(Ti @ P.A @ T, Ti @ P.B, P.C @ T, P.D)
    out = analyze(res.K, {"nominal": P, "other coordinates": P2}, 1, 1)
    assert out.all_stable
    for m in out.members:
        assert m.norm == pytest.approx(res.certified_norm, rel=1e-6)
        assert m.certificate.certified


def test_unstable_member_is_the_worst(design):
    P, res = design
    flipped = control.ss(P.A, np.hstack([P.B[:, :2], -30 * P.B[:, 2:]]), P.C, P.D * np.array([1, 1, -30]))
    out = analyze(res.K, [P, flipped], 1, 1)
    if out.members[1].stable:          # (the seeded plant's flipped loop is unstable; guard the premise)
        pytest.skip("flipped loop happens to be stable")
    assert not out.all_stable and out.worst.label == "plants[1]" and math.isinf(out.worst.norm)


def test_bad_input(design):
    P, res = design
    with pytest.raises(ValueError, match="empty"):
        analyze(res.K, [], 1, 1)
    with pytest.raises(ValueError, match=r"plants\[0\] must be a control.StateSpace"):
        analyze(res.K, ["P"], 1, 1)
    with pytest.raises(ValueError, match="nmeas=2"):
        analyze(res.K, [P], 2, 1)


def test_analyze_design_over_sprung_mass():
    d = synthesize(shipped_design("quarter_car"))
    out = analyze_design(d, "sprung_mass", [1800.0, 2250.0, 2700.0])
    assert [m.label for m in out.members] == ["sprung_mass=1800", "sprung_mass=2250", "sprung_mass=2700"]
    # 2250 kg is the design model (QuarterCar.paper()): its member is the design's own loop
    assert out.members[1].norm == pytest.approx(d.certified_norm, rel=1e-6)
    assert out.all_stable and out.worst.norm >= d.certified_norm
    with pytest.raises(DesignFileError, match="plant.parameters.m_s: unknown parameter"):
        analyze_design(d, "m_s", [1.0])


def test_analyze_points_overrides_several_parameters_at_once():
    from synthesis import analyze_points

    d = synthesize(shipped_design("quarter_car"))
    out = analyze_points(d.spec, d.K, {"nominal": {}, "heavy, soft tyre": {"sprung_mass": 2700.0,
                                                                          "tire_stiffness": 400_000.0},
                                       "heavy": {"sprung_mass": 2700.0}})
    assert [m.label for m in out.members] == ["nominal", "heavy, soft tyre", "heavy"]
    # reference: the design's own certificate on its own loop
    assert out.members[0].norm == pytest.approx(d.certified_norm, rel=1e-6)
    # both overrides act: the member differs from the one with the mass alone
    assert out.members[1].norm != pytest.approx(out.members[2].norm, rel=1e-6)
    with pytest.raises(ValueError, match="points must be a non-empty mapping"):
        analyze_points(d.spec, d.K, {})
    with pytest.raises(DesignFileError, match="plant.parameters.m_s: unknown parameter"):
        analyze_points(d.spec, d.K, {"x": {"m_s": 1.0}})
