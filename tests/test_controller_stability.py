"""Stability of the synthesized controller itself: the count on the result, the warning, the
feedthrough retry of ``feedthrough="auto"``, ``stable_controller=True``, and the exact Schur
elimination that makes the free-feedthrough margin solve smaller."""

import warnings

import control
import numpy as np
import pytest

from synthesis import SynthesisWarning, hinfsyn
from synthesis.checks import (DESIGN_LABEL, UnstableControllerError, partition_plant,
                              unstable_poles, warn_unstable_controller)


def parity_violating_plant():
    """Regular generalized plant around G = (s - 1) / ((s - 2)(s + 1)).

    G has a real RHP zero at 1 and one at infinity with one real pole (2) between them: by the
    parity interlacing property (Youla, Bongiorno & Lu, Automatica 10, 1974) no *stable*
    controller stabilizes it, so every H-infinity controller must be unstable.
    w = [input disturbance, sensor noise], z = [y_clean, u], y = G (u + w1) + w2.
    """
    A = np.array([[0.0, 1.0], [2.0, 1.0]])     # s^2 - s - 2 = (s - 2)(s + 1)
    Bu = np.array([[0.0], [1.0]])
    C = np.array([[-1.0, 1.0]])                # numerator s - 1
    B = np.hstack([Bu, np.zeros((2, 1)), Bu])
    Cz = np.vstack([C, np.zeros((1, 2)), C])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    return control.ss(A, B, Cz, D)


def test_unstable_poles_counts_the_open_right_half_plane():
    # eigenvalues 2, -1 (analytic: the companion matrix of (s - 2)(s + 1)), and 0 is not counted
    assert unstable_poles(control.ss([[0.0, 1.0], [2.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0)) == 1
    assert unstable_poles(control.ss([[0.0]], [[1.0]], [[1.0]], 0)) == 0
    assert unstable_poles(control.ss([], [], [], [[2.0]])) == 0


def test_a_plant_without_a_stable_stabilizing_controller_warns_and_stable_controller_raises():
    P = parity_violating_plant()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = hinfsyn(P, 1, 1)
    assert res.certificate.certified
    assert res.unstable_controller_poles >= 1                # parity interlacing: unavoidable
    assert "unstable pole(s)" in res.summary()
    # feedthrough="auto" tried the strictly proper K, then one with Dk free at the same level
    assert [s.stage for s in res.solves].count("max_margin") == 2
    messages = [str(w.message) for w in caught if issubclass(w.category, SynthesisWarning)]
    assert any("unstable pole" in m and "stable_controller=True" in m for m in messages)
    with pytest.raises(UnstableControllerError, match=r"tried gamma=.*Dk 0.*Dk free.*parity"):
        hinfsyn(P, 1, 1, stable_controller=True)


def test_stable_controller_option_is_checked():
    P = parity_violating_plant()
    with pytest.raises(ValueError, match="stable_controller must be True or False"):
        hinfsyn(P, 1, 1, stable_controller="yes")
    with pytest.raises(ValueError, match=r"option stable_controller=True does not apply to method=.riccati."):
        hinfsyn(P, 1, 1, method="riccati", stable_controller=True)


def test_the_warning_names_the_design_being_synthesized():
    K = control.ss([[1.0]], [[1.0]], [[1.0]], 0)
    token = DESIGN_LABEL.set("design 'truck' (truck.yaml)")
    try:
        with pytest.warns(SynthesisWarning, match=r"^design 'truck' \(truck.yaml\): hinfsyn_mirror: "
                                                  r"the controller K has 1 unstable pole"):
            warn_unstable_controller(K, "hinfsyn_mirror")
    finally:
        DESIGN_LABEL.reset(token)


def test_a_stable_quarter_car_controller_takes_no_retry():
    """The shipped quarter car's strictly proper K is stable (measured, both routes): one margin
    solve, no warning, Dk = 0 kept."""
    from synthesis.design import shipped_design, synthesize

    with warnings.catch_warnings():
        warnings.simplefilter("error", SynthesisWarning)
        design = synthesize(shipped_design("quarter_car"))
    assert design.result.unstable_controller_poles == 0
    assert [s.stage for s in design.result.solves].count("max_margin") == 1
    assert np.all(np.asarray(design.K.D) == 0.0)


def test_free_feedthrough_margin_lmi_keeps_its_full_form():
    """With Dk free the margin LMI keeps its (n + nw + nz) blocks, although the road columns
    (D21 = 0) and the travel rows (D12 = 0) have exact Schur complements: the margin solve's
    optimum is a face, the interior-point method returns another point of it -- another K at the
    same gamma -- for another formulation, and the shipped Dk-free designs were recorded with the
    full form (the tuned direct quarter car lost 6-8 % RMS acceleration on reproduce's roads with
    the reduced one; issue 8). The solution still satisfies the level: checked on the values, with
    the closed-form Ahat, and on the closed loop (AB13DD)."""
    from synthesis import lmi as L
    from synthesis.design import build_generalized_plant, load_design, shipped_design
    from synthesis.gamma_iteration import riccati_gamma_opt

    gp = build_generalized_plant(load_design(shipped_design("quarter_car")))
    d = partition_plant(gp.P, gp.nmeas, gp.ncon)
    sc = L.compute_scaling(d)
    ds = L.apply_scaling(d, sc)
    d0 = ds.replace(D22=np.zeros_like(ds.D22))
    level = 1.05 * riccati_gamma_opt(d0, start=L._open_loop_size(d0)).gamma
    sol = L.solve_max_margin(d0, level, 1e4, route=L.LmiRoute(feedthrough="free"))
    n, nw, nz = d0.n, d0.nw, d0.nz
    assert sol.stats.psd_sizes[:2] == (n + nw + nz, n + nw + nz)
    assert np.any(sol.Dhat != 0)
    assert sol.lmi_max_eig <= 1e-6 * level
    assert L._loop_meets_level(d0, sol, level)


def _quarter_car_partition():
    from synthesis.design import build_generalized_plant, load_design, shipped_design

    gp = build_generalized_plant(load_design(shipped_design("quarter_car")))
    return partition_plant(gp.P, gp.nmeas, gp.ncon)


def _closed_loop_norm(d, K):
    """AB13DD norm of the closed loop of K on the (unscaled) partition d, inf if unstable."""
    P = control.ss(d.A, np.hstack([d.B1, d.B2]), np.vstack([d.C1, d.C2]),
                   np.block([[d.D11, d.D12], [d.D21, d.D22]]))
    CL = P.lft(K, d.nu, d.ny)
    if np.linalg.eigvals(CL.A).real.max() >= 0:
        return np.inf
    return float(control.linfnorm(CL, tol=1e-8)[0])


def test_eliminated_formulation_shrinks_the_free_feedthrough_margin_lmi_and_keeps_the_level():
    """formulation="eliminated" applies the exact Schur eliminations (road columns of the Y
    block, travel / tyre rows of the X block) to the Dk-free margin LMI; "reduced" -- and "auto"
    with feedthrough="free", what the pinned tuned designs use -- keep the full blocks. Both
    controllers reach the level: checked on their closed loops by AB13DD (python-control's
    linfnorm, independent of the LMI)."""
    from synthesis.lmi import solve_lmi

    d = _quarter_car_partition()
    n, nw, nz = d.n, d.nw, d.nz
    road = int(np.sum(~np.any(d.D21, axis=0)))          # w columns with D21 = 0
    kept_z = int(np.sum(np.any(d.D12, axis=1)))         # z rows with D12 != 0
    pinned = solve_lmi(d, 0, 0, feedthrough="free", backoff=0.05)
    eliminated = solve_lmi(d, 0, 0, feedthrough="free", backoff=0.05, formulation="eliminated")
    assert pinned.solves[-1].psd_sizes[:2] == (n + nw + nz, n + nw + nz)
    assert eliminated.solves[-1].psd_sizes[:2] == (n + nw - road + nz, n + nw + kept_z)
    for design in (pinned, eliminated):
        assert design.feedthrough == "free"
        assert _closed_loop_norm(d, design.K) <= design.gamma * (1 + 1e-4)


def test_auto_route_solves_large_plants_with_free_feedthrough_first(monkeypatch):
    """feedthrough="auto" fixes Dk = 0 first on plants up to AUTO_DK_ZERO_MAX_STATES states (the
    shipped quarter cars, 9 states: their K is unchanged) and solves larger ones with Dk free
    first, in the eliminated form, with the coupling margin to ~1 % (AUTO_MARGIN_GAP_SETTINGS). Here the threshold is lowered to send the 9-state quarter car
    down the large-plant route; its K reaches the level (AB13DD of the closed loop)."""
    from synthesis import lmi as L

    d = _quarter_car_partition()
    assert d.n <= L.AUTO_DK_ZERO_MAX_STATES
    small = L.solve_lmi(d, 0, 0, backoff=0.05)
    assert small.feedthrough == "zero" and small.stabilization == ()
    monkeypatch.setattr(L, "AUTO_DK_ZERO_MAX_STATES", d.n - 1)
    gaps = []
    margin = L.solve_max_margin
    monkeypatch.setattr(L, "solve_max_margin", lambda *a, **k: gaps.append(
        {**L._RELAXED_SETTINGS, **k["settings"]}["tol_gap_rel"]) or margin(*a, **k))
    large = L.solve_lmi(d, 0, 0, backoff=0.05)
    assert large.feedthrough == "free" and large.stabilization == ()
    assert gaps == [L.AUTO_MARGIN_GAP_SETTINGS["tol_gap_rel"]]        # the margin to ~1 % there
    road = int(np.sum(~np.any(d.D21, axis=0)))
    assert large.solves[-1].psd_sizes[0] == d.n + d.nw - road + d.nz     # eliminated form
    assert _closed_loop_norm(d, large.K) <= large.gamma * (1 + 1e-4)
    # a user's feedthrough="free" is not rerouted and keeps the full form and the tolerances
    gaps.clear()
    pinned = L.solve_lmi(d, 0, 0, backoff=0.05, feedthrough="free")
    assert pinned.solves[-1].psd_sizes[0] == d.n + d.nw + d.nz
    assert gaps == [L._RELAXED_SETTINGS["tol_gap_rel"]]


def test_auto_route_on_a_large_plant_retries_with_zero_feedthrough_when_k_is_unstable(monkeypatch):
    """The retry of the large-plant route goes the other way (Dk free first, then Dk = 0). On the
    parity-violating plant every stabilizing K is unstable (Youla, Bongiorno & Lu 1974), so both
    attempts are recorded and K stays unstable (with a warning, as on the small-plant route)."""
    from synthesis import lmi as L

    monkeypatch.setattr(L, "AUTO_DK_ZERO_MAX_STATES", 1)
    design = L.solve_lmi(parity_violating_plant(), 1, 1)
    assert design.stabilization[0].endswith("unstable pole(s)") and "Dk free:" in design.stabilization[0]
    assert "Dk 0:" in design.stabilization[1]
    assert unstable_poles(design.K) >= 1


@pytest.mark.slow
def test_six_axle_default_route_gives_a_stable_controller():
    """Measured (this issue): on the shipped 6-axle weights the strictly proper max-margin K has
    4 (heave-pitch half) and 13 (roll-warp half) unstable poles on both the Riccati and the LMI
    route (the halves, 25 and 20 states, now start with Dk free: AUTO_DK_ZERO_MAX_STATES); the
    default route gives a stable K in one margin solve per half."""
    from synthesis import lmi as L
    from synthesis.design import shipped_design, synthesize

    design = synthesize(shipped_design("six_axle"), min_gamma="auto", feedthrough="auto",
                        parallel=True)
    assert design.result.unstable_controller_poles == 0
    for half in (design.details.symmetric, design.details.antisymmetric):
        assert half.half.P.nstates > L.AUTO_DK_ZERO_MAX_STATES
        assert half.design.feedthrough == "free"
        assert half.design.stabilization == ()
        assert [s.stage for s in half.design.solves] == ["min_gamma", "max_margin"]


def test_margin_solve_at_a_tight_level_with_a_large_cap_is_not_declared_infeasible():
    """Regression: the feasibility test of the margin solve was mu > 1e-10 cap, so at the caps
    tight levels need (this plant's back-off solution has ||X|| ~ 1.2e7) a feasible solution
    with mu ~ 8.7e-4 was rejected at every cap. Reference for feasibility: the Riccati
    existence conditions hold at the level (Glover-Doyle; synthesis.gamma_iteration), and the
    returned pair's coupling margin and reconstructed closed loop are checked here."""
    from experiments.benchmarks.synth_family import family
    from synthesis import lmi as L
    from synthesis.gamma_iteration import riccati_test

    (_, _, ny, nu, P), = family(sizes=(2,), classes=("regular",))
    design = L.solve_lmi(P, ny, nu)
    d = partition_plant(P, ny, nu)
    ds = L.apply_scaling(d, design.scaling)
    d0 = ds.replace(D22=np.zeros_like(ds.D22))
    cap = max(np.linalg.norm(design.solution.X, 2), np.linalg.norm(design.solution.Y, 2))
    assert cap > 1e6                                   # the regime the old threshold broke
    level = 1.002 * design.gamma_opt
    assert riccati_test(d0, level).feasible
    sol = L.solve_max_margin(d0, level, cap)
    assert 0 < sol.mu < 1e-10 * cap                    # rejected before the fix
    assert L._loop_meets_level(d0, sol, level)


def test_a_pole_region_excluding_a_fixed_closed_loop_pole_is_infeasible_with_the_reason():
    """quarter_car_mixed.yaml's force weight has its pole at -6538 rad/s (makeweight rising to
    6540 rad/s) and y does not see it, so it is a closed-loop pole of every controller; a disk
    of radius 600 rad/s cannot hold it. Before: Clarabel 'failed' after a long solve; now an
    InfeasibleError naming the pole, before any solve. Reference: the PBH test (the mode's right
    eigenvector v has C2 v = 0 exactly: the weight state is not measured)."""
    from synthesis import InfeasibleError
    from synthesis.design import shipped_design, synthesize

    with pytest.raises(InfeasibleError, match=r"fixed poles at s = -6538\.\d+.*max_magnitude 600"):
        synthesize(shipped_design("quarter_car_mixed"), pole_region={"max_magnitude": 600.0})
    with pytest.raises(InfeasibleError, match=r"fixed poles at s = -6538"):
        synthesize(shipped_design("quarter_car"), pole_region={"max_magnitude": 600.0})


@pytest.mark.slow
def test_mixed_design_with_a_disk_region_solves():
    """Regression: the disk LMI [[-r Pm, Q], [Q', -r Pm]] made Clarabel fail in its first
    iteration on the mixed quarter car at r = 600 .. 1e5; divided by r it solves. Reference
    for the H2 level: the same design without a region (0.5496, quarter_car_mixed.yaml via
    `bench synth`): a disk at 1e5 rad/s (15x the fastest fixed pole) costs little."""
    from synthesis.design import shipped_design, synthesize

    design = synthesize(shipped_design("quarter_car_mixed"), pole_region={"max_magnitude": 1e5})
    h2 = design.result.channel("h2")
    assert design.certified_norm <= design.result.channel("hinf").bound * (1 + 1e-3)
    assert h2.certified_norm <= 0.5496 * 1.02
    assert np.abs(np.linalg.eigvals(design.result.closed_loop.A)).max() <= 1e5


def test_eliminated_formulation_with_a_pole_region_is_refused_by_name():
    from synthesis.lmi import solve_lmi

    with pytest.raises(ValueError, match="formulation='eliminated' cannot impose pole_region"):
        solve_lmi(parity_violating_plant(), 1, 1, formulation="eliminated", pole_region={"min_decay": 1.0})


def test_lmi_route_is_explicit_and_validated():
    """The route of a `solve_lmi` call is one object passed down to every solve (no hidden
    per-thread state): a retry with the other feedthrough keeps the rest of the route, and a
    feedthrough that does not exist is refused by name."""
    from synthesis import lmi as L

    route = L.LmiRoute(feedthrough="free", eliminate_free=True, free_first=True)
    retry = route.with_feedthrough("auto")
    assert (retry.feedthrough, retry.eliminate_free, retry.free_first) == ("auto", True, True)
    assert L.LmiRoute() == L.LmiRoute(feedthrough="auto", eliminate_free=False, free_first=False)
    with pytest.raises(ValueError, match="feedthrough must be one of"):
        L.LmiRoute(feedthrough="zero")
    d = _quarter_car_partition()
    assert L._dhat_zero(d) and L._dhat_zero(d, L.LmiRoute()) and not L._dhat_zero(d, route)
