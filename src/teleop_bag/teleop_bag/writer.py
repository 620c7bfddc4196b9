"""A rosbag2 bag with MCAP storage, written from serialized (wire) bytes.

Layout (what rosbag2 on Jazzy writes): a directory with ``metadata.yaml`` (version 9) and
``<name>_0.mcap``. The MCAP file has profile ``ros2``; one schema per type (encoding
``ros2msg``, the complete definition); one channel per topic (message encoding ``cdr``, metadata
``offered_qos_profiles`` and ``topic_type_hash``); chunked, zstd-compressed by default; and a
``rosbag2`` metadata record holding the serialized bag metadata. The file is flushed after
every chunk, so after a crash it is readable up to the last complete chunk (``teleop-bag
recover`` rebuilds the rest of the layout).
"""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap._chunk_builder import ChunkBuilder
from mcap.records import MessageIndex
from mcap.writer import CompressionType, Writer

from .errors import BagError
from .msgdefs import full_definition, type_hash

__all__ = ['BagWriter', 'qos_dict', 'DEFAULT_QOS']

DEFAULT_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile', 'deadline': {'sec': 0, 'nsec': 0},
               'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
               'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
               'avoid_ros_namespace_conventions': False}


def qos_dict(history: str = 'keep_last', depth: int = 10, reliability: str = 'reliable',
             durability: str = 'volatile') -> dict[str, Any]:
    """A QoS profile in metadata version 9's form (infinite durations are 0 here, as rosbag2
    writes 'unspecified')."""
    out = dict(DEFAULT_QOS)
    out.update(history=history, depth=int(depth), reliability=reliability, durability=durability)
    return out


@dataclass
class _Topic:
    name: str
    msgtype: str
    channel_id: int
    qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None


class _FlushingFile:
    """A file that flushes to the OS after every write. The MCAP writer writes whole records
    (with chunking: whole chunks), so a crash leaves every complete chunk on disk. (A plain
    object on purpose: mcap would wrap an io.RawIOBase in a BufferedWriter.)"""

    def __init__(self, path: Path) -> None:
        self._fh = path.open('wb')
        self.pos = 0

    def write(self, b: Any) -> int:
        n = self._fh.write(b)
        self.pos += n
        self._fh.flush()
        return n

    def tell(self) -> int:
        return self.pos

    def flush(self) -> None:
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


_MESSAGE = struct.Struct('<BQHIQQ')  # opcode 0x05, record length, channel, sequence, times


class _FastChunkBuilder(ChunkBuilder):
    """mcap's ChunkBuilder with the message record packed in one call: the same bytes as
    ``Message.write`` (opcode, u64 length, u16 channel, u32 sequence, u64 log and publish
    time, data), without a record object and five small writes per message."""

    def add_fields(self, channel_id: int, sequence: int, log_time: int, publish_time: int,
                   data: bytes) -> None:
        if self.num_messages == 0 or log_time < self.message_start_time:
            self.message_start_time = log_time
        if log_time > self.message_end_time:
            self.message_end_time = log_time
        index = self.message_indices.get(channel_id)
        if index is None:
            index = self.message_indices[channel_id] = MessageIndex(channel_id=channel_id,
                                                                    records=[])
        buf = self.record_writer._buffer
        index.records.append((log_time, buf.tell()))
        self.num_messages += 1
        buf.write(_MESSAGE.pack(5, 22 + len(data), channel_id, sequence, log_time, publish_time))
        buf.write(data)


@dataclass
class BagWriter:
    """``BagWriter(dir)``; ``add_topic``; ``write(topic, data, log_ns, publish_ns)``; ``close()``."""

    path: Path
    compression: str = 'zstd'
    chunk_size: int = 1 << 20
    topics: dict[str, _Topic] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.path.exists() and any(self.path.iterdir()):
            raise BagError(self.path, 'exists and is not empty (choose a new bag directory)')
        if self.compression not in ('zstd', 'lz4', 'none'):
            raise BagError(self.path, f'unknown compression {self.compression!r} (zstd, lz4, none)')
        self.path.mkdir(parents=True, exist_ok=True)
        self.file_name = f'{self.path.name}_0.mcap'
        self._file = _FlushingFile(self.path / self.file_name)
        comp = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}[self.compression]
        self._mcap = Writer(self._file, chunk_size=self.chunk_size, compression=comp)
        # the per-message path of mcap 1.6's Writer.add_message, without its per-record
        # objects (pinned version; test_writer checks the file equals mcap's own, byte for byte)
        self._chunks = _FastChunkBuilder()
        self._mcap._Writer__chunk_builder = self._chunks
        self._stats = self._mcap._Writer__statistics
        self._finalize = self._mcap._Writer__finalize_chunk
        self._mcap.start(profile='ros2', library='teleop_bag')
        self._schemas: dict[str, int] = {}
        self.closed = False

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP metadata record, written at once (outside chunks, so it survives a crash)."""
        self._mcap.add_metadata(name, {k: str(v) for k, v in data.items()})
        self._file._fh.flush()

    def add_topic(self, name: str, msgtype: str, qos: list[dict[str, Any]] | None = None,
                  msgdef: str | None = None, hash_str: str | None = None) -> None:
        if name in self.topics:
            return
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._mcap.register_schema(
                name=msgtype, encoding='ros2msg',
                data=(msgdef or full_definition(msgtype)).encode())
        qos = qos or [dict(DEFAULT_QOS)]
        hash_str = hash_str or type_hash(msgtype)
        channel = self._mcap.register_channel(
            topic=name, message_encoding='cdr', schema_id=self._schemas[msgtype],
            metadata={'offered_qos_profiles': yaml.safe_dump(qos, sort_keys=False).strip(),
                      'topic_type_hash': hash_str})
        self.topics[name] = _Topic(name, msgtype, channel, qos, hash_str)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        t = self.topics[topic]
        log, pub = int(log_time_ns), int(publish_time_ns)
        st = self._stats  # what Writer.add_message keeps, kept alike
        if st.message_count == 0 or log < st.message_start_time:
            st.message_start_time = log
        if log > st.message_end_time:
            st.message_end_time = log
        st.channel_message_counts[t.channel_id] += 1
        st.message_count += 1
        self._chunks.add_fields(t.channel_id, t.count, log, pub, bytes(data))
        if self._chunks.record_writer._buffer.tell() > self.chunk_size:
            self._finalize()
        t.count += 1
        if t.first_ns is None or log < t.first_ns:
            t.first_ns = log
        if t.last_ns is None or log > t.last_ns:
            t.last_ns = log

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    def metadata(self) -> dict[str, Any]:
        return bag_metadata(self.file_name, list(self.topics.values()), self.compression)

    def close(self) -> None:
        if self.closed:
            return
        meta = self.metadata()
        info = yaml.safe_dump(meta['rosbag2_bagfile_information'], sort_keys=False)
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': info, 'ROS_DISTRO': 'jazzy'})
        self._mcap.finish()
        self._file.close()
        write_metadata_yaml(self.path, meta)
        self.closed = True


def bag_metadata(file_name: str, topics: list[Any], compression: str) -> dict[str, Any]:
    """metadata.yaml content, version 9 (Jazzy)."""
    firsts = [t.first_ns for t in topics if t.first_ns is not None]
    lasts = [t.last_ns for t in topics if t.last_ns is not None]
    start = min(firsts) if firsts else 0
    duration = (max(lasts) - start) if lasts else 0
    count = sum(t.count for t in topics)
    return {'rosbag2_bagfile_information': {
        'version': 9,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': int(duration)},
        'starting_time': {'nanoseconds_since_epoch': int(start)},
        'message_count': int(count),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.msgtype, 'serialization_format': 'cdr',
                                'offered_qos_profiles': t.qos,
                                'type_description_hash': t.type_hash},
             'message_count': int(t.count)} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': int(start)},
                   'duration': {'nanoseconds': int(duration)}, 'message_count': int(count)}],
        'custom_data': {'recorded_by': 'teleop_bag', 'recorded_at': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())},
        'ros_distro': 'jazzy',
    }}


def write_metadata_yaml(path: Path, meta: dict[str, Any]) -> None:
    tmp = path / 'metadata.yaml.tmp'
    tmp.write_text(yaml.safe_dump(meta, sort_keys=False))
    tmp.replace(path / 'metadata.yaml')
