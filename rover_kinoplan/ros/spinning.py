"""An executor spinning in a thread of its own, and the one order in which it stops.

Every client of the node that is not itself spun by ``rclpy.spin`` (the demo's client, the
ROS benchmarks, the test harnesses) spins its executor in a daemon thread. The stop must
let that thread leave before the nodes are destroyed: destroyed under a spinning executor
(a loaded machine, a 2 s shutdown wait), rclpy raised ``InvalidHandle`` in the spin thread.
"""

from __future__ import annotations

import threading

from rclpy.executors import Executor, ExternalShutdownException

#: How long a stop waits for the executor and then for its thread, each [s]. Generous: on a
#: loaded machine a callback in flight can take seconds to finish.
STOP_TIMEOUT_S = 30.0


class Spinner:
    """Spins one executor in a daemon thread.

    :param executor: the executor, with its nodes added (more may be added later)
    :param name: the thread's name, for stack dumps
    """

    def __init__(self, executor: Executor, name: str = 'spin'):
        self.executor = executor
        self._thread = threading.Thread(target=self._spin, daemon=True, name=name)

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except ExternalShutdownException:   # the context was shut down under it: a stop
            pass

    def start(self) -> 'Spinner':
        """Start the thread.

        :returns: this spinner, so that ``Spinner(ex).start()`` can be kept in one name
        """
        self._thread.start()
        return self

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> None:
        """Shut the executor down and wait for its thread to leave; call before destroying
        its nodes. Safe to call twice, or on a spinner never started.

        :param timeout_s: the wait for the executor, and then for the thread [s]
        """
        self.executor.shutdown(timeout_sec=timeout_s)
        if self._thread.is_alive():
            self._thread.join(timeout=timeout_s)
