"""Closed-loop replay (:mod:`rover_kinoplan.replay.closed_loop`, ``replay --closed-loop``)."""

import dataclasses
import json

import pytest

from rover_kinoplan.cli import main
from rover_kinoplan.planning import Budget, Planner
from rover_kinoplan.replay import replay, track
from rover_kinoplan.scenario import load_scenario
from rover_kinoplan.types import Pose2D


@pytest.fixture(scope='module')
def planned(tiny_scenario):
    sc = load_scenario(tiny_scenario)
    res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal,
                                              Budget.from_config(sc.config.planner))
    assert res.status.name == 'SUCCESS'
    return sc, res.trajectory


def test_on_the_plan_the_closed_loop_run_is_the_open_loop_replay(planned):
    sc, traj = planned
    opened = replay(sc, traj)
    closed = replay(sc, traj, closed_loop=True)
    assert opened['mode'] == 'open_loop' and closed['mode'] == 'closed_loop'
    # every tracking error is exactly zero on Γ, so is the feedback: the same torques
    for key in ('x', 'y', 'theta'):
        assert closed['final_pose'][key] == opened['final_pose'][key]
    assert closed['violations'] == opened['violations'] == []
    _, log, _, _ = track(sc, traj)
    assert log.shape == traj.shape
    assert abs(log[:-1, 9:] - traj[:-1, 9:]).max() == 0.0


def test_closed_loop_steers_a_shifted_start_back_onto_the_plan(planned):
    sc, traj = planned
    shifted = dataclasses.replace(sc, start=Pose2D(sc.start.x, sc.start.y + 0.1,
                                                   sc.start.theta))
    end_y = traj[-1, 2]
    opened = replay(shifted, traj)
    closed = replay(shifted, traj, closed_loop=True)
    # open loop carries the 0.1 m offset to the end; the tracker removes most of it
    assert abs(opened['final_pose']['y'] - end_y) > 0.08
    assert abs(closed['final_pose']['y'] - end_y) < 0.02
    assert closed['goal_reached']
    _, log, _, _ = track(shifted, traj)
    assert abs(log[0, 2] - traj[0, 2]) == pytest.approx(0.1, abs=0.01)


def test_cli_closed_loop_flag(planned, tiny_scenario, tmp_path, capsys):
    from rover_kinoplan.results import write_trajectory_csv
    _, traj = planned
    path = tmp_path / 'trajectory.csv'
    write_trajectory_csv(path, traj)
    capsys.readouterr()
    rc = main(['replay', str(tiny_scenario), str(path), '--dt-scale', '0.5', '--closed-loop'])
    rep = json.loads(capsys.readouterr().out)
    assert rep['mode'] == 'closed_loop' and rep['dt'] == 0.0005
    assert rep['goal_reached'] and rc == (0 if not rep['violations'] else 1)
