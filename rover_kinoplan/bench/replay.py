"""``rover-kinoplan bench replay``: how far open-loop torque replays drift apart.

``replay`` re-simulates a plan's torques open-loop (docs/DESIGN.md §6). This benchmark measures how
sensitive such a replay is, so that a failed ``replay --dt-scale 0.5`` can be told apart from a
wrong plan. Per built-in scenario it plans once with the default parameters, then compares
open-loop rollouts of the plan's torques (rover body position, per control tick):

- ``dt_half_gap_m``: the run at δt against the run at δt/2 (each settled at its own step, as
  ``replay --dt-scale`` does);
- ``dt_quarter_gap_m``: δt/2 against δt/4, which is how far the δt/2 run itself is from
  converged;
- ``perturbed_gap_m``: two runs at δt whose settled starts differ only by ``PERTURBATION_M``
  along x (every rigid body shifted). This is the sensitivity of the discretised open-loop
  dynamics at δt.

How these change as the step shrinks: ``t_1cm_perturbed_dt_x0.25_s`` and
``t_1cm_perturbed_dt_x0.125_s`` are the 1 µm sensitivity at δt/4 and δt/8, and
``t_1cm_dt_eighth_s`` is δt/4 against δt/8 (if the discretisation caused the drift, these
times grow as the step shrinks).  ``windows_dt_x0.5`` is ``replay --dt-scale 0.5 --window
1`` (:mod:`rover_kinoplan.replay.windowed`): every 1 s window re-simulated at δt/2 from the
δt state at its start, with the start times of the windows that violate a constraint, the
largest slip and yaw rate over their bounds at δt/2 and at δt, and the largest drift within
one window.

Each gap is reported at the times in ``CHECKPOINTS_S`` that the trajectory reaches, plus its
end. ``t_1cm_*`` is the first time a gap reaches 1 cm (None if never). ``goal_reached`` /
``final_error_m`` are those of the replays at δt and δt/2 (``peak_over_limit_dt_x1``: how
close the δt replay comes to the slip and yaw-rate bounds), and ``closed_loop_dt_x0.5`` those of
``replay --dt-scale 0.5 --closed-loop`` (:mod:`rover_kinoplan.replay.closed_loop`) with the
violated constraints and the largest slip and yaw rate over their bounds
(:func:`rover_kinoplan.replay.metrics.peak_ratios`). The runs are deterministic, so
``--runs`` is ignored.
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan.physics import layout as L

#: displacement of the settled start for the sensitivity run [m]
PERTURBATION_M = 1e-6
#: times at which the gaps are reported [s]
CHECKPOINTS_S = (2.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0)
#: window of the windowed replay [s]
WINDOW_S = 1.0
#: gap size whose first crossing is reported [m]
THRESHOLD_M = 0.01
DEFAULT_CASES = ('fig5_slippery', 'fig6_large_slippery', 'fig7_obstacles', 'narrow_passage',
                 'sand_crossing', 'side_slope')


def open_loop_log(scenario, traj: np.ndarray, dt_scale: float = 1.0,
                  shift_x: float = 0.0) -> np.ndarray:
    """Trajectory rows of the plan's torques replayed open-loop from the settled start.

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15); the torques of rows 0..n−2 are applied
    :param dt_scale: physics step multiplier (the control tick is unchanged)
    :param shift_x: displacement of every rigid body of the settled start along x [m]
    :return: rows (n, 15), one per control tick (state at its start), then the final state
    """
    from rover_kinoplan import physics
    from rover_kinoplan.replay import settled_start
    model, packed, state = settled_start(scenario, dt_scale)
    if shift_x:
        for b in range(1 + int(model.P[L.P_N_AXLES])):
            state.xs[L.S_BODY + L.RB * b + L.RB_P] += shift_x
    torques = np.ascontiguousarray(traj[:-1, 9:9 + model.n_wheels])
    return physics.rollout(model, packed, state, torques, check=False).log


def xy_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Horizontal distance between the body positions of two logs, row by row [m], (n,)."""
    n = min(len(a), len(b))
    return np.hypot(a[:n, 1] - b[:n, 1], a[:n, 2] - b[:n, 2])


def first_time_over(gap: np.ndarray, tick: float, threshold: float) -> float | None:
    """Time [s] of the first row whose gap reaches ``threshold`` [m]; None if none does."""
    idx = np.flatnonzero(gap >= threshold)
    return round(float(idx[0] * tick), 6) if len(idx) else None


def at_checkpoints(gap: np.ndarray, tick: float) -> dict:
    """``{time: gap}`` at the checkpoints the log reaches, plus its last row [s → m]."""
    out = {}
    for t in CHECKPOINTS_S:
        i = int(round(t / tick))
        if i < len(gap) - 1:
            out[f'{t:g}'] = float(gap[i])
    out[f'{(len(gap) - 1) * tick:.1f}'] = float(gap[-1])
    return out


def sensitivity(scenario, traj: np.ndarray) -> dict:
    """The gaps of the module docstring for one planned trajectory.

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15)
    :return: dict with the ``*_gap_m`` maps and the ``t_1cm_*`` times
    """
    tick = scenario.config.physics.control_dt
    full = open_loop_log(scenario, traj, 1.0)
    half = open_loop_log(scenario, traj, 0.5)
    quarter = open_loop_log(scenario, traj, 0.25)
    shifted = open_loop_log(scenario, traj, 1.0, shift_x=PERTURBATION_M)
    gaps = {'dt_half': xy_gap(full, half), 'dt_quarter': xy_gap(half, quarter),
            'perturbed': xy_gap(full, shifted)}
    row = {f'{k}_gap_m': at_checkpoints(g, tick) for k, g in gaps.items()}
    row.update({f't_1cm_{k}_s': first_time_over(g, tick, THRESHOLD_M) for k, g in gaps.items()})
    # the same sensitivity at finer steps, and the two finest steps against each other
    eighth = open_loop_log(scenario, traj, 0.125)
    row['t_1cm_dt_eighth_s'] = first_time_over(xy_gap(quarter, eighth), tick, THRESHOLD_M)
    for k, base in ((0.25, quarter), (0.125, eighth)):
        moved = open_loop_log(scenario, traj, k, shift_x=PERTURBATION_M)
        row[f't_1cm_perturbed_dt_x{k:g}_s'] = first_time_over(xy_gap(base, moved), tick,
                                                              THRESHOLD_M)
    return row


def run(runs: int | None = None, cases=None, log=print):
    """Yield one result dict per scenario (see the module docstring).

    :param runs: ignored (the runs are deterministic)
    :param cases: scenario names (default: the six built-ins)
    :param log: progress sink
    :return: generator of dicts
    """
    from rover_kinoplan.planning import Budget, Planner
    from rover_kinoplan.replay import replay
    from rover_kinoplan.scenario import load_scenario
    for name in (cases or DEFAULT_CASES):
        sc = load_scenario(name)
        res = Planner(sc.terrain, sc.config).plan(sc.start, sc.goal,
                                                  Budget.from_config(sc.config.planner))
        log(f'bench replay {name}: {res.status.name} in {res.stats.planning_time_s:.1f} s')
        row = {'bench': 'replay', 'scenario': name, 'plan_status': res.status.name}
        if res.status.name != 'SUCCESS':
            yield row
            continue
        traj = res.trajectory
        row['trajectory_duration_s'] = float(traj[-1, 0] - traj[0, 0])
        for k in (1.0, 0.5):
            r = replay(sc, traj, dt_scale=k)
            row[f'goal_reached_dt_x{k:g}'] = bool(r['goal_reached'])
            row[f'final_error_m_dt_x{k:g}'] = float(r['final_pose_error']['xy'])
            if k == 1.0:
                row['peak_over_limit_dt_x1'] = r['peak_over_limit']
        # the same trajectory driven by the tracking controller (replay --closed-loop)
        r = replay(sc, traj, dt_scale=0.5, closed_loop=True)
        row['closed_loop_dt_x0.5'] = {
            'goal_reached': bool(r['goal_reached']),
            'final_error_m': float(r['final_pose_error']['xy']),
            'violations': [v['name'] for v in r['violations']],
            'peak_over_limit': r['peak_over_limit']}
        # each 1 s window at δt/2 from the δt state at its start (replay --window 1)
        win = replay(sc, traj, dt_scale=0.5, window_s=WINDOW_S)
        row['windows_dt_x0.5'] = {**win['windows'],
                                  'violations': [v['name'] for v in win['violations']]}
        row.update(sensitivity(sc, traj))
        log(f'bench replay {name}: 1 cm gap after {row["t_1cm_perturbed_s"]} s '
            f'(1 µm start shift), {row["t_1cm_dt_half_s"]} s (δt vs δt/2); '
            f't_f {row["trajectory_duration_s"]:.1f} s')
        yield row
