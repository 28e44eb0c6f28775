"""Waypoint missions through the real graph: glider-mission --mission against headless, and
the follow_waypoints action (feedback, refusal, preemption, cancel) with an rclpy action
client, every node a process on the leased domain."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PointStamped
from glider_msgs.action import FollowWaypoints
from glider_msgs.msg import GuidanceStatus
from glider_msgs.srv import SetTarget
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as Path_
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from glider_ros.bag.analysis import depth_bounds, load_series
from glider_ros.bag.reader import read_topics
from glider_ros.cli.analyze import main as analyze_main
from glider_ros.model.mission import apply_mission, load_mission
from glider_ros.model.outcome import Outcome, OutcomeReason
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.ros import qos
from glider_ros.ros.graph import Graph, executable, missing, node_command

REPO = Path(__file__).resolve().parent.parent
MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
TARGET = [sys.executable, '-m', 'glider_ros.cli.target']
SQUARE = REPO / 'config' / 'missions' / 'square_1km.yaml'
TOL_M = 0.05  # graph = headless (issue 14, as issue 5)
UP_S = 90.0
STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED = 4, 5, 6  # action_msgs/GoalStatus


#: a short two-waypoint mission on the navigator's estimate in a 0.1 m/s cross current,
#: surfacing at each waypoint (the full 1 km squares: README "Waypoint missions", measured)
SHORT = """mission:
  name: two_fixes
  scenario: crosscurrent_short_3d
  arrival_radius: 30.0
  dive_band: {d_min: 2.0, d_max: 20.0}
  surfacing: {rule: each_waypoint}
  limits: {mission_time: 3000.0}
  waypoints:
    - {north: 120.0, east: 0.0, name: A}
    - {north: 120.0, east: 80.0, name: B}
"""


def test_waypoint_mission_surfacing_at_each_graph_equals_headless(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    path = tmp_path / 'two_fixes.yaml'
    path.write_text(SHORT)
    plan = load_mission(path)
    ref = build_mission(apply_mission(load_scenario(plan.base), plan), plan=plan)
    headless = ref.run()
    kinds = [e.kind for e in headless.events]
    assert 'waypoint_retry' in kinds and kinds.count('waypoint_reached') == 2
    out = subprocess.run([*MISSION, '--mission', str(path), '--json', '--no-record',
                          '--logs', str(tmp_path), '--wall-limit', '600'],
                         env=ros_env, capture_output=True, text=True, timeout=700)
    assert out.returncode == 0, out.stderr + ''.join(
        p.read_text() for p in tmp_path.glob('*.log'))
    doc = json.loads(out.stdout)
    assert doc['stopped_by'] == 'complete' and doc['outcome'] == 'reached'
    assert set(doc['exit_codes']) == {'simulator', 'controller', 'guidance', 'navigator'}
    assert doc['samples'] == doc['samples_expected']
    assert doc['action_result']['outcome'] == 'reached'
    # feedback every guidance period of the mission (1 s), through the action
    assert abs(doc['feedback_messages'] - headless.metrics['sim_time_s']) <= 2
    graph_rows, ref_rows = doc['metrics']['waypoints'], headless.metrics['waypoints']
    assert len(graph_rows) == len(ref_rows) == 2
    for g, h in zip(graph_rows, ref_rows, strict=True):
        assert g['within_radius'] and g['name'] == h['name']
        assert abs(g['closest_approach_m'] - h['closest_approach_m']) < TOL_M, (g, h)
        np.testing.assert_allclose(g['closest_approach_point_ned'],
                                   h['closest_approach_point_ned'], atol=TOL_M)
        assert abs(g['reached_time_s'] - h['reached_time_s']) < 1e-6
        assert g['surfacings'] == h['surfacings'] >= 1  # surfaced at each, the same times
        np.testing.assert_allclose(g['surfacing_distances_m'], h['surfacing_distances_m'],
                                   atol=TOL_M)
    gm, hm = doc['metrics'], headless.metrics
    np.testing.assert_allclose(gm['surfacing_point_ned'], hm['surfacing_point_ned'], atol=TOL_M)
    # the action's closest approach per leg is the guidance's, sampled on its estimate
    np.testing.assert_allclose(doc['action_result']['closest_approach_m'],
                               ref.loop.guidance.closest, atol=TOL_M)


# ----------------------------------------------------------------------- the action

@dataclass
class ActionTester:
    """A test node with an action client in its own context on the leased domain."""

    context: Context
    node: Node
    executor: SingleThreadedExecutor
    feedback: list[FollowWaypoints.Feedback] = field(default_factory=list)
    status: list[GuidanceStatus] = field(default_factory=list)
    depth: list[float] = field(default_factory=list)

    def spin_until(self, cond: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > deadline:
                pytest.fail(f'timed out waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def send(self, goal: FollowWaypoints.Goal):  # -> ClientGoalHandle
        future = self.action.send_goal_async(goal, feedback_callback=lambda m:
                                             self.feedback.append(m.feedback))
        self.spin_until(future.done, 15.0, 'the goal response')
        return future.result()

    def result(self, handle, timeout: float = 240.0):
        future = handle.get_result_async()
        self.spin_until(future.done, timeout, 'the action result')
        return future.result()


def _goal(*points: tuple[float, float], frame: str = 'odom_ned', radius: float = 30.0,
          names: tuple[str, ...] = ()) -> FollowWaypoints.Goal:
    goal = FollowWaypoints.Goal()
    for x, y in points:
        p = PointStamped()
        p.header.frame_id = frame
        p.point.x, p.point.y = x, y
        goal.waypoints.append(p)
    goal.names = list(names)
    goal.arrival_radius = radius
    return goal


@pytest.fixture
def tester(ros_env: dict[str, str]) -> Iterator[ActionTester]:
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('test_action_client', namespace='/glider', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    t = ActionTester(context, node, executor)
    t.action = ActionClient(node, FollowWaypoints, 'follow_waypoints',
                            feedback_sub_qos_profile=qos.FEEDBACK)
    t.service = node.create_client(SetTarget, 'set_target')
    node.create_subscription(GuidanceStatus, 'guidance_status', t.status.append, qos.STATUS)
    node.create_subscription(Odometry, 'odom', lambda m: t.depth.append(
        -m.pose.pose.position.z), qos.STATE)
    yield t
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def _stamp(fb: FollowWaypoints.Feedback) -> float:
    return fb.header.stamp.sec + 1e-9 * fb.header.stamp.nanosec


def test_follow_waypoints_action(graph: Graph, tester: ActionTester, ros_env: dict[str, str],
                                 tmp_path: Path) -> None:
    sc = load_scenario('aligned_3d')
    for name in ('simulator', 'controller', 'guidance'):
        extra = ('real_time_factor:=0.0',) if name == 'simulator' else ()
        graph.start(name, node_command(name, sc, '/glider', True, 0.0, extra))
    graph.wait_until(lambda: not missing(tester.node, '/glider') and bool(tester.status)
                     and tester.action.server_is_ready(), UP_S, 'the graph',
                     lambda t: tester.executor.spin_once(timeout_sec=t))

    # a goal: feedback at the guidance rate (one per 1 s of sim time, in lockstep)
    first = tester.send(_goal((600.0, 0.0), (600.0, 600.0), names=('north', 'east')))
    assert first.accepted
    tester.spin_until(lambda: len(tester.feedback) >= 60, 120.0, '60 feedback messages')
    stamps = [_stamp(f) for f in tester.feedback]
    assert np.allclose(np.diff(stamps), sc.timing.guidance_period), np.diff(stamps)[:10]
    fb = tester.feedback[-1]
    assert (fb.leg, fb.waypoint_index, fb.waypoint_name) == (0, 0, 'north')
    assert 0.0 < fb.distance < 600.0 and abs(fb.bearing) < math.radians(5.0)
    assert fb.eta == pytest.approx(fb.distance / 0.2598, rel=0.01)

    # refused goals: rejected, the reason in the status message, the mission goes on
    for bad, why in ((_goal(), 'empty'), (_goal((math.nan, 0.0)), 'not finite'),
                     (_goal((100.0, 0.0), frame='map'), "frame 'map'"),
                     (_goal((5000.0, 0.0)), 'operating_radius')):
        n = len(tester.feedback)
        handle = tester.send(bad)
        assert not handle.accepted, why
        tester.spin_until(lambda why=why: any(why in s.message for s in tester.status[-20:]),
                          10.0,
                          f'the refusal {why}')
        tester.spin_until(lambda n=n: len(tester.feedback) > n + 3, 60.0, 'more feedback')
        assert tester.feedback[-1].waypoint_name == 'north'  # the mission in flight untouched

    # a newer goal preempts: the first ends aborted (cancelled), the second flies
    second = tester.send(_goal((300.0, 300.0), names=('second',), radius=0.0))
    assert second.accepted
    res = tester.result(first, 30.0)
    assert res.status == STATUS_ABORTED and res.result.message == 'preempted by a newer goal'
    assert (res.result.outcome, res.result.outcome_reason) == (Outcome.ABORTED,
                                                               OutcomeReason.CANCELLED)
    assert list(res.result.leg_waypoint) == [0] and math.isnan(res.result.reached_time[0])
    tester.spin_until(lambda: tester.feedback[-1].waypoint_name == 'second', 60.0,
                      'feedback of the second goal')

    # a target (set_target) is a one-waypoint mission: it preempts the goal in flight too
    req = SetTarget.Request()
    req.target.header.frame_id = 'odom_ned'
    req.target.point.x, req.target.point.y = 400.0, 300.0
    future = tester.service.call_async(req)
    tester.spin_until(future.done, 15.0, 'the set_target response')
    assert future.result().accepted, future.result().message
    res = tester.result(second, 30.0)
    assert res.status == STATUS_ABORTED and res.result.message == 'preempted by a new target'

    # cancel mid-leg: the glider climbs to the surface, the result says cancelled
    third = tester.send(_goal((0.0, 600.0), names=('third',)))
    assert third.accepted
    tester.spin_until(lambda: tester.feedback[-1].waypoint_name == 'third', 60.0,
                      'feedback of the third goal')
    n = len(tester.feedback)
    tester.spin_until(lambda: len(tester.feedback) > n + 30 and tester.depth[-1] > 20.0,
                      120.0, 'the glider under way')
    cancel = third.cancel_goal_async()
    tester.spin_until(cancel.done, 15.0, 'the cancel response')
    assert len(cancel.result().goals_canceling) == 1
    res = tester.result(third, 240.0)
    assert res.status == STATUS_CANCELED
    assert (res.result.outcome, res.result.outcome_reason) == (Outcome.ABORTED,
                                                               OutcomeReason.CANCELLED)
    # the result and the states travel on different topics: the states of the surfacing
    # may still be on their way (lockstep runs hundreds of samples a second)
    tester.spin_until(lambda: min(tester.depth[-20:]) <= sc.guidance.surface_depth + 0.5,
                      30.0, 'the states of the glider at the surface')
    # the status of that sample and the result travel on different topics: either first
    tester.spin_until(lambda: tester.status[-1].mission_state == GuidanceStatus.STATE_COMPLETE,
                      10.0, 'the COMPLETE status')
    assert tester.status[-1].outcome_reason == GuidanceStatus.REASON_CANCELLED

    # glider-target --waypoints: a mission file through the action (accepted, then refused)
    ok = tmp_path / 'one.yaml'
    ok.write_text('mission:\n  name: one\n  arrival_radius: 20.0\n  waypoints:\n'
                  '    - {north: 200.0, east: 600.0, name: home}\n')
    out = subprocess.run([*TARGET, '--waypoints', str(ok)], env=ros_env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout == 'accepted: one, 1 waypoints\n', out
    tester.spin_until(lambda: tester.status[-1].mission_state == GuidanceStatus.STATE_TRANSIT,
                      30.0, 'the mission of glider-target')
    far = tmp_path / 'far.yaml'
    far.write_text(ok.read_text().replace('north: 200.0', 'north: 4000.0'))
    out = subprocess.run([*TARGET, '--waypoints', str(far)], env=ros_env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 1 and out.stdout.startswith('refused: waypoint 0 (home)'), out
    assert 'operating_radius' in out.stdout

    # Ctrl-C of glider-target --waypoints --wait cancels the goal it waits on (as ros2 action
    # send_goal does; the goal flew on, unsaid, before)
    def interrupted(before: Callable[[], None], signals: int = 1) -> None:
        """Ctrl-C (``signals`` of them, 0.05 s apart) of a --wait of mission ``ok`` once
        ``before`` returned, then its end."""
        n = len(tester.status)
        waiting = subprocess.Popen([*TARGET, '--waypoints', str(ok), '--wait'], env=ros_env,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert waiting.stdout.readline() == 'accepted: one, 1 waypoints\n'
            before()
            for k in range(signals):
                time.sleep(0.05 * (k > 0))
                waiting.send_signal(signal.SIGINT)
            _, err = waiting.communicate(timeout=60)
        finally:
            if waiting.poll() is None:
                waiting.kill()
        assert waiting.returncode == 130 and 'the mission is cancelled' in err, err
        tester.spin_until(lambda: len(tester.status) > n
                          and tester.status[-1].mission_state == GuidanceStatus.STATE_COMPLETE
                          and tester.status[-1].outcome_reason
                          == GuidanceStatus.REASON_CANCELLED, 60.0, 'the cancelled mission')

    def replanned() -> None:
        # its goal re-plans the mission of glider-target above (a TRANSIT status still
        # arriving may be that one's)
        n = len(tester.status)
        tester.spin_until(lambda: any(s.mission_state == GuidanceStatus.STATE_TRANSIT
                                      and s.message.startswith('re-planned')
                                      for s in tester.status[n:]), 30.0, 'its mission')

    interrupted(replanned)
    # at once: a CI run's Ctrl-C came before the cancel was set up (exit 130, unsaid, the
    # mission flying on); the glider dives again from the surface
    interrupted(lambda: None)
    # Ctrl-C pressed again while the cancel goes out: still one line and 130 (a SIGINT inside
    # rclpy's take of a message, or in the cancel, was a RuntimeError traceback, exit 1)
    interrupted(lambda: None, signals=5)


def test_target_waypoints_bad_file_one_line(tmp_path: Path) -> None:
    bad = tmp_path / 'goto_l10.ma'
    bad.write_text('behavior_name=goto_list\n<start:b_arg>\nb_arg: wpt_units(enum) 0\n'
                   '<end:b_arg>\n<start:waypoints>\n-7032.0 4138.1\n<end:waypoints>\n')
    for argv, why in (([str(bad)], 'b_arg wpt_units: not supported'),
                      ([str(tmp_path / 'none.yaml')], 'cannot read')):
        out = subprocess.run([*TARGET, '--waypoints', *argv], capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 2 and out.stderr.count('\n') == 1 and why in out.stderr, out


def test_mission_runner_refuses_bad_mission_one_line(tmp_path: Path) -> None:
    for argv, why in ((['--mission', str(tmp_path / 'none.yaml')], 'cannot read'),
                      (['--mission', str(SQUARE), 'target_700_100_2d'], 'need a 3d scenario')):
        out = subprocess.run([*MISSION, *argv, '--no-record'], capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 2 and out.stderr.count('\n') == 1 and why in out.stderr, out


def test_hand_started_waypoint_mission_bag_has_its_waypoints(
        graph: Graph, tester: ActionTester, ros_env: dict[str, str], tmp_path: Path) -> None:
    """Nodes started by hand with a recorder of their own, the mission from glider-target
    --waypoints --wait, then glider-analyze BAG: the per-waypoint figures from the plan the
    guidance published on mission_legs (before, no waypoints at all: they reached the
    analysis only in glider-mission's custom_data), the plan on mission_path in odom ENU;
    the goal's dive band from the guidance's mission_info (before, no depth bounds: no band
    in the figures nor overshoot metrics)."""
    sc = load_scenario('aligned_3d')
    for name in ('simulator', 'controller', 'guidance'):
        extra = ('real_time_factor:=0.0',) if name == 'simulator' else ()
        graph.start(name, node_command(name, sc, '/glider', True, 0.0, extra))
    bag = tmp_path / 'bag'
    graph.start('recorder', [*executable('recorder'), str(bag), '--ros-args',
                             '-r', '__ns:=/glider'])

    def recorded(topic: str) -> bool:
        return any(i.node_name == 'recorder'
                   for i in tester.node.get_subscriptions_info_by_topic(topic))

    graph.wait_until(lambda: not missing(tester.node, '/glider') and tester.action.
                     server_is_ready() and all(recorded(f'/glider/{t}') for t in (
                         'odom', 'guidance_status', 'setpoint', 'mission_legs')),
                     UP_S, 'the graph and its recorder',
                     lambda t: tester.executor.spin_once(timeout_sec=t))
    mission = tmp_path / 'two.yaml'
    mission.write_text('mission:\n  name: two\n  arrival_radius: 25.0\n'
                       '  dive_band: {d_min: 2.0, d_max: 15.0}\n  waypoints:\n'
                       '    - {north: 90.0, east: 20.0, name: A}\n'
                       '    - {north: 90.0, east: 90.0, name: B}\n')
    out = subprocess.run([*TARGET, '--waypoints', str(mission), '--wait'], env=ros_env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out
    codes = graph.stop()
    assert codes['recorder'] == 0, codes
    analysis = tmp_path / 'analysis'
    assert analyze_main([str(bag), '--out', str(analysis)]) == 0
    metrics = json.loads((analysis / 'metrics.json').read_text())
    rows = metrics['waypoints']
    assert [r['name'] for r in rows] == ['A', 'B'], rows
    series = load_series(bag)
    assert depth_bounds(series) == (2.0, 15.0), series.custom_data
    assert metrics['depth_overshoot_m'] is not None and series.custom_data['model'] == '3d'
    assert all(r['within_radius'] and r['reached_time_s'] is not None for r in rows), rows
    assert [r['arrival_radius_m'] for r in rows] == [25.0, 25.0]
    assert (analysis / 'waypoints.png').is_file()
    path = read_topics(bag, ['/glider/mission_path'])['/glider/mission_path'].data
    poses = deserialize_message(path[-1], Path_).poses
    assert [(p.pose.position.x, p.pose.position.y) for p in poses] == [(20.0, 90.0),
                                                                       (90.0, 90.0)]
