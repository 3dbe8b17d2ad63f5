"""The node's real ``main()`` with the slow planner double, for the SIGINT-during-planning test.

Run as a script: ``python slow_node.py --ros-args ...``.
"""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from harness import SlowPlanner  # noqa: E402

from rover_kinoplan.ros.node import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main(planner_factory=lambda terrain, config: SlowPlanner(terrain, config,
                                                                       hold=120.0)))
