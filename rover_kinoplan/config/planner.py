"""Planner parameters (DESIGN §5): high-level A*, local 5D search, limits."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param


@dataclass(frozen=True)
class PlannerConfig:
    """Two-level planner settings (paper §4)."""

    time_limit: float = param(10.0, 's', 'wall-clock planning budget', lo=0.0, hi=3600.0,
                              lo_open=True)
    max_iterations: int = param(100_000, '-', 'bound on high-level expansions', lo=1,
                                hi=10_000_000)
    seed: int = param(0, '-', 'seed of every random choice (planning is deterministic)', lo=0,
                      hi=2**31 - 1)
    h_xy: float = param(0.5, 'm', 'neighbourhood radius h_xy of a high-level node', lo=0.01,
                        hi=10.0)
    h_theta: float = param(0.35, 'rad', 'neighbourhood half-width h_theta in yaw', lo=0.01,
                           hi=3.2)
    delta_T: float = param(3.0, 's', 'period Delta_T of one high-level extreme motion',
                           lo=0.1, hi=60.0)
    goal_tolerance_xy: float = param(0.5, 'm', 'goal reached within this distance', lo=0.0,
                                     hi=10.0, lo_open=True)
    goal_tolerance_theta: float = param(0.35, 'rad', 'goal reached within this yaw error',
                                        lo=0.0, hi=3.2, lo_open=True)
