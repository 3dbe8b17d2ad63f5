"""Replaying a plan in the physics (layer above ``planning``): what happens when it is driven.

- :mod:`.start`: the model at a scaled physics step and the settled start state;
- :mod:`.open_loop`: the plan's torques re-applied (the same-step determinism check);
- :mod:`.closed_loop`: the plan driven with feed-forward torques plus a tracking law;
- :mod:`.windowed`: every window re-simulated at another step from the reference state;
- :mod:`.baseline`: the shortest kinematic route driven by a torque-limited tracker;
- :mod:`.report`: :func:`replay`, the front door of ``rover-kinoplan replay``.
"""

from rover_kinoplan.replay.baseline import drive_baseline
from rover_kinoplan.replay.closed_loop import track
from rover_kinoplan.replay.metrics import peak_ratios
from rover_kinoplan.replay.open_loop import open_loop
from rover_kinoplan.replay.report import replay
from rover_kinoplan.replay.start import replay_model, settled_start
from rover_kinoplan.replay.windowed import replay_windows, window_ticks

__all__ = ['drive_baseline', 'open_loop', 'peak_ratios', 'replay', 'replay_model',
           'replay_windows', 'settled_start', 'track', 'window_ticks']
