"""The ROS 2 front end: the only package importing rclpy and message packages.

:mod:`.node` (the ``rover_kinoplan`` node, wiring only), :mod:`.params` (parameters from the
config schema), :mod:`.interfaces` (the ``msg_config`` contract), :mod:`.conversions` (all
message code), :mod:`.requests` (GetPlan validation), :mod:`.terrain_source` (maps and the
default scenario), :mod:`.client` (a GetPlan client for the demo and benchmarks),
:mod:`.bench` (benchmarks of this layer).
"""
