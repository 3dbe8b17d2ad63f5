"""Rover parameters (docs/DESIGN.md §4): geometry, masses, actuator and kinematic limits."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rover_kinoplan.config.schema import param
from rover_kinoplan.errors import ConfigError


@dataclass(frozen=True)
class RoverConfig:
    """Marsokhod-like rover: main body + ``n_axles`` wheeled axles on a compliant chassis."""

    n_axles: int = param(3, '-', 'number of wheeled axles (2 wheels each)', lo=2, hi=4)
    body_mass: float = param(60.0, 'kg', 'main body mass', lo=0.0, hi=2000.0, lo_open=True)
    axle_mass: float = param(12.0, 'kg', 'mass of one axle including its two wheels',
                             lo=0.0, hi=500.0, lo_open=True)
    wheel_radius: float = param(0.20, 'm', 'wheel radius R', lo=0.02, hi=2.0)
    wheel_width: float = param(0.12, 'm', 'wheel width', lo=0.01, hi=1.0)
    wheel_inertia: float = param(0.06, 'kg*m^2', 'spin inertia I_y of one wheel about its axle',
                                 lo=0.0, hi=100.0, lo_open=True)
    track: float = param(0.80, 'm', 'distance d between the left and right wheel centres',
                         lo=0.1, hi=5.0)
    axle_spacing: float = param(0.60, 'm', 'distance between consecutive axles (L_r)',
                                lo=0.1, hi=5.0)
    body_length: float = param(1.00, 'm', 'main body box length (collision shape)',
                               lo=0.05, hi=10.0)
    body_width: float = param(0.50, 'm', 'main body box width (collision shape)',
                              lo=0.05, hi=5.0)
    body_height: float = param(0.25, 'm', 'main body box height (collision shape)',
                               lo=0.02, hi=5.0)
    body_clearance: float = param(0.20, 'm', 'height of the body box bottom above the axle '
                                  'centres', lo=-1.0, hi=5.0)
    u_max: float = param(30.0, 'N*m', 'wheel torque bound |u_i| <= u_max', lo=0.0, hi=1e4,
                         lo_open=True)
    v_max: float = param(0.5, 'm/s', 'translation speed bound |v| <= V_max', lo=0.0, hi=20.0,
                         lo_open=True)
    phi_max: float = param(0.35, 'rad', 'front axle yaw (steering) bound phi_max', lo=0.0,
                           hi=1.2, lo_open=True)
    roll_max: float = param(0.5, 'rad', 'body roll bound |roll| <= roll_max', lo=0.0,
                            hi=1.5, lo_open=True)
    pitch_max: float = param(0.5, 'rad', 'body pitch bound |pitch| <= pitch_max', lo=0.0,
                             hi=1.5, lo_open=True)

    def validate(self) -> None:
        """Cross-field checks that single ranges cannot express.

        :raises ConfigError: when the geometry is inconsistent
        """
        if self.track <= self.wheel_width:
            raise ConfigError('rover.track: must exceed rover.wheel_width')

    # Derived quantities of the paper's §3 (d) — computed, never stored twice.
    @property
    def length(self) -> float:
        """Rover length L between front and rear axle centres [m]."""
        return (self.n_axles - 1) * self.axle_spacing

    @property
    def l_r(self) -> float:
        """Distance L_r between the middle (second) and rear axle centres [m]."""
        return self.axle_spacing

    @property
    def phi_prime_max(self) -> float:
        """Max angle between velocity and longitudinal axis: tan phi' = L_r tan phi / (2L - L_r) [rad]."""
        return math.atan(self.l_r * math.tan(self.phi_max) / (2.0 * self.length - self.l_r))

    @property
    def rho_min(self) -> float:
        """Minimum turning radius rho_min = L_r / (2 sin phi'_max) [m]."""
        return self.l_r / (2.0 * math.sin(self.phi_prime_max))

    @property
    def yaw_rate_max(self) -> float:
        """Yaw rate bound theta_dot_max = V_max sin phi'_max / (L_r / 2) [rad/s]."""
        return self.v_max * math.sin(self.phi_prime_max) / (self.l_r / 2.0)

    @property
    def total_mass(self) -> float:
        """Body plus all axles [kg]."""
        return self.body_mass + self.n_axles * self.axle_mass

    # Rigid-body model of docs/DESIGN.md §4 — the one definition, used by physics/model.py
    # (the kernels' parameter vector) and config/stability.py (the stable-step estimate).
    @property
    def body_inertia(self) -> tuple[float, float, float]:
        """Principal inertia (I_xx, I_yy, I_zz) of the body, a solid box [kg*m^2]."""
        m, lb, wb, hb = self.body_mass, self.body_length, self.body_width, self.body_height
        return (m * (wb ** 2 + hb ** 2) / 12.0, m * (lb ** 2 + hb ** 2) / 12.0,
                m * (lb ** 2 + wb ** 2) / 12.0)

    @property
    def axle_inertia(self) -> tuple[float, float, float]:
        """Principal inertia (I_xx, I_yy, I_zz) of one axle [kg*m^2]: its two wheels as point
        masses at ±track/2 plus a disc-like spread R/2 about every axis (the wheels' spin
        inertia ``wheel_inertia`` is a degree of freedom of its own)."""
        m, R, d = self.axle_mass, self.wheel_radius, self.track
        return (m * (d * d / 4.0 + R * R / 4.0), m * R * R / 4.0,
                m * (d * d / 4.0 + R * R / 4.0))

    @property
    def axle_x(self) -> tuple[float, ...]:
        """Body-frame x of each axle centre, front first [m] (the body centre is midway)."""
        na = self.n_axles
        return tuple(((na - 1) / 2.0 - a) * self.axle_spacing for a in range(na))

    @property
    def axle_z(self) -> float:
        """Body-frame z of the axle centres [m] (negative: below the body centre)."""
        return -(self.body_clearance + self.body_height / 2.0)
