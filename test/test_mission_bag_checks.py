"""What glider-mission checks in the bag its recorder closed, from ONE read of its metadata:
the messages the recorder lost, the odometry samples it holds, and (test_graph_runner) the
outcome it adds when the runner stopped the run."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from glider_msgs.msg import InternalState
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage

from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.writer import BagWriter
from glider_ros.cli.mission import bag_incomplete, bag_info, bag_losses, bag_short_of

NS = 1_000_000_000


def _bag(path: Path, odom: int, clock: int = 0, internal: int = 0, tf: int = 0,
         **custom: str) -> Path:
    """A bag of ``odom`` /glider/odom messages (and so many /clock, internal_state, /tf)."""
    with BagWriter(path, custom_data=custom) as w:
        for name, type_name, msg, n in (
                ('/glider/odom', 'nav_msgs/msg/Odometry', Odometry(), odom),
                ('/clock', 'rosgraph_msgs/msg/Clock', Clock(), clock),
                ('/glider/internal_state', 'glider_msgs/msg/InternalState', InternalState(),
                 internal),
                ('/tf', 'tf2_msgs/msg/TFMessage', TFMessage(), tf)):
            if not n:
                continue
            topic = w.add_topic(name, type_name, [qos_to_dict(QoSProfile(depth=10))])
            for k in range(n):
                w.write(topic, serialize_message(msg), 1_700_000_000 * NS + k * NS)
    return path


def test_losses_and_samples_come_from_one_metadata_read(tmp_path: Path) -> None:
    info = bag_info(_bag(tmp_path / 'bag', 5, messages_lost='3',
                         messages_lost_by_topic='/glider/odom=2,/glider/setpoint=1'))
    assert info is not None
    assert bag_losses(info) == {'/glider/odom': 2, '/glider/setpoint': 1}
    assert bag_short_of(info, '/glider', 5) == [
        f'the bag holds 0 of the 5 {t} samples the runner received'
        for t in ('/glider/internal_state', '/clock', '/tf')]
    assert bag_short_of(info, '/glider/', 7)[0] == ('the bag holds 5 of the 7 /glider/odom '
                                                    'samples the runner received')
    assert bag_short_of(info, '/other', 1)[0] == ('the bag holds 0 of the 1 /other/odom '
                                                  'samples the runner received')


def test_the_bag_is_complete_with_every_state_topic(tmp_path: Path) -> None:
    """odom, internal_state, /clock and /tf: one per state the runner received (a bag whose
    /clock ended at a recorder's stall, no loss reported, was taken for complete)."""
    info = bag_info(_bag(tmp_path / 'bag', 4, clock=4, internal=4, tf=4))
    assert bag_short_of(info, '/glider', 4) == []
    assert bag_incomplete(bag_losses(info), bag_short_of(info, '/glider', 4)) is None
    info = bag_info(_bag(tmp_path / 'short', 4, clock=2, internal=4, tf=4))
    assert bag_short_of(info, '/glider', 4) == [
        'the bag holds 2 of the 4 /clock samples the runner received']
    assert bag_incomplete({'/glider/setpoint': 1, '/glider/odom': 2},
                          bag_short_of(info, '/glider', 4)) == (
        'the recorder lost 3 message(s) (/glider/odom=2, /glider/setpoint=1); the bag holds '
        '2 of the 4 /clock samples the runner received: the bag is incomplete')
    assert bag_incomplete({}, []) is None


def test_a_bag_without_metadata_says_nothing(tmp_path: Path) -> None:
    """No metadata.yaml (a recorder killed before it wrote one): no losses, no shortfall."""
    assert bag_info(tmp_path / 'nothing') is None
    assert bag_losses(None) is None and bag_short_of(None, '/glider', 10) == []
    info = bag_info(_bag(tmp_path / 'bag', 1))  # a recorder that did not count losses
    assert info is not None and bag_losses(info) is None


def test_an_analysis_stopped_by_a_signal_says_so(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    # a SIGTERM to the runner's process group (timeout, a logout) stops glider-analyze too:
    # the runner said "glider-analyze failed on BAG:" and nothing more
    import glider_ros.cli.mission as mission
    monkeypatch.setattr(mission, 'executable', lambda name: [
        sys.executable, '-c', 'import os, signal; os.kill(os.getpid(), signal.SIGTERM)'])
    bag = _bag(tmp_path / 'bag', 2)
    with pytest.raises(RuntimeError) as err:
        mission.analyze(bag, tmp_path / 'analysis', {})
    assert str(err.value) == (f'glider-analyze was stopped (SIGTERM): the figures are not '
                              f'drawn; run glider-analyze {bag} --out {tmp_path / "analysis"}')
