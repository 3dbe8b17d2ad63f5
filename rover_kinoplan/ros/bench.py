"""Benchmarks of the ROS layer: service overhead, terrain ingest, node start time.

``python -m rover_kinoplan.ros.bench [--prefix out/prefix] [--repeats N] [--json]``

- ``service``: round trip of ``~/get_plan`` minus the planner's own planning time (and the
  part of it spent inside the node: set-up, conversions, publishing), for a
  request rejected by validation (no planning at all) and for a real plan on a 6 m x 6 m
  flat terrain (in-process node, real planner, median of N);
- ``ingest``: decoding (:func:`~rover_kinoplan.ros.conversions.cloud_to_arrays`) and terrain
  building (:func:`~rover_kinoplan.terrain.build_terrain`) of organised 500 x 500 and
  2000 x 2000 clouds, plus 500 x 500 end to end over the topic;
- ``startup`` (needs ``--prefix``): start of the installed ``planner_node`` until
  ``~/get_plan`` answers, cold (no bytecode caches in the prefix) and warm (second start).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
import pathlib

import numpy as np


def _median(xs):
    return float(statistics.median(xs)) if xs else float('nan')


def bench_service(repeats: int, domain_id: int) -> list[dict]:
    """Service overhead with an in-process node and client."""
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.parameter import Parameter

    from rover_kinoplan.ros import conversions as cv
    from rover_kinoplan.ros.client import request_plan
    from rover_kinoplan.ros.node import PlannerNode
    from rover_kinoplan.ros.spinning import Spinner
    from rover_kinoplan.types import Pose2D

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = PlannerNode(context=ctx, parameter_overrides=[
        Parameter('node.default_scenario', value='')])
    ex = MultiThreadedExecutor(num_threads=6, context=ctx)
    ex.add_node(node)
    spinner = Spinner(ex).start()
    out = []
    try:
        if not node.terrain.on_cloud(cv.grid_to_cloud(np.zeros((61, 61)), 0.1)):
            raise RuntimeError('flat bench terrain rejected')
        cases = {'validation_only': (Pose2D(float('nan'), 3.0, 0.0), Pose2D(3.5, 3.0, 0.0)),
                 'flat_2m_plan': (Pose2D(1.5, 3.0, 0.0), Pose2D(3.5, 3.0, 0.0))}
        for name, (s, g) in cases.items():
            first = request_plan(domain_id, s, g, 300.0)  # planner set-up (+ compile if cold)
            trips, plans, in_node = [], [], []
            for _ in range(repeats):
                r = request_plan(domain_id, s, g, 300.0)
                trips.append(r['elapsed_s'])
                in_node.append(r['result']['node_time_s'])
                plans.append(r['result']['planning_time_s'] if r['result']['error_code'] in
                             (0, 207, 208) else 0.0)
            over = [t - p for t, p in zip(trips, plans)]
            node_over = [n - p for n, p in zip(in_node, plans)]
            out.append({'bench': 'ros_service', 'case': name, 'runs': repeats,
                        'error_code': r['result']['error_code'],
                        'first_round_trip_s': first['elapsed_s'],
                        'round_trip_s': _median(trips), 'planning_time_s': _median(plans),
                        'overhead_s': _median(over), 'overhead_max_s': max(over),
                        'in_node_overhead_s': _median(node_over)})
    finally:
        node.stop_planning(5.0)
        spinner.stop()               # before the node is destroyed
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return out


def bench_ingest(repeats: int) -> list[dict]:
    """Decode + build times of organised clouds."""
    from rover_kinoplan.config import TerrainConfig
    from rover_kinoplan.ros import conversions as cv
    from rover_kinoplan.terrain import build_terrain

    out = []
    for n in (500, 2000):
        ii, jj = np.mgrid[0:n, 0:n]
        z = 0.3 * np.sin(jj * 0.02) + 0.2 * np.cos(ii * 0.015)
        msg = cv.grid_to_cloud(z, 0.1)
        limits = cv.CloudLimits(frame='map', bin_resolution=0.1, max_cells=n * n)
        dec = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            arr = cv.cloud_to_arrays(msg, limits)
            dec.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        build_terrain(arr.elevation, arr.resolution, arr.origin,
                      config=TerrainConfig(max_cells=max(n * n, TerrainConfig().max_cells)))
        build = time.perf_counter() - t0
        out.append({'bench': 'ros_ingest', 'case': f'{n}x{n}', 'cells': n * n,
                    'message_mb': len(msg.data) / 1e6, 'decode_s': _median(dec),
                    'build_terrain_s': build, 'total_s': _median(dec) + build})
    return out


def bench_topic_ingest(domain_id: int) -> dict:
    """500 x 500 cloud published on ~/terrain until the node swapped it in."""
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import PointCloud2

    from rover_kinoplan.ros import conversions as cv
    from rover_kinoplan.ros.node import PlannerNode
    from rover_kinoplan.ros.spinning import Spinner

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = PlannerNode(context=ctx, parameter_overrides=[
        Parameter('node.default_scenario', value='')])
    pub_node = rclpy.create_node('bench_terrain_pub', context=ctx)
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = pub_node.create_publisher(PointCloud2, '/rover_kinoplan/terrain', qos)
    ex = MultiThreadedExecutor(num_threads=4, context=ctx)
    ex.add_node(node)
    ex.add_node(pub_node)
    spinner = Spinner(ex).start()
    try:
        while pub.get_subscription_count() == 0:
            time.sleep(0.01)
        ii, jj = np.mgrid[0:500, 0:500]
        msg = cv.grid_to_cloud(0.3 * np.sin(jj * 0.02), 0.1)
        c = node.terrain.counters
        t0 = time.perf_counter()
        pub.publish(msg)
        while c.accepted + c.rejected == 0:
            time.sleep(0.005)
        total = time.perf_counter() - t0
        return {'bench': 'ros_ingest', 'case': '500x500 over ~/terrain', 'cells': 250000,
                'accepted': c.accepted == 1, 'publish_to_swap_s': total,
                'in_callback_s': c.last_ingest_s}
    finally:
        spinner.stop()               # before the nodes are destroyed
        pub_node.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _start_once(prefix: pathlib.Path, domain_id: int) -> tuple[float, float]:
    """Start the installed node; return (s until ~/get_plan is discovered, s until the
    first request is answered)."""
    import rclpy
    from nav_msgs.srv import GetPlan
    from rclpy.executors import SingleThreadedExecutor

    from rover_kinoplan.ros.client import make_request, prefix_env
    from rover_kinoplan.ros.spinning import Spinner
    from rover_kinoplan.types import Pose2D

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = rclpy.create_node('bench_start_client', context=ctx)
    cli = node.create_client(GetPlan, '/rover_kinoplan/get_plan')
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    spinner = Spinner(ex).start()
    exe = prefix / 'lib' / 'rover_kinoplan' / 'planner_node'
    t0 = time.perf_counter()
    proc = subprocess.Popen([str(exe), '--ros-args', '-p', 'node.default_scenario:=""'],
                            env=prefix_env(prefix, domain_id), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        while not cli.service_is_ready():
            if proc.poll() is not None or time.perf_counter() - t0 > 120:
                raise RuntimeError('node did not come up')
            time.sleep(0.002)
        ready = time.perf_counter() - t0
        # a request rejected by validation: answered without planning
        fut = cli.call_async(make_request(Pose2D(float('nan'), 0.0, 0.0), Pose2D(1, 1, 0)))
        while not fut.done():
            time.sleep(0.002)
        return ready, time.perf_counter() - t0
    finally:
        proc.send_signal(2)
        proc.wait(timeout=30)
        spinner.stop()               # before the node is destroyed
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def bench_startup(prefix: pathlib.Path, domain_id: int, repeats: int) -> list[dict]:
    """Cold (bytecode caches removed) and warm starts of the installed node."""
    for d in prefix.rglob('__pycache__'):
        shutil.rmtree(d, ignore_errors=True)
    cold = _start_once(prefix, domain_id)
    warm = [_start_once(prefix, domain_id) for _ in range(repeats)]
    return [{'bench': 'ros_startup', 'case': 'cold', 'start_to_service_s': cold[0],
             'start_to_first_answer_s': cold[1]},
            {'bench': 'ros_startup', 'case': 'warm', 'runs': repeats,
             'start_to_service_s': _median([w[0] for w in warm]),
             'start_to_first_answer_s': _median([w[1] for w in warm])}]


def main(argv=None) -> int:
    """Run the benchmarks and print one line (or JSON object) per case."""
    ap = argparse.ArgumentParser(prog='python -m rover_kinoplan.ros.bench')
    ap.add_argument('--prefix', type=pathlib.Path, default=None,
                    help='install prefix for the start-up benchmark')
    ap.add_argument('--repeats', type=int, default=5)
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--only', choices=('service', 'ingest', 'startup'), default=None)
    args = ap.parse_args(argv)
    from rover_kinoplan.ros.client import free_domain_id
    rows = []
    with free_domain_id() as d:
        if args.only in (None, 'ingest'):
            rows += bench_ingest(args.repeats)
            rows.append(bench_topic_ingest(d))
        if args.only in (None, 'service'):
            rows += bench_service(args.repeats, d)
        if args.only in (None, 'startup') and args.prefix is not None:
            rows += bench_startup(args.prefix.resolve(), d, args.repeats)
    for r in rows:
        print(json.dumps(r) if args.json else
              ', '.join(f'{k}={v:.4g}' if isinstance(v, float) else f'{k}={v}'
                        for k, v in r.items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
