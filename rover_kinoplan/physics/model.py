"""Static rover model: the parameter vector ``P`` of the compiled kernels (MuJoCo's Model).

:func:`build_model` turns the ``rover`` and ``physics`` config sections into one float64 array
(slots named in :mod:`.layout`) plus the state sizes.  Derived quantities:

- frame F_A: origin C_A = centre of the body box = body centre of mass, placed midway between
  the front and rear axles (for n_a = 3 that is above the middle axle, the paper's reference
  point of the nonholonomic relation); the axle centres sit at body-frame
  (x_a, 0, −(body_clearance + body_height/2)), x_a = ((n_a − 1)/2 − a)·axle_spacing, a = 0 front;
- body inertia: solid box; axle inertia: its two wheels as point masses at ±track/2 plus a
  disc-like spread R/2 about every axis (I_xx = I_zz = m_a (d²/4 + R²/4), I_yy = m_a R²/4) —
  the wheels' own spin inertia ``wheel_inertia`` is a separate degree of freedom (both
  inertias and the axle positions are ``RoverConfig`` properties, which the stable-step
  estimate of ``config/stability.py`` uses too);
- pivot preload m_b·g/n_a (the body weight share, so the design attitude is at rest);
- nominal wheel load N_ref = M·g / (2·n_a), the reference of the load-proportional sticky
  stiffness (:mod:`.contact`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rover_kinoplan.config.physics import PhysicsConfig
from rover_kinoplan.config.rover import RoverConfig
from rover_kinoplan.config.stability import check_stable_step
from rover_kinoplan.physics import layout as L


@dataclass(frozen=True)
class RoverModel:
    """Rover parameters packed for compiled code.

    :param P: (P_SIZE,) float64 parameter vector (treat as read-only)
    :param rover: the rover config it was built from
    :param physics: the physics config it was built from
    :param sizes: state offsets/sizes of :func:`.layout.state_sizes`
    """

    P: np.ndarray
    rover: RoverConfig
    physics: PhysicsConfig
    sizes: dict

    @property
    def n_axles(self) -> int:
        """Number of axles n_a."""
        return self.rover.n_axles

    @property
    def n_wheels(self) -> int:
        """Number of wheels 2·n_a."""
        return 2 * self.rover.n_axles

    @property
    def axle_x(self) -> np.ndarray:
        """Body-frame x of each axle centre, front first (n_a,) [m]."""
        return self.P[L.P_AXLE_X:L.P_AXLE_X + self.n_axles].copy()

    @property
    def axle_z(self) -> float:
        """Body-frame z of the axle centres [m] (negative: below C_A)."""
        return float(self.P[L.P_AXLE_Z])

    @property
    def total_mass(self) -> float:
        """Body plus axles [kg]."""
        return self.rover.total_mass

    @property
    def dt(self) -> float:
        """Physics step δt [s]."""
        return self.physics.dt

    @property
    def steps_per_tick(self) -> int:
        """Physics steps per control tick [-]."""
        return self.physics.steps_per_tick


def build_model(rover: RoverConfig | None = None,
                physics: PhysicsConfig | None = None, *,
                check_step: bool = True) -> RoverModel:
    """Pack the rover and physics parameters for the kernels.

    :param rover: rover section (default rover of docs/DESIGN.md §4 when None)
    :param physics: physics section (defaults when None)
    :param check_step: reject a combination whose springs ``physics.dt`` cannot integrate
        stably (:func:`rover_kinoplan.config.stability.check_stable_step`); False only for
        experiments on the instability itself (``test/physics/stability_repro.py``)
    :return: the static model
    :raises ConfigError: on an inconsistent or (with ``check_step``) unstable configuration
    """
    rover = rover or RoverConfig()
    physics = physics or PhysicsConfig()
    rover.validate()
    physics.validate()
    if check_step:
        check_stable_step(rover, physics)
    na = rover.n_axles
    P = np.zeros(L.P_SIZE)
    g = physics.gravity
    mb, ma, R, d = rover.body_mass, rover.axle_mass, rover.wheel_radius, rover.track
    lb, wb, hb = rover.body_length, rover.body_width, rover.body_height
    (bxx, byy, bzz), (axx, ayy, azz) = rover.body_inertia, rover.axle_inertia
    vals = {
        'N_AXLES': na, 'N_WHEELS': 2 * na, 'DT': physics.dt, 'G': g,
        'BODY_M': mb, 'BODY_IXX': bxx, 'BODY_IYY': byy, 'BODY_IZZ': bzz,
        'AXLE_M': ma, 'AXLE_IXX': axx, 'AXLE_IYY': ayy, 'AXLE_IZZ': azz,
        'AXLE_Z': rover.axle_z, 'HALF_TRACK': d / 2.0,
        'WHEEL_R': R, 'WHEEL_I': rover.wheel_inertia, 'WHEEL_W': rover.wheel_width,
        'K_CONTACT': physics.contact_stiffness, 'C_CONTACT': physics.contact_damping,
        'K_STICKY': physics.sticky_stiffness, 'C_STICKY': physics.sticky_damping,
        'V_STRIBECK': physics.stribeck_speed, 'V_REG': physics.friction_reg_speed,
        'K_PIV_H': physics.pivot_stiffness_h, 'C_PIV_H': physics.pivot_damping_h,
        'K_PIV_V': physics.pivot_stiffness_v, 'C_PIV_V': physics.pivot_damping_v,
        'PRELOAD': mb * g / na,
        'K_ROLL': physics.roll_stiffness, 'C_ROLL': physics.roll_damping,
        'K_PITCH': physics.pitch_stiffness, 'C_PITCH': physics.pitch_damping,
        'K_YAW': physics.yaw_stiffness, 'C_YAW': physics.yaw_damping,
        'K_STEER': physics.steer_stiffness, 'C_STEER': physics.steer_damping,
        'LIM_ROLL': physics.joint_limit_roll, 'LIM_PITCH': physics.joint_limit_pitch,
        'PHI_MAX': rover.phi_max, 'K_LIMIT': physics.limit_stiffness,
        'BOX_HX': lb / 2.0, 'BOX_HY': wb / 2.0, 'BOX_HZ': hb / 2.0,
        'ROLL_MAX': rover.roll_max, 'PITCH_MAX': rover.pitch_max, 'V_MAX': rover.v_max,
        'V_TOL': physics.speed_tolerance, 'YAW_RATE_MAX': rover.yaw_rate_max,
        'SLIP_LONG_MAX': physics.slip_long_max, 'SLIP_LAT_MAX': physics.slip_lat_max,
        'U_MAX': rover.u_max, 'GRACE_STEPS': round(physics.contact_grace / physics.dt),
        'N_REF': max(rover.total_mass * g, 1e-9) / (2 * na),
        'STEPS_PER_TICK': physics.steps_per_tick,
    }
    sizes = L.state_sizes(na)
    vals.update(OFF_SPIN=sizes['spin'], OFF_STICK=sizes['stick'], OFF_WOUT=sizes['wout'],
                OFF_BOUT=sizes['bout'], XS_SIZE=sizes['xs'],
                XI_SIZE=sizes['xi'])
    for name, v in vals.items():
        P[getattr(L, 'P_' + name)] = float(v)
    for a, xa in enumerate(rover.axle_x):
        P[L.P_AXLE_X + a] = xa
    return RoverModel(P, rover, physics, sizes)
