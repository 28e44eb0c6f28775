"""Navigation through the graph (issue 13): the simulator publishes the sensors in standard
types, the navigator node (a fourth process in lockstep) dead-reckons and estimates the
current, guidance and controller fly its estimate, and the graph flies exactly what the
headless loop flies, with the default sensor noise on (same seeds)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from glider_ros.bag.reader import iter_decoded
from glider_ros.model.scenario import config_dir, load_scenario
from glider_ros.model.simulate import build_mission

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
SCENARIO = 'crosscurrent_short_3d'
TOL_M = 0.05
NS = '/glider/'


def _short(tmp_path: Path) -> Path:
    """crosscurrent_short_3d made shorter for the graph (1669 s instead of 2774 s: target
    250 m, dive band 2-25 m, a fix after 250 s of diving: still three surfacings)."""
    text = (config_dir() / 'scenarios' / f'{SCENARIO}.yaml').read_text()
    path = tmp_path / 'short.yaml'
    path.write_text(text.replace('vehicle_file: slocum_3d.yaml',
                                 f'vehicle_file: {config_dir() / "slocum_3d.yaml"}')
                    .replace('position_ned: [500.0, 0.0, 0.0]', 'position_ned: [250.0, 0.0, 0.0]')
                    .replace('d_max: 50.0', 'd_max: 25.0')
                    .replace('surface_every: 600.0', 'surface_every: 250.0'))
    return path


def test_graph_flies_the_estimate_as_headless_with_noise_on(ros_env: dict[str, str],
                                                              tmp_path: Path) -> None:
    path = _short(tmp_path)
    sc = load_scenario(str(path))
    assert sc.sensors.noise and sc.navigation.estimate and sc.target.position_ned[0] == 250.0
    headless = build_mission(sc).run().metrics
    assert headless['surfacings_for_fix'] == 3
    out = subprocess.run([*MISSION, str(path), '--json', '--runs', str(tmp_path),
                          '--wall-limit', '800'],
                         env=ros_env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc['stopped_by'] == 'complete', doc['reason']
    assert set(doc['exit_codes']) == {'simulator', 'controller', 'guidance', 'navigator',
                                      'recorder'}
    graph = doc['metrics']
    for key in ('closest_approach_point_ned', 'surfacing_point_ned'):
        np.testing.assert_allclose(graph[key], headless[key], atol=TOL_M, err_msg=key)
    assert graph['outcome'] == headless['outcome'] == 'reached'
    assert doc['messages_lost'] == 0

    bag = next(tmp_path.glob('*/bag'))
    topics = ['odom', 'pressure', 'imu', 'gps/fix', 'nav/odom', 'nav/current']
    msgs: dict[str, list] = {t: [] for t in topics}
    for rec, msg in iter_decoded(bag, [NS + t for t in topics]):
        msgs[rec.topic.removeprefix(NS)].append(msg)
    def stamps(topic: str) -> set[tuple[int, int]]:
        return {(m.header.stamp.sec, m.header.stamp.nanosec) for m in msgs[topic]}

    samples = stamps('odom')
    assert len(samples) > 16000
    # one pressure and one attitude sample per state sample, the estimate for each (all
    # but the last, perhaps, when the graph stops)
    for topic in ('pressure', 'imu', 'nav/odom'):
        assert stamps(topic) <= samples and len(samples - stamps(topic)) <= 1, topic
    # fixes only at the surface: where the true depth is 0 (afloat) at their stamps
    depth = {(m.header.stamp.sec, m.header.stamp.nanosec): -m.pose.pose.position.z
             for m in msgs['odom']}
    fixes = msgs['gps/fix']
    assert len(fixes) >= 3
    for fix in fixes:
        assert depth[(fix.header.stamp.sec, fix.header.stamp.nanosec)] == 0.0
        assert math.isfinite(fix.latitude) and fix.status.status >= 0
    # the covariance grows under water and is reset to the GPS noise by each fix
    var = np.array([m.pose.covariance[0] for m in msgs['nav/odom']])
    assert var.max() > 100.0 and var.min() == sc.sensors.gps_noise ** 2
    # the current estimates are the headless loop's
    cur = msgs['nav/current']
    made = {}
    for m in cur:
        if m.estimates:
            made[m.estimates] = (m.velocity.y, m.velocity.x)  # ENU -> (north, east)
    est = [made[i + 1] for i in range(len(made))]
    np.testing.assert_allclose(est, headless['current_estimates_ned'], atol=1e-6)

    # the bag analysis: the true track (odom, not nav/odom), the navigation figures and
    # metrics from the bag alone, as headless
    analysis = bag.parent / 'analysis'
    assert (analysis / 'navigation.png').stat().st_size > 10_000
    from_bag = json.loads((analysis / 'metrics.json').read_text())
    np.testing.assert_allclose(from_bag['closest_approach_point_ned'],
                               headless['closest_approach_point_ned'], atol=TOL_M)
    for key in ('current_estimates_ned', 'current_truth_dive_mean_ned',
                'current_estimate_error_m_s', 'dr_error_at_surfacing_m'):
        np.testing.assert_allclose(from_bag[key], headless[key], atol=1e-3, err_msg=key)
    assert from_bag['surfacings_for_fix'] == headless['surfacings_for_fix'] == len(est)
    assert from_bag['gps_fixes'] == len(fixes)
    assert 0.0 < from_bag['nav_error_end_m'] <= from_bag['nav_error_max_m']
    # the runner's own summary: the same navigation and current figures (they were missing)
    # and the same event figures as headless and the bag (the surface after a fix counted as
    # a top overshoot of d_min, the turn's end taken after the last turn)
    for key in ('current_estimates_ned', 'current_truth_dive_mean_ned',
                'current_estimate_error_m_s', 'dr_error_at_surfacing_m', 'drift_m'):
        np.testing.assert_allclose(graph[key], headless[key], atol=1e-3, err_msg=key)
    assert graph['navigation'] == from_bag['navigation'] == headless['navigation'] == 'estimate'
    assert graph['surfacings_for_fix'] == headless['surfacings_for_fix']
    for key in ('depth_overshoot_top_m', 'turn_complete_time_s', 'mission_time_s'):
        for doc_ in (graph, from_bag):
            assert doc_[key] == pytest.approx(headless[key], abs=1e-6), key


def test_graph_refuses_navigation_without_a_datum(ros_env: dict[str, str],
                                                   tmp_path: Path) -> None:
    """GPS fixes are latitude / longitude: without a datum glider-mission and every node
    refuse the scenario in one line, status 2."""
    text = (config_dir() / 'scenarios' / f'{SCENARIO}.yaml').read_text()
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith('datum:'))
    del lines[start:start + 3]
    vehicle = config_dir() / 'slocum_3d.yaml'
    path = tmp_path / 'no_datum.yaml'
    path.write_text('\n'.join(lines).replace('vehicle_file: slocum_3d.yaml',
                                             f'vehicle_file: {vehicle}') + '\n')
    runs = [
        [str(Path(sys.executable).parent / 'glider-mission'), str(path), '--no-record'],
        [sys.executable, '-m', 'glider_ros.nodes.navigator', '--ros-args', '--params-file',
         str(vehicle), '--params-file', str(path)],
    ]
    for cmd in runs:
        out = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, out.stderr
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and 'needs a datum' in lines[0], lines


def _child(parent: int, name: str) -> int | None:
    """Pid of the child process of ``parent`` whose command line names ``name``."""
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            ppid = int(stat.read_text().rsplit(')', 1)[1].split()[1])
            cmdline = (stat.parent / 'cmdline').read_bytes().decode(errors='replace')
        except (OSError, ValueError, IndexError):
            continue
        if ppid == parent and name in cmdline:
            return int(stat.parent.name)
    return None


def test_navigation_lost_guidance_holds_the_estimate_and_surfaces(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    """The navigator stops answering mid-mission (SIGSTOP): after navigation.lost_after s of
    sim time the guidance says so once, holds the last estimate and glides up to the
    surface, where the mission completes (aborted, navigation_lost)."""
    text = (config_dir() / 'scenarios' / f'{SCENARIO}.yaml').read_text()
    vehicle = config_dir() / 'slocum_3d.yaml'
    path = tmp_path / 'lost.yaml'
    path.write_text(text.replace('vehicle_file: slocum_3d.yaml', f'vehicle_file: {vehicle}')
                    .replace('      current_estimate: true\n',
                             '      current_estimate: true\n      lost_after: 3.0\n'))
    logs = tmp_path / 'logs'
    proc = subprocess.Popen([*MISSION, str(path), '--json', '--no-record', '--logs',
                             str(logs), '--wall-limit', '600'], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        guidance_log = logs / 'guidance.log'
        deadline = time.monotonic() + 300
        while not (guidance_log.exists() and 'mission started' in guidance_log.read_text()):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        time.sleep(3.0)  # well into the first dive
        pid = _child(proc.pid, 'navigator')
        assert pid is not None
        os.kill(pid, signal.SIGSTOP)
        try:
            while 'navigation lost' not in guidance_log.read_text():
                assert proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.2)
        finally:
            os.kill(pid, signal.SIGCONT)
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    doc = json.loads(out)
    assert doc['stopped_by'] == 'complete', (doc['reason'], err)
    assert (doc['outcome'], doc['metrics']['outcome_reason']) == ('aborted', 'navigation_lost')
    assert proc.returncode == 4
    assert guidance_log.read_text().count('navigation lost: no nav/odom') == 1
    assert doc['metrics']['surfacing_point_ned'][2] <= 0.5  # glided up to the surface
