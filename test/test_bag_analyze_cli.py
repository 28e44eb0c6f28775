"""glider-analyze: one line and exit status 2 for anything but a complete mission bag
(naming glider-recover for a crashed one), and no write through a planted symbolic link."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest
from test_bag_writer import _mission_bag, _write_synthetic

from glider_ros.bag.metadata import read_metadata_file, write_metadata_file
from glider_ros.cli import analyze


def _crashed(bag: Path) -> None:
    _mission_bag(bag)
    (bag / 'metadata.yaml').unlink()
    data = (bag / f'{bag.name}_0.mcap').read_bytes()
    (bag / f'{bag.name}_0.mcap').write_bytes(data[:len(data) // 2])


def _bag_with_file(content: bytes) -> Callable[[Path], None]:
    def make(bag: Path) -> None:
        _mission_bag(bag)
        (bag / f'{bag.name}_0.mcap').write_bytes(content)
    return make


CASES: dict[str, tuple[Callable[[Path], None], str]] = {
    'missing': (lambda bag: None, 'no such bag directory'),
    'empty_dir': (lambda bag: bag.mkdir(), 'not a bag'),
    'not_a_bag': (lambda bag: (bag.mkdir(), (bag / 'notes.txt').write_text('hi')),
                  'not a bag'),
    'a_file': (lambda bag: bag.write_text('hello'), 'is a file'),
    'zero_byte': (_bag_with_file(b''), 'glider-recover'),
    'random': (_bag_with_file(os.urandom(4000)), 'not an MCAP file'),
    'truncated': (lambda bag: (_mission_bag(bag), (bag / f'{bag.name}_0.mcap').write_bytes(
        (bag / f'{bag.name}_0.mcap').read_bytes()[:3000])), 'glider-recover'),
    'unrecovered': (_crashed, 'glider-recover'),
    'no_odometry': (lambda bag: _write_synthetic(bag, 0), 'no nav_msgs/msg/Odometry'),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_bad_bag_is_one_line_exit_2(case: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    make, expected = CASES[case]
    bag = tmp_path / 'bag'
    make(bag)
    assert analyze.main([str(bag)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert err.startswith('glider-analyze: error: ') and expected in err, err


@pytest.mark.parametrize('args', [['--surface-depth', 'nan'], ['--surface-depth', '-50'],
                                  ['--depth-bounds', 'nan', '5'], ['--depth-bounds', '100', '2'],
                                  ['--depth-bounds', '2', 'inf']])
def test_bad_depth_options_are_one_line_exit_2(args: list[str], tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / 'mission'
    _mission_bag(bag)
    with pytest.raises(SystemExit) as stop:
        analyze.main([str(bag), *args])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith('glider-analyze: error: '), err
    assert not (bag / 'analysis').exists()  # refused before anything is written


def test_out_never_writes_through_a_planted_link(tmp_path: Path) -> None:
    bag = tmp_path / 'mission'
    _mission_bag(bag)
    victim = tmp_path / 'precious.txt'
    victim.write_text('keep me')
    out = tmp_path / 'out'
    out.mkdir()
    for name in ('metrics.json', 'path.png'):
        (out / name).symlink_to(victim)
    assert analyze.main([str(bag), '--out', str(out)]) == 0
    assert victim.read_text() == 'keep me'
    for name in ('metrics.json', 'path.png'):
        assert not (out / name).is_symlink() and (out / name).stat().st_size > 100
    assert not [p for p in out.iterdir() if p.name.endswith('.tmp')]


@pytest.mark.parametrize('linked', ['csv', 'analysis'])
def test_linked_directory_is_refused(linked: str, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / 'mission'
    _mission_bag(bag)
    elsewhere = tmp_path / 'elsewhere'
    elsewhere.mkdir()
    out = tmp_path / 'out'
    out.mkdir()
    argv = [str(bag), '--csv', '--out', str(out)]
    if linked == 'csv':
        (out / 'csv').symlink_to(elsewhere)
    else:
        (bag / 'analysis').symlink_to(elsewhere)
        argv = [str(bag)]
    assert analyze.main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and 'symbolic link' in err, err
    assert list(elsewhere.iterdir()) == []


def test_csv_writes_a_goal_uuid_as_hex(tmp_path: Path) -> None:
    """A uint8[16] UUID (the follow_waypoints feedback's goal id) is a hex string in the CSV,
    as in metrics.json (it was the bytes' repr, b'\\x8f...')."""
    import csv

    from glider_msgs.action import FollowWaypoints
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message

    from glider_ros.bag.analysis import write_csv
    from glider_ros.bag.qos import qos_to_dict
    from glider_ros.bag.writer import BagWriter

    goal = bytes(range(0x80, 0x90))
    bag = tmp_path / 'action'
    with BagWriter(bag) as w:
        topic = w.add_topic('/glider/follow_waypoints/_action/feedback',
                            'glider_msgs/action/FollowWaypoints_FeedbackMessage',
                            [qos_to_dict(QoSProfile(depth=10))])
        msg = FollowWaypoints.Impl.FeedbackMessage()
        msg.goal_id.uuid = list(goal)
        msg.feedback.leg = 2
        w.write(topic, serialize_message(msg), 1_000)
    (path,) = write_csv(bag, tmp_path / 'csv')
    with open(path, newline='') as f:
        (row,) = list(csv.DictReader(f))
    assert row['goal_id.uuid'] == goal.hex() and row['feedback.leg'] == '2'


def test_a_bag_with_lost_messages_says_so(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """The recorder's count of lost messages (custom_data) reaches metrics.json and a line on
    stderr (glider-analyze of a bag missing 81,825 messages gave no sign of it)."""
    bag = tmp_path / 'bag'
    _mission_bag(bag)
    info = read_metadata_file(bag)
    info.custom_data.update(messages_lost='7',
                            messages_lost_by_topic='/glider/odom=5,/clock=2')
    write_metadata_file(bag, info)
    out = tmp_path / 'out'
    assert analyze.main([str(bag), '--out', str(out)]) == 0
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['messages_lost'] == 7
    assert metrics['messages_lost_by_topic'] == {'/glider/odom': 5, '/clock': 2}
    err = capsys.readouterr().err
    assert 'the recorder lost 7 message(s) (/glider/odom=5, /clock=2)' in err
