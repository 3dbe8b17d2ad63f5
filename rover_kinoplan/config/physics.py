"""Physics parameters (docs/DESIGN.md §4): integration, contact, friction, chassis compliance."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param
from rover_kinoplan.errors import ConfigError


@dataclass(frozen=True)
class PhysicsConfig:
    """Integration steps, penalty contact and chassis spring-damper constants."""

    dt: float = param(0.001, 's', 'physics integration step delta_t', lo=1e-5, hi=0.01)
    control_dt: float = param(0.01, 's', 'control tick: torques are zero-order held this long',
                              lo=1e-4, hi=1.0)
    gravity: float = param(9.81, 'm/s^2', 'gravitational acceleration (along -z)', lo=0.0,
                           hi=30.0)
    contact_stiffness: float = param(2.0e5, 'N/m', 'penalty stiffness of wheel-terrain contact',
                                     lo=1e2, hi=1e8)
    contact_damping: float = param(2.0e3, 'N*s/m', 'penalty damping of wheel-terrain contact',
                                   lo=0.0, hi=1e6)
    sticky_stiffness: float = param(1.0e5, 'N/m', 'tangential spring of a sticky contact at '
                                    'the nominal wheel load (scales with the normal load)',
                                    lo=1e2, hi=1e8)
    sticky_damping: float = param(500.0, 'N*s/m', 'tangential damping of a sticky contact at '
                                  'the nominal wheel load (scales with the normal load)',
                                  lo=0.0, hi=1e6)
    slip_long_max: float = param(0.15, 'm/s', 'bound on longitudinal wheel slip velocity',
                                 lo=0.0, hi=10.0, lo_open=True)
    slip_lat_max: float = param(0.15, 'm/s', 'bound on lateral wheel slip velocity', lo=0.0,
                                hi=10.0, lo_open=True)
    settle_time: float = param(1.5, 's', 'simulated time used to settle the rover at a pose',
                               lo=0.0, hi=30.0)
    # --- friction model details ---
    stribeck_speed: float = param(0.2, 'm/s', 'Stribeck speed of sticky ground: a sliding contact '
                                  'has mu_static at the onset, falling to mu_kinetic over this '
                                  'slip speed', lo=0.0, hi=10.0, lo_open=True)
    friction_reg_speed: float = param(1e-3, 'm/s', 'regularisation speed of kinetic friction '
                                      '(force ramps linearly below it)', lo=1e-6, hi=0.1)
    # --- chassis: pivot of each axle (body point vs axle centre), body frame ---
    pivot_stiffness_h: float = param(2.0e5, 'N/m', 'horizontal stiffness of an axle pivot',
                                     lo=1e2, hi=1e8)
    pivot_damping_h: float = param(2.0e3, 'N*s/m', 'horizontal damping of an axle pivot',
                                   lo=0.0, hi=1e6)
    pivot_stiffness_v: float = param(6.0e3, 'N/m', 'vertical (suspension) stiffness of an axle '
                                     'pivot (preloaded with the body weight share)',
                                     lo=1e2, hi=1e8)
    pivot_damping_v: float = param(400.0, 'N*s/m', 'vertical damping of an axle pivot', lo=0.0,
                                   hi=1e6)
    roll_stiffness: float = param(1.5e3, 'N*m/rad', 'torsional stiffness of an axle roll joint',
                                  lo=1.0, hi=1e7)
    roll_damping: float = param(60.0, 'N*m*s/rad', 'torsional damping of an axle roll joint',
                                lo=0.0, hi=1e5)
    pitch_stiffness: float = param(3.0e3, 'N*m/rad', 'torsional stiffness of an axle pitch '
                                   'joint', lo=1.0, hi=1e7)
    pitch_damping: float = param(80.0, 'N*m*s/rad', 'torsional damping of an axle pitch joint',
                                 lo=0.0, hi=1e5)
    yaw_stiffness: float = param(2.0e4, 'N*m/rad', 'torsional stiffness holding the yaw of '
                                 'the middle/rear axles', lo=1.0, hi=1e7)
    yaw_damping: float = param(150.0, 'N*m*s/rad', 'torsional damping of the yaw of the '
                               'middle/rear axles', lo=0.0, hi=1e5)
    steer_stiffness: float = param(20.0, 'N*m/rad', 'weak centring stiffness of the front axle '
                                   'yaw within +-phi_max', lo=0.0, hi=1e6)
    steer_damping: float = param(15.0, 'N*m*s/rad', 'damping of the front axle yaw', lo=0.0,
                                 hi=1e5)
    joint_limit_roll: float = param(0.35, 'rad', 'axle roll travel relative to the body', lo=0.01,
                                    hi=1.5)
    joint_limit_pitch: float = param(0.5, 'rad', 'axle pitch travel relative to the body',
                                     lo=0.01, hi=1.5)
    limit_stiffness: float = param(2.0e4, 'N*m/rad', 'stiffness of the joint-limit springs '
                                   '(roll, pitch, front yaw)', lo=1.0, hi=1e7)
    # --- constraint evaluation ---
    contact_grace: float = param(0.1, 's', 'one side may lose all wheel contact this long before '
                                 'contact_left/right is violated', lo=0.0, hi=5.0)
    speed_tolerance: float = param(0.02, 'm/s', 'tolerance added to V_max in the speed '
                                   'constraint', lo=0.0, hi=1.0)

    def validate(self) -> None:
        """Cross-field checks.

        :raises ConfigError: when the control tick is not a whole number of steps
        """
        n = self.control_dt / self.dt
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ConfigError('physics.control_dt: must be a whole multiple of physics.dt')

    @property
    def steps_per_tick(self) -> int:
        """Physics steps per control tick [-]."""
        return int(round(self.control_dt / self.dt))
