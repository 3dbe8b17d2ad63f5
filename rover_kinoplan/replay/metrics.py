"""Measures of a replayed run: how close it came to the slip and yaw-rate bounds.

:func:`peak_ratios` lives with the planner's robustness check, which judges its trials with
it; replays use the same function.
"""

from rover_kinoplan.planning.robustness import peak_ratios  # noqa: F401 - re-exported
