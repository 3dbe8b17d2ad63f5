"""ROS node parameters (DESIGN §6, §8): frames, terrain ingest, queues, publishing rates."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param


@dataclass(frozen=True)
class NodeConfig:
    """Settings of the ``rover_kinoplan`` node that are not planner or physics settings."""

    global_frame: str = param('map', '-', 'frame_id every request and terrain must use',
                              read_only=True)
    default_scenario: str = param('fig5_slippery', '-', 'built-in scenario (or scenario file) '
                                  'served until a terrain arrives; empty = none')
    terrain_qos: str = param('transient_local', '-', 'durability of the ~/terrain subscription',
                             choices=('transient_local', 'volatile'), read_only=True)
    terrain_resolution: float = param(0.1, 'm', 'bin size for unorganised terrain clouds',
                                      lo=0.01, hi=10.0)
    max_terrain_cells: int = param(1_000_000, '-', 'terrain messages with more cells are '
                                   'rejected', lo=1, hi=100_000_000)
    service_queue_depth: int = param(100, '-', 'depth of the ~/get_plan service queue', lo=1,
                                     hi=10_000, read_only=True)
    progress_rate: float = param(2.0, 'Hz', 'rate of ~/progress while planning', lo=0.1,
                                 hi=100.0)
    diagnostics_period: float = param(1.0, 's', 'period of /diagnostics', lo=0.05, hi=60.0)
