"""Bursts of parallel ~/get_plan requests from several client processes (issue 15 item 11).

Each burst starts its clients as fresh processes, as mission scripts start.  Each makes an
rclpy context and node with a GetPlan client and subscriptions to ``~/plan_result`` (latched
QoS) and ``/diagnostics``, waits for the service like ROS clients do (``wait_for_service``),
then all clients fire their requests at once (``call_async``, behind a barrier).

Why a process per burst: Fast DDS builds a participant's GUID prefix from the host, the
process id and a participant id that is reused once a participant is deleted.  A process
that shuts its context down and makes a new one therefore gets the same endpoint GUIDs again.
The node's middleware may still be removing the old endpoints when the new ones, with the
same GUIDs, match.  Then every answer to that client is dropped: measured once in a CI run,
one client lost all 5 answers of 8 bursts in a row.  That is a different failure from the
first-answer race of a fresh client, which the node's repeats cover
(``rover_kinoplan/ros/answers.py``).  The node runs the slow test
planner, so one request per burst plans (until the coordinator cancels it) and the others are
answered BUSY (252) at once.  An answer is *lost* when its future never completes within a
generous wait although the node reported the request (its request counter on /diagnostics
and its ``~/plan_result``).

Used by ``test_lost_answers.py``; run alone to measure (the node as a subprocess: the real
``main()`` of ``slow_node.py``)::

    .venv/bin/python -m test.ros.bursts --bursts 10 [--node-log out/node.log]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import pathlib
import queue
import subprocess
import sys
import time

NS = '/rover_kinoplan'
HERE = pathlib.Path(__file__).resolve().parent
#: how long a client waits for its answers after the burst was fired [s] (generous: the BUSY
#: answers take milliseconds, the planning one comes after the coordinator's cancel)
ANSWER_WAIT_S = 60.0


def _client(domain_id: int, index: int, bursts: int, per_client: int, barrier, fired,
            answered, out, first_burst: int = 0) -> None:
    """One client process: ``bursts`` rounds from burst ``first_burst`` on, each in a fresh
    context; puts one dict per round on ``out``: ``{'client', 'burst', 'sent', 'lost' (goal
    stamps never answered), 'results_seen' (goal stamps seen on ~/plan_result)}``;
    ``{'error': text}`` on failure."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from nav_msgs.srv import GetPlan
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from rover_kinoplan.ros.conversions import status_values
    from rover_kinoplan.ros.spinning import Spinner
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    try:
        for b in range(first_burst, first_burst + bursts):
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain_id)
            node = rclpy.create_node(f'burst_client_{index}', context=ctx)
            seen = set()

            def on_result(m, seen=seen):
                seen.add(status_values(m).get('goal_stamp'))
            node.create_subscription(DiagnosticStatus, f'{NS}/plan_result', on_result, latched)
            node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: None, 10)
            cli = node.create_client(GetPlan, f'{NS}/get_plan')
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            spinner = Spinner(ex).start()
            try:
                reqs = []
                for k in range(per_client):
                    r = GetPlan.Request()
                    for p in (r.start, r.goal):
                        p.header.frame_id = 'map'
                        p.pose.orientation.w = 1.0
                    r.start.pose.position.x, r.start.pose.position.y = 1.5, 3.0
                    r.goal.pose.position.x, r.goal.pose.position.y = 3.5, 3.0
                    # unique per (burst, client, request), to match ~/plan_result
                    r.goal.header.stamp.sec = 1 + b * 10000 + index * 100 + k
                    reqs.append(r)
                # all clients start together, and each fires as soon as its wait_for_service
                # returns, as a client started by a mission script does
                barrier.wait(timeout=180.0)
                if not cli.wait_for_service(timeout_sec=240.0):
                    raise RuntimeError('get_plan never appeared')
                futs = [cli.call_async(r) for r in reqs]
                fired.wait(timeout=180.0)
                end = time.monotonic() + ANSWER_WAIT_S
                while time.monotonic() < end and not all(f.done() for f in futs):
                    time.sleep(0.05)
                answered.wait(timeout=180.0)   # the coordinator saw every result
                # results_seen is only reported (never asserted): a short grace for the
                # last plan_results is enough
                time.sleep(0.5)
                out.put({'client': index, 'burst': b, 'sent': len(reqs),
                         'lost': [f'{r.goal.header.stamp.sec}.000000000'
                                  for r, f in zip(reqs, futs) if not f.done()],
                         'results_seen': sorted(s for s in seen if s)})
            finally:
                spinner.stop()     # before the node is destroyed
                node.destroy_node()
                rclpy.try_shutdown(context=ctx)
    except Exception as exc:      # reported to the coordinator, which fails the run
        barrier.abort()
        out.put({'error': f'client {index}: {type(exc).__name__}: {exc}'})


class Control:
    """The coordinator's own node: reads the node's request counter on /diagnostics and
    cancels the running plan (the slow planner only ends when cancelled)."""

    def __init__(self, domain_id: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from std_srvs.srv import Trigger

        from rover_kinoplan.ros.conversions import NODE_NAME, status_values
        from rover_kinoplan.ros.spinning import Spinner
        self._status_values, self._trigger = status_values, Trigger
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node('burst_control', context=self.ctx)
        self.values: dict = {}

        def on_diag(m):
            for s in m.status:
                if s.name == NODE_NAME:
                    self.values = status_values(s)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
        self.cancel_cli = self.node.create_client(Trigger, f'{NS}/cancel')
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.spinner = Spinner(self.ex).start()

    def requests(self) -> int:
        """The node's request counter (every request answered so far), -1 before any."""
        return int(self.values.get('requests', -1))

    def cancel(self, timeout: float = 30.0) -> None:
        """Cancel the running plan, if any (repeated until a cancel answer arrives)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if not self.cancel_cli.wait_for_service(timeout_sec=5.0):
                continue
            fut = self.cancel_cli.call_async(self._trigger.Request())
            t = time.monotonic() + 5.0
            while time.monotonic() < t and not fut.done():
                time.sleep(0.02)
            if fut.done():
                return
        raise RuntimeError('~/cancel never answered')

    def close(self) -> None:
        import rclpy
        self.spinner.stop()        # before the node is destroyed
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _wait(pred, timeout: float, what: str, out=None, alive=None):
    """Poll ``pred``; RuntimeError after ``timeout`` [s], at once when a client reported an
    error on ``out`` (nothing else arrives there before the round ends) or the node died."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        if alive is not None and not alive():
            raise RuntimeError(f'the node exited while waiting for {what}')
        if out is not None:
            try:
                row = out.get_nowait()
            except queue.Empty:
                pass
            else:
                raise RuntimeError(row.get('error', f'unexpected client report {row}'))
        time.sleep(0.05)
    raise RuntimeError(f'timed out after {timeout} s waiting for {what}')


def run_bursts(domain_id: int, bursts: int = 10, clients: int = 4, per_client: int = 5,
               alive=None) -> dict:
    """Fire the bursts at the node already running on ``domain_id``; see the module docstring.

    :param alive: returns False when the node died (optional)
    :return: ``{'sent', 'lost' (list of goal stamps), 'per_burst' (lost count per burst),
        'no_result'
        (lost answers whose plan_result the client did not see either)}``
    :raises RuntimeError: when a client failed or the node stopped answering
    """
    sp = mp.get_context('spawn')
    barrier = sp.Barrier(clients + 1)
    out = sp.Queue()
    control = Control(domain_id)
    procs = []
    try:
        _wait(lambda: control.requests() >= 0, 120.0, "the node's /diagnostics")
        # Events are made per burst (an Event cannot be re-armed race-free across processes)
        fired = [sp.Event() for _ in range(bursts)]
        answered = [sp.Event() for _ in range(bursts)]
        rows, lost, per_burst = [], [], []
        base = control.requests()
        n = clients * per_client
        for b in range(bursts):
            # fresh client processes for every burst (module docstring); the last burst's
            # have reported and are shutting down
            for p in procs:
                p.join(timeout=30.0)
            batch = [sp.Process(target=_burst_client_main,
                                args=(domain_id, i, b, per_client, barrier, fired[b],
                                      answered[b], out), daemon=True)
                     for i in range(clients)]
            procs += batch
            for p in batch:
                p.start()
            barrier.wait(timeout=300.0)
            # every request of this burst reported (plan_result published) but the one that
            # plans: its BUSY siblings are answered at once
            _wait(lambda: control.requests() >= base + n - 1, 300.0, f'burst {b}: BUSY answers',
                  out, alive)
            fired[b].set()
            control.cancel()
            _wait(lambda: control.requests() >= base + n, 300.0,
                  f'burst {b}: the cancelled plan', out, alive)
            base += n
            answered[b].set()
            got = []
            while len(got) < clients:
                try:
                    row = out.get(timeout=ANSWER_WAIT_S + 60.0)
                except queue.Empty:
                    raise RuntimeError(f'burst {b}: a client never reported') from None
                if 'error' in row:
                    raise RuntimeError(row['error'])
                got.append(row)
            rows += got
            lb = [s for r in got for s in r['lost']]
            lost += lb
            per_burst.append(len(lb))
        seen = {s for r in rows for s in r['results_seen']}
        return {'sent': sum(r['sent'] for r in rows), 'lost': lost, 'per_burst': per_burst,
                'no_result': [s for s in lost if s not in seen],
                'repeated': int(control.values.get('answers_repeated', 0))}
    finally:
        barrier.abort()
        for p in procs:
            p.join(timeout=10.0)
            if p.is_alive():
                p.kill()
                p.join(timeout=5.0)
        control.close()


def _burst_client_main(domain_id, index, burst, per_client, barrier, fired, answered, out):
    """Process entry (spawn): one client for burst ``burst``, with that burst's events."""
    _client(domain_id, index, 1, per_client, barrier, fired, answered, out, first_burst=burst)


def start_slow_node(domain_id: int, log: pathlib.Path, extra_args=()) -> subprocess.Popen:
    """The node's real ``main()`` with the slow planner (``slow_node.py``) as a subprocess."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.pop('ROS_LOCALHOST_ONLY', None)
    return subprocess.Popen([sys.executable, str(HERE / 'slow_node.py'), '--ros-args', '-p',
                             'node.default_scenario:=fig5_slippery', *extra_args],
                            env=env, stdout=log.open('w'), stderr=subprocess.STDOUT)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--bursts', type=int, default=10)
    ap.add_argument('--clients', type=int, default=4)
    ap.add_argument('--per-client', type=int, default=5)
    ap.add_argument('--node-log', type=pathlib.Path, default=pathlib.Path('/tmp/burst_node.log'))
    args, extra = ap.parse_known_args(argv)
    from rover_kinoplan.ros.client import free_domain_id
    with free_domain_id() as d:
        proc = start_slow_node(d, args.node_log, extra)
        try:
            t0 = time.monotonic()
            r = run_bursts(d, args.bursts, args.clients, args.per_client,
                           alive=lambda: proc.poll() is None)
            print(f'lost: {r["lost"]}')
            print(f'{len(r["lost"])} of {r["sent"]} answers lost (per burst {r["per_burst"]}; '
                  f'{len(r["no_result"])} of them without a plan_result at the client; '
                  f'{r["repeated"]} answers repeated by the node); '
                  f'{time.monotonic() - t0:.0f} s')
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=20.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    log = args.node_log.read_text()
    print(f'node log: {log.count("failed to send response")} "failed to send response" lines')
    return 0


if __name__ == '__main__':
    sys.exit(main())
