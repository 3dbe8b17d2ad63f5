"""The high-level cost-to-go h = min(Dubins, Reeds–Shepp + c): exact cases and bounds."""

import dataclasses
import math

import numpy as np
import pytest

from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.planning import Planner
from rover_kinoplan.planning.heuristic import CostToGo
from rover_kinoplan.planning.ompl_adapter import dubins_length, reeds_shepp_length


def test_a_pose_past_the_goal_pays_the_reversal_cost():
    # 2 m past the goal, facing its heading, ρ 1 m: backing straight in is 2 m (Reeds–Shepp);
    # forward only, the rover must loop round: a full circle and the 2 m, 2π + 2 (Dubins)
    q, goal = (2.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    assert CostToGo(1.0, 0.0)(q, goal) == pytest.approx(2.0, abs=1e-9)
    assert CostToGo(1.0, 1.8)(q, goal) == pytest.approx(3.8, abs=1e-9)
    # a price above the loop's extra length: the forward loop is the estimate
    assert CostToGo(1.0, 10.0)(q, goal) == pytest.approx(2.0 + 2.0 * math.pi, abs=1e-9)


def test_a_pose_facing_the_goal_pays_nothing():
    # straight ahead: Dubins = Reeds–Shepp = 5 m, whatever the price
    for c in (0.0, 1.8, 100.0):
        assert CostToGo(2.48, c)((0.0, 0.0, 0.0), (5.0, 0.0, 0.0)) == pytest.approx(5.0,
                                                                                abs=1e-9)


def test_the_estimate_lies_between_reeds_shepp_and_reeds_shepp_plus_c():
    rng = np.random.default_rng(7)
    rho, c = 2.48, 1.8
    h, h0 = CostToGo(rho, c), CostToGo(rho, 0.0)
    goal = (17.0, 12.0, 0.0)
    hit_price = hit_dubins = 0
    for q in np.column_stack([rng.uniform(10, 24, 300), rng.uniform(5, 19, 300),
                              rng.uniform(-math.pi, math.pi, 300)]):
        rs, d = reeds_shepp_length(q, goal, rho), dubins_length(q, goal, rho)
        assert h0(q, goal) == rs                       # c = 0: Reeds–Shepp, bit for bit
        assert rs - 1e-9 <= h(q, goal) <= rs + c + 1e-9
        assert h(q, goal) == pytest.approx(min(d, rs + c), abs=1e-9)
        hit_price += h(q, goal) == pytest.approx(rs + c, abs=1e-9) and d > rs + c
        hit_dubins += d < rs + c
    # both branches occur on this sample (the test would not notice a dead branch otherwise)
    assert hit_price > 100 and hit_dubins > 20


@pytest.mark.parametrize('c', [-0.1, math.nan, math.inf])
def test_a_bad_price_is_refused(c):
    with pytest.raises(KinoplanError, match='heuristic reversal cost'):
        CostToGo(1.0, c)


def test_the_planner_searches_with_the_configured_price(flat_terrain, config):
    for c in (0.0, 2.5):
        cfg = dataclasses.replace(
            config, planner=dataclasses.replace(config.planner, heuristic_reversal_cost=c))
        search = Planner(flat_terrain, cfg)._high_level(None, 0.5)
        assert isinstance(search.heuristic, CostToGo)
        assert search.heuristic.reversal_cost == c
        assert (search.heuristic.dubins is None) == (c == 0.0)
