"""Windowed replay: a plan's torques re-simulated at another physics step, one window at a time.

An open-loop replay of a whole trajectory at ``dt × K`` drifts far from the one at ``dt``
because the open-loop dynamics amplify any small difference (``rover-kinoplan bench replay``).
That drift says little about whether the plan's torques are physically sound at the finer
step.  The windowed replay separates the two: the replay at ``dt`` runs as usual, and every
window of ``window_s`` seconds is also re-simulated at ``dt × K`` starting from the ``dt``
state at the window's start (:func:`rover_kinoplan.physics.rebase`).  A window then fails only
through what happens inside it: a constraint violated at the finer step.  How far the two
steps part within each window is reported as well.

This is an extension of docs/DESIGN.md §6 (``replay --window S``).
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan import physics
from rover_kinoplan.errors import KinoplanError
from rover_kinoplan.replay.metrics import peak_ratios
from rover_kinoplan.replay.start import replay_model, settled_start


def window_ticks(window_s: float, control_dt: float) -> int:
    """Control ticks of one window.

    :param window_s: window length [s], at least one control tick
    :param control_dt: control tick [s]
    :return: whole ticks (the window rounded to the nearest tick)
    :raises KinoplanError: on a non-finite window or one shorter than a tick
    """
    if not (math.isfinite(window_s) and window_s >= control_dt * (1.0 - 1e-9)):
        raise KinoplanError(f'--window must be at least one control tick ({control_dt:g} s), '
                            f'got {window_s!r}')
    return max(1, int(round(window_s / control_dt)))


def replay_windows(scenario, traj: np.ndarray, *, dt_scale: float, window_s: float) -> dict:
    """Replay at ``dt`` and re-simulate each window at ``dt × dt_scale`` from its ``dt`` state.

    :param scenario: the scenario the trajectory was planned in
    :param traj: trajectory rows (n, 15); the torques of rows 0..n−2 are applied
    :param dt_scale: physics step multiplier K of the windows
    :param window_s: window length [s]
    :return: ``{'state'``: the ``dt × K`` state at the end of the last window,
        ``'violations'``: first violation per constraint over all windows at ``dt × K``
        (``Violation`` by name), ``'reference_violations'``: the same for the replay at
        ``dt``, ``'windows'``: summary dict (``window_s``, ``count``, ``violating``: start
        times [s] of the windows with a violation, ``peak_over_limit`` and
        ``reference_peak_over_limit``: largest slip and yaw rate over their bounds at
        ``dt × K`` and at ``dt`` (:func:`~rover_kinoplan.replay.metrics.peak_ratios`),
        ``worst_drift_m``: largest end-of-window distance between the two runs [m]),
        ``'slip_peaks'``: largest slip velocities of the ``dt × K`` windows [m/s],
        ``'omega'``: their yaw rates, one per control tick [rad/s]}
    :raises KinoplanError: on a bad ``dt_scale`` or ``window_s``
    """
    ref_model, packed, ref = settled_start(scenario, 1.0)
    fine_model = replay_model(scenario, dt_scale)
    ticks = window_ticks(window_s, scenario.config.physics.control_dt)
    torques = np.ascontiguousarray(traj[:-1, 9:9 + ref_model.n_wheels])
    found: dict = {}
    ref_found: dict = {}
    violating = []
    worst_drift = 0.0
    peaks: dict = {}
    ref_peaks: dict = {}
    omega, ref_omega = [], []
    fine = physics.rebase(ref, fine_model)      # the answer when there is no torque row
    for k0 in range(0, len(torques), ticks):
        u = np.ascontiguousarray(torques[k0:k0 + ticks])
        t0 = ref.t
        fine = physics.rebase(ref, fine_model)
        ro_ref = physics.rollout(ref_model, packed, ref, u, check=True, stop=False)
        ro = physics.rollout(fine_model, packed, fine, u, check=True, stop=False)
        for name, v in ro_ref.violations.items():
            ref_found.setdefault(name, v)
        if ro.violations:
            violating.append(round(t0, 6))
            for name, v in ro.violations.items():
                found.setdefault(name, v)
        for into, out in ((peaks, ro), (ref_peaks, ro_ref)):
            for key, val in out.slip_peaks.items():
                into[key] = max(into.get(key, 0.0), val)
        # the log's last row is the window's end state, which the next window starts from
        omega.append(ro.log[:-1, 8])
        ref_omega.append(ro_ref.log[:-1, 8])
        a, b = ref.position, fine.position
        worst_drift = max(worst_drift, math.hypot(a[0] - b[0], a[1] - b[1]))
    omega = np.concatenate(omega + [np.array([fine.omega])])
    ref_omega = np.concatenate(ref_omega + [np.array([ref.omega])])
    cfg = scenario.config
    summary = {'window_s': ticks * cfg.physics.control_dt,
               'count': -(-len(torques) // ticks), 'violating': violating,
               'peak_over_limit': peak_ratios(cfg, peaks, omega),
               'reference_peak_over_limit': peak_ratios(cfg, ref_peaks, ref_omega),
               'worst_drift_m': worst_drift}
    return {'state': fine, 'violations': found, 'reference_violations': ref_found,
            'windows': summary, 'slip_peaks': peaks, 'omega': omega}
