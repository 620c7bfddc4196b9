"""The bag writer, round-tripped through two independent readers; recovery of a cut-off file."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from teleop_bag.errors import BagError
from teleop_bag.msgdefs import full_definition, type_hash
from teleop_bag.reader import BagReader
from teleop_bag.recover import recover
from teleop_bag.writer import BagWriter

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _write(path: Path, n: int = 3000, chunk: int = 1 << 14) -> BagWriter:
    """Bytes from rosbags' own CDR serializer (rclpy's serialize_message can append bytes that
    strict readers reject; the recorder stores what came off the wire instead)."""
    T = TYPESTORE.types
    w = BagWriter(path, chunk_size=chunk)
    w.add_topic('/js', 'sensor_msgs/msg/JointState')
    w.add_topic('/w', 'geometry_msgs/msg/WrenchStamped')
    for i in range(n):
        sec, nsec = divmod(i * 1_000_000, 1_000_000_000)
        header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec),
                                          frame_id='')
        js = T['sensor_msgs/msg/JointState'](header=header, name=['a', 'b'],
                                             position=np.array([i * 1e-3, 2.0]),
                                             velocity=np.array([0.0, 1.0]), effort=np.array([]))
        w.write('/js', bytes(TYPESTORE.serialize_cdr(js, 'sensor_msgs/msg/JointState')),
                i * 1_000_000, i * 1_000_000)
        if i % 2 == 0:
            vec = T['geometry_msgs/msg/Vector3']
            ws = T['geometry_msgs/msg/WrenchStamped'](
                header=header, wrench=T['geometry_msgs/msg/Wrench'](force=vec(x=float(i), y=0.0, z=0.0),
                                                                    torque=vec(x=0.0, y=0.0, z=0.0)))
            w.write('/w', bytes(TYPESTORE.serialize_cdr(ws, 'geometry_msgs/msg/WrenchStamped')),
                    i * 1_000_000 + 1, i * 1_000_000)
    return w


def test_definitions_in_rosbag2_layout():
    """The full JointState definition: its own text, then Header and Time after 80 '='."""
    d = full_definition('sensor_msgs/msg/JointState')
    assert d.count('=' * 80) == 2
    assert '\nMSG: std_msgs/Header\n' in d and '\nMSG: builtin_interfaces/Time\n' in d
    assert type_hash('sensor_msgs/msg/JointState').startswith('RIHS01_')


def test_round_trip_through_both_readers(tmp_path):
    """Every message decodes with rosbags (Jazzy typestore) and with mcap-ros2; the metadata.yaml
    counts match; channels carry offered_qos_profiles and topic_type_hash."""
    bag = tmp_path / 'b'
    _write(bag).close()
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == 4500
    counts = {t['topic_metadata']['name']: t['message_count'] for t in meta['topics_with_message_count']}
    assert counts == {'/js': 3000, '/w': 1500}
    seen = 0
    with AnyReader([bag], default_typestore=TYPESTORE) as r:
        for conn, _, raw in r.messages():
            msg = r.deserialize(raw, conn.msgtype)
            seen += 1
            if conn.topic == '/js':
                assert msg.position[1] == 2.0
    assert seen == 4500
    with (bag / 'b_0.mcap').open('rb') as fh:
        rd = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert rd.get_header().profile == 'ros2'
        n = sum(1 for _ in rd.iter_decoded_messages())
        summary = rd.get_summary()
    assert n == 4500
    for ch in summary.channels.values():
        assert ch.message_encoding == 'cdr'
        assert ch.metadata['topic_type_hash'].startswith('RIHS01_')
        assert 'reliability: reliable' in ch.metadata['offered_qos_profiles']
    assert all(s.encoding == 'ros2msg' for s in summary.schemas.values())
    assert summary.statistics.chunk_count > 3


def test_recover_cut_off_recording(tmp_path):
    """A recording cut off mid-chunk (what SIGKILL leaves): recover keeps every message of the
    complete chunks and yields a valid bag."""
    bag = tmp_path / 'b'
    w = _write(bag)  # never closed: no summary, no footer, no metadata.yaml counts
    size = (bag / 'b_0.mcap').stat().st_size
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'b_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:size - 100])  # damage the tail
    with pytest.raises(BagError):
        BagReader(cut).topics()
    path, kept, truncated = recover(cut)
    assert truncated and kept > 3000
    with AnyReader([path], default_typestore=TYPESTORE) as r:
        total = sum(1 for _ in r.messages())
    assert total == kept
    assert w.message_count == 4500  # written so far; only the unfinished chunk is missing


def test_the_fast_message_path_writes_what_mcaps_writer_writes(tmp_path, monkeypatch):
    """BagWriter packs each message record itself (the speed of `make bench`); the MCAP file
    is byte for byte the one mcap's own Writer.add_message writes for the same calls, chunk
    boundaries, indexes and statistics included (zstd and uncompressed)."""
    import teleop_bag.writer as bw

    monkeypatch.setattr(bw.time, 'strftime', lambda *a: '2026-01-01T00:00:00Z')  # recorded_at

    class Plain(BagWriter):  # every message through mcap's Writer.add_message
        def write(self, topic, data, log_time_ns, publish_time_ns):
            t = self.topics[topic]
            self._mcap.add_message(channel_id=t.channel_id, log_time=int(log_time_ns),
                                   publish_time=int(publish_time_ns), data=bytes(data),
                                   sequence=t.count)
            t.count += 1
            t.first_ns = log_time_ns if t.first_ns is None else min(t.first_ns, log_time_ns)
            t.last_ns = log_time_ns if t.last_ns is None else max(t.last_ns, log_time_ns)

    for compression in ('zstd', 'none'):
        files = []
        for cls, name in ((BagWriter, 'fast'), (Plain, 'plain')):
            d = tmp_path / f'{name}-{compression}' / 'bag'
            w = cls(d, chunk_size=1 << 14, compression=compression)
            w.add_topic('/js', 'sensor_msgs/msg/JointState')
            w.add_topic('/w', 'geometry_msgs/msg/WrenchStamped')
            for i in range(3000):  # log times not in order across topics, as a recorder's
                w.write('/js', bytes([0, 1, 0, 0]) + i.to_bytes(8, 'little') * 3, i * 1000, i * 999)
                if i % 3 == 0:
                    w.write('/w', bytes([0, 1, 0, 0]) + bytes(i % 251 for _ in range(40)),
                            5000 + i * 1000 + (1700 if i % 2 else -1700), i * 1000)
            w.close()
            files.append((d / 'bag_0.mcap').read_bytes())
        assert files[0] == files[1], compression
        assert len(files[0]) > 10_000
