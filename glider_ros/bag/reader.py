"""Read bags written by :class:`glider_ros.bag.writer.BagWriter` (or by rosbag2, MCAP).

:func:`read_topics` and :class:`CdrReader` are the fast path of the analysis: they take the
chunks of an indexed MCAP file apart with ``struct`` and read single fields of a CDR payload,
where :func:`iter_decoded` builds every message field by field (mcap_ros2, pure Python).
"""

from __future__ import annotations

import itertools
import os
import re
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Chunk, Schema
from mcap.stream_reader import get_chunk_data_stream
from mcap.summary import Summary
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


MCAP_MAGIC = b'\x89MCAP0\r\n'


class NotMcapError(ValueError):
    """A ``.mcap`` file that does not start with the MCAP magic."""


def list_mcap_files(bag_dir: str | os.PathLike[str]) -> list[Path]:
    """The ``*.mcap`` files of a directory by listing (whatever the directory is called
    now: a renamed bag keeps its files' names), in order of their ``_<n>`` suffix."""
    def key(path: Path) -> tuple[str, int, str]:
        stem, _, n = path.stem.rpartition('_')
        return (stem, int(n), '') if n.isdigit() else (path.stem, -1, path.name)

    return sorted((p for p in Path(bag_dir).iterdir() if p.suffix == '.mcap'
                   and p.is_file() and not p.name.startswith('.')), key=key)


class BagError(ValueError):
    """A path that is not a complete bag; the message (one line) says what to do."""


def check_bag(bag_dir: str | os.PathLike[str]) -> None:
    """Refuse (:class:`BagError`) anything but a complete bag directory: metadata.yaml and
    every file it lists, each an MCAP file with a summary. Remains of a crashed recording
    are named as such, with the command that completes them (``glider-recover``)."""
    bag_dir = Path(bag_dir)
    recover = f'run glider-recover {bag_dir}'
    if not bag_dir.exists():
        raise BagError(f'{bag_dir}: no such bag directory')
    if not bag_dir.is_dir():
        raise BagError(f'{bag_dir} is a file; a bag is the directory holding metadata.yaml '
                       'and <bag>_0.mcap')
    files = list_mcap_files(bag_dir)
    if not (bag_dir / METADATA_FILE).is_file():
        if files:
            raise BagError(f'{bag_dir} has no metadata.yaml: the recording did not finish '
                           f'(recorder killed?); {recover}')
        raise BagError(f'{bag_dir} is not a bag: no metadata.yaml and no .mcap file')
    try:
        paths = mcap_paths(bag_dir)
    except (OSError, KeyError, TypeError, ValueError, AttributeError, yaml.YAMLError) as err:
        raise BagError(f'{bag_dir / METADATA_FILE} is not rosbag2 metadata '
                       f'({type(err).__name__}: {err})') from None
    for path in paths:
        if not path.is_file():
            raise BagError(f'{path}, listed in metadata.yaml, is missing')
        with open(path, 'rb') as stream:
            head = stream.read(len(MCAP_MAGIC))
            if not head:
                raise BagError(f'{path} is empty: the recording did not finish; {recover}')
            if head != MCAP_MAGIC[:len(head)]:
                raise BagError(f'{path}: not an MCAP file')
            try:
                stream.seek(0)
                complete = make_reader(stream).get_summary() is not None
            except (McapError, OSError, ValueError, struct.error):
                complete = False
        if not complete:
            raise BagError(f'{path} is unfinished (no summary): the recording did not '
                           f'finish; {recover}')


def mcap_paths(bag_dir: str | os.PathLike[str]) -> list[Path]:
    """The bag's MCAP files in order: from metadata.yaml, else by listing."""
    bag_dir = Path(bag_dir)
    if (bag_dir / METADATA_FILE).is_file():
        return [bag_dir / f.path for f in read_metadata_file(bag_dir).files]
    files = list_mcap_files(bag_dir)
    if not files:
        raise FileNotFoundError(f'{bag_dir}: no metadata.yaml and no .mcap file')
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


#: an action's own message types (``Name_Part``) in a schema's name and text
_ACTION_TYPE = re.compile(r'\b([A-Z][A-Za-z0-9]*)_(Goal|Result|Feedback|FeedbackMessage)\b')


class RosDecoderFactory(DecoderFactory):
    """mcap_ros2's decoders; for the types of an action (``pkg/action/Name_Part``), whose
    ``_`` mcap_ros2's vendored rosidl parser refuses in a message name, the same schema with
    ``Name`` and ``Part`` joined (the fields, and so the decoding, are the same)."""

    def decoder_for(self, message_encoding: str, schema: Schema | None
                    ) -> Callable[[bytes], Any] | None:
        if schema is not None and '/action/' in schema.name:
            schema = Schema(id=schema.id, name=_ACTION_TYPE.sub(r'\1\2', schema.name),
                            encoding=schema.encoding,
                            data=_ACTION_TYPE.sub(r'\1\2', schema.data.decode()).encode())
        return super().decoder_for(message_encoding, schema)


def iter_decoded(bag_dir: str | os.PathLike[str], topic_names: Iterable[str] | None = None
                 ) -> Iterator[tuple[BagMessage, Any]]:
    """Like :func:`iter_messages` with each message decoded (mcap_ros2, from the schema:
    :class:`RosDecoderFactory`)."""
    wanted = None if topic_names is None else list(topic_names)
    for path in mcap_paths(bag_dir):
        with open(path, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[RosDecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=wanted):
                yield (BagMessage(channel.topic, schema.name if schema else '',
                                  message.log_time, message.publish_time, message.data),
                       decoded)


@dataclass
class TopicData:
    """The serialized messages of one topic in log-time order: times in ns, CDR payloads."""

    log_time_ns: list[int] = field(default_factory=list)
    publish_time_ns: list[int] = field(default_factory=list)
    data: list[bytes] = field(default_factory=list)

    def sort(self) -> None:
        """Order by log time (stable), as a log-time-ordered MCAP reader yields them."""
        times = self.log_time_ns
        if all(a <= b for a, b in itertools.pairwise(times)):
            return
        order = sorted(range(len(times)), key=times.__getitem__)
        self.log_time_ns = [times[i] for i in order]
        self.publish_time_ns = [self.publish_time_ns[i] for i in order]
        self.data = [self.data[i] for i in order]


_RECORD = struct.Struct('<BQ')          # MCAP record: opcode, length
_MESSAGE = struct.Struct('<HIQQ')       # Message record: channel, sequence, log, publish time
_OP_CHUNK, _OP_MESSAGE = 0x06, 0x05


def _summary(path: Path, stream: IO[bytes]) -> Summary:
    summary = make_reader(stream).get_summary()
    if summary is None:
        raise ValueError(f'{path}: MCAP file has no summary (run glider-recover)')
    return summary


def _scan_chunks(stream: IO[bytes], summary: Summary, wanted: dict[int, TopicData]) -> bool:
    """Collect the messages of the ``wanted`` channels from the chunks of an indexed MCAP
    file; False if it has no chunk index or its statistics disagree with the scan."""
    if summary.statistics is None or not summary.chunk_indexes:
        return False
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        offsets = index.message_index_offsets
        if offsets and wanted.keys().isdisjoint(offsets):
            continue
        stream.seek(index.chunk_start_offset)
        records = ReadDataStream(stream)
        if records.read1() != _OP_CHUNK:
            return False
        records.read8()
        chunk_data, size = get_chunk_data_stream(Chunk.read(records))
        data = chunk_data.read(size)
        pos = 0
        while pos < size:
            opcode, length = _RECORD.unpack_from(data, pos)
            if opcode == _OP_MESSAGE:
                channel, _, log_time, publish_time = _MESSAGE.unpack_from(data, pos + 9)
                topic = wanted.get(channel)
                if topic is not None:
                    topic.log_time_ns.append(log_time)
                    topic.publish_time_ns.append(publish_time)
                    topic.data.append(data[pos + 31:pos + 9 + length])
            pos += 9 + length
    counts = summary.statistics.channel_message_counts
    return all(len(t.data) == counts.get(cid, 0) for cid, t in wanted.items())


def read_file_topics(path: Path, topic_names: Iterable[str]) -> dict[str, TopicData]:
    """The serialized messages of ``topic_names`` in one MCAP file, per topic, in file
    order; an indexed file is read chunk by chunk, another with the mcap reader."""
    names = set(topic_names)
    with open(path, 'rb') as stream:
        summary = _summary(path, stream)
        topic_of = {cid: c.topic for cid, c in summary.channels.items() if c.topic in names}
        wanted = {cid: TopicData() for cid in topic_of}
        if not _scan_chunks(stream, summary, wanted):
            wanted = {cid: TopicData() for cid in topic_of}
            by_topic = {topic_of[cid]: t for cid, t in wanted.items()}
            stream.seek(0)
            for _, channel, message in make_reader(stream).iter_messages(
                    topics=list(by_topic), log_time_order=False):
                topic = by_topic[channel.topic]
                topic.log_time_ns.append(message.log_time)
                topic.publish_time_ns.append(message.publish_time)
                topic.data.append(message.data)
    return {topic_of[cid]: part for cid, part in wanted.items()}


def read_topics(bag_dir: str | os.PathLike[str], topic_names: Iterable[str]
                ) -> dict[str, TopicData]:
    """All serialized messages of ``topic_names`` (those in the bag), per topic, in log-time
    order (:func:`read_file_topics` of every file)."""
    names = set(topic_names)
    result = {name: TopicData() for name in names}
    for path in mcap_paths(bag_dir):
        for name, part in read_file_topics(path, names).items():
            whole = result[name]
            whole.log_time_ns += part.log_time_ns
            whole.publish_time_ns += part.publish_time_ns
            whole.data += part.data
    for topic in result.values():
        topic.sort()
    return {name: topic for name, topic in result.items() if topic.data}


_U32, _STAMP = struct.Struct('<I'), struct.Struct('<iI')
_F64 = [struct.Struct(f'<{n}d') for n in range(10)]  # float64s(n) for n < 10
_CDR_LE = b'\x00\x01'


class CdrReader:
    """Reads the fields of one little-endian XCDR1 payload (ROS 2 ``cdr``) in order.

    The payload starts with a 4-byte encapsulation header; primitives are aligned to their
    size counted from the end of that header (float64 to 8). Every ROS 2 middleware writes
    little-endian CDR on the platforms ROS 2 supports; other encodings are refused.
    """

    __slots__ = ('data', 'pos')

    def __init__(self, data: bytes) -> None:
        if data[:2] != _CDR_LE:
            raise ValueError(f'not little-endian CDR (encapsulation {data[:4].hex()})')
        self.data = data
        self.pos = 4

    def uint8(self) -> int:
        """A ``uint8``/``bool``/``byte``."""
        value = self.data[self.pos]
        self.pos += 1
        return value

    def string(self) -> str:
        """A ``string``: uint32 length (with the terminating NUL), then the bytes."""
        self.pos += -self.pos % 4  # 4 | (pos − 4) ⇔ 4 | pos
        (n,) = _U32.unpack_from(self.data, self.pos)
        start = self.pos + 4
        self.pos = start + n
        return self.data[start:start + max(n - 1, 0)].decode()

    def octets(self, n: int) -> bytes:
        """``n`` bytes (a fixed array of ``uint8``, a UUID: no alignment, no length)."""
        value = self.data[self.pos:self.pos + n]
        self.pos += n
        return value

    def uint32(self) -> int:
        """A ``uint32``."""
        self.pos += -self.pos % 4
        (value,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def stamp(self) -> int:
        """A ``builtin_interfaces/Time`` (ns)."""
        self.pos += -self.pos % 4
        sec, nanosec = _STAMP.unpack_from(self.data, self.pos)
        self.pos += 8
        return sec * 1_000_000_000 + nanosec

    def float64s(self, n: int) -> tuple[float, ...]:
        """``n`` consecutive ``float64`` (a Vector3 or Point is 3, a Quaternion 4)."""
        self.pos += (4 - self.pos) % 8  # 8 | (pos − 4)
        values = _F64[n].unpack_from(self.data, self.pos)
        self.pos += 8 * n
        return values

    def skip_float64s(self, n: int) -> None:
        """Pass over ``n`` consecutive ``float64`` (a covariance) without reading them."""
        self.pos += (4 - self.pos) % 8 + 8 * n

    def float32s(self, n: int) -> tuple[float, ...]:
        """``n`` consecutive ``float32``."""
        self.pos += -self.pos % 4  # 4 | (pos − 4) ⇔ 4 | pos
        values = struct.unpack_from(f'<{n}f', self.data, self.pos)
        self.pos += 4 * n
        return values

    def header(self) -> tuple[int, str]:
        """A ``std_msgs/Header``: stamp (ns) and frame_id."""
        self.pos += -self.pos % 4
        sec, nanosec = _STAMP.unpack_from(self.data, self.pos)
        self.pos += 8
        return sec * 1_000_000_000 + nanosec, self.string()
