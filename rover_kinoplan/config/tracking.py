"""The tracking law that ships with a plan (docs/DESIGN.md §5 "Executing a plan").

A plan's torques are the feed-forward; this law closes the loop on the errors against the
planned trajectory. :func:`tracking_law` names the law and lists every parameter with its
unit, as written into ``result.json`` (``tracking_law``); ``rover-kinoplan verify`` drives a
plan with the parameters read back from there (:func:`law_vector`), so a plan is checked with
the law it shipped with. The compiled law is
:func:`rover_kinoplan.planning.tracking.drive_kernel`.
"""

from __future__ import annotations

from rover_kinoplan.errors import KinoplanError

#: name and version of the law; a change of its equations gets a new name
TRACKING_LAW_NAME = 'kanayama_pi_v4'
#: the law before, still read from older plans' result.json: the same parameters but
#: ``traction_limit``; it left every wheel the torque the plan and the loops gave it, so a
#: lightly loaded wheel of a skid-steered turn broke away whenever the terrain took some of its
#: load (measured in 50 verify trials: median peak tick-mean slip 2.8-4.4x its bound on the six
#: built-ins, 1.7-3.4x with the limit; BENCHMARKS.md "Tracking law v4")
TRACKING_LAW_V3 = 'kanayama_pi_v3'
#: the law before v3, still read from older plans' result.json: the same parameters, but its
#: traction control shared the yaw-rate correction out over the gripping wheels as a whole, so
#: with wheels of one side cut off it no longer summed to zero and became thrust (measured: a
#: perturbed narrow_passage trial drove forwards at 0.8 m/s against a reference of −0.43 m/s,
#: 3.5 m off the plan; BENCHMARKS.md "Tracking law v3")
TRACKING_LAW_V2 = 'kanayama_pi_v2'
#: the earlier law, still read from older plans' result.json (it differs only in the anti-spin
#: term: a torque added against the slip, gain ``anti_spin_gain``, instead of easing)
TRACKING_LAW_V1 = 'kanayama_pi_v1'
#: where the equations are written down
TRACKING_LAW_EQUATIONS = 'docs/DESIGN.md §5 "Executing a plan"'

#: tick-mean slip, as a fraction of physics.slip_long_max, above which a wheel's torque is
#: eased (anti-spin) [-]
ANTI_SPIN_FRACTION = 0.9
#: slip span over which an eased wheel's torque falls from full to zero, as a fraction of
#: physics.slip_long_max [-] (``kanayama_pi_v2``: zero torque from 1.8 × the bound on)
ANTI_SPIN_WIDTH_FRACTION = 0.9
#: torque added against the slip per m/s of tick-mean slip [N·m·s/m] (``kanayama_pi_v1``
#: only: on a wheel without grip that loop gain is 3.3 per tick, R·T/I_y × 100, and with one
#: tick of delay it rings between ±u_max; BENCHMARKS.md "Tracking law v2")
ANTI_SPIN_GAIN = 100.0
#: share of an airborne wheel's spin-rate mismatch with the ground speed that its torque
#: removes per control tick [-]. Why: off the ground a wheel has no slip to ease (its tick-mean
#: slip is 0) and the feed-forward spins it freely; it then lands spinning (measured on
#: side_slope's lifted rear wheels: 7 m/s of slip at touchdown, 47x the bound). The rate loop
#: of a free wheel is an integrator, stable with one tick of delay for a gain below 1
AIRBORNE_RATE_GAIN = 0.3
#: a wheel slipping past this fraction of physics.slip_long_max gets no share of the
#: feedback torque (traction control) [-]
TRACTION_CUTOFF_FRACTION = 0.5
#: the integral torques are bounded by this fraction of rover.u_max (anti wind-up) [-]
INTEGRAL_TORQUE_FRACTION = 0.5
#: the law's form, the last entry of the compiled law's vector: 3 is v3 with the traction
#: limit (v4), 2 eases a spinning wheel's torque toward zero and shares the yaw-rate correction
#: out within each of its two sign groups (v3), 1 eases but shares it out over all gripping
#: wheels together (v2), 0 adds a torque against the slip (v1)
FORM_TRACTION, FORM_SPLIT, FORM_EASE, FORM_ADD = 3.0, 2.0, 1.0, 0.0

#: the law's parameters in the order of the compiled law's parameter vector:
#: (name, unit, meaning)
LAW_PARAMETERS = (
    ('track_gain_x', '1/s', 'k_x: speed correction per metre of along-track error '
     '(planner.track_gain_x)'),
    ('track_gain_y', '1/m^2', 'k_y: yaw-rate correction per metre of cross-track error and '
     'm/s of reference speed (planner.track_gain_y)'),
    ('track_gain_theta', '1/s', 'k_theta: yaw-rate correction per unit sine of heading error '
     '(planner.track_gain_theta)'),
    ('speed_gain', 'N*m*s/m', 'K_v: proportional gain of the speed loop (planner.speed_gain)'),
    ('speed_gain_i', 'N*m/m', 'K_vi: integral gain of the speed loop (planner.speed_gain_i)'),
    ('yaw_gain', 'N*m*s/rad', 'K_w: proportional gain of the yaw-rate loop (planner.yaw_gain)'),
    ('yaw_gain_i', 'N*m/rad', 'K_wi: integral gain of the yaw-rate loop (planner.yaw_gain_i)'),
    ('integral_leak_time', 's', 'tau: leak time constant of both integrals, 0 = no leak '
     '(planner.integral_leak_time)'),
    ('integral_torque_max', 'N*m', 'I_max: bound on each integral torque '
     f'({INTEGRAL_TORQUE_FRACTION:g} x rover.u_max)'),
    ('traction_cutoff_slip', 'm/s', 's_c: a wheel whose slip exceeds this gets no feedback '
     f'share ({TRACTION_CUTOFF_FRACTION:g} x physics.slip_long_max)'),
    ('anti_spin_slip', 'm/s', 's_a: tick-mean slip above which a wheel is eased '
     f'({ANTI_SPIN_FRACTION:g} x physics.slip_long_max)'),
    ('anti_spin_width', 'm/s', 'w_a: slip span over which the eased torque falls to zero '
     f'({ANTI_SPIN_WIDTH_FRACTION:g} x physics.slip_long_max)'),
    ('torque_max', 'N*m', 'u_max: saturation of every wheel torque (rover.u_max)'),
    ('control_dt', 's', 'T: control tick, the feed-forward is held for one tick '
     '(physics.control_dt)'),
    ('airborne_rate_gain', '-', 'g_a: share of an airborne wheel\'s rate mismatch with the '
     'ground speed removed per tick (its torque is then g_a I_y (v_w - R w_w) / (R T))'),
    ('traction_limit', '-', 'kappa: share of a wheel\'s static grip mu_s N R its torque may '
     'use; the excess goes to same-side wheels of the same torque sign below their share; '
     '0 = no limit (planner.track_traction_limit)'),
)

#: the parameters of ``kanayama_pi_v3`` and ``kanayama_pi_v2`` (older plans): those of v4
#: without ``traction_limit``
LAW_PARAMETERS_V3 = tuple(p for p in LAW_PARAMETERS if p[0] != 'traction_limit')


#: the parameters of ``kanayama_pi_v1`` (older plans): those of v2 with ``anti_spin_gain`` in
#: the place of ``anti_spin_width``, and no airborne-wheel term
LAW_PARAMETERS_V1 = tuple(
    ('anti_spin_gain', 'N*m*s/m', 'K_a: torque added against the slip per m/s of tick-mean '
     'slip') if name == 'anti_spin_width' else (name, unit, meaning)
    for name, unit, meaning in LAW_PARAMETERS_V3 if name != 'airborne_rate_gain')


def tracking_law(config) -> dict:
    """The ``tracking_law`` object of ``result.json`` for a configuration.

    :param config: the :class:`~rover_kinoplan.config.KinoplanConfig` the plan was made with
    :return: ``{'name', 'equations', 'gains': {name: {'value', 'unit'}}}``
    """
    rv, ph, pc = config.rover, config.physics, config.planner
    values = {
        'track_gain_x': pc.track_gain_x, 'track_gain_y': pc.track_gain_y,
        'track_gain_theta': pc.track_gain_theta,
        'speed_gain': pc.speed_gain, 'speed_gain_i': pc.speed_gain_i,
        'yaw_gain': pc.yaw_gain, 'yaw_gain_i': pc.yaw_gain_i,
        'integral_leak_time': pc.integral_leak_time,
        'integral_torque_max': INTEGRAL_TORQUE_FRACTION * rv.u_max,
        'traction_cutoff_slip': TRACTION_CUTOFF_FRACTION * ph.slip_long_max,
        'anti_spin_slip': ANTI_SPIN_FRACTION * ph.slip_long_max,
        'anti_spin_width': ANTI_SPIN_WIDTH_FRACTION * ph.slip_long_max,
        'torque_max': rv.u_max,
        'control_dt': ph.control_dt,
        'airborne_rate_gain': AIRBORNE_RATE_GAIN,
        'traction_limit': pc.track_traction_limit,
    }
    return {'name': TRACKING_LAW_NAME, 'equations': TRACKING_LAW_EQUATIONS,
            'gains': {name: {'value': float(values[name]), 'unit': unit}
                      for name, unit, _ in LAW_PARAMETERS}}


def law_vector(law: dict) -> list[float]:
    """The compiled law's parameter vector from a ``tracking_law`` object.

    :param law: as :func:`tracking_law` returns it (or read back from ``result.json``; a plan
        of the earlier ``kanayama_pi_v1`` is read with its own parameters)
    :return: the values in :data:`LAW_PARAMETERS` order, then the form (:data:`FORM_TRACTION`);
        for a plan of ``kanayama_pi_v3`` or ``v2`` those of :data:`LAW_PARAMETERS_V3`,
        ``traction_limit`` 0 and :data:`FORM_SPLIT` (v3) or :data:`FORM_EASE` (v2);
        for v1 those of ``LAW_PARAMETERS_V1`` (its gain in the ``anti_spin_width`` slot),
        ``airborne_rate_gain`` 0 (v1 has no such term), ``traction_limit`` 0 and
        :data:`FORM_ADD`
    :raises KinoplanError: on another law name or a missing or non-numeric parameter
    """
    name = law.get('name') if isinstance(law, dict) else law
    # per law: its parameters, then what follows them in the vector (v1 has no airborne term)
    known = {TRACKING_LAW_NAME: (LAW_PARAMETERS, [FORM_TRACTION]),
             TRACKING_LAW_V3: (LAW_PARAMETERS_V3, [0.0, FORM_SPLIT]),
             TRACKING_LAW_V2: (LAW_PARAMETERS_V3, [0.0, FORM_EASE]),
             TRACKING_LAW_V1: (LAW_PARAMETERS_V1, [0.0, 0.0, FORM_ADD])}
    if not isinstance(law, dict) or name not in known:
        raise KinoplanError(f'tracking_law: unknown law {name!r} (this version runs '
                            f'{TRACKING_LAW_NAME!r} and reads {TRACKING_LAW_V3!r}, '
                            f'{TRACKING_LAW_V2!r} and {TRACKING_LAW_V1!r})')
    params, tail = known[name]
    gains = law.get('gains')
    out = []
    for pname, unit, _ in params:
        g = gains.get(pname) if isinstance(gains, dict) else None
        v = g.get('value') if isinstance(g, dict) else None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v < 0:
            raise KinoplanError(f'tracking_law.gains.{pname}: expected a non-negative number '
                                f'[{unit}], got {v!r}')
        out.append(float(v))
    return out + tail
