"""The budget of one plan (:mod:`rover_kinoplan.planning.budget`) and what a planner depends on."""

import dataclasses

import pytest

from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.planning.budget import BUDGET_FIELDS, planner_key
from rover_kinoplan.types import PlannerStatus, Pose2D


def test_budget_from_config_takes_the_configured_defaults():
    cfg = KinoplanConfig().with_overrides(planner={'time_limit': 4.5, 'max_iterations': 12})
    b = Budget.from_config(cfg.planner)
    assert b == Budget(4.5, 12)
    assert isinstance(b.time_limit_s, float) and isinstance(b.max_iterations, int)
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.time_limit_s = 1.0
    assert dataclasses.replace(b, time_limit_s=2.0) == Budget(2.0, 12)


def test_planner_key_ignores_the_budget_fields_only():
    base = KinoplanConfig()
    budgets = base.with_overrides(planner={'time_limit': 3.0, 'max_iterations': 7})
    assert planner_key(budgets) == planner_key(base)
    assert hash(planner_key(budgets)) == hash(planner_key(base))
    # the node section is the ROS front end's, not the planner's
    assert planner_key(base.with_overrides(node={'progress_rate': 5.0})) == planner_key(base)
    for section, key, value in (('rover', 'u_max', 20.0), ('physics', 'slip_lat_max', 0.05),
                                ('terrain', 'sphere_radius', 0.3),
                                ('planner', 'cells_per_subgoal', 31)):
        changed = base.with_overrides(**{section: {key: value}})
        assert planner_key(changed) != planner_key(base), f'{section}.{key}'
    assert set(BUDGET_FIELDS) == {'time_limit', 'max_iterations'}


def test_plan_uses_the_budget_it_is_given_not_the_config(flat_terrain):
    # a config whose own time limit would be far too short: the budget passed decides
    cfg = KinoplanConfig().with_overrides(planner={'time_limit': 1e-6, 'max_iterations': 1})
    pl = Planner(flat_terrain, cfg)
    start, goal = Pose2D(2.0, 3.0, 0.0), Pose2D(4.5, 3.0, 0.0)
    assert pl.plan(start, goal, Budget(30.0, 100_000)).status is PlannerStatus.SUCCESS
    limited = pl.plan(start, goal, Budget(30.0, 1))
    assert limited.status is PlannerStatus.TIMEOUT and 'iteration limit of 1' in limited.message
    assert limited.stats.subgoals_processed == 1
    for bad in (0.0, -1.0, float('nan'), float('inf')):
        res = pl.plan(start, goal, Budget(bad, 10))
        assert res.status is PlannerStatus.INVALID_REQUEST and 'time limit' in res.message
