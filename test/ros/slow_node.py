"""The node's real ``main()`` with the slow planner double, for the SIGINT-during-planning test.

Run as a script: ``python slow_node.py --ros-args ...``.
"""

import pathlib
import sys

# run as a script: the repository root on the path, so that the test package imports
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

from test.ros.harness import SlowPlanner  # noqa: E402

from rover_kinoplan.ros.node import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main(planner_factory=lambda terrain, config: SlowPlanner(terrain, config,
                                                                       hold=120.0)))
