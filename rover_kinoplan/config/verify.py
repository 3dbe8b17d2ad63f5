"""Perturbations of ``rover-kinoplan verify`` (docs/DESIGN.md §6.2): the defaults of the
Monte-Carlo closed-loop check of a plan.

One section of the schema (units, ranges, descriptions as every other), so the CLI and a
future ROS front end share the defaults. It is not a ROS parameter section yet (the node does
not run ``verify``) and scenario files do not set it; the CLI takes it as
``VerifyConfig()`` (defaults) and the sweep varies one field at a time.
"""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param


@dataclass(frozen=True)
class VerifyConfig:
    """How each Monte-Carlo trial perturbs the world the plan was made in."""

    dt_factor: float = param(0.5, '-', 'physics step of a trial = physics.dt x this '
                             '(the control tick stays)', lo=0.0, hi=1.0, lo_open=True)
    fine_dt_factor: float = param(0.25, '-', 'physics step factor of the fine trials',
                                  lo=0.0, hi=1.0, lo_open=True)
    fine_fraction: float = param(0.25, '-', 'fraction of the trials run at fine_dt_factor '
                                 '(every round(1/fraction)-th trial)', lo=0.0, hi=1.0)
    friction_scale_lo: float = param(0.85, '-', 'lower end of the uniform factor on mu_s and '
                                     'mu_k (one factor each per region class)', lo=0.0, hi=10.0)
    friction_scale_hi: float = param(1.15, '-', 'upper end of the friction factor', lo=0.0,
                                     hi=10.0)
    friction_zero_max: float = param(0.02, '-', 'a region class with mu = 0 gets mu_s = mu_k '
                                     '~ U(0, this)', lo=0.0, hi=3.0)
    mass_scale_lo: float = param(0.95, '-', 'lower end of the uniform factor on body and axle '
                                 'masses', lo=0.0, hi=10.0, lo_open=True)
    mass_scale_hi: float = param(1.05, '-', 'upper end of the mass factor', lo=0.0, hi=10.0,
                                 lo_open=True)
    cg_height_offset: float = param(0.02, 'm', 'half-width of the uniform change of '
                                    'rover.body_clearance (the CG height; a horizontal CG '
                                    'offset is not representable in the model)', lo=0.0,
                                    hi=0.2)
    terrain_noise_sigma: float = param(0.01, 'm', 'standard deviation of the smooth height '
                                       'noise added to the elevation', lo=0.0, hi=1.0)
    terrain_noise_corr: float = param(0.3, 'm', 'correlation length of the height noise (the '
                                      'sigma of the Gaussian filter on white noise)', lo=0.0,
                                      hi=100.0, lo_open=True)
    start_xy_error: float = param(0.03, 'm', 'half-width of the uniform start error in x '
                                  'and in y', lo=0.0, hi=1.0)
    start_theta_error: float = param(0.017453292519943295, 'rad', 'half-width of the uniform '
                                     'start yaw error (1 deg)', lo=0.0, hi=0.5)
    torque_noise: float = param(0.05, '-', 'standard deviation of the multiplicative '
                                'actuator noise, N(1, this) per wheel per control tick',
                                lo=0.0, hi=1.0)
    delay_ticks: int = param(1, '-', 'control ticks between measuring the state and applying '
                             'the feedback it computes', lo=0, hi=100)
    sweep_trials: int = param(4, '-', 'trials per sweep point (all must succeed)', lo=1,
                              hi=1000)
    sweep_steps: int = param(5, '-', 'bisection steps per sweep axis', lo=1, hi=30)

    def validate(self) -> None:
        """Cross-field checks.

        :raises ConfigError: naming the fields
        """
        from rover_kinoplan.errors import ConfigError
        if self.friction_scale_lo > self.friction_scale_hi:
            raise ConfigError(f'verify.friction_scale_lo {self.friction_scale_lo:g} exceeds '
                              f'verify.friction_scale_hi {self.friction_scale_hi:g}')
        if self.mass_scale_lo > self.mass_scale_hi:
            raise ConfigError(f'verify.mass_scale_lo {self.mass_scale_lo:g} exceeds '
                              f'verify.mass_scale_hi {self.mass_scale_hi:g}')
