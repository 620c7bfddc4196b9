"""Rebuild a valid bag from a recording that was cut off (SIGKILL, power loss).

The MCAP file of an unfinished recording has no summary or footer. It is read record by record
(chunks decompressed on the way) up to the first damaged or missing byte, which is usually
inside the last, unfinished chunk. Every message before it is written into a new,
complete bag with the same schemas and channel metadata, and a fresh metadata.yaml.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import yaml
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from .errors import BagError
from .reader import mcap_file
from .writer import BagWriter

__all__ = ['recover']


def recover(bag: str | Path, out: str | Path | None = None) -> tuple[Path, int, bool]:
    """Recover ``bag`` into ``out`` (default: in place, the damaged file kept as
    ``*.mcap.damaged``). Returns (bag path, messages recovered, whether the input was cut off)."""
    src_dir = Path(bag)
    src = mcap_file(bag)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    metadata: list[Metadata] = []
    truncated = False
    with src.open('rb') as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    messages.append(rec)
                elif isinstance(rec, Metadata):
                    metadata.append(rec)
        except Exception:  # noqa: BLE001  the stream ends inside a record: that is the point
            truncated = True
    if not channels:
        raise BagError(src, 'no channel records before the damage: nothing to recover')
    in_place = out is None
    target = Path(out) if out is not None else src_dir.with_name(src_dir.name + '.recovering')
    if target.exists():
        shutil.rmtree(target)
    writer = BagWriter(target)
    for cid, ch in channels.items():
        sch = schemas.get(ch.schema_id)
        if sch is None:
            continue
        qos = yaml.safe_load(ch.metadata.get('offered_qos_profiles', '') or '[]') or None
        writer.add_topic(ch.topic, sch.name, qos=qos, msgdef=sch.data.decode(),
                         hash_str=ch.metadata.get('topic_type_hash') or None)
    for md in metadata:
        if md.name != 'rosbag2':
            writer.add_metadata(md.name, dict(md.metadata))
    kept = 0
    for m in messages:
        ch = channels.get(m.channel_id)
        if ch is None or ch.topic not in writer.topics:
            continue
        writer.write(ch.topic, m.data, m.log_time, m.publish_time)
        kept += 1
    writer.close()
    if in_place:
        damaged = src.with_suffix('.mcap.damaged')
        src.replace(damaged)
        new_file = mcap_file(target)
        final_name = src_dir.name + '_0.mcap'
        new_file.replace(src_dir / final_name)
        meta = yaml.safe_load((target / 'metadata.yaml').read_text())
        info = meta['rosbag2_bagfile_information']
        info['relative_file_paths'] = [final_name]
        info['files'][0]['path'] = final_name
        (src_dir / 'metadata.yaml').write_text(yaml.safe_dump(meta, sort_keys=False))
        shutil.rmtree(target)
        return src_dir, kept, truncated
    return target, kept, truncated
