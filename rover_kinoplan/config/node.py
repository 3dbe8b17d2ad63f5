"""ROS node parameters (docs/DESIGN.md §6.4): frames, terrain ingest, queues, publishing rates."""

from __future__ import annotations

from dataclasses import dataclass

from rover_kinoplan.config.schema import param
from rover_kinoplan.errors import ConfigError

#: the wheel joints of the default three-axle rover, front to rear, left then right (the
#: torque column order fl, fr, ml, mr, rl, rr of trajectory.csv)
DEFAULT_WHEEL_JOINTS = ('wheel_fl_joint', 'wheel_fr_joint', 'wheel_ml_joint', 'wheel_mr_joint',
                        'wheel_rl_joint', 'wheel_rr_joint')


@dataclass(frozen=True)
class NodeConfig:
    """Settings of the ``rover_kinoplan`` node that are not planner or physics settings."""

    global_frame: str = param('map', '-', 'frame_id every request and terrain must use',
                              read_only=True)
    default_scenario: str = param('fig5_slippery', '-', 'built-in scenario (or scenario file) '
                                  'served until a terrain arrives; empty = none')
    terrain_reliability: str = param('reliable', '-', 'reliability of the ~/terrain '
                                     'subscription; best_effort also hears SensorDataQoS '
                                     'publishers', choices=('reliable', 'best_effort'),
                                     read_only=True)
    terrain_durability: str = param('volatile', '-', 'durability of the ~/terrain '
                                    'subscription; transient_local also gets a latched cloud '
                                    'published before the node started, but no longer hears '
                                    'volatile publishers',
                                    choices=('volatile', 'transient_local'), read_only=True)
    traversability_reliability: str = param('reliable', '-', 'reliability of the '
                                            '~/traversability subscription',
                                            choices=('reliable', 'best_effort'),
                                            read_only=True)
    traversability_durability: str = param('transient_local', '-', 'durability of the '
                                           '~/traversability subscription (transient_local '
                                           'as nav2 map_server and costmaps publish; volatile '
                                           'also hears default-QoS publishers)',
                                           choices=('transient_local', 'volatile'),
                                           read_only=True)
    terrain_resolution: float = param(0.1, 'm', 'bin size for unorganised terrain clouds',
                                      lo=0.01, hi=10.0)
    max_terrain_cells: int = param(1_000_000, '-', 'terrain messages with more cells are '
                                   'rejected', lo=1, hi=100_000_000)
    service_queue_depth: int = param(100, '-', 'depth of the ~/get_plan service queue', lo=1,
                                     hi=10_000, read_only=True)
    progress_rate: float = param(2.0, 'Hz', 'rate of ~/progress while planning', lo=0.1,
                                 hi=100.0)
    diagnostics_period: float = param(1.0, 's', 'period of /diagnostics', lo=0.05, hi=60.0)
    executor_threads: int = param(6, '-', 'threads of the MultiThreadedExecutor (planning, '
                                  'BUSY answers, terrain ingest, timers)', lo=3, hi=64,
                                  read_only=True)
    trajectory_effort: bool = param(True, '-', 'also publish the planned torques [N*m] on '
                                    '~/wheel_effort_trajectory (effort only, for torque-level '
                                    'controllers); ~/wheel_trajectory never carries effort')
    execute_on_plan: bool = param(False, '-', 'publish the trajectory (stamped now) right after '
                                  'each successful plan; false: only ~/execute publishes it')
    wheel_joint_names: tuple = param(DEFAULT_WHEEL_JOINTS, '-', 'joint names of the wheels, '
                                     'front to rear, left then right (2 * rover.n_axles)')
    joint_states_topic: str = param('/joint_states', '-', 'sensor_msgs/JointState topic giving '
                                    'the current wheel angles the trajectory continues from',
                                    read_only=True)
    tree_marker_limit: int = param(20000, '-', 'most region cells drawn in ~/search_tree',
                                   lo=0, hi=1_000_000)
    max_region_classes: int = param(256, '-', 'most distinct property combinations (region '
                                    'classes) in one terrain cloud', lo=1, hi=65535)
    quaternion_tolerance: float = param(1e-3, '-', 'largest accepted | |q| - 1 | of a request '
                                        'orientation', lo=1e-9, hi=0.5)
    precompile: bool = param(True, '-', 'run a short warm-up plan at start-up so the first '
                             'request does not pay the one-time numba compile', read_only=True)

    def joint_names(self, n_axles: int) -> list[str]:
        """The wheel joint names for a rover of ``n_axles`` axles.

        The given names, except that the default six names on a rover with another axle
        count become ``wheel_<axle>l_joint`` / ``wheel_<axle>r_joint`` (axle 1 at the front):
        changing ``rover.n_axles`` alone must not make the configuration invalid.

        :param n_axles: ``rover.n_axles``
        :return: 2 * n_axles names, front to rear, left then right
        """
        names = list(self.wheel_joint_names)
        if tuple(names) == DEFAULT_WHEEL_JOINTS and len(names) != 2 * n_axles:
            names = [f'wheel_{a + 1}{side}_joint' for a in range(n_axles) for side in 'lr']
        return names

    def validate(self) -> None:
        """Joint names: non-empty, distinct."""
        names = self.wheel_joint_names
        if any(not n for n in names):
            raise ConfigError('node.wheel_joint_names: empty joint name')
        if len(set(names)) != len(names):
            raise ConfigError(f'node.wheel_joint_names: duplicate joint names in {list(names)}')
        if not self.joint_states_topic:
            raise ConfigError('node.joint_states_topic: must not be empty')
