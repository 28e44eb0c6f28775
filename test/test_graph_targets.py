"""Targets through the real graph: topic and service, refusals, re-targeting, a lost node."""

from __future__ import annotations

import math
import os
import re
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import pytest
import rclpy
from geometry_msgs.msg import PointStamped
from glider_msgs.msg import ActuatorCommand, GuidanceStatus
from glider_msgs.srv import SetTarget
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from glider_ros.model.scenario import load_scenario
from glider_ros.ros import qos
from glider_ros.ros.graph import Graph, missing, node_command

SCENARIO = load_scenario('aligned_3d')
UP_S = 90.0  # wall s for the nodes to come up on a loaded 2-core machine


def _cmd(node: str, *params: str, lockstep: bool = True) -> list[str]:
    return node_command(node, SCENARIO, '/glider', lockstep, 1.0, params)


@dataclass
class Client:
    """A test node in its own context on the leased domain."""

    context: Context
    node: Node
    executor: SingleThreadedExecutor
    status: list[GuidanceStatus] = field(default_factory=list)
    odom_t: list[float] = field(default_factory=list)

    def spin_once(self, timeout: float) -> None:
        self.executor.spin_once(timeout_sec=timeout)

    def spin_until(self, cond: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > deadline:
                pytest.fail(f'timed out waiting for {what}')
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, frame: str, x: float, y: float, z: float) -> SetTarget.Response:
        req = SetTarget.Request()
        req.target = _point(frame, x, y, z)
        future = self.cli.call_async(req)
        self.spin_until(future.done, 10.0, 'the set_target response')
        return future.result()


def _point(frame: str, x: float, y: float, z: float) -> PointStamped:
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = x, y, z
    return msg


@pytest.fixture
def client(ros_env: dict[str, str]) -> Iterator[Client]:
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('test_client', namespace='/glider', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    c = Client(context, node, executor)
    c.cli = node.create_client(SetTarget, 'set_target')
    c.pub = node.create_publisher(PointStamped, 'target', qos.TARGET)
    node.create_subscription(GuidanceStatus, 'guidance_status', c.status.append, qos.STATUS)
    node.create_subscription(Odometry, 'odom', lambda m: c.odom_t.append(
        m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), qos.STATE)
    yield c
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def _start_graph(graph: Graph, client: Client, rtf: str, *sim_params: str,
                 lockstep: bool = True) -> Graph:
    graph.start('simulator', _cmd('simulator', f'real_time_factor:={rtf}', *sim_params,
                                  lockstep=lockstep))
    for name in ('controller', 'guidance'):
        graph.start(name, _cmd(name, 'use_sim_time:=true', lockstep=lockstep))
    graph.wait_until(lambda: not missing(client.node, '/glider') and bool(client.status),
                     UP_S, 'the graph', client.spin_once)
    return graph


def _target_enu(st: GuidanceStatus) -> tuple[float, float, float]:
    return (st.target.point.x, st.target.point.y, st.target.point.z)


def test_topic_target_refusals_and_retarget(graph: Graph,
                                            client: Client) -> None:
    procs = _start_graph(graph, client, '20.0')  # paced lockstep: a mission in flight
    # refused before any mission: each with its reason, nothing starts
    for frame, p, reason in [
        ('map', (1.0, 2.0, 0.0), "frame 'map' is not accepted"),
        ('odom_ned', (math.nan, 2.0, 0.0), 'not finite'),
        ('odom_ned', (5000.0, 0.0, 0.0), 'outside operating_radius 2000 m'),
        ('odom_ned', (500.0, 60.0, 150.0), 'depth 150 m is outside [0, 100] m'),
    ]:
        answer = client.call(frame, *p)
        assert not answer.accepted
        assert reason in answer.message
    assert client.status[-1].mission_state == GuidanceStatus.STATE_IDLE

    # a target on the topic (ENU) starts the mission
    client.pub.publish(_point('odom', 60.0, 500.0, 0.0))
    client.spin_until(lambda: client.status[-1].mission_state == GuidanceStatus.STATE_TRANSIT,
                      10.0, 'the mission to start')
    assert _target_enu(client.status[-1]) == (60.0, 500.0, 0.0)
    client.spin_until(lambda: bool(client.odom_t) and client.odom_t[-1] > 20.0, 30.0,
                      'sim time to advance')

    # refusals mid-mission: service says why, topic logs one error, mission untouched
    t_before = client.odom_t[-1]
    answer = client.call('base_link', 1.0, 1.0, 0.0)
    assert not answer.accepted and "frame 'base_link'" in answer.message
    client.pub.publish(_point('odom', math.inf, 0.0, 0.0))
    procs['guidance'].wait_for_output('target refused: target (inf, 0.0, 0.0) is not finite',
                                      10.0)
    client.spin_until(lambda: client.odom_t[-1] > t_before + 10.0, 30.0, 'the mission to go on')
    last = client.status[-1]
    assert last.mission_state == GuidanceStatus.STATE_TRANSIT
    assert _target_enu(last) == (60.0, 500.0, 0.0)
    assert procs['guidance'].output().count('target refused: target (inf') == 1

    # re-targeting by the service re-plans from where the glider is
    answer = client.call('odom_ned', 400.0, 100.0, 0.0)
    assert answer.accepted and 're-planned' in answer.message
    client.spin_until(lambda: _target_enu(client.status[-1]) == (100.0, 400.0, -0.0),
                      10.0, 'the new target in the status')
    assert client.status[-1].mission_state == GuidanceStatus.STATE_TRANSIT
    for name, proc in procs.nodes.items():
        assert proc.proc.poll() is None, f'{name} died'


def _kill_mid_mission(graph: Graph, client: Client, name: str) -> Graph:
    """The graph in uncapped lockstep on a mission; node ``name`` SIGKILLed at t > 100 s."""
    procs = _start_graph(graph, client, '0.0')
    assert client.call('odom_ned', 500.0, 60.0, 0.0).accepted
    client.spin_until(lambda: bool(client.odom_t) and client.odom_t[-1] > 100.0, 60.0,
                      'sim time to pass 100 s')
    procs[name].proc.kill()
    procs[name].proc.wait(10.0)
    return procs


def test_controller_killed_mid_mission(graph: Graph,
                                       client: Client) -> None:
    procs = _kill_mid_mission(graph, client, 'controller')
    procs['simulator'].wait_for_output('actuators locked', 10.0)
    procs['guidance'].wait_for_output('controller lost', 10.0)
    # the simulator goes on (locked actuators, wall speed) and the run stops cleanly
    t_locked = client.odom_t[-1]
    client.spin_until(lambda: client.odom_t[-1] > t_locked + 1.0, 10.0,
                      'the simulator to keep stepping')
    assert procs['simulator'].output().count('actuators locked') == 1
    for name in ('simulator', 'guidance'):
        assert procs[name].proc.poll() is None, f'{name} died'
        assert procs[name].stop() == 0, procs[name].output()


def test_guidance_killed_mid_mission(graph: Graph,
                                     client: Client) -> None:
    """Guidance dies: the controller says so once (before the simulator's lockstep timeout)
    and flies the up glide; the simulator stops integrating at the surface and holds there;
    both stay up and stop cleanly."""
    procs = _kill_mid_mission(graph, client, 'guidance')
    procs['controller'].wait_for_output('guidance lost', 20.0)
    procs['simulator'].wait_for_output('glider at the surface', 60.0)
    found = re.search(r'at t = ([0-9.]+) s with no mission end', procs['simulator'].output())
    assert found, procs['simulator'].output()
    t_surface = float(found.group(1))
    # the client did not spin while it read the log: it has a backlog to take (load 15: 20 s
    # were not enough)
    client.spin_until(lambda: client.odom_t[-1] >= t_surface - 0.05, UP_S, 'the surfaced state')
    n = len(client.odom_t)
    client.spin_until(lambda: len(client.odom_t) >= n + 3, 10.0, 'the held state')
    assert max(client.odom_t[n - 1:]) == pytest.approx(t_surface, abs=0.05)  # not integrated
    assert procs['controller'].output().count('guidance lost') == 1
    assert 'actuators locked' not in procs['simulator'].output()  # lost before the lock
    for name in ('simulator', 'controller'):
        assert procs[name].proc.poll() is None, f'{name} died'
        assert procs[name].stop() == 0, procs[name].output()


def test_divergence_stops_integration(graph: Graph,
                                      client: Client) -> None:
    """A state outside max_speed is reported once and nothing further is integrated."""
    procs = _start_graph(graph, client, '0.0', 'max_speed:=0.35')
    assert client.call('odom_ned', 500.0, 60.0, 0.0).accepted
    procs['simulator'].wait_for_output('integration stopped', 30.0)
    log = procs['simulator'].output()
    assert log.count('diverged (speed') == 1 and 'max_speed 0.35' in log
    n = len(client.odom_t)
    client.spin_until(lambda: len(client.odom_t) >= n + 3, 10.0, 'the held state')
    held = client.odom_t[n:]
    assert max(held) == min(held)  # republished, not integrated
    assert procs['simulator'].proc.poll() is None


def test_service_call_as_soon_as_offered(graph: Graph,
                                         client: Client) -> None:
    """A client waiting for set_target (as ``ros2 service call`` does) calls the moment it is
    offered: guidance offers it only once it knows the glider's position, so it is accepted."""
    graph.start('simulator', _cmd('simulator'))
    client.spin_until(lambda: bool(client.odom_t), UP_S, 'the idle state')
    graph.start('guidance', _cmd('guidance'))
    client.spin_until(client.cli.service_is_ready, UP_S, 'the set_target service')
    answer = client.call('odom_ned', 500.0, 60.0, 0.0)
    assert answer.accepted, answer.message


@pytest.mark.parametrize('lockstep', [True, False], ids=['lockstep', 'real_time'])
def test_stalled_simulator_is_not_a_lost_controller(graph: Graph,
                                                    client: Client, lockstep: bool) -> None:
    """The simulator not scheduled for 1.5 controller timeouts (SIGSTOP): sim time stops and
    no command is due, so guidance must not report the controller lost, nor the simulator
    lock the actuators when it runs again (the command may be queued behind its timers)."""
    procs = _start_graph(graph, client, '20.0' if lockstep else '5.0',
                         lockstep=lockstep)
    assert f"), {'lockstep' if lockstep else 'real time'}, x" in procs['simulator'].output()
    assert client.call('odom_ned', 500.0, 60.0, 0.0).accepted
    client.spin_until(lambda: bool(client.odom_t) and client.odom_t[-1] > 10.0, 30.0,
                      'sim time to pass 10 s')
    sim = procs['simulator'].proc
    os.killpg(sim.pid, signal.SIGSTOP)
    try:
        resume = time.monotonic() + 3.0  # controller_timeout 2 s (default)
        client.spin_until(lambda: time.monotonic() > resume, 10.0, 'the stall')
    finally:
        os.killpg(sim.pid, signal.SIGCONT)
    t_resumed = client.odom_t[-1]
    client.spin_until(lambda: client.odom_t[-1] > t_resumed + 10.0, 30.0, 'the mission to go on')
    assert 'controller lost' not in procs['guidance'].output()
    assert 'actuators locked' not in procs['simulator'].output()


def test_real_time_never_integrates_an_old_command(graph: Graph, client: Client) -> None:
    """Real time at 10x with the controller stopped for 0.5 s (less than command_timeout):
    the simulator does not integrate on the held command for more than command_max_age
    periods (2), it waits; says once that it cannot keep x10; no lock; the mission goes on."""
    procs = _start_graph(graph, client, '10.0', lockstep=False)
    cmd_t: list[float] = []
    client.node.create_subscription(ActuatorCommand, 'actuator_cmd', lambda m: cmd_t.append(
        m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), qos.COMMAND)
    assert client.call('odom_ned', 500.0, 60.0, 0.0).accepted
    client.spin_until(lambda: bool(client.odom_t) and client.odom_t[-1] > 20.0, 30.0,
                      'sim time to pass 20 s')
    ctrl = procs['controller'].proc
    os.killpg(ctrl.pid, signal.SIGSTOP)
    try:
        stopped = time.monotonic()
        client.spin_until(lambda: time.monotonic() > stopped + 0.5, 5.0, 'the stop')
        last_cmd = max(cmd_t)
        t_during = client.odom_t[-1]
    finally:
        os.killpg(ctrl.pid, signal.SIGCONT)
    # command_max_age (2) periods, the step under way, and one for the probe: a controller
    # stopped between its deliveries leaves the probe one command behind the simulator
    assert t_during - last_cmd <= 0.1 * (2 + 1 + 1) + 1e-6, (t_during, last_cmd)
    t_resumed = client.odom_t[-1]
    client.spin_until(lambda: client.odom_t[-1] > t_resumed + 10.0, 30.0, 'the mission to go on')
    log = procs['simulator'].output()
    assert log.count('real time x10 not kept') == 1, log
    assert 'actuators locked' not in log
