"""An executor spinning in a thread of its own, and the one order in which it stops.

Every client of the node that is not itself spun by ``rclpy.spin`` (the demo's client, the
ROS benchmarks, the test harnesses) spins its executor in a daemon thread. The stop must
let that thread leave before the executor is shut down and the nodes are destroyed:

- destroyed under a spinning executor (a loaded machine, a 2 s shutdown wait), rclpy raised
  ``InvalidHandle`` in the spin thread;
- ``Executor.shutdown`` called from another thread while ``spin()`` runs destroys the
  executor's guard condition without waiting for the callback the spin thread has just
  taken (rclpy Jazzy: its wait is skipped once the shutdown flag is set), and that thread
  then raised ``InvalidHandle`` on the destroyed guard condition (seen in CI, in
  test_readiness).

So the thread spins one ``spin_once`` at a time until it is told to stop, leaves, and only
then is the executor shut down.
"""

from __future__ import annotations

import threading

from rclpy.executors import Executor, ExternalShutdownException

#: How long a stop waits for the thread and then for the executor's callbacks, each [s].
#: Generous: on a loaded machine a callback in flight can take seconds to finish.
STOP_TIMEOUT_S = 30.0
#: Longest wait of one ``spin_once`` [s]: how soon the thread sees a stop request.
POLL_S = 0.05


class Spinner:
    """Spins one executor in a daemon thread.

    :param executor: the executor, with its nodes added (more may be added later)
    :param name: the thread's name, for stack dumps
    """

    def __init__(self, executor: Executor, name: str = 'spin'):
        self.executor = executor
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True, name=name)

    def _spin(self) -> None:
        ex = self.executor
        while not self._stop.is_set() and ex.context.ok():
            try:
                ex.spin_once(timeout_sec=POLL_S)
            except ExternalShutdownException:   # the context was shut down under it: a stop
                return

    def start(self) -> 'Spinner':
        """Start the thread.

        :returns: this spinner, so that ``Spinner(ex).start()`` can be kept in one name
        """
        self._thread.start()
        return self

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> None:
        """Let the thread leave, then shut the executor down (waiting for the callbacks of a
        multi-threaded one); call before destroying its nodes. Safe to call twice, or on a
        spinner never started.

        :param timeout_s: the wait for the thread, and then for the executor [s]
        """
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=timeout_s)
        self.executor.shutdown(timeout_sec=timeout_s)
