"""``rover-kinoplan verify``: Monte-Carlo closed-loop execution of a plan under model error.

A plan (``result.json`` + ``trajectory.csv`` of ``plan --out``) is driven with the tracking law
it shipped with (``result.json`` ``tracking_law``, :mod:`rover_kinoplan.config.tracking`;
compiled in :func:`rover_kinoplan.planning.tracking.drive_kernel`) in perturbed worlds
(:class:`~rover_kinoplan.config.verify.VerifyConfig`): another physics step, friction,
mass and CG height, smooth terrain-height noise, a start error, actuator noise and a feedback
delay. Each trial draws its world from ``numpy.random.default_rng([seed, index])``, so a
trial depends only on (seed, index), never on how trials are spread over processes.

Outcomes: ``success`` (final pose within the scenario's goal tolerance, no hard violation),
``hard_violation`` (one of :data:`HARD`), ``goal_missed`` (no hard violation, goal not
reached), ``crashed`` (the trial raised; its error is kept). Soft exceedances
(:data:`SOFT`) are reported as peak ÷ bound (:func:`.metrics.peak_ratios`).

Model error not represented: a horizontal CG offset (the body's centre of mass is its box
centre in the physics; only the height is varied, through ``rover.body_clearance``).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import multiprocessing
import os
import pathlib

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.config.tracking import law_vector
from rover_kinoplan.config.verify import VerifyConfig
from rover_kinoplan.errors import KinoplanError
# the trials themselves (drawing a world, driving the plan in it) are the planner's own
# robustness check; verify runs many of them on a written plan
from rover_kinoplan.planning.robustness import (  # noqa: F401 - re-exported
    HARD, OUTCOMES, SOFT, build_world, crashed, draw, height_noise, trial)
from rover_kinoplan.planning.tracking import drive
from rover_kinoplan.results import read_trajectory_csv
from rover_kinoplan.types import wrap_angle

#: a plan's first row must lie this close to the scenario's settled start [m], [rad]
START_TOL_XY, START_TOL_THETA = 0.01, 1e-3
#: sweep axes: (name, unit, nominal, far end, integer); the bound is the value farthest
#: from the nominal at which every sweep trial still succeeds
SWEEP_AXES = (('friction_scale', '-', 1.0, 0.0, False),
              ('mass_scale', '-', 1.0, 2.0, False),
              ('terrain_noise_sigma', 'm', 0.0, 0.1, False),
              ('delay_ticks', 'ticks', 0, 32, True))


@dataclasses.dataclass(frozen=True)
class Plan:
    """A plan as ``verify`` reads it from PLAN_DIR."""

    traj: np.ndarray
    law: dict
    law_vector: tuple


def load_plan(scenario, plan_dir) -> Plan:
    """Read and check PLAN_DIR against the scenario.

    :raises KinoplanError: one line naming what is wrong (missing file, bad columns, no or a
        bad tracking law, a start other than the scenario's)
    """
    d = pathlib.Path(plan_dir)
    if not d.is_dir():
        raise KinoplanError(f'plan directory {str(d)!r} does not exist')
    for name in ('result.json', 'trajectory.csv'):
        if not (d / name).is_file():
            raise KinoplanError(f'{str(d / name)!r} is missing (write it with `plan --out`)')
    try:
        res = json.loads((d / 'result.json').read_text())
    except (OSError, ValueError) as exc:
        raise KinoplanError(f'result.json: not valid JSON ({exc})') from None
    if not isinstance(res, dict) or 'tracking_law' not in res:
        raise KinoplanError('result.json: no tracking_law (written before it shipped with '
                            'plans: plan again)')
    vec = tuple(law_vector(res['tracking_law']))
    traj = read_trajectory_csv(d / 'trajectory.csv')
    if len(traj) < 2:
        raise KinoplanError('trajectory.csv: fewer than two rows, nothing to drive')
    # the plan starts where the scenario's rover settles (t = 0 of the plan)
    from rover_kinoplan.replay.start import settled_start
    _, _, state = settled_start(scenario)
    sx, sy, _, syaw, _, _ = state.pose()
    dxy = math.hypot(traj[0, 1] - sx, traj[0, 2] - sy)
    dth = abs(wrap_angle(traj[0, 4] - syaw))
    if dxy > START_TOL_XY or dth > START_TOL_THETA:
        raise KinoplanError(
            f'trajectory.csv starts at ({traj[0, 1]:.3f}, {traj[0, 2]:.3f}, {traj[0, 4]:.4f}), '
            f'not at the settled start of {scenario.name} ({sx:.3f}, {sy:.3f}, {syaw:.4f}): '
            f'{dxy:.3f} m, {dth:.4f} rad off (tolerance {START_TOL_XY:g} m, '
            f'{START_TOL_THETA:g} rad)')
    return Plan(traj, res['tracking_law'], vec)


# ---------------------------------------------------------------------------- one trial


def _trial(scenario, plan: Plan, vc: VerifyConfig, seed: int, index: int,
           override: dict | None = None) -> dict:
    return trial(scenario, plan.traj, plan.law_vector, vc, seed, index, override)


def run_trial(scenario, plan: Plan, vc: VerifyConfig, seed: int, index: int,
              override: dict | None = None) -> dict:
    """One trial, never raising: an exception becomes a ``crashed`` record with its error."""
    try:
        return _trial(scenario, plan, vc, seed, index, override)
    except Exception as exc:     # noqa: BLE001 - a crashed trial is a result, not an abort
        return crashed(index, exc)


# ---------------------------------------------------------------------------- processes

_CTX: dict = {}


def _worker_init(scenario_arg: str, plan_dir: str, vc_dict: dict) -> None:
    """Load scenario and plan once per worker process and warm the compiled kernels."""
    from rover_kinoplan.scenario import load_scenario
    sc = load_scenario(scenario_arg)
    plan = load_plan(sc, plan_dir)
    _CTX.update(scenario=sc, plan=plan, vc=VerifyConfig(**vc_dict))
    _warm(sc, plan)


def _warm(scenario, plan: Plan) -> None:
    model = physics.build_model(scenario.config.rover, scenario.config.physics)
    packed = physics.pack_terrain(scenario.terrain, model.rover.wheel_radius)
    state = physics.place(model, packed, scenario.start)
    drive(model, packed, state, plan.traj[:2], plan.law_vector)


def _worker_trial(seed: int, index: int, override: dict | None) -> dict:
    return run_trial(_CTX['scenario'], _CTX['plan'], _CTX['vc'], seed, index, override)


class Runner:
    """Runs trials in-process (``jobs`` 1) or in a spawn-context process pool."""

    def __init__(self, scenario, scenario_arg: str, plan_dir, plan: Plan, vc: VerifyConfig,
                 jobs: int):
        self.scenario, self.plan, self.vc, self.jobs = scenario, plan, vc, jobs
        self.pool = None
        if jobs > 1:
            self.pool = cf.ProcessPoolExecutor(
                max_workers=jobs, mp_context=multiprocessing.get_context('spawn'),
                initializer=_worker_init,
                initargs=(scenario_arg, str(plan_dir), dataclasses.asdict(vc)))

    def map(self, seed: int, indices, override=None, progress=None) -> list[dict]:
        """Trials ``indices`` in index order; ``progress(record)`` as each completes."""
        out = {}
        if self.pool is None:
            for i in indices:
                out[i] = run_trial(self.scenario, self.plan, self.vc, seed, i, override)
                if progress:
                    progress(out[i])
        else:
            futs = {self.pool.submit(_worker_trial, seed, i, override): i for i in indices}
            for f in cf.as_completed(futs):
                i = futs[f]
                try:
                    out[i] = f.result()
                except Exception as exc:   # noqa: BLE001 - e.g. a worker that died
                    out[i] = {'index': i, 'outcome': 'crashed',
                              'error': f'{type(exc).__name__}: {exc}', 'perturbation': None,
                              'hard_violations': [], 'violations': [],
                              'peak_over_limit': None, 'final_pose_error': None,
                              'tracking': None}
                if progress:
                    progress(out[i])
        return [out[i] for i in indices]

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()


# ---------------------------------------------------------------------------- summary


def _stats(values) -> dict:
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {'median': None, 'p95': None, 'max': None}
    return {'median': float(np.median(v)), 'p95': float(np.percentile(v, 95)),
            'max': float(np.max(v))}


def summarise(trials: list[dict]) -> dict:
    """The ``summary`` of verify.json."""
    n = len(trials)
    count = {o: sum(t['outcome'] == o for t in trials) for o in OUTCOMES}
    ran = [t for t in trials if t['outcome'] != 'crashed']
    soft = {k: _stats(t['peak_over_limit'][k] for t in ran) for k in SOFT}
    trk = {k: _stats(t['tracking'][k] for t in ran)
           for k in ('cross_track_max_m', 'cross_track_rms_m', 'heading_max_rad',
                     'heading_rms_rad')}
    slip = [max(math.inf if t['peak_over_limit'][k] is None else t['peak_over_limit'][k]
                for k in ('slip_long', 'slip_lat')) for t in ran]
    ct = [t['tracking']['cross_track_max_m'] for t in ran]
    frac = (lambda k: k / n) if n else (lambda k: None)
    return {'trials': n, 'outcomes': count,
            'success_rate': frac(count['success']),
            'hard_violation_rate': frac(count['hard_violation']),
            'goal_missed_rate': frac(count['goal_missed']),
            'crashed': count['crashed'],
            'soft_peak_ratio': soft,
            'tracking_error': trk,
            # the acceptance figures of issue 13 item 4 (crashed trials count as failing)
            'targets': {
                'success_rate': frac(count['success']),
                'no_hard_violation_rate': frac(n - count['hard_violation'] - count['crashed']),
                'slip_peak_le_1.5_rate': frac(sum(s <= 1.5 for s in slip)),
                'cross_track_max_m': max((c for c in ct if c is not None), default=None)}}


def sweep(runner: Runner, seed: int, vc: VerifyConfig, progress=None) -> dict:
    """Axis by axis, the largest perturbation at which all ``vc.sweep_trials`` trials succeed.

    Each point runs trials 0 … sweep_trials−1 of ``seed`` with the axis value replacing the
    drawn one (the other perturbations as drawn); bisection with ``vc.sweep_steps`` steps
    between the nominal value and the far end (:data:`SWEEP_AXES`), assuming success is
    monotone along the axis.
    """
    idx = list(range(vc.sweep_trials))
    out = {'trials_per_point': vc.sweep_trials, 'steps': vc.sweep_steps, 'axes': {}}
    for name, unit, nominal, far, integer in SWEEP_AXES:
        tested = []

        def ok(value):
            recs = runner.map(seed, idx, {name: value}, progress)
            good = sum(r['outcome'] == 'success' for r in recs)
            tested.append({'value': value, 'successes': good, 'trials': len(recs)})
            return good == len(recs)

        if ok(far):
            bound, note = far, 'succeeds at the far end of the axis'
        elif not ok(nominal):
            bound, note = None, 'fails already at the nominal value'
        else:
            good, bad = nominal, far
            for _ in range(vc.sweep_steps):
                if integer and abs(bad - good) <= 1:
                    break
                mid = (good + bad) // 2 if integer else 0.5 * (good + bad)
                if ok(mid):
                    good = mid
                else:
                    bad = mid
            bound, note = good, f'first failing value tested {bad}'
        out['axes'][name] = {'unit': unit, 'nominal': nominal, 'range': [nominal, far],
                             'bound': bound, 'note': note, 'tested': tested}
    return out


def verify(scenario, plan_dir, *, scenario_arg: str | None = None, trials: int = 50,
           seed: int = 0, jobs: int | None = None, do_sweep: bool = False,
           vc: VerifyConfig | None = None, progress=None) -> dict:
    """Run the Monte-Carlo check; return the verify.json object (traces under ``_traces``).

    :param scenario_arg: what the workers load the scenario from (name or path; default the
        scenario's path or name)
    :raises KinoplanError: on bad input (one line)
    """
    if trials < 1:
        raise KinoplanError(f'--trials must be at least 1, got {trials}')
    if jobs is None:
        jobs = os.cpu_count() or 1
    if jobs < 1:
        raise KinoplanError(f'--jobs must be at least 1, got {jobs}')
    vc = vc or VerifyConfig()
    plan = load_plan(scenario, plan_dir)
    arg = scenario_arg or str(getattr(scenario, 'path', None) or scenario.name)
    runner = Runner(scenario, arg, plan_dir, plan, vc, min(jobs, trials))
    try:
        recs = runner.map(seed, list(range(trials)), None, progress)
        sw = sweep(runner, seed, vc, progress) if do_sweep else None
    finally:
        runner.close()
    traces = [r.pop('_trace', None) for r in recs]
    obj = {'scenario': scenario.name, 'plan_dir': str(plan_dir), 'seed': seed,
           'tracking_law': plan.law, 'perturbations': dataclasses.asdict(vc),
           'hard_violations': list(HARD), 'soft_exceedances': list(SOFT),
           'summary': summarise(recs), 'trials': recs}
    if sw is not None:
        obj['sweep'] = sw
    obj['_traces'] = traces
    return obj
