"""The graph runner and glider-mission under faults: real processes, real DDS, real bags.

A parent's death takes its nodes along; a halted simulator, a dead node, a foreign publisher
and a dead recorder each end the mission at once with the reason and a summary; arguments and
scenario names are checked before anything starts; nothing binds outside the loopback
interface; --no-record leaves no temp dir.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import rclpy
import yaml
from glider_msgs.msg import GlideSetpoint, GuidanceStatus
from rclpy.context import Context

from glider_ros.bag import reader
from glider_ros.bag.analysis import load_series
from glider_ros.bag.plots import figures
from glider_ros.cli.mission import INTERRUPTED
from glider_ros.model.scenario import config_dir
from glider_ros.ros import qos
from glider_ros.ros.graph import Graph
from glider_ros.ros.probe import (
    SimTimeProbe,
    child_processes,
    node_pid,
    process_alive,
)

pytestmark = pytest.mark.graph

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
PYTHON = sys.executable
UP_S = 120.0  # wall s for a graph to come up on a loaded 2-core machine


def short_scenario(path: Path, name: str = 'short_2d', **initial: object) -> Path:
    """A 2D scenario with a near target (a mission of a few hundred sim seconds)."""
    doc = {'/**': {'ros__parameters': {
        'scenario': {'name': name, 'description': 'short 2D test mission',
                     'vehicle_file': str(config_dir() / 'rogue_2d.yaml'), 'model': 'planar',
                     'time_limit': 2000.0},
        'initial': {'kind': 'glide', 'xi_deg': -45.0, 'position_ned': [0.0, 0.0, 0.0],
                    **initial},
        'target': {'position_ned': [150.0, 0.0, 30.0]}}}}
    path.write_text(yaml.safe_dump(doc))
    return path


def wait_for(cond: Callable[[], bool], timeout: float, what: str,
             proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if proc is not None and proc.poll() is not None:
            _out, err = proc.communicate()
            pytest.fail(f'glider-mission exited ({proc.returncode}) before {what}:\n{err}')
        if time.monotonic() > deadline:
            pytest.fail(f'timed out waiting for {what}')
        time.sleep(0.1)


def start_mission(env: dict[str, str], *args: str) -> subprocess.Popen:
    return subprocess.Popen([*MISSION, *args, '--json'], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def flying(proc: subprocess.Popen, nodes: int) -> Callable[[], bool]:
    """The runner has started its ``nodes`` processes."""
    def cond() -> bool:
        return len(child_processes(proc.pid)) >= nodes
    return cond


class Probe(SimTimeProbe):
    """The test's watch of the glider's sim time on the leased domain."""

    def __init__(self, env: dict[str, str]) -> None:
        super().__init__(int(env['ROS_DOMAIN_ID']))

    def wait_sim_time(self, t: float, proc: subprocess.Popen) -> None:  # type: ignore[override]
        if not super().wait_sim_time(t, UP_S, lambda: proc.poll() is None):
            _out, err = proc.communicate() if proc.poll() is not None else ('', '')
            pytest.fail(f'sim time {t:g} s not reached (glider-mission {proc.poll()}):\n{err}')


def finish(proc: subprocess.Popen, timeout: float) -> tuple[int, dict, str]:
    out, err = proc.communicate(timeout=timeout)
    try:
        doc = json.loads(out) if out.strip() else {}
    except json.JSONDecodeError:
        doc = {}
    return proc.returncode, doc, err


# ------------------------------------------------------------------------ the runner itself

def test_nodes_die_with_the_process_that_started_them(tmp_path: Path) -> None:
    """SIGKILL of a Graph's owner: the kernel sends SIGTERM to each of its nodes."""
    script = ('import sys, time\n'
              'from pathlib import Path\n'
              'from glider_ros.ros.graph import Graph\n'
              f'g = Graph({{}}, Path({str(tmp_path)!r}))\n'
              'for n in ("a", "b"):\n'
              '    g.start(n, [sys.executable, "-c", "import time; time.sleep(600)"])\n'
              'print(" ".join(str(n.pid) for n in g.nodes.values()), flush=True)\n'
              'time.sleep(600)\n')
    owner = subprocess.Popen([PYTHON, '-c', script], stdout=subprocess.PIPE, text=True,
                             start_new_session=True)
    try:
        pids = [int(p) for p in owner.stdout.readline().split()]
        assert len(pids) == 2 and all(process_alive(p) for p in pids)
        os.kill(owner.pid, signal.SIGKILL)
        owner.wait(10)
        wait_for(lambda: not any(process_alive(p) for p in pids), 10.0, 'the nodes to die')
    finally:
        os.killpg(owner.pid, signal.SIGKILL) if owner.poll() is None else None


def test_a_recorder_still_closing_its_bag_is_not_killed(tmp_path: Path) -> None:
    """Graph.stop gives the node stopped last (the recorder) its own grace after SIGINT:
    one that needs 3 s to write its backlog exits by itself (0), where the others' grace
    (1 s, then SIGTERM and SIGKILL after 0.5 s each) would have killed it mid-write."""
    slow = ('import signal, sys, time\n'
            'signal.signal(signal.SIGINT, lambda *a: (time.sleep(3.0), sys.exit(0)))\n'
            'signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
            'print("up", flush=True)\n'
            'time.sleep(600)\n')
    with Graph({}, tmp_path) as g:
        rec = g.start('recorder', [PYTHON, '-c', slow])
        other = g.start('simulator', [PYTHON, '-c', 'import time; time.sleep(600)'])
        rec.wait_for_output('up', 30.0)
        codes = g.stop(grace=1.0)
    assert codes['recorder'] == 0 and set(codes) == {'simulator', 'recorder'}, codes
    assert not rec.alive() and not other.alive()


def test_explain_shows_the_traceback_not_the_last_lines(tmp_path: Path) -> None:
    code = ('import sys\nprint("starting")\nsys.stderr.write("[ERROR] [1.0] [x]: bad\\n")\n'
            'def f():\n    raise ValueError("the cause")\nf()\n')
    with Graph({}, tmp_path) as graph:
        node = graph.start('crasher', [PYTHON, '-c', code])
        node.wait(30)
    text = node.explain()
    assert text.startswith('Traceback (most recent call last)')
    assert text.endswith('ValueError: the cause')
    assert node.exit_text() == 'exited (1)'


@pytest.mark.parametrize('args, says', [
    (['--rtf', 'nan'], 'not finite'),
    (['--rtf', '1e9'], '--rtf must be in'),
    (['--rtf', 'fast'], 'not a number'),
    (['--real-time', '--rtf', '0'], '--rtf must be in'),
    (['--wall-limit', '-1'], '--wall-limit must be > 0'),
    (['--wall-limit', 'inf'], 'not finite'),
    (['--runs', __file__], 'is not a directory'),
    (['--namespace', '/a b'], "--namespace '/a b'"),
    (['--bogus'], 'unrecognized arguments'),
])
def test_bad_arguments_refused_up_front(args: list[str], says: str, tmp_path: Path) -> None:
    out = subprocess.run([*MISSION, *args], capture_output=True, text=True, timeout=60,
                         cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and says in out.stderr, out.stderr
    assert not (tmp_path / 'runs').exists()  # nothing created


def test_target_arguments(ros_env: dict[str, str]) -> None:
    """``glider-target -1e12 0 0`` is a coordinate (it was taken for an option): with no
    guidance it waits for the service (status 3); bad values are one line, status 2."""
    target = [PYTHON, '-m', 'glider_ros.cli.target']
    for args in (['nan', '0', '0'], ['1', '2'], ['1', '2', '3', '--timeout', '-1'],
                 ['1', '2', '3', '--namespace', '/a b']):
        out = subprocess.run([*target, *args], env=ros_env, capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 2, (args, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    out = subprocess.run([*target, '-1e12', '0', '0', '--timeout', '1'], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 3 and 'set_target service' in out.stderr, out.stderr


def test_watch_refuses_unknown_enum_values(ros_env: dict[str, str]) -> None:
    """The watch's status callback given a state and a mode outside the enums: refused and
    counted, the mission state untouched (it raised ValueError before)."""
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        from glider_ros.model.scenario import load_scenario
        from glider_ros.ros.mission_watch import MissionWatch

        watch = MissionWatch(load_scenario('aligned_3d'), '/glider', context=context)
        watch.create_publisher(GuidanceStatus, 'guidance_status', qos.STATUS)  # one writer
        for state, mode in ((7, 0), (1, 200), (GuidanceStatus.STATE_COMPLETE, 0)):
            watch._on_status(GuidanceStatus(mission_state=state, mode=mode))
        assert sum(watch.refused.values()) == 2
        assert watch.mission_state.name == 'COMPLETE' and watch.status.mission_state == 3
        watch.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_progress_line_of_a_schedule_shows_no_distance(ros_env: dict[str, str]) -> None:
    """A glide schedule (switch_2d) has no target: the live line said 'distance nan m'."""
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        from glider_ros.model.scenario import load_scenario
        from glider_ros.ros.mission_watch import MissionWatch

        watch = MissionWatch(load_scenario('switch_2d'), '/glider', context=context)
        watch.create_publisher(GuidanceStatus, 'guidance_status', qos.STATUS)
        watch._on_status(GuidanceStatus(mission_state=GuidanceStatus.STATE_TRANSIT,
                                        distance_to_target=math.nan))
        line = watch.progress_line(10.0)
        assert 'distance' not in line, line
        watch._on_status(GuidanceStatus(mission_state=GuidanceStatus.STATE_TRANSIT,
                                        distance_to_target=250.0))
        assert 'distance   250.0 m' in watch.progress_line(10.0)
        watch.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_progress_line_counts_legs_from_0_and_summary_says_composed(
        ros_env: dict[str, str], capsys: pytest.CaptureFixture[str]) -> None:
    """The live line said 'leg 1' for the feedback's leg 0 (the events, the table and
    glider-target count from 0) and an ETA once the mission was complete; the summary's
    first line said 'lockstep' for a composed run, and 'after 40 s wall' of the flight."""
    from glider_msgs.action import FollowWaypoints

    from glider_ros.cli.mission import _print_summary
    from glider_ros.model.scenario import load_scenario
    from glider_ros.ros.mission_watch import MissionWatch

    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        sc = load_scenario('aligned_3d')
        watch = MissionWatch(sc, '/glider', context=context)
        watch.create_publisher(GuidanceStatus, 'guidance_status', qos.STATUS)
        watch.feedback = FollowWaypoints.Feedback(leg=0, waypoint_name='A', eta=120.0)
        watch._on_status(GuidanceStatus(mission_state=GuidanceStatus.STATE_TRANSIT))
        assert 'leg 0 A ETA    120 s' in watch.progress_line(10.0)
        watch._on_status(GuidanceStatus(mission_state=GuidanceStatus.STATE_COMPLETE))
        line = watch.progress_line(10.0)
        assert 'leg' not in line and 'ETA' not in line, line
        watch.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    summary = {'mission': None, 'mode': 'lockstep', 'processes': 'composed',
               'stopped_by': 'complete', 'wall_time_s': 40.2, 'real_time_factor': 61.0,
               'reason': '', 'notes': [], 'metrics': {}}
    try:
        _print_summary(summary, sc, [])
    except KeyError:
        pass  # the metrics lines need a whole summary: the first line is printed before
    first = capsys.readouterr().out.splitlines()[0]
    assert first == ('scenario aligned_3d (3d) through the graph, lockstep, composed: stopped '
                     'by complete after 40.2 s of flight (wall), real-time factor 61x'), first


def test_watch_reads_the_samples_from_their_bytes_and_refuses_bad_ones(
        ros_env: dict[str, str]) -> None:
    """The watch reads odom, internal_state and setpoint from their CDR bytes (deserializing
    them cost the flight's CPU): the track holds the good samples, with r_P and m_b of the
    same stamp and the mode of the latest set-point; a non-finite odom and bytes that are no
    message are refused and counted (a truncated one raised from the runner's flight loop
    before)."""
    import numpy as np
    from rclpy.serialization import serialize_message

    from glider_ros.model.description import MODEL_3D as X3
    from glider_ros.model.scenario import load_scenario
    from glider_ros.model.simulate import build_mission
    from glider_ros.ros.conversions import (
        internal_state_from_state,
        ns_to_stamp,
        odometry_from_state,
    )
    from glider_ros.ros.mission_watch import MissionWatch

    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        sc = load_scenario('aligned_3d')
        x3 = np.asarray(build_mission(sc).loop.x, dtype=float)
        watch = MissionWatch(sc, '/glider', context=context)
        for k in range(3):
            stamp = ns_to_stamp(k * 100_000_000)
            x = x3.copy()
            x[X3.position.start + 2] += k  # one metre deeper each sample
            watch._raw_odom.append(serialize_message(odometry_from_state(x, stamp, 'odom',
                                                                         'base_link')))
            watch._raw_internal.append(serialize_message(
                internal_state_from_state(x, sc.vehicle, 0.0, stamp)))
        bad = odometry_from_state(x3, ns_to_stamp(300_000_000), 'odom', 'base_link')
        bad.pose.pose.position.x = math.nan
        watch._raw_odom.extend([serialize_message(bad), b'\x00\x01\x00\x00'])
        watch._raw_internal.append(b'\x00\x01')
        sp = GlideSetpoint(mode=GlideSetpoint.MODE_DOWN, xi_d=-0.4)
        sp.header.frame_id = 'base_link_frd'
        sp.header.stamp = ns_to_stamp(100_000_000)
        watch._raw_setpoints.extend([serialize_message(sp), b''])
        assert watch.t_last == 0.0  # the latest is no message: refused, none before it read
        assert sum(watch.refused.values()) == 1
        watch.decode()
        assert watch.t_last == pytest.approx(0.2)  # the latest good one
        # + the NaN odom, the internal state and the set-point that are no messages
        assert sum(watch.refused.values()) == 4, watch.refused
        track = watch.track(None)
        np.testing.assert_allclose(track.t, [0.0, 0.1, 0.2])
        depth = x3[X3.position.start + 2] + np.arange(3)
        np.testing.assert_allclose(track.pos_ned[:, 2], depth, atol=1e-12)
        np.testing.assert_allclose(track.m_b, x3[X3.m_b])
        np.testing.assert_allclose(track.r_p, np.tile(x3[X3.r_p], (3, 1)), atol=1e-12)
        assert list(track.mode) == [0, GlideSetpoint.MODE_DOWN, GlideSetpoint.MODE_DOWN]
        np.testing.assert_allclose(track.xi_d, [math.nan, -0.4, -0.4])
        assert watch.expected_samples() == 3
        watch.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_a_stopping_node_waits_until_its_samples_are_acknowledged(
        ros_env: dict[str, str], node_process: Callable[..., object]) -> None:
    """deliver_published (what every node runs before destroying its writers): with its
    only reader stopped (SIGSTOP: nothing acknowledged), the reliable topic is reported late
    after the timeout; once the reader runs again, everything is acknowledged."""
    from std_msgs.msg import String

    from glider_ros.ros.node_params import deliver_published

    reader_script = ('import rclpy, sys\n'
                     'from std_msgs.msg import String\n'
                     'from glider_ros.ros import qos\n'
                     'rclpy.init()\n'
                     'n = rclpy.create_node("reader")\n'
                     'n.create_subscription(String, "/acked", lambda m: None, qos.STATE)\n'
                     'print("up", flush=True)\n'
                     'rclpy.spin(n)\n')
    reader = node_process([PYTHON, '-c', reader_script], name='reader')
    reader.wait_for_output('up', UP_S)
    context = Context()
    rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    try:
        node = rclpy.create_node('writer', context=context)
        pub = node.create_publisher(String, '/acked', qos.STATE)
        wait_for(lambda: pub.get_subscription_count() == 1, UP_S, 'the reader to match')
        os.kill(reader.pid, signal.SIGSTOP)
        try:
            for i in range(20):
                pub.publish(String(data=str(i)))
            assert deliver_published([node], timeout=0.5) == ['/acked']
        finally:
            os.kill(reader.pid, signal.SIGCONT)
        assert deliver_published([node], timeout=20.0) == []
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


# ------------------------------------------------------------------------ whole missions

def test_runner_killed_takes_its_graph_and_leaves_a_bag(ros_env: dict[str, str],
                                                       tmp_path: Path) -> None:
    """A recorded mission whose scenario name is a path and breaks quoting: the run stays in
    --runs, the bag carries the name; every socket of the graph is on loopback; SIGKILL of
    glider-mission takes all four nodes with it, and the bag is complete."""
    name = "it's,x/../../../../escaped"
    runs = tmp_path / 'runs'
    sc = short_scenario(tmp_path / 'sc.yaml', name=name)
    proc = start_mission(ros_env, str(sc), '--runs', str(runs), '--rtf', '2')
    probe = Probe(ros_env)
    try:
        wait_for(flying(proc, 4), UP_S, 'the four nodes', proc)
        probe.wait_sim_time(10.0, proc)
        nodes = child_processes(proc.pid)
        # loopback only: no UDP socket of the runner or a node outside 127.0.0.1 (multicast
        # groups joined on loopback are listed by their group address)
        ss = subprocess.run(['ss', '-uanp'], capture_output=True, text=True).stdout
        mine = [line for line in ss.splitlines()
                if any(f'pid={p},' in line for p in (proc.pid, *nodes))]
        assert len(mine) >= 3 * (len(nodes) + 1), ss
        for line in mine:
            local = line.split()[3].rsplit(':', 1)[0]
            assert local == '127.0.0.1' or local.startswith('239.'), line
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        wait_for(lambda: not any(process_alive(p) for p in nodes), 20.0, 'the nodes to die')
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    [run] = list(runs.iterdir())
    assert run.name.endswith("-it_s_x_.._.._.._.._escaped"), run.name
    # the recorder got SIGTERM and closed its bag: complete, with the name as it was
    info = reader.summary(run / 'bag')
    assert info.custom_data['scenario'] == name
    assert {t.name: t.message_count for t in info.topics}['/glider/odom'] > 10


def test_halted_simulator_ends_the_mission_at_once(ros_env: dict[str, str],
                                                   tmp_path: Path) -> None:
    """A start above the surface: the simulator halts on its first step; the runner stops
    within seconds with the simulator's reason (it waited for the wall limit before)."""
    sc = short_scenario(tmp_path / 'sc.yaml', position_ned=[0.0, 0.0, -5.0])
    t0 = time.monotonic()
    proc = start_mission(ros_env, str(sc), '--no-record', '--logs', str(tmp_path / 'logs'),
                         '--wall-limit', '300')
    code, doc, err = finish(proc, 400)
    assert code == 4, err  # aborted (model.outcome.exit_status)
    assert doc['outcome'] == 'aborted'
    assert doc['stopped_by'] == 'simulator_halted', doc
    assert 'glider at the surface' in doc['reason']
    assert doc['wall_time_s'] < 30.0 and time.monotonic() - t0 < 200.0


def kill_mid_mission(ros_env: dict[str, str], tmp_path: Path, node: str, at_s: float,
                     *args: str, sig: signal.Signals = signal.SIGKILL
                     ) -> tuple[int, dict, str, Path]:
    """Fly the short 2D scenario at 2x, send ``sig`` to ``node`` (or to glider-mission
    itself: ``'runner'``) at sim time ``at_s``; return the runner's exit status, summary,
    stderr and its --runs directory."""
    runs = tmp_path / 'runs'
    proc = start_mission(ros_env, str(short_scenario(tmp_path / 'sc.yaml')), '--runs',
                         str(runs), '--rtf', '2', *args)
    probe = Probe(ros_env)
    try:
        wait_for(flying(proc, 4), UP_S, 'the nodes', proc)
        probe.wait_sim_time(at_s, proc)
        os.kill(proc.pid if node == 'runner' else node_pid(proc.pid, node), sig)
        code, doc, err = finish(proc, 120)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return code, doc, err, runs


def test_node_death_ends_with_a_summary(ros_env: dict[str, str], tmp_path: Path) -> None:
    """SIGKILL of the controller mid-mission: stopped at once, the summary written with what
    died, the log part that explains it on stderr, status 4 (aborted)."""
    code, doc, err, runs = kill_mid_mission(ros_env, tmp_path, 'controller', 6.0,
                                            '--no-analyze')
    assert code == 4, err  # aborted (model.outcome.exit_status)
    assert doc['outcome'] == 'aborted'
    assert doc['stopped_by'] == 'node_exited'
    assert doc['died'] == {'controller': 'killed by SIGKILL'}
    assert 'controller killed by SIGKILL' in err
    [run] = list(runs.iterdir())
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['died'] == doc['died'] and summary['reason'].startswith('controller')


def test_stalled_guidance_ends_as_guidance_lost(ros_env: dict[str, str],
                                                tmp_path: Path) -> None:
    """Guidance frozen (SIGSTOP) mid-mission: the controller says guidance lost and flies
    to the surface, the simulator halts there, and the outcome says why: aborted,
    guidance_lost, status 4 (it said only 'halted')."""
    proc = start_mission(ros_env, str(short_scenario(tmp_path / 'sc.yaml')), '--no-record',
                         '--logs', str(tmp_path / 'logs'))
    probe = Probe(ros_env)
    try:
        wait_for(flying(proc, 3), UP_S, 'the nodes', proc)
        probe.wait_sim_time(20.0, proc)
        os.kill(node_pid(proc.pid, 'guidance'), signal.SIGSTOP)
        code, doc, err = finish(proc, 300)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 4, err
    assert doc['stopped_by'] == 'simulator_halted', doc
    assert (doc['outcome'], doc['metrics']['outcome_reason']) == ('aborted', 'guidance_lost')
    assert 'controller: guidance lost' in doc['reason'], doc['reason']


def test_foreign_status_is_not_trusted(ros_env: dict[str, str], tmp_path: Path) -> None:
    """A stray node publishes guidance_status mid-mission (an unknown state 7, then
    'complete'): the runner does not crash, does not count it as a success, names the stray
    node, status 4 (aborted). (A stray node there before the start: the runner refuses to
    start.)"""
    proc = start_mission(ros_env, str(short_scenario(tmp_path / 'sc.yaml')), '--no-record',
                         '--rtf', '2', '--logs', str(tmp_path / 'logs'))
    probe = Probe(ros_env)
    try:
        wait_for(flying(proc, 3), UP_S, 'the nodes', proc)
        probe.wait_sim_time(5.0, proc)
        # latched: a reader matching later still gets both
        pub = probe.node.create_publisher(GuidanceStatus, 'guidance_status', qos.STATUS)
        for state in (7, GuidanceStatus.STATE_COMPLETE):
            pub.publish(GuidanceStatus(mission_state=state))
        code, doc, err = finish(proc, 120)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 4, err  # aborted (model.outcome.exit_status)
    assert doc['outcome'] == 'aborted'
    assert 'Traceback' not in err
    assert doc['stopped_by'] == 'foreign_publisher', doc
    assert '/glider/probe' in doc['reason']
    assert doc['metrics']['outcome_reason'] == 'cancelled'


def test_no_record_leaves_no_temp_dir(ros_env: dict[str, str], tmp_path: Path) -> None:
    temp = tmp_path / 'tmp'
    temp.mkdir()
    proc = start_mission(dict(ros_env, TMPDIR=str(temp)),
                         str(short_scenario(tmp_path / 'sc.yaml')), '--no-record')
    code, doc, err = finish(proc, 600)
    assert code == 0, err
    assert doc['stopped_by'] == 'complete' and doc['logs'] is None
    assert list(temp.iterdir()) == []


def test_ctrl_c_ends_with_the_flight_s_summary_and_a_complete_bag(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    """SIGINT (Ctrl-C) of glider-mission in flight: exit 4 (aborted, cancelled), the summary
    with the wall time flown (it said 0.0 s and no real-time factor), a bag the recorder
    closed itself holding every sample the runner received; every product of the run says
    the same outcome: summary.json, its metrics, the bag's analysis/metrics.json and the
    figures' titles (metrics.json said 'none', the figures INCOMPLETE)."""
    code, doc, err, _ = kill_mid_mission(ros_env, tmp_path, 'runner', 8.0, sig=signal.SIGINT)
    assert code == 4, err
    assert (doc['stopped_by'], doc['outcome']) == ('interrupted', 'aborted')
    assert doc['wall_time_s'] > 0.5 and doc['real_time_factor'] > 0.0, doc['wall_time_s']
    assert doc['exit_codes']['recorder'] == 0 and not doc['notes'], doc['notes']
    bag = Path(doc['bag'])
    info = reader.summary(bag)
    assert {t.name: t.message_count for t in info.topics}['/glider/odom'] >= doc['samples']
    run = Path(doc['run_dir'])
    summary = json.loads((run / 'summary.json').read_text())
    analysed = json.loads((run / 'analysis' / 'metrics.json').read_text())
    said = {(d['outcome'], d['outcome_reason'])
            for d in (doc['metrics'], summary['metrics'], analysed)}
    assert said == {('aborted', 'cancelled')} and summary['outcome'] == 'aborted', said
    series = load_series(bag)
    titles = {fig._suptitle.get_text() for fig in figures(series, (10.0, 40.0)).values()}
    assert {t.split(' (it ends')[0] for t in titles} == {'aborted (cancelled): interrupted'}


def test_ctrl_c_while_the_graph_starts_or_the_bag_is_analysed(ros_env: dict[str, str],
                                                             tmp_path: Path) -> None:
    """A Ctrl-C right as the node processes start, and one while the bag is analysed: one
    line and exit 130, nothing left running (both gave a KeyboardInterrupt traceback; the
    second also exited by the signal, -2); after the analysis's, the summary is printed and
    written, the figures not drawn."""
    proc = start_mission(ros_env, 'switch_2d', '--runs', str(tmp_path / 'early'))
    try:
        wait_for(flying(proc, 1), UP_S, 'the first node process', proc)
        os.killpg(proc.pid, signal.SIGINT)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert 'Traceback' not in err and proc.returncode in (INTERRUPTED, 4), err
    assert 'interrupted' in err.strip().splitlines()[-1], err
    assert not child_processes(proc.pid)
    # the run directory says what happened (it had logs and a half bag, no summary.json)
    run_dir = next((tmp_path / 'early').iterdir())
    doc = json.loads((run_dir / 'summary.json').read_text())
    assert doc['stopped_by'] == 'interrupted', doc
    if (run_dir / 'bag').is_dir():
        assert (run_dir / 'bag' / 'metadata.yaml').is_file(), err
    runs = tmp_path / 'late'
    proc = subprocess.Popen([*MISSION, 'switch_2d', '--runs', str(runs)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        assert proc.stderr is not None
        for line in iter(proc.stderr.readline, ''):
            if line.startswith('analysing the bag'):
                os.killpg(proc.pid, signal.SIGINT)
                break
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == INTERRUPTED and 'Traceback' not in err, err
    assert err.strip().splitlines()[-1].startswith(
        'glider-mission: interrupted while analysing the bag: the figures are not drawn; '
        'run glider-analyze '), err
    assert 'stopped by complete' in out
    [run] = list(runs.iterdir())
    assert json.loads((run / 'summary.json').read_text())['stopped_by'] == 'complete'


def test_recorder_killed_is_noticed_and_its_bag_recovered(ros_env: dict[str, str],
                                                          tmp_path: Path) -> None:
    """SIGKILL of the recorder: the runner says so at once, stops the flight, recovers the
    bag itself (complete, readable) and exits 4, aborted (it flew on and exited 0 before)."""
    code, doc, err, _ = kill_mid_mission(ros_env, tmp_path, 'recorder', 8.0)
    assert code == 4, err  # aborted (model.outcome.exit_status)
    assert doc['outcome'] == 'aborted'
    assert doc['stopped_by'] == 'recorder_lost' and 'recorder killed by SIGKILL' in err
    assert 'stopping the flight' in err and 'recovered' in err
    assert doc['wall_time_s'] < 60.0
    info = reader.summary(Path(doc['bag']))  # complete: metadata.yaml and MCAP summaries
    assert {t.name: t.message_count for t in info.topics}['/glider/odom'] > 10


def test_target_from_outside_is_said_in_the_summary(ros_env: dict[str, str],
                                                     tmp_path: Path) -> None:
    """A set_target (glider-target) sent from outside while glider-mission flies: the run's
    summary and summary.json say when and to what the target changed (it re-planned the
    mission without a word); stopped by Ctrl-C a few sim seconds later."""
    runs = tmp_path / 'runs'
    proc = start_mission(ros_env, str(short_scenario(tmp_path / 'sc.yaml')), '--runs',
                         str(runs), '--rtf', '2', '--no-analyze')
    probe = Probe(ros_env)
    try:
        wait_for(flying(proc, 4), UP_S, 'the nodes', proc)
        probe.wait_sim_time(4.0, proc)
        sent = subprocess.run([PYTHON, '-m', 'glider_ros.cli.target', '120.0', '0.0', '20.0'],
                              env=ros_env, capture_output=True, text=True, timeout=120)
        assert sent.returncode == 0 and 're-planned at t = ' in sent.stdout, sent
        t_sent = float(sent.stdout.split('re-planned at t = ')[1].split(' s')[0])
        probe.wait_sim_time(t_sent + 4.0, proc)
        os.kill(proc.pid, signal.SIGINT)
        code, doc, err = finish(proc, 120)
    finally:
        probe.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert code == 4 and doc['stopped_by'] == 'interrupted', err
    note = f'target changed from outside at t = {t_sent:.1f} s to (120, 0, 20) m NED'
    assert note in doc['notes'], doc['notes']
    [run] = list(runs.iterdir())
    assert note in json.loads((run / 'summary.json').read_text())['notes']
