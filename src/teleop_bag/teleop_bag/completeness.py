"""Whether a bag holds every message it should: per topic, the messages expected against those
held.

The recorder knows what each per-step topic must hold at the end: in lock-step with a known end,
one message a step (K + 1 for K steps); in real time, what plant_sim says it published on its
state topics (its status on /diagnostics). It stores the expectation in the bag (an MCAP
metadata record named ``teleop_completeness``: topic -> count) and says at once when a topic
holds fewer or more; ``teleop-bag info`` reads it back and says the same.
"""

from __future__ import annotations

from typing import Iterable

__all__ = ['COMPLETENESS', 'RATE', 'completeness_lines', 'incomplete', 'rate_line']

#: the MCAP metadata record holding topic -> messages expected
COMPLETENESS = 'teleop_completeness'
#: the MCAP metadata records ``teleop_rate <node>``: a real-time plant's final status, with
#: how it held its rate (plant_sim's rate summary: ticks, ticks_per_s, periods_due, ...)
RATE = 'teleop_rate'


def incomplete(rows: Iterable[tuple[str, int, int]]) -> list[tuple[str, int, int]]:
    """The (topic, expected, held) rows whose counts differ."""
    return [r for r in rows if r[1] != r[2]]


def completeness_lines(rows: Iterable[tuple[str, int, int]]) -> list[str]:
    """One line when every topic holds what it should (``complete: ...``); else one
    ``INCOMPLETE: ...`` line per topic that does not. No rows, no lines."""
    rows = list(rows)
    if not rows:
        return []
    bad = incomplete(rows)
    if not bad:
        counts = sorted({n for _, n, _ in rows})
        each = f'{counts[0]:,} each' if len(counts) == 1 else 'as expected'
        return [f'complete: every per-step topic holds the messages expected '
                f'({len(rows)} topics, {each})']
    out = []
    for topic, expected, held in bad:
        diff = expected - held
        what = f'{diff:,} missing' if diff > 0 else f'{-diff:,} more than published'
        out.append(f'INCOMPLETE: {topic} holds {held:,} of the {expected:,} messages '
                   f'expected ({what})')
    return out


def rate_line(node: str, values: dict[str, str]) -> str:
    """A plant's rate summary (a ``teleop_rate`` record) in one line."""
    def num(key: str) -> float:
        try:
            return float(values.get(key, 'nan'))
        except ValueError:
            return float('nan')
    due = max(num('periods_due'), 1.0)
    return (f"rate of {node}: {values.get('ticks', '?')} ticks in {num('wall_s'):g} s wall "
            f"({num('ticks_per_s'):g} per second); {values.get('periods_caught_up', '?')} "
            f"periods caught up, {values.get('missed_periods', '?')} of "
            f"{values.get('tick_intervals', '?')} tick intervals missed, "
            f"{values.get('periods_dropped', '?')} of {due:.0f} periods dropped "
            f"({num('time_lost_s'):g} s, {100 * num('periods_dropped') / due:.2f} %)")
