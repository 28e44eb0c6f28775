"""Nothing lost, and what is lost is counted: the recorder starved by SIGSTOP, real processes.

- The recorder counts the messages DDS reports lost (the message-lost event) and writes the
  count into the bag's metadata; with a writer that keeps only a few samples, a stalled
  recorder loses messages and every one is counted.
- A whole mission with the recorder stopped for 2 s mid-flight loses nothing on any topic.
- Every node of the graph, the recorder included, answers ``list_parameters`` within 1 s.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rcl_interfaces.srv import ListParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from glider_ros.bag import reader
from glider_ros.model.scenario import load_scenario
from glider_ros.ros.graph import Graph, executable, missing, node_command
from glider_ros.ros.status_rate import STATUS_PERIOD

pytestmark = pytest.mark.graph

PYTHON = sys.executable
UP_S = 120.0
PUBLISHER = '''
import json, sys, time
import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('shallow_writer')
pub = node.create_publisher(String, '/lossy', QoSProfile(depth=5))  # keeps 5 samples only
while pub.get_subscription_count() == 0:
    time.sleep(0.01)
time.sleep(1.0)
print('ready', flush=True)
n = int(sys.argv[1])
for k in range(n):
    pub.publish(String(data=str(k)))
    time.sleep(0.001)
pub.wait_for_all_acked(Duration(seconds=5.0))
print(json.dumps({'published': n}), flush=True)
'''


def test_recorder_counts_what_dds_reports_lost(graph: Graph, tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    rec = graph.start('recorder', [*executable('recorder'), str(bag), '--topics', '/lossy'])
    pub = graph.start('writer', [PYTHON, '-c', PUBLISHER, '3000'])
    pub.wait_for_output('ready', UP_S)
    time.sleep(0.5)
    os.killpg(rec.pid, signal.SIGSTOP)  # starved while the writer overwrites its 5 samples
    time.sleep(1.5)
    os.killpg(rec.pid, signal.SIGCONT)
    assert pub.wait(UP_S) == 0, pub.output()
    published = json.loads(pub.output().strip().splitlines()[-1])['published']
    assert rec.stop() == 0, rec.output()
    info = reader.summary(bag)
    recorded = {t.name: t.message_count for t in info.topics}['/lossy']
    lost = int(info.custom_data['messages_lost'])
    assert lost > 0 and recorded < published
    assert recorded + lost == published, (recorded, lost, published)
    assert info.custom_data['messages_lost_by_topic'] == f'/lossy={lost}'
    assert 'message(s) lost' in rec.output()


def _stamps(bag: Path) -> dict[str, np.ndarray]:
    """Sim time of every message per topic (header stamp; /clock: its clock)."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[float]] = {}
    with AnyReader([bag]) as bag_reader:
        for con, _t, raw in bag_reader.messages():
            msg = bag_reader.deserialize(raw, con.msgtype)
            stamp = getattr(msg, 'clock', None) or getattr(msg, 'header', None)
            stamp = stamp.stamp if hasattr(stamp, 'stamp') else stamp
            if stamp is not None:
                out.setdefault(con.topic, []).append(stamp.sec + 1e-9 * stamp.nanosec)
    return {k: np.array(v) for k, v in out.items()}


def test_starved_recorder_loses_nothing(ros_env: dict[str, str], tmp_path: Path) -> None:
    """2D lockstep mission, recorder SIGSTOPped 2 s mid-flight: every topic has a message for
    every period of the mission (set-points: every guidance period; status: at least every
    STATUS_PERIOD), and the
    recorder reports no loss (with the 10-sample history of set-point and status, this stall
    lost 767 of each)."""
    runs = tmp_path / 'runs'
    sc = load_scenario('target_700_100_2d')
    proc = subprocess.Popen([PYTHON, '-m', 'glider_ros.cli.mission', sc.name, '--json',
                             '--runs', str(runs), '--no-analyze'], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + UP_S
        while not list(runs.glob('*/bag/*.mcap')) or _recorder_pid(proc.pid) is None:
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.2)
        time.sleep(8.0)  # mid-flight (the mission takes about 30 s of wall time here)
        rec = _recorder_pid(proc.pid)
        os.kill(rec, signal.SIGSTOP)
        time.sleep(2.0)
        os.kill(rec, signal.SIGCONT)
        out, err = proc.communicate(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    doc = json.loads(out)
    assert doc['stopped_by'] == 'complete', doc
    assert doc['messages_lost'] == 0, doc['messages_lost_by_topic']
    bag = Path(doc['bag'])
    stamps = _stamps(bag)
    period = sc.timing.control_period
    t_end = doc['metrics']['mission_time_s']
    for topic in ('/clock', '/glider/odom', '/glider/internal_state', '/glider/actuator_cmd',
                  '/glider/setpoint', '/glider/guidance_status'):
        t = np.unique(stamps[topic])
        flight = t[(t > 0.0) & (t <= t_end - period)]
        step = {'/glider/setpoint': sc.timing.guidance_period,
                # a status at each change, else once per STATUS_PERIOD (status_rate.py)
                '/glider/guidance_status': max(sc.timing.guidance_period, STATUS_PERIOD),
                }.get(topic, period)
        gaps = np.diff(flight)
        assert len(flight) > 0.9 * t_end / step, (topic, len(flight))
        assert gaps.max() < step * 1.5, (topic, float(gaps.max()), flight[np.argmax(gaps)])


def _recorder_pid(runner: int) -> int | None:
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
            cmd = (stat.parent / 'cmdline').read_bytes()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == runner and b'recorder' in cmd:
            return int(stat.parent.name)
    return None


def test_every_node_answers_list_parameters(graph: Graph, ros_env: dict[str, str],
                                            tmp_path: Path) -> None:
    """The recorder advertised parameter services it never answered (``ros2 param list``
    hung): every node of the graph answers within 1 s."""
    sc = load_scenario('aligned_3d')
    for name in ('simulator', 'controller', 'guidance'):
        graph.start(name, node_command(name, sc, '/glider', True, 0.0))
    graph.start('recorder', [*executable('recorder'), str(tmp_path / 'bag'), '--ros-args',
                             '-r', '__ns:=/glider'])
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        node = rclpy.create_node('param_probe', namespace='/glider', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spin = lambda t: executor.spin_once(timeout_sec=t)  # noqa: E731
        graph.wait_until(lambda: not missing(node, '/glider'), UP_S, 'the graph', spin)
        for name in ('simulator', 'controller', 'guidance', 'recorder'):
            client = node.create_client(ListParameters, f'/glider/{name}/list_parameters')
            graph.wait_until(client.service_is_ready, UP_S, f'{name} list_parameters', spin)
            t0 = time.monotonic()
            future = client.call_async(ListParameters.Request())
            graph.wait_until(future.done, 1.0, f'the answer of {name}', spin)
            names = future.result().result.names
            assert time.monotonic() - t0 < 1.0
            assert 'use_sim_time' in names, (name, names)
            if name == 'recorder':
                assert {'bag', 'topics', 'queue_depth', 'custom_data'} <= set(names)
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
