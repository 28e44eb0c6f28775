"""What a ROS user's tools read from the graph, checked on one recorded mission (real nodes,
DDS, the recorder's MCAP bag): tf on /tf and /tf_static, the markers, the Foxglove layout.

One short 3D mission (aligned_3d cut to ROS_TOOLS_LIMIT s of sim time) is flown once for the
module with glider-mission and recorded; every test reads that bag.
"""

from __future__ import annotations

import itertools
import json
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from test_tf_msgs import TFMESSAGE_RIHS01

from glider_ros.bag import reader
from glider_ros.isolation import DomainLease
from glider_ros.model.scenario import config_dir, load_scenario, scenario_path
from glider_ros.ros.conversions import BODY_FRD_FRAME, stamp_to_ns
from glider_ros.ros.markers import PATH_STEP

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
ROS_TOOLS_LIMIT = 300.0  # s of sim time: the glider dives and turns, guidance runs
NS = '/glider'
LAYOUT = Path(__file__).resolve().parents[1] / 'tools' / 'foxglove' / 'glider_layout.json'


@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Run directory of one recorded lockstep mission (bag/, summary.json, logs/)."""
    tmp = tmp_path_factory.mktemp('ros_tools')
    doc = yaml.safe_load(scenario_path('aligned_3d').read_text())
    doc['/**']['ros__parameters']['scenario']['time_limit'] = ROS_TOOLS_LIMIT
    scenario = tmp / 'config' / 'scenarios' / 'aligned_short.yaml'  # vehicle: ../slocum_3d
    scenario.parent.mkdir(parents=True)
    scenario.write_text(yaml.safe_dump(doc))
    shutil.copy2(config_dir() / 'slocum_3d.yaml', scenario.parent.parent)
    with DomainLease() as lease:
        out = subprocess.run([*MISSION, str(scenario), '--json', '--runs', str(tmp / 'runs'),
                              '--no-analyze', '--wall-limit', '300'],
                             env=lease.env, capture_output=True, text=True, timeout=400)
    assert out.returncode == 5, out.stdout[-3000:] + out.stderr[-3000:]  # timeout
    summary = json.loads(out.stdout)
    assert summary['stopped_by'] == 'time_limit', summary
    assert summary['outcome'] == 'timeout'
    yield Path(summary['run_dir'])


@pytest.fixture(scope='module')
def bag(recorded_run: Path) -> Path:
    return recorded_run / 'bag'


def test_tf_is_recorded_with_the_odom_transform(bag: Path) -> None:
    topics = reader.topics(bag)
    assert topics['/tf'].type == 'tf2_msgs/msg/TFMessage'
    assert topics['/tf'].type_description_hash == TFMESSAGE_RIHS01  # as the publisher offered
    odom = {stamp_to_ns(m.header.stamp): m for _, m in
            reader.iter_decoded(bag, [f'{NS}/odom'])}
    tfs = [m for _, m in reader.iter_decoded(bag, ['/tf'])]
    assert len(odom) > ROS_TOOLS_LIMIT / 0.1 * 0.9  # one state per control period
    assert len(tfs) >= len(odom)  # one transform per published state (idle ones included)
    checked = set()
    for msg in tfs:
        (tf,) = msg.transforms
        assert (tf.header.frame_id, tf.child_frame_id) == ('odom', 'base_link')
        t = stamp_to_ns(tf.header.stamp)
        pose = odom[t].pose.pose  # sim-time stamp of a published state
        tr, rot = tf.transform.translation, tf.transform.rotation
        for got, want in ((tr.x, pose.position.x), (tr.y, pose.position.y),
                          (tr.z, pose.position.z), (rot.x, pose.orientation.x),
                          (rot.y, pose.orientation.y), (rot.z, pose.orientation.z),
                          (rot.w, pose.orientation.w)):
            assert abs(got - want) <= 1e-9, (t, got, want)
        checked.add(t)
    assert checked == set(odom)
    assert max(checked) >= (ROS_TOOLS_LIMIT - 1.0) * 1e9  # sim time, not wall time


def test_tf_static_holds_the_body_frd_frame_latched(bag: Path) -> None:
    record = reader.topics(bag)['/tf_static']
    assert record.type == 'tf2_msgs/msg/TFMessage'
    assert [q['durability'] for q in record.offered_qos_profiles] == ['transient_local']
    (msg,) = [m for _, m in reader.iter_decoded(bag, ['/tf_static'])]
    (tf,) = msg.transforms
    assert (tf.header.frame_id, tf.child_frame_id) == ('base_link', BODY_FRD_FRAME)
    rot = tf.transform.rotation
    assert (rot.x, rot.y, rot.z, rot.w) == (1.0, 0.0, 0.0, 0.0)  # half turn about x: FLU->FRD
    tr = tf.transform.translation
    assert (tr.x, tr.y, tr.z) == (0.0, 0.0, 0.0)


def _latest(bag: Path, topic: str) -> object:
    msgs = [m for _, m in reader.iter_decoded(bag, [topic])]
    assert msgs, f'{topic}: no message in the bag'
    return msgs[-1]


def test_markers_draw_glider_path_and_mission(bag: Path) -> None:
    topics = reader.topics(bag)
    for name in (f'{NS}/glider_markers', f'{NS}/mission_markers'):
        assert topics[name].type == 'visualization_msgs/msg/MarkerArray'
        assert [q['durability'] for q in topics[name].offered_qos_profiles] == [
            'transient_local']  # latched
    glider = {(m.ns, m.id): m for m in _latest(bag, f'{NS}/glider_markers').markers}
    assert {k for k in glider if k[0] == 'glider'} == {('glider', 0), ('glider', 1),
                                                       ('glider', 2)}  # hull, wings, fin
    hull, wings = glider['glider', 0], glider['glider', 1]
    assert hull.header.frame_id == 'base_link' and hull.frame_locked
    assert wings.scale.y > 5 * wings.scale.x  # a wing spans across the body (y, FLU)
    path = glider['path', 0]
    assert path.header.frame_id == 'odom'
    odom = [m for _, m in reader.iter_decoded(bag, [f'{NS}/odom'])]
    assert len(path.points) == pytest.approx(ROS_TOOLS_LIMIT / PATH_STEP, abs=2)
    deepest = min(m.pose.pose.position.z for m in odom)
    assert min(p.z for p in path.points) == pytest.approx(deepest, abs=5.0)  # decimated
    mission = {(m.ns, m.id): m for m in _latest(bag, f'{NS}/mission_markers').markers}
    sc = load_scenario('aligned_3d')
    north, east, down = sc.target.position_ned
    target = mission['target', 0].pose.position
    assert (target.x, target.y, target.z) == pytest.approx((east, north, -down))  # ENU
    cyl = mission['proximity_cylinder', 0]
    assert cyl.scale.x == pytest.approx(2 * sc.guidance.cylinder_radius)
    assert (cyl.pose.position.x, cyl.pose.position.y) == pytest.approx((east, north))
    band = sorted(mission[k].pose.position.z for k in mission if k[0] == 'depth_band')
    assert band == pytest.approx([-sc.guidance.d_max, -sc.guidance.d_min])


#: message types each Foxglove panel kind of the layout draws from a topic
PANEL_TYPES = {
    '3D': {'visualization_msgs/msg/MarkerArray', 'nav_msgs/msg/Odometry',
           'tf2_msgs/msg/TFMessage'},
    'DiagnosticSummary': {'diagnostic_msgs/msg/DiagnosticArray'},
}


def _field(msg: object, path: str) -> object:
    """Follow a Foxglove message path's fields (``a.b.c``; ``@`` functions skipped)."""
    value = msg
    for part in path.split('.'):
        if part.startswith('@'):
            break
        assert hasattr(value, part), f'{type(value).__name__} has no field {part!r}'
        value = getattr(value, part)
    return value


def test_foxglove_layout_references_recorded_topics(bag: Path) -> None:
    layout = json.loads(LAYOUT.read_text())
    panels = layout['configById']
    assert set(_layout_leaves(layout['layout'])) == set(panels)  # every panel is placed
    topics = reader.topics(bag)
    seen = set()
    for panel_id, config in panels.items():
        kind = panel_id.split('!')[0]
        paths = [p['value'] for p in config.get('paths', [])]
        if 'topicPath' in config:
            paths.append(config['topicPath'])
        topics_drawn = list(config.get('topics', {}))
        if 'topicToRender' in config:
            topics_drawn.append(config['topicToRender'])
        for topic in topics_drawn:
            assert topic in topics, f'{panel_id}: {topic} is not in the bag'
            assert topics[topic].type in PANEL_TYPES[kind], (panel_id, topic)
            seen.add(topic)
        for path in paths:
            topic, _, fields = path.partition('.')
            assert topic in topics, f'{panel_id}: {topic} is not in the bag'
            seen.add(topic)
            value = _field(_latest(bag, topic), fields) if fields else None
            if kind in ('Plot', 'StateTransitions'):
                assert isinstance(value, (int, float)) or '@rpy' in path, (panel_id, path)
    if '3D' in {p.split('!')[0] for p in panels}:
        frames = {tf.header.frame_id for _, m in reader.iter_decoded(bag, ['/tf'])
                  for tf in m.transforms}
        for config in (c for k, c in panels.items() if k.startswith('3D!')):
            assert config['followTf'] in frames
    assert {f'{NS}/glider_markers', f'{NS}/mission_markers', f'{NS}/odom',
            f'{NS}/internal_state', f'{NS}/guidance_status', '/diagnostics'} <= seen


def _layout_leaves(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert isinstance(node, dict)
    return _layout_leaves(node['first']) + _layout_leaves(node['second'])


FOXGLOVE = LAYOUT.parent


@pytest.mark.skipif(shutil.which('node') is None or not (FOXGLOVE / 'node_modules').is_dir(),
                    reason='needs node and tools/foxglove/node_modules (npm ci there)')
def test_foxglove_decodes_the_recorded_bag(bag: Path) -> None:
    done = subprocess.run([shutil.which('node'), str(FOXGLOVE / 'foxglove_decode.mjs'),
                           str(bag)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    rows = [line.split() for line in done.stdout.splitlines()]
    decoded = {r[0]: r[1] for r in rows if len(r) == 3 and r[0].startswith('/')}
    for topic, type_name in (('/tf', 'tf2_msgs/msg/TFMessage'),
                             ('/tf_static', 'tf2_msgs/msg/TFMessage'),
                             (f'{NS}/glider_markers', 'visualization_msgs/msg/MarkerArray'),
                             (f'{NS}/mission_markers', 'visualization_msgs/msg/MarkerArray'),
                             ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray')):
        assert decoded.get(topic) == type_name, (topic, done.stdout[-2000:])
    assert done.stdout.splitlines()[-1].strip() == 'OK'


def test_every_node_reports_diagnostics_at_1_hz(bag: Path, recorded_run: Path) -> None:
    assert reader.topics(bag)['/diagnostics'].type == 'diagnostic_msgs/msg/DiagnosticArray'
    arrays = [(rec.log_time_ns, m) for rec, m in reader.iter_decoded(bag, ['/diagnostics'])]
    by_node: dict[str, list[tuple[int, dict]]] = {}
    for log_ns, msg in arrays:
        statuses = {s.name: s for s in msg.status}
        node = next(iter(statuses)).split(':')[0]
        node = 'recorder' if node.startswith('recorder') else node  # the runner's recorder_<pid>
        by_node.setdefault(node, []).append((log_ns, statuses))
    assert set(by_node) == {'simulator', 'controller', 'guidance', 'recorder'}
    tasks = {'simulator': {'timer', 'inputs', 'actuators'},
             'controller': {'timer', 'inputs', 'setpoint'},
             'guidance': {'timer', 'inputs', 'mission'}, 'recorder': {'bag'}}
    for node, reports in by_node.items():
        assert {name.split(': ')[1] for name in reports[-1][1]} == tasks[node]
        times = [t for t, _ in reports]
        # between the 1 Hz reports a node may report at once on an event: the recorder when
        # a topic's first message is written (a mission runner waits for that), at most one
        # a recorded topic; the others on a change of state (at most 3 in this mission: the
        # guidance's inputs, target and mission state as the flight begins, CI: 3 in 170 ms)
        cadence = [times[0]]  # each next report at least 0.8 s after the last kept
        for t in times[1:]:
            if t - cadence[-1] >= 0.8e9:
                cadence.append(t)
        extra = len(reader.topics(bag)) if node == 'recorder' else 3
        assert len(times) - len(cadence) <= extra, (node, times)
        times = cadence
        gaps = [(b - a) / 1e9 for a, b in itertools.pairwise(times)]
        assert len(times) >= 3 and 0.8 < sum(gaps) / len(gaps) < 1.3, (node, gaps)
        if node == 'recorder':
            continue
        inputs = reports[-1][1][f'{node}: inputs']
        values = {kv.key: kv.value for kv in inputs.values}
        for topic in {'simulator': ('actuator_cmd', 'guidance_status'),
                      'controller': ('odom', 'internal_state', 'setpoint'),
                      'guidance': ('odom',)}[node]:
            assert int(values[f'{topic} messages']) > 0, (node, topic)
            assert values[f'{topic} refused'] == '0'
    (bag_status,) = by_node['recorder'][-1][1].values()
    bag_report = {kv.key: kv.value for kv in bag_status.values}
    assert int(bag_report[f'{NS}/odom messages']) > 0 and bag_report['messages_lost'] == '0'
    assert int(bag_report['bytes']) > 0, bag_report
    mission = [r['guidance: mission'] for _, r in by_node['guidance']]
    states = {kv.value for s in mission for kv in s.values if kv.key == 'mission_state'}
    assert 'transit' in states
    actuators = [{kv.key: kv.value for kv in r['simulator: actuators'].values}
                 for _, r in by_node['simulator']]
    assert all(a['locked'] == 'false' for a in actuators)  # no lock in this run
    assert any(a['running'] == 'true' for a in actuators)  # stepping during the mission
    # the timer statistics are on /diagnostics, no longer in the nodes' shutdown output
    for log in (recorded_run / 'logs').glob('*.log'):
        assert 'intervals:' not in log.read_text(), log.name
