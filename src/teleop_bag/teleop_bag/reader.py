"""Reading bags (ours or anyone's rosbag2 MCAP bag) without ROS."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from .errors import BagError

__all__ = ['BagReader', 'RawMessage', 'mcap_file', 'cdr_stamp_ns']



def cdr_stamp_ns(data: bytes) -> int | None:
    """The stamp [ns] a CDR message starts with (a Header's or a Time's: bytes 4..12, after the
    encapsulation header, whose second byte says the byte order); None for fewer bytes."""
    if len(data) < 12:
        return None
    sec, nsec = struct.unpack_from('<iI' if data[1] & 1 else '>iI', data, 4)
    return sec * 1_000_000_000 + nsec

@dataclass
class RawMessage:
    topic: str
    msgtype: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    channel_id: int


def mcap_file(bag: str | Path) -> Path:
    """The MCAP file of a bag directory (from metadata.yaml, else the only *.mcap), or the
    path itself if it is a file."""
    p = Path(bag)
    if p.is_file():
        return p
    if not p.is_dir():
        raise BagError(p, 'no such bag (a directory with metadata.yaml and an .mcap file)')
    meta = p / 'metadata.yaml'
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
            files = info['relative_file_paths']
        except (yaml.YAMLError, KeyError, TypeError):
            raise BagError(meta, 'not a rosbag2 metadata.yaml') from None
        if len(files) != 1:
            raise BagError(p, f'{len(files)} storage files; this reader handles one')
        return p / files[0]
    found = sorted(p.glob('*.mcap'))
    if len(found) != 1:
        raise BagError(p, f'expected one .mcap file, found {len(found)}')
    return found[0]


class BagReader:
    """Messages of a bag in log-time order, raw or decoded (``mcap_ros2``, no ROS needed)."""

    def __init__(self, bag: str | Path) -> None:
        self.bag = Path(bag)
        self.file = mcap_file(bag)
        self.metadata = self._read_metadata()

    def _read_metadata(self) -> dict[str, Any] | None:
        meta = self.bag / 'metadata.yaml' if self.bag.is_dir() else None
        if meta is not None and meta.is_file():
            return yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        return None

    def summary(self) -> Any:
        with self.file.open('rb') as fh:
            try:
                return make_reader(fh).get_summary()
            except McapError as exc:
                raise BagError(self.file, f'not a readable MCAP file ({exc}); try teleop-bag recover') from None

    def _complete_summary(self) -> Any:
        s = self.summary()
        if s is None or s.statistics is None:
            raise BagError(self.file, 'no summary (an unfinished recording?); '
                           'run teleop-bag recover')
        return s

    def topics(self) -> dict[str, str]:
        s = self._complete_summary()
        return {c.topic: s.schemas[c.schema_id].name for c in s.channels.values()}

    def topic_counts(self) -> dict[str, int]:
        """Messages per topic, from the summary's statistics."""
        s = self._complete_summary()
        counts = s.statistics.channel_message_counts
        return {c.topic: counts.get(cid, 0) for cid, c in s.channels.items()}

    def raw(self, topics: Sequence[str] | None = None) -> Iterator[RawMessage]:
        with self.file.open('rb') as fh:
            reader = make_reader(fh)
            try:
                for schema, channel, message in reader.iter_messages(topics=topics,
                                                                     log_time_order=True):
                    yield RawMessage(channel.topic, schema.name if schema else '',
                                     message.log_time, message.publish_time, message.data,
                                     channel.id)
            except McapError as exc:
                raise BagError(self.file, f'read error ({exc}); try teleop-bag recover') from None

    def decoded(self, topics: Sequence[str] | None = None) -> Iterator[tuple[RawMessage, Any]]:
        """Every message with its decoded form. A message that does not decode (bytes that
        were on the wire but are not valid CDR of its type; the recorder keeps them, as
        rosbag2 does) is skipped and counted in ``self.undecodable`` by topic."""
        self.undecodable: dict[str, int] = {}
        factory = DecoderFactory()
        decoders: dict[int, Any] = {}
        with self.file.open('rb') as fh:
            reader = make_reader(fh)
            try:
                for schema, channel, message in reader.iter_messages(topics=topics,
                                                                     log_time_order=True):
                    dec = decoders.get(channel.id)
                    if dec is None:
                        dec = decoders[channel.id] = factory.decoder_for(
                            channel.message_encoding, schema)
                    try:
                        msg = dec(message.data)
                    except Exception:  # noqa: BLE001  any malformed payload
                        self.undecodable[channel.topic] = self.undecodable.get(channel.topic, 0) + 1
                        continue
                    yield (RawMessage(channel.topic, schema.name if schema else '',
                                      message.log_time, message.publish_time, message.data,
                                      channel.id), msg)
            except McapError as exc:
                raise BagError(self.file, f'read error ({exc}); try teleop-bag recover') from None

    def metadata_records(self, prefix: str) -> list[tuple[str, dict[str, str]]]:
        """(name, values) of every MCAP metadata record whose name starts with ``prefix``."""
        out = []
        with self.file.open('rb') as fh:
            try:
                for rec in make_reader(fh).iter_metadata():
                    if rec.name.startswith(prefix):
                        out.append((rec.name, dict(rec.metadata)))
            except McapError:
                pass
        return out

    def teleop_metadata(self, name: str = 'teleop') -> dict[str, str]:
        """A metadata record of the recorder's: ``teleop`` (the recorded run's resolved
        scenario) or another by ``name``; {} where the bag has none."""
        return next((v for n, v in self.metadata_records(name) if n == name), {})
