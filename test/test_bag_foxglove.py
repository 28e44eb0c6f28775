"""Foxglove's own libraries (@mcap/core indexed and stream readers, @foxglove/rosmsg and
rosmsg2-serialization) decode every message of a bag from the writer, and refuse an
unfinished file. Needs ``node`` and ``tools/foxglove/node_modules`` (``npm ci`` there)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from glider_msgs.msg import GlideSetpoint, GuidanceStatus
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.synthetic import TOPICS, tick_messages
from glider_ros.bag.writer import BagWriter

TOOL = Path(__file__).resolve().parents[1] / 'tools' / 'foxglove'
SCRIPT = TOOL / 'foxglove_decode.mjs'
NODE = shutil.which('node')
TICKS = 50

pytestmark = [
    pytest.mark.skipif(NODE is None, reason='node (Node.js) is not on PATH'),
    pytest.mark.skipif(not (TOOL / 'node_modules').is_dir(),
                       reason='tools/foxglove/node_modules is missing: run `npm ci` in '
                              'tools/foxglove (or `make check-foxglove BAG=...` once)'),
]


def _write_bag(bag: Path) -> None:
    qos = [qos_to_dict(QoSProfile(depth=10))]
    with BagWriter(bag) as w:
        ids = {t: w.add_topic('/clock' if t == '/clock' else f'/glider/{t}',
                              f'{c.__module__.split(".")[0]}/msg/{c.__name__}', qos)
               for t, c in TOPICS.items()}
        setpoint = w.add_topic('/glider/setpoint', 'glider_msgs/msg/GlideSetpoint', qos)
        status = w.add_topic('/glider/guidance_status', 'glider_msgs/msg/GuidanceStatus', qos)
        for k in range(TICKS):
            log = 1_700_000_000_000_000_000 + k * 10_000_000
            for topic, msg in tick_messages(k).items():
                w.write(ids[topic], serialize_message(msg), log)
            w.write(setpoint, serialize_message(GlideSetpoint(mode=k % 6, xi_d=0.1)), log)
            st = GuidanceStatus(mission_state=1, mode=2, message=f'tick {k}')
            st.target.header.frame_id = 'odom'
            w.write(status, serialize_message(st), log)


def _check(path: Path) -> subprocess.CompletedProcess[str]:
    assert NODE is not None
    return subprocess.run([NODE, str(SCRIPT), str(path)], capture_output=True, text=True,
                          timeout=120, check=False)


def test_foxglove_decodes_every_message(tmp_path: Path) -> None:
    bag = tmp_path / 'fox'
    _write_bag(bag)
    done = _check(bag)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith(f'{bag / "fox_0.mcap"}: profile=ros2')
    for topic, type_name in (('/clock', 'rosgraph_msgs/msg/Clock'),
                             ('/glider/odom', 'nav_msgs/msg/Odometry'),
                             ('/glider/internal_state', 'glider_msgs/msg/InternalState'),
                             ('/glider/actuator_cmd', 'glider_msgs/msg/ActuatorCommand'),
                             ('/glider/setpoint', 'glider_msgs/msg/GlideSetpoint'),
                             ('/glider/guidance_status', 'glider_msgs/msg/GuidanceStatus')):
        assert any(line.split() == [topic, type_name, str(TICKS)] for line in lines), topic
    assert lines[-1].strip() == 'OK'


def test_foxglove_check_fails_on_an_unfinished_file(tmp_path: Path) -> None:
    bag = tmp_path / 'cut'
    _write_bag(bag)
    mcap = bag / 'cut_0.mcap'
    mcap.write_bytes(mcap.read_bytes()[:-200])  # summary and footer gone
    done = _check(bag)
    assert done.returncode == 1
    assert 'FAIL' in done.stdout
