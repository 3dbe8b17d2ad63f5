"""An independent MuJoCo reference ("twin") of the rover, for cross-checks and the bench.

The twin is a *different* simulator of the same vehicle: MuJoCo's rigid-body dynamics with
its own soft-constraint contact, on an analytic plane. It answers "what would a textbook
rigid rover do?" for simple cases (straight drive, climb, braked slide) where our physics
must agree with it. It is a test/bench-only dependency: ``mujoco`` is imported inside the
functions, so the package imports without it, and :func:`build_twin` raises a
:class:`~rover_kinoplan.errors.KinoplanError` when it is missing.

Model (every number derived from ``RoverConfig`` / ``PhysicsConfig`` as
:func:`rover_kinoplan.physics.build_model` derives it, nothing hard-coded but the twin's own
modelling choices listed below):

- **main body** ``chassis``: a free joint; its frame origin is C_A, the centre of the body box
  (``body_length`` × ``body_width`` × ``body_height``), as in our model. The axles are *rigid*
  in the twin (no pivot springs, no roll/pitch/yaw joints, no front-axle steering), so their
  mass is folded into this body: mass = ``body_mass`` + n_a·``axle_mass`` − 2·n_a·m_w, with
  the inertial frame at the centre of mass of {box (``body_mass``, solid-box inertia) + n_a
  axles (``axle_mass`` at body-frame (x_a, 0, axle_z) with our axle inertia I_xx = I_zz =
  m_a (d²/4 + R²/4), I_yy = m_a R²/4)} minus the 2·n_a wheels (point masses m_w at the wheel
  centres and their own inertia about x and z, I_y/2 each). Total mass and centre of mass
  (so its height) equal ours exactly, and so does the rigid inertia about x and z; about y the
  twin has 2·n_a·I_y more (the wheels' spin inertia, a separate degree of freedom in ours);
- **wheels**: 2·n_a bodies ``wheel_<fl|fr|ml|mr|rl|rr>`` (a = 0 front; left = +y) at
  body-frame (x_a, ±track/2, axle_z), x_a = ((n_a − 1)/2 − a)·axle_spacing, axle_z =
  −(body_clearance + body_height/2); each a cylinder geom (radius R, length ``wheel_width``,
  axis y) on a hinge about y, mass :data:`WHEEL_MASS` = 0.1 kg (part of the total above),
  inertia diag(I_y/2, I_y, I_y/2) in the hinge frame, so the hinge-axis inertia is exactly
  ``wheel_inertia`` (a thin disc: the smallest cross inertia MuJoCo's triangle inequality
  allows). Joint damping, armature and friction loss 0;
- **motors**: one ``motor`` per hinge, gear 1, ``ctrlrange`` ±``u_max`` [N·m]; positive
  torque drives forward (+x);
- **ground**: an infinite plane z = 0; an incline of α is made by rotating gravity,
  g = (−g sin α, 0, −g cos α), so +x is *uphill along the slope* and positions and speeds are
  along the slope directly;
- **contact**: wheels and box collide with the plane only (the box never reaches it in these
  cases; wheel–wheel and wheel–box pairs are off); condim 3 (sliding friction μ, torsional and
  rolling friction 0), elliptic friction cone, ``impratio`` :data:`IMPRATIO` (friction much
  stiffer than the normal, so a held wheel creeps < 0.1 mm in 2 s on 10°); solref =
  (:data:`SOLREF_TIMECONST` = 0.1 s, damping ratio 1), solimp = (0.95, 0.95, 1 mm, 0.5, 2),
  a constant impedance 0.95. The static penetration on flat ground is 1.09 mm for the default
  rover (two contacts per cylinder, the rim edges; measured, and printed by the twin's
  tests). It makes the effective rolling radius ≈ R − 1 mm, which the
  closed forms (radius R) do not know: +0.2 % on the flat drive, +1.2 % on the 10° climb;
- **integrator**: ``implicitfast`` (semi-implicit Euler, velocity-dependent forces implicit;
  MuJoCo's recommended choice), δt = ``physics.dt``, Newton solver, single thread;
- **brakes**: one ``joint`` equality per wheel, inactive in the model; braking sets it to the
  wheel's current angle and activates it (solref :data:`BRAKE_TIMECONST` s, damping ratio 1:
  a stiff soft constraint inside the same solver as the contacts) and holds the torque at 0,
  like ours (a braked wheel ignores its torque). Braking writes the hold angle into
  ``model.eq_data`` and the flag into ``data.eq_active``; releasing clears the flag. A stiff
  joint damping as the brake was tried and rejected: the braked slide came out 3–6 % too
  fast with chattering contacts (apparently because ``implicitfast`` applies the damping
  after the constraint solve, so the contact solver sees free-spinning wheels).

A braked rigid rover sliding on soft contacts hops slightly in MuJoCo (a welded rigid body
does the same): individual contacts open and close and the sliding speed wobbles by about
±1 %; its mean acceleration matches g(sin α − μ cos α) within 0.1 %.

:func:`build_twin` settles the twin braked for :data:`SETTLE_S` s, then zeroes all velocities
and resets the clock, like :func:`rover_kinoplan.physics.init`.
"""

from __future__ import annotations

import numpy as np

from rover_kinoplan.errors import KinoplanError

#: mass of one twin wheel [kg] (part of the total mass; taken from the folded body)
WHEEL_MASS = 0.1
#: contact solref time constant [s] (damping ratio 1); ~1 mm static penetration
SOLREF_TIMECONST = 0.1
#: contact solimp: constant impedance d = 0.95 over a 1 mm width
SOLIMP = (0.95, 0.95, 0.001, 0.5, 2.0)
#: frictional-to-normal impedance ratio (makes friction much stiffer than the soft normal,
#: so sticking wheels creep far less)
IMPRATIO = 100.0
#: solref time constant of the brake equalities [s] (damping ratio 1)
BRAKE_TIMECONST = 0.005
#: braked settling time of :func:`build_twin` [s]
SETTLE_S = 1.0
_SIDES = ('l', 'r')
#: axle letters front first (three axles: ``fl fr ml mr rl rr`` as
#: ``rover_kinoplan.types.WHEEL_NAMES``)
_AXLE_LETTER = {2: 'fr', 3: 'fmr', 4: 'fabr'}


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:           # pragma: no cover - depends on the environment
        raise KinoplanError('the MuJoCo twin needs the `mujoco` package (a test/bench-only '
                            'dependency in requirements.txt): pip install mujoco==4.1.0'
                            ) from exc
    return mujoco


def mujoco_version() -> str:
    """The installed MuJoCo's version string.

    :raises KinoplanError: when mujoco is not installed
    """
    return str(_mujoco().__version__)


def wheel_names(n_axles: int) -> list[str]:
    """Twin wheel names front first, left before right: ``fl fr ml mr rl rr`` for 3 axles."""
    letters = _AXLE_LETTER[n_axles]
    return [f'{letters[a]}{s}' for a in range(n_axles) for s in _SIDES]


def mass_properties(rover) -> dict:
    """The twin's folded main body and wheels, derived from the rover config.

    :param rover: :class:`~rover_kinoplan.config.RoverConfig`
    :return: dict with ``axle_x`` (n_a,), ``axle_z``, ``half_track`` [m]; ``body_mass`` [kg],
        ``body_com`` (3,) [m] in the body frame (origin C_A), ``body_inertia`` (3, 3) about
        that centre of mass [kg·m²]; ``wheel_mass`` [kg]; ``wheel_inertia`` (3,) diagonal in
        the wheel frame [kg·m²]; ``total_mass`` [kg] and ``com`` (3,) of the whole twin
    """
    na = rover.n_axles
    mb, ma, R, d = rover.body_mass, rover.axle_mass, rover.wheel_radius, rover.track
    lb, wb, hb = rover.body_length, rover.body_width, rover.body_height
    axle_x = np.array([((na - 1) / 2.0 - a) * rover.axle_spacing for a in range(na)])
    axle_z = -(rover.body_clearance + hb / 2.0)
    half = d / 2.0
    Iy = rover.wheel_inertia
    mw = WHEEL_MASS
    if 2 * mw >= ma:
        raise KinoplanError(f'MuJoCo twin: axle_mass {ma} kg must exceed two twin wheels '
                            f'({2 * mw} kg)')

    def point(m, r):
        r = np.asarray(r, dtype=float)
        return m * (r @ r * np.eye(3) - np.outer(r, r))

    # our rigid composite about C_A: box + axles (their model inertia)
    I_O = np.diag([mb * (wb ** 2 + hb ** 2) / 12.0, mb * (lb ** 2 + hb ** 2) / 12.0,
                   mb * (lb ** 2 + wb ** 2) / 12.0])
    first = np.zeros(3)
    I_axle = np.diag([ma * (d * d / 4.0 + R * R / 4.0), ma * R * R / 4.0,
                      ma * (d * d / 4.0 + R * R / 4.0)])
    for xa in axle_x:
        r = (xa, 0.0, axle_z)
        I_O = I_O + I_axle + point(ma, r)
        first = first + ma * np.asarray(r)
    total = mb + na * ma
    com = first / total
    # minus the wheels (point masses and their own x/z inertia)
    w_own = np.array([Iy / 2.0, Iy, Iy / 2.0])
    for xa in axle_x:
        for y in (half, -half):
            r = (xa, y, axle_z)
            I_O = I_O - point(mw, r) - np.diag([w_own[0], 0.0, w_own[2]])
            first = first - mw * np.asarray(r)
    m_body = total - 2 * na * mw
    c_body = first / m_body
    I_body = I_O - point(m_body, c_body)
    return {'axle_x': axle_x, 'axle_z': axle_z, 'half_track': half, 'body_mass': m_body,
            'body_com': c_body, 'body_inertia': I_body, 'wheel_mass': mw,
            'wheel_inertia': w_own, 'total_mass': total, 'com': com}


def _f(v) -> str:
    return ' '.join(repr(float(x)) for x in np.atleast_1d(v))


def twin_xml(rover=None, physics=None, *, incline_deg: float = 0.0, mu: float = 0.8) -> str:
    """The MJCF text of the twin (see the module docstring for every modelling choice).

    :param rover: rover config (default rover when None)
    :param physics: physics config (defaults when None); uses ``dt``, ``gravity``,
        ``control_dt``
    :param incline_deg: slope α [deg], uphill along +x (gravity rotated)
    :param mu: the one sliding friction coefficient of wheels and ground [-]
    :return: MJCF model string
    """
    from rover_kinoplan.config import PhysicsConfig, RoverConfig
    rover = rover or RoverConfig()
    physics = physics or PhysicsConfig()
    rover.validate()
    physics.validate()
    mp = mass_properties(rover)
    R, w = rover.wheel_radius, rover.wheel_width
    a = np.radians(incline_deg)
    g = physics.gravity
    grav = (-g * np.sin(a), 0.0, -g * np.cos(a))
    I = mp['body_inertia']
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    z0 = R - mp['axle_z'] + 0.002                 # wheels 2 mm above the plane
    hx, hy, hz = rover.body_length / 2.0, rover.body_width / 2.0, rover.body_height / 2.0
    names = wheel_names(rover.n_axles)
    wheels, motors, brakes = [], [], []
    k = 0
    for xa in mp['axle_x']:
        for y in (mp['half_track'], -mp['half_track']):
            n = names[k]
            k += 1
            wheels.append(
                f'      <body name="wheel_{n}" pos="{_f((xa, y, mp["axle_z"]))}">\n'
                f'        <joint name="spin_{n}" type="hinge" axis="0 1 0"/>\n'
                f'        <inertial pos="0 0 0" mass="{_f(mp["wheel_mass"])}" '
                f'diaginertia="{_f(mp["wheel_inertia"])}"/>\n'
                f'        <geom name="tyre_{n}" type="cylinder" size="{_f((R, w / 2.0))}" '
                f'zaxis="0 1 0" class="ground_contact"/>\n'
                f'      </body>')
            brakes.append(f'    <joint name="brake_{n}" joint1="spin_{n}" polycoef="0 0 0 0 0" '
                          f'active="false" solref="{_f((BRAKE_TIMECONST, 1.0))}"/>')
            motors.append(f'    <motor name="u_{n}" joint="spin_{n}" gear="1" '
                          f'ctrllimited="true" ctrlrange="{_f((-rover.u_max, rover.u_max))}"/>')
    solref = _f((SOLREF_TIMECONST, 1.0))
    return f'''<mujoco model="rover_kinoplan_twin">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{_f(physics.dt)}" gravity="{_f(grav)}" integrator="implicitfast"
          cone="elliptic" impratio="{_f(IMPRATIO)}" solver="Newton"/>
  <custom>
    <numeric name="control_dt" data="{_f(physics.control_dt)}"/>
    <numeric name="n_wheels" data="{2 * rover.n_axles}"/>
    <numeric name="incline_deg" data="{_f(incline_deg)}"/>
    <numeric name="mu" data="{_f(mu)}"/>
  </custom>
  <default>
    <default class="ground_contact">
      <geom condim="3" friction="{_f((mu, 0.0, 0.0))}" solref="{solref}"
            solimp="{_f(SOLIMP)}" contype="2" conaffinity="1"/>
    </default>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" class="ground_contact" contype="1"
          conaffinity="1"/>
    <body name="chassis" pos="{_f((0.0, 0.0, z0))}">
      <freejoint name="root"/>
      <inertial pos="{_f(mp["body_com"])}" mass="{_f(mp["body_mass"])}"
                fullinertia="{_f(full)}"/>
      <geom name="box" type="box" size="{_f((hx, hy, hz))}" class="ground_contact"/>
{chr(10).join(wheels)}
    </body>
  </worldbody>
  <equality>
{chr(10).join(brakes)}
  </equality>
  <actuator>
{chr(10).join(motors)}
  </actuator>
</mujoco>
'''


def _steps_per_tick(model) -> int:
    return int(round(float(model.numeric('control_dt').data[0]) / model.opt.timestep))


def build_twin(rover=None, physics=None, *, incline_deg: float = 0.0, mu: float = 0.8):
    """Build the twin and settle it at rest on the plane.

    The rover stands with its wheels 2 mm above the plane, is simulated with all wheels
    braked for :data:`SETTLE_S` s, then every velocity is zeroed and the clock reset to 0
    (on a slope steeper than atan μ it slides during the settling; that motion is discarded).

    :param rover: rover config (default rover when None)
    :param physics: physics config (defaults when None)
    :param incline_deg: slope α [deg], uphill along +x
    :param mu: sliding friction coefficient of wheels and ground [-]
    :return: (``mujoco.MjModel``, ``mujoco.MjData``) at rest, t = 0
    :raises KinoplanError: when mujoco is not installed
    """
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_string(twin_xml(rover, physics, incline_deg=incline_deg,
                                                    mu=mu))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    _with_brakes(model, data, True, lambda: mujoco.mj_step(
        model, data, nstep=int(round(SETTLE_S / model.opt.timestep))))
    data.qvel[:] = 0.0
    data.qacc_warmstart[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)
    return model, data


def _with_brakes(model, data, braked, fn):
    """Run ``fn()`` with all wheels held at their current angle (brake equalities on) and zero
    torque when ``braked``; the brakes are released afterwards."""
    if not braked:
        return fn()
    mujoco = _mujoco()
    n = int(model.numeric('n_wheels').data[0])
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f'brake_{w}')
           for w in wheel_names(n // 2)]
    for i in ids:
        j = model.eq_obj1id[i]
        model.eq_data[i, 0] = data.qpos[model.jnt_qposadr[j]]
        data.eq_active[i] = 1
    data.ctrl[:] = 0.0
    try:
        return fn()
    finally:
        for i in ids:
            data.eq_active[i] = 0


def _torque_rows(model, torque_per_wheel, seconds):
    n = int(model.numeric('n_wheels').data[0])
    ticks = int(round(seconds / float(model.numeric('control_dt').data[0])))
    u = np.asarray(torque_per_wheel, dtype=float)
    if u.ndim == 0:
        return np.full((ticks, n), float(u))
    if u.ndim == 1:
        if u.shape != (n,):
            raise KinoplanError(f'MuJoCo twin: {n} wheel torques expected, got {u.shape}')
        return np.tile(u, (ticks, 1))
    if u.ndim != 2 or u.shape[1] != n:
        raise KinoplanError(f'MuJoCo twin: torques must be (ticks, {n}), got {u.shape}')
    return u[:ticks] if len(u) >= ticks else np.vstack([u, np.tile(u[-1], (ticks - len(u), 1))])


def simulate(model, data, torque_per_wheel, seconds: float, *, braked: bool = False,
             record: bool = True) -> dict:
    """Drive the twin from its current state, torques held per control tick.

    :param model: twin ``MjModel`` of :func:`build_twin`
    :param data: its ``MjData`` (advanced in place)
    :param torque_per_wheel: one torque for all wheels, (2·n_a,) torques, or a (ticks, 2·n_a)
        profile, one row per control tick (``physics.control_dt``; shorter profiles hold their
        last row) [N·m]; ignored (0) when braked
    :param seconds: simulated time [s], a whole number of control ticks
    :param braked: all wheels braked (held at their angle, torque 0) for the whole run
    :param record: keep the per-tick series (False: only the final values)
    :return: dict with ``t`` [s], ``x`` (C_A displacement along +x = forward/uphill along the
        slope since the call) [m], ``speed`` (C_A velocity along +x) [m/s], one entry per
        tick plus the start; ``steps`` (physics steps taken)
    """
    mujoco = _mujoco()
    U = _torque_rows(model, torque_per_wheel, seconds)
    spt = _steps_per_tick(model)
    x0 = float(data.qpos[0])
    n = len(U) + 1 if record else 1
    t = np.empty(n)
    x = np.empty(n)
    v = np.empty(n)

    def sample(i):
        t[i] = data.time
        x[i] = data.qpos[0] - x0
        v[i] = data.qvel[0]

    def run():
        if record:
            sample(0)
        for k in range(len(U)):
            if not braked:
                data.ctrl[:] = U[k]
            mujoco.mj_step(model, data, nstep=spt)
            if record:
                sample(k + 1)
        if not record:
            sample(0)

    _with_brakes(model, data, braked, run)
    return {'t': t, 'x': x, 'speed': v, 'steps': len(U) * spt}


def penetration(model, data) -> float:
    """Deepest wheel–ground penetration of the current contacts [m] (≥ 0)."""
    d = [-data.contact[i].dist for i in range(data.ncon)]
    return max([0.0] + d)
