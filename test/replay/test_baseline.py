"""The kinematic baseline (shortest Reeds–Shepp route + tracking law) on side_slope."""

import numpy as np

from rover_kinoplan.replay.baseline import _segments, drive_baseline
from rover_kinoplan.planning.ompl_adapter import reeds_shepp_path
from rover_kinoplan.scenario import load_scenario


def test_cusp_split():
    path = reeds_shepp_path((0, 0, 0), (-3.0, 0.0, 0.0), 2.0, 0.05)
    segs = _segments(path)
    assert len(segs) == 1 and segs[0][1] == -1
    path = reeds_shepp_path((0, 0, 0), (0.5, 1.5, 0.0), 2.0, 0.05)   # needs a cusp
    assert len(_segments(path)) >= 2


def test_baseline_violates_constraints_on_side_slope():
    sc = load_scenario('side_slope')
    out = drive_baseline(sc, max_time=20.0)
    names = {v['name'] for v in out['violations']}
    # the straight route crosses the 35° hillside: the rover slides and rolls
    assert names & {'roll', 'slip_lat', 'slip_long'}
    assert abs(out['length_m'] - np.hypot(sc.goal.x - sc.start.x, sc.goal.y - sc.start.y)) < 0.05
