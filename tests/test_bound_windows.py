"""Overlapping windows of the semi-active bound: the plan, stitching, and the whole-road polish."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.bound.problem import PASSIVE_DAMPING, BoundProblem
from experiments.bound.semiactive import solve_semiactive, stepper
from experiments.bound.windows import WindowPlan, solve_windowed
from plants import QuarterCar
from plants.damper import SemiActiveDamper
from plants.roads import CosineBump


def test_window_plan_covers_the_road_once():
    """Kept parts tile 0..N without gaps or overlaps; the last window runs to the end and keeps it all."""
    assert WindowPlan(4, 3).starts(10) == [(0, 4, 3), (3, 4, 3), (6, 4, 4)]
    assert WindowPlan(400, 250).starts(300) == [(0, 300, 300)]
    for window, keep, n in [(7, 2, 23), (5, 5, 11), (400, 250, 5000)]:
        plan = WindowPlan(window, keep).starts(n)
        kept = [range(first, first + k) for first, _, k in plan]
        assert sorted(i for r in kept for i in r) == list(range(n))
        assert plan[-1][0] + plan[-1][1] == n


@pytest.mark.parametrize("kwargs, field", [({"window": 1}, "window"), ({"keep": 0}, "keep"),
                                           ({"window": 10, "keep": 11}, "keep")])
def test_window_plan_rejects_bad_sizes(kwargs, field):
    with pytest.raises(ValueError, match=field):
        WindowPlan(**kwargs)


def test_windowed_solve_reaches_the_whole_road_optimum():
    """Quarter car over a bump, 40 samples in windows of 16 keeping 10: the stitched schedule meets the
    travel limit, and the whole-road polish from it converges to the value of the direct solve
    (the same NLP, independently started from a constant coefficient) within 1e-6."""
    damper = SemiActiveDamper.paper()
    road = CosineBump(height=0.05, length=1.0, position=0.3, speed=10.0, name="test_bump")
    problem = BoundProblem(QuarterCar.paper(), damper, road, duration=0.4, dt=1e-3, controller_dt=1e-2)
    s = stepper(problem)
    passive = s.rollout(np.full((problem.n_samples, 1), PASSIVE_DAMPING))
    limit = passive.max_travel
    direct = solve_semiactive(problem, {"passive": passive.c}, limit)
    windowed = solve_windowed(problem, "passive", passive, limit, WindowPlan(16, 10))
    assert direct.success and windowed.success, (direct.status, windowed.status)
    assert windowed.rollout.max_travel <= limit * (1 + 1e-6)
    assert windowed.rollout.mean_square == pytest.approx(direct.rollout.mean_square, rel=1e-6)
    assert windowed.rollout.mean_square < passive.mean_square
    assert windowed.method.startswith("4 overlapping windows of 16 samples keeping 10")
    assert windowed.ocp_mean_square == pytest.approx(windowed.rollout.mean_square, rel=1e-6)
