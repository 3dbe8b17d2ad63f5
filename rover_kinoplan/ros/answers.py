"""Repeat service answers to clients that have just appeared (issue 15 item 11, lost answers).

Why: with Fast DDS (rmw_fastrtps, Jazzy) a client's ``wait_for_service()`` returns as soon as
the *client* has discovered the server's endpoints.  The server's response writer and the
client's response reader may still be matching.  A response written in that window passes the
server's own check (``rmw_send_response`` returns OK, no "failed to send response" warning)
but never reaches the client, whose volatile reader has not matched the writer yet and does
not ask for it later: the call waits forever.  Measured in bursts of parallel requests from
freshly started clients (``test/ros/bursts.py``): only the *first* answers of a fresh client,
sent within tens of milliseconds of its ``wait_for_service``, were lost; its later answers
arrived, and the node had answered every request (``~/plan_result``).

What: the node sends every answer at once, as before, and — while any endpoint of the
service's clients (request writer, response reader) is younger than
:data:`NEW_CLIENT_WINDOW_S` in the node's graph, or fewer response readers than request
writers are known (a reader not discovered yet) — sends the same answer again after each of
:data:`REPEAT_DELAYS_S`.  A repeat reaches a client whose reader
has matched meanwhile; a client that already got the answer drops the repeat (rclpy ignores a
response whose sequence number is no longer pending; rclcpp logs "Received invalid sequence
number. Ignoring...").  Long-running clients see no repeats.  The request writer's GUID that
would name the client is not exposed by rclpy, so "some reader is young" is the condition.
"""

from __future__ import annotations

import heapq
import itertools
import threading
import time
from typing import Callable

#: a response reader counts as new for this long after the node first saw it [s]
NEW_CLIENT_WINDOW_S = 10.0
#: delays after the first send at which the answer is sent again [s]
REPEAT_DELAYS_S = (0.5, 2.0, 5.0)


class AnswerRepeater:
    """Wraps a service's ``send_response`` (see the module docstring).

    :param service: the rclpy service (its ``send_response`` is replaced)
    :param endpoints: returns ``(response reader GIDs, request writer GIDs)`` (bytes) of the
        service's clients now known in the node's graph
    :param on_error: ``on_error(text)`` for a failed repeat (logged by the node)
    :param clock: monotonic clock (tests)
    """

    def __init__(self, service, endpoints: Callable[[], tuple],
                 on_error: Callable[[str], None], clock=time.monotonic):
        self._send = service.send_response
        self._endpoints = endpoints
        self._on_error = on_error
        self._clock = clock
        self._first_seen: dict[bytes, float] = {}
        self._heap: list = []
        self._seq = itertools.count()
        self._cv = threading.Condition()
        self._closed = False
        self.sent = 0            # answers sent (first sends)
        self.scheduled = 0       # repeats scheduled
        self.repeated = 0        # repeats sent
        self._thread = threading.Thread(target=self._run, daemon=True, name='answer-repeats')
        self._thread.start()
        # the executor calls srv.send_response(response, header) after the callback: an
        # instance attribute shadows the method for this service only
        service.send_response = self.send

    def _young_reader(self) -> bool:
        now = self._clock()
        try:
            readers, writers = self._endpoints()
        except Exception as exc:     # a graph query failing must not lose the answer
            self._on_error(f'graph query failed ({exc}); answers repeated to be safe')
            return True
        with self._cv:
            seen = {g: self._first_seen.get(g, now) for g in [*readers, *writers]}
            self._first_seen = seen              # forget endpoints that left
        # a client whose request arrived but whose response reader the graph does not know
        # yet is the newest of all
        return (len(readers) < len(writers) or
                any(now - t < NEW_CLIENT_WINDOW_S for t in seen.values()))

    def send(self, response, header) -> None:
        """Send at once; schedule the repeats while a response reader is new."""
        self._send(response, header)
        try:
            if not self._young_reader():
                return
            now = self._clock()
            with self._cv:
                if self._closed:
                    return
                for d in REPEAT_DELAYS_S:
                    heapq.heappush(self._heap, (now + d, next(self._seq), response, header))
                    self.scheduled += 1
                self._cv.notify()
        finally:
            self.sent += 1       # counted once the decision is made (tests wait for it)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._closed and (not self._heap or
                                            self._heap[0][0] > self._clock()):
                    wait = self._heap[0][0] - self._clock() if self._heap else None
                    self._cv.wait(timeout=wait)
                if self._closed:
                    return
                _, _, response, header = heapq.heappop(self._heap)
            try:
                self._send(response, header)
                self.repeated += 1
            except Exception as exc:     # service destroyed meanwhile, context shut down
                with self._cv:
                    closed = self._closed
                if not closed:
                    self._on_error(f'repeating an answer failed: {type(exc).__name__}: {exc}')

    def close(self, timeout: float = 2.0) -> None:
        """Drop pending repeats and stop the thread (before the node is destroyed)."""
        with self._cv:
            self._closed = True
            self._heap.clear()
            self._cv.notify()
        self._thread.join(timeout=timeout)
