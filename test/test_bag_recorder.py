"""Recorder, SIGKILL + recover, and replay with real processes on a leased ROS domain."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import struct
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.exceptions import McapError
from mcap.records import Message
from mcap.stream_reader import StreamReader
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader

from glider_ros.bag import reader
from glider_ros.bag.qos import qos_to_dict
from glider_ros.bag.recover import recover
from glider_ros.bag.synthetic import TOPICS, tick_messages
from glider_ros.bag.writer import BagWriter

TOPIC_NAMES = ['/clock', '/glider/odom', '/glider/internal_state', '/glider/actuator_cmd']
PYTHON = sys.executable
NodeProcess = Any  # test/conftest.py's NodeProcess (from the node_process fixture)
Start = Callable[..., NodeProcess]


def _recorder(start: Start, bag: Path, *extra: str) -> NodeProcess:
    rec = start([PYTHON, '-m', 'glider_ros.nodes.recorder', str(bag), '--topics',
                 *TOPIC_NAMES, *extra], name='recorder')
    rec.wait_for_output('recording into', timeout=30.0)
    return rec


def _synthetic(start: Start, count: int, rate: float) -> NodeProcess:
    return start([PYTHON, '-m', 'glider_ros.bag.synthetic', '--count', str(count),
                  '--rate', str(rate)], name='synthetic')


def _published(proc: NodeProcess, timeout: float) -> dict[str, int]:
    assert proc.wait(timeout) == 0, proc.output()
    line = [x for x in proc.output().splitlines() if x.startswith('{"published"')][-1]
    return json.loads(line)['published']


def test_round_trip_without_loss(node_process: Start, tmp_path: Path) -> None:
    bag = tmp_path / 'rt'
    rec = _recorder(node_process, bag)
    pub = _synthetic(node_process, count=500, rate=250.0)  # 1,000 msg/s for 2 s
    published = _published(pub, timeout=60.0)
    assert rec.stop() == 0, rec.output()
    assert published == dict.fromkeys(TOPIC_NAMES, 500)
    info = reader.summary(bag)
    assert {t.name: t.message_count for t in info.topics} == published
    qos = {t.name: t.offered_qos_profiles[0] for t in info.topics}
    assert all(q['reliability'] == 'reliable' for q in qos.values())
    # payloads: decoded content equals what was published, in order, per topic
    seen = dict.fromkeys(TOPIC_NAMES, 0)
    with AnyReader([bag]) as any_reader:
        for con, t_log, raw in any_reader.messages():
            k = seen[con.topic]
            seen[con.topic] += 1
            msg = any_reader.deserialize(raw, con.msgtype)
            relative = con.topic.removeprefix('/glider/') if con.topic != '/clock' else '/clock'
            expected = tick_messages(k)[relative]
            assert len(raw) == len(serialize_message(expected))
            stamp = msg.clock if con.topic == '/clock' else msg.header.stamp
            want = expected.clock if con.topic == '/clock' else expected.header.stamp
            assert (stamp.sec, stamp.nanosec) == (want.sec, want.nanosec)
            assert t_log > 0
    assert seen == published
    # raw bytes: our reader and rosbags see the same bytes (byte-identical storage)
    ours = [hashlib.sha256(m.data).digest() for m in reader.iter_messages(bag)]
    with AnyReader([bag]) as any_reader:
        theirs = [hashlib.sha256(raw).digest() for _, _, raw in any_reader.messages()]
    assert ours == theirs


def test_take_pause_batches_the_takes_without_loss(node_process: Start, tmp_path: Path) -> None:
    """After each take the recorder sleeps ``take_pause``: at most one wake-up per pause
    takes messages (1,000 msg/s arrive; each wake-up takes a batch), and none is lost."""
    bag = tmp_path / 'paused'
    t0 = time.monotonic()
    rec = _recorder(node_process, bag, '--ros-args', '-p', 'take_pause:=0.2')
    published = _published(_synthetic(node_process, count=500, rate=250.0), timeout=60.0)
    assert rec.stop() == 0, rec.output()
    elapsed = time.monotonic() - t0  # bounds the recorder's own run
    assert published == dict.fromkeys(TOPIC_NAMES, 500)
    assert {t.name: t.message_count for t in reader.summary(bag).topics} == published
    takes = int(re.search(r'; (\d+) takes\)', rec.output()).group(1))
    assert 1 <= takes <= elapsed / 0.2 + 1, (takes, elapsed)


def test_payloads_byte_identical(node_process: Start, tmp_path: Path) -> None:
    """Publish stored CDR bytes with glider-replay; the recording holds the same bytes."""
    source = tmp_path / 'source'
    sent = []
    with BagWriter(source) as w:
        ids = {t: w.add_topic(n, f'{c.__module__.split(".")[0]}/msg/{c.__name__}',
                              [qos_to_dict(QoSProfile(depth=10))])
               for (t, c), n in zip(TOPICS.items(), TOPIC_NAMES, strict=True)}
        t0 = time.time_ns()
        for k in range(200):
            for n, (topic, msg) in enumerate(tick_messages(k).items()):
                sent.append(serialize_message(msg))
                w.write(ids[topic], sent[-1], t0 + k * 5_000_000 + n * 1_000_000)
    bag = tmp_path / 'copy'
    rec = _recorder(node_process, bag)
    replay = node_process([PYTHON, '-m', 'glider_ros.cli.replay', str(source), '--quiet',
                           '--wait-subscribers', '20'], name='replay')
    assert replay.wait(60.0) == 0, replay.output()
    assert rec.stop() == 0, rec.output()
    got = [m.data for m in reader.iter_messages(bag)]
    assert got == sent


def test_sigkill_then_recover(node_process: Start, tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    rec = _recorder(node_process, bag)
    rate = 500.0  # ticks/s, 2,000 msg/s
    pub = _synthetic(node_process, count=3000, rate=rate)
    pub.wait_for_output('ready', timeout=30.0)
    mcap_file = bag / 'killed_0.mcap'
    size0 = mcap_file.stat().st_size
    deadline = time.monotonic() + 30.0
    while mcap_file.stat().st_size < size0 + 200_000:  # several flushed chunks on disk
        assert time.monotonic() < deadline, rec.output()
        time.sleep(0.01)
    time.sleep(0.6)  # not a synchronisation: puts the kill away from the flush just seen
    os.killpg(rec.proc.pid, signal.SIGKILL)
    killed_ns = time.time_ns()
    rec.proc.wait(10.0)
    published = _published(pub, timeout=60.0)
    assert not (bag / 'metadata.yaml').exists()
    streamed, last_log = 0, 0
    with open(mcap_file, 'rb') as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Message):
                    streamed += 1
                    last_log = max(last_log, record.log_time)
        except (McapError, struct.error):
            pass  # the truncation of an unfinished file
    assert streamed > 0
    lost_s = (killed_ns - last_log) * 1e-9
    assert lost_s < 1.5, f'{lost_s:.3f} s of messages lost (flush period 1 s)'
    report = recover(bag)
    assert report.message_count == streamed
    counts = reader.summary(bag).topics
    with AnyReader([bag]) as any_reader:
        n_rosbags = sum(1 for _ in any_reader.messages())
    n_mcap = sum(1 for _ in reader.iter_decoded(bag))
    assert n_rosbags == n_mcap == streamed == sum(t.message_count for t in counts)
    print(f'SIGKILL: published {sum(published.values())}, recovered {streamed}, '
          f'last recovered message {lost_s:.3f} s before the kill')


def test_replay_timing_and_order(node_process: Start, tmp_path: Path) -> None:
    source = tmp_path / 'source'
    qos = qos_to_dict(QoSProfile(depth=10))
    t0 = time.time_ns()
    with BagWriter(source) as w:
        ids = {t: w.add_topic(n, f'{c.__module__.split(".")[0]}/msg/{c.__name__}', [qos])
               for (t, c), n in zip(TOPICS.items(), TOPIC_NAMES, strict=True)}
        for k in range(150):  # 3 s of recorded time, 20 ms ticks, 2 ms between topics
            for n, (topic, msg) in enumerate(tick_messages(k).items()):
                w.write(ids[topic], serialize_message(msg), t0 + k * 20_000_000 + n * 2_000_000)
    rate = 2.0
    bag = tmp_path / 'replayed'
    rec = _recorder(node_process, bag)
    replay = node_process([PYTHON, '-m', 'glider_ros.cli.replay', str(source), '--rate',
                           str(rate), '--wait-subscribers', '20'],
                          name='replay')
    assert replay.wait(60.0) == 0, replay.output()
    assert 'done: 600 messages' in replay.output()
    assert rec.stop() == 0, rec.output()
    src = list(reader.iter_messages(source))
    out = list(reader.iter_messages(bag))
    assert [(m.topic, m.data) for m in out] == [(m.topic, m.data) for m in src]
    # the replay's own timing: when it published each message (the DDS source timestamp the
    # recorder keeps as publish_time), against when it was due (bag time / rate). The
    # recorder's receive times (log_time) add the recorder's and the machine's scheduling:
    # at load 15 their 95th percentile left the 20 ms bound (a flake of the measure, not of
    # the replay)
    due = (np.array([m.log_time_ns for m in src]) - src[0].log_time_ns) * 1e-9 / rate
    late = (np.array([m.publish_time_ns for m in out]) - out[0].publish_time_ns) * 1e-9 - due
    print(f'replay lateness at rate {rate} (to the first message): median '
          f'{np.median(late) * 1e3:.2f} ms, 95 % {np.percentile(late, 95) * 1e3:.2f} ms, '
          f'max {late.max() * 1e3:.2f} ms')
    # a load only delays a message (then it goes at once: the replay runs late, never
    # skips), so the least lateness of a stretch is its schedule: the same at the start and
    # at the end of the replay, or it drifted (a wrong rate, or sleeps that add up)
    quarter = len(late) // 4
    drift = late[-quarter:].min() - late[:quarter].min()
    assert abs(drift) < 0.010, f'the schedule drifted {drift * 1e3:.1f} ms'
    # never faster than asked: no message goes before it is due
    achieved = float(replay.output().split('rate achieved ')[1].split('x')[0])
    assert achieved <= rate, replay.output()
    assert {t.name for t in reader.summary(bag).topics} >= {'/clock'}


@pytest.mark.parametrize('topics', [['/glider/odom']])
def test_replay_topic_subset(node_process: Start, tmp_path: Path, topics: list[str]) -> None:
    source = tmp_path / 'source'
    with BagWriter(source) as w:
        ids = {t: w.add_topic(n, f'{c.__module__.split(".")[0]}/msg/{c.__name__}',
                              [qos_to_dict(QoSProfile(depth=10))])
               for (t, c), n in zip(TOPICS.items(), TOPIC_NAMES, strict=True)}
        t0 = time.time_ns()
        for k in range(50):
            for n, (topic, msg) in enumerate(tick_messages(k).items()):
                w.write(ids[topic], serialize_message(msg), t0 + k * 1_000_000 + n)
    bag = tmp_path / 'subset'
    rec = _recorder(node_process, bag)
    replay = node_process([PYTHON, '-m', 'glider_ros.cli.replay', str(source), '--topics',
                           *topics, '--wait-subscribers', '20'],
                          name='replay')
    assert replay.wait(60.0) == 0, replay.output()
    assert rec.stop() == 0, rec.output()
    assert {t.name: t.message_count for t in reader.summary(bag).topics} == {topics[0]: 50}


def _source_bag(path: Path, ticks: int, tick_ns: int) -> list[bytes]:
    """A bag of the synthetic topics, ``ticks`` ticks ``tick_ns`` apart (receive time)."""
    sent = []
    with BagWriter(path) as w:
        ids = {t: w.add_topic(n, f'{c.__module__.split(".")[0]}/msg/{c.__name__}',
                              [qos_to_dict(QoSProfile(depth=10))])
               for (t, c), n in zip(TOPICS.items(), TOPIC_NAMES, strict=True)}
        t0 = time.time_ns()
        for k in range(ticks):
            for n, (topic, msg) in enumerate(tick_messages(k).items()):
                sent.append(serialize_message(msg))
                w.write(ids[topic], sent[-1], t0 + k * tick_ns + n * 1000)
    return sent


def test_replay_waits_for_its_subscriber_by_default(node_process: Start,
                                                    tmp_path: Path) -> None:
    """The replay starts before anyone listens: it waits (no option needed), loses nothing
    and reports the rate it achieved."""
    source = tmp_path / 'source'
    sent = _source_bag(source, 2000, 2_000_000)  # 4 s of bag
    replay = node_process([PYTHON, '-m', 'glider_ros.cli.replay', str(source), '--rate', '5'],
                          name='replay')
    time.sleep(3.0)  # not a synchronisation: the recorder comes late on purpose
    assert replay.proc.poll() is None, replay.output()
    bag = tmp_path / 'late'
    rec = _recorder(node_process, bag)
    assert replay.wait(90.0) == 0, replay.output()
    assert rec.stop() == 0, rec.output()
    for n, topic in enumerate(TOPIC_NAMES):  # per topic: receive order across topics varies
        assert [m.data for m in reader.iter_messages(bag, [topic])] == sent[n::4], topic
    assert 'rate achieved' in replay.output() and '(asked 5x)' in replay.output()


def test_replay_never_drops_for_a_stalled_reader(node_process: Start, tmp_path: Path) -> None:
    """The recorder is stopped (SIGSTOP) for 2 s while the replay sends 12,000 msg/s (more
    than a keep-all history holds): the replay keeps what is not acknowledged, waits while
    its history is full, and the recording is complete."""
    source = tmp_path / 'source'
    sent = _source_bag(source, 6000, 1_000_000)  # 6 s of bag at 4,000 msg/s
    bag = tmp_path / 'stalled'
    rec = _recorder(node_process, bag)
    replay = node_process([PYTHON, '-m', 'glider_ros.cli.replay', str(source), '--quiet',
                           '--rate', '3', '--wait-subscribers', '20'], name='replay')
    mcap_file = bag / 'stalled_0.mcap'
    size0 = mcap_file.stat().st_size
    deadline = time.monotonic() + 30.0
    while mcap_file.stat().st_size == size0:  # the replay is under way
        assert time.monotonic() < deadline, rec.output()
        time.sleep(0.01)
    os.killpg(rec.proc.pid, signal.SIGSTOP)
    time.sleep(2.0)
    os.killpg(rec.proc.pid, signal.SIGCONT)
    assert replay.wait(90.0) == 0, replay.output()
    assert rec.stop() == 0, rec.output()
    for n, topic in enumerate(TOPIC_NAMES):  # per topic: the stall reorders topics
        assert [m.data for m in reader.iter_messages(bag, [topic])] == sent[n::4], topic
