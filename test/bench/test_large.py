"""The large-map benchmark (issue 14 item 6, ``bench planner --large``): the map it builds,
its command line, and the pieces that make a 1 M-cell map cheap (their exactness is tested
where they live: test/terrain/test_envelope_gap.py, test/physics/test_pruning.py). It is a
benchmark, so its timings are in BENCHMARKS.md, not asserted here."""

import math

import numpy as np
import pytest

from rover_kinoplan.bench import large
from rover_kinoplan.cli import main
from rover_kinoplan.planning.freespace import FreeSpace
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.terrain import build_terrain


def test_the_large_map_is_100_m_at_0_1_m_with_a_60_m_route_and_the_same_every_time():
    z, res, obstacles, start, goal = large.large_task()
    assert z.shape == (1001, 1001) and res == 0.1 and z.size > 1_000_000
    assert math.hypot(goal.x - start.x, goal.y - start.y) == pytest.approx(60.0, abs=1e-9)
    assert len(obstacles) == large.N_BOULDERS == 400
    gy, gx = np.gradient(z, res)
    assert np.degrees(np.arctan(np.hypot(gx, gy))).max() < 8.5
    for ob in obstacles:
        for p in (start, goal):
            assert math.hypot(ob['center'][0] - p.x, ob['center'][1] - p.y) >= 3.0 + ob['radius']
    z2, _, obstacles2, _, _ = large.large_task()
    assert np.array_equal(z, z2) and obstacles == obstacles2


def test_the_route_ends_are_footprint_free_and_connected():
    z, res, obstacles, start, goal = large.large_task()
    terrain = build_terrain(z, res, obstacles=obstacles)
    assert int(terrain.occupancy.sum()) > 400 * 20      # every boulder blocks cells
    free = FreeSpace(terrain, KinoplanConfig().rover)
    assert free.pose_free(start.x, start.y, start.theta)
    assert free.pose_free(goal.x, goal.y, goal.theta)
    assert free.connected((start.x, start.y), (goal.x, goal.y))


def test_large_is_a_planner_option_only(capsys):
    assert main(['bench', 'physics', '--large']) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and '--large applies to bench planner only' in err
    assert main(['bench', 'planner', '--large', '--budget', '0']) == 1
    assert '--budget must be positive' in capsys.readouterr().err
