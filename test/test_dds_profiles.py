"""The project's Fast DDS profiles give writers and readers the history their QoS asks for:
a reader of depth 10000 holds 8000 unread samples (Fast DDS's own resource limit, 5000, kept
5000 of them without a word: the recorder's queue_depth and the graph's stream depth were
5000 whatever they said)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from glider_ros.isolation import PROFILES_ENV, loopback_profile, shm_profile

pytestmark = pytest.mark.graph  # a real DDS participant on a leased domain

HELD = 8000

CODE = f'''
import time
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('depth_probe')
qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                 reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(String, 'depth_probe', qos)
sub = node.create_subscription(String, 'depth_probe', lambda m: None, qos, raw=True)
deadline = time.monotonic() + 20.0
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.05)
for i in range({HELD}):
    pub.publish(String(data=str(i)))
held, quiet = 0, time.monotonic()
while time.monotonic() - quiet < 1.0:
    if sub.handle.take_message(String, True) is None:
        time.sleep(0.01)
    else:
        held, quiet = held + 1, time.monotonic()
print(held)
'''


@pytest.mark.parametrize('profile', ['loopback', 'shm'])
def test_a_reader_holds_the_depth_it_asks_for(profile: str, ros_env: dict[str, str]) -> None:
    path = loopback_profile() if profile == 'loopback' else shm_profile()
    env = dict(ros_env, **{PROFILES_ENV: str(path)})
    out = subprocess.run([sys.executable, '-c', CODE], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.split()[-1]) == HELD, out.stdout
