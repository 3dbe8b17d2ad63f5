"""The planner's own robustness check: plans driven in perturbed worlds (issue 13).

A trial draws one perturbed world (:func:`draw`, :func:`build_world`: physics step, friction
per region, mass and CG height, smooth terrain-height noise, start error) and drives the
plan in it with the tracking law that ships with the plan
(:func:`rover_kinoplan.planning.tracking.drive`), with actuator noise and feedback delay.
The outcome is ``success`` (goal within its tolerance, no hard violation), ``hard_violation``
(:data:`HARD`) or ``goal_missed``; the soft exceedances (:data:`SOFT`) are reported as peak
ratios.  ``rover-kinoplan verify`` runs these trials on a written plan
(:mod:`rover_kinoplan.replay.verify`); the planner runs a few of them on every plan it
finds when ``planner.robust_trials`` > 0 (:func:`check`), so that a mission can decide
whether to execute it (``result.json`` ``robustness``, ``~/plan_result``).  Trial ``i`` of
seed ``s`` is the same world in both.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.config.verify import VerifyConfig
from rover_kinoplan.planning.tracking import drive
from rover_kinoplan.results import goal_reached
from rover_kinoplan.types import Pose2D, wrap_angle

#: violations that make a trial fail however close it ends to the goal
HARD = ('collision', 'roll', 'pitch', 'contact_left', 'contact_right', 'off_map', 'numerical')
#: exceedances reported as peak ratios (a violation of these alone does not fail a trial)
SOFT = ('slip_long', 'slip_lat', 'yaw_rate')
OUTCOMES = ('success', 'hard_violation', 'goal_missed', 'crashed')


@dataclasses.dataclass(frozen=True)
class World:
    """What a plan was made for, as the trials need it (the fields of a scenario).

    :param terrain: the terrain planned on
    :param config: the :class:`~rover_kinoplan.config.KinoplanConfig` planned with
    :param start: start pose
    :param goal: goal pose
    """

    terrain: object
    config: object
    start: Pose2D
    goal: Pose2D


def peak_ratios(config, slip_peaks: dict, omega: np.ndarray) -> dict:
    """How close a run came to the slip and yaw-rate bounds: largest value / bound.

    A violation records the first value past a bound; this is the largest one.

    :param config: the :class:`~rover_kinoplan.config.KinoplanConfig` the run used
    :param slip_peaks: ``Rollout.slip_peaks`` (tick-mean slips are what the bounds judge)
    :param omega: yaw rates of the run [rad/s], one per control tick (a sample: the bound is
        checked per physics step)
    :return: ``{'slip_long', 'slip_lat', 'yaw_rate'}`` ratios (> 1: the bound was exceeded)
    """
    rv, ph = config.rover, config.physics
    # the yaw-rate bound as the constraint check applies it (kinematic bound plus tolerance)
    yaw_limit = rv.yaw_rate_max * (1.0 + ph.speed_tolerance / rv.v_max)
    yaw = float(np.max(np.abs(omega))) if len(omega) else 0.0
    return {'slip_long': slip_peaks.get('tick_mean_long', 0.0) / ph.slip_long_max,
            'slip_lat': slip_peaks.get('tick_mean_lat', 0.0) / ph.slip_lat_max,
            'yaw_rate': yaw / yaw_limit}


# ---------------------------------------------------------------------------- drawing


def draw(scenario, vc: VerifyConfig, seed: int, index: int, n_ticks: int,
         override: dict | None = None) -> dict:
    """The perturbation of trial ``index`` (everything but the noise fields, which are drawn
    again from the seed and index in :func:`build_world` and :func:`trial`).

    :param override: sweep values (``friction_scale``, ``mass_scale``, ``terrain_noise_sigma``,
        ``delay_ticks``) that replace the drawn ones
    :return: JSON-able dict
    """
    rng = np.random.default_rng([int(seed), int(index)])
    override = override or {}
    period = round(1.0 / vc.fine_fraction) if vc.fine_fraction > 0 else 0
    fine = period > 0 and index % period == period - 1
    friction = {}
    for label, cls in sorted(scenario.terrain.regions.classes.items()):
        fs, fk = rng.uniform(vc.friction_scale_lo, vc.friction_scale_hi, 2)
        z = rng.uniform(0.0, vc.friction_zero_max)
        if 'friction_scale' in override:
            fs = fk = float(override['friction_scale'])
            mu_s, mu_k = cls.mu_static * fs, cls.mu_kinetic * fk
        elif cls.mu_static == 0.0:
            mu_s = mu_k = z
        else:
            mu_s, mu_k = cls.mu_static * fs, cls.mu_kinetic * fk
        friction[str(label)] = {'mu_static': float(mu_s), 'mu_kinetic': float(min(mu_k, mu_s))}
    mass = float(rng.uniform(vc.mass_scale_lo, vc.mass_scale_hi))
    cg = float(rng.uniform(-vc.cg_height_offset, vc.cg_height_offset))
    sx, sy = rng.uniform(-vc.start_xy_error, vc.start_xy_error, 2)
    sth = rng.uniform(-vc.start_theta_error, vc.start_theta_error)
    return {'dt_factor': vc.fine_dt_factor if fine else vc.dt_factor,
            'friction': friction,
            'mass_scale': float(override.get('mass_scale', mass)),
            'cg_height_offset': cg,
            'terrain_noise_sigma': float(override.get('terrain_noise_sigma',
                                                      vc.terrain_noise_sigma)),
            'terrain_noise_corr': vc.terrain_noise_corr,
            'start_error': {'x': float(sx), 'y': float(sy), 'theta': float(sth)},
            'torque_noise': vc.torque_noise,
            'delay_ticks': int(override.get('delay_ticks', vc.delay_ticks)),
            'ticks': int(n_ticks)}


def noise_rng(seed: int, index: int, what: int) -> np.random.Generator:
    """The generator of trial ``index``'s noise field ``what`` (1 terrain heights, 2 torques)."""
    return np.random.default_rng([int(seed), int(index), what])


def height_noise(shape, resolution: float, sigma: float, corr: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Smooth height noise: white noise, Gaussian-filtered with σ_f = corr/resolution cells,
    scaled to standard deviation ``sigma`` [m]."""
    from scipy.ndimage import gaussian_filter
    f = gaussian_filter(rng.standard_normal(shape), corr / resolution, mode='reflect')
    sd = float(f.std())
    return f * (sigma / sd) if sd > 0 else f * 0.0


def build_world(scenario, pert: dict, seed: int, index: int):
    """Model at the plan's step, model at the trial's step, packed terrain of one trial."""
    cfg = scenario.config
    rv = cfg.rover
    m = pert['mass_scale']
    rover = dataclasses.replace(rv, body_mass=rv.body_mass * m, axle_mass=rv.axle_mass * m,
                                body_clearance=rv.body_clearance + pert['cg_height_offset'])
    plan_ph = cfg.physics
    run_ph = dataclasses.replace(plan_ph, dt=plan_ph.dt * pert['dt_factor'])
    run_ph.validate()
    plan_model = physics.build_model(rover, plan_ph)
    run_model = plan_model if pert['dt_factor'] == 1.0 else physics.build_model(rover, run_ph)
    ter = scenario.terrain
    if pert['terrain_noise_sigma'] > 0.0:
        g, reg = ter.grid, ter.regions
        elev = np.asarray(g.elevation, dtype=float) + height_noise(
            g.elevation.shape, g.resolution, pert['terrain_noise_sigma'],
            pert['terrain_noise_corr'], noise_rng(seed, index, 1))
        from rover_kinoplan.terrain import build_terrain
        classes = {k: v for k, v in reg.classes.items() if k != 0}
        # the traversability mask of the scenario (private: the terrain keeps no other copy)
        ter = build_terrain(elev, g.resolution, g.origin, labels=reg.labels, classes=classes,
                            default=reg.classes[0], obstacles=ter.obstacles,
                            traversability=ter._blocked, config=ter.config)
    packed = physics.pack_terrain(ter, rover.wheel_radius)
    # friction per region class, on a copy of the surface table (the packed terrain of the
    # scenario is shared)
    from rover_kinoplan.physics.layout import SF_MU_K, SF_MU_S
    surf = packed.arrays.surf.copy()
    labels = ter.regions.labels.reshape(-1)
    for label, mu in pert['friction'].items():
        sel = labels == int(label)
        surf[sel, SF_MU_S] = mu['mu_static']
        surf[sel, SF_MU_K] = mu['mu_kinetic']
    packed = physics.PackedTerrain(packed.arrays._replace(surf=surf), ter)
    return plan_model, run_model, packed


# ---------------------------------------------------------------------------- one trial


def trial(scenario, traj: np.ndarray, law_vector, vc: VerifyConfig, seed: int, index: int,
          override: dict | None = None) -> dict:
    """Drive ``traj`` with the tracking law in the perturbed world of trial ``index``.

    :param scenario: what was planned: ``terrain``, ``config``, ``start``, ``goal`` (a
        :class:`~rover_kinoplan.scenario.Scenario` or a :class:`World`)
    :param traj: the plan's trajectory rows (n, 15)
    :param law_vector: the tracking law's parameters
        (:func:`rover_kinoplan.config.tracking.law_vector`)
    :param vc: the perturbation distributions
    :param seed: the draw's seed; trial ``index`` draws from ``(seed, index)`` only
    :param override: sweep values replacing drawn ones (see :func:`draw`)
    :return: the trial record of ``verify.json`` (plus ``_trace``, every 10th driven row,
        for figures)
    """
    pert = draw(scenario, vc, seed, index, len(traj) - 1, override)
    plan_model, run_model, packed = build_world(scenario, pert, seed, index)
    st, se = scenario.start, pert['start_error']
    state = physics.init(plan_model, packed, Pose2D(st.x + se['x'], st.y + se['y'],
                                                    st.theta + se['theta']))
    state = physics.rebase(state, run_model)
    nw = 2 * plan_model.rover.n_axles
    noise = None
    if pert['torque_noise'] > 0.0:
        noise = noise_rng(seed, index, 2).normal(1.0, pert['torque_noise'],
                                                  (len(traj) - 1, nw))
    log, found, slip_peaks = drive(run_model, packed, state, traj, law_vector,
                                   noise=noise, delay=pert['delay_ticks'])
    cfg = scenario.config
    pc = cfg.planner
    x, y, _, yaw, _, _ = state.pose()
    final = Pose2D(x, y, yaw)
    finite = all(math.isfinite(v) for v in (x, y, yaw))
    reached = finite and goal_reached(final, scenario.goal, pc.goal_tolerance_xy,
                                      pc.goal_tolerance_theta)
    hard = sorted((v for v in found.values() if v.name in HARD), key=lambda v: v.t)
    outcome = 'hard_violation' if hard else ('success' if reached else 'goal_missed')
    ratios = peak_ratios(cfg, slip_peaks, log[:, 8])
    with np.errstate(invalid='ignore'):
        dx, dy = log[:, 1] - traj[:, 1], log[:, 2] - traj[:, 2]
        ct = -np.sin(traj[:, 4]) * dx + np.cos(traj[:, 4]) * dy
        he = (log[:, 4] - traj[:, 4] + np.pi) % (2 * np.pi) - np.pi
    rec = {'index': int(index), 'perturbation': pert, 'outcome': outcome,
           'hard_violations': [v.as_dict() for v in hard],
           'violations': sorted((v.as_dict() for v in found.values()), key=lambda v: v['t']),
           'peak_over_limit': {k: ratios[k] for k in SOFT},
           'final_pose_error': {'xy': final.distance(scenario.goal) if finite else None,
                                'theta': abs(wrap_angle(yaw - scenario.goal.theta))
                                if finite else None},
           'tracking': {'cross_track_max_m': float(np.max(np.abs(ct))),
                        'cross_track_rms_m': float(np.sqrt(np.mean(ct ** 2))),
                        'heading_max_rad': float(np.max(np.abs(he))),
                        'heading_rms_rad': float(np.sqrt(np.mean(he ** 2)))},
           # for the figure only (not written): every 10th row
           '_trace': {'t': log[::10, 0], 'x': log[::10, 1], 'y': log[::10, 2],
                      'cross_track': ct[::10]}}
    return json_safe(rec)


def json_safe(obj):
    """Non-finite floats become None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: (v if k == '_trace' else json_safe(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj




def crashed(index: int, exc: BaseException) -> dict:
    """The record of a trial that raised: counted as ``crashed``, never dropped."""
    return {'index': int(index), 'outcome': 'crashed', 'error': f'{type(exc).__name__}: {exc}',
            'perturbation': None, 'hard_violations': [], 'violations': [],
            'peak_over_limit': None, 'final_pose_error': None, 'tracking': None}


# ---------------------------------------------------------------------------- the planner's check

#: the planner's check draws its worlds from this seed, not from ``verify``'s default 0: the
#: worlds a plan was judged by inside the planner are not the ones ``verify`` measures it with
CHECK_SEED = 1_000_003


def check(world: World, traj: np.ndarray, law_vector, trials: int, *, threads: int = 1,
          seed: int = CHECK_SEED, vc: VerifyConfig | None = None,
          should_stop=None) -> dict:
    """The planner's own robustness check of one plan: ``trials`` perturbed-world trials.

    The trials are those of ``rover-kinoplan verify --seed SEED`` (same draws, same law), run
    on ``threads`` threads (the driving kernel releases the GIL).  A trial that raises counts
    as ``crashed``.

    :param world: what was planned (terrain, config, start, goal)
    :param traj: the plan's trajectory rows (n, 15)
    :param law_vector: the tracking law's parameters
    :param trials: number of trials, ≥ 1
    :param threads: worker threads, ≥ 1
    :param seed: seed of the draws
    :param vc: perturbation distributions (default: ``verify``'s defaults)
    :param should_stop: polled before each trial starts; once it returns a reason, the
        trials not yet started are skipped (``trials_run`` says how many ran)
    :return: ``{'trials', 'trials_run', 'seed', 'success', 'hard_violation', 'goal_missed',
        'crashed', 'success_rate' [-], 'hard_violation_rate' [-], 'slip_peak_ratio_max' [-]
        (largest slip peak ÷ bound of any trial), 'cross_track_max_m' [m]}``; the rates are
        over the trials that ran (None when none ran)
    """
    vc = vc or VerifyConfig()
    traj = np.ascontiguousarray(traj, dtype=np.float64)

    def one(index: int) -> dict | None:
        if should_stop is not None and should_stop():
            return None
        try:
            return trial(world, traj, law_vector, vc, seed, index)
        except Exception as exc:     # noqa: BLE001 - a crashed trial is a result
            return crashed(index, exc)

    with cf.ThreadPoolExecutor(max(1, int(threads))) as pool:
        recs = [r for r in pool.map(one, range(int(trials))) if r is not None]
    count = {o: sum(r['outcome'] == o for r in recs) for o in OUTCOMES}
    ran = [r for r in recs if r['outcome'] != 'crashed']
    slip = [v for r in ran for k, v in r['peak_over_limit'].items()
            if k != 'yaw_rate' and v is not None]
    ct = [r['tracking']['cross_track_max_m'] for r in ran
          if r['tracking']['cross_track_max_m'] is not None]
    n = len(recs)
    return {'trials': int(trials), 'trials_run': n, 'seed': int(seed), **count,
            'success_rate': count['success'] / n if n else None,
            'hard_violation_rate': count['hard_violation'] / n if n else None,
            'slip_peak_ratio_max': float(max(slip)) if slip else None,
            'cross_track_max_m': float(max(ct)) if ct else None}
