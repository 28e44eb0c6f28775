"""Read bags written by :class:`glider_ros.bag.writer.BagWriter` (or by rosbag2, MCAP)."""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from glider_ros.bag.metadata import (
    METADATA_FILE,
    BagSummary,
    TopicRecord,
    parse_qos_yaml,
    read_metadata_file,
)


@dataclass(frozen=True)
class BagMessage:
    """One message: topic, type, receive (log) and source (publish) time in ns, CDR bytes."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


def mcap_paths(bag_dir: str | os.PathLike[str]) -> list[Path]:
    """The bag's MCAP files in order: from metadata.yaml, else ``<bag>_<n>.mcap`` by n."""
    bag_dir = Path(bag_dir)
    if (bag_dir / METADATA_FILE).is_file():
        return [bag_dir / f.path for f in read_metadata_file(bag_dir).files]
    pattern = re.compile(rf'{re.escape(bag_dir.name)}_(\d+)\.mcap')
    numbered = [(int(m.group(1)), p) for p in bag_dir.iterdir()
                if (m := pattern.fullmatch(p.name))]
    files = [p for _, p in sorted(numbered)]
    if not files:
        raise FileNotFoundError(f'{bag_dir}: no {bag_dir.name}_<n>.mcap file')
    return files


def file_topics(path: Path) -> dict[str, TopicRecord]:
    """Topics of one MCAP file from its summary (channels, schemas, statistics)."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    if summary is None:
        raise ValueError(f'{path}: MCAP file has no summary (run glider-recover)')
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    result = {}
    for cid, channel in summary.channels.items():
        schema = summary.schemas[channel.schema_id]
        result[channel.topic] = TopicRecord(
            name=channel.topic, type=schema.name,
            offered_qos_profiles=parse_qos_yaml(channel.metadata.get('offered_qos_profiles', '')),
            type_description_hash=channel.metadata.get('topic_type_hash', ''),
            message_count=int(counts.get(cid, 0)))
    return result


def topics(bag_dir: str | os.PathLike[str]) -> dict[str, TopicRecord]:
    """Topics of the bag from the MCAP summaries, message counts summed over the files."""
    result: dict[str, TopicRecord] = {}
    for path in mcap_paths(bag_dir):
        for name, record in file_topics(path).items():
            if name in result:
                result[name].message_count += record.message_count
            else:
                result[name] = record
    return result


def summary(bag_dir: str | os.PathLike[str]) -> BagSummary:
    """The bag's ``metadata.yaml``."""
    return read_metadata_file(Path(bag_dir))


def iter_messages(bag_dir: str | os.PathLike[str],
                  topic_names: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Serialized messages in log-time order, optionally only of ``topic_names``."""
    wanted = None if topic_names is None else list(topic_names)
    for path in mcap_paths(bag_dir):
        with open(path, 'rb') as stream:
            for schema, channel, message in make_reader(stream).iter_messages(topics=wanted):
                yield BagMessage(channel.topic, schema.name if schema else '',
                                 message.log_time, message.publish_time, message.data)


def iter_decoded(bag_dir: str | os.PathLike[str], topic_names: Iterable[str] | None = None
                 ) -> Iterator[tuple[BagMessage, Any]]:
    """Like :func:`iter_messages` with each message decoded (mcap_ros2, from the schema)."""
    wanted = None if topic_names is None else list(topic_names)
    for path in mcap_paths(bag_dir):
        with open(path, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=wanted):
                yield (BagMessage(channel.topic, schema.name if schema else '',
                                  message.log_time, message.publish_time, message.data),
                       decoded)
