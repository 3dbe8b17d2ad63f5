"""Monte-Carlo closed-loop verification (:mod:`rover_kinoplan.replay.verify`)."""

import dataclasses
import json

import numpy as np
import pytest

from rover_kinoplan import physics
from rover_kinoplan.cli import main
from rover_kinoplan.config.verify import VerifyConfig
from rover_kinoplan.replay import track
from rover_kinoplan.replay import verify as V
from rover_kinoplan.scenario import load_scenario

#: no perturbation at all: the plan's step, nominal friction and mass, no noise, no delay
ZERO = VerifyConfig(dt_factor=1.0, fine_fraction=0.0, friction_scale_lo=1.0,
                    friction_scale_hi=1.0, friction_zero_max=0.0, mass_scale_lo=1.0,
                    mass_scale_hi=1.0, cg_height_offset=0.0, terrain_noise_sigma=0.0,
                    start_xy_error=0.0, start_theta_error=0.0, torque_noise=0.0,
                    delay_ticks=0)


def _plan(name, d):
    assert main(['plan', str(name), '--out', str(d), '--no-png']) == 0
    return load_scenario(name), d


@pytest.fixture(scope='module')
def tiny_plan(tiny_scenario, tmp_path_factory):
    return _plan(tiny_scenario, tmp_path_factory.mktemp('tiny'))


@pytest.fixture(scope='module')
def fig5_plan(tmp_path_factory):
    return _plan('fig5_slippery', tmp_path_factory.mktemp('fig5'))


def test_zero_perturbation_reproduces_the_closed_loop_replay(tiny_plan):
    sc, d = tiny_plan
    plan = V.load_plan(sc, d)
    pert = V.draw(sc, ZERO, 0, 0, len(plan.traj) - 1)
    plan_model, run_model, packed = V.build_world(sc, pert, 0, 0)
    state = physics.rebase(physics.init(plan_model, packed, sc.start), run_model)
    log, found, peaks = V.drive(run_model, packed, state, plan.traj, plan.law_vector)
    ref_state, ref_log, ref_found, ref_peaks = track(sc, plan.traj)
    assert np.array_equal(log, ref_log)
    assert found.keys() == ref_found.keys() and peaks == ref_peaks
    rec = V.run_trial(sc, plan, ZERO, 0, 0)
    assert rec['outcome'] == 'success', rec


def test_same_seed_same_trials_for_any_jobs(tiny_plan):
    sc, d = tiny_plan
    a = V.verify(sc, d, trials=3, seed=7, jobs=1)
    b = V.verify(sc, d, trials=3, seed=7, jobs=2)
    a.pop('_traces'), b.pop('_traces')
    assert json.dumps(a['trials']) == json.dumps(b['trials'])
    assert a['summary'] == b['summary']
    c = V.verify(sc, d, trials=3, seed=8, jobs=1)
    assert json.dumps(c['trials']) != json.dumps(a['trials'])
    # the default perturbations were drawn: δt/2 (trial 3 of 4 would be δt/4), a start error
    assert a['trials'][0]['perturbation']['dt_factor'] == 0.5
    assert a['trials'][0]['perturbation']['start_error']['x'] != 0.0


def test_friction_far_down_fails_with_its_class(fig5_plan):
    sc, d = fig5_plan
    plan = V.load_plan(sc, d)
    vc = dataclasses.replace(ZERO, friction_scale_lo=0.05, friction_scale_hi=0.05)
    rec = V.run_trial(sc, plan, vc, 0, 0)
    assert rec['outcome'] in ('hard_violation', 'goal_missed'), rec['outcome']
    if rec['outcome'] == 'hard_violation':
        assert rec['hard_violations'] and all(v['name'] in V.HARD
                                               for v in rec['hard_violations'])
    else:
        assert rec['final_pose_error']['xy'] > sc.config.planner.goal_tolerance_xy or \
            rec['final_pose_error']['theta'] > sc.config.planner.goal_tolerance_theta
    assert max(rec['peak_over_limit']['slip_long'], rec['peak_over_limit']['slip_lat']) > 1.0
    nominal = V.run_trial(sc, plan, ZERO, 0, 0)
    assert nominal['outcome'] == 'success', nominal['outcome']


def test_a_crashing_trial_is_counted(tiny_plan, monkeypatch):
    sc, d = tiny_plan
    real = V._trial

    def flaky(scenario, plan, vc, seed, index, override=None):
        if index == 1:
            raise RuntimeError('injected')
        return real(scenario, plan, vc, seed, index, override)

    monkeypatch.setattr(V, '_trial', flaky)
    rep = V.verify(sc, d, trials=2, jobs=1, vc=ZERO)
    assert [t['outcome'] for t in rep['trials']] == ['success', 'crashed']
    assert rep['trials'][1]['error'] == 'RuntimeError: injected'
    s = rep['summary']
    assert s['trials'] == 2 and s['crashed'] == 1 and s['success_rate'] == 0.5


def test_the_law_comes_from_result_json(tiny_plan, tmp_path):
    sc, d = tiny_plan
    for name in ('trajectory.csv', 'result.json'):
        (tmp_path / name).write_bytes((d / name).read_bytes())
    res = json.loads((tmp_path / 'result.json').read_text())
    res['tracking_law']['gains']['track_gain_y']['value'] = 7.0
    (tmp_path / 'result.json').write_text(json.dumps(res))
    plan = V.load_plan(sc, tmp_path)
    assert plan.law_vector[1] == 7.0 and sc.config.planner.track_gain_y != 7.0
    vc = dataclasses.replace(ZERO, start_xy_error=0.03)
    a = V.run_trial(sc, V.load_plan(sc, d), vc, 0, 0)
    b = V.run_trial(sc, plan, vc, 0, 0)
    assert a['tracking'] != b['tracking']


def test_sweep_reports_a_bound_per_axis(tiny_plan):
    sc, d = tiny_plan
    vc = dataclasses.replace(ZERO, sweep_trials=1, sweep_steps=2)
    rep = V.verify(sc, d, trials=1, jobs=1, vc=vc, do_sweep=True)
    sw = rep['sweep']
    assert sw['trials_per_point'] == 1 and sw['steps'] == 2
    assert list(sw['axes']) == [a[0] for a in V.SWEEP_AXES]
    for name, nominal, far in [(a[0], a[2], a[3]) for a in V.SWEEP_AXES]:
        ax = sw['axes'][name]
        assert ax['tested'] and ax['tested'][0]['value'] == far
        if ax['bound'] is not None:
            lo, hi = sorted((nominal, far))
            assert lo <= ax['bound'] <= hi
    # friction → 0 on the flat drive cannot succeed: the bound lies above 0
    assert sw['axes']['friction_scale']['bound'] is None or \
        sw['axes']['friction_scale']['bound'] > 0.0
    json.dumps(sw)
