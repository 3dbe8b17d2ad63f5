"""Issue 14 item 3: frictionless ground that cannot be crossed on momentum is NO_VALID_PATH at
once (the energy-bounded flood fill of planning/momentum.py), and the bound never cuts off
what the physics reaches."""

import math

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.bench.suite import make, task_ids
from rover_kinoplan.bench.suite.task import Task
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.errors import ErrorCode
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.planning.momentum import (MARGIN, com_height_flat, contact_reach,
                                              kinetic_height, local_planes)
from rover_kinoplan.replay import drive_baseline
from rover_kinoplan.scenario import load_scenario
from rover_kinoplan.terrain import build_terrain
from rover_kinoplan.types import PlannerStatus, Pose2D

FRICTIONLESS = {1: {'name': 'ice', 'mu_static': 0.0, 'mu_kinetic': 0.0, 'sticky': False}}


def band(width, rise_deg, name='band'):
    """A full-width μ = 0 band ``width`` m wide from x = 4.5 m whose bed rises by
    ``rise_deg`` along x (flat beyond it), 0.1 m grid, start 2.5 m before it at rest and the
    goal 1.5 m beyond it (the suite's lake layout, :mod:`rover_kinoplan.bench.suite.infeasible`)."""
    res, a = 0.1, 4.5
    b = a + width
    x = np.arange(int(round((b + 3.5) / res)) + 1) * res
    X = np.tile(x, (81, 1))
    z = math.tan(math.radians(rise_deg)) * np.clip(X - a, 0.0, width)
    labels = np.where((X >= a) & (X <= b), 1, 0).astype(np.uint8)
    return Task(name, 'test', rise_deg == 0.0, 'test band', z, res, labels, FRICTIONLESS, (),
                Pose2D(2.0, 4.0, 0.0), Pose2D(b + 1.5, 4.0, 0.0))


def _reached(planner, start):
    return planner.momentum.reached(planner.free.index(start.x, start.y))


def _inside(planner, reached, log):
    """Whether every logged (x, y) of a physics run lies on a reached sample."""
    g = planner.terrain.grid
    for x, y in log[:, 1:3]:
        fi, fj = g.world_to_index(x, y)
        if not reached[int(round(float(fi))), int(round(float(fj)))]:
            return False
    return True


def test_the_height_of_the_centre_of_mass_is_that_of_the_placed_rover():
    cfg = KinoplanConfig()
    model = physics.build_model(cfg.rover, cfg.physics)
    terrain = build_terrain(np.zeros((40, 40)), 0.1)
    state = physics.place(model, physics.pack_terrain(terrain, cfg.rover.wheel_radius),
                          Pose2D(2.0, 2.0, 0.3))
    rv = cfg.rover
    z_axles = [state.axle(a)[2] for a in range(rv.n_axles)]
    z_g = (rv.body_mass * state.position[2] + rv.axle_mass * sum(z_axles)) / rv.total_mass
    delta = physics.api.static_sinkage(model, 0.0)
    assert com_height_flat(rv, delta) == pytest.approx(z_g, abs=1e-9)


def test_kinetic_height_of_the_default_rover():
    cfg = KinoplanConfig()
    rv, ph = cfg.rover, cfg.physics
    # forward 0.52 m/s alone lifts G by 1.38 cm; sideways slip and yaw add the rest
    assert (rv.v_max + ph.speed_tolerance) ** 2 / (2 * 9.81) == pytest.approx(0.01378, abs=1e-5)
    assert kinetic_height(rv, ph) == pytest.approx(0.0181, abs=2e-4)
    assert contact_reach(rv) == pytest.approx(math.hypot(0.8, 0.46))


def test_local_planes_are_exact_on_a_plane_and_see_a_bump():
    y, x = np.mgrid[0:30, 0:40] * 0.1
    z = 0.2 + 0.05 * x - 0.1 * y
    mean, slope, resid = local_planes(z, 0.1, 0.5)
    inner = (slice(6, -6), slice(6, -6))
    assert np.allclose(mean[inner], z[inner], atol=1e-12)
    assert np.allclose(slope[inner], math.hypot(0.05, 0.1), atol=1e-12)
    assert resid[inner].max() < 1e-12
    z[15, 20] += 0.03
    _, _, resid = local_planes(z, 0.1, 0.5)
    # the bump's own sample deviates by 3 cm minus its share of the disc mean (1/81)
    assert resid[15, 20] == pytest.approx(0.03 * (1.0 - 1.0 / 81.0), abs=1e-12)
    assert resid[15, 26] < 1e-12       # 0.6 m away: outside the 0.5 m disc


@pytest.mark.parametrize('tid', ['infeasible-06', 'infeasible-07', 'infeasible-08'])
def test_a_rising_lake_is_no_valid_path_before_any_search(tid):
    sc = make(tid).scenario()
    res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal, Budget(30.0, 100_000))
    assert res.status is PlannerStatus.NO_VALID_PATH
    assert int(res.error_code) == int(ErrorCode.NO_VALID_PATH) == 208
    assert res.stats.subgoals_processed == 0
    assert 'frictionless ground' in res.message and '1.8 cm of climb' in res.message


def test_no_feasible_suite_task_or_builtin_is_cut_off():
    """The bound abstains wherever a plan exists: the 33 feasible suite tasks (whose
    feasibility test/bench/test_suite.py shows in the physics) and the six built-ins."""
    scenarios = [make(t).scenario() for t in task_ids() if not t.startswith('infeasible')]
    scenarios += [load_scenario(n) for n in ('fig5_slippery', 'fig6_large_slippery',
                                             'fig7_obstacles', 'narrow_passage', 'side_slope',
                                             'sand_crossing')]
    active = 0
    for sc in scenarios:
        pl = Planner(sc.terrain, sc.config)
        assert pl.momentum.goal_unreachable(sc.start, sc.goal,
                                            sc.config.planner.goal_tolerance_xy) is None
        active += pl.momentum.active
    assert active == 3      # fig5/6/7 have μ = 0 areas wider than two contact reaches


def test_a_level_band_is_crossed_in_the_physics_and_within_the_reached_set():
    sc = band(3.0, 0.0).scenario()
    pl = Planner(sc.terrain, sc.config)
    assert pl.momentum.active
    assert pl.momentum.goal_unreachable(sc.start, sc.goal, 0.5) is None
    out = drive_baseline(sc)
    assert out['goal_reached'] and not out['violations']
    assert _inside(pl, _reached(pl, sc.start), out['log'])


def test_the_physics_stalls_on_a_rising_lake_inside_the_reached_set():
    """Driven straight at the lake, the rover rolls back before the far shore, and every
    position it took lies in the set the bound leaves reachable."""
    sc = make('infeasible-06').scenario()
    pl = Planner(sc.terrain, sc.config)
    out = drive_baseline(sc)
    assert not out['goal_reached']
    reached = _reached(pl, sc.start)
    assert _inside(pl, reached, out['log'])
    # the reached set stops short of the far shore: the climb it allows is the kinetic
    # height plus the margins, about 1 m of the 2° bed beyond the entry
    far = 4.5 + 5.0 - contact_reach(sc.config.rover)
    g = sc.terrain.grid
    _, j_far = g.world_to_index(far, 4.0)
    assert not reached[:, int(j_far):int(j_far) + 25].any()


def test_the_threshold_sits_between_coasting_and_the_margins():
    """On a 3 m band (1.0 m of it beyond every contact reach) the bound allows a rise of the
    kinetic height plus the margins: 0.3° (5 mm) is left open, 2.5° (4.4 cm) is closed."""
    cfg = KinoplanConfig()
    allowed = kinetic_height(cfg.rover, cfg.physics) + MARGIN
    assert 0.045 > allowed > 0.005
    for rise, open_ in ((0.0, True), (0.3, True), (2.5, False), (4.0, False)):
        sc = band(3.0, rise).scenario()
        why = Planner(sc.terrain, sc.config).momentum.goal_unreachable(sc.start, sc.goal, 0.5)
        assert (why is None) == open_, rise


def test_a_map_of_ice_is_left_to_the_search(monkeypatch):
    """Beyond ``MAX_CELLS`` frictionless cells the bound abstains (its search runs in
    Python); below, the same lake is proved."""
    from rover_kinoplan.planning import momentum
    sc = make('infeasible-07').scenario()
    assert Planner(sc.terrain, sc.config).momentum.active
    monkeypatch.setattr(momentum, 'MAX_CELLS', 100)
    pl = Planner(sc.terrain, sc.config)
    assert not pl.momentum.active
    assert pl.momentum.goal_unreachable(sc.start, sc.goal, 0.5) is None
