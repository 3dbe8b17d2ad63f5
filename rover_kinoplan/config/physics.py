"""Physics parameters (DESIGN §4): integration, contact, friction, chassis compliance."""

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
    sticky_stiffness: float = param(1.0e5, 'N/m', 'tangential spring of a sticky contact',
                                    lo=1e2, hi=1e8)
    sticky_damping: float = param(1.0e3, 'N*s/m', 'tangential damping of a sticky contact',
                                  lo=0.0, hi=1e6)
    slip_long_max: float = param(0.15, 'm/s', 'bound on longitudinal wheel slip velocity',
                                 lo=0.0, hi=10.0, lo_open=True)
    slip_lat_max: float = param(0.15, 'm/s', 'bound on lateral wheel slip velocity', lo=0.0,
                                hi=10.0, lo_open=True)
    settle_time: float = param(1.5, 's', 'simulated time used to settle the rover at a pose',
                               lo=0.0, hi=30.0)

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
