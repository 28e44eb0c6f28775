"""One clock per graph: sim time by default in every node, one simulator per domain."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator

import pytest
import rclpy
from diagnostic_msgs.msg import KeyValue
from glider_msgs.action import FollowWaypoints
from nav_msgs.msg import Odometry
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock

from glider_ros.model.mission import load_mission
from glider_ros.model.scenario import config_dir
from glider_ros.ros import qos
from glider_ros.ros.clock_owner import CLAIM_TOPIC
from glider_ros.ros.waypoints_action import goal_from_plan

pytestmark = pytest.mark.graph

VEHICLE = config_dir() / 'slocum_3d.yaml'
SCENARIO = config_dir() / 'scenarios' / 'aligned_3d.yaml'
UP_S = 90.0  # wall s for a node to come up on a loaded 2-core machine


def _cmd(node: str, ns: str, *params: str) -> list[str]:
    """The node as the README starts it (no use_sim_time given unless in ``params``)."""
    return [sys.executable, '-m', f'glider_ros.nodes.{node}', '--ros-args', '-r',
            f'__ns:={ns}', '--params-file', str(VEHICLE), '--params-file', str(SCENARIO),
            *[p for q in params for p in ('-p', q)]]


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[Node]:
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)  # node.executor is this one (a weak reference)
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def _use_sim_time(probe: Node, name: str) -> bool:
    client = AsyncParameterClient(probe, name)
    assert client.wait_for_services(UP_S), f'{name} parameter services'
    future = client.get_parameters(['use_sim_time'])
    probe.executor.spin_until_future_complete(future, 10.0)
    return future.result().values[0].bool_value


def test_sim_time_by_default(node_process: Callable[..., object], probe: Node) -> None:
    """Started as the README shows, controller and guidance run on /clock; the simulator
    (its source) does not; an explicit use_sim_time:=false is kept."""
    node_process(_cmd('simulator', '/glider'), name='simulator')
    node_process(_cmd('controller', '/glider'), name='controller')
    node_process(_cmd('guidance', '/glider'), name='guidance')
    node_process(_cmd('controller', '/wall', 'use_sim_time:=false'), name='wall_controller')
    assert _use_sim_time(probe, '/glider/controller') is True
    assert _use_sim_time(probe, '/glider/guidance') is True
    assert _use_sim_time(probe, '/glider/simulator') is False
    assert _use_sim_time(probe, '/wall/controller') is False


def test_second_simulator_refuses_to_start(node_process: Callable[..., object],
                                           probe: Node) -> None:
    """A second simulator on the domain (another namespace) exits 2 with one line naming the
    fix, publishing nothing; the first goes on."""
    first = node_process(_cmd('simulator', '/glider'), name='simulator')
    odom: list[Odometry] = []
    probe.create_subscription(Odometry, '/glider2/odom', odom.append, qos.STATE)
    probe.create_subscription(Odometry, '/glider/odom', lambda _m: None, qos.STATE)
    first.wait_for_output('waiting for a mission', UP_S)
    second = node_process(_cmd('simulator', '/glider2'), name='simulator2')
    assert second.wait(UP_S) == 2
    out = second.output().strip().splitlines()
    refusals = [line for line in out if 'refusing' in line]
    assert len(refusals) == 1 and out[-1] == refusals[0], out
    assert refusals[0].startswith('glider-simulator: refusing to start: /clock is already '
                                  'published on ROS_DOMAIN_ID'), out
    assert 'its own ROS_DOMAIN_ID' in refusals[0]
    if len(out) == 1:  # found before it published anything (discovery within 1 s)
        assert '/glider/simulator' in refusals[0]
        probe.executor.spin_once(timeout_sec=0.5)
        assert not odom
    assert first.proc.poll() is None, first.output()


@pytest.mark.parametrize('older', [False, True], ids=['newer_claim', 'older_claim'])
def test_clock_claims_decide_who_stops(node_process: Callable[..., object], probe: Node,
                                       older: bool) -> None:
    """A /clock publisher that appears after the simulator's look (discovery too slow on a
    loaded machine) with its claim on /clock_owner: the simulator stops (exit 2, naming it)
    only if the claim is older than its own start; for a newer one it goes on, and says
    once, past the start window, that the domain has two clocks (it used to stop whenever
    another /clock appeared within 5 s of its start, the older simulator as often as not)."""
    sim = node_process(_cmd('simulator', '/glider'), name='simulator')
    sim.wait_for_output('waiting for a mission', UP_S)
    started = 0 if older else time.time_ns()
    probe.create_publisher(Clock, '/clock', qos.CLOCK)
    probe.create_publisher(KeyValue, CLAIM_TOPIC, qos.CLAIM).publish(
        KeyValue(key=probe.get_fully_qualified_name(), value=str(started)))
    if older:
        assert sim.wait(UP_S) == 2, sim.output()
        last = sim.output().strip().splitlines()[-1]
        assert last.startswith('glider-simulator: refusing to start: /clock is already '
                               'published on ROS_DOMAIN_ID'), last
        assert 'by /probe;' in last, last
    else:
        sim.wait_for_output('another /clock publisher appeared (/probe)', UP_S)
        assert sim.alive(), sim.output()


def _others(probe: Node) -> set[str]:
    return {name for name, _ns in probe.get_node_names_and_namespaces() if name != 'probe'}


def test_stopped_nodes_leave_the_domain_at_once(node_process: Callable[..., object],
                                                probe: Node) -> None:
    """A node process ends without the interpreter's teardown (shutdown.exit_process), but its
    nodes, their action servers and its DDS participant are destroyed first: once simulator
    and guidance (3D: the follow_waypoints server) stopped (SIGINT, exit 0), neither stays on
    the graph (not for the 20 s lease), and a simulator started next on the domain comes up
    instead of refusing the stopped one's /clock."""
    sim = node_process(_cmd('simulator', '/glider'), name='simulator')
    guidance = node_process(_cmd('guidance', '/glider'), name='guidance')
    deadline = time.monotonic() + UP_S
    while _others(probe) != {'simulator', 'guidance'} and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _others(probe) == {'simulator', 'guidance'}
    guidance.wait_for_output('waiting for a target', UP_S)
    sim.wait_for_output('simulator up', UP_S)
    # a goal in flight (its handle holds the action server: a server left undestroyed kept
    # the guidance's participant on the graph); refused until guidance has the simulator's
    # first odom ('no odom received yet'), which may come after both said they were up
    plan = load_mission(config_dir() / 'missions' / 'square_1km.yaml')
    action = ActionClient(probe, FollowWaypoints, '/glider/follow_waypoints')
    assert action.wait_for_server(UP_S)
    deadline = time.monotonic() + UP_S
    while True:
        future = action.send_goal_async(goal_from_plan(plan, None))
        probe.executor.spin_until_future_complete(future, UP_S)
        handle = future.result()
        assert handle is not None
        if handle.accepted or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert handle.accepted, guidance.output()
    assert sim.stop() == 0, sim.output()
    assert guidance.stop() == 0, guidance.output()
    gone = time.monotonic() + 3.0
    while _others(probe) and time.monotonic() < gone:
        time.sleep(0.05)
    assert not _others(probe), 'stopped nodes still on the graph'
    assert probe.count_publishers('/clock') == 0
    second = node_process(_cmd('simulator', '/glider'), name='simulator2')
    second.wait_for_output('waiting for a mission', UP_S)
    assert second.alive(), second.output()
