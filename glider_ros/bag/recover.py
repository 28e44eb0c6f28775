"""Turn the remains of a crashed recording into a complete bag.

A killed recorder leaves its last MCAP file without summary and footer (possibly with a
torn last record) and a metadata.yaml that is missing or describes only the files finished
before. Each file without a valid summary is read with the stream reader up to its
truncation and rewritten as a complete MCAP file (the damaged one is kept as
``<name>.damaged``); then metadata.yaml is written for all files.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from glider_ros.bag.metadata import (
    BagSummary,
    FileRecord,
    TopicRecord,
    parse_qos_yaml,
    write_metadata_file,
)
from glider_ros.bag.reader import file_topics, mcap_paths
from glider_ros.bag.writer import ChannelSpec, McapFile

DAMAGED_SUFFIX = '.damaged'
_TRUNCATION = (McapError, struct.error, EOFError, ValueError)


@dataclass(frozen=True)
class RecoveryReport:
    """Outcome of :func:`recover`: messages per topic, files rewritten, why reading stopped."""

    bag_dir: Path
    counts: dict[str, int]
    rewritten: list[str]
    stop_reason: str

    @property
    def message_count(self) -> int:
        """Total number of messages in the recovered bag."""
        return sum(self.counts.values())


def _custom_data(record: Metadata) -> dict[str, str]:
    info = yaml.safe_load(record.metadata.get('serialized_metadata', '') or '{}') or {}
    return {str(k): str(v) for k, v in (info.get('custom_data') or {}).items()}


def _intact(path: Path) -> tuple[FileRecord, dict[str, str]] | None:
    """File record and custom_data of a complete MCAP file, or None if it is damaged."""
    try:
        with open(path, 'rb') as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            custom: dict[str, str] = {}
            for record in reader.iter_metadata():
                if record.name == 'rosbag2':
                    custom = _custom_data(record)
    except _TRUNCATION:
        return None
    stats = summary.statistics
    record = FileRecord(path.name, stats.message_start_time,
                        stats.message_end_time - stats.message_start_time, stats.message_count)
    return record, custom


def _rewrite(source: Path, target: Path, compression: str
             ) -> tuple[FileRecord, dict[str, TopicRecord], dict[str, str], str]:
    """Copy what the stream reader reads of ``source`` into a complete file ``target``."""
    schemas: dict[int, Schema] = {}
    index_of: dict[int, int] = {}
    topics: dict[str, TopicRecord] = {}
    by_index: list[TopicRecord] = []
    custom: dict[str, str] = {}
    stop_reason = 'complete file'
    out = McapFile(target, compression, 1 << 20)
    with open(source, 'rb') as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in index_of:
                    schema = schemas[record.schema_id]
                    topic = TopicRecord(
                        record.topic, schema.name,
                        parse_qos_yaml(record.metadata.get('offered_qos_profiles', '')),
                        record.metadata.get('topic_type_hash', ''))
                    index_of[record.id] = len(by_index)
                    out.register(len(by_index), ChannelSpec(topic, schema.data.decode(),
                                                            dict(record.metadata)))
                    by_index.append(topic)
                    topics[topic.name] = topic
                elif isinstance(record, Message) and record.channel_id in index_of:
                    out.write(index_of[record.channel_id], record.data, record.log_time,
                              record.publish_time)
                    by_index[index_of[record.channel_id]].message_count += 1
                elif isinstance(record, Metadata) and record.name == 'rosbag2':
                    custom = _custom_data(record)
        except _TRUNCATION as err:
            stop_reason = f'{type(err).__name__} at byte {stream.tell()} of {source.name}'
    out.close(BagSummary(files=[out.record], topics=list(topics.values()),
                         custom_data=custom))
    return out.record, topics, custom, stop_reason


def recover(bag_dir: str | os.PathLike[str], *, compression: str = 'zstd') -> RecoveryReport:
    """Complete every damaged ``<bag>_<n>.mcap`` of ``bag_dir`` and write metadata.yaml.

    Raises FileNotFoundError if there is no MCAP file.
    """
    bag_dir = Path(bag_dir)
    meta = bag_dir / 'metadata.yaml'
    if meta.exists():
        meta.unlink()  # describes at most the files finished before the crash
    for damaged in bag_dir.glob(f'*.mcap{DAMAGED_SUFFIX}'):
        original = damaged.with_name(damaged.name.removesuffix(DAMAGED_SUFFIX))
        if not original.exists():  # an earlier recover stopped after keeping the original
            os.replace(damaged, original)
    summary = BagSummary()
    by_name: dict[str, TopicRecord] = {}
    rewritten: list[str] = []
    stop_reason = 'all files complete'
    for path in mcap_paths(bag_dir):
        intact = _intact(path)
        if intact is not None:
            record, custom = intact
            topics = file_topics(path)
        else:
            work = path.with_name(f'.{path.name}.recover')
            record, topics, custom, stop_reason = _rewrite(path, work, compression)
            os.replace(path, path.with_name(path.name + DAMAGED_SUFFIX))
            os.replace(work, path)
            record.path = path.name
            rewritten.append(path.name)
        summary.files.append(record)
        summary.custom_data.update(custom)
        for name, topic in topics.items():
            if name in by_name:
                by_name[name].message_count += topic.message_count
            else:
                by_name[name] = topic
    summary.topics = list(by_name.values())
    write_metadata_file(bag_dir, summary)
    return RecoveryReport(bag_dir, {t.name: t.message_count for t in summary.topics},
                          rewritten, stop_reason)
