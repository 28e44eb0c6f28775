"""Nothing lost, and what is lost is counted: the recorder starved by SIGSTOP, real processes.

- The recorder counts the messages DDS reports lost (the message-lost event) and writes the
  count into the bag's metadata; with a writer that keeps only a few samples, a stalled
  recorder loses messages and every one is counted.
- A whole mission with the recorder stopped three times 3 s mid-flight loses nothing on any
  topic (the shared-memory health check of the profiles, config/fastdds_loopback.xml).
- A recorder stopped longer than the writers' history loses samples: counted, and
  glider-mission calls the bag incomplete and exits with BAG_INCOMPLETE.
- Every node of the graph, the recorder included, answers ``list_parameters`` within 1 s.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rcl_interfaces.srv import ListParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from glider_ros.bag import reader
from glider_ros.bag.metadata import BagSummary
from glider_ros.cli.mission import BAG_INCOMPLETE
from glider_ros.isolation import PROFILES_ENV
from glider_ros.model.scenario import load_scenario
from glider_ros.ros import qos
from glider_ros.ros.graph import Graph, GraphNode, executable, missing, node_command
from glider_ros.ros.status_rate import STATUS_PERIOD

pytestmark = pytest.mark.graph

PYTHON = sys.executable
UP_S = 120.0
#: sim time in glider-mission's progress line
PROGRESS_T = re.compile(r'\s*t\s+([0-9.]+) s ')
#: the starved recorder's stalls: each longer than Fast DDS's default shared-memory health
#: check (1 s), after which the other processes declared the recorder's port dead and
#: re-created it; in that race a writer could go on pushing into a port nobody read: the
#: bag's /clock (or set-points, commands, ...) ended at a stall, no loss reported (1 CI run in
#: 5 with one 2 s stall; 4 of 9 runs of this mission with these three stalls, at load 3-9;
#: 0 of 11 with the 30 s check of config/fastdds_loopback.xml)
STALLS = (3.0, 3.0, 3.0)
PUBLISHER = '''
import json, sys, time
import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('shallow_writer')
# topic, history depth (samples the writer keeps)
pub = node.create_publisher(String, sys.argv[2], QoSProfile(depth=int(sys.argv[3])))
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


def _stalled_recording(graph: Graph, bag: Path, topic: str, writer_depth: int,
                       *recorder_args: str) -> tuple[int, int, int, BagSummary, GraphNode]:
    """A writer of 3000 samples on ``topic`` (history ``writer_depth``), its recorder into
    ``bag`` SIGSTOPped 1.5 s meanwhile: (published, recorded, lost as the bag says, the bag's
    summary, the recorder)."""
    rec = graph.start('recorder', [*executable('recorder'), str(bag), '--topics', topic,
                                   *recorder_args])
    pub = graph.start('writer', [PYTHON, '-c', PUBLISHER, '3000', topic, str(writer_depth)])
    pub.wait_for_output('ready', UP_S)
    time.sleep(0.5)
    os.killpg(rec.pid, signal.SIGSTOP)
    time.sleep(1.5)
    os.killpg(rec.pid, signal.SIGCONT)
    assert pub.wait(UP_S) == 0, pub.output()
    published = json.loads(pub.output().strip().splitlines()[-1])['published']
    assert rec.stop() == 0, rec.output()
    info = reader.summary(bag)
    recorded = {t.name: t.message_count for t in info.topics}[topic]
    return published, recorded, int(info.custom_data['messages_lost']), info, rec


def test_recorder_counts_what_dds_reports_lost(graph: Graph, tmp_path: Path) -> None:
    # starved while the writer overwrites its 5 samples
    published, recorded, lost, info, rec = _stalled_recording(graph, tmp_path / 'bag',
                                                              '/lossy', 5)
    assert lost > 0 and recorded < published
    assert recorded + lost == published, (recorded, lost, published)
    assert info.custom_data['messages_lost_by_topic'] == f'/lossy={lost}'
    assert 'message(s) lost' in rec.output()


def test_recorder_counts_what_its_own_queue_dropped(graph: Graph, tmp_path: Path) -> None:
    """A writer that keeps every sample, a recorder whose queue (``queue_depth``) holds 5:
    stalled, the recorder's reader drops what overflows its queue and DDS reports nothing;
    the recorder counts the samples missing between two it took (their publication sequence
    numbers) as lost."""
    published, recorded, lost, info, _rec = _stalled_recording(
        graph, tmp_path / 'bag', '/deep', 10000, '--ros-args', '-p', 'queue_depth:=5')
    assert lost > 0 and recorded + lost == published, (recorded, lost, published)
    assert info.custom_data['messages_lost_by_topic'] == f'/deep={lost}'


STREAMER = '''
import json, sys, time
import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('streamer')
pub = node.create_publisher(String, '/stream', QoSProfile(depth=10000))
while pub.get_subscription_count() == 0:
    time.sleep(0.01)
time.sleep(1.0)
print('ready', flush=True)
k, t0 = 0, time.monotonic()
while time.monotonic() - t0 < float(sys.argv[1]):  # 1,000 messages/s: a 3 s stall is 3,000,
    for _ in range(10):  # within a plain writer's 5,000 (Fast DDS's limit; 2,000/s lost 468)
        pub.publish(String(data=str(k)))
        k += 1
    time.sleep(0.01)
pub.wait_for_all_acked(Duration(seconds=10.0))
print(json.dumps({'published': k}), flush=True)
'''


def test_hand_started_recorder_without_a_profile_survives_stalls(graph: Graph,
                                                                 ros_env: dict[str, str],
                                                                 tmp_path: Path) -> None:
    """A recorder started by hand without a Fast DDS profile (ROS_AUTOMATIC_DISCOVERY_RANGE
    LOCALHOST, as the README's first steps) and a plain rclpy writer of 1,000 messages/s:
    three 3 s stalls of the recorder lose nothing (with Fast DDS's own 1 s shared-memory
    health check 4 of 8 such runs lost messages, none reported by DDS; glider_ros processes
    without a profile now load config/fastdds_shm.xml: 0 of 8)."""
    env = {k: v for k, v in ros_env.items() if k != PROFILES_ENV}
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    bag = tmp_path / 'bag'
    rec = graph.start('recorder', [*executable('recorder'), str(bag), '--topics', '/stream'],
                      env=env)
    pub = graph.start('streamer', [PYTHON, '-c', STREAMER, '14'], env=env)
    pub.wait_for_output('ready', UP_S)
    time.sleep(1.0)
    for stall in STALLS:
        os.killpg(rec.pid, signal.SIGSTOP)
        time.sleep(stall)
        os.killpg(rec.pid, signal.SIGCONT)
        time.sleep(1.0)
    assert pub.wait(UP_S) == 0, pub.output()
    published = json.loads(pub.output().strip().splitlines()[-1])['published']
    assert rec.stop() == 0, rec.output()
    info = reader.summary(bag)
    assert {t.name: t.message_count for t in info.topics}['/stream'] == published
    assert info.custom_data['messages_lost'] == '0'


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


def _mission(ros_env: dict[str, str], runs: Path, *args: str) -> subprocess.Popen:
    """glider-mission flying target_700_100_2d in lockstep into ``runs``, in its own session."""
    return subprocess.Popen([PYTHON, '-m', 'glider_ros.cli.mission', 'target_700_100_2d',
                             '--runs', str(runs), '--no-analyze', *args], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _recording(proc: subprocess.Popen, runs: Path) -> int:
    """The pid of ``proc``'s recorder once it writes its bag."""
    deadline = time.monotonic() + UP_S
    while not list(runs.glob('*/bag/*.mcap')) or _recorder_pid(proc.pid) is None:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.2)
    return _recorder_pid(proc.pid)


def test_starved_recorder_loses_nothing(ros_env: dict[str, str], tmp_path: Path) -> None:
    """2D lockstep mission, recorder SIGSTOPped three times 3 s mid-flight: every topic has
    a message for every period of the mission (set-points: every guidance period; status: at
    least every STATUS_PERIOD), and the recorder reports no loss (with the 10-sample history
    of set-point and status, one 2 s stall lost 767 of each)."""
    runs = tmp_path / 'runs'
    sc = load_scenario('target_700_100_2d')
    proc = _mission(ros_env, runs, '--json')
    try:
        rec = _recording(proc, runs)
        time.sleep(5.0)  # in flight (the mission takes about 35 s of wall time here)
        for stall in STALLS:
            os.kill(rec, signal.SIGSTOP)
            time.sleep(stall)
            os.kill(rec, signal.SIGCONT)
            time.sleep(1.0)
        out, err = proc.communicate(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    doc = json.loads(out)
    assert doc['stopped_by'] == 'complete', doc
    assert doc['messages_lost'] == 0, doc['messages_lost_by_topic']
    assert doc['bag_complete'] is True, doc['notes']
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


def test_a_recorder_stalled_past_the_history_makes_an_incomplete_bag(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    """The recorder SIGSTOPped until the graph flew more periods than a writer keeps (qos
    STREAM_DEPTH): DDS reports the samples lost, and glider-mission says so (a note, the
    summary's ``bag_complete`` false) and exits with BAG_INCOMPLETE instead of 0 although
    the target was reached."""
    runs = tmp_path / 'runs'
    proc = _mission(ros_env, runs, '--every', '0.2')
    lines: list[str] = []
    reader_thread = threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline,
                                                                      '')), daemon=True)
    reader_thread.start()

    def sim_time() -> float:
        times = [float(m.group(1)) for m in map(PROGRESS_T.match, list(lines)) if m]
        return times[-1] if times else 0.0

    try:
        rec = _recording(proc, runs)
        deadline = time.monotonic() + UP_S
        while sim_time() < 300.0:
            assert proc.poll() is None and time.monotonic() < deadline, ''.join(lines)
            time.sleep(0.1)
        stopped_at = sim_time()
        os.kill(rec, signal.SIGSTOP)
        # until 1.2 times the history's periods flew past the recorder (about 12 s on an idle
        # machine), never as long as the 30 s shared-memory health check of the profiles;
        # a stall longer than the discovery lease (20 s) unmatches the writers: the samples
        # they published meanwhile are counted missing by their sequence numbers instead
        stall_end = time.monotonic() + 25.0
        while (sim_time() < stopped_at + 1.2 * qos.STREAM_DEPTH * 0.1 and proc.poll() is None
               and time.monotonic() < stall_end):
            time.sleep(0.1)
        os.kill(rec, signal.SIGCONT)
        # stdout only: stderr is the reader thread's (communicate() read it too, and a line
        # it took was missing from `lines`)
        assert proc.stdout is not None
        out = proc.stdout.read()
        proc.wait(timeout=900)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    reader_thread.join(10.0)
    assert proc.returncode == BAG_INCOMPLETE, ''.join(lines)
    doc = json.loads(next(runs.glob('*/summary.json')).read_text())
    assert doc['outcome'] == 'reached' and doc['exit_status'] == BAG_INCOMPLETE
    assert doc['messages_lost'] > 0 and doc['bag_complete'] is False
    lost = doc['messages_lost_by_topic']
    assert lost['/glider/odom'] > 0 and lost['/clock'] > 0, lost
    note = next(n for n in doc['notes'] if n.endswith('the bag is incomplete'))
    assert note.startswith(f'the recorder lost {doc["messages_lost"]} message(s) (')
    assert f'/glider/odom={lost["/glider/odom"]}' in note
    assert note in out and any(note in line for line in lines)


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
        for name, up in (('simulator', 'simulator up'), ('controller', 'controller up'),
                         ('guidance', 'guidance up'), ('recorder', 'recording into')):
            # built (its parameter services exist from the node's start; it answers once it
            # spins: guidance took over 1 s more to build on a loaded machine)
            graph.nodes[name].wait_for_output(up, UP_S)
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
