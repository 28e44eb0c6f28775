"""The follow_waypoints action in the bag (issue 14, the recorder): its feedback topic
(glider_msgs/action/FollowWaypoints_FeedbackMessage) and goal status topic recorded with
rosbag2-layout schemas built from the installed .action file, read back by rosbags, by
mcap_ros2, by Foxglove's decoders and by the bag analysis, which puts the feedback in the
waypoint metrics and waypoints.png."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from rosbags.highlevel import AnyReader

from glider_ros.bag import msgdefs, reader
from glider_ros.bag.analysis import FEEDBACK, GOAL_STATUS, load_series

MISSION = [sys.executable, '-m', 'glider_ros.cli.mission']
FOXGLOVE = Path(__file__).resolve().parents[1] / 'tools' / 'foxglove'
PLAN = """mission:
  name: two_short
  scenario: aligned_3d
  arrival_radius: 40.0
  waypoints:
    - {north: 150.0, east: 20.0, name: A}
    - {north: 150.0, east: 300.0, name: B}
  limits: {mission_time: 450.0}
"""


def test_action_schemas_come_from_the_action_file() -> None:
    """The feedback message's schema: goal_id and the .action's feedback section with their
    dependencies in rosbag2's layout; the hash is the action's .json one; a name that is no
    part of an action is refused."""
    text = msgdefs.schema_text(FEEDBACK)
    blocks = text.split(f'\n{msgdefs.SEPARATOR}\n')
    assert blocks[0] == 'unique_identifier_msgs/UUID goal_id\nFollowWaypoints_Feedback feedback\n'
    heads = [b.split('\n', 1)[0] for b in blocks[1:]]
    assert heads == ['MSG: unique_identifier_msgs/UUID',
                     'MSG: glider_msgs/action/FollowWaypoints_Feedback',
                     'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time']
    action = msgdefs.action_file('glider_msgs', 'FollowWaypoints').read_text()
    feedback = re.split(r'^---[ \t]*$', action, flags=re.M)[2].strip('\n') + '\n'
    assert blocks[2].split('\n', 1)[1] == feedback
    goal = msgdefs.schema_text('glider_msgs/action/FollowWaypoints_Goal')
    assert 'geometry_msgs/PointStamped[] waypoints' in goal.split(msgdefs.SEPARATOR)[0]
    entries = json.loads(msgdefs.action_file('glider_msgs', 'FollowWaypoints')
                         .with_suffix('.json').read_text())['type_hashes']
    assert msgdefs.type_hash(FEEDBACK) == next(
        e['hash_string'] for e in entries if e['type_name'] == FEEDBACK)
    with pytest.raises(msgdefs.MessageDefinitionError, match='not a message of an action'):
        msgdefs.schema_text('glider_msgs/action/FollowWaypoints_SendGoal')


def test_recorded_mission_has_the_action_feedback(ros_env: dict[str, str],
                                                  tmp_path: Path) -> None:
    """A short waypoint mission through the graph (real processes, DDS, the recorder): the
    feedback of every guidance period and the goal status are in the bag, every reader opens
    them, and the analysis gives the per-leg ETA and the feedback panel."""
    plan = tmp_path / 'two_short.yaml'
    plan.write_text(PLAN)
    out = subprocess.run([*MISSION, '--mission', str(plan), '--json', '--runs',
                          str(tmp_path / 'runs'), '--wall-limit', '300'],
                         env=ros_env, capture_output=True, text=True, timeout=400)
    assert out.stdout.strip(), out.stderr
    doc = json.loads(out.stdout)
    assert doc['stopped_by'] == 'time_limit', out.stderr
    bag = Path(doc['run_dir']) / 'bag'
    recorded = reader.topics(bag)
    fb_topic, st_topic = '/glider/follow_waypoints/_action/feedback', \
        '/glider/follow_waypoints/_action/status'
    assert recorded[fb_topic].type == FEEDBACK and recorded[st_topic].type == GOAL_STATUS
    s = load_series(bag)
    # every feedback the runner counted, one per guidance period (1 s) of the mission
    assert len(s.t_feedback) == doc["feedback_messages"] >= 440
    assert np.allclose(np.diff(s.t_feedback), 1.0)
    with AnyReader([bag]) as any_reader:  # rosbags, types from the bag's schemas
        conns = [c for c in any_reader.connections if c.topic in (fb_topic, st_topic)]
        decoded = {c.topic: [any_reader.deserialize(raw, c.msgtype) for c, _, raw in
                             any_reader.messages(connections=[c])] for c in conns}
    fbs = decoded[fb_topic]
    assert [m.feedback.distance for m in fbs] == pytest.approx(s.feedback[:, 2].tolist())
    assert fbs[0].feedback.waypoint_name == 'A' and fbs[-1].feedback.waypoint_name == 'B'
    assert {st.status for m in decoded[st_topic] for st in m.status_list} >= {2}  # executing
    mcap_fb = [d for _, d in reader.iter_decoded(bag, [fb_topic])]  # mcap_ros2
    assert [m.feedback.leg for m in mcap_fb] == s.feedback[:, 0].astype(int).tolist()
    assert bytes(mcap_fb[0].goal_id.uuid) == bytes(fbs[0].goal_id.uuid)
    ours = json.loads((Path(doc['run_dir']) / 'analysis' / 'metrics.json').read_text())
    action = ours['action']
    assert action['feedback_messages'] == len(s.t_feedback) and action['goals'] == 1
    assert action['feedback_period_s'] == pytest.approx(1.0)
    assert ['accepted', 'executing'] == action['goal_status'][0][:2]
    a, b = ours['waypoints']
    assert a['name'] == 'A' and a['reached_time_s'] is not None
    # the ETA the first feedback of leg A announced (to the waypoint, at the horizontal speed
    # through the water) and the time it took to its arrival circle, 40 m nearer: in still
    # water the sawtooth keeps that speed, so they agree to a few percent over that distance
    d0 = float(s.feedback[0, 2])
    assert a['feedback_time_to_reach_s'] == pytest.approx(
        a['feedback_eta_s'] * (d0 - 40.0) / d0, rel=0.03)
    assert b['feedback_eta_s'] > 0.0 and b['feedback_time_to_reach_s'] is None
    with Image.open(Path(doc['run_dir']) / 'analysis' / 'waypoints.png') as img:
        assert img.size[0] > 600
    node = shutil.which('node')
    if node and (FOXGLOVE / 'node_modules').is_dir():  # Foxglove's own decoders
        done = subprocess.run([node, str(FOXGLOVE / 'foxglove_decode.mjs'), str(bag)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stdout + done.stderr
        assert re.search(rf'_action/feedback +{FEEDBACK} +{len(s.t_feedback)}\n', done.stdout)
