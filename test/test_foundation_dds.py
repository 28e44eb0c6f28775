"""glider_msgs over real DDS between processes, each test in its own leased domain.

Run as a script, this file is the peer program: ``python test_foundation_dds.py ROLE ARGS``.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import pytest

N_STATES = 50
STATE_TOPIC = 'internal_state'
SERVICE = 'set_target'
TIMEOUT = 30.0  # s, for discovery and delivery on a loaded 2-core machine


def expected_state(i: int) -> dict[str, float]:
    """Field values of the i-th InternalState the publisher sends (SI, body FRD)."""
    return {'r_p': [0.001 * i, -0.002 * i, 0.05], 'r_p_dot': [1e-4 * i, 0.0, -1e-4],
            'm_b': 0.3 + 1e-3 * i, 'm_b_dot': -1e-5 * i, 'm_0': 0.05 - 1e-4 * i}


# ---------------------------------------------------------------- peer programs (processes)

def _node(name: str):  # -> rclpy Node (imported in the peer only)
    import rclpy

    rclpy.init()
    return rclpy.create_node(name)


def _state_qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=N_STATES, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def peer_publisher() -> int:
    """Publish N_STATES InternalState messages once a subscriber matched; run until SIGINT."""
    import rclpy
    from glider_msgs.msg import InternalState
    from rclpy.duration import Duration
    from rclpy.executors import ExternalShutdownException

    node = _node('state_publisher')
    pub = node.create_publisher(InternalState, STATE_TOPIC, _state_qos())
    deadline = time.monotonic() + TIMEOUT
    while pub.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            print('no subscriber matched', flush=True)
            return 1
        rclpy.spin_once(node, timeout_sec=0.05)
    for i in range(N_STATES):
        e = expected_state(i)
        msg = InternalState()
        msg.header.stamp.sec = i
        msg.header.frame_id = 'base_link_frd'
        msg.r_p.x, msg.r_p.y, msg.r_p.z = e['r_p']
        msg.r_p_dot.x, msg.r_p_dot.y, msg.r_p_dot.z = e['r_p_dot']
        msg.m_b, msg.m_b_dot, msg.m_0 = e['m_b'], e['m_b_dot'], e['m_0']
        pub.publish(msg)
    acked = pub.wait_for_all_acked(Duration(seconds=TIMEOUT))
    print(json.dumps({'acked': acked}), flush=True)
    try:  # stay discoverable until stopped
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    rclpy.try_shutdown()
    return 0 if acked else 1


def peer_subscriber() -> int:
    """Receive N_STATES InternalState messages and print them as JSON lines."""
    import rclpy
    from glider_msgs.msg import InternalState

    node = _node('state_subscriber')
    got: list[dict] = []

    def on_state(m: InternalState) -> None:
        got.append({'i': m.header.stamp.sec, 'frame_id': m.header.frame_id,
                    'r_p': [m.r_p.x, m.r_p.y, m.r_p.z],
                    'r_p_dot': [m.r_p_dot.x, m.r_p_dot.y, m.r_p_dot.z],
                    'm_b': m.m_b, 'm_b_dot': m.m_b_dot, 'm_0': m.m_0})

    node.create_subscription(InternalState, STATE_TOPIC, on_state, _state_qos())
    deadline = time.monotonic() + TIMEOUT
    while len(got) < N_STATES and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    for row in got:
        print(json.dumps(row), flush=True)
    rclpy.try_shutdown()
    return 0 if len(got) == N_STATES else 1


def peer_listener() -> int:
    """Listen on STATE_TOPIC until SIGINT; print how many messages and publishers it saw."""
    import rclpy
    from glider_msgs.msg import InternalState
    from rclpy.executors import ExternalShutdownException

    node = _node('stray_listener')
    seen = {'messages': 0, 'publishers': 0}

    def on_state(_: InternalState) -> None:
        seen['messages'] += 1

    node.create_subscription(InternalState, STATE_TOPIC, on_state, _state_qos())
    print('listening', flush=True)
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.05)
            seen['publishers'] = max(seen['publishers'], node.count_publishers(STATE_TOPIC))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    print(json.dumps(seen), flush=True)
    rclpy.try_shutdown()
    return 0


def peer_server() -> int:
    """Serve SetTarget: accept odom (ENU) and odom_ned (NED, converted), refuse others."""
    import rclpy
    from glider_msgs.srv import SetTarget
    from rclpy.executors import ExternalShutdownException

    node = _node('target_server')

    def on_request(req: SetTarget.Request, res: SetTarget.Response) -> SetTarget.Response:
        p, frame = req.target.point, req.target.header.frame_id
        if frame == 'odom':
            enu = (p.x, p.y, p.z)
        elif frame == 'odom_ned':
            enu = (p.y, p.x, -p.z)
        else:
            res.accepted, res.message = False, f'frame {frame!r} refused'
            return res
        res.accepted = True
        res.message = 'odom ' + ' '.join(f'{v:.3f}' for v in enu)
        return res

    node.create_service(SetTarget, SERVICE, on_request)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    rclpy.try_shutdown()
    return 0


def peer_client(frame: str, x: str, y: str, z: str) -> int:
    """Call SetTarget once and print the response as JSON."""
    import rclpy
    from glider_msgs.srv import SetTarget

    node = _node('target_client')
    client = node.create_client(SetTarget, SERVICE)
    if not client.wait_for_service(timeout_sec=TIMEOUT):
        print('service not available', flush=True)
        return 1
    req = SetTarget.Request()
    req.target.header.frame_id = frame
    req.target.point.x, req.target.point.y, req.target.point.z = float(x), float(y), float(z)
    future = client.call_async(req)
    rclpy.spin_until_future_complete(node, future, timeout_sec=TIMEOUT)
    if not future.done():
        print('no response', flush=True)
        return 1
    res = future.result()
    print(json.dumps({'accepted': res.accepted, 'message': res.message}), flush=True)
    rclpy.try_shutdown()
    return 0


PEERS: dict[str, Callable[..., int]] = {
    'publisher': peer_publisher, 'subscriber': peer_subscriber, 'listener': peer_listener,
    'server': peer_server, 'client': peer_client}


# ---------------------------------------------------------------- tests

def peer(role: str, *args: str) -> list[str]:
    return [sys.executable, __file__, role, *args]


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.startswith('{')]


def test_internal_state_between_processes(node_process, ros_env, domain_lease) -> None:
    from glider_ros.isolation import DomainLease

    with DomainLease() as other:
        assert other.domain_id != domain_lease.domain_id
        stray = node_process(peer('listener'), name='listener', env=other.env)
        stray.wait_for_output('listening', TIMEOUT)
        sub = node_process(peer('subscriber'), name='subscriber')
        pub = node_process(peer('publisher'), name='publisher')
        assert sub.wait(2 * TIMEOUT) == 0, sub.output()
        pub.wait_for_output('"acked"', TIMEOUT)
        assert json_lines(pub.output()) == [{'acked': True}]
        rows = json_lines(sub.output())
        assert [r['i'] for r in rows] == list(range(N_STATES))
        for r in rows:
            e = expected_state(r['i'])
            assert r['frame_id'] == 'base_link_frd'
            for key, value in e.items():
                assert r[key] == pytest.approx(value, abs=1e-12), key
        stray.stop()  # before the publisher: it could have heard it all along
        assert pub.stop() == 0
    assert json_lines(stray.output()) == [{'messages': 0, 'publishers': 0}]


def test_set_target_service_between_processes(node_process) -> None:
    node_process(peer('server'), name='server')
    cases = [('odom', ('10', '-20', '-30'), True, 'odom 10.000 -20.000 -30.000'),
             ('odom_ned', ('10', '-20', '30'), True, 'odom -20.000 10.000 -30.000'),
             ('map', ('1', '2', '3'), False, "frame 'map' refused")]
    for frame, xyz, accepted, message in cases:
        client = node_process(peer('client', frame, *xyz), name=f'client_{frame}')
        assert client.wait(2 * TIMEOUT) == 0, client.output()
        assert json_lines(client.output()) == [{'accepted': accepted, 'message': message}]


if __name__ == '__main__':
    sys.exit(PEERS[sys.argv[1]](*sys.argv[2:]))
