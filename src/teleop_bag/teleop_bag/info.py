"""``teleop-bag info``: what a bag holds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .completeness import COMPLETENESS, RATE, completeness_lines, rate_line
from .reader import BagReader

__all__ = ['bag_info', 'format_info']


def bag_info(bag: str | Path) -> dict[str, Any]:
    r = BagReader(bag)
    s = r.summary()
    if s is None or s.statistics is None:
        from .errors import BagError
        raise BagError(r.file, 'no summary (an unfinished recording?); run teleop-bag recover')
    st = s.statistics
    duration = (st.message_end_time - st.message_start_time) * 1e-9 if st.message_count else 0.0
    expected = {t: int(n) for t, n in r.teleop_metadata(COMPLETENESS).items()}
    topics = []
    for cid, ch in sorted(s.channels.items(), key=lambda kv: kv[1].topic):
        count = st.channel_message_counts.get(cid, 0)
        # messages per second over the bag: count - 1 intervals (2001 samples of 2 s: 1000 Hz);
        # none for a topic of one message (a latched description)
        topics.append({'topic': ch.topic, 'type': s.schemas[ch.schema_id].name, 'count': count,
                       'rate_hz': (count - 1) / duration if duration > 0 and count > 1 else None,
                       'expected': expected.get(ch.topic)})
    held = {t['topic']: t['count'] for t in topics}
    # (a topic expected but never recorded holds 0)
    rows = [(t, n, held.get(t, 0)) for t, n in sorted(expected.items())]
    return {'path': str(r.bag), 'file': str(r.file), 'bytes': r.file.stat().st_size,
            'start_s': st.message_start_time * 1e-9, 'end_s': st.message_end_time * 1e-9,
            'duration_s': duration, 'messages': st.message_count, 'topics': topics,
            'chunks': st.chunk_count, 'completeness': completeness_lines(rows),
            'rate': [rate_line(name.split(' ', 1)[1], values)
                     for name, values in r.metadata_records(RATE)],
            'metadata_yaml_count': (r.metadata or {}).get('message_count')}


def format_info(info: dict[str, Any]) -> str:
    lines = [f"bag:       {info['path']}",
             f"file:      {Path(info['file']).name} ({info['bytes'] / 1e6:.2f} MB, "
             f"{info['chunks']} chunks)",
             f"duration:  {info['duration_s']:.3f} s",
             f"start:     {info['start_s']:.9f} s",
             f"end:       {info['end_s']:.9f} s",
             f"messages:  {info['messages']}", 'topics:']
    w = max((len(t['topic']) for t in info['topics']), default=5)
    wt = max((len(t['type']) for t in info['topics']), default=4)
    for t in info['topics']:
        rate = '-'.rjust(9) if t['rate_hz'] is None else f"{t['rate_hz']:9.1f}"
        exp = '' if t.get('expected') is None else f"  of {t['expected']} expected"
        lines.append(f"  {t['topic']:<{w}}  {t['type']:<{wt}}  {t['count']:>8} msgs  {rate} Hz"
                     + exp)
    lines += info.get('completeness', []) + info.get('rate', [])
    return '\n'.join(lines)
