"""glider-replay: republish a bag on its topics with the recorded QoS and timing.

The stored CDR bytes are published as they are (rclpy ``Publisher.publish(bytes)``), in
receive-time order, spaced as they were received divided by ``--rate``; ``/clock`` is a
recorded topic like the others, so nodes on sim time follow the replay.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from collections.abc import Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from glider_ros.bag import reader
from glider_ros.bag.metadata import QosDict
from glider_ros.bag.qos import dict_to_qos
from glider_ros.nodes.recorder import import_message_type

_PROGRESS_PERIOD = 0.5  # s between progress lines


def publisher_qos(offered: Sequence[QosDict], depth: int) -> QoSProfile:
    """Re-offer the recorded QoS: reliable / transient-local only if every recorded
    publisher was; keep-last at least ``depth``."""
    profiles = [dict_to_qos(q, depth) for q in offered] or [QoSProfile(depth=depth)]
    qos = profiles[0]
    if any(p.reliability != ReliabilityPolicy.RELIABLE for p in profiles):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if any(p.durability != DurabilityPolicy.TRANSIENT_LOCAL for p in profiles):
        qos.durability = DurabilityPolicy.VOLATILE
    return qos


def _wait_for_subscribers(node: Node, publishers: Sequence[Publisher], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() == 0 for p in publishers):
        if time.monotonic() > deadline:
            missing = [p.topic_name for p in publishers if p.get_subscription_count() == 0]
            node.get_logger().warning(f'no subscriber after {timeout} s on {missing}')
            return False
        time.sleep(0.02)
    return True


def replay(node: Node, bag: str, rate: float = 1.0, topics: Sequence[str] | None = None,
           depth: int = 1000, delay: float = 0.0, wait_subscribers: float = 0.0,
           progress: bool = True) -> int:
    """Publish the bag's messages; returns how many were published."""
    if rate <= 0.0:
        raise ValueError('rate must be > 0')
    recorded = reader.topics(bag)
    names = [t for t in recorded if topics is None or t in topics]
    unknown = sorted(set(topics or ()) - set(recorded))
    if unknown:
        raise ValueError(f'topics not in {bag}: {unknown}')
    pubs = {name: node.create_publisher(
        import_message_type(recorded[name].type), name,
        publisher_qos(recorded[name].offered_qos_profiles, depth)) for name in names}
    if wait_subscribers > 0.0:
        _wait_for_subscribers(node, list(pubs.values()), wait_subscribers)
    if delay > 0.0:
        time.sleep(delay)
    info = reader.summary(bag)
    total = sum(recorded[n].message_count for n in names)
    span = info.duration_ns * 1e-9
    t_bag0 = info.starting_time_ns
    messages = reader.iter_messages(bag, names)
    first = next(messages, None)
    wall0 = time.perf_counter()  # the schedule starts once the first message is at hand
    next_report = wall0
    count = 0
    for msg in itertools.chain([first] if first else [], messages):
        due = wall0 + (msg.log_time_ns - t_bag0) * 1e-9 / rate
        pause = due - time.perf_counter()
        if pause > 0.0:
            time.sleep(pause)
        pubs[msg.topic].publish(msg.data)
        count += 1
        now = time.perf_counter()
        if progress and now >= next_report:
            t_rel = (msg.log_time_ns - t_bag0) * 1e-9
            sys.stderr.write(f'\r[replay] {t_rel:8.1f} / {span:.1f} s  '
                             f'{count} / {total} messages ')
            sys.stderr.flush()
            next_report = now + _PROGRESS_PERIOD
    for pub in pubs.values():  # reliable readers get everything before we leave
        pub.wait_for_all_acked(Duration(seconds=5.0))
    if progress:
        sys.stderr.write(f'\r[replay] done: {count} messages in '
                         f'{time.perf_counter() - wall0:.1f} s\n')
    return count


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='glider-replay', description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--rate', type=float, default=1.0, help='speed factor (default 1)')
    parser.add_argument('--topics', nargs='+', help='only these topics')
    parser.add_argument('--delay', type=float, default=1.0,
                        help='s to wait after creating the publishers (discovery)')
    parser.add_argument('--wait-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S s until every topic has a subscriber')
    parser.add_argument('--queue-depth', type=int, default=1000,
                        help='publisher history depth (messages)')
    parser.add_argument('--quiet', action='store_true', help='no progress line')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``glider-replay``."""
    argv = sys.argv if argv is None else argv
    args = _parse(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = Node('replay')
    try:
        replay(node, args.bag, args.rate, args.topics, args.queue_depth, args.delay,
               args.wait_subscribers, not args.quiet)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
