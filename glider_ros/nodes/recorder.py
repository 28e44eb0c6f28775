"""Recorder node: writes the topics of the graph to a rosbag2-compatible MCAP bag.

Messages are taken as serialized CDR straight from the subscription handles in a loop
driven by a wait set (no executor, no deserialization): an executor-driven raw subscription
loses messages above about 5,000 msg/s on a small machine, this loop keeps up with well
over 10,000 msg/s (bench/bench_recorder.py). Topics are (re)discovered periodically; each
is subscribed with QoS matched to its publishers' offered QoS, which is stored in the bag.
SIGINT/SIGTERM finish the file and write metadata.yaml; after SIGKILL at most the last
``flush_period`` of messages is lost and ``glider-recover`` completes the remains.

What DDS reports lost on a subscription (the message-lost event: a sample the writer no longer
had when this reader asked for it) is counted per topic; so are the samples missing between
two taken from a topic's only writer (their publication sequence numbers jump), which DDS
does not report (the reader's own queue overflowed, a sample the transport dropped and never
resent). Per topic the larger of the two counts is said (throttled) and written into the
bag's metadata: custom_data ``messages_lost`` (total) and ``messages_lost_by_topic``
(``topic=n`` pairs, comma-separated). The node's services (the parameter services every rclpy
node offers: ``ros2 param list``) are answered from the same wait set. Once per wall second it
reports on ``/diagnostics`` (``recorder: bag``: messages per topic, lost ones, bytes), and
at once when a topic's first message is written.

Usage: ``glider-recorder [BAG] [--topics T ...] [--ros-args -p key:=value ...]``.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from types import FrameType
from typing import NoReturn

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import EventHandler, QoSMessageLostInfo, SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.service import Service
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription

from glider_ros.bag.msgdefs import MessageDefinitionError, action_part
from glider_ros.bag.qos import qos_to_dict, subscription_qos
from glider_ros.bag.writer import COMPRESSION, DEFAULT_MAX_BAG_SIZE, BagWriter
from glider_ros.cli.output import OneLineParser
from glider_ros.model.params import GliderConfigError
from glider_ros.ros import diagnostics, qos
from glider_ros.ros.node_params import (
    NodeParam,
    declare_node_parameters,
    init_ros,
    non_ros_args,
)
from glider_ros.ros.shutdown import destroy_nodes, exit_process

DEFAULT_EXCLUDED = ('/rosout', '/parameter_events')
LOST_LOG_PERIOD = 5.0  # s between two warnings about lost messages on one topic
_TAKE_BURST = 2000  # messages taken from one subscription before the others get a turn
#: s between looks for a topic's first message written (then /diagnostics goes out at once)
FIRST_MESSAGE_LOOK = 0.05
#: s the loop sleeps after it took messages: the next wake-up takes what came meanwhile (at
#: 1,000 periods/s about 60 messages) instead of one; the recorder's CPU per lockstep period
#: halves (aligned_3d: 0.33-0.42 -> 0.17-0.19 ms, bench/bench_graph.py). The queues (queue_depth)
#: hold seconds of messages, so nothing is lost; the bag is at most this much behind.
TAKE_PAUSE = 0.01


def import_message_type(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type``, or of an action's message
    ``pkg/action/Name_Part`` (``Name_FeedbackMessage``: its ``Impl.FeedbackMessage``)."""
    pkg, kind, name = type_name.split('/')
    module = importlib.import_module(f'{pkg}.{kind}')
    found = action_part(type_name)
    if found is None:
        return getattr(module, name)
    action = getattr(module, found[1])
    if found[2] == 'FeedbackMessage':
        return action.Impl.FeedbackMessage
    return getattr(action, found[2])


@dataclass
class _Recorded:
    subscription: Subscription
    msg_type: type
    channel: int
    lost_event: EventHandler | None = None
    lost: int = 0  # messages DDS reported lost on this subscription
    lost_said: float = -1e9  # monotonic time of the last warning
    #: whether the topic ever had several writers (then never checked for jumps again: the
    #: samples of writers that came or went between two discoveries interleave, and their
    #: numbers, close to each other (/diagnostics: every node's), read as jumps)
    shared: bool = False
    #: publication sequence number of the last sample taken (-1: none yet, or several
    #: writers); a writer re-created (a node restarted) starts lower and is followed once past
    last_sequence: int = -1
    missing: int = 0  # samples of the one writer missing between two taken
    missing_said: float = -1e9  # monotonic time of the last warning about them

    def lost_count(self) -> int:
        """Messages this topic lost: what DDS reported or, when more, the samples missing
        between two taken (each counts the other's losses between samples taken)."""
        return max(self.lost, self.missing)


class Recorder(Node):
    """Record topics from raw subscriptions into a bag directory.

    Parameters (ROS, read-only): ``bag`` (directory), ``topics`` (names, relative ones
    resolved in the node's namespace; none = every discovered topic except /rosout and
    /parameter_events), ``discovery_period`` (s), ``queue_depth`` (DDS reader queue per
    topic, messages), ``take_pause`` (s slept after a take, :data:`TAKE_PAUSE`),
    ``flush_period`` (s), ``max_bag_size`` (bytes per MCAP file), ``compression``
    (zstd|lz4|none), ``custom_data`` (``key=value`` strings for metadata.yaml).
    """

    def __init__(self, bag: str | None = None, topics: Sequence[str] | None = None) -> None:
        super().__init__('recorder')
        stamp = datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        # string arrays default to [''] (rclpy infers a type from the default; '' is skipped);
        # a wrong type (1 for a double) or an unknown key: GliderConfigError, one line
        values = declare_node_parameters(self, [NodeParam(*p) for p in (
                ('bag', bag or stamp, 'bag directory to create'),
                ('topics', list(topics or ['']), 'topics to record; none given: all'),
                ('discovery_period', 0.1, 's between looks for new topics', 0.01),
                ('queue_depth', 10000, 'DDS reader queue per topic (messages)', 1),
                ('take_pause', TAKE_PAUSE, 's slept after messages were taken, so that the next '
                 'wake-up takes a batch (0: every wake-up)', 0.0, 1.0),
                ('flush_period', 1.0, 's between chunk flushes (the loss bound on SIGKILL)', 0.0),
                ('max_bag_size', DEFAULT_MAX_BAG_SIZE,
                 'bytes per MCAP file before the next one is started', 1),
                ('compression', 'zstd', 'MCAP chunk compression: zstd, lz4 or none'),
                ('custom_data', [''], 'key=value strings for metadata.yaml custom_data'))])

        wanted = [t for t in values['topics'] if t]
        self._wanted = {self.resolve_topic_name(t) for t in wanted} or None
        self._discovery_period = float(values['discovery_period'])
        self._depth = int(values['queue_depth'])
        self._take_pause = float(values['take_pause'])
        #: wake-ups that took messages (with ``take_pause`` at most one per pause)
        self.takes = 0
        custom = dict(kv.split('=', 1) for kv in values['custom_data'] if '=' in kv)
        if values['compression'] not in COMPRESSION:
            raise GliderConfigError(f"parameter compression: {values['compression']!r} is not "
                                    f'one of {sorted(COMPRESSION)}')
        try:
            self.writer = BagWriter(
                values['bag'], compression=values['compression'],
                flush_period=float(values['flush_period']),
                max_bag_size=int(values['max_bag_size']), custom_data=custom)
        except (OSError, ValueError) as err:
            self.destroy_node()
            raise GliderConfigError(str(err)) from None
        self._recorded: dict[str, _Recorded] = {}
        self._skipped: set[str] = set()
        self._stop = False
        self._wait_set: _rclpy.WaitSet | None = None
        self._diagnostics = self.create_publisher(DiagnosticArray, diagnostics.TOPIC,
                                                  qos.DIAGNOSTICS)
        self._wall = Clock(clock_type=ClockType.SYSTEM_TIME)
        self.get_logger().info(f'recording into {self.writer.bag_dir}')

    def stop(self) -> None:
        """Ask :meth:`run` to return (safe from a signal handler)."""
        self._stop = True

    def discover(self) -> None:
        """Subscribe to topics that appeared since the last call."""
        for name, entry in self._recorded.items():
            # a writer matched again (after a stall longer than the discovery lease) goes on
            # with its own numbers: what it published meanwhile is missing
            if not entry.shared and self.count_publishers(name) > 1:
                entry.shared = True  # several sequences interleave: no jump is a loss now
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or name in self._skipped:
                continue
            if self._wanted is None and name in DEFAULT_EXCLUDED:
                continue
            if self._wanted is not None and name not in self._wanted:
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue  # only subscribers so far: wait for a publisher's offered QoS
            type_name = types[0]
            try:
                msg_type = import_message_type(type_name)
                offered = [i.qos_profile for i in infos]
                channel = self.writer.add_topic(
                    name, type_name, [qos_to_dict(q) for q in offered],
                    type_hash=str(infos[0].topic_type_hash))
            except (ImportError, AttributeError, ValueError, MessageDefinitionError) as err:
                self._skipped.add(name)
                self.get_logger().warning(f'not recording {name} ({type_name}): {err}')
                continue
            entry = _Recorded(None, msg_type, channel,  # type: ignore[arg-type]
                              shared=len(infos) > 1)
            events = SubscriptionEventCallbacks(
                message_lost=lambda info, e=entry, n=name: self._on_lost(n, e, info),
                use_default_callbacks=False)
            entry.subscription = self.create_subscription(
                msg_type, name, _unused_callback, subscription_qos(offered, self._depth),
                raw=True, event_callbacks=events)
            entry.lost_event = next(iter(entry.subscription.event_handlers), None)
            self._recorded[name] = entry
            self._wait_set = None
            self.get_logger().info(f'recording {name} ({type_name})')

    def _on_lost(self, name: str, entry: _Recorded, info: QoSMessageLostInfo) -> None:
        entry.lost = info.total_count
        now = time.monotonic()
        if now - entry.lost_said >= LOST_LOG_PERIOD:
            entry.lost_said = now
            self.get_logger().warning(f'{name}: DDS reports {entry.lost} message(s) lost '
                                      '(the writer no longer had them)')

    def _on_missing(self, name: str, entry: _Recorded, missing: int) -> None:
        entry.missing += missing
        now = time.monotonic()
        if now - entry.missing_said >= LOST_LOG_PERIOD:
            entry.missing_said = now
            self.get_logger().warning(f'{name}: {entry.missing} message(s) lost (missing '
                                      f'between two taken; DDS reported {entry.lost})')

    @property
    def lost(self) -> dict[str, int]:
        """Messages lost so far, per topic (only topics with a loss):
        :meth:`_Recorded.lost_count`."""
        return {name: e.lost_count() for name, e in self._recorded.items() if e.lost_count()}

    def _serve(self, srv: Service) -> None:
        """Answer one request of ``srv`` (what an executor does for a service)."""
        with srv.handle:
            taken = srv.handle.service_take_request(srv.srv_type.Request)
        if taken is None:
            return
        request, header = taken
        if request is None:
            return
        srv.send_response(srv.callback(request, srv.srv_type.Response()), header)

    def _take(self, entry: _Recorded) -> int:
        handle = entry.subscription.handle
        write = self.writer.write
        for n in range(_TAKE_BURST):
            taken = handle.take_message(entry.msg_type, True)
            if taken is None:
                return n
            data, info = taken
            write(entry.channel, data, info['received_timestamp'], info['source_timestamp'])
            sequence = info['publication_sequence_number']  # None: the middleware has none
            if not entry.shared and sequence is not None:  # one writer: a jump is a loss
                if entry.last_sequence >= 0 and sequence > entry.last_sequence + 1:
                    self._on_missing(entry.subscription.topic_name, entry,
                                     sequence - entry.last_sequence - 1)
                entry.last_sequence = max(entry.last_sequence, sequence)
        return _TAKE_BURST

    def spin_once(self, timeout: float) -> int:
        """Wait up to ``timeout`` (s) for messages, lost-message events and service requests;
        write the messages, count the losses, answer the requests; returns messages written."""
        entries = list(self._recorded.values())
        services = list(self.services)
        events = [e.lost_event for e in entries if e.lost_event is not None]
        if not entries and not services:
            time.sleep(timeout)
            return 0
        if self._wait_set is None:
            self._wait_set = _rclpy.WaitSet(len(entries), 0, 0, 0, len(services), len(events),
                                            self.context.handle)
        wait_set = self._wait_set
        wait_set.clear_entities()
        for entry in entries:
            wait_set.add_subscription(entry.subscription.handle)
        for srv in services:
            wait_set.add_service(srv.handle)
        for event in events:
            event.add_to_wait_set(wait_set)
        wait_set.wait(int(timeout * 1e9))
        ready = set(wait_set.get_ready_entities('subscription'))
        taken = 0
        for entry in entries:
            if entry.subscription.handle.pointer in ready:
                taken += self._take(entry)
        for event in events:
            if event.is_ready(wait_set):
                info = event.take_data()
                if info is not None:
                    event.callback(info)
        ready_services = set(wait_set.get_ready_entities('service'))
        for srv in services:
            if srv.handle.pointer in ready_services:
                self._serve(srv)
        return taken

    def publish_diagnostics(self) -> None:
        """One /diagnostics report (``recorder: bag``), stamped with the wall clock (the
        recorder runs no executor, so no /clock time source)."""
        size = sum(f.stat().st_size for f in self.writer.bag_dir.glob('*.mcap'))
        check = diagnostics.bag_status(str(self.writer.bag_dir), self.writer.counts, self.lost,
                                       size)
        hardware = self.get_namespace().strip('/') or 'glider'
        msg = DiagnosticArray(status=diagnostics.statuses(self.get_name(), hardware,
                                                          {'bag': check}))
        msg.header.stamp = self._wall.now().to_msg()
        self._diagnostics.publish(msg)

    def run(self) -> None:
        """Record until :meth:`stop` (or a shut-down context)."""
        next_discovery = next_report = next_look = 0.0
        written = 0  # topics with a message in the bag at the latest report
        while not self._stop and self.context.ok():
            now = time.monotonic()
            if now >= next_discovery:
                self.discover()
                next_discovery = now + self._discovery_period
            if now >= next_look:
                # a topic's first message is reported at once (a mission runner waits for
                # the recorder to have written every state topic before it sends the target)
                next_look = now + FIRST_MESSAGE_LOOK
                if sum(1 for n in self.writer.counts.values() if n) > written:
                    next_report = now
            if now >= next_report:
                written = sum(1 for n in self.writer.counts.values() if n)
                self.publish_diagnostics()
                next_report = now + diagnostics.PERIOD
            if self.spin_once(min(0.1, self._discovery_period)):
                self.takes += 1
                # let a batch gather (a wake-up per message costs the recorder twice the CPU)
                time.sleep(self._take_pause)
            self.writer.maybe_flush()

    def close(self) -> None:
        """Write what the subscriptions still hold, finish the bag and metadata.yaml."""
        for entry in self._recorded.values():
            while self._take(entry) == _TAKE_BURST:
                pass
        if self.context.ok():
            self.spin_once(0.0)  # the last lost-message events
        lost = self.lost
        custom = self.writer.summary.custom_data
        custom['messages_lost'] = str(sum(lost.values()))
        custom['messages_lost_by_topic'] = ','.join(f'{k}={v}' for k, v in sorted(lost.items()))
        self.writer.close()
        counts = ', '.join(f'{k}: {v}' for k, v in self.writer.counts.items())
        self.get_logger().info(f'bag {self.writer.bag_dir} closed ({counts or "no topics"}; '
                               f'{self.takes} takes)')


def _unused_callback(_msg: bytes) -> None:
    """Never called: the recorder takes messages from the handles itself."""


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = OneLineParser(prog='glider-recorder', description=__doc__.split('\n')[0])
    parser.add_argument('bag', nargs='?', help='bag directory to create (default: '
                        'rosbag2_<date>-<time>, or the `bag` parameter)')
    parser.add_argument('--topics', nargs='+', help='topics to record (default: all)')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> NoReturn:
    """Entry point of ``glider-recorder`` / ``ros2 run glider_ros recorder`` (ends the process:
    :func:`~glider_ros.ros.shutdown.exit_process`)."""
    argv = sys.argv if argv is None else argv
    try:
        args = _parse(non_ros_args(argv)[1:])
        init_ros(argv, signal_handler_options=SignalHandlerOptions.NO)
    except GliderConfigError as err:
        print(f'glider-recorder: refusing to start: {err}', file=sys.stderr)
        sys.exit(2)
    try:
        node = Recorder(args.bag, args.topics)
    except GliderConfigError as err:
        print(f'glider-recorder: refusing to start: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)

    def on_signal(_signum: int, _frame: FrameType | None) -> None:
        node.stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        node.run()
    finally:
        node.close()
        destroy_nodes([node])
        rclpy.try_shutdown()
    exit_process(0)


if __name__ == '__main__':
    main()
