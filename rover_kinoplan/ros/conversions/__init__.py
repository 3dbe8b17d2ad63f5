"""All message code of the node: encoders of plans and diagnostics, decoders of maps.

Split by message family: :mod:`.plan` (Path, JointTrajectory), :mod:`.diagnostics`
(DiagnosticStatus/Array), :mod:`.markers` (MarkerArray), :mod:`.cloud` (PointCloud2),
:mod:`.occupancy` (OccupancyGrid).  Each encoder has its inverse here, used by the
round-trip tests.
"""

from rover_kinoplan.ros.conversions.cloud import (CloudGrid, CloudLimits, check_frame,
                                                  cloud_to_arrays, grid_to_cloud,
                                                  points_to_cloud)
from rover_kinoplan.ros.conversions.diagnostics import (NODE_NAME, PLAN_NAME, PROGRESS_NAME,
                                                        node_diagnostics, plan_result_status,
                                                        progress_status, status_values)
from rover_kinoplan.ros.conversions.occupancy import (OccupancyMask, mask_to_occupancy,
                                                      occupancy_to_mask)
from rover_kinoplan.ros.conversions.markers import TREE_KEYS, markers_to_tree, tree_to_markers
from rover_kinoplan.ros.conversions.plan import (JOINT_NAMES, check_joint_trajectory,
                                                 joint_trajectory_to_arrays,
                                                 messages_to_trajectory, path_to_arrays,
                                                 quaternion_yaw, start_angles, time_plus,
                                                 time_seconds, trajectory_to_effort_trajectory,
                                                 trajectory_to_joint_trajectory,
                                                 trajectory_to_path, wheel_rates,
                                                 yaw_quaternion)

__all__ = ['CloudGrid', 'CloudLimits', 'OccupancyMask', 'check_frame', 'cloud_to_arrays',
           'grid_to_cloud', 'mask_to_occupancy', 'occupancy_to_mask', 'points_to_cloud',
           'NODE_NAME', 'PLAN_NAME', 'PROGRESS_NAME', 'node_diagnostics', 'plan_result_status',
           'progress_status', 'status_values', 'TREE_KEYS', 'markers_to_tree',
           'tree_to_markers', 'JOINT_NAMES', 'check_joint_trajectory',
           'joint_trajectory_to_arrays', 'messages_to_trajectory', 'path_to_arrays',
           'quaternion_yaw', 'start_angles', 'time_plus', 'trajectory_to_effort_trajectory',
           'time_seconds', 'trajectory_to_joint_trajectory', 'trajectory_to_path',
           'wheel_rates', 'yaw_quaternion']
