"""The generated benchmark suite (issue 14): deterministic, large enough, feasible tasks with
their construction property, infeasible tasks with theirs, and ``bench suite`` on the
command line.  No timing assertions."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from rover_kinoplan.bench.suite import FAMILIES, make, task_ids
from rover_kinoplan.bench.suite.infeasible import CONTACT_REACH, LAKES, MAX_TILT_DEG
from rover_kinoplan.bench.suite.ground import STRIP_APRON
from rover_kinoplan.bench.suite.relief import FOOTPRINT_R, route_distance, slope_deg
from rover_kinoplan.bench.suite.runner import reversals, summarize
from rover_kinoplan.cli import main
from rover_kinoplan.config import KinoplanConfig
from rover_kinoplan.planning import Planner
from rover_kinoplan.planning.freespace import FreeSpace
from rover_kinoplan.scenario import load_scenario

ALL = task_ids()
FEASIBLE = [t for t in ALL if not t.startswith('infeasible')]


def _xy(task):
    ny, nx = task.shape
    return np.meshgrid(np.arange(nx) * task.resolution, np.arange(ny) * task.resolution)


def test_at_least_40_tasks_in_at_least_7_families():
    assert len(ALL) >= 40 and len(set(ALL)) == len(ALL)
    assert len({make(t).family for t in ALL}) >= 7 == len(FAMILIES) - 2
    kinds = {make(t).feasible for t in ALL}
    assert kinds == {True, False}


@pytest.mark.parametrize('tid', ALL)
def test_generation_is_deterministic(tid):
    a, b = make(tid), make(tid)
    for name in ('elevation', 'labels', 'route'):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
    assert a.obstacles == b.obstacles and a.classes == b.classes
    assert (a.start, a.goal, a.reason) == (b.start, b.goal, b.reason)
    assert 0.05 <= a.resolution <= 0.2
    ny, nx = a.shape
    assert 10.0 <= max(nx - 1, ny - 1) * a.resolution <= 20.0      # modest maps


_DIGEST = """
import hashlib, sys
from rover_kinoplan.bench.suite import make, task_ids
h = hashlib.sha256()
for t in task_ids():
    k = make(t)
    for a in (k.elevation, k.labels, k.route):
        h.update(a.tobytes())
    h.update(repr((k.obstacles, k.start, k.goal, k.classes, k.reason)).encode())
print(h.hexdigest())
"""


def test_generation_is_the_same_in_a_fresh_process():
    """No hidden state: the whole suite hashes the same here and in a new interpreter."""
    here = {}
    exec(_DIGEST.replace('print(h.hexdigest())', 'out = h.hexdigest()'), here)
    p = subprocess.run([sys.executable, '-c', _DIGEST], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip() == here['out']


@pytest.mark.parametrize('tid', FEASIBLE)
def test_feasible_task_keeps_its_corridor(tid):
    """The construction property: along the route, a corridor at least footprint + 0.2 m
    in half width, with no obstacle sample, ground within the claimed slope, start and goal
    valid and in one free component."""
    task = make(tid)
    sc = task.scenario()
    assert task.feasible and task.half_width >= FOOTPRINT_R + 0.2
    assert np.allclose(task.route[0], (task.start.x, task.start.y))
    assert np.allclose(task.route[-1], (task.goal.x, task.goal.y))
    X, Y = _xy(task)
    dist = route_distance(X, Y, task.route)
    corridor = dist <= task.half_width
    assert not np.asarray(sc.terrain.occupancy)[corridor].any()
    # the planner's own request check (exact obstacle disc covers) accepts start and goal
    assert Planner(sc.terrain, sc.config).validate(sc.start, sc.goal) is None
    inner = dist <= task.half_width - task.resolution
    assert slope_deg(task.elevation, task.resolution)[inner].max() <= task.max_route_slope_deg
    free = FreeSpace(sc.terrain, sc.config.rover)
    assert free.pose_free(task.start.x, task.start.y, task.start.theta)
    assert free.pose_free(task.goal.x, task.goal.y, task.goal.theta)
    assert free.connected((task.start.x, task.start.y), (task.goal.x, task.goal.y))


#: families whose construction route is the straight start–goal line (or lies in a corridor
#: that contains the shortest Reeds–Shepp route): a plain tracker can drive them
DRIVEN = [t for t in FEASIBLE if not t.startswith('passages')]


@pytest.mark.parametrize('tid', DRIVEN)
def test_feasible_task_is_driven_in_the_physics(tid):
    """A witness trajectory: the shortest Reeds–Shepp route driven by the kinematic
    baseline's torque-limited tracker (replay/baseline.py) in the same physics reaches the
    goal at rest with no constraint violated — the μ = 0 strips by momentum, the low-friction
    ramps within traction, the side slopes within the roll bound."""
    from rover_kinoplan.replay import drive_baseline

    out = drive_baseline(make(tid).scenario())
    assert out['violations'] == [] and out['goal_reached']


@pytest.mark.parametrize('tid', task_ids(['low_friction']))
def test_low_friction_bands_have_traction_margin(tid):
    task = make(tid)
    z, lab = task.elevation, task.labels
    assert np.array_equal(z, np.broadcast_to(z[:1], z.shape))          # no side slope
    assert np.array_equal(lab, np.broadcast_to(lab[:1], lab.shape))    # full width
    s = np.radians(slope_deg(z, task.resolution))[0]
    for k, cls in task.classes.items():
        mu = cls['mu_kinetic']
        assert 0.05 <= mu <= 0.15 and cls['mu_static'] > mu
        band = np.flatnonzero(lab[0] == k)
        interior = band[1:-1]                  # edge samples mix the neighbouring ramps
        assert np.tan(s[interior]).max() <= min(math.tan(math.radians(5.0)), 0.6 * mu) + 1e-9


@pytest.mark.parametrize('tid', task_ids(['mu0_strips']))
def test_mu0_strip_is_level_and_at_most_1_5_m(tid):
    task = make(tid)
    X, _ = _xy(task)
    cols = np.flatnonzero(task.labels[0] == 1)
    assert (task.labels[:, cols] == 1).all()                  # full width
    width = (cols[-1] - cols[0]) * task.resolution
    assert 0.0 < width <= 1.5 + 1e-9
    assert task.classes[1]['mu_static'] == task.classes[1]['mu_kinetic'] == 0.0
    a, b = X[0, cols[0]], X[0, cols[-1]]
    level = (X >= a - STRIP_APRON + 1e-6) & (X <= b + STRIP_APRON - 1e-6)
    assert np.all(task.elevation[level] == task.elevation[level][0])
    assert task.route.shape == (2, 2) and task.start.theta == task.goal.theta == 0.0


@pytest.mark.parametrize('tid', task_ids(['side_slopes']))
def test_side_slope_is_near_but_below_the_search_roll_bound(tid):
    task = make(tid)
    rv = KinoplanConfig().rover
    bound = math.degrees(rv.roll_max * KinoplanConfig().planner.constraint_margin)
    X, Y = _xy(task)
    inner = route_distance(X, Y, task.route) <= task.half_width
    s = slope_deg(task.elevation, task.resolution)[inner]
    assert s.min() >= 12.0 and s.max() < bound
    assert math.tan(math.radians(s.max())) < 0.6


@pytest.mark.parametrize('tid', task_ids(['sand']))
def test_sand_is_at_least_as_stiff_as_the_builtin(tid):
    import yaml

    from rover_kinoplan.scenario import BUILTIN_DIR

    builtin = yaml.safe_load((BUILTIN_DIR / 'sand_crossing.yaml').read_text())
    soil = builtin['terrain']['regions']['classes'][2]['deformable']
    task = make(tid)
    (label, cls), = task.classes.items()
    assert cls['deformable']['modulus'] >= soil['modulus'] == 3.0e6
    assert cls['deformable']['damping'] == soil['damping']
    X, Y = _xy(task)
    assert (task.labels[route_distance(X, Y, task.route) <= 0.1] == label).any()


def test_walled_in_goals_are_disconnected():
    for k in range(3):
        task = make(f'infeasible-{k:02d}')
        sc = task.scenario()
        free = FreeSpace(sc.terrain, sc.config.rover)
        assert free.pose_free(task.goal.x, task.goal.y, task.goal.theta)
        assert Planner(sc.terrain, sc.config).validate(sc.start, sc.goal) is None
        assert not free.connected((task.start.x, task.start.y), (task.goal.x, task.goal.y))


@pytest.mark.parametrize('tid', task_ids(['infeasible']))
def test_infeasible_tasks_are_valid_requests(tid):
    """Infeasible for the physics, not malformed: start and goal pass the request check."""
    sc = make(tid).scenario()
    assert Planner(sc.terrain, sc.config).validate(sc.start, sc.goal) is None


def test_steep_goals_are_beyond_the_attitude_bounds():
    rv = KinoplanConfig().rover
    assert MAX_TILT_DEG == pytest.approx(
        math.degrees(math.acos(math.cos(rv.roll_max) * math.cos(rv.pitch_max))))
    for k in range(3, 6):
        task = make(f'infeasible-{k:02d}')
        X, Y = _xy(task)
        near = np.hypot(X - task.goal.x, Y - task.goal.y) <= (
            KinoplanConfig().planner.goal_tolerance_xy + CONTACT_REACH)
        assert slope_deg(task.elevation, task.resolution)[near].min() > MAX_TILT_DEG + 2.0


def test_lakes_are_full_width_and_rise_more_than_coasting_allows():
    rv, ph = KinoplanConfig().rover, KinoplanConfig().physics
    v = rv.v_max + ph.speed_tolerance
    coast = v * v / (2.0 * 9.81)
    for k, (width, rise) in zip(range(6, 9), LAKES):
        task = make(f'infeasible-{k:02d}')
        cols = np.flatnonzero(task.labels[0] == 1)
        assert (task.labels[:, cols] == 1).all()
        assert (cols[-1] - cols[0]) * task.resolution == pytest.approx(width)
        assert task.classes[1]['mu_static'] == task.classes[1]['mu_kinetic'] == 0.0
        z = task.elevation[0, cols]
        # the climb between the rear wheels leaving and the front wheels reaching a shore
        climb = (z[-1] - z[0]) * (width - 1.6) / width
        assert climb > 5.0 * coast
        assert task.goal.x > task.resolution * cols[-1]


def test_reversals_counts_direction_changes():
    traj = np.zeros((9, 15))
    traj[:, 7] = [0.0, 0.2, 0.3, 0.0, -0.2, -0.1, 0.001, 0.2, 0.0]
    assert reversals(traj, 0.01) == 2
    assert reversals(traj[:3], 0.01) == 0 and reversals(np.zeros((0, 15)), 0.01) == 0


def test_summarize_exact():
    rows = [
        {'task': 'sand-00', 'family': 'sand', 'feasible': True, 'status': 'SUCCESS',
         'error_code': 0, 'planning_time_s': 2.0, 'sim_steps': 100, 'path_length_m': 11.0,
         'reversals': 0, 'rs_length_m': 10.0, 'replay_ok': True},
        {'task': 'sand-01', 'family': 'sand', 'feasible': True, 'status': 'TIMEOUT',
         'error_code': 207, 'planning_time_s': 4.0, 'sim_steps': 300, 'path_length_m': None,
         'reversals': None, 'rs_length_m': 10.0, 'replay_ok': None},
        {'task': 'infeasible-00', 'family': 'infeasible', 'feasible': False,
         'status': 'NO_VALID_PATH', 'error_code': 208, 'planning_time_s': 0.1, 'sim_steps': 0,
         'path_length_m': None, 'reversals': None, 'rs_length_m': None, 'replay_ok': None}]
    sand, infe = summarize(rows)
    assert sand == {'family': 'sand', 'tasks': 2, 'feasible': 2, 'planned_pct': 50.0,
                    'replay_ok_pct': 100.0, 'infeasible_208_pct': None,
                    'median_planning_time_s': 3.0, 'median_sim_steps': 200.0,
                    'median_length_ratio': 1.1, 'median_reversals': 0.0}
    assert infe['infeasible_208_pct'] == 100.0 and infe['planned_pct'] is None


def test_write_gives_a_loadable_scenario(tmp_path):
    task = make('passages-00')
    path = task.write(tmp_path)
    sc = load_scenario(path)
    assert np.array_equal(sc.terrain.grid.elevation, task.scenario().terrain.grid.elevation)
    assert (sc.start, sc.goal) == (task.start, task.goal)
    assert np.array_equal(sc.terrain.occupancy, task.scenario().terrain.occupancy)


def test_cli_bad_family_is_one_readable_line(capsys):
    assert main(['bench', 'suite', '--family', 'nope']) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown family 'nope'" in err and 'craters' in err


def test_cli_json_one_line_per_task():
    """A small family with a small budget: one parseable JSON line per task on stdout."""
    p = subprocess.run([sys.executable, '-m', 'rover_kinoplan', 'bench', 'suite', '--family',
                        'passages', '--budget', '1', '--jobs', '2', '--json'],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    rows = [json.loads(line) for line in p.stdout.splitlines()]
    assert sorted(r['task'] for r in rows) == task_ids(['passages'])
    for r in rows:
        assert {'task', 'family', 'feasible', 'status', 'error_code', 'planning_time_s',
                'sim_steps', 'path_length_m', 'reversals', 'rs_length_m',
                'replay_ok'} <= set(r)
        assert r['feasible'] is True and r['rs_length_m'] > 0
        assert (r['replay_ok'] is None) == (r['status'] != 'SUCCESS')
    assert 'family=passages' in p.stderr          # the summary goes to stderr with --json
    assert '\r' not in p.stderr                   # no progress bar when stderr is no terminal


@pytest.mark.parametrize('text, message', [
    ('{"nope": 1}', "planner: unknown key 'nope'"),
    ('{"torque_slew_rate": 0}', 'planner.torque_slew_rate: 0.0 N*m/s outside [1, 1000000]'),
    ('[1]', "--set: expected a JSON object of planner keys, got '[1]'"),
    ('{bad', '--set: not valid JSON'),
])
def test_cli_bad_set_is_one_readable_line(capsys, text, message):
    """A ``--set`` the schema refuses stops before any task is planned."""
    assert main(['bench', 'suite', '--family', 'passages', '--set', text]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_cli_set_with_another_benchmark_is_an_error(capsys):
    assert main(['bench', 'physics', '--set', '{}']) == 1
    assert '--set applies to bench suite only' in capsys.readouterr().err


def test_cli_set_is_written_with_the_task(tmp_path, capsys):
    """--write with --set: the scenario file carries the overrides and nothing else changes
    (no task has planner keys of its own today: the rest is the schema's default)."""
    import dataclasses
    tid = 'passages-01'
    assert main(['bench', 'suite', '--case', tid, '--write', str(tmp_path),
                 '--set', '{"torque_slew_rate": 20, "shortcut_tries": 0}']) == 0
    sc = load_scenario(tmp_path / f'{tid}.yaml')
    want = dataclasses.replace(KinoplanConfig().planner, **make(tid).planner,
                               torque_slew_rate=20.0, shortcut_tries=0)
    assert sc.config.planner == want


def test_run_task_plans_with_the_overrides():
    """The overrides reach the planner in the worker: a goal tolerance that holds the start
    (8.2 m away, 90° off) makes passages-01 succeed at once, with nothing driven."""
    from rover_kinoplan.bench.suite.runner import run_task
    row = run_task('passages-01', 30.0, 1,
                   {'goal_tolerance_xy': 10.0, 'goal_tolerance_theta': 3.2})
    assert row['status'] == 'SUCCESS' and row['sim_steps'] == 0
    assert row['path_length_m'] == 0.0 and row['reversals'] == 0 and row['replay_ok'] is True
