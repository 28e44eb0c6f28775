"""A recorded mission (glider-mission, real processes, DDS and recorder) leaves a complete run
directory whose bag alone reproduces the headless metrics (issue 6)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml
from PIL import Image

from glider_ros.bag import reader
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.ros.status_rate import STATUS_PERIOD

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
SCENARIO = 'target_700_100_2d'
TOL_M = 0.05  # issue 5/6: within 0.05 m of the headless figures
FIGURES = ('path.png', 'depth_pitch.png', 'masses.png', 'euler.png')


def test_recorded_run_directory(ros_env: dict[str, str], tmp_path: Path) -> None:
    out = subprocess.run([*MISSION, SCENARIO, '--json', '--runs', str(tmp_path),
                          '--wall-limit', '600'],
                         env=ros_env, capture_output=True, text=True, timeout=800)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc['stopped_by'] == 'complete'
    assert doc['exit_codes'] == {'guidance': 0, 'controller': 0, 'simulator': 0,
                                 'recorder': 0}
    assert doc['samples'] == doc['samples_expected']  # the runner lost no sample
    run = Path(doc['run_dir'])
    assert run.parent == tmp_path and run.name.endswith(f'-{SCENARIO}')

    # the scenario used, the summary, the bag (rosbag2 layout) and the logs are all there
    sc = load_scenario(SCENARIO)
    assert (run / 'vehicle.yaml').read_bytes() == sc.files[0].read_bytes()
    assert (run / 'scenario.yaml').read_bytes() == sc.files[1].read_bytes()
    assert json.loads((run / 'summary.json').read_text())['metrics'] == doc['metrics']
    meta = yaml.safe_load((run / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['relative_file_paths'][0] == 'bag_0.mcap'
    assert info['custom_data']['scenario'] == SCENARIO
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    for topic in ('/clock', '/glider/odom', '/glider/internal_state', '/glider/actuator_cmd',
                  '/glider/setpoint', '/glider/guidance_status'):
        assert counts.get(topic, 0) > 0, topic
    # every period of the mission has its command in the bag, as the runner saw its states
    assert counts['/glider/actuator_cmd'] >= doc['samples_expected'] - 1
    # 2D guidance steps every period, its status at a change or once per STATUS_PERIOD (a
    # status each step was a message per period): the analysis below still gives headless
    step = sc.timing.control_period
    assert counts['/glider/setpoint'] >= doc['samples_expected'] - 1
    assert counts['/glider/guidance_status'] < 2 * doc['samples_expected'] * step / STATUS_PERIOD
    assert {p.stem for p in (run / 'logs').glob('*.log')} >= {'simulator', 'controller',
                                                             'guidance', 'recorder'}
    _state_before_clock(run / 'bag')

    # the figures are real images, and the bag alone gives the headless metrics
    for name in FIGURES:
        with Image.open(run / 'analysis' / name) as img:
            assert img.size[0] > 400 and img.size[1] > 300, name
            assert len(img.getcolors(1 << 16) or range(1 << 16)) > 8, name  # not blank
    ours = json.loads((run / 'analysis' / 'metrics.json').read_text())
    ref = build_mission(sc).run().metrics
    graph = doc['metrics']  # the mission runner's live watch: graph = headless too
    for key in ('closest_approach_point_ned', 'surfacing_point_ned'):
        np.testing.assert_allclose(graph[key], ref[key], atol=TOL_M, err_msg=key)
    assert abs(graph['mission_time_s'] - ref['mission_time_s']) < 1e-6
    for key in ('closest_approach_point_ned', 'surfacing_point_ned'):
        np.testing.assert_allclose(ours[key], ref[key], atol=TOL_M, err_msg=key)
    assert abs(ours['closest_approach_m'] - ref['closest_approach_m']) < TOL_M
    assert abs(ours['max_depth_m'] - ref['max_depth_m']) < TOL_M
    assert ours['dives'] >= 2 and ours['ballast_pumped_kg'] > 0.0
    # issue 10 item 12: the bag's metric set is the run's (plus the bag's extras)
    extras = {'dives', 'ballast_pumped_kg', 'mass_travel_m', 'scenario', 'messages_lost',
              'messages_lost_by_topic'}
    assert set(ours) == set(doc['metrics']) | extras == set(ref) | extras
    for key in ('target_reached_time_s', 'closest_approach_time_s', 'mission_time_s'):
        assert abs(ours[key] - doc['metrics'][key]) < 1e-6, key
    assert ours['outcome'] == doc['metrics']['outcome'] == ref['outcome'] == 'reached'


def _state_before_clock(bag: Path, samples: int = 2000) -> None:
    """Lockstep: the simulator publishes each sample's odom and internal_state (what the
    controller and guidance step on) before its /clock (the recorder's only), by the DDS
    source times of the first ``samples`` samples of the bag."""
    sent: dict[str, dict[int, int]] = {'/clock': {}, '/glider/odom': {},
                                       '/glider/internal_state': {}}
    for m, msg in reader.iter_decoded(bag, list(sent)):
        stamp = msg.clock if m.topic == '/clock' else msg.header.stamp
        t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        sent[m.topic].setdefault(t_ns, m.publish_time_ns)  # a republished sample: the first
        if len(sent['/clock']) >= samples:
            break
    # t = 0 is the idle sample, republished while the recorder was still matching topics
    both = sorted(set(sent['/clock']) & set(sent['/glider/internal_state']) - {0})[:samples - 10]
    assert len(both) > samples // 2
    for t_ns in both:
        assert sent['/glider/odom'][t_ns] <= sent['/glider/internal_state'][t_ns] \
            <= sent['/clock'][t_ns], t_ns
