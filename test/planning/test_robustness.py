"""The planner's own robustness check (:mod:`rover_kinoplan.planning.robustness`)."""

import dataclasses
import json

import numpy as np
import pytest

from rover_kinoplan.cli import main
from rover_kinoplan.config.planner import PlannerConfig
from rover_kinoplan.config.tracking import law_vector, tracking_law
from rover_kinoplan.config.verify import VerifyConfig
from rover_kinoplan.planning import Budget, Planner, robustness
from rover_kinoplan.replay import verify as V
from rover_kinoplan.results import RESULT_KEYS
from rover_kinoplan.scenario import load_scenario
from rover_kinoplan.types import PlannerStatus, Pose2D

START, GOAL = Pose2D(2.0, 3.0, 0.0), Pose2D(5.0, 3.0, 0.0)


def budget(time_limit_s=60.0):
    return Budget(time_limit_s, PlannerConfig().max_iterations)


def with_trials(config, n):
    return dataclasses.replace(config, planner=dataclasses.replace(config.planner,
                                                                   robust_trials=n))


@pytest.fixture(scope='module')
def checked(flat_terrain, config):
    """A 3 m straight on flat ground, planned with a 4-trial check."""
    cfg = with_trials(config, 4)
    res = Planner(flat_terrain, cfg).plan(START, GOAL, budget())
    assert res.status is PlannerStatus.SUCCESS, res.message
    return cfg, res


def test_the_check_is_verify_s_trials_of_its_seed(checked, flat_terrain):
    cfg, res = checked
    rob = res.robustness
    assert rob['trials'] == rob['trials_run'] == 4 and rob['seed'] == robustness.CHECK_SEED
    # the same worlds, one at a time through verify's trial function
    world = robustness.World(flat_terrain, cfg, START, GOAL)
    plan = V.Plan(res.trajectory, tracking_law(cfg), tuple(law_vector(tracking_law(cfg))))
    recs = [V.run_trial(world, plan, VerifyConfig(), robustness.CHECK_SEED, i)
            for i in range(4)]
    assert [r['perturbation'] for r in recs] != [recs[0]['perturbation']] * 4   # drawn
    n_ok = sum(r['outcome'] == 'success' for r in recs)
    assert rob['success'] == n_ok and rob['success_rate'] == n_ok / 4
    assert rob['hard_violation'] == sum(r['outcome'] == 'hard_violation' for r in recs)
    assert rob['cross_track_max_m'] == max(r['tracking']['cross_track_max_m'] for r in recs)
    slip = max(max(r['peak_over_limit']['slip_long'], r['peak_over_limit']['slip_lat'])
               for r in recs)
    assert rob['slip_peak_ratio_max'] == slip
    # a 3 m straight on flat rigid ground survives every perturbation, within centimetres
    assert rob['success_rate'] == 1.0 and rob['cross_track_max_m'] < 0.1


def test_the_check_leaves_the_plan_and_its_work_unchanged(checked, flat_terrain, config):
    _, res = checked
    ref = Planner(flat_terrain, config).plan(START, GOAL, budget())
    assert ref.robustness is None                       # robust_trials 0: no check
    assert np.array_equal(res.trajectory, ref.trajectory)
    assert res.stats.as_dict() == ref.stats.as_dict()


def test_a_time_limit_skips_the_trials_and_a_cancel_answers_canceled(flat_terrain, config,
                                                                      monkeypatch):
    cfg = with_trials(config, 3)
    ref = Planner(flat_terrain, config).plan(START, GOAL, budget())
    calls = {'n': 0}
    real = robustness.check

    def check(*args, should_stop=None, **kw):
        calls['n'] += 1
        return real(*args, should_stop=lambda: True, **kw)

    monkeypatch.setattr(robustness, 'check', check)
    res = Planner(flat_terrain, cfg).plan(START, GOAL, budget())
    assert calls['n'] == 1 and res.status is PlannerStatus.SUCCESS
    rob = res.robustness
    assert rob['trials'] == 3 and rob['trials_run'] == 0
    assert rob['success_rate'] is None and rob['cross_track_max_m'] is None
    assert np.array_equal(res.trajectory, ref.trajectory)
    monkeypatch.setattr(robustness, 'check', real)
    # a cancel that arrives once the search is over: polled by the check, obeyed
    state = {'checking': False}
    original = robustness.trial

    def trial(*args, **kw):
        state['checking'] = True
        return original(*args, **kw)

    monkeypatch.setattr(robustness, 'trial', trial)
    res = Planner(flat_terrain, cfg).plan(START, GOAL, budget(),
                                          cancel=lambda: state['checking'])
    assert res.status is PlannerStatus.CANCELED and res.message == 'planning was canceled'
    assert res.robustness['trials_run'] == 1            # the one running finished
    assert np.array_equal(res.trajectory, ref.trajectory)


def test_a_crashing_trial_is_counted_not_dropped(flat_terrain, config, monkeypatch):
    def boom(*args, **kw):
        raise RuntimeError('injected')

    monkeypatch.setattr(robustness, 'trial', boom)
    res = Planner(flat_terrain, with_trials(config, 2)).plan(START, GOAL, budget())
    assert res.status is PlannerStatus.SUCCESS
    rob = res.robustness
    assert rob['crashed'] == 2 and rob['trials_run'] == 2 and rob['success_rate'] == 0.0


def test_result_json_carries_the_check_when_it_ran(tiny_scenario, tmp_path):
    import yaml
    spec = yaml.safe_load(tiny_scenario.read_text())
    spec['planner'] = {'robust_trials': 2}
    spec['terrain']['elevation'] = str(tiny_scenario.parent / spec['terrain']['elevation'])
    p = tmp_path / 'checked.yaml'
    p.write_text(yaml.safe_dump(spec))
    assert main(['plan', str(p), '--out', str(tmp_path / 'out'), '--no-png']) == 0
    res = json.loads((tmp_path / 'out' / 'result.json').read_text())
    assert tuple(res) == RESULT_KEYS + ('robustness', 'compile_time_s')
    assert res['robustness']['trials'] == res['robustness']['trials_run'] == 2
    assert res['robustness']['success_rate'] == 1.0
    # and verify, with the check's seed, sees the same two trials
    rep = V.verify(load_scenario(p), tmp_path / 'out', trials=2, seed=robustness.CHECK_SEED,
                   jobs=1)
    assert rep['summary']['outcomes']['success'] == res['robustness']['success']


def _fake_check(successes_by_margin):
    """A check whose successes depend on the margin the plan was made with."""
    def check(world, traj, law_vector, trials, *, threads=1, should_stop=None, **kw):
        m = round(world.config.planner.constraint_margin, 6)
        ok = successes_by_margin[m]
        return {'trials': trials, 'trials_run': trials, 'seed': 0, 'success': ok,
                'hard_violation': trials - ok, 'goal_missed': 0, 'crashed': 0,
                'success_rate': ok / trials, 'hard_violation_rate': (trials - ok) / trials,
                'slip_peak_ratio_max': 1.0, 'cross_track_max_m': 0.01}
    return check


def attempts_config(config, attempts):
    return dataclasses.replace(config, planner=dataclasses.replace(
        config.planner, robust_trials=4, robust_attempts=attempts, robust_margin_step=0.1))


def test_a_fragile_plan_is_planned_again_with_tighter_margins(flat_terrain, config,
                                                              monkeypatch):
    one = Planner(flat_terrain, config).plan(START, GOAL, budget())
    tight = Planner(flat_terrain, dataclasses.replace(config, planner=dataclasses.replace(
        config.planner, constraint_margin=0.7))).plan(START, GOAL, budget())
    monkeypatch.setattr(robustness, 'check', _fake_check({0.8: 2, 0.7: 4, 0.6: 3}))
    res = Planner(flat_terrain, attempts_config(config, 3)).plan(START, GOAL, budget())
    assert res.status is PlannerStatus.SUCCESS
    rob = res.robustness
    # 2 of 4 at margin 0.8, then all 4 at 0.7: no third attempt
    assert rob['attempts'] == 2 and rob['constraint_margin'] == pytest.approx(0.7)
    assert rob['success'] == 4
    assert np.array_equal(res.trajectory, tight.trajectory)
    assert res.stats.sim_steps == one.stats.sim_steps + tight.stats.sim_steps
    assert res.stats.subgoals_processed == tight.stats.subgoals_processed


def test_the_most_robust_attempt_wins_and_one_attempt_only_checks(flat_terrain, config,
                                                                  monkeypatch):
    one = Planner(flat_terrain, config).plan(START, GOAL, budget())
    monkeypatch.setattr(robustness, 'check', _fake_check({0.8: 3, 0.7: 1, 0.6: 3}))
    res = Planner(flat_terrain, attempts_config(config, 3)).plan(START, GOAL, budget())
    rob = res.robustness
    # all three tried, none better than the first (a tie keeps the earlier)
    assert rob['attempts'] == 3 and rob['constraint_margin'] == pytest.approx(0.8)
    assert rob['success'] == 3 and np.array_equal(res.trajectory, one.trajectory)
    assert res.stats.sim_steps > one.stats.sim_steps
    res = Planner(flat_terrain, attempts_config(config, 1)).plan(START, GOAL, budget())
    assert res.robustness['attempts'] == 1 and res.stats.sim_steps == one.stats.sim_steps
