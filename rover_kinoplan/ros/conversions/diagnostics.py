"""``diagnostic_msgs`` encoders: plan result (docs/DESIGN.md §6 layout), progress, node health.

Every value is a string (``KeyValue``); :func:`status_values` decodes them back to Python
numbers for clients and tests.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from rover_kinoplan.errors import ErrorCode
from rover_kinoplan.types import PlanStats

PLAN_NAME = 'rover_kinoplan: plan'
PROGRESS_NAME = 'rover_kinoplan: progress'
NODE_NAME = 'rover_kinoplan: node'


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return str(v)


def make_status(name: str, level: bytes, message: str, values: Mapping[str, Any],
                hardware_id: str = 'rover_kinoplan') -> DiagnosticStatus:
    """A DiagnosticStatus with stringified ``values``."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=_text(v))
                                    for k, v in values.items()])


def plan_result_status(code: int, message: str, *, planning_time_s: float,
                       stats: PlanStats | None = None, terrain_stamp: str = '',
                       terrain_source: str = '', request_id: int = 0, goal_stamp: str = '',
                       status: str = '', trajectory_duration_s: float = 0.0,
                       path_length_m: float = 0.0, goal_reached: bool = False,
                       node_time_s: float = 0.0) -> DiagnosticStatus:
    """The ``~/plan_result`` message (docs/DESIGN.md §6).

    :param code: :class:`ErrorCode` value (0 = success)
    :param message: the error message ('' on success)
    :param planning_time_s: wall-clock planning time measured by the planner [s]
    :param node_time_s: request arrival to answer in the node (planner set-up included) [s]
    :param stats: Table 1 statistics (zeros when the request never reached the planner)
    :param terrain_stamp: stamp ``sec.nanosec`` (or scenario name) of the terrain used
    :param terrain_source: ``cloud`` or ``scenario:NAME``
    :param request_id: sequence number of the request at this node
    :param goal_stamp: ``sec.nanosec`` of the request's goal header (for correlation)
    :return: level OK on success else ERROR
    """
    s = stats or PlanStats()
    level = DiagnosticStatus.OK if int(code) == 0 else DiagnosticStatus.ERROR
    values = {'error_code': int(code), 'status': status or ErrorCode(int(code)).name,
              'planning_time_s': float(planning_time_s), 'node_time_s': float(node_time_s),
              'subgoals_processed': s.subgoals_processed, 'subgoals_on_path': s.subgoals_on_path,
              'subgoals_not_reached': s.subgoals_not_reached,
              'cells_expanded': s.cells_expanded, 'sim_steps': s.sim_steps,
              'trajectory_duration_s': float(trajectory_duration_s),
              'path_length_m': float(path_length_m), 'goal_reached': bool(goal_reached),
              'terrain_stamp': terrain_stamp, 'terrain_source': terrain_source,
              'request_id': int(request_id), 'goal_stamp': goal_stamp}
    return make_status(PLAN_NAME, level, message, values)


def progress_status(info: Mapping[str, Any], request_id: int) -> DiagnosticStatus:
    """The ``~/progress`` message from the planner's progress dictionary.

    :param info: ``elapsed_s``, ``subgoals_processed``, ``subgoals_not_reached``,
        ``best_cost_to_go_m`` (missing keys are reported as 0 / inf)
    :param request_id: the running request
    """
    values = {'request_id': int(request_id),
              'elapsed_s': float(info.get('elapsed_s', 0.0)),
              'subgoals_processed': int(info.get('subgoals_processed', 0)),
              'subgoals_not_reached': int(info.get('subgoals_not_reached', 0)),
              'best_cost_to_go_m': float(info.get('best_cost_to_go_m', math.inf))}
    return make_status(PROGRESS_NAME, DiagnosticStatus.OK, 'planning', values)


def node_diagnostics(values: Mapping[str, Any], stamp, *, ok: bool = True,
                     message: str = '') -> DiagnosticArray:
    """The ``/diagnostics`` array with the node's one status.

    :param values: terrain age, last result, busy count, rejected maps, ...
    :param stamp: header stamp (Time message)
    :param ok: level OK, else WARN
    """
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    level = DiagnosticStatus.OK if ok else DiagnosticStatus.WARN
    arr.status = [make_status(NODE_NAME, level, message, values)]
    return arr


def _parse(text: str) -> Any:
    if text in ('true', 'false'):
        return text == 'true'
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def status_values(status: DiagnosticStatus) -> dict[str, Any]:
    """Decode the values of a DiagnosticStatus (numbers and booleans parsed; ``*_stamp``
    values stay text, since ``sec.nanosec`` is not a float)."""
    return {kv.key: kv.value if kv.key.endswith('_stamp') else _parse(kv.value)
            for kv in status.values}
