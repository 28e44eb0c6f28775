"""Synthetic publisher for recorder tests and benchmarks.

``python -m glider_ros.bag.synthetic --rate HZ --count N`` publishes, per tick, one message on
each of ``/clock``, ``odom``, ``internal_state`` and ``actuator_cmd`` (reliable, keep-last
``--depth``) with contents that depend only on the tick number (:func:`tick_messages`), so a
test can rebuild every expected payload. It waits until every publisher is matched, prints
``ready``, publishes, waits for acknowledgements and prints one JSON line
``{"published": {topic: count}}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3
from glider_msgs.msg import ActuatorCommand, InternalState
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

TOPICS: dict[str, type] = {'/clock': Clock, 'odom': Odometry, 'internal_state': InternalState,
                           'actuator_cmd': ActuatorCommand}
SIM_STEP_NS = 50_000_000  # 20 Hz simulated


def _stamp(k: int) -> Time:
    ns = k * SIM_STEP_NS
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def tick_messages(k: int) -> dict[str, Any]:
    """The messages of tick ``k`` (relative topic names as in :data:`TOPICS`)."""
    stamp = _stamp(k)
    odom = Odometry()
    odom.header.stamp = stamp
    odom.header.frame_id = 'odom'
    odom.child_frame_id = 'base_link'
    odom.pose.pose.position.x = 0.01 * k
    odom.pose.pose.position.z = -0.001 * k
    odom.pose.pose.orientation.w = 1.0
    odom.twist.twist.linear.x = 0.3
    internal = InternalState()
    internal.header.stamp = stamp
    internal.header.frame_id = 'base_link_frd'
    internal.r_p = Vector3(x=1e-5 * k, y=0.0, z=0.05)
    internal.m_b = 1.0 + 1e-6 * k
    internal.m_b_dot = 1e-6
    cmd = ActuatorCommand()
    cmd.header.stamp = stamp
    cmd.header.frame_id = 'base_link_frd'
    cmd.u = Vector3(x=float(k % 7), y=0.0, z=0.0)
    cmd.u4 = -1e-4 * (k % 3)
    return {'/clock': Clock(clock=stamp), 'odom': odom, 'internal_state': internal,
            'actuator_cmd': cmd}


def main(argv: list[str] | None = None) -> None:
    """Entry point (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--rate', type=float, default=20.0, help='ticks per second (wall)')
    parser.add_argument('--count', type=int, default=100, help='ticks')
    parser.add_argument('--depth', type=int, default=1000, help='publisher history depth')
    parser.add_argument('--topics', nargs='+', default=list(TOPICS), help='subset')
    args = parser.parse_args(argv)
    rclpy.init()
    node = Node('synthetic', namespace='/glider')
    pubs = {t: node.create_publisher(TOPICS[t], t, QoSProfile(depth=args.depth))
            for t in args.topics}
    while any(p.get_subscription_count() == 0 for p in pubs.values()):
        time.sleep(0.01)
    print('ready', flush=True)
    counts = dict.fromkeys(args.topics, 0)
    t0 = time.perf_counter()
    for k in range(args.count):
        msgs = tick_messages(k)
        for topic, pub in pubs.items():
            pub.publish(msgs[topic])
            counts[topic] += 1
        pause = t0 + (k + 1) / args.rate - time.perf_counter()
        if pause > 0.0:
            time.sleep(pause)
    elapsed = time.perf_counter() - t0
    for pub in pubs.values():
        pub.wait_for_all_acked(Duration(seconds=10.0))
    print(json.dumps({'published': {pubs[t].topic_name: n for t, n in counts.items()},
                      'elapsed_s': elapsed}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main(sys.argv[1:])
