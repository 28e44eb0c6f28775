"""glider-target: send a target point to a running guidance node (service or topic), or a
waypoint mission to its follow_waypoints action (``--waypoints FILE``).

For the venv without ros2cli: the same as ``ros2 service call <ns>/set_target
glider_msgs/srv/SetTarget ...`` (default) or ``ros2 topic pub --once <ns>/target
geometry_msgs/msg/PointStamped ...`` (``--topic``). Coordinates are in ``--frame``: ``odom_ned``
(default; x north, y east, z depth, as in the thesis and the scenario files) or ``odom`` (ENU,
z up). Prints the guidance's answer; exit 0 if accepted, 1 if refused, 2 on bad arguments,
3 if no guidance answers within ``--timeout``. ``--waypoints FILE`` (a mission YAML or a
Slocum ``goto_l*.ma``, docs/MISSIONS.md) sends the mission as a goal; with ``--wait`` it
shows the feedback as the glider flies (a live line on a terminal, else a line every
``--every`` s) and prints the per-leg result (exit 0 if reached).
"""

from __future__ import annotations

import math
import re
import signal
import sys
import time

import rclpy
from geometry_msgs.msg import PointStamped
from glider_msgs.srv import SetTarget
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_namespace import validate_namespace

from glider_ros.cli.output import LiveLine, OneLineParser, finite, positive
from glider_ros.model.mission import load_mission
from glider_ros.model.outcome import Outcome
from glider_ros.model.params import GliderConfigError
from glider_ros.ros import qos

#: what argparse must read as a negative number, not an option (its own pattern has no
#: exponent: ``-1e12`` was taken for an unknown option)
_NEGATIVE = re.compile(r'^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$')


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-target X Y Z``."""
    summary = ' '.join(__doc__.split('\n\n')[0].split())  # the docstring's first paragraph
    ap = OneLineParser(prog='glider-target', description=summary)
    ap._negative_number_matcher = _NEGATIVE
    ap.add_argument('x', type=finite, nargs='?', help='m (north in odom_ned, east in odom)')
    ap.add_argument('y', type=finite, nargs='?', help='m (east in odom_ned, north in odom)')
    ap.add_argument('z', type=finite, nargs='?', help='m (depth in odom_ned, up in odom)')
    ap.add_argument('--waypoints', metavar='FILE',
                    help='send the waypoint mission of FILE (YAML or goto_l*.ma) to the '
                         'follow_waypoints action instead of one target')
    ap.add_argument('--wait', action='store_true',
                    help='with --waypoints: follow the feedback until the mission ends (a '
                         'live line on a terminal, else a line every --every s)')
    ap.add_argument('--every', type=positive, default=60.0, metavar='S',
                    help='with --wait and no terminal: a feedback line every S s of mission '
                         'time and at each new leg (default 60)')
    ap.add_argument('--frame', default='odom_ned', help='frame_id: odom_ned (default), odom or '
                    'wgs84 (x latitude deg, y longitude deg, z depth m; needs the datum)')
    ap.add_argument('--namespace', default='/glider', help='guidance namespace (default /glider)')
    ap.add_argument('--topic', action='store_true',
                    help='publish on <ns>/target instead of calling <ns>/set_target '
                         '(no answer: guidance logs a refusal)')
    ap.add_argument('--timeout', type=finite, default=30.0,
                    help='wall s to wait for the guidance node (default 30)')
    args = ap.parse_args(argv)
    plan = None
    if args.waypoints is not None:
        if args.x is not None:
            ap.error('give X Y Z or --waypoints FILE, not both')
        try:
            plan = load_mission(args.waypoints)
        except GliderConfigError as exc:
            ap.error(' '.join(str(exc).split()))
    elif args.z is None:
        ap.error('give X Y Z (or --waypoints FILE)')
    elif args.wait:
        ap.error('--wait goes with --waypoints')
    if args.timeout <= 0.0:
        ap.error(f'--timeout must be > 0 s, not {args.timeout:g}')
    if not args.namespace.startswith('/'):
        args.namespace = '/' + args.namespace
    try:
        validate_namespace(args.namespace)
    except Exception as exc:
        ap.error(f'--namespace {args.namespace!r}: '
                 + str(exc).strip().splitlines()[0].removeprefix('Invalid namespace: '))
    # Ctrl-C raises KeyboardInterrupt with the context still up, so that a waited-on goal
    # can still be cancelled (rclpy's own handler shuts the context down first)
    rclpy.init(args=['glider-target', '--ros-args', '-r', f'__ns:={args.namespace}'],
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('glider_target')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    msg = PointStamped()
    msg.header.frame_id = args.frame
    msg.header.stamp = node.get_clock().now().to_msg()
    if plan is None:
        msg.point.x, msg.point.y, msg.point.z = args.x, args.y, args.z
    deadline = time.monotonic() + args.timeout
    future = None  # of the set_target call, once sent
    try:
        if plan is not None:
            return _send_mission(node, executor, plan, args.timeout, args.wait, args.every)
        if args.topic:
            pub = node.create_publisher(PointStamped, 'target', qos.TARGET)
            while pub.get_subscription_count() == 0:
                if time.monotonic() > deadline:
                    print(f'glider-target: nobody subscribes {pub.topic_name}', file=sys.stderr)
                    return 3
                executor.spin_once(timeout_sec=0.1)
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.5)  # let the reliable sample go out
            print(f'published on {pub.topic_name}')
            return 0
        client = node.create_client(SetTarget, 'set_target')
        if not client.wait_for_service(timeout_sec=args.timeout):
            name = node.resolve_service_name('set_target')
            print(f'glider-target: no {name} service within {args.timeout:g} s '
                  '(is guidance running, in this ROS_DOMAIN_ID and namespace?)',
                  file=sys.stderr)
            return 3
        future = client.call_async(SetTarget.Request(target=msg))
        while not future.done():
            if time.monotonic() > deadline:
                print('glider-target: no answer from guidance', file=sys.stderr)
                return 3
            executor.spin_once(timeout_sec=0.1)
        answer = future.result()
        verdict = 'accepted' if answer.accepted else 'refused'
        print(f"{verdict}: {answer.message.removeprefix('target refused: ')}")
        return 0 if answer.accepted else 1
    except KeyboardInterrupt:
        print('glider-target: interrupted: no target sent' if future is None else
              'glider-target: interrupted before guidance answered: the target may still be '
              'taken', file=sys.stderr)
        return 130
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


class FeedbackLines:
    """The follow_waypoints feedback as the glider flies: a live line on stderr when it is a
    terminal (as glider-mission's progress), else a line on stdout every ``every`` s of
    mission time and at each new leg (it was one line per guidance period)."""

    def __init__(self, every: float) -> None:
        self.live = LiveLine()
        self.every = every
        self._next = -math.inf
        self._leg: int | None = None

    def show(self, fb: object) -> None:
        """Show one ``FollowWaypoints.Feedback``."""
        t = fb.header.stamp.sec + fb.header.stamp.nanosec * 1e-9
        text = (f't {t:7.0f} s  leg {fb.leg}  {fb.waypoint_name:<8} distance '
                f'{fb.distance:7.1f} m  bearing {math.degrees(fb.bearing):6.1f} deg  '
                f'ETA {fb.eta:6.0f} s')
        if self.live.enabled:
            self.live.show(text)
        elif t >= self._next or fb.leg != self._leg:
            print(text, flush=True)
            self._next, self._leg = t + self.every, fb.leg

    def done(self) -> None:
        """End the live line."""
        self.live.done()


def _send_mission(node: object, executor: SingleThreadedExecutor, plan: object,
                  timeout: float, wait: bool, every: float = 60.0) -> int:
    """Send ``plan`` to follow_waypoints; print the answer (and with ``wait`` the feedback
    and the result). Exit status as the module docstring."""
    from glider_msgs.action import FollowWaypoints
    from glider_msgs.msg import GuidanceStatus
    from rclpy.action import ActionClient

    from glider_ros.ros.waypoints_action import goal_from_plan, legs_text, outcome_text

    status: list[GuidanceStatus] = []
    # volatile: only statuses published from now on, none of the latched history (it is
    # thousands deep and, still arriving after the goal, gave the reason of an older goal)
    live = QoSProfile(depth=qos.STATUS.depth, reliability=qos.STATUS.reliability,
                      history=qos.STATUS.history, durability=DurabilityPolicy.VOLATILE)
    node.create_subscription(GuidanceStatus, 'guidance_status', status.append, live)
    client = ActionClient(node, FollowWaypoints, 'follow_waypoints',
                          feedback_sub_qos_profile=qos.FEEDBACK)
    if not client.wait_for_server(timeout_sec=timeout):
        print(f'glider-target: no {node.get_namespace().rstrip("/")}/follow_waypoints action '
              f'server within {timeout:g} s (is a 3d guidance running, in this ROS_DOMAIN_ID '
              'and namespace?)', file=sys.stderr)
        return 3
    goal = goal_from_plan(plan, None)
    # matched once a live status arrives (guidance publishes one per state it takes)
    end = time.monotonic() + 2.0
    while not status and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    seen = len(status)

    lines = FeedbackLines(every)

    shown: list[bool] = []  # once the answer is printed (feedback may come before it)

    def on_feedback(msg: FollowWaypoints.Impl.FeedbackMessage) -> None:
        if wait and shown:
            lines.show(msg.feedback)

    future = client.send_goal_async(goal, feedback_callback=on_feedback)
    deadline = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() > deadline:
            print('glider-target: no answer from guidance', file=sys.stderr)
            return 3
        executor.spin_once(timeout_sec=0.1)
    handle = future.result()
    if not handle.accepted:
        end = time.monotonic() + 2.0  # the reason is in the status published with it
        while time.monotonic() < end and not any(
                s.message.startswith('goal refused') for s in status[seen:]):
            executor.spin_once(timeout_sec=0.1)
        why = next((s.message for s in reversed(status[seen:]) if s.message.startswith(
            'goal refused')), 'goal rejected')
        print(f"refused: {why.removeprefix('goal refused: ')}")
        return 1
    accepted = f'accepted: {plan.name}, {len(goal.waypoints)} waypoints'
    if not wait:
        print(accepted)
        return 0
    # from the line on a Ctrl-C only sets a flag, and later ones are ignored to the exit:
    # raised as KeyboardInterrupt inside rclpy's take of a message (feedback every period),
    # it came out of spin_once as a RuntimeError ('Unable to convert call argument'), a
    # traceback and exit 1 (3 of 40 Ctrl-Cs), and a second Ctrl-C during the cancel or the
    # clean-up cut it short; one right after the line cancelled nothing (a CI run)
    interrupted: list[int] = []

    def on_sigint(signum: int, _frame: object) -> None:
        interrupted.append(signum)
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        print(accepted, flush=True)
        shown.append(True)
        result = handle.get_result_async()
        while not result.done() and not interrupted:
            executor.spin_once(timeout_sec=0.1)
        if interrupted:  # as ros2 action send_goal: Ctrl-C cancels the goal it waits on
            lines.done()
            cancel = handle.cancel_goal_async()
            end = time.monotonic() + 5.0
            while not cancel.done() and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.1)
            said = cancel.done() and len(cancel.result().goals_canceling) > 0
            print('glider-target: interrupted: ' + (
                'the mission is cancelled (the glider climbs to the surface and holds)'
                if said else 'the cancel was not acknowledged: the mission may still be '
                'flying'), file=sys.stderr)
            return 130
    finally:
        if not interrupted:
            signal.signal(signal.SIGINT, previous)
    lines.done()
    r = result.result().result
    print(f'result: {outcome_text(r)}: {r.message}')
    for line in legs_text(r, list(goal.names)):
        print(line)
    return 0 if r.outcome == Outcome.REACHED else 1


if __name__ == '__main__':
    sys.exit(main())
